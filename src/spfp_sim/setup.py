from setuptools import setup

package_name = "spfp_sim"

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
    description="spfp_sim of spfp.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["plant_sim = spfp_sim.plant_sim_node:main"]},
)
