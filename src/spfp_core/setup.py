import os
import sys
from concurrent.futures import ThreadPoolExecutor
from glob import glob

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

package_name = "spfp_core"

# The modules on the per-step path, compiled to C by mypyc when SPFP_COMPILE=1 (./spfp sets it;
# docs/performance.md). The compiled modules compute bit for bit what the Python sources do (tests/test_compiled.py);
# without SPFP_COMPILE (a plain ROS 2 workspace) the package is pure Python.
# the subpackages ("rooms") of spfp_core
ROOMS = ["geometry", "robots", "robots.unicycle", "robots.arm", "sync", "runs", "team", "baselines"]

COMPILED = [
    "geometry.vec", "geometry.parametric", "geometry.arclength", "geometry.curve", "geometry.implicit",
    "robots.unicycle.bump", "robots.unicycle.model", "robots.unicycle.control", "robots.arm.model",
    "robots.arm.control", "robots.arm.disturbance_observer", "robots.arm.plant", "robots.safety",
    "sync.constraints", "sync.tangential", "sync.config", "sync.tree_solve", "sync.graph_law",
    "runs.embedded", "team.messages", "team.law", "team.robots", "team.session", "team.plant",
    "team.transport", "team.simulator", "team.bodies",
]  # fmt: skip


def remove_compiled() -> None:
    """Every compiled module of an earlier build, beside the sources (colcon's --symlink-install builds in
    place) and beside setup.py (mypyc's shared library): none may shadow a source it was not built from."""
    here = os.path.dirname(os.path.abspath(__file__))
    for path in glob(os.path.join(here, package_name, "**", "*.so"), recursive=True) + glob(
        os.path.join(here, "*__mypyc*.so")
    ):
        os.remove(path)


ext_modules = []
# colcon asks setup.py for its metadata (--dry-run: its stdout must stay the data) and its commands and options
# (--help-commands, --help develop) before it builds: none of these compiles anything or removes a module
building = not {"--dry-run", "-n", "--help", "-h", "--help-commands"} & set(sys.argv[1:])
if building:
    remove_compiled()
if building and os.environ.get("SPFP_COMPILE") == "1":
    from mypyc.build import mypycify

    # the other modules (and numpy, pinocchio, yaml) are type-checked silently, not compiled
    flags = ["--ignore-missing-imports", "--follow-imports=silent"]
    ext_modules = mypycify(
        [*flags, *(f"{package_name}/{m.replace('.', '/')}.py" for m in COMPILED)], opt_level="3", multi_file=True
    )
    # the arm plant's ABA and RK4 in C (serial_chain.py); IEEE arithmetic as in Python: no -ffast-math, no
    # fused multiply-adds (GCC contracts a*b+c where the target has them)
    ext_modules.append(
        Extension(
            f"{package_name}.robots.arm._serial_aba",
            [f"{package_name}/robots/arm/_serial_aba.c"],
            extra_compile_args=["-O2", "-ffp-contract=off"],
        )  # fmt: skip
    )


class ParallelBuildExt(build_ext):
    """Compiles the C files of one extension in parallel, a compiler process a core, the largest first
    (mypyc's multi_file output is a C file a module); the objects are linked in the sources' order."""

    def build_extension(self, ext: Extension) -> None:
        compile_serially = self.compiler.compile

        def compile_parallel(sources: list[str], *args: object, **kwargs: object) -> list[str]:
            by_size = sorted(sources, key=os.path.getsize, reverse=True)
            with ThreadPoolExecutor(os.cpu_count() or 1) as pool:
                objects = pool.map(lambda src: compile_serially([src], *args, **kwargs), by_size)
                made = dict(zip(by_size, objects, strict=True))
            return [obj for src in sources for obj in made[src]]

        self.compiler.compile = compile_parallel
        try:
            super().build_extension(ext)
        finally:
            del self.compiler.compile


setup(
    cmdclass={"build_ext": ParallelBuildExt},
    name=package_name,
    version="0.1.0",
    packages=[package_name] + [f"{package_name}.{room}" for room in ROOMS],
    # the scenarios and the paper's arm are package data (the core finds them beside its modules, without
    # ament), and also installed in share/ for whoever looks for them there
    package_data={package_name: ["py.typed", "scenarios/*.yaml", "scenarios/*.urdf"]},
    ext_modules=ext_modules,
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/scenarios", glob(f"{package_name}/scenarios/*")),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="spfp developers",
    maintainer_email="dev@spfp.invalid",
    description="ROS-free core library of spfp (synchronized path following).",
    license="Apache-2.0",
)
