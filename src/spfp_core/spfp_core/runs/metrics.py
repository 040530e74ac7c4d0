"""Acceptance figures of a run, computed from recorded signals (a bag or an embedded RunLog).

Distances to the paths are recomputed from the recorded plant states (odometry, joint positions) through
the curves and the arm's kinematics, not taken from the controllers' own path states. Windows are placed
relative to the first recorded constraint switch t_s (the paper's: t_s = 25 s, end 50 s): before
[t_s - 10, t_s), through [t_s, t_s + 5], after [t_s + 10, end]; and to the end: late [end - 10, end] (and
before, in a run without a switch, [end - 10, end)). No window starts before the scenario's settling time
(the paper's 15 s of start-up): one placed by the switch that would is n/a, one placed by the end starts at
the settling time instead; a window past the end is n/a.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..robots.arm.model import ArmKinematics, ArmModel
from ..robots.unicycle.control import MODE_SINGULAR, MODE_STARTUP
from .scenario import Scenario

# Acceptance limits (issue 2): nominal plant, and with the paper's uncertainty.
LIMITS = {
    "nominal": {"distance": 5e-5, "g_before": 1e-3, "g_late_r2": 5e-3, "e_v": 2.5e-4},
    "uncertain": {"distance": 1e-3, "g_before": 1.5e-2, "g_late_r2": 3e-2, "e_v": 2e-3},
}


@dataclass
class Trace:
    """Recorded signals, each with its own time base [s]. SI units.

    odom: (n, 4) = (x1, x2, x3, x4); joint_q: (n, 4); status_*: G, e_v, active constraint name;
    mode_a: unicycle controller mode; cmd_a: (n, 2) = (u1, u2); cmd_b: (n, 4) joint torques.
    """

    odom_t: np.ndarray
    odom: np.ndarray
    joint_t: np.ndarray
    joint_q: np.ndarray
    status_t: np.ndarray
    status_g: np.ndarray
    status_ev: np.ndarray
    status_constraint: list[str]
    mode_t: np.ndarray
    mode_a: np.ndarray
    cmd_a_t: np.ndarray
    cmd_a: np.ndarray
    cmd_b_t: np.ndarray
    cmd_b: np.ndarray
    extra: dict[str, Any] = field(default_factory=dict)


def trace_from_log(log: Any) -> Trace:
    """The Trace of an embedded run's RunLog (every signal on the control period's time base)."""
    t = log.t
    names = [log.constraint_names[i] for i in log.constraint]
    return Trace(t, log.x, t, log.q, t, log.sync[:, 0], log.sync[:, 3], names, t, log.mode_a, t, log.u, t, log.tau)


def distances(trace: Trace, sc: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """Distance of each recorded unicycle position and wrist position to its path [m]."""
    ca, cb = sc.curves()
    kin = ArmKinematics(ArmModel.from_urdf(sc.urdf))
    wrist = np.array([kin.position(q) for q in trace.joint_q]).reshape(-1, 3)
    return ca.distances(trace.odom[:, :2]), cb.distances(wrist)


def recorded_switches(trace: Trace) -> list[tuple[float, str, str]]:
    """(time [s], from, to) of every change of the active constraint on /sync/status."""
    t, names = trace.status_t, trace.status_constraint
    return [(float(t[k]), names[k - 1], names[k]) for k in range(1, len(names)) if names[k] != names[k - 1]]


def verdict(checks: list[dict[str, Any]]) -> bool | None:
    """True if every check that applies passed, False if one failed, None if none applies to the run."""
    applied = [c["pass"] for c in checks if c["pass"] is not None]
    return all(applied) if applied else None


def _trace_end(trace: Trace) -> float:
    """The last recorded stamp [s] (the run's end as the record shows it)."""
    ends = [float(t[-1]) for t in (trace.odom_t, trace.joint_t, trace.status_t) if len(t)]
    return max(ends) if ends else 0.0


def max_in_window(t: np.ndarray, x: np.ndarray, lo: float, hi: float, closed: bool) -> float:
    m = (t >= lo - 1e-9) & ((t <= hi + 1e-9) if closed else (t < hi - 1e-9))
    if not np.any(m):
        return math.nan
    return float(np.max(np.abs(x[m])))


def why_not(lo: float, hi: float, end: float, settle: float) -> str:
    """Why the window [lo, hi] of a run that ends at `end` has no check ("" if it has one)."""
    if lo < -1e-9 or hi > end + 1e-9 or not lo < hi:
        if end <= settle + 1e-9:
            return f"the run ends at {end:g} s, within the settling time {settle:g} s"
        return f"outside the run [0, {end:g}] s"
    if lo < settle - 1e-9:
        return f"starts before the settling time {settle:g} s (the start-up)"
    return ""


def compute_metrics(
    trace: Trace, sc: Scenario, da: np.ndarray | None = None, db: np.ndarray | None = None
) -> dict[str, Any]:
    """The acceptance figures as a JSON-ready dict, with each check's limit and verdict."""
    if da is None or db is None:
        da, db = distances(trace, sc)
    end = _trace_end(trace)
    settle = sc.settling_time
    switches = recorded_switches(trace)
    # the windows of Section VII around the first recorded switch; without one, before = a steady stretch
    ts = switches[0][0] if switches else end
    tail = max(end - 10.0, settle)  # the last 10 s, after the start-up
    windows = {
        "before": (ts - 10.0, ts, False) if switches else (tail, end, False),
        "through": (ts, ts + 5.0, True),
        "after": (ts + 10.0, end, True),
        "late": (tail, end, True),
    }
    skip = {key: why_not(lo, hi, end, settle) for key, (lo, hi, _) in windows.items()}
    if not switches:
        skip.update(through="no switch recorded", after="no switch recorded")

    def wname(key: str) -> str:
        if not switches and key in ("through", "after"):
            return f"[{key} the switch: none]"
        lo, hi, closed = windows[key]
        return f"[{lo:g}, {hi:g}{']' if closed else ')'}"

    def window_max(t: np.ndarray, x: np.ndarray, key: str) -> float:  # NaN where the window does not apply
        return math.nan if skip[key] else max_in_window(t, x, *windows[key])

    dist = {
        robot: {wname(k): window_max(t, d, k) for k in ("before", "through", "after")}
        for robot, t, d in (("unicycle", trace.odom_t, da), ("manipulator", trace.joint_t, db))
    }
    late_name = trace.status_constraint[-1] if trace.status_constraint else sc.schedule[-1][1]
    before_name = switches[0][1] if switches else late_name
    spec_late = sc.constraints[late_name] if late_name in sc.constraints else sc.constraints[sc.schedule[-1][1]]
    r2 = spec_late.params["radius"] ** 2 if spec_late.kind == "circle" else 1.0

    g_before = window_max(trace.status_t, trace.status_g, "before")
    g_late = window_max(trace.status_t, trace.status_g, "late")
    ev = {wname(k): window_max(trace.status_t, trace.status_ev, k) for k in ("before", "late")}

    after = trace.odom_t >= ts if switches else np.zeros(len(trace.odom_t), dtype=bool)
    x4 = trace.odom[after, 3]
    singular = trace.mode_a == MODE_SINGULAR
    started = trace.mode_a != MODE_STARTUP
    handover = float(trace.mode_t[np.argmax(started)]) if np.any(started) else math.nan
    sing_t = trace.mode_t[singular]
    sing_dist = float(np.max(np.interp(sing_t, trace.odom_t, da))) if len(sing_t) else math.nan

    kind = "nominal" if sc.uncertainty.nominal else "uncertain"
    lim = LIMITS[kind]
    checks = []

    def check(name: str, value: float, limit: float, window: str) -> None:
        why = skip[window] or ("" if math.isfinite(value) else "no sample in the window")
        if why:  # does not apply: say why, neither pass nor fail
            checks.append({"name": name, "value": None, "limit": limit, "pass": None, "why": why})
            return
        checks.append({"name": name, "value": value, "limit": limit, "pass": bool(value <= limit)})

    for robot in ("unicycle", "manipulator"):
        for key in ("before", "through", "after"):
            check(f"{robot} distance to path on {wname(key)} [m]", dist[robot][wname(key)], lim["distance"], key)
    check(f"|G| of {before_name} on {wname('before')}", g_before, lim["g_before"], "before")
    late = f"|G| of {late_name} / r^2" if spec_late.kind == "circle" else f"|G| of {late_name}"
    check(f"{late} on {wname('late')}", g_late / r2, lim["g_late_r2"], "late")
    for key in ("before", "late"):
        check(f"|e_v| on {wname(key)} [m/s]", ev[wname(key)], lim["e_v"], key)
    name = "unicycle speed x4 changes sign after the switch"
    if switches:
        sign_change = bool(len(x4) and np.min(x4) < 0.0 < np.max(x4))
        checks.append({"name": name, "value": sign_change, "pass": sign_change})
    else:
        checks.append({"name": name, "value": None, "pass": None, "why": "no switch recorded"})

    return {
        "scenario": sc.source,
        "plant": kind,
        "seed": None if sc.uncertainty.nominal else sc.uncertainty.seed,
        "control_rate_hz": sc.control_rate,
        "switch_time_s": switches[0][0] if switches else None,
        "switches": [{"time_s": t, "from": a, "to": b} for t, a, b in switches],
        "end_s": end,
        "settling_time_s": settle,
        "distance_to_path_max_m": dist,
        "g_max": {wname("before"): g_before, wname("late"): g_late},
        "g_late_over_r2": g_late / r2,
        "e_v_max_mps": ev,
        "unicycle": {
            "x4_min_after_switch_mps": float(np.min(x4)) if len(x4) else math.nan,
            "x4_max_after_switch_mps": float(np.max(x4)) if len(x4) else math.nan,
            "singular_region_steps": int(np.count_nonzero(singular)),
            "distance_max_in_singular_region_m": sing_dist,
            "startup_handover_s": handover,
        },
        "peak_inputs": {
            "u1_mps2": float(np.max(np.abs(trace.cmd_a[:, 0]))),
            "u2_radps": float(np.max(np.abs(trace.cmd_a[:, 1]))),
            "tau_Nm": [float(v) for v in np.max(np.abs(trace.cmd_b), axis=0)],
        },
        "checks": checks,
        "passed": verdict(checks),
    }
