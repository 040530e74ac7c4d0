from glob import glob

from setuptools import setup

package_name = "spfp_core"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    package_data={package_name: ["py.typed"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/scenarios", glob("scenarios/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="spfp developers",
    maintainer_email="dev@spfp.invalid",
    description="ROS-free core library of spfp (synchronized path following).",
    license="Apache-2.0",
)
