"""The embedded runs reproduce the recorded logs of tests/data (tools/record_golden_logs.py) to 1e-12: the
nominal paper run, seed 1 of its uncertainty, the disturbance observer on, and the spline example. Every
40th step is compared column by column, and every column's sum over all steps."""

from __future__ import annotations

import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from spfp_core.runs.embedded import EmbeddedRun

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tools"))
from record_golden_logs import DATA, STRIDE, golden_cases  # noqa: E402

CASES = golden_cases()


def _data(name: str) -> np.ndarray:
    """One case's whole log, in a worker process."""
    return EmbeddedRun(golden_cases()[name]).run().data


@pytest.fixture(scope="module")
def logs() -> dict[str, np.ndarray]:
    """Every case's log, two at a time (the runs are independent; this host has two cores)."""
    names = sorted(CASES)
    with ProcessPoolExecutor(max_workers=2) as ex:
        return dict(zip(names, ex.map(_data, names), strict=True))


@pytest.mark.parametrize("name", sorted(CASES))
def test_the_embedded_run_reproduces_its_recorded_log(name, logs):
    want = np.load(DATA / f"golden_{name}.npz")
    data = logs[name]
    assert len(data) == int(want["n"])
    rows = data[::STRIDE]
    bad = np.argwhere(np.abs(rows - want["rows"]) > 1e-12)
    assert bad.size == 0, f"first difference at step {bad[0][0] * STRIDE}, column {bad[0][1]}"
    np.testing.assert_allclose(data.sum(axis=0), want["sums"], rtol=0, atol=1e-12 * len(data))
