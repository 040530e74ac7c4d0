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

from spfp_core.runs.scenario import SCENARIOS
from spfp_core.runs.team_scenario import TeamScenario, parse_team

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
    return parse_team(team_data(n), source=f"team8.yaml repeated to {n} members")


def team_data(n: int) -> dict:
    """team_of_size's scenario as a team file's mapping."""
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
    return data


def team_step_times(seconds: float, sizes: tuple[int, ...] = SIZES) -> dict[str, Any]:
    """Wall time per control step [us] of the embedded run of each team size over `seconds` simulated
    seconds from the start (the start-up included), nominal plants: the loop of the plant session and the
    members' sessions (team_run.team_simulator), its setup and no log; with the law's outputs shared among
    the members (the embedded run's way: `law_evaluations` per step) and with every member evaluating its
    own (`own_law_us`, as separate processes do, each on its own)."""
    from dataclasses import replace

    from spfp_core.runs.team_run import team_simulator

    rows = {}
    for n in sizes:
        team = replace(team_of_size(n), duration=seconds)
        steps = int(round(seconds * team.control_rate)) + 1
        walls, evaluations = [], 0.0
        for shared in (True, False):
            sim = team_simulator(team, "lockstep", uncertain=False, shared_law=shared)
            t0 = time.perf_counter()
            sim.run()
            walls.append(time.perf_counter() - t0)
            if sim.plant.k != steps - 1:
                raise RuntimeError(f"the team of {n} stopped at step {sim.plant.k}")
            if shared:
                evaluations = sim.members[0].law.shared.evaluations / steps
        rows[str(n)] = {"members": n, "steps": steps, "wall_s": walls[0], "per_step_us": walls[0] / steps * 1e6,
                        "law_evaluations_per_step": evaluations, "own_law_us": walls[1] / steps * 1e6}  # fmt: skip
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
        print(f"          ({r['law_evaluations_per_step']:.2f} law evaluations a step; every member its own: "
              f"{r['own_law_us']:.0f} us)")  # fmt: skip


DDS_SIZES = (2, 4, 8)


def step_traffic(team: TeamScenario, clock_every: int = 10) -> dict[str, float]:
    """What a lockstep step sends over DDS: each member's state, command and path state (delivered to each
    teammate), each arm's status, each edge's status, /clock every `clock_every` steps; messages written,
    deliveries and bytes written (the CDR bytes of each, cdr_write's encodings; the configs' coefficients
    taken as two per edge)."""
    import numpy as np

    from spfp_core.sync.config import SyncConfig
    from spfp_ros import cdr_write

    n = len(team.members)
    cfg = SyncConfig(",".join(f"{e.name}:line" for e in team.edges), "team", (1.0, 1.0) * len(team.edges),
                     (0.05, 0.025, 10.0))  # fmt: skip
    path = len(cdr_write.path_state(0, "odom", 0.1, 0.05, 1.0, (0.0, 0.0), 0.0, 1, cfg))
    written = deliveries = size = 0.0
    for m in team.members:
        if m.kind == "unicycle":
            state = len(cdr_write.odometry(0, "odom", f"{m.name}/base_link", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0),
                                           0.0, 0.0))  # fmt: skip
            cmd = len(cdr_write.unicycle_command(0, f"{m.name}/base_link", 0.0, 0.0))
            status = 0
        else:
            names = m.model().joint_names
            four = np.zeros(len(names)).tolist()
            state = len(cdr_write.joint_state(0, f"{m.name}/base_link", names, four, four, four))
            cmd = len(cdr_write.joint_state(0, f"{m.name}/base_link", names, effort=four))
            status = len(cdr_write.sync_status(0, f"{m.name}/base_link", cfg.name, "team", (0.0,) * 6, 0, 0.0))
        written += 3 + (status > 0)
        deliveries += 2 + (n - 1)  # its state to its controller, its command to the plant, its path to each mate
        size += state + cmd + path + status
    edge_status = len(cdr_write.sync_status(0, "odom", "line", "line", (0.0,) * 6, 0, 0.0))
    written += len(team.edges)  # each edge's status, from its first member's controller (to no one but a recorder)
    size += len(team.edges) * edge_status
    clock = len(cdr_write.clock(0)) / clock_every  # (to every controller: they run on simulated time)
    return {"messages_written": written + 1 / clock_every, "deliveries": deliveries + n / clock_every,
            "bytes_written": size + clock}  # fmt: skip


