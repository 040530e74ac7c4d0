"""Where a URDF named in a scenario is: a path, or a ROS package URI `package://<package>/<path>`.

A package is looked up, in this order, in the share/ folders of the Python environment's cmeel prefix (where
PyPI's robot packages, example-robot-data among them, install: `<site-packages>/cmeel.prefix/share/<package>`)
and of every prefix on AMENT_PREFIX_PATH (a ROS 2 workspace or install: `<prefix>/share/<package>`). Nothing is
downloaded; a package not found is an error naming the places looked in."""

from __future__ import annotations

import os
import sys
from pathlib import Path

from ...errors import ConfigError

SCHEME = "package://"


def share_folders() -> list[Path]:
    """The share/ folders a package is looked for in, in order."""
    out = [Path(p) / "cmeel.prefix" / "share" for p in sys.path if p]
    out += [Path(p) / "share" for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    return [p for p in dict.fromkeys(out) if p.is_dir()]


def resolve_urdf(name: str, where: str = "manipulator.urdf") -> Path:
    """The file `name` names: a package URI resolved as the module's docstring says, or a path."""
    if not name.startswith(SCHEME):
        return Path(name)
    package, _, rest = name[len(SCHEME) :].partition("/")
    if not package or not rest:
        raise ConfigError(where, f"{name!r} is not package://<package>/<path>")
    folders = share_folders()
    for share in folders:
        if (share / package).is_dir():
            return share / package / rest
    looked = ", ".join(str(f) for f in folders) or "no share/ folder at all"
    raise ConfigError(where, f"package {package!r} of {name!r} not found (looked in {looked})")
