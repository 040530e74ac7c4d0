"""`./spfp bench`: how fast the embedded paper scenario runs, and each controller's time per step.

Timings are wall-clock on this machine, whose speed varies from run to run (a shared host): the scenario
is run several times and the median is reported with the spread."""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from spfp_core.robots.arm.disturbance_observer import DEFAULT_BANDWIDTH
from spfp_core.runs.embedded import EmbeddedRun
from spfp_core.runs.scenario import Scenario, default_scenario_path, load_scenario
from spfp_core.team.pair import arm_member, pair_settings, schedule_requests, unicycle_member
from spfp_core.team.plant import PlantSession
from spfp_core.team.robots import ArmState

from .bench_loops import launch_startup, projection_times, realtime_latency
from .transport import DEFAULT_TRANSPORT

TARGETS = {  # issue 6
    "embedded_real_time_factor": 20.0,
    "unicycle_step_median_us": 40.0,
    "manipulator_step_median_us": 80.0,
    "lockstep_step_over_round_trip": 1.5,
    "launch_startup_s": 3.0,  # issue 15: from the command to the first control step
    "sampled_data_step_over_held": 1.5,  # issue 17: a controller's step with a sampled-data law / held
}
SAMPLED_DATA_LAWS = ("midpoint", "extrapolate")


def controller_step_times(sc: Scenario, seconds: float = 10.0) -> dict[str, np.ndarray]:
    """Per-step wall time [s] of each member's session (its plant state in: observe, path state out; its
    teammate's path state in: the tangential law and the command out), the code the nodes run, over a run."""
    sc = sc.with_options(duration=seconds)
    plant = PlantSession(sc)
    members = [unicycle_member(sc, pair_settings(sc, "lockstep", 0)), arm_member(sc, pair_settings(sc, "lockstep", 1))]
    requests = schedule_requests(sc)
    n = int(round(seconds * sc.control_rate))
    ta, tb = np.empty(n), np.empty(n)
    pc = time.perf_counter
    states = plant.start(0.0)
    for k in range(n):
        assert states is not None
        while requests and states.stamp_ns * 1e-9 + 1.0 >= requests[0][0]:  # as the launcher: 1 s ahead
            at, who, cfg = requests.pop(0)
            members[who].request(cfg, switch_time=at)
        arm_state = ArmState(states.q, states.v, np.array(states.applied) if states.applied else None)
        t0 = pc()
        a = members[0].on_plant_state(states.stamp_ns, states.unicycle, 0.0)
        t1 = pc()
        b = members[1].on_plant_state(states.stamp_ns, arm_state, 0.0)
        t2 = pc()
        cb = members[1].on_teammate(0, a.path.state, a.path.config, 0.0)
        t3 = pc()
        ca = members[0].on_teammate(1, b.path.state, b.path.config, 0.0)
        t4 = pc()
        ta[k], tb[k] = (t1 - t0) + (t4 - t3), (t2 - t1) + (t3 - t2)
        plant.on_unicycle_command(ca.command_stamp, ca.command.u1, ca.command.u2, 0.0)
        states = plant.on_arm_command(cb.command_stamp, cb.command, 0.0)
    return {"unicycle": ta, "manipulator": tb}


def lockstep_bench(seconds: float, clock_every: int = 1, composed: bool = False) -> dict:
    """Lockstep over DDS (three processes, or with `composed` the three nodes in one; no recorder) and the
    raw rclpy round trip between two processes, in the same run."""
    import subprocess
    import sys
    import tempfile

    from .launch import LaunchOptions, run_launch

    sc = load_scenario(default_scenario_path()).with_options(duration=seconds)
    with tempfile.TemporaryDirectory() as tmp:
        summary = Path(tmp) / "summary.json"
        opts = LaunchOptions(
            default_scenario_path(), duration=seconds, nominal=True, summary_file=summary, clock_every=clock_every,
            composed=composed,
        )  # fmt: skip
        code = run_launch(opts, sc)
        if code != 0 or not summary.is_file():
            raise RuntimeError("the lockstep run failed")
        run = json.loads(summary.read_text())
    pong = subprocess.Popen([sys.executable, "-m", "spfp_bringup.pingpong", "pong", "60"])
    try:
        out = subprocess.run(
            [sys.executable, "-m", "spfp_bringup.pingpong", "ping", "3000"], capture_output=True, text=True, timeout=120
        ).stdout
    finally:
        pong.terminate()
        pong.wait()
    rtt = json.loads(out.strip().splitlines()[-1])
    per_step = run["wall_s"] / run["steps"]
    return {
        "simulated_seconds": run["sim_s"],
        "wall_seconds": run["wall_s"],
        "real_time_factor": run["sim_s"] / run["wall_s"],
        "per_step_us": per_step * 1e6,
        "raw_round_trip_us": rtt,
        "per_step_over_round_trip": per_step * 1e6 / rtt["median_us"],
        "clock_every": clock_every,
        "composed": composed,
        "republished": run.get("republished", 0),
    }


