from setuptools import setup

package_name = "spfp_viz"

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
    description="What a user looks at: the live web view of the topics and the paper's Figures 3-7 from a run.",
    license="Apache-2.0",
)
