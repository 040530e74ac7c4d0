from setuptools import setup

package_name = "spfp_bags"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="spfp developers",
    maintainer_email="dev@spfp.invalid",
    description="spfp's rosbag2 work-alike: record, play, info, reindex, the bag reader and writers.",
    license="Apache-2.0",
)
