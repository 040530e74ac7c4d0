"""Closed curves given by a periodic (not unit-speed) parameterization c(lam), lam in [0, 2 pi).

These are the raw curves of Section VII. `ClosedCurve` (curve.py) turns any of them into the unit-speed
curve sigma(s) of Section II. Units: metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

Jet = tuple[list[float], list[float], list[float], list[float]]


class ParametricCurve(Protocol):
    """A smooth closed curve c: R -> R^dim with period 2 pi in its parameter."""

    @property
    def dim(self) -> int:
        """Dimension of the output space (2 or 3)."""
        ...

    def derivatives(self, lam: float) -> Jet:
        """c(lam), c'(lam), c''(lam), c'''(lam) (derivatives in lam), each a list of dim floats."""
        ...


@dataclass(frozen=True)
class Ellipse:
    """C_a of Section VII: c(lam) = (a1 cos lam + a2, a3 sin lam + a4) [m]."""

    a1: float
    a2: float
    a3: float
    a4: float

    @property
    def dim(self) -> int:
        return 2

    def derivatives(self, lam: float) -> Jet:
        c, s = math.cos(lam), math.sin(lam)
        a1, a3 = self.a1, self.a3
        return ([a1 * c + self.a2, a3 * s + self.a4], [-a1 * s, a3 * c], [-a1 * c, -a3 * s], [a1 * s, -a3 * c])


@dataclass(frozen=True)
class Limacon:
    """C_b of Section VII, the limacon-like space curve [m]:

    c(lam) = ((b1 + b2 cos lam) cos lam + b5, (b1 + b2 cos lam) sin lam + b6, (b3 + b4 cos lam) cos lam + b7).
    """

    b1: float
    b2: float
    b3: float
    b4: float
    b5: float
    b6: float
    b7: float

    @property
    def dim(self) -> int:
        return 3

    def derivatives(self, lam: float) -> Jet:
        c, s = math.cos(lam), math.sin(lam)
        c2, s2 = math.cos(2.0 * lam), math.sin(2.0 * lam)
        b1, b2, b3, b4 = self.b1, self.b2, self.b3, self.b4
        # (b1 + b2 c) c = b1 c + b2/2 (1 + c2); (b1 + b2 c) s = b1 s + b2/2 s2
        return (
            [
                b1 * c + 0.5 * b2 * (1.0 + c2) + self.b5,
                b1 * s + 0.5 * b2 * s2 + self.b6,
                b3 * c + 0.5 * b4 * (1.0 + c2) + self.b7,
            ],
            [-b1 * s - b2 * s2, b1 * c + b2 * c2, -b3 * s - b4 * s2],
            [-b1 * c - 2.0 * b2 * c2, -b1 * s - 2.0 * b2 * s2, -b3 * c - 2.0 * b4 * c2],
            [b1 * s + 4.0 * b2 * s2, -b1 * c - 4.0 * b2 * c2, b3 * s + 4.0 * b4 * s2],
        )
