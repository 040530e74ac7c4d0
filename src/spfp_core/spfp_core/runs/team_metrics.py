"""The acceptance figures of a team's run (runs.team_run.TeamLog), on the windows of the pair's (metrics.py)
around the schedule's first switch: every member's distance from its path, every edge's |G| (a circle's
over r^2), and |e_v| of the team law, against the pair's limits for the plant run."""

from __future__ import annotations

import math

import numpy as np

from .metrics import LIMITS, why_not
from .team_run import TeamLog
from .team_scenario import TeamScenario

MIN_COVERAGE = 0.9  # of a window's steps with a value (a realtime bag misses some): else the check is n/a


def _max(t: np.ndarray, x: np.ndarray, lo: float, hi: float, closed: bool) -> tuple[float, float]:
    """(the largest |x| of the window's steps that have a value, the share of its steps that have one)."""
    m = (t >= lo - 1e-9) & ((t <= hi + 1e-9) if closed else (t < hi - 1e-9))
    if not np.any(m):
        return math.nan, 0.0
    values = x[m]
    have = np.isfinite(values)
    share = float(np.mean(have))
    return (float(np.max(np.abs(values[have]))) if have.any() else math.nan), share


def team_checks(log: TeamLog, team: TeamScenario, plant: str) -> list[dict]:
    """Every check as {"name", "value", "limit", "pass", "why"} (metrics.py's form): `pass` None, with
    `why`, where the check's window is not all in the run, starts before the settling time (metrics.why_not),
    or has a value at fewer than MIN_COVERAGE of its steps (a member lost, a realtime bag's gaps); else the
    largest over the steps that have one; `plant`: "nominal" or "uncertain" (the limits)."""
    lim = LIMITS[plant]
    end = float(log.t[-1])
    switches = sorted({t for t, _, _ in team.schedule if t > 0.0})
    ts = switches[0] if switches else end
    tail = max(end - 10.0, team.settling_time)
    windows = {
        "before": (max(ts - 10.0, team.settling_time), ts, False),
        "through": (ts, ts + 5.0, True),
        "after": (ts + 10.0, end, True),
        "late": (tail, end, True),
    }
    if not switches:
        windows = {"before": (tail, end, False), "late": (tail, end, True)}

    def name(key: str) -> str:
        lo, hi, closed = windows[key]
        return f"[{lo:g}, {hi:g}{']' if closed else ')'}"

    out: list[dict] = []
    skip = {key: why_not(lo, hi, end, team.settling_time) for key, (lo, hi, _) in windows.items()}

    def check(what: str, found: tuple[float, float], limit: float, key: str, scale: float = 1.0) -> None:
        value, share = found[0] / scale, found[1]
        why = skip[key]
        if not why and not share > 0.0:
            why = "no sample in the window"
        elif not why and share < MIN_COVERAGE:
            why = f"only {math.floor(100 * share)}% of the window's steps recorded (at least {MIN_COVERAGE:.0%} needed)"
        if why:  # does not apply: why, neither pass nor fail (metrics.py's rule)
            out.append({"name": what, "value": None, "limit": limit, "pass": None, "why": why})
        else:
            out.append({"name": what, "value": value, "limit": limit, "pass": value <= limit, "why": ""})

    for i, m in enumerate(team.members):
        for key in ("before", "through", "after"):
            if key in windows:
                value = _max(log.t, log.distance[:, i], *windows[key])
                check(f"{m.name} distance on {name(key)} [m]", value, lim["distance"], key)
    late = team.presets_at(windows["late"][0])
    for j, e in enumerate(team.edges):
        g_before = _max(log.t, log.g[:, j], *windows["before"])
        check(f"|G| of {e.name} on {name('before')}", g_before, lim["g_before"], "before")
        spec = e.constraints[late[e.name]]
        if spec.kind == "circle":
            r2 = float(spec.params["radius"]) ** 2
            value = _max(log.t, log.g[:, j], *windows["late"])
            check(f"|G| of {e.name} / r^2 on {name('late')}", value, lim["g_late_r2"], "late", r2)
        else:
            g_late = _max(log.t, log.g[:, j], *windows["late"])
            check(f"|G| of {e.name} on {name('late')}", g_late, lim["g_before"], "late")
    for key in ("before", "late"):
        check(f"|e_v| on {name(key)} [m/s]", _max(log.t, log.e_v, *windows[key]), lim["e_v"], key)
    return out


def arm_report(log: TeamLog, team: TeamScenario) -> dict[str, dict]:
    """Per arm member with a joint trace in `log`: each joint's closest approach [rad] to its URDF position
    limits over the run (negative: beyond), its peak |effort| as a fraction of its effort limit, and the
    steps at which some joint's effort was at its limit (clipped by the plant)."""
    out = {}
    for i, (q, tau) in sorted(log.arms.items()):
        model = team.members[i].model()  # type: ignore[union-attr]
        if not np.isfinite(q).any():
            continue
        with np.errstate(invalid="ignore"):
            gap = np.nanmin(np.minimum(q - model.lower_limit, model.upper_limit - q), axis=0)
            frac = np.nanmax(np.abs(tau), axis=0) / model.effort_limit if np.isfinite(tau).any() else None
            clipped = int(np.sum(np.any(np.abs(tau) >= model.effort_limit * (1.0 - 1e-12), axis=1)))
        out[team.names[i]] = {
            "joints": list(model.joint_names),
            "closest_to_limit_rad": [float(g) if math.isfinite(g) else None for g in gap],  # None: unbounded
            "effort_peak_fraction": None if frac is None else [float(f) if math.isfinite(f) else None for f in frac],
            "clipped_steps": clipped,
        }
    return out
