"""A member's process killed (SIGKILL) in a realtime run of team4 over DDS, a process per member: the
launch says so and goes on, the three members left stay on their paths and keep their two edges (over the
steps the realtime recorder took: at least 90 % of the window's), base2_arm2 gone with arm2, arm1 saying
"teammate lost"; the launch exits 1 at the end. How well they stay synchronized in realtime depends on this
2-core host's stalls (docs/status.md): the uncertain limits are the simulated-time test's
(test_team_member_loss.py), and the figures of an idle run here are in docs/nodes.md."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading

import numpy as np
import pytest
import yaml
from rosbags.highlevel import AnyReader
from spfp_bags.msgdefs import typestore
from spfp_bags.team_bag import read_team_log

from spfp_core.runs.scenario import SCENARIOS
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
    return _kill_member(cmd, "arm2", lambda line: (now := re.search(r"t = ([0-9.]+) of", line)) is not None
                        and float(now.group(1)) >= KILL_AT) + (bag,)  # fmt: skip


def _kill_member(cmd: list[str], member: str, when) -> tuple[int, str, bool]:  # noqa: ANN001
    """Run the launch `cmd`, SIGKILL `member`'s controller at the first line of the launch's stderr for
    which `when(line)` holds; (exit code, stderr, whether it was killed). The launch is killed after 240 s."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    watchdog = threading.Timer(240.0, proc.kill)
    watchdog.start()
    pid, killed, lines = None, False, []
    assert proc.stderr is not None
    try:
        for line in proc.stderr:  # (ends when the launch does)
            lines.append(line)
            found = re.search(rf"{member}_controller \(pid (\d+)\)", line)
            pid = int(found.group(1)) if found else pid
            if not killed and pid is not None and when(line):
                os.kill(pid, signal.SIGKILL)
                killed = True
        proc.wait(timeout=60)
    finally:
        watchdog.cancel()
    return proc.returncode, "".join(lines), killed


@pytest.fixture(scope="module")
def killed(tmp_path_factory):
    return _launch(tmp_path_factory.mktemp("killed"))


def _largest(x: np.ndarray) -> float:
    """The largest |x| over the steps recorded, once at least 90 % of them were (team_metrics' rule)."""
    have = np.isfinite(x)
    assert have.mean() >= 0.9, f"only {have.mean():.0%} of the window's steps recorded"
    return float(np.max(np.abs(x[have])))


def _last_seen(log, member: int) -> float:  # noqa: ANN001
    """The time [s] of the member's last recorded path state."""
    return float(log.t[np.flatnonzero(np.isfinite(log.eta1[:, member]))[-1]])


def test_a_killed_member_is_said_and_the_run_goes_on_to_its_end(killed):
    code, err, killed_ok, bag = killed
    assert killed_ok, err[-3000:]
    assert code == 1, err[-3000:]
    assert "arm2_controller exited with code -9: the team goes on without arm2" in err
    assert "ended before the run: arm2_controller" in err
    assert re.search(rf"simulated {DURATION:g} s", err), err[-3000:]  # (to its end)


def test_the_three_left_stay_on_their_paths_synchronized_among_themselves(killed):
    code, err, killed_ok, bag = killed
    log = read_team_log(bag)
    names = ("base1", "base2", "arm1", "arm2")
    i = {n: names.index(n) for n in names}
    gone = _last_seen(log, i["arm2"])  # (the bag's own account of when arm2 was killed)
    assert KILL_AT <= gone < CHECK[0] - 2.0, gone
    assert np.isfinite(log.eta1[(log.t > 1.0) & (log.t < KILL_AT - 1.0), i["arm2"]]).mean() >= 0.9  # there till then
    w = (log.t >= CHECK[0]) & (log.t <= CHECK[1])
    for n in ("base1", "base2", "arm1"):
        assert _largest(log.distance[w, i[n]]) < 5e-3, n  # on its path, degraded or not (as test_team_hosts)
    for j in (0, 1):  # team4's edges among the three, a line and a periodic: still evaluated, every step
        assert np.isfinite(log.g[w, j]).mean() >= 0.9
    assert np.isnan(log.g[w, 2]).all()  # base2_arm2: gone with arm2
    flags = []
    with AnyReader([bag], default_typestore=typestore()) as reader:
        conns = [c for c in reader.connections if c.topic == "/arm1/sync_status"]
        for c, _, raw in reader.messages(connections=conns):
            m = reader.deserialize(raw, c.msgtype)
            flags.append((m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec, m.team))
    late = [team for t, team in flags if CHECK[0] <= t <= CHECK[1]]
    assert late and all(team == TEAM_PEER_LOST for team in late)  # arm1 says its team lost a member


def test_a_member_that_exits_before_the_run_begins_ends_the_launch_at_once(tmp_path):
    """The plant waits for every member before step 0: a member gone then cannot be gone on without."""
    cmd = [sys.executable, "-m", "spfp_bringup.cli", "launch", "--scenario", str(TEAM4), "--nominal",
           "--duration", "5"]  # fmt: skip
    code, err, killed_ok = _kill_member(cmd, "base1", lambda line: "started" in line)
    assert killed_ok, err[-3000:]
    assert code == 1 and "base1_controller exited with code -9" in err, err[-3000:]
    assert "goes on without" not in err and "simulated 5 s" not in err
