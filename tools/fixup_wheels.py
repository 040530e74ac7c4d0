"""Repair the ROS 2 Jazzy PyPI wheels inside a venv (TOOLCHAIN.md, defects 1-3). Idempotent.

The exported CMake targets of every message package hard-code the wheel build machine's Python and
numpy include directories. They are rewritten to this interpreter's, inside the venv only, so that
`colcon build` of an interface package (rosidl) can generate. Defects 1 and 2 (missing Python and
CMake dependencies) are handled by requirements.txt, which lists those wheels explicitly.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

BUILD_PYTHON_INCLUDE = "/opt/python/cp311-cp311/include/python3.11"
BUILD_NUMPY_INCLUDE = "/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include"


def venv_include_dirs(venv: Path) -> tuple[str, str]:
    """Return (python include dir, numpy include dir) of the venv's interpreter."""
    code = "import sysconfig, numpy; print(sysconfig.get_paths()['include']); print(numpy.get_include())"
    out = subprocess.run(
        [str(venv / "bin" / "python"), "-c", code], check=True, capture_output=True, text=True
    ).stdout.split("\n")
    return out[0].strip(), out[1].strip()


def fix_exported_targets(venv: Path) -> int:
    """Rewrite the hard-coded include paths; return how many files changed."""
    py_inc, np_inc = venv_include_dirs(venv)
    for path in (py_inc, np_inc):
        if not Path(path).is_dir():
            raise SystemExit(f"fixup_wheels: include directory {path} does not exist")
    changed = 0
    for cmake in sorted((venv / "share").glob("*/cmake/*.cmake")):
        text = cmake.read_text()
        if BUILD_PYTHON_INCLUDE not in text and BUILD_NUMPY_INCLUDE not in text:
            continue
        cmake.write_text(text.replace(BUILD_NUMPY_INCLUDE, np_inc).replace(BUILD_PYTHON_INCLUDE, py_inc))
        changed += 1
    return changed


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print("usage: fixup_wheels.py VENV", file=sys.stderr)
        return 2
    venv = Path(argv[1]).resolve()
    # a line of the set-up's log (stderr, as ./spfp's own), never among a command's results on stdout
    print(f"[spfp] fixup_wheels: rewrote include paths in {fix_exported_targets(venv)} CMake file(s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
