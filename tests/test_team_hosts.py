"""team4 in realtime at 200 Hz on hosts of its own (`./spfp launch --hosts`: the plant, each member's
controller, the recorder and the launcher's own node each in a network namespace, DDS over UDP between
them), the paper's uncertain plants: the team runs across the hosts to its end, the switch taken, the bag
holds at least 90 % of every window's steps of every member, every check of `./spfp plot` applies, and no
robot leaves its path (within 5 mm). Whether the synchronization figures meet the uncertain limits depends
on this 2-core host's stalls against peer_timeout (a scripted run, docs/status.md), not asserted here."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from netns import unavailable

from spfp_core.runs.scenario import SCENARIOS

WHY = unavailable()
pytestmark = [pytest.mark.ros, pytest.mark.skipif(WHY is not None, reason=f"no test hosts: {WHY}")]

TEAM4 = SCENARIOS / "team4.yaml"


def _spfp(*args: str, timeout: float = 400) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "spfp_bringup.cli", *args], capture_output=True, text=True, timeout=timeout
    )


def test_team4_in_realtime_on_hosts_of_its_own_runs_to_its_end_on_its_paths(tmp_path):
    bag = tmp_path / "bag"
    res = _spfp("launch", "--scenario", str(TEAM4), "--mode", "realtime", "--hosts", "--record", str(bag))
    assert res.returncode == 0, res.stderr[-3000:]
    assert "on 6 hosts of this machine" in res.stderr  # the plant, four members, the recorder
    assert "switch base1_arm1:line -> base1_arm1:circle at t = 25 s" in res.stderr, res.stderr[-3000:]
    out = tmp_path / "plot"
    res = _spfp("plot", str(bag), "--out", str(out))
    assert res.returncode == 0, res.stderr[-3000:]
    m = json.loads((out / "metrics.json").read_text())
    assert m["plant"] == "uncertain"
    assert all(c["pass"] is not None for c in m["checks"]), [c for c in m["checks"] if c["pass"] is None]
    for c in m["checks"]:
        if " distance on " in c["name"]:
            assert c["value"] < 5e-3, c  # on its path, degraded or not
