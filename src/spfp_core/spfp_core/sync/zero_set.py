"""The team's zero set G^-1(0) (docs/team-law.md): a point of it near a given one, the curve traced from
there, and the check that dG keeps its rank N - 1 along the whole curve, done before a constraint is used
(at load and on every switch). Where two edges' rows of dG become parallel, (19) asks for unbounded
commands (a 3-member layout with two turning points at once on one path of the tree: |u| of 1e3 m/s^2)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError
from .graph_law import GraphLaw

RANK_MARGIN = 1e-3  # dG's rows, each scaled to length 1: their smallest singular value must stay above this
MAX_TRACE_STEPS = 20_000  # the trace ends here if the curve has not closed


@dataclass(frozen=True)
class ZeroSetReport:
    """The trace of the zero set: whether it closed (came back to its start), the steps taken, the smallest
    singular value of dG with rows of length 1 along it (`sigma_min`, in (0, 1]; 1 for a pair; 0 where the
    trace crossed a point of rank < N - 1), where (eta1 [m]) and, there, the two edges whose constraints are
    closest to dependent; `points`, the points traced."""

    closed: bool
    steps: int
    sigma_min: float
    where: tuple[float, ...]
    edges: tuple[str, ...]
    points: tuple[tuple[float, ...], ...] = field(default=(), compare=False, repr=False)


def _wrap(eta1: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    return np.mod(eta1, lengths)


def _apart(x: np.ndarray, y: np.ndarray, lengths: np.ndarray, w: np.ndarray) -> float:
    """The distance of two points of the torus of path coordinates, in the speed metric [m]."""
    d = np.mod(x - y + 0.5 * lengths, lengths) - 0.5 * lengths
    return float(math.sqrt(float(np.dot(w * d, d))))


def project(
    law: GraphLaw, eta1: tuple[float, ...], lengths: tuple[float, ...], tol: float = 1e-13, near: str = "the start"
) -> np.ndarray:
    """A point of G^-1(0) near `eta1` (`near` says what it is): where Gauss-Newton's smallest steps (in the
    metric) lead from it (ConfigError naming the edges if they do not within 50 steps)."""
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
    raise ConfigError("edges", f"no point of the team's zero set found near {near} (edges {names})")


def _advance(law: GraphLaw, x: np.ndarray, n: np.ndarray, h: float, ls: np.ndarray) -> np.ndarray | None:
    """x moved by h along n, then back onto G = 0 across the curve (Newton, smallest steps); None if the
    correction does not converge (near a point where dG loses its rank)."""
    x = x + h * n
    for _ in range(8):
        jets = law.jets(x)
        g = np.array([j.g for j in jets])
        if float(np.max(np.abs(g))) < 1e-12:
            return _wrap(x, ls)
        corr, *_ = np.linalg.lstsq(law.jacobian(jets) * law.w_inv_sqrt, g, rcond=None)
        x = x - corr * law.w_inv_sqrt
    return None


def trace(law: GraphLaw, start: np.ndarray, lengths: tuple[float, ...], step: float | None = None) -> ZeroSetReport:
    """Follow G^-1(0) from `start` (a point of it) forward along n by `step` [m in the metric] (None: 1/400 of
    the shortest path) with a Newton correction after each step, until it closes or MAX_TRACE_STEPS, then
    again at 1/25 of the step around the smallest value seen. A point where dG loses its rank is found even
    between samples: there the cofactor vector of dG (the paper's R_{pi/2} grad G for a pair) passes through 0
    and turns against the continuous n (det [dG; n^T] changes sign). The trace follows the continuous n
    whatever the law's orientation (the paper's rotation turns with the cofactors and would hide the sign
    change)."""
    if law.orientation != "continuous":
        law = GraphLaw(law.graph, law.gains, tuple(law.w.tolist()), "continuous")
    ls = np.array(lengths, dtype=float)
    h = step or float(ls.min()) / 400.0
    x = start.copy()
    n_ref: np.ndarray | None = None
    sign = 0.0
    worst = (math.inf, tuple(x.tolist()), ("",), 0)
    points: list[tuple[float, ...]] = []
    left = False
    for k in range(MAX_TRACE_STEPS):
        jac = law.jacobian(law.jets(x))
        n, _ = law.kernel(jac, n_ref)
        sigma, pair = _independence(law, jac)
        side = math.copysign(1.0, float(np.linalg.det(np.vstack([jac, n]))))
        if sign and side != sign:  # crossed a point of lower rank since the last sample
            sigma = 0.0
        sign = side
        if sigma < worst[0]:
            worst = (sigma, tuple(x.tolist()), pair, k)
        points.append(tuple(x.tolist()))
        away = _apart(x, start, ls, law.w)
        if left and away < 0.6 * h:
            return _refined(law, ZeroSetReport(True, k, worst[0], worst[1], worst[2], tuple(points)), worst[3], h, ls)
        left = left or away > 3.0 * h
        n_ref = n
        moved = _advance(law, x, n, h, ls)
        if moved is None:
            return ZeroSetReport(False, k, 0.0, tuple(x.tolist()), pair, tuple(points))
        x = moved
    report = ZeroSetReport(False, MAX_TRACE_STEPS, worst[0], worst[1], worst[2], tuple(points))
    return _refined(law, report, worst[3], h, ls)


def _refined(law: GraphLaw, report: ZeroSetReport, at: int, h: float, ls: np.ndarray) -> ZeroSetReport:
    """The report with the smallest singular value sought again over the two steps around sample `at`."""
    if report.sigma_min == 0.0 or not report.points:
        return report
    x = np.array(report.points[max(at - 1, 0)])
    n_ref: np.ndarray | None = None
    best = (report.sigma_min, report.where, report.edges)
    for _ in range(50):
        jac = law.jacobian(law.jets(x))
        n, _ = law.kernel(jac, n_ref)
        sigma, pair = _independence(law, jac)
        if sigma < best[0]:
            best = (sigma, tuple(x.tolist()), pair)
        n_ref = n
        moved = _advance(law, x, n, h / 25.0, ls)
        if moved is None:
            return ZeroSetReport(report.closed, report.steps, 0.0, tuple(x.tolist()), pair, report.points)
        x = moved
    return ZeroSetReport(report.closed, report.steps, best[0], best[1], best[2], report.points)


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
    law: GraphLaw, seeds: list[tuple[float, ...]], lengths: tuple[float, ...], margin: float = RANK_MARGIN,
    near: str = "the start",
) -> ZeroSetReport:  # fmt: skip
    """The traces of the zero set from the points found near each seed (eta1 [m]; a seed that leads onto a
    curve already traced adds nothing): ConfigError naming the edges if dG comes closer than `margin` to
    losing its rank anywhere on them. The report is the worst of the traces, its points all of theirs,
    `closed` whether every trace closed (velocity constraints: nothing to trace)."""
    if law.graph.domain == "velocity":
        return ZeroSetReport(True, 0, 1.0, tuple(seeds[0]), ())
    ls = np.array(lengths, dtype=float)
    h = float(ls.min()) / 400.0
    reports: list[ZeroSetReport] = []
    for seed in seeds:
        start = project(law, seed, lengths, near=near)
        if any(_near_any(start, r.points, ls, law.w, 2.0 * h) for r in reports):
            continue
        reports.append(trace(law, start, lengths))
    report = min(reports, key=lambda r: r.sigma_min)
    if not report.sigma_min >= margin:
        where = ", ".join(f"{m} {x:.4g} m" for m, x in zip(law.graph.members, report.where))
        raise ConfigError(
            f"edges.{report.edges[0]}",
            f"with {' and '.join(report.edges)}, dG loses its rank on the team's zero set (smallest singular value "
            f"{report.sigma_min:.2g} of rows of length 1, below {margin:g}) at {where}: the law would ask for "
            "unbounded commands there",
        )
    points = tuple(p for r in reports for p in r.points)
    return ZeroSetReport(all(r.closed for r in reports), sum(r.steps for r in reports), report.sigma_min,
                         report.where, report.edges, points)  # fmt: skip


def _near_any(x: np.ndarray, points: tuple[tuple[float, ...], ...], ls: np.ndarray, w: np.ndarray, d: float) -> bool:
    if not points:
        return False
    diff = np.mod(np.array(points) - x + 0.5 * ls, ls) - 0.5 * ls
    return bool(np.min(np.sqrt(np.sum(w * diff * diff, axis=1))) < d)
