from setuptools import setup

package_name = "spfp_manipulator"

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
    description="The manipulator controller node of spfp (/manipulator_controller).",
    license="Apache-2.0",
    entry_points={"console_scripts": ["controller = spfp_manipulator.controller_node:main"]},
)
