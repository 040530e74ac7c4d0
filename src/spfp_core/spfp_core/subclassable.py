"""`mypyc_attr` for the base classes that interpreted code may subclass (team.robots.Robot, team.law.Law,
team.simulator.Listener): mypy_extensions' where it is installed (the compiled build needs it), else a
decorator that does nothing, so that the pure-Python sources need no package beyond numpy, yaml, pinocchio."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from mypy_extensions import mypyc_attr
else:
    try:
        from mypy_extensions import mypyc_attr
    except ImportError:

        def mypyc_attr(*_args: object, **_kwargs: object):  # noqa: ANN202
            return lambda cls: cls


__all__ = ["mypyc_attr"]
