"""The one registry of synchronization constraint kinds: their fields (names, sizes, units), the equation
of the paper each implements, and how one is built and checked. The scenario parser, the shared config of
the team (sync_config) and the nodes' parameters (spfp_ros.sync_params) all read it."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..errors import ConfigError
from .constraints import Circle, Constraint, Line, Periodic, VelocityRatio


@dataclass(frozen=True)
class Field:
    """A coefficient: `size` 0 is one number, n a vector of n numbers; `text` says what it is, with units."""

    name: str
    size: int
    text: str


def _line(la: float, lb: float, p: tuple[float, ...]) -> Constraint:
    if p[0] == 0.0 and p[1] == 0.0:
        raise ConfigError("c1", "c1 = c2 = 0 makes dG = 0 on G^-1(0)")
    return Line(la, lb, p[0], p[1])


def _periodic(la: float, lb: float, p: tuple[float, ...]) -> Constraint:
    return Periodic(la, lb, p[0], p[1])


def _circle(la: float, lb: float, p: tuple[float, ...]) -> Constraint:
    return Circle(la, lb, p[0], p[1], p[2])


def _velocity(la: float, lb: float, p: tuple[float, ...]) -> Constraint:
    return VelocityRatio(p[0], p[1])


@dataclass(frozen=True)
class Kind:
    name: str
    equation: str
    fields: tuple[Field, ...]
    make: Callable[[float, float, tuple[float, ...]], Constraint]

    @property
    def count(self) -> int:
        """How many numbers the kind's coefficients flatten to (SyncConfig.params)."""
        return sum(f.size or 1 for f in self.fields)

    def flatten(self, params: dict[str, Any]) -> tuple[float, ...]:
        """The coefficients by field name -> the flat tuple of SyncConfig.params, in the fields' order."""
        out: list[float] = []
        for f in self.fields:
            v = params[f.name]
            out += [float(x) for x in v] if f.size else [float(v)]
        return tuple(out)

    def build(self, name: str, la: float, lb: float, flat: tuple[float, ...]) -> Constraint:
        """The constraint `name` of this kind on paths of lengths la, lb [m]; ConfigError naming the field
        ("constraints.<name>.<field>") if it cannot be built."""
        where = f"constraints.{name}"
        if len(flat) != self.count or not all(isinstance(x, float | int) and math.isfinite(x) for x in flat):
            raise ConfigError(where, f"{self.name} needs {self.count} finite numbers, got {flat}")
        try:
            return self.make(la, lb, tuple(float(x) for x in flat))
        except ConfigError as err:
            raise ConfigError(f"{where}.{err.field}", err.message) from None


KINDS: dict[str, Kind] = {
    "line": Kind("line", "(17)", (Field("c1", 0, "c1 of (17) [-]"), Field("c2", 0, "c2 of (17) [-]")), _line),
    "periodic": Kind(
        "periodic", "(16)", (Field("c1", 0, "c1 of (16) [m]"), Field("c2", 0, "c2 of (16) [rad]")), _periodic
    ),
    "circle": Kind(
        "circle", "(18)", (Field("center", 2, "(c1, c2) of (18) [m]"), Field("radius", 0, "r of (18) [m]")), _circle
    ),
    "velocity": Kind(
        "velocity",
        "(27)",
        (Field("weights", 2, "(g_a, g_b) of the linear velocity constraint, (27) [1/s]"),),
        _velocity,
    ),
}


def kind(name: str, field: str = "constraint") -> Kind:
    """The registered kind `name`; ConfigError naming `field` otherwise."""
    k = KINDS.get(name)
    if k is None:
        raise ConfigError(field, f"unknown constraint type {name!r} (known: {sorted(KINDS)})")
    return k