def team_dds_times(seconds: float, sizes: tuple[int, ...] = DDS_SIZES, composed: bool = False) -> dict[str, Any]:
    """Lockstep over DDS, a process per member and the plant (`composed`: all in one, `launch --composed`),
    no recorder: wall time per control step of each team size over `seconds` simulated seconds (the plant's
    own figure, from its first step to its last), and what a step sends."""
    import json
    import tempfile
    from pathlib import Path

    from .launch import LaunchOptions
    from .team_launch import run_team_launch

    rows = {}
    for n in sizes:
        data = team_data(n)
        data["duration"] = seconds
        team = parse_team(data, source=f"team8.yaml repeated to {n} members")
        with tempfile.TemporaryDirectory() as tmp:
            path, summary = Path(tmp) / f"team{n}.yaml", Path(tmp) / "plant.json"
            path.write_text(yaml.safe_dump(data, sort_keys=False))
            opts = LaunchOptions(scenario_path=path, duration=seconds, nominal=True, summary_file=summary,
                                 composed=composed)  # fmt: skip
            code = run_team_launch(opts, team, timeout=600.0)
            if code != 0 or not summary.is_file():
                raise RuntimeError(f"the lockstep launch of the team of {n} failed (exit {code})")
            s = json.loads(summary.read_text())
        per_step = s["wall_s"] / max(s["steps"], 1)
        rows[str(n)] = {"members": n, "steps": s["steps"], "wall_s": s["wall_s"], "per_step_us": per_step * 1e6,
                        "real_time_factor": s["sim_s"] / s["wall_s"], **step_traffic(team)}  # fmt: skip
    return {"simulated_seconds": seconds, "composed": composed, "sizes": rows,
            "target_composed_n8_real_time_factor": 1.0}  # fmt: skip


REALTIME_RATE = 200.0  # [Hz]
REALTIME_SIZE = 8


def team_realtime_latency(seconds: float, n: int = REALTIME_SIZE) -> dict[str, Any]:
    """Realtime at 200 Hz, a process per member and the plant, no recorder: each member's state-to-command
    latency (the plant's figure: from sending a step's states to its command's arrival) p50 / p99 [us],
    against one control period."""
    import json
    import tempfile
    from pathlib import Path

    from .launch import LaunchOptions
    from .team_launch import run_team_launch

    data = team_data(n)
    data.update(duration=seconds, control_rate=REALTIME_RATE, record_rate=REALTIME_RATE)
    team = parse_team(data, source=f"team8.yaml repeated to {n} members")
    with tempfile.TemporaryDirectory() as tmp:
        path, summary = Path(tmp) / f"team{n}.yaml", Path(tmp) / "plant.json"
        path.write_text(yaml.safe_dump(data, sort_keys=False))
        opts = LaunchOptions(scenario_path=path, mode="realtime", duration=seconds, control_rate=REALTIME_RATE,
                             nominal=True, summary_file=summary)  # fmt: skip
        code = run_team_launch(opts, team, timeout=600.0)
        if code != 0 or not summary.is_file():
            raise RuntimeError(f"the realtime launch of the team of {n} failed (exit {code})")
        s = json.loads(summary.read_text())
    return {"members": n, "control_rate_hz": REALTIME_RATE, "seconds": seconds,
            "latency": s["state_to_command_latency"], "target_p99_us": 1e6 / REALTIME_RATE}  # fmt: skip


def print_team_latency(res: dict[str, Any]) -> None:
    print(f"realtime team of {res['members']} at {res['control_rate_hz']:g} Hz, state-to-command latency "
          f"[target p99 <= {res['target_p99_us']:.0f} us]:")  # fmt: skip
    for name, lat in res["latency"].items():
        print(f"  {name:8s} p50 {lat['p50_us']:7.0f} us, p99 {lat['p99_us']:7.0f} us ({lat['n']} steps)")


def print_team_dds_times(res: dict[str, Any]) -> None:
    where = "every node in one process (--composed)" if res["composed"] else "a process per member and the plant"
    print(f"lockstep team over DDS ({where}), {res['simulated_seconds']:g} s, nominal:")
    for key, r in res["sizes"].items():
        target = (
            f" [target >= {res['target_composed_n8_real_time_factor']:g}x]" if res["composed"] and key == "8" else ""
        )
        print(
            f"  N = {r['members']:2d}: {r['per_step_us']:8.0f} us per control step ({r['real_time_factor']:.2f}x real "
            f"time{target}); a step writes {r['messages_written']:.1f} messages, {r['bytes_written']:.0f} bytes, "
            f"delivered {r['deliveries']:.1f} times"
        )
