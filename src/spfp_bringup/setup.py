from setuptools import setup

package_name = "spfp_bringup"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", ["config/spfp.params.yaml", "config/fastdds_localhost_udp.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="spfp developers",
    maintainer_email="dev@spfp.invalid",
    description="Bringup of spfp: the launcher, the ./spfp command line and what it runs.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["spfp = spfp_bringup.cli:main"]},
)
