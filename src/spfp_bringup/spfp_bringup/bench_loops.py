"""Parts of `./spfp bench` beyond the embedded speed: the projection varpi per call, and realtime mode's
state-to-command latency over DDS (plant_sim measures it: from the moment it published step k's state to
the arrival of each controller's command for step k, wall clock)."""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

import numpy as np

from spfp_core.embedded import EmbeddedRun
from spfp_core.scenario import Scenario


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
    from spfp_core.scenario import load_scenario

    from .cli import default_scenario
    from .launch import LaunchOptions, run_launch

    sc = load_scenario(default_scenario()).with_options(duration=seconds, control_rate=rate)
    with tempfile.TemporaryDirectory() as tmp:
        summary = Path(tmp) / "summary.json"
        opts = LaunchOptions(
            default_scenario(), mode="realtime", duration=seconds, control_rate=rate, nominal=True, summary_file=summary
        )
        if run_launch(opts, sc) != 0 or not summary.is_file():
            raise RuntimeError(f"the realtime run at {rate:g} Hz failed")
        run = json.loads(summary.read_text())
    run["rate_hz"] = rate
    return run
