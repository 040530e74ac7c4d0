"""The acceptance figures of a team's run (team.team_run.TeamLog), on the windows of the pair's (metrics.py)
around the schedule's first switch: every member's distance from its path, every edge's |G| (a circle's
over r^2), and |e_v| of the team law, against the pair's limits for the plant run."""

from __future__ import annotations

import math

from .metrics import LIMITS
from .metrics import max_in_window as _max
from .team.team_run import TeamLog
from .team_scenario import TeamScenario


def team_checks(log: TeamLog, team: TeamScenario, plant: str) -> list[dict]:
    """Every check as {"name", "value", "limit", "pass", "why"} (metrics.py's form): `pass` None, with
    `why`, where the run has no sample in the check's window (a short run); `plant`: "nominal" or
    "uncertain" (the limits)."""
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

    def check(what: str, value: float, limit: float) -> None:
        if math.isfinite(value):
            out.append({"name": what, "value": value, "limit": limit, "pass": value <= limit, "why": ""})
        else:
            out.append({"name": what, "value": None, "limit": limit, "pass": None, "why": "no sample in the window"})

    for i, m in enumerate(team.members):
        for key in ("before", "through", "after"):
            if key in windows:
                value = _max(log.t, log.distance[:, i], *windows[key])
                check(f"{m.name} distance on {name(key)} [m]", value, lim["distance"])
    late = team.presets_at(windows["late"][0])
    for j, e in enumerate(team.edges):
        check(f"|G| of {e.name} on {name('before')}", _max(log.t, log.g[:, j], *windows["before"]), lim["g_before"])
        spec = e.constraints[late[e.name]]
        if spec.kind == "circle":
            r2 = float(spec.params["radius"]) ** 2
            value = _max(log.t, log.g[:, j], *windows["late"]) / r2
            check(f"|G| of {e.name} / r^2 on {name('late')}", value, lim["g_late_r2"])
        else:
            check(f"|G| of {e.name} on {name('late')}", _max(log.t, log.g[:, j], *windows["late"]), lim["g_before"])
    for key in ("before", "late"):
        check(f"|e_v| on {name(key)} [m/s]", _max(log.t, log.e_v, *windows[key]), lim["e_v"])
    return out
