"""Parts of `./spfp bench` beyond the embedded speed: the projection varpi per call, realtime mode's
state-to-command latency over DDS (plant_sim measures it: from the moment it published step k's state to
the arrival of each controller's command for step k, wall clock), and a launch's start-up."""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

import numpy as np

from spfp_core.runs.embedded import EmbeddedRun
from spfp_core.runs.scenario import Scenario, default_scenario_path


def projection_times(sc: Scenario, calls: int = 20_000) -> dict[str, dict[str, float]]:
    """varpi (4) per call [us], warm-started as the controllers do, on the points a short run visits."""
    run = EmbeddedRun(sc.with_options(duration=calls * sc.dt))
    log = run.run()
    out = {}
    for name, curve, pts in (("unicycle", run.curve_a, log.x[:, :2]), ("manipulator", run.curve_b, log.y_b)):
        pts = pts.tolist()
        lam = curve.project_global(pts[0]).lam
        times = np.empty(len(pts))
        pc = time.perf_counter
        for i, y in enumerate(pts):
            t0 = pc()
            lam = curve.project(y, lam).lam
            times[i] = pc() - t0
        out[name] = {"median_us": float(np.median(times) * 1e6), "p99_us": float(np.percentile(times, 99) * 1e6)}
    return out


def realtime_latency(rate: float, seconds: float) -> dict:
    """A realtime launch (three processes, no recorder) at `rate` Hz for `seconds`; plant_sim's figures."""
    from spfp_core.runs.scenario import load_scenario

    from .launch import LaunchOptions, run_launch

    sc = load_scenario(default_scenario_path()).with_options(duration=seconds, control_rate=rate)
    with tempfile.TemporaryDirectory() as tmp:
        summary = Path(tmp) / "summary.json"
        opts = LaunchOptions(
            default_scenario_path(),
            mode="realtime",
            duration=seconds,
            control_rate=rate,
            nominal=True,
            summary_file=summary,
        )
        if run_launch(opts, sc) != 0 or not summary.is_file():
            raise RuntimeError(f"the realtime run at {rate:g} Hz failed")
        run = json.loads(summary.read_text())
    run["rate_hz"] = rate
    return run


def launch_startup(runs: int = 3) -> dict:
    """`./spfp launch --record` of a 1 s lockstep run, three processes and --composed, as a user starts it:
    wall time [s] from starting the command to the plant's log line of step 0, `runs` times each."""
    import subprocess
    import sys

    out: dict[str, list[float]] = {}
    for composed in (False, True):
        times = []
        for _ in range(runs):
            with tempfile.TemporaryDirectory() as tmp:
                cmd = [sys.executable, "-m", "spfp_bringup.cli", "launch", "--nominal", "--duration", "1", "--verbose"]
                cmd += ["--record", str(Path(tmp) / "bag")] + ["--composed"] * composed
                t0 = time.monotonic()
                proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
                first = None
                for line in proc.stderr:  # the stream ends with the launch
                    if first is None and "[plant_sim]: starting:" in line:
                        first = time.monotonic() - t0
                if proc.wait(timeout=120) != 0 or first is None:
                    raise RuntimeError(f"the start-up run failed: {' '.join(cmd)}")
                times.append(first)
        out["composed" if composed else "three_processes"] = times
    return out
