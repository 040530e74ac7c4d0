"""Checks of a user's spline path that need its geometry, each naming the waypoint nearest the trouble:
the path crosses (2-D) or nearly touches (3-D) itself, or turns too tightly for the projection's tube.
Called by scenario.validate_geometry before anything moves; the arm's reach and singularities are checked
there for every curve, with the waypoint named for a spline."""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError
from .curve import ClosedCurve, unit_speed_jet
from .spline import PeriodicSpline

MIN_TUBE = 0.005  # [m] the projection (4) must be defined this far from the path at least
_GRID = 1024


def nearest_waypoint(spline: PeriodicSpline, point: np.ndarray) -> int:
    pts = np.asarray(spline.waypoints)
    return int(np.argmin(np.linalg.norm(pts - np.asarray(point), axis=1)))


def check_spline_geometry(curve: ClosedCurve, key: str, tube: float = MIN_TUBE) -> None:
    """ConfigError(key.waypoints[i], ...) if the path crosses itself, passes within 2 * tube of itself, or
    has a radius of curvature below `tube` [m]."""
    sp = curve.param
    if not isinstance(sp, PeriodicSpline):
        return
    lam = 2.0 * math.pi * np.arange(_GRID) / _GRID
    jets = [unit_speed_jet(sp.derivatives(float(x))) for x in lam]
    pts = np.array([j[0] for j in jets])
    kappa = np.array([math.sqrt(sum(v * v for v in j[2])) for j in jets])
    s = np.array([curve.arclength(float(x)) for x in lam])
    where = f"{key}.waypoints"
    if curve.dim == 2:
        crossing = _first_crossing(pts)
        if crossing is not None:
            i, j = (sp.waypoint_at(float(lam[c])) for c in crossing)
            raise ConfigError(f"{where}[{i}]", f"the path crosses itself (near waypoints {i} and {j})")
    # points far apart along the path (more than half a turn of the tightest bend) must stay apart
    ds = np.abs(s[:, None] - s[None, :])
    ds = np.minimum(ds, curve.length - ds)
    far = ds > max(math.pi / max(float(kappa.max()), 1e-9), 4.0 * tube)
    dist = np.sqrt(np.sum((pts[:, None, :] - pts[None, :, :]) ** 2, axis=2))
    dist[~far] = np.inf
    a, b = np.unravel_index(int(np.argmin(dist)), dist.shape)
    if dist[a, b] < 2.0 * tube:
        i, j = sp.waypoint_at(float(lam[a])), sp.waypoint_at(float(lam[b]))
        raise ConfigError(
            f"{where}[{i}]",
            f"the path passes within {dist[a, b] * 1e3:.3g} mm of itself (near waypoints {i} and {j}); "
            f"the projection needs {2e3 * tube:.3g} mm",
        )
    k = int(np.argmax(kappa))
    if 1.0 / kappa[k] < tube:
        i = sp.waypoint_at(float(lam[k]))
        raise ConfigError(
            f"{where}[{i}]",
            f"the path turns too tightly near waypoint {i}: radius of curvature {1e3 / kappa[k]:.3g} mm, "
            f"the projection's tube needs at least {tube * 1e3:.3g} mm (add or spread waypoints there)",
        )


def _first_crossing(pts: np.ndarray) -> tuple[int, int] | None:
    """Indices of two non-adjacent segments of the closed polyline `pts` that intersect, if any."""
    a, b = pts, np.roll(pts, -1, axis=0)
    n = len(pts)
    for i in range(n):
        p, r = a[i], b[i] - a[i]
        q, sv = a, b - a
        den = r[0] * sv[:, 1] - r[1] * sv[:, 0]
        qp = q - p
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (qp[:, 0] * sv[:, 1] - qp[:, 1] * sv[:, 0]) / den
            u = (qp[:, 0] * r[1] - qp[:, 1] * r[0]) / den
        hit = (np.abs(den) > 1e-18) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
        hit[[i, (i - 1) % n, (i + 1) % n]] = False
        js = np.flatnonzero(hit)
        if len(js):
            return i, int(js[0])
    return None
