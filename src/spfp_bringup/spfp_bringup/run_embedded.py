"""The main job, embedded: run a scenario in one process, write the bag, then metrics and figures
from the bag."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from spfp_bags.bag_read import BagError, bag_recording, bag_scenario_text, read_trace
from spfp_bags.bag_write import write_bag

from spfp_core.runs.embedded import EmbeddedRun
from spfp_core.runs.metrics import compute_metrics, distances
from spfp_core.runs.scenario import Scenario, parse_scenario, scenario_text

from .progress import Progress


@dataclass(frozen=True)
class RunResult:
    out: Path
    metrics: dict[str, Any]
    sim_seconds: float


def run_embedded(sc: Scenario, raw_text: str, out: Path, figures: bool = True) -> RunResult:
    """Simulate, record to out/bag, analyse the bag into out/metrics.json and out/figures/."""
    import time

    out.mkdir(parents=True, exist_ok=False)
    run = EmbeddedRun(sc)
    bar = Progress("simulate")
    t0 = time.perf_counter()
    log = run.run(progress=bar)
    sim_seconds = time.perf_counter() - t0
    bar.done()
    text = scenario_text(sc, raw_text)
    every = max(1, int(round(sc.control_rate / sc.record_rate)))
    bar = Progress("record bag")
    write_bag(log, out / "bag", text, every=every, progress=bar)
    bar.done()
    return analyse(out / "bag", out, figures=figures, sim_seconds=sim_seconds)


def analyse(
    bag: Path, out: Path, figures: bool = True, sim_seconds: float = math.nan, scenario: Scenario | None = None
) -> RunResult:
    """metrics.json (and figures) from a bag; the scenario comes from the bag unless given."""
    if scenario is None:
        text = bag_scenario_text(bag)
        if text is None:
            raise BagError(
                f"{bag}: the bag holds no scenario (custom_data or /spfp/scenario); pass one with --scenario"
            )
        scenario = parse_scenario(yaml.safe_load(text), source=f"{bag} (the scenario stored in the bag)")
    bar = Progress("analyse bag")
    bar(0.0)
    trace = read_trace(bag)
    bar(0.4)
    da, db = distances(trace, scenario)
    bar(0.7)
    metrics = compute_metrics(trace, scenario, da, db)
    metrics["bag"] = str(bag)
    metrics["recording"] = bag_recording(bag)  # its recorder's count of missing steps, if it made one
    metrics["sim_wall_time_s"] = sim_seconds
    metrics["sim_real_time_factor"] = scenario.duration / sim_seconds if sim_seconds == sim_seconds else None
    out.mkdir(parents=True, exist_ok=True)
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    if figures:
        from spfp_viz.figures import draw_figures  # matplotlib: only when figures are drawn

        draw_figures(trace, scenario, da, db, out / "figures")
    bar.done()
    return RunResult(out, metrics, sim_seconds)
