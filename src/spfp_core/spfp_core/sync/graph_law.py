"""The tangential law of a team of N members on a constraint graph (docs/team-law.md): (19) with dG's
pseudo-inverse, the velocity-profile loop (23)-(26) along the unit vector n of ker dG, and (27) summed over
the edges for velocity constraints. For N = 2 it is the paper's (19)/(26) and (27) (sync_control).

Every member evaluates the same law on the same (eta1, eta2) of all members and applies its own component.
The law keeps no state but where its iteration for dG's smallest singular value starts (which changes that
value by at most its tolerance): the caller passes the previous step's n (`n_ref`), along which the new n
is oriented, and keeps the n of the output for the next step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError, ControlError
from ..records import record_repr
from .constraints import Jet2
from .graph import TeamGraph
from .tangential import SyncGains, VelocityProfile
from .tree_solve import TreeSystem

TEAMOUTPUT_FIELDS = ("commands", "g", "e2", "e_v", "v_ref", "sigma_min", "scale", "n")
SIGMA_ITERATIONS = 4  # inverse iterations for dG's smallest singular value before numpy's eigenvectors
SIGMA_TOL = 1e-10  # ... stopped once two give M's smallest eigenvalue to this, relative


class TeamOutput:
    """The law's output: each member's tangential command [m/s^2] (`commands`, member order), each edge's
    G and dG/dt (`g`, `e2`, edge order; e = (G, dG/dt) of (20)), the speed error e_v [m/s] (24) along n,
    v(t) [m/s], the smallest singular value of dG in the speed metric (the pair's |dG|), the factor the
    bound scaled the commands by (1: not bounded), and n (unit in the metric; zeros for velocity edges)."""

    __slots__ = TEAMOUTPUT_FIELDS

    def __init__(
        self,
        commands: tuple[float, ...],
        g: tuple[float, ...],
        e2: tuple[float, ...],
        e_v: float,
        v_ref: float,
        sigma_min: float,
        scale: float,
        n: tuple[float, ...],
    ) -> None:
        self.commands, self.g, self.e2 = commands, g, e2
        self.e_v, self.v_ref, self.sigma_min, self.scale, self.n = e_v, v_ref, sigma_min, scale, n

    def __repr__(self) -> str:
        return record_repr(self, TEAMOUTPUT_FIELDS)


@dataclass(frozen=True)
class TeamGains:
    """K_e = (k_e1 [1/s^2], k_e2 [1/s]) of (19) for every edge, K_v [1/s] of (26), each member's K^v [1/s]
    of (27), and the bound on the tangential commands [m/s^2] (sync.tangential.bound_commands)."""

    ke: tuple[float, float]
    kv: float
    kvel: tuple[float, ...]
    max_accel: float

    @staticmethod
    def of_pair(g: SyncGains) -> TeamGains:
        """The pair's gains: (K_a^v, K_b^v) for members 0 and 1."""
        return TeamGains(g.ke, g.kv, g.kvel, g.max_accel)


def _metric(weights: tuple[float, ...] | None, n: int) -> np.ndarray:
    """The diagonal W of the speed metric <x, y>_W = sum_i w_i x_i y_i (None: the identity, the paper's)."""
    if weights is None:
        return np.ones(n)
    if len(weights) != n:
        raise ConfigError("speed_metric", f"needs one weight per member ({n}), got {len(weights)}")
    for w in weights:
        if isinstance(w, bool) or not isinstance(w, float | int) or not math.isfinite(w) or not w > 0.0:
            raise ConfigError("speed_metric", f"weights must be finite numbers > 0, got {w!r}")
    return np.array(weights, dtype=float)


ORIENTATIONS = ("continuous", "rotation")


class GraphLaw:
    """The law on `graph` with `gains` and the speed metric of `weights` (one per member, > 0; None: the
    identity). v(t) is the team's speed in that metric along its zero set: with the identity, the length of
    (eta2_1, ..., eta2_N), each member moving at about v / sqrt(N) (the pair's meaning); with weights 1 / N,
    the members' root-mean-square speed.

    `orientation` says which of the two unit vectors of ker dG is n. "continuous": forward at first (its
    components' sum > 0), then the one closest to the previous step's (`n_ref`), across switches too.
    "rotation": the paper's N / |dG| = R_{pi/2} grad G / |dG| and, for N members, its generalization (the
    cofactors of dG: det [dG; n^T] > 0), a function of the state alone, which runs a pair backwards on the
    odd zeros of (16) and (17). At the paper's switch to the circle the pair moves across the circle, n of
    either sign nearly perpendicular to the previous one: the two rules go round it in opposite directions
    (docs/team-law.md)."""

    def __init__(
        self, graph: TeamGraph, gains: TeamGains, weights: tuple[float, ...] | None = None,
        orientation: str = "continuous",
    ) -> None:  # fmt: skip
        n = len(graph.members)
        if graph.domain == "velocity" and len(gains.kvel) != n:
            raise ConfigError("sync_gains.kvel", f"needs one gain per member ({n}), got {len(gains.kvel)}")
        if orientation not in ORIENTATIONS:
            raise ConfigError("orientation", f"must be one of {', '.join(ORIENTATIONS)}, got {orientation!r}")
        self.graph, self.gains, self.size, self.orientation = graph, gains, n, orientation
        self.w = _metric(weights, n)
        self.w_inv = 1.0 / self.w
        self.w_inv_sqrt = np.sqrt(self.w_inv)
        self.ends = graph.ends()
        self.constraints = [e.constraint for e in graph.edges]
        self._wl = self.w.tolist()
        self._wl_inv = self.w_inv.tolist()
        self._system = TreeSystem(list(self.ends), self._wl_inv) if graph.domain == "position" else None
        self._eig: list[float] | None = None  # M's last eigenvector of its smallest eigenvalue (_sigma)

    def jets(self, eta: tuple[float, ...] | np.ndarray) -> list[Jet2]:
        """Each edge's G and its derivatives at the members' eta (eta1 for position edges, eta2 for velocity)."""
        return [c.evaluate(float(eta[a]), float(eta[b])) for c, (a, b) in zip(self.constraints, self.ends)]

    def jacobian(self, jets: list[Jet2]) -> np.ndarray:
        """dG: one row per edge, one column per member."""
        jac = np.zeros((len(jets), self.size))
        for row, (j, (a, b)) in enumerate(zip(jets, self.ends)):
            jac[row, a], jac[row, b] = j.ga, j.gb
        return jac

    def kernel(self, jac: np.ndarray, n_ref: tuple[float, ...] | np.ndarray | None) -> tuple[np.ndarray, float]:
        """(n, sigma_min): the unit vector of ker dG in the metric, oriented as `orientation` says (continuous:
        along `n_ref`, <n, n_ref>_W > 0, or without one forward), and dG's smallest singular value in the
        metric."""
        scaled = jac * self.w_inv_sqrt
        _, sv, vt = np.linalg.svd(scaled, full_matrices=True)
        n = vt[-1] * self.w_inv_sqrt
        if self.orientation == "rotation":
            flip = float(np.linalg.det(np.vstack([jac, n]))) < 0.0
        elif n_ref is not None:
            flip = float(np.dot(n * self.w, n_ref)) < 0.0
        else:
            total, top = float(n.sum()), float(np.max(np.abs(n)))
            first = float(n[np.flatnonzero(np.abs(n) > 1e-9 * top)[0]])  # ties: the first member that moves
            flip = total < 0.0 if abs(total) > 1e-9 * top else first < 0.0
        return (-n if flip else n), float(sv[-1]) if len(sv) else 0.0

    def evaluate(
        self,
        eta1: tuple[float, ...] | np.ndarray,
        eta2: tuple[float, ...] | np.ndarray,
        t: float,
        profile: VelocityProfile,
        n_ref: tuple[float, ...] | np.ndarray | None = None,
        given: dict[int, float] | None = None,
    ) -> TeamOutput:
        """The law at time t [s] from every member's (eta1 [m], eta2 [m/s]). `given`: members whose
        tangential motion the law does not command (a unicycle in its start-up law, a robot played from a
        bag) -> their acceleration along their paths [m/s^2] as far as it is known: the others then solve
        (20) alone (follow)."""
        if self.graph.domain == "velocity":
            return self._velocity(eta2)
        x2 = [float(v) for v in eta2]
        jets = self.jets(eta1)
        ends, w, size = self.ends, self._wl, self.size
        system = self._system
        assert system is not None
        smallest = system.factor([(j.ga, j.gb) for j in jets])  # M = dG W^-1 dG^T
        sigma = self._sigma(jets) if smallest > 0.0 else 0.0
        if not sigma > 1e-12 or not math.isfinite(sigma):
            raise ControlError(f"(19) undefined: dG of rank < {size - 1} at eta1 = {tuple(np.round(eta1, 6))}")
        n = self._kernel(jets, n_ref)
        k1, k2 = self.gains.ke
        g = [j.g for j in jets]
        e2 = [j.ga * x2[a] + j.gb * x2[b] for j, (a, b) in zip(jets, ends)]
        rhs, jdot_n = [], []
        for j, (a, b), ge, de in zip(jets, ends, g, e2):
            ha = j.gaa * x2[a] + j.gab * x2[b]  # (Hess G_e eta2)_a, _b
            hb = j.gab * x2[a] + j.gbb * x2[b]
            rhs.append(-(x2[a] * ha + x2[b] * hb) + k1 * ge + k2 * de)  # (20): d2G/dt2 = K_e1 G + K_e2 dG/dt
            jdot_n.append(n[a] * ha + n[b] * hb)  # (d/dt dG) n
        y, z = system.solve(rhs), system.solve(e2)
        v, vdot = profile.value(t)
        e_v = sum(wi * ni * xi for wi, ni, xi in zip(w, n, x2)) - v  # (24) in the metric
        q = -sum(a * b for a, b in zip(jdot_n, z))  # <n', eta2>_W, n' = -dG^+ (d/dt dG) n: the pair's Q of (25)
        v_s = vdot - q + self.gains.kv * e_v  # (26) along n: d e_v / dt = K_v e_v
        cmd = self._pinv_times(jets, y)  # (19): dG^+ w + n v_s
        cmd = [c + ni * v_s for c, ni in zip(cmd, n)]
        if given:
            jac = self.jacobian(jets)
            cmd = self._follow(jac, np.array(rhs), given, sigma, np.array(cmd)).tolist()
        return self._bounded(cmd, g, e2, e_v, v, sigma, n)

    def _pinv_times(self, jets: list[Jet2], y: list[float]) -> list[float]:
        """W^-1 dG^T y."""
        out = [0.0] * self.size
        for j, (a, b), ye in zip(jets, self.ends, y):
            out[a] += j.ga * ye
            out[b] += j.gb * ye
        return [o * wi for o, wi in zip(out, self._wl_inv)]

    def _sigma(self, jets: list[Jet2]) -> float:
        """dG's smallest singular value in the metric, M factored: for one edge |dG|; else the square root
        of M's smallest eigenvalue by inverse iteration with the tree's solve, started from the last
        evaluation's eigenvector (M moves little in a step), to SIGMA_TOL relative between two iterations,
        or, where it does not get there in SIGMA_ITERATIONS, from numpy's eigenvectors (whose smallest one
        starts the next evaluation)."""
        system = self._system
        assert system is not None
        if len(jets) == 1:
            return math.sqrt(system.d[0])
        n = len(jets)
        x = self._eig if self._eig is not None else [1.0 + k / n for k in range(n)]  # (no symmetry of a team)
        before = -1.0
        pivot = min(system.d)  # >= M's smallest eigenvalue (each pivot is a Schur complement's, interlaced)
        for _ in range(SIGMA_ITERATIONS):
            y = system.solve(x)
            norm = math.sqrt(sum(v * v for v in y))
            if not (norm > 0.0 and math.isfinite(norm)):
                break
            x = [v / norm for v in y]
            lam = self._rayleigh(jets, x)
            if abs(lam - before) <= SIGMA_TOL * lam and lam <= pivot * (1.0 + SIGMA_TOL):
                self._eig = x
                return math.sqrt(lam)
            before = lam
        jac = self.jacobian(jets)
        values, vectors = np.linalg.eigh((jac * self.w_inv) @ jac.T)
        self._eig = [float(v) for v in vectors[:, 0]]  # the next evaluation starts from it
        return math.sqrt(max(float(values[0]), 0.0))

    def _rayleigh(self, jets: list[Jet2], x: list[float]) -> float:
        """x^T M x = |dG^T x|^2 in W^-1, for a unit x (edge order)."""
        u = [0.0] * self.size
        for j, (a, b), xe in zip(jets, self.ends, x):
            u[a] += j.ga * xe
            u[b] += j.gb * xe
        return sum(wi * ui * ui for wi, ui in zip(self._wl_inv, u))

    def _kernel(self, jets: list[Jet2], n_ref: tuple[float, ...] | np.ndarray | None) -> list[float]:
        """`kernel`'s n with M factored: the projection of `n_ref` on ker dG in the metric, u - W^-1 dG^T
        M^-1 dG u, along n_ref by construction, where n_ref is not nearly perpendicular to it; else
        `kernel`'s."""
        system = self._system
        assert system is not None
        if n_ref is None or self.orientation != "continuous":
            return self.kernel(self.jacobian(jets), n_ref)[0].tolist()
        u = [float(x) for x in n_ref]
        du = [j.ga * u[a] + j.gb * u[b] for j, (a, b) in zip(jets, self.ends)]
        back = self._pinv_times(jets, system.solve(du))
        p = [ui - bi for ui, bi in zip(u, back)]
        norm_p = math.sqrt(sum(wi * pi * pi for wi, pi in zip(self._wl, p)))
        norm_u = math.sqrt(sum(wi * ui * ui for wi, ui in zip(self._wl, u)))
        if not norm_p > 1e-3 * norm_u:  # n_ref nearly across ker dG (a switch): the SVD's, oriented
            return self.kernel(self.jacobian(jets), n_ref)[0].tolist()
        return [pi / norm_p for pi in p]

    def _follow(
        self, jac: np.ndarray, w: np.ndarray, given: dict[int, float], sigma: float, cmd: np.ndarray
    ) -> np.ndarray:
        """The commands of the members not given, solving (20) with the given members' accelerations known:
        dG_free v_free = w - dG_given a_given, least squares in the metric (sync.tangential.follower_sync for a
        pair: v_b = (K_e e - eta2^T Hess G eta2 - G_a a_a) / G_b), the given members' commands 0. Where the
        members not given cannot correct the team alone (dG_free's smallest singular value below a tenth of
        dG's), the whole team's commands `cmd` instead (the pair falls back to (19) too, but with v'(t) = 0)."""
        free = [i for i in range(self.size) if i not in given]
        fixed = [i for i in range(self.size) if i in given]
        dg = jac.tolist()
        rows = [
            r for r, (a, b) in enumerate(self.ends) if (a not in given and dg[r][a]) or (b not in given and dg[r][b])
        ]  # (the rows with a coefficient of a member not given)
        if not free or not rows:
            return np.zeros(self.size)
        part = jac[np.ix_(rows, free)] * self.w_inv_sqrt[free]
        sv = np.linalg.svd(part, compute_uv=False)
        if float(sv[min(len(rows), len(free)) - 1]) < 0.1 * sigma:
            return cmd
        rhs = w[rows] - jac[np.ix_(rows, fixed)] @ np.array([given[i] for i in fixed])
        v_free, *_ = np.linalg.lstsq(part, rhs, rcond=None)
        out = np.zeros(self.size)
        out[free] = v_free * self.w_inv_sqrt[free]
        return out

    def _velocity(self, eta2: tuple[float, ...] | np.ndarray) -> TeamOutput:
        """(27) summed over the edges: v_m = K_m^v sum_e dG_e/d(eta2_m) G_e, so that dG/dt = dG diag(K^v)
        dG^T G (negative definite for K^v < 0 and dG of full rank)."""
        x2 = np.asarray(eta2, dtype=float)
        jets = self.jets(x2)
        jac = self.jacobian(jets)
        g = np.array([j.g for j in jets])
        cmd = np.array(self.gains.kvel, dtype=float) * (jac.T @ g)
        sv = np.linalg.svd(jac * self.w_inv_sqrt, compute_uv=False)
        e2 = (jac @ cmd).tolist()
        return self._bounded(cmd.tolist(), g.tolist(), e2, 0.0, 0.0, float(sv[-1]), [0.0] * self.size)

    def _bounded(
        self, cmd: list[float], g: list[float], e2: list[float], e_v: float, v: float, sigma: float, n: list[float]
    ) -> TeamOutput:
        """The output with the commands scaled down, their direction kept, so that none exceeds max_accel
        (sync.tangential.bound_commands: the status values are those of the law before the bound; a non-finite
        command is passed on unchanged)."""
        scale = 1.0
        top = max(abs(c) for c in cmd)
        if top > self.gains.max_accel and all(math.isfinite(c) for c in cmd):
            scale = self.gains.max_accel / top
            cmd = [c * scale for c in cmd]
        return TeamOutput(tuple(cmd), tuple(g), tuple(e2), e_v, v, sigma, scale, tuple(n))
