"""The team's zero set G^-1(0) (docs/team-law.md): a point of it near a given one, the curve traced from
there, and the check that dG keeps its rank N - 1 along the whole curve, done before a constraint is used
(at load and on every switch). Where two edges' rows of dG become parallel, (19) asks for unbounded
commands (a 3-member layout with two turning points at once on one path of the tree: |u| of 1e3 m/s^2)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from .graph_law import GraphLaw

RANK_MARGIN = 1e-3  # dG's rows, each scaled to length 1: their smallest singular value must stay above this
MAX_TRACE_STEPS = 20_000  # the trace ends here if the curve has not closed


@dataclass(frozen=True)
class ZeroSetReport:
    """The trace of the zero set: whether it closed (came back to its start), the steps taken, the smallest
    singular value of dG with rows of length 1 along it (`sigma_min`, in (0, 1]; 1 for a pair), where
    (eta1 [m]) and, there, the two edges whose constraints are closest to dependent."""

    closed: bool
    steps: int
    sigma_min: float
    where: tuple[float, ...]
    edges: tuple[str, ...]


def _wrap(eta1: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    return np.mod(eta1, lengths)


def _apart(x: np.ndarray, y: np.ndarray, lengths: np.ndarray) -> float:
    """The distance of two points of the torus of path coordinates [m]."""
    d = np.abs(np.mod(x - y + 0.5 * lengths, lengths) - 0.5 * lengths)
    return float(np.linalg.norm(d))


def project(law: GraphLaw, eta1: tuple[float, ...], lengths: tuple[float, ...], tol: float = 1e-13) -> np.ndarray:
    """The point of G^-1(0) that Gauss-Newton's smallest steps reach from `eta1` (ConfigError naming the
    edges if it does not within 50 steps)."""
    x = np.array(eta1, dtype=float)
    ls = np.array(lengths, dtype=float)
    for _ in range(50):
        jets = law.jets(x)
        g = np.array([j.g for j in jets])
        if float(np.max(np.abs(g))) < tol:
            return _wrap(x, ls)
        jac = law.jacobian(jets)
        step, *_ = np.linalg.lstsq(jac * law.w_inv_sqrt, g, rcond=None)
        x = _wrap(x - step * law.w_inv_sqrt, ls)
    names = ", ".join(e.name for e in law.graph.edges)
    raise ConfigError("edges", f"no point of the team's zero set found near the start (edges {names})")


def trace(law: GraphLaw, start: np.ndarray, lengths: tuple[float, ...], step: float | None = None) -> ZeroSetReport:
    """Follow G^-1(0) from `start` (a point of it) forward along n by `step` [m in the metric] (None: 1/400 of
    the shortest path) with a Newton correction after each step, until it closes or MAX_TRACE_STEPS."""
    ls = np.array(lengths, dtype=float)
    h = step or float(ls.min()) / 400.0
    x = start.copy()
    n_ref: np.ndarray | None = None
    worst = (math.inf, tuple(x.tolist()), ("",))
    left = False
    for k in range(MAX_TRACE_STEPS):
        jets = law.jets(x)
        jac = law.jacobian(jets)
        n, _ = law.kernel(jac, n_ref)
        sigma, pair = _independence(law, jac)
        if sigma < worst[0]:
            worst = (sigma, tuple(x.tolist()), pair)
        away = _apart(x, start, ls)
        if left and away < 0.6 * h:
            return ZeroSetReport(True, k, worst[0], worst[1], worst[2])
        left = left or away > 3.0 * h
        n_ref = n
        x = x + h * n
        for _ in range(8):  # back onto G = 0, across the curve
            jets = law.jets(x)
            g = np.array([j.g for j in jets])
            if float(np.max(np.abs(g))) < 1e-13:
                break
            corr, *_ = np.linalg.lstsq(law.jacobian(jets) * law.w_inv_sqrt, g, rcond=None)
            x = x - corr * law.w_inv_sqrt
        x = _wrap(x, ls)
    return ZeroSetReport(False, MAX_TRACE_STEPS, worst[0], worst[1], worst[2])


def _independence(law: GraphLaw, jac: np.ndarray) -> tuple[float, tuple[str, ...]]:
    """dG's smallest singular value with each row scaled to length 1 (in the metric), and the two edges
    that weigh most in its left singular vector (the constraints closest to dependent)."""
    scaled = jac * law.w_inv_sqrt
    norms = np.linalg.norm(scaled, axis=1)
    edges = law.graph.edges
    if float(norms.min()) == 0.0:
        return 0.0, (edges[int(np.argmin(norms))].name,)
    u, sv, _ = np.linalg.svd(scaled / norms[:, None])
    if len(edges) == 1:
        return float(sv[-1]), (edges[0].name,)
    top = np.argsort(-np.abs(u[:, -1]))[:2]
    return float(sv[-1]), tuple(edges[int(i)].name for i in sorted(top))


def check_zero_set(
    law: GraphLaw, eta1: tuple[float, ...], lengths: tuple[float, ...], margin: float = RANK_MARGIN
) -> ZeroSetReport:
    """The trace from the zero set's point nearest `eta1`; ConfigError naming the edges if dG comes closer
    than `margin` to losing its rank anywhere on it (velocity constraints: nothing to trace, the report of
    the start)."""
    if law.graph.domain == "velocity":
        return ZeroSetReport(True, 0, 1.0, tuple(eta1), ())
    report = trace(law, project(law, eta1, lengths), lengths)
    if not report.sigma_min >= margin:
        where = ", ".join(f"{m} {x:.4g} m" for m, x in zip(law.graph.members, report.where))
        raise ConfigError(
            f"edges.{report.edges[0]}",
            f"with {' and '.join(report.edges)}, dG loses its rank on the team's zero set (smallest singular value "
            f"{report.sigma_min:.2g} of rows of length 1, below {margin:g}) at {where}: the law would ask for "
            "unbounded commands there",
        )
    return report
