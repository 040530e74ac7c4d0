"""A member's process killed (SIGKILL) in a realtime run of team4 over DDS: the launch says so and goes on,
and the three members left stay on their paths, synchronized among themselves (the bag's figures against
the issue's uncertain limits), each saying "teammate lost"; the launch exits 1 at the end."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml
from rosbags.highlevel import AnyReader
from spfp_bags.msgdefs import typestore
from spfp_bags.team_bag import read_team_log

from spfp_core.scenario import SCENARIOS
from spfp_core.team.messages import TEAM_PEER_LOST

pytestmark = pytest.mark.ros

TEAM4 = SCENARIOS / "team4.yaml"
RATE, DURATION = 200.0, 24.0  # [Hz], [s]: before team4's switch at 25 s
KILL_AT = 14.0  # [s, simulated] arm2's controller killed once the plant's progress says so
CHECK = (18.0, 23.5)  # [s] the survivors' window


def _launch(tmp_path):  # noqa: ANN001, ANN202
    data = yaml.safe_load(TEAM4.read_text())
    path = tmp_path / "team4.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    bag = tmp_path / "bag"
    cmd = [sys.executable, "-m", "spfp_bringup.cli", "launch", "--scenario", str(path), "--mode", "realtime",
           "--control-rate", str(RATE), "--duration", str(DURATION), "--record", str(bag)]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    pid, killed_at, lines = None, None, []
    deadline = time.monotonic() + 240.0
    assert proc.stderr is not None
    for line in proc.stderr:  # (ends when the launch does)
        lines.append(line)
        found = re.search(r"arm2_controller \(pid (\d+)\)", line)
        pid = int(found.group(1)) if found else pid
        now = re.search(r"t = ([0-9.]+) of", line)
        if killed_at is None and pid is not None and now and float(now.group(1)) >= KILL_AT:
            os.kill(pid, signal.SIGKILL)
            killed_at = float(now.group(1))
        if time.monotonic() > deadline:
            proc.kill()
            break
    proc.wait(timeout=60)
    return proc.returncode, "".join(lines), bag, killed_at


@pytest.fixture(scope="module")
def killed(tmp_path_factory):
    return _launch(tmp_path_factory.mktemp("killed"))


def test_a_killed_member_is_said_and_the_run_goes_on_to_its_end(killed):
    code, err, bag, killed_at = killed
    assert killed_at is not None and killed_at < CHECK[0] - 3.0, err[-3000:]
    assert code == 1, err[-3000:]
    assert "arm2_controller exited with code -9: the team goes on without arm2" in err
    assert "ended before the run: arm2_controller" in err
    assert re.search(rf"simulated {DURATION:g} s", err), err[-3000:]  # (to its end)


def test_the_three_left_stay_on_their_paths_synchronized_among_themselves(killed):
    code, err, bag, killed_at = killed
    log = read_team_log(bag)
    names = ("base1", "base2", "arm1", "arm2")
    i = {n: names.index(n) for n in names}
    after = log.t > killed_at + 0.5
    assert np.isnan(log.eta1[after, i["arm2"]]).all()  # nothing of arm2 after it was killed
    w = (log.t >= CHECK[0]) & (log.t <= CHECK[1])
    for n in ("base1", "base2", "arm1"):
        d = log.distance[w, i[n]]
        assert np.all(np.isfinite(d)) and np.max(np.abs(d)) < 1e-3, n  # within 1 mm of its path
    for j, edge in enumerate(("base1_arm1", "bases")):  # team4's edges among the three: a line, a periodic
        g = log.g[w, j]
        assert np.all(np.isfinite(g)) and np.max(np.abs(g)) <= 1.5e-2, edge
    e_v = log.e_v[w]
    assert np.all(np.isfinite(e_v)) and np.max(np.abs(e_v)) <= 2e-3
    flags = []
    with AnyReader([bag], default_typestore=typestore()) as reader:
        conns = [c for c in reader.connections if c.topic == "/arm1/sync_status"]
        for c, _, raw in reader.messages(connections=conns):
            m = reader.deserialize(raw, c.msgtype)
            flags.append((m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec, m.team))
    late = [team for t, team in flags if CHECK[0] <= t <= CHECK[1]]
    assert late and all(team == TEAM_PEER_LOST for team in late)  # arm1 says its team lost a member
