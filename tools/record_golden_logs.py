"""Record the embedded runs' logs that tests/test_golden_logs.py compares against (tests/data/golden_*.npz).

Each file holds, for one full run of a scenario: every STRIDE-th row of the RunLog (all columns), the sum of
every column over all steps, and the row count. Run it only to accept a deliberate change of behaviour:
    ./spfp python tools/record_golden_logs.py
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from spfp_core.runs.embedded import EmbeddedRun
from spfp_core.runs.scenario import Uncertainty, default_scenario_path, load_scenario

STRIDE = 40
DATA = Path(__file__).resolve().parent.parent / "tests" / "data"


def golden_cases() -> dict[str, object]:
    """name -> scenario of the runs kept as golden logs."""
    paper = load_scenario(default_scenario_path())
    spline = load_scenario(default_scenario_path().parent / "spline_example.yaml")
    return {
        "nominal": paper.with_options(uncertainty=Uncertainty()),
        "seed1": paper,
        "observer": paper.with_options(arm_gains=replace(paper.arm_gains, observer_bandwidth=100.0)),
        "spline": spline,
        "hold": paper.with_options(discretization="hold"),  # the paper's law held, seed 1
    }


def summarize(data: np.ndarray) -> dict[str, np.ndarray]:
    return {"rows": data[::STRIDE].copy(), "sums": data.sum(axis=0), "n": np.array(len(data))}


def main(names: list[str]) -> None:
    for name, sc in golden_cases().items():
        if names and name not in names:
            continue
        log = EmbeddedRun(sc).run()
        np.savez_compressed(DATA / f"golden_{name}.npz", **summarize(log.data))
        print(f"{name}: {len(log.data)} steps")


if __name__ == "__main__":
    main(sys.argv[1:])
