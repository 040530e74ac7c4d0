"""team4 in realtime at 200 Hz on hosts of its own (`./spfp launch --hosts`: the plant, each member's
controller, the recorder and the launcher's own node each in a network namespace, DDS over UDP between
them), the paper's uncertain plants: the bag's figures meet the team's uncertain limits (`./spfp plot`)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from netns import unavailable

from spfp_core.scenario import SCENARIOS

WHY = unavailable()
pytestmark = [pytest.mark.ros, pytest.mark.skipif(WHY is not None, reason=f"no test hosts: {WHY}")]

TEAM4 = SCENARIOS / "team4.yaml"


def _spfp(*args: str, timeout: float = 400) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "spfp_bringup.cli", *args], capture_output=True, text=True, timeout=timeout
    )


def test_team4_in_realtime_on_hosts_of_its_own_meets_the_uncertain_figures(tmp_path):
    bag = tmp_path / "bag"
    res = _spfp("launch", "--scenario", str(TEAM4), "--mode", "realtime", "--hosts", "--record", str(bag))
    assert res.returncode == 0, res.stderr[-3000:]
    assert "on 6 hosts of this machine" in res.stderr  # the plant, four members, the recorder
    assert "switch base1_arm1:line -> base1_arm1:circle at t = 25 s" in res.stderr, res.stderr[-3000:]
    out = tmp_path / "plot"
    res = _spfp("plot", str(bag), "--out", str(out))
    assert res.returncode == 0, res.stderr[-3000:]
    m = json.loads((out / "metrics.json").read_text())
    assert m["plant"] == "uncertain" and m["passed"] is True, [c for c in m["checks"] if not c["pass"]]
