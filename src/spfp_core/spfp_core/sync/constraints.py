"""Synchronization constraints of Section VI: G(eta1_a, eta1_b) (position) or G(eta2_a, eta2_b) (velocity).

A new constraint is one new class with `evaluate` returning G, its gradient and its Hessian. Path
lengths L_a, L_b are given at construction. Units: eta1 [m], eta2 [m/s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from ..errors import ConfigError
from ..records import record_eq, record_repr

_TWO_PI = 2.0 * math.pi


JET2_FIELDS = ("g", "ga", "gb", "gaa", "gab", "gbb")


class Jet2:
    """G, dG = (G_a, G_b), Hess G = ((G_aa, G_ab), (G_ab, G_bb)) at one point."""

    __slots__ = ("g", "ga", "gaa", "gab", "gb", "gbb")

    def __init__(self, g: float, ga: float, gb: float, gaa: float, gab: float, gbb: float) -> None:
        self.g = g
        self.ga = ga
        self.gb = gb
        self.gaa = gaa
        self.gab = gab
        self.gbb = gbb

    def __repr__(self) -> str:
        return record_repr(self, JET2_FIELDS)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Jet2) and record_eq(self, other, JET2_FIELDS)


class Constraint(Protocol):
    """A synchronization constraint; `kind` is "position" or "velocity" in `domain`."""

    @property
    def kind(self) -> str: ...

    @property
    def domain(self) -> str: ...

    def evaluate(self, a: float, b: float) -> Jet2:
        """G and its derivatives at (a, b) = (eta1_a, eta1_b) or (eta2_a, eta2_b)."""
        ...


@dataclass(frozen=True)
class Periodic:
    """G1 of (16): sin(2 pi / L_b (eta1_b - c1 cos(2 pi eta1_a / L_a + c2))).

    The wraps [.]_{L_b} of (16) drop out because sin(2 pi x / L_b) has period L_b. c1 [m], c2 [rad].
    """

    la: float
    lb: float
    c1: float
    c2: float

    @property
    def kind(self) -> str:
        return "periodic"

    @property
    def domain(self) -> str:
        return "position"

    def evaluate(self, a: float, b: float) -> Jet2:
        wa, wb = _TWO_PI / self.la, _TWO_PI / self.lb
        ph = wa * a + self.c2
        f, fp, fpp = self.c1 * math.cos(ph), -self.c1 * wa * math.sin(ph), -self.c1 * wa * wa * math.cos(ph)
        arg = wb * (b - f)
        s, c = math.sin(arg), math.cos(arg)
        # G = sin(arg), arg_a = -wb f', arg_b = wb, arg_aa = -wb f''
        return Jet2(s, -wb * fp * c, wb * c, -wb * fpp * c - s * (wb * fp) ** 2, s * wb * wb * fp, -s * wb * wb)


@dataclass(frozen=True)
class Line:
    """G2 of (17): sin(2 pi (c1 eta1_a / L_a - c2 eta1_b / L_b)); c1, c2 dimensionless (commensurate)."""

    la: float
    lb: float
    c1: float
    c2: float

    @property
    def kind(self) -> str:
        return "line"

    @property
    def domain(self) -> str:
        return "position"

    def evaluate(self, a: float, b: float) -> Jet2:
        ka, kb = _TWO_PI * self.c1 / self.la, -_TWO_PI * self.c2 / self.lb
        arg = ka * a + kb * b
        s, c = math.sin(arg), math.cos(arg)
        return Jet2(s, ka * c, kb * c, -ka * ka * s, -ka * kb * s, -kb * kb * s)


@dataclass(frozen=True)
class Circle:
    """G3 of (18): (eta1_a - c1)^2 + (eta1_b - c2)^2 - r^2 [m^2]; c1, c2, r [m].

    Not smooth on the torus: admissible only while the circle lies inside (0, L_a) x (0, L_b).
    """

    la: float
    lb: float
    c1: float
    c2: float
    r: float

    @property
    def kind(self) -> str:
        return "circle"

    @property
    def domain(self) -> str:
        return "position"

    def __post_init__(self) -> None:
        if not self.r > 0.0:
            raise ConfigError("radius", f"must be > 0, got {self.r}")
        if not 2.0 * self.r < min(self.la, self.lb):  # no centre would do: the radius is what is wrong
            raise ConfigError(
                "radius",
                f"{self.r:g} m: a circle of diameter {2.0 * self.r:.6g} m does not fit in (0, L_a = {self.la:.6g}) x "
                f"(0, L_b = {self.lb:.6g}) (lengths are in metres)",
            )
        if not (self.c1 - self.r > 0.0 and self.c1 + self.r < self.la):
            raise ConfigError(
                "center",
                f"circle eta1_a in [{self.c1 - self.r:.6g}, {self.c1 + self.r:.6g}] leaves (0, L_a = {self.la:.6g})",
            )
        if not (self.c2 - self.r > 0.0 and self.c2 + self.r < self.lb):
            raise ConfigError(
                "center",
                f"circle eta1_b in [{self.c2 - self.r:.6g}, {self.c2 + self.r:.6g}] leaves (0, L_b = {self.lb:.6g})",
            )

    def evaluate(self, a: float, b: float) -> Jet2:
        da, db = a - self.c1, b - self.c2
        return Jet2(da * da + db * db - self.r * self.r, 2.0 * da, 2.0 * db, 2.0, 0.0, 2.0)


@dataclass(frozen=True)
class VelocityRatio:
    """A linear velocity constraint for (27): G(eta2_a, eta2_b) = g_a eta2_a + g_b eta2_b [m/s].

    With g_a = 1 / L_a, g_b = -1 / L_b both robots complete laps at the same rate (Remark VI.6).
    """

    ga: float
    gb: float

    @property
    def kind(self) -> str:
        return "velocity"

    @property
    def domain(self) -> str:
        return "velocity"

    def __post_init__(self) -> None:
        if self.ga == 0.0 or self.gb == 0.0:
            raise ConfigError("weights", f"both weights must be non-zero, got ({self.ga}, {self.gb})")

    def evaluate(self, a: float, b: float) -> Jet2:
        return Jet2(self.ga * a + self.gb * b, self.ga, self.gb, 0.0, 0.0, 0.0)
