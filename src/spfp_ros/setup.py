import os
import sys
from glob import glob

from setuptools import setup

package_name = "spfp_ros"

# The control loop's message codecs, compiled to C by mypyc when SPFP_COMPILE=1 (./spfp sets it;
# docs/performance.md), as spfp_core's per-step modules are; a plain ROS 2 workspace builds pure Python.
# tests/test_cdr.py and tests/test_cdr_write.py check them against rclpy's own serialization either way.
COMPILED = ["cdr", "cdr_write"]


def remove_compiled() -> None:
    """Every compiled module of an earlier build (see spfp_core's setup.py: none may shadow a source)."""
    here = os.path.dirname(os.path.abspath(__file__))
    for path in glob(os.path.join(here, package_name, "*.so")) + glob(os.path.join(here, "*__mypyc*.so")):
        os.remove(path)


ext_modules = []
# colcon asks setup.py for its metadata (--dry-run: its stdout must stay the data) and its commands and options
# (--help-commands, --help develop) before it builds: none of these compiles anything or removes a module
building = not {"--dry-run", "-n", "--help", "-h", "--help-commands"} & set(sys.argv[1:])
if building:
    remove_compiled()
if building and os.environ.get("SPFP_COMPILE") == "1":
    from mypyc.build import mypycify

    flags = ["--ignore-missing-imports", "--follow-imports=silent"]
    ext_modules = mypycify([*flags, *(f"{package_name}/{m}.py" for m in COMPILED)], opt_level="3")

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    ext_modules=ext_modules,
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="spfp developers",
    maintainer_email="dev@spfp.invalid",
    description="spfp_ros of spfp.",
    license="Apache-2.0",
)
