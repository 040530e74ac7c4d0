"""The path following output (5) of a point y near a curve: pi = varpi(y) and alpha = s(y).

The paper leaves the implicit representation s: R^p -> R^(p-1) of Assumption 1 open. Ours: the
coordinates of y - sigma(varpi(y)) in the curve's smooth periodic normal frame (curve.normal_frame),
s_i(y) = <N_i(varpi(y)), y - sigma(varpi(y))>. In 2-D it is the signed lateral distance l of (8);
in 3-D |s(y)| is the distance to the curve. With r = y - sigma(varpi), T = sigma', D = 1 - <T', r>:

    grad varpi = T / D =: g
    Hess varpi = (T' T^T + T T'^T) / D^2 + <T'', r> T T^T / D^3
    grad s_i   = N_i + <N_i', r> g
    Hess s_i   = N_i' g^T + g N_i'^T + (<N_i'', r> - <T, N_i'>) g g^T + <N_i', r> Hess varpi

Controllers only need the quadratic forms ydot^T Hess ydot (the drift of the second derivatives,
L_f^2 of the outputs), which `path_output` returns without forming the matrices; `output_hessians`
gives the full matrices (tests check both against finite differences).
"""

from __future__ import annotations

import numpy as np

from ..errors import ProjectionError
from ..records import record_eq, record_repr
from .curve import ClosedCurve, Projection
from .vec import axpy, dot, scale

PATHOUTPUT_FIELDS = ("proj", "s", "grad_pi", "ds", "pi_dot", "s_dot", "pi_quad", "s_quad")


class PathOutput:
    """varpi(y), s(y), their gradients, and their second derivatives along a velocity ydot.

    proj: the projection (proj.s = varpi(y) [m]); s: p-1 values [m]; grad_pi: p; ds: p-1 rows of p;
    pi_dot = <grad varpi, ydot> [m/s]; s_dot: p-1 [m/s];
    pi_quad = ydot^T Hess varpi ydot, s_quad: ydot^T Hess s_i ydot [m/s^2]. With these,
    d^2/dt^2 varpi(y(t)) = <grad varpi, yddot> + pi_quad, and likewise for s.
    """

    __slots__ = ("ds", "grad_pi", "pi_dot", "pi_quad", "proj", "s", "s_dot", "s_quad")

    def __init__(
        self,
        proj: Projection,
        s: list[float],
        grad_pi: list[float],
        ds: list[list[float]],
        pi_dot: float,
        s_dot: list[float],
        pi_quad: float,
        s_quad: list[float],
    ) -> None:
        self.proj = proj
        self.s = s
        self.grad_pi = grad_pi
        self.ds = ds
        self.pi_dot = pi_dot
        self.s_dot = s_dot
        self.pi_quad = pi_quad
        self.s_quad = s_quad

    def __repr__(self) -> str:
        return record_repr(self, PATHOUTPUT_FIELDS)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, PathOutput) and record_eq(self, other, PATHOUTPUT_FIELDS)


def _denominator(curve: ClosedCurve, pr: Projection) -> float:
    d = 1.0 - dot(pr.jet[2], pr.r)
    if d <= 0.0:
        raise ProjectionError(f"{curve.name}: point is at or beyond the centre of curvature (D = {d:.3g})")
    return d


def path_output(curve: ClosedCurve, y: list[float], ydot: list[float], warm_lam: float | None = None) -> PathOutput:
    """Path following output (5) at y with the ingredients of its first two time derivatives."""
    pr = curve.project(y, warm_lam)
    t, t1, t2 = pr.jet[1], pr.jet[2], pr.jet[3]
    r = pr.r
    d = _denominator(curve, pr)
    g = scale(1.0 / d, t)
    ns, n1s, n2s = curve.normal_frame(pr.jet)
    gy = dot(g, ydot)
    ty = dot(t, ydot)
    pi_quad = (2.0 * dot(t1, ydot) * ty + dot(t2, r) * ty * ty / d) / (d * d)
    s, ds, s_dot, s_quad = [], [], [], []
    for n, n1, n2 in zip(ns, n1s, n2s):
        n1r = dot(n1, r)
        row = axpy(n1r, g, n)
        s.append(dot(n, r))
        ds.append(row)
        s_dot.append(dot(row, ydot))
        s_quad.append(2.0 * dot(n1, ydot) * gy + (dot(n2, r) - dot(n1, t)) * gy * gy + n1r * pi_quad)
    return PathOutput(pr, s, g, ds, gy, s_dot, pi_quad, s_quad)


def output_hessians(curve: ClosedCurve, pr: Projection) -> tuple[np.ndarray, np.ndarray]:
    """(Hess varpi (p, p), Hess s (p-1, p, p)) at a projection, as numpy matrices."""
    t, t1, t2 = [np.array(v) for v in pr.jet[1:]]
    r = np.array(pr.r)
    d = _denominator(curve, pr)
    g = t / d
    frame = [np.array(f) for f in curve.normal_frame(pr.jet)]
    n1 = frame[1]
    hp = (np.outer(t1, t) + np.outer(t, t1)) / (d * d) + float(t2 @ r) * np.outer(t, t) / d**3
    n1r, n2r, tn1 = n1 @ r, frame[2] @ r, n1 @ t
    gg = np.outer(g, g)
    hs = np.array(
        [np.outer(n1[i], g) + np.outer(g, n1[i]) + (n2r[i] - tn1[i]) * gg + n1r[i] * hp for i in range(len(n1r))]
    )
    return hp, hs
