"""`./spfp bench --team S`: the embedded team's time per control step as it grows, N = 2, 4, 8, 16 members
(half the paper's unicycles, half its arms, on a chain of edges; docs/performance.md).

The teams are team8.yaml's members and edges, repeated 4 m further along x for N = 16: every member's path,
gains and start as in team8, the edge between the first unicycle and the first arm switched to the circle at
25 s. Every member is its own session evaluating the whole team's law, as its node does."""

from __future__ import annotations

import copy
import time
from typing import Any

import yaml

from spfp_core.scenario import SCENARIOS
from spfp_core.team_scenario import TeamScenario, parse_team

SIZES = (2, 4, 8, 16)
TEAM_TARGETS = {"n16_step_over_pair": 9.0}  # issue 30: linear in N, N = 16 at most 9x the pair
_SHIFT = 4.0  # [m] along x between repeats of team8's four unicycles and four arms


def _team8() -> dict:
    return yaml.safe_load((SCENARIOS / "team8.yaml").read_text())


def _shifted(member: dict, name: str, dx: float) -> dict:
    m = copy.deepcopy(member)
    m["name"] = name
    if m["kind"] == "unicycle":
        m["curve"]["a2"] += dx
        m["initial"]["x1"] += dx
    else:
        m["base"]["xyz"][0] += dx
        m["curve"]["b5"] += dx
        m["initial"]["wrist"][0] += dx
    return m


def team_of_size(n: int) -> TeamScenario:
    """A team of `n` (even, >= 2) members: n / 2 unicycles base1.. and n / 2 arms arm1.., base_i tied to
    arm_i and base_i to base_i+1 by team8's constraints (the link between repeats a line)."""
    if n < 2 or n % 2:
        raise ValueError(f"a team for the bench has an even number of members >= 2, got {n}")
    src = _team8()
    members = {m["name"]: m for m in src["members"]}
    edges = {e["name"]: e for e in src["edges"]}
    half = n // 2
    data = {k: v for k, v in src.items() if k not in ("members", "edges", "schedule")}
    bases = [_shifted(members[f"base{i % 4 + 1}"], f"base{i + 1}", _SHIFT * (i // 4)) for i in range(half)]
    arms = [_shifted(members[f"arm{i % 4 + 1}"], f"arm{i + 1}", _SHIFT * (i // 4)) for i in range(half)]
    data["members"] = bases + arms
    data["edges"], data["schedule"] = [], []
    line = {"line": {"type": "line", "c1": 1.0, "c2": 1.0}}
    for i in range(half):
        pair = edges[f"base{i % 4 + 1}_arm{i % 4 + 1}"]["constraints"] if i < 4 else line
        data["edges"].append({"name": f"base{i + 1}_arm{i + 1}", "between": [f"base{i + 1}", f"arm{i + 1}"],
                              "constraints": copy.deepcopy(pair)})  # fmt: skip
        if i + 1 < half:
            inner = f"bases{i % 4 + 1}{i % 4 + 2}"
            cons = edges[inner]["constraints"] if (i + 1) % 4 and inner in edges else line
            data["edges"].append({"name": f"bases{i + 1}_{i + 2}", "between": [f"base{i + 1}", f"base{i + 2}"],
                                  "constraints": copy.deepcopy(cons)})  # fmt: skip
    for e in data["edges"]:
        data["schedule"].append({"time": 0.0, "edge": e["name"], "constraint": next(iter(e["constraints"]))})
    data["schedule"].append({"time": 25.0, "edge": "base1_arm1", "constraint": "circle"})
    return parse_team(data, source=f"team8.yaml repeated to {n} members")


def team_step_times(seconds: float, sizes: tuple[int, ...] = SIZES) -> dict[str, Any]:
    """Wall time per control step [us] of the embedded run of each team size over `seconds` simulated
    seconds from the start (the start-up included), nominal plants."""
    from spfp_core.team.team_run import run_team

    rows = {}
    for n in sizes:
        team = team_of_size(n)
        t0 = time.perf_counter()
        run_team(team, uncertain=False, duration=seconds)
        wall = time.perf_counter() - t0
        steps = int(round(seconds * team.control_rate)) + 1
        rows[str(n)] = {"members": n, "steps": steps, "wall_s": wall, "per_step_us": wall / steps * 1e6}
    return {"simulated_seconds": seconds, "control_rate_hz": team.control_rate, "sizes": rows, "targets": TEAM_TARGETS}


def print_team_times(res: dict[str, Any]) -> None:
    rows = res["sizes"]
    rate = res["control_rate_hz"]
    print(f"embedded team, {res['simulated_seconds']:g} s at {rate:g} Hz from the start, nominal plants:")
    pair = rows.get("2", {}).get("per_step_us")
    for key, r in rows.items():
        ratio = f", {r['per_step_us'] / pair:.1f}x N = 2" if pair else ""
        linear = f" (linear: {r['members'] / 2:g}x)" if pair and r["members"] > 2 else ""
        tail = ""
        if key == "16" and pair:
            tail = f"   [target <= {TEAM_TARGETS['n16_step_over_pair']:g}x]"
        print(f"  N = {r['members']:2d}: {r['per_step_us']:8.0f} us per control step{ratio}{linear}{tail}")
