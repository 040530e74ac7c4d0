"""The baselines of issue 6 on the same plants, curves, speeds and constraint schedule as the paper's
controller, and the table that compares them (`./spfp bench --baselines`).

- "paper": the paper's path-following controllers (7)-(11) with (19)-(27);
- "tracking": time-parameterized tracking of both robots (tracking.py);
- "rpp": regulated pure pursuit on the unicycle (pure_pursuit.py, two parameter sets), the arm
  tracking its reference as in "tracking".
References come from reference.IdealTeam. Each baseline also runs with a stall: the unicycle held back
by an obstacle for STALL_S from STALL_AT (its input replaced by a hard brake, no turning), then released,
which is where following a path and following a clock part ways. Every figure is computed the same way for all of them
(metrics.compute_metrics, from the states: distance to the path, G and e_v of the robots' projections).
A baseline's metrics carry no meaningful unicycle mode figures (start-up hand-over, steps in M_delta): the paper's
unicycle controller only observes in those runs, so its mode stays at start-up.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..robots.unicycle.model import UnicycleInput, UnicycleState
from ..runs.embedded import EmbeddedRun
from ..runs.metrics import compute_metrics, trace_from_log
from ..runs.scenario import Scenario
from .pure_pursuit import RegulatedPurePursuit, RppParams
from .reference import IdealTeam
from .tracking import KanayamaTracker, TaskSpaceTracker

BASELINES = ("paper", "tracking", "rpp_nav2_scaled", "rpp_tight")
STALL_AT, STALL_S, RECOVERY_S = 10.0, 1.0, 5.0  # [s]; the stall's window for the figures: [10, 15)


def stall(t0: float = STALL_AT, duration: float = STALL_S):  # noqa: ANN201
    """A disturbance for EmbeddedRun: on [t0, t0 + duration) the unicycle brakes (u1 = -10 x4) and
    does not turn, whatever its controller commands."""

    def apply(t: float, x: UnicycleState, u: UnicycleInput) -> UnicycleInput:
        if t0 <= t < t0 + duration:
            return UnicycleInput(max(-2.0, min(2.0, -10.0 * x.x4)), 0.0)
        return u

    return apply


class TrackingTeam:
    """Both robots track the ideal team's references; the unicycle by Kanayama's law or by RPP."""

    def __init__(self, run: EmbeddedRun, rpp: RppParams | None = None) -> None:
        sc = run.sc
        self.run, self.dt = run, sc.dt
        self.ideal: IdealTeam | None = None
        self.unicycle = KanayamaTracker(run.curve_a, sc.profile.mean)
        self.rpp = RegulatedPurePursuit(run.curve_a, rpp) if rpp is not None else None
        g = sc.arm_gains
        self.arm = TaskSpaceTracker(run.ac.arm, run.curve_b, g.pitch, g.zeta)

    def commands(
        self, t: float, name: str, x: UnicycleState, q: np.ndarray, v: np.ndarray, pa: Any, pb: Any
    ) -> tuple[UnicycleInput, np.ndarray]:
        run = self.run
        if self.ideal is None:  # the references start at rest where the robots' feet on their paths are
            self.ideal = IdealTeam(
                pa.eta1, pb.eta1, run.curve_a.length, run.curve_b.length, run.sc.profile, run.sc.sync_gains
            )
        ra, rb = self.ideal.step(run.built[name], t, self.dt)
        ua = self.rpp.command(x, pa.eta1, ra) if self.rpp is not None else self.unicycle.command(x, ra)
        return ua, self.arm.command(q, v, rb)


def run_baseline(sc: Scenario, baseline: str, stalled: bool = False) -> dict[str, Any]:
    """One run of `baseline` on the scenario (with the stall if `stalled`); its metrics (compute_metrics),
    the baseline's name and, with the stall, the figures of its window."""
    if baseline == "paper":
        team = None
    elif baseline == "tracking":
        team = TrackingTeam
    elif baseline in ("rpp_nav2_scaled", "rpp_tight"):
        params = RppParams.nav2_scaled() if baseline == "rpp_nav2_scaled" else RppParams.tight()

        def team(run: EmbeddedRun) -> TrackingTeam:
            return TrackingTeam(run, params)
    else:
        raise ValueError(f"unknown baseline {baseline!r} (known: {', '.join(BASELINES)})")
    run = EmbeddedRun(sc, team, stall() if stalled else None)
    log = run.run()
    m = compute_metrics(trace_from_log(log), sc, log.dist_a, log.dist_b)
    m["baseline"] = baseline
    if stalled:
        w = (log.t >= STALL_AT) & (log.t < STALL_AT + RECOVERY_S)
        m["stall"] = {
            "window_s": [STALL_AT, STALL_AT + RECOVERY_S],
            "unicycle_distance_max_m": float(np.max(log.dist_a[w])),
            "arm_distance_max_m": float(np.max(log.dist_b[w])),
            "g_max": float(np.max(np.abs(log.sync[w, 0]))),
        }
    return m


def table_row(m: dict[str, Any]) -> dict[str, float]:
    """The comparison's figures: distances [m] in steady state ([15, 25) and [35, 50]) and through the
    switch ([25, 30]), |G| before and late (/ r^2), |e_v| [m/s] (max over both windows)."""
    (da_before, da_through, da_after) = m["distance_to_path_max_m"]["unicycle"].values()
    (db_before, db_through, db_after) = m["distance_to_path_max_m"]["manipulator"].values()
    g_before = next(iter(m["g_max"].values()))
    return {
        "unicycle_steady_m": max(da_before, da_after),
        "unicycle_switch_m": da_through,
        "arm_steady_m": max(db_before, db_after),
        "arm_switch_m": db_through,
        "g_before": g_before,
        "g_late_r2": m["g_late_over_r2"],
        "e_v_mps": max(m["e_v_max_mps"].values()),
    }
