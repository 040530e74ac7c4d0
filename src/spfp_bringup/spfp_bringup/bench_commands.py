"""The bench of the commands a user waits for (issue 15): the whole `spfp demo --embedded` against the
simulation alone, and `spfp plot` of its bag, each as its own process from the command to its exit."""

from __future__ import annotations

import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGETS = {"demo_embedded_over_simulation": 2.0, "plot_over_simulation": 1.0}


def _timed(args: list[str]) -> tuple[float, str]:
    t0 = time.perf_counter()
    res = subprocess.run([sys.executable, "-m", "spfp_bringup.cli", *args], capture_output=True, text=True, timeout=600)
    wall = time.perf_counter() - t0
    if res.returncode != 0:
        raise RuntimeError(f"spfp {' '.join(args)} failed ({res.returncode}): {res.stderr.strip()[-500:]}")
    return wall, res.stdout


def command_times(runs: int = 2) -> dict:
    """Per run: the demo's wall time, its simulation's (as it prints it), and the plot's wall time."""
    demo, sim, plot = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(runs):
            out = Path(tmp) / f"demo{k}"
            wall, text = _timed(["demo", "--embedded", "--out", str(out)])
            m = re.search(r"simulated [\d.]+ s in ([\d.]+) s", text)
            if m is None:
                raise RuntimeError(f"spfp demo printed no simulation time: {text[-300:]}")
            demo.append(wall)
            sim.append(float(m.group(1)))
            plot.append(_timed(["plot", str(out / "bag"), "--out", str(Path(tmp) / f"plot{k}")])[0])
    return {
        "demo_embedded_s": demo,
        "simulation_s": sim,
        "plot_s": plot,
        "demo_embedded_over_simulation": statistics.median(d / s for d, s in zip(demo, sim, strict=True)),
        "plot_over_simulation": statistics.median(p / s for p, s in zip(plot, sim, strict=True)),
        "targets": TARGETS,
    }


def print_command_times(res: dict) -> None:
    n = len(res["demo_embedded_s"])
    print(f"the commands, each a process from start to exit (the paper scenario, {n} runs, median):")
    print(
        f"  spfp demo --embedded: {statistics.median(res['demo_embedded_s']):.2f} s, the simulation in it "
        f"{statistics.median(res['simulation_s']):.2f} s: {res['demo_embedded_over_simulation']:.2f}x"
        f"   [target <= {TARGETS['demo_embedded_over_simulation']:g}x]"
    )
    print(
        f"  spfp plot of its bag: {statistics.median(res['plot_s']):.2f} s: "
        f"{res['plot_over_simulation']:.2f}x the simulation   [target <= {TARGETS['plot_over_simulation']:g}x]"
    )


PARAM_TARGET_S = 1.5  # issue 18: a parameter command on a running launch, from the command to its exit
# an unknown node is refused only after ros2cli's own wait for discovery (1.5 s), plus the command's start
UNKNOWN_NODE_TARGET_S = 2.5
PARAM_CASES = {  # what a user types, the exit code it must end with
    "constraint set (accepted)": (["constraint", "set", "{constraint}"], 0),
    "param set, rejected value": (["param", "set", "/unicycle_controller", "constraints.circle.radius", "0.0"], 2),
    "param set, unknown node": (["param", "set", "/no_such_node", "constraint", "line"], 2),
    "param get": (["param", "get", "/manipulator_controller", "constraint"], 0),
}


def _cli(args: list[str], code: int) -> float:
    t0 = time.perf_counter()
    res = subprocess.run([sys.executable, "-m", "spfp_bringup.cli", *args], capture_output=True, text=True, timeout=60)
    wall = time.perf_counter() - t0
    if res.returncode != code:
        raise RuntimeError(f"spfp {' '.join(args)}: exit {res.returncode}, not {code}: {res.stdout}{res.stderr}")
    return wall


def param_times(runs: int = 3) -> dict:
    """Each command of PARAM_CASES `runs` times against a running lockstep launch (three processes, the
    default transport), each a process from its start to its exit; the accepted switch alternates between
    the paper's line and periodic."""
    launch = subprocess.Popen(
        [sys.executable, "-m", "spfp_bringup.cli", "launch", "--nominal", "--duration", "3600"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    times: dict[str, list[float]] = {name: [] for name in PARAM_CASES}
    try:
        end = time.monotonic() + 60
        while True:  # the controllers' parameter services up (bounded: 60 s)
            ls = subprocess.run([sys.executable, "-m", "spfp_bringup.cli", "param", "list"], capture_output=True,
                                text=True, timeout=60).stdout  # fmt: skip
            if "/manipulator_controller:" in ls and "/unicycle_controller:" in ls:
                break
            if launch.poll() is not None or time.monotonic() > end:
                raise RuntimeError("the launch for the parameter bench did not start")
        for k in range(runs):
            for name, (args, code) in PARAM_CASES.items():
                args = [a.format(constraint=("periodic", "line")[k % 2]) for a in args]
                times[name].append(_cli(args, code))
    finally:
        launch.send_signal(2)  # Ctrl-C: the launcher stops its nodes
        try:
            launch.wait(timeout=60)
        except subprocess.TimeoutExpired:
            launch.kill()
    targets = {name: UNKNOWN_NODE_TARGET_S if "unknown node" in name else PARAM_TARGET_S for name in PARAM_CASES}
    return {"times_s": times, "target_s": PARAM_TARGET_S, "targets_s": targets}


def print_param_times(res: dict) -> None:
    n = len(next(iter(res["times_s"].values())))
    print(f"parameter commands on a running launch (lockstep, 3 processes), each a process, {n} runs:")
    for name, times in res["times_s"].items():
        print(
            f"  {name:28s} median {statistics.median(times):.2f} s (max {max(times):.2f} s)"
            f"   [target <= {res.get('targets_s', {}).get(name, res['target_s']):g} s]"
        )
