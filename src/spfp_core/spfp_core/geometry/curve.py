"""Smooth closed curves parameterized by arc length (Section II), with the projection varpi of (4).

`ClosedCurve` wraps any `ParametricCurve` c(lam): it builds the exact arc-length map, gives the unit-speed
curve sigma(s) = c(lam(s)) with derivatives up to third order, the projection varpi(y) (warm-started
Newton with a global fallback), the radius of the tube where varpi is well defined, tangent angle and
signed curvature (2-D) and a smooth periodic normal frame (2-D and 3-D). Units: metres.
Vectors on the per-step paths are lists of floats (see vec.py); `sample` returns numpy arrays.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ..errors import ConfigError, ProjectionError
from ..records import record_eq, record_repr
from .arclength import ArcLengthMap
from .parametric import Jet, ParametricCurve
from .vec import axpy, comb2, comb3, cross, dot, scale, sub

_TWO_PI = 2.0 * math.pi


PROJECTION_FIELDS = ("s", "lam", "jet", "r", "distance")


class Projection:
    """Result of the projection (4) of a point y onto a curve.

    s: arc length of the closest point, in [0, L) [m]; lam: its raw parameter; jet: sigma, sigma',
    sigma'', sigma''' at s (lists); r = y - sigma(s) [m]; distance = |r| [m].
    """

    __slots__ = ("distance", "jet", "lam", "r", "s")

    def __init__(self, s: float, lam: float, jet: Jet, r: list[float], distance: float) -> None:
        self.s = s
        self.lam = lam
        self.jet = jet
        self.r = r
        self.distance = distance

    def __repr__(self) -> str:
        return record_repr(self, PROJECTION_FIELDS)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Projection) and record_eq(self, other, PROJECTION_FIELDS)


class WarmStart:
    """Warm start of a projection that is repeated every control period: the last two answers,
    extrapolated linearly in the raw parameter (Newton then converges in one or two steps)."""

    def __init__(self) -> None:
        self.last: float | None = None
        self.rate = 0.0

    def guess(self) -> float | None:
        return None if self.last is None else self.last + self.rate

    def update(self, lam: float) -> None:
        self.rate = 0.0 if self.last is None else math.remainder(lam - self.last, _TWO_PI)
        self.last = lam


def unit_speed_jet(d: Jet) -> Jet:
    """Chain rule from derivatives in lam, d = (c, c', c'', c'''), to derivatives in arc length s.

    With g = |c'|, lam' = 1/g, lam'' = -g_lam / g^3, lam''' = (3 g_lam^2 / g^4 - g_lam_lam / g^3) / g:
    sigma' = c' lam', sigma'' = c'' lam'^2 + c' lam'', sigma''' = c''' lam'^3 + 3 c'' lam' lam'' + c' lam'''.
    """
    c0, c1, c2, c3 = d
    g = math.sqrt(dot(c1, c1))
    gl = dot(c1, c2) / g
    gll = (dot(c2, c2) + dot(c1, c3) - gl * gl) / g
    l1 = 1.0 / g
    l2 = -gl * l1**3
    l3 = (3.0 * gl * gl * l1**4 - gll * l1**3) * l1
    return (c0, scale(l1, c1), comb2(l1 * l1, c2, l2, c1), comb3(l1**3, c3, 3.0 * l1 * l2, c2, l3, c1))


class ClosedCurve:
    """A simple, regular, closed curve C with unit-speed parameterization sigma: R -> R^dim (dim 2 or 3)."""

    def __init__(self, param: ParametricCurve, name: str = "curve", grid: int = 1024) -> None:
        self.name = name
        self.param = param
        self.dim = int(param.dim)
        if self.dim not in (2, 3):
            raise ConfigError(name, f"curves must be 2-D or 3-D, not {self.dim}-D")
        self._arc = ArcLengthMap(lambda lam: math.sqrt(dot(param.derivatives(lam)[1], param.derivatives(lam)[1])))
        self.length = self._arc.length
        self._grid_lam = _TWO_PI * np.arange(grid) / grid
        jets = [unit_speed_jet(param.derivatives(float(x))) for x in self._grid_lam]
        self._grid_pts = np.array([j[0] for j in jets])
        self._grid_s = np.array([self._arc(float(x)) for x in self._grid_lam])
        tangents = np.array([j[1] for j in jets])
        self.max_curvature = float(np.max([math.sqrt(dot(j[2], j[2])) for j in jets]))
        self.tube_radius = self._tube_radius()
        self._axis = self._choose_frame_axis(tangents) if self.dim == 3 else None

    # --- arc length -------------------------------------------------------------------------------
    def arclength(self, lam: float) -> float:
        """Arc length s in [0, L) of the raw parameter lam."""
        return self._arc(lam % _TWO_PI) % self.length

    def param_at(self, s: float) -> float:
        """Raw parameter lam in [0, 2 pi) of the point at arc length s."""
        return self._arc.inverse(s)

    def jet(self, s: float) -> Jet:
        """sigma(s) and its first three arc-length derivatives."""
        return unit_speed_jet(self.param.derivatives(self.param_at(s)))

    def point(self, s: float) -> list[float]:
        """sigma(s) [m]."""
        return self.param.derivatives(self.param_at(s))[0]

    def sample(self, n: int = 400) -> np.ndarray:
        """(n + 1, dim) points along the closed curve, first = last (for plots)."""
        return np.array([self.param.derivatives(float(x))[0] for x in _TWO_PI * np.arange(n + 1) / n])

    # --- projection (4) ---------------------------------------------------------------------------
    def project(self, y: list[float], warm_lam: float | None = None) -> Projection:
        """varpi(y) of (4): the closest point of the curve to y.

        Newton on f(lam) = |y - c(lam)|^2 / 2 from `warm_lam` (the previous answer); if there is none,
        or Newton does not converge inside the tube, a global search over a grid seeds it. Within the
        tube (radius <= the reach of the curve) the closest point is the only critical point of f, so
        an answer inside the tube is the global one. Raises ProjectionError outside the tube.
        """
        if len(y) != self.dim or not all(map(math.isfinite, y)):
            raise ProjectionError(f"{self.name}: cannot project {list(y)!r}: need a finite {self.dim}-vector")
        if warm_lam is not None:
            found = self._newton(y, warm_lam)
            if found is not None:
                return found
        return self.project_global(y)

    def project_global(self, y: list[float]) -> Projection:
        """varpi(y) by a global search over the grid, refined by Newton (no warm start)."""
        i = int(np.argmin(np.sum((self._grid_pts - np.asarray(y, dtype=float)) ** 2, axis=1)))
        found = self._newton(y, float(self._grid_lam[i]))
        if found is None:
            dist = float(np.linalg.norm(self._grid_pts[i] - np.asarray(y, dtype=float)))
            raise ProjectionError(
                f"{self.name}: point {list(y)} is {dist:.6g} m from the curve, outside the tube of "
                f"radius {self.tube_radius:.6g} m where the projection (4) is well defined"
            )
        return found

    def _newton_raw(
        self, y: list[float], lam: float, max_iter: int = 30
    ) -> tuple[float, Jet, list[float], float] | None:
        """(lam in [0, 2 pi), c's jet, r, |r|) of the critical point Newton reaches from lam, if in the tube."""
        derivatives = self.param.derivatives
        for _ in range(max_iter):
            d = derivatives(lam)
            r = sub(y, d[0])
            fpp = dot(d[1], d[1]) - dot(r, d[2])
            if fpp <= 0.0:
                return None
            step = -dot(r, d[1]) / fpp
            if abs(step) < 1e-12:
                break
            lam -= step
            if abs(step) < 1e-7:  # quadratic convergence: the next step would be below 1e-13
                d = derivatives(lam)
                r = sub(y, d[0])
                break
        else:
            return None
        dist = math.sqrt(dot(r, r))
        if dist >= self.tube_radius:
            return None
        return lam % _TWO_PI, d, r, dist

    def _newton(self, y: list[float], lam: float) -> Projection | None:
        found = self._newton_raw(y, lam)
        if found is None:
            return None
        lam, d, r, dist = found
        return Projection(self._arc(lam) % self.length, lam, unit_speed_jet(d), r, dist)

    def distances(self, points: np.ndarray) -> np.ndarray:
        """|y - varpi(y)| [m] of each row y of `points`, a trajectory: each Newton starts from the previous
        answer (the same numbers as `project` row by row). ProjectionError for a row outside the tube."""
        out = np.empty(len(points))
        lam: float | None = None
        for i, y in enumerate(np.asarray(points, dtype=float).tolist()):
            found = self._newton_raw(y, lam) if lam is not None else None
            if found is None:
                pr = self.project(y)
                lam, dist = pr.lam, pr.distance
            else:
                lam, dist = found[0], found[3]
            out[i] = dist
        return out

    # --- geometry ---------------------------------------------------------------------------------
    def _tube_radius(self) -> float:
        """Radius of a tube in which varpi is unique and smooth: the reach of the curve,
        min(1 / max curvature, half the bottleneck distance), with a 5 % margin."""
        pts, s = self._grid_pts, self._grid_s
        ds = np.abs(s[:, None] - s[None, :])
        ds = np.minimum(ds, self.length - ds)
        far = ds > math.pi / self.max_curvature
        dist = np.sqrt(np.sum((pts[:, None, :] - pts[None, :, :]) ** 2, axis=2))
        bottleneck = float(np.min(dist[far])) if np.any(far) else math.inf
        return 0.95 * min(1.0 / self.max_curvature, 0.5 * bottleneck)

    @staticmethod
    def _choose_frame_axis(tangents: np.ndarray) -> list[float]:
        """A fixed unit vector a as far as possible from every tangent (max over a of min |a x T|)."""
        cands = [np.linalg.svd(tangents)[2][-1]]  # normal of the best-fit plane of the tangents
        for th in np.linspace(0.0, math.pi, 13):
            for ph in np.linspace(0.0, 2.0 * math.pi, 24, endpoint=False):
                cands.append(np.array([math.sin(th) * math.cos(ph), math.sin(th) * math.sin(ph), math.cos(th)]))
        best = max(cands, key=lambda a: float(np.min(1.0 - (tangents @ a) ** 2)))
        if float(np.max(np.abs(tangents @ best))) > 0.98:
            raise ConfigError("curve", "no smooth normal frame: the tangent sweeps every direction")
        return (best / np.linalg.norm(best)).tolist()

    def normal_frame(self, jet: Jet) -> tuple[list[list[float]], list[list[float]], list[list[float]]]:
        """Normals N_i (i < dim - 1) and their arc-length derivatives N_i', N_i'' at a jet.

        2-D: N = R_{pi/2} sigma' (a quarter turn counter-clockwise). 3-D: N1 = the normalized
        projection of a fixed axis a onto the normal plane, N2 = sigma' x N1; smooth and periodic because
        a is never tangent to the curve (checked at construction).
        """
        t, t1, t2 = jet[1], jet[2], jet[3]
        if self.dim == 2:
            return [[-t[1], t[0]]], [[-t1[1], t1[0]]], [[-t2[1], t2[0]]]
        a = self._axis
        assert a is not None  # 3-D: chosen at construction
        at, at1, at2 = dot(a, t), dot(a, t1), dot(a, t2)
        u = axpy(-at, t, a)
        u1 = comb2(-at1, t, -at, t1)
        u2 = comb3(-at2, t, -2.0 * at1, t1, -at, t2)
        rho = math.sqrt(dot(u, u))
        n = scale(1.0 / rho, u)
        rho1 = dot(n, u1)
        n1 = scale(1.0 / rho, axpy(-rho1, n, u1))
        rho2 = dot(n1, u1) + dot(n, u2)
        n2 = scale(1.0 / rho, comb3(1.0, u2, -rho2, n, -2.0 * rho1, n1))
        m = cross(t, n)
        m1 = [x + y for x, y in zip(cross(t1, n), cross(t, n1))]
        m2 = [x + 2.0 * y + z for x, y, z in zip(cross(t2, n), cross(t1, n1), cross(t, n2))]
        return [n, m], [n1, m1], [n2, m2]

    # --- 2-D quantities ---------------------------------------------------------------------------
    @staticmethod
    def tangent_angle(jet: Jet) -> float:
        """varphi: angle of the tangent sigma' in (-pi, pi] (2-D curves) [rad]."""
        return math.atan2(jet[1][1], jet[1][0])

    @staticmethod
    def curvature(jet: Jet) -> tuple[float, float]:
        """Signed curvature kappa = sigma' x sigma'' [1/m] and d(kappa)/ds = sigma' x sigma''' [1/m^2]."""
        t, t1, t2 = jet[1], jet[2], jet[3]
        return t[0] * t1[1] - t[1] * t1[0], t[0] * t2[1] - t[1] * t2[0]


@lru_cache(maxsize=16)
def closed_curve(param: ParametricCurve, name: str = "curve") -> ClosedCurve:
    """The ClosedCurve of a (hashable, immutable) parameterization, built once: its construction (arc-length
    table, grid, reach) takes a few tenths of a second, and a ClosedCurve holds no per-use state."""
    return ClosedCurve(param, name)