def run_bench(args: argparse.Namespace) -> int:

    sc = load_scenario(default_scenario_path()).with_options(duration=args.duration)
    factors = []
    for _ in range(args.runs):
        run = EmbeddedRun(sc)
        t0 = time.perf_counter()
        run.run()
        factors.append(sc.duration / (time.perf_counter() - t0))
    held = sc.with_options(discretization="hold")  # the paper's law: the cost the sampled-data laws are held to
    steps = controller_step_times(held)
    sc_obs = held.with_options(arm_gains=replace(sc.arm_gains, observer_bandwidth=DEFAULT_BANDWIDTH))
    steps["manipulator_with_observer"] = controller_step_times(sc_obs)["manipulator"]
    for how in SAMPLED_DATA_LAWS:  # docs/sampled-data.md
        for name, times in controller_step_times(sc.with_options(discretization=how)).items():
            steps[f"{name}_{how}"] = times
    res = {
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(), "processor": platform.processor()},
        "date": time.strftime("%Y-%m-%d %H:%M %Z"),
        "transport": DEFAULT_TRANSPORT,  # the launches' (lockstep, realtime, start-up)
        "scenario": sc.source,
        "simulated_seconds": sc.duration,
        "control_rate_hz": sc.control_rate,
        "real_time_factor": {
            "median": statistics.median(factors),
            "min": min(factors),
            "max": max(factors),
            "runs": factors,
        },
        "step_time_us": {
            name: {"median": float(np.median(v) * 1e6), "p99": float(np.percentile(v, 99) * 1e6)}
            for name, v in steps.items()
        },
        "projection_us": projection_times(sc),
        "targets": TARGETS,
    }
    print(f"embedded paper scenario, {sc.duration:g} s at {sc.control_rate:g} Hz, {args.runs} runs:")
    rt = res["real_time_factor"]
    print(
        f"  real-time factor: median {rt['median']:.1f}x (min {rt['min']:.1f}x, max {rt['max']:.1f}x)"
        f"   [target >= {TARGETS['embedded_real_time_factor']:g}x]"
    )
    for name, st in res["step_time_us"].items():
        target = TARGETS.get(f"{name}_step_median_us")
        tail = f"   [target median <= {target:g} us]" if target else ""
        base, _, how = name.partition("_")
        if how in SAMPLED_DATA_LAWS:
            ratio = st["median"] / res["step_time_us"][base]["median"]
            tail = f"   {ratio:.2f}x the held law's [target <= {TARGETS['sampled_data_step_over_held']:g}x]"
        print(f"  {name:26s} controller step: median {st['median']:.1f} us, p99 {st['p99']:.1f} us{tail}")
    for name, st in res["projection_us"].items():
        print(f"  {name:26s} projection varpi (4): median {st['median_us']:.1f} us, p99 {st['p99_us']:.1f} us per call")
    for every, composed in ((1, False), (10, False), (10, True)) if args.lockstep else ():
        ls = lockstep_bench(args.lockstep, every, composed)
        res[f"lockstep_clock_every_{every}" + ("_composed" if composed else "")] = ls
        where = "the 3 nodes in one process (--composed)" if composed else "3 processes"
        print(
            f"lockstep over DDS, {ls['simulated_seconds']:g} s at 1000 Hz ({where}, no recorder, "
            f"/clock every {every} step{'s' if every > 1 else ''}):"
        )
        print(f"  real-time factor {ls['real_time_factor']:.2f}x, {ls['per_step_us']:.0f} us per step")
        rt = ls["raw_round_trip_us"]
        print(f"  raw rclpy round trip (2 processes): median {rt['median_us']:.0f} us, p99 {rt['p99_us']:.0f} us")
        print(
            f"  per step / raw round trip: {ls['per_step_over_round_trip']:.1f}"
            f"   [target <= {TARGETS['lockstep_step_over_round_trip']:g}]"
        )
    if args.lockstep:
        res["launch_startup_s"] = starts = launch_startup()
        print("launch start-up, from the command to step 0 (1 s lockstep run with --record, 3 runs each):")
        for how, times in starts.items():
            print(
                f"  {how.replace('_', ' '):16s} median {statistics.median(times):.2f} s (max {max(times):.2f} s)"
                f"   [target <= {TARGETS['launch_startup_s']:g} s]"
            )
    for rate in (200.0, 500.0) if args.realtime else ():
        rl = realtime_latency(rate, args.realtime)
        res[f"realtime_{rate:g}hz"] = rl
        print(f"realtime over DDS at {rate:g} Hz, {args.realtime:g} s (3 processes, no recorder): state -> command")
        for robot, lat in rl["state_to_command_latency"].items():
            print(f"  {robot:12s} p50 {lat['p50_us']:.0f} us, p99 {lat['p99_us']:.0f} us ({lat['n']} commands)")
        print(f"  steps {rl['steps']} in {rl['wall_s']:.2f} s wall ({rl['sim_s'] / rl['wall_s']:.3f}x real time)")
    if args.arms:
        from .bench_arms import arm_bench, print_arm_bench

        res["arms"] = arm_bench()
        print_arm_bench(res["arms"])
    if args.baselines:
        from .bench_baselines import baseline_table, print_baseline_table

        res["baselines"] = baseline_table(args.duration)
        print_baseline_table(res["baselines"])
    if args.bag:
        from .bench_bags import bag_bench, print_bag_bench

        res["bags"] = bag_bench(args.bag)
        print_bag_bench(res["bags"])
    if args.commands:
        from .bench_commands import command_times, print_command_times

        res["commands"] = command_times()
        print_command_times(res["commands"])
    if args.params:
        from .bench_commands import param_times, print_param_times

        res["params"] = param_times()
        print_param_times(res["params"])
    if args.team:
        from .bench_team import (
            print_team_dds_times,
            print_team_latency,
            print_team_times,
            team_dds_times,
            team_realtime_latency,
            team_step_times,
        )

        res["team"] = team_step_times(args.team)
        print_team_times(res["team"])
        res["team_dds"] = team_dds_times(args.team)
        print_team_dds_times(res["team_dds"])
        res["team_dds_composed"] = team_dds_times(args.team, composed=True)
        print_team_dds_times(res["team_dds_composed"])
        res["team_realtime"] = team_realtime_latency(args.team)
        print_team_latency(res["team_realtime"])
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2) + "\n")
        print(f"wrote {args.json}")
    return 0
