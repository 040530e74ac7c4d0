"""Real arms over DDS (issue 31): `./spfp launch` of an arm's scenario starts the plant and the two
controllers; in lockstep every member's every step equals the scenario's embedded run to 1e-9, the arm's
joint states carry its n joints, and `./spfp plot` reads the bag into its checks."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from spfp_bags.msgdefs import typestore
from spfp_bags.team_bag import read_team_log

from spfp_core.runs.scenario import SCENARIOS
from spfp_core.runs.team_run import TeamRecorder, team_simulator
from spfp_core.runs.team_scenario import load_team

pytestmark = pytest.mark.ros

JOINTS = {"panda": 7, "so101": 5, "ur5": 6}


@pytest.mark.parametrize("arm", sorted(JOINTS))
def test_an_arm_of_n_joints_in_lockstep_over_dds_equals_its_embedded_run(tmp_path, arm):
    bag, duration, path = tmp_path / "bag", 1.0, SCENARIOS / f"{arm}.yaml"
    res = subprocess.run(
        [sys.executable, "-m", "spfp_bringup.cli", "launch", "--scenario", str(path), "--nominal",
         "--duration", str(duration), "--record", str(bag)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    team = replace(load_team(path), duration=duration)
    steps = int(round(duration * team.control_rate))
    rec = TeamRecorder(team, steps)
    team_simulator(team, "lockstep", uncertain=False, listener=rec).run()
    log = rec.finish(team)
    got = read_team_log(bag)
    assert got.eta1.shape == log.eta1.shape == (steps + 1, 2)
    assert np.max(np.abs(got.eta1 - log.eta1)) <= 1e-9 and np.max(np.abs(got.eta2 - log.eta2)) <= 1e-9
    assert np.max(np.abs(got.g - log.g)) <= 1e-9 and np.max(np.abs(got.e_v - log.e_v)) <= 1e-9
    with AnyReader([bag], default_typestore=typestore()) as reader:
        conns = [c for c in reader.connections if c.topic == "/arm/joint_states"]
        _, _, raw = next(reader.messages(connections=conns))
        msg = reader.deserialize(raw, conns[0].msgtype)
    assert len(msg.name) == len(msg.position) == JOINTS[arm] == team.members[1].model().n
    plot = subprocess.run(
        [sys.executable, "-m", "spfp_bringup.cli", "plot", str(bag), "--out", str(tmp_path / "plot")],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert plot.returncode in (0, 1), plot.stderr[-3000:]  # 1 s: the windows are n/a, none may crash
    report = json.loads((tmp_path / "plot" / "metrics.json").read_text())["arms"]["arm"]
    assert len(report["closest_to_limit_rad"]) == len(report["effort_peak_fraction"]) == JOINTS[arm]
    assert min(report["closest_to_limit_rad"]) > 0 and 0 < max(report["effort_peak_fraction"]) < 1
    assert report["clipped_steps"] == 0 and "closest to a joint limit" in plot.stdout
