"""User-defined closed paths: a periodic quintic B-spline through waypoints, 2-D (unicycle) or 3-D (arm).

Behind the same interface as the paper's curves (parametric.ParametricCurve: c(lam) and its first three
derivatives, lam in [0, 2 pi)), so ClosedCurve gives it arc length, the projection (4), curvature and the
smooth periodic normal frame like any other curve. Quintic so that the jet the controllers use, up to
sigma''' (the unicycle's dkappa/ds, the arm's Hessians of s), is continuous: the spline is C^4.

Waypoint i sits at u = i of the uniform parameter u = N lam / (2 pi). On segment [i, i + 1), with
t = u - i, c(u) = sum_j B_j(t) P_{i-2+j}, j = 0..5, for the control points P and the uniform quintic basis
B(t) = [1 t .. t^5] M / 120; interpolation asks c(i) = (P_{i-2} + 26 P_{i-1} + 66 P_i + 26 P_{i+1} + P_{i+2})
/ 120 = p_i, a circulant, diagonally dominant system (66 > 54), so one solve per axis. Each segment is then
stored as its polynomial coefficients, and c, c', c'', c''' are Horner evaluations.

Checks that need no curve geometry (count, finite, dimension, repeated waypoints) are here; those that do
(a crossing, curvature too tight for the tube, the arm's reach and singularities) are in scenario.py and
name the waypoint nearest to the trouble.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError
from .parametric import Jet

_M = (
    np.array(
        [
            [1, 26, 66, 26, 1, 0],
            [-5, -50, 0, 50, 5, 0],
            [10, 20, -60, 20, 10, 0],
            [-10, 20, 0, -20, 10, 0],
            [5, -20, 30, -20, 5, 0],
            [-1, 5, -10, 10, -5, 1],
        ],
        dtype=float,
    )
    / 120.0
)  # rows: powers t^0..t^5; columns: P_{i-2}..P_{i+3}
_KNOT = (1.0 / 120.0, 26.0 / 120.0, 66.0 / 120.0, 26.0 / 120.0, 1.0 / 120.0)  # B_j at t = 0 for P_{i-2}..P_{i+2}
MIN_WAYPOINTS = 4


def check_waypoints(name: str, waypoints: object, dim: int) -> tuple[tuple[float, ...], ...]:
    """The waypoints as tuples, or ConfigError naming the first bad one."""
    if not isinstance(waypoints, list | tuple):
        raise ConfigError(name, f"must be a list of {dim}-D points [m]")
    if len(waypoints) < MIN_WAYPOINTS:
        raise ConfigError(name, f"a closed spline needs at least {MIN_WAYPOINTS} waypoints, got {len(waypoints)}")
    out = []
    for i, p in enumerate(waypoints):
        if (
            not isinstance(p, list | tuple)
            or len(p) != dim
            or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in p)
            or not all(math.isfinite(v) for v in p)
        ):
            raise ConfigError(f"{name}[{i}]", f"must be {dim} finite numbers [m], got {p!r}")
        out.append(tuple(float(v) for v in p))
    for i, p in enumerate(out):
        q = out[(i + 1) % len(out)]
        if math.dist(p, q) < 1e-6:
            raise ConfigError(
                f"{name}[{(i + 1) % len(out)}]",
                f"repeats waypoint {i} ({list(p)}): a closed path needs distinct consecutive points",
            )
    return tuple(out)


@dataclass(frozen=True)
class PeriodicSpline:
    """The closed C^4 spline through `waypoints` (in order, the last joined to the first) [m]."""

    waypoints: tuple[tuple[float, ...], ...]
    _coef: tuple = field(init=False, repr=False, compare=False)  # per segment, per axis: a0..a5 of t

    def __post_init__(self) -> None:
        p = np.array(self.waypoints, dtype=float)
        n = len(p)
        a = np.zeros((n, n))
        for i in range(n):
            for j, w in zip(range(-2, 3), _KNOT, strict=True):
                a[i, (i + j) % n] += w
        ctrl = np.linalg.solve(a, p)  # (n, dim)
        coef = []
        for i in range(n):
            window = ctrl[[(i - 2 + j) % n for j in range(6)]]  # (6, dim)
            poly = _M @ window  # (6 powers, dim)
            coef.append(tuple(tuple(poly[:, d].tolist()) for d in range(p.shape[1])))
        object.__setattr__(self, "_coef", tuple(coef))

    @property
    def dim(self) -> int:
        return len(self.waypoints[0])

    def waypoint_at(self, lam: float) -> int:
        """The index of the waypoint nearest (in the parameter) to c(lam)."""
        n = len(self.waypoints)
        return int(round((lam % (2.0 * math.pi)) * n / (2.0 * math.pi))) % n

    def derivatives(self, lam: float) -> Jet:
        n = len(self.waypoints)
        k = n / (2.0 * math.pi)  # du / dlam
        u = (lam % (2.0 * math.pi)) * k
        i = min(int(u), n - 1)
        t = u - i
        k2, k3 = k * k, k * k * k
        c, d1, d2, d3 = [], [], [], []
        for a0, a1, a2, a3, a4, a5 in self._coef[i]:
            c.append(a0 + t * (a1 + t * (a2 + t * (a3 + t * (a4 + t * a5)))))
            d1.append(k * (a1 + t * (2.0 * a2 + t * (3.0 * a3 + t * (4.0 * a4 + t * 5.0 * a5)))))
            d2.append(k2 * (2.0 * a2 + t * (6.0 * a3 + t * (12.0 * a4 + t * 20.0 * a5))))
            d3.append(k3 * (6.0 * a3 + t * (24.0 * a4 + t * 60.0 * a5)))
        return c, d1, d2, d3
