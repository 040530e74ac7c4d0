"""Issue 3's acceptance on the full paper scenario: the distributed demo (three processes over DDS,
recorded live) meets every figure of issue 2 in lockstep at 1 kHz and in realtime at 200 Hz.
About three minutes of wall time (lockstep runs below real time on this machine; see README)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest


@pytest.mark.parametrize(
    "mode,extra",
    [("lockstep", []), ("realtime", ["--control-rate", "200"])],
)
def test_distributed_demo_meets_the_core_figures(tmp_path, mode, extra):
    out = tmp_path / mode
    cmd = [sys.executable, "-m", "spfp_bringup.cli", "demo", "--nominal", "--no-figures", "--mode", mode, *extra]
    res = subprocess.run([*cmd, "--out", str(out)], capture_output=True, text=True, timeout=900)
    assert res.returncode == 0, res.stderr[-3000:]
    m = json.loads((out / "metrics.json").read_text())
    failed = [c for c in m["checks"] if not c["pass"]]
    assert not failed, failed
    assert m["plant"] == "nominal"
