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
