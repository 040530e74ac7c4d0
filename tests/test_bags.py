"""Issue 4: record, replay and repair rosbags with real processes over DDS on this machine.

One 10 s lockstep run at 1 kHz, recorded live (module fixture), serves the acceptance checks: no loss,
readable by rosbags and by the mcap library; played back while recorded again (MCAP and sqlite3); a
recorder killed with SIGKILL, repaired by `bag reindex`; replayed into a live arm with no unicycle."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import paper_scenario_path
from rosbags.highlevel import AnyReader

from spfp_bringup.msgdefs import typestore

STEPS = 10_000  # 10 s at 1 kHz
STREAMS = [
    "/manipulator/cmd",
    "/manipulator/joint_states",
    "/manipulator/path_state",
    "/sync/status",
    "/unicycle/cmd",
    "/unicycle/odom",
    "/unicycle/path_state",
]


def spfp(*args, timeout=240):
    return subprocess.run(
        [sys.executable, "-m", "spfp_bringup.cli", *args], capture_output=True, text=True, timeout=timeout
    )


def start(*args) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "spfp_bringup.cli", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def messages(bag: Path) -> dict[str, list[tuple[int, bytes]]]:
    """Per topic: (log time [ns], raw CDR) in the bag's order."""
    out: dict[str, list[tuple[int, bytes]]] = defaultdict(list)
    with AnyReader([bag], default_typestore=typestore()) as r:
        for conn, ns, raw in r.messages():
            out[conn.topic].append((ns, bytes(raw)))
    return out


def stamps(bag: Path, topic: str) -> np.ndarray:
    """Header stamps [ns] of every message on `topic` (Clock: its time)."""
    out = []
    with AnyReader([bag], default_typestore=typestore()) as r:
        conns = [c for c in r.connections if c.topic == topic]
        for conn, _, raw in r.messages(connections=conns):
            m = r.deserialize(raw, conn.msgtype)
            st = m.clock if topic == "/clock" else m.header.stamp
            out.append(st.sec * 1_000_000_000 + st.nanosec)
    return np.array(out, dtype=np.int64)


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> tuple[Path, Path]:
    """A 10 s lockstep run of the paper scenario at 1 kHz with a switch to the circle at 7 s, recorded
    twice at the same time: by `launch --record` (the bag's time is simulated time, from /clock) and by
    a user's `bag record` beside it (wall-clock reception times, as ros2 bag record)."""
    tmp = tmp_path_factory.mktemp("live")
    data = yaml.safe_load(paper_scenario_path().read_text())
    data.update(duration=10.0, schedule=[{"time": 0.0, "constraint": "line"}, {"time": 7.0, "constraint": "circle"}])
    sc = tmp / "scenario.yaml"
    sc.write_text(yaml.safe_dump(data))
    user = start("bag", "record", "-o", str(tmp / "user"))
    try:
        time.sleep(3.0)
        res = spfp("launch", "--scenario", str(sc), "--nominal", "--record", str(tmp / "bag"), timeout=300)
        assert res.returncode == 0, res.stderr
    finally:
        user.send_signal(signal.SIGINT)
        assert user.wait(timeout=60) == 0
    return tmp / "bag", tmp / "user"


@pytest.fixture(scope="module")
def live(run) -> Path:
    return run[0]


@pytest.fixture(scope="module")
def wall(run) -> Path:
    return run[1]


def test_a_live_10s_lockstep_recording_holds_every_message(live):
    info = yaml.safe_load((live / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["storage_identifier"] == "mcap"
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]}
    steps = np.arange(0, STEPS + 1, dtype=np.int64) * 1_000_000
    for topic in STREAMS:
        got = np.unique(stamps(live, topic))
        # every step's message is there (the states of steps 0..N, the answers to steps 0..N-1 at least)
        need = steps if topic in ("/unicycle/odom", "/manipulator/joint_states") else steps[:-1]
        assert np.isin(need, got).all(), (topic, np.setdiff1d(need, got)[:10])
        assert counts[topic] >= len(need)
    clock = np.unique(stamps(live, "/clock"))
    assert np.isin(steps[::10], clock).all()  # /clock every 10 steps
    # definitions and QoS are in the bag: rosbags decodes without our typestore, QoS as offered
    with AnyReader([live]) as r:
        conn = next(c for c in r.connections if c.topic == "/unicycle/path_state")
        msg = r.deserialize(next(r.messages(connections=[conn]))[2], conn.msgtype)
        assert msg.path_length == pytest.approx(0.41386, abs=1e-4)
        qos = conn.ext.offered_qos_profiles[0]
        assert qos.reliability.name == "RELIABLE" and qos.depth == 1000


def test_the_mcap_library_decodes_the_live_bag(live):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    info = yaml.safe_load((live / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    expected = {t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]}
    seen: dict[str, int] = defaultdict(int)
    etas = []
    with open(live / info["relative_file_paths"][0], "rb") as f:
        for _, channel, _, decoded in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            seen[channel.topic] += 1
            if channel.topic == "/manipulator/path_state":
                etas.append(decoded.eta1)
    assert dict(seen) == expected
    assert min(etas) >= 0.0 and max(etas) < 0.8281


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_play_while_recording_again_gives_the_same_messages_and_timing(wall, tmp_path, storage):
    again = tmp_path / "again"
    rec = start("bag", "record", "-o", str(again), "--storage", storage)
    try:
        time.sleep(3.0)  # the recorder subscribes to the contract topics at once; let discovery settle
        play = spfp("bag", "play", str(wall), "--rate", "1", timeout=120)
        assert play.returncode == 0, play.stderr
        time.sleep(1.0)
    finally:
        rec.send_signal(signal.SIGTERM)  # a clean close by SIGTERM, as a service manager would stop it
        assert rec.wait(timeout=60) == 0, rec.stderr.read()
    assert (again / ("again.mcap" if storage == "mcap" else "again.db3")).is_file()
    a, b = messages(wall), messages(again)
    assert set(b) == set(a)
    first_a = min(m[0][0] for m in a.values())
    first_b = min(m[0][0] for m in b.values())
    worst = 0.0
    for topic in a:
        assert len(b[topic]) == len(a[topic]), topic
        assert [raw for _, raw in b[topic]] == [raw for _, raw in a[topic]], f"{topic}: payloads differ"
        ta = np.array([ns for ns, _ in a[topic]]) - first_a
        tb = np.array([ns for ns, _ in b[topic]]) - first_b
        worst = max(worst, float(np.max(np.abs(tb - ta))) * 1e-9)
    print(f"{storage}: {sum(map(len, b.values()))} messages, worst timing difference {worst * 1e3:.2f} ms")
    assert worst <= 0.005


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_a_recorder_killed_with_sigkill_leaves_a_bag_that_reindex_repairs(wall, tmp_path, storage):
    killed = tmp_path / "killed"
    rec = start("bag", "record", "-o", str(killed), "--storage", storage)
    time.sleep(3.0)
    play = spfp("bag", "play", str(wall), timeout=120)
    assert play.returncode == 0, play.stderr
    time.sleep(0.1)
    rec.send_signal(signal.SIGKILL)  # mid-recording: the bag is never closed
    rec.wait(timeout=10)
    assert not (killed / "metadata.yaml").exists()
    assert spfp("bag", "info", str(killed)).returncode == 2  # unreadable until repaired
    res = spfp("bag", "reindex", str(killed))
    assert res.returncode == 0, res.stderr
    assert "recovered" in res.stdout
    src, got = messages(wall), messages(killed)
    end = max(m[-1][0] for m in src.values())
    for topic, msgs in src.items():
        # a prefix of what was played, and at least everything up to one second before the end
        raws = [raw for _, raw in got.get(topic, [])]
        assert raws == [raw for _, raw in msgs[: len(raws)]], topic
        assert len(raws) >= sum(1 for ns, _ in msgs if ns <= end - 1_000_000_000), topic
    assert spfp("bag", "info", str(killed)).returncode == 0
    assert spfp("bag", "reindex", str(killed)).returncode == 2  # closed now: nothing to do, and it says so


def test_bad_input_is_refused_with_exit_code_2_and_nothing_is_overwritten(live, tmp_path):
    cases = [
        (("bag", "play", str(tmp_path / "missing")), "no such bag folder"),
        (("bag", "play", str(live), "--rate", "0"), "--rate"),
        (("bag", "play", str(live), "--rate", "-2"), "--rate"),
        (("bag", "play", str(live), "--topics", "/no/such/topic"), "/no/such/topic"),
        (("bag", "play", str(live), "--remap", "/unicycle/odom"), "FROM:=TO"),
        (("bag", "play", str(live), "--start-offset", "99"), "past the bag's end"),
        (("bag", "play", str(live), "--clock", "0"), "--clock"),
        (("bag", "info", str(tmp_path / "missing")), "no such bag folder"),
        (("bag", "reindex", str(tmp_path / "missing")), "no such bag folder"),
        (("bag", "record", "--topics", "not a topic"), "invalid topic name"),
        (("bag", "record", "-a", "--topics", "/clock"), "either --topics or -a"),
        (("plot", str(tmp_path / "missing"), "--out", str(tmp_path / "figs")), "not a rosbag2 folder"),
    ]
    for args, why in cases:
        res = spfp(*args, timeout=60)
        assert res.returncode == 2, (args, res.stdout, res.stderr)
        assert why in res.stderr, (args, res.stderr)
    # a corrupt bag: metadata that is not rosbag2's, and a data file that is not MCAP
    bad = tmp_path / "corrupt"
    bad.mkdir()
    (bad / "metadata.yaml").write_text("rosbag2_bagfile_information: [1, 2\n")
    res = spfp("bag", "play", str(bad))
    assert res.returncode == 2 and "cannot be read" in res.stderr, res.stderr
    info = yaml.safe_load((live / "metadata.yaml").read_text())
    (bad / "metadata.yaml").write_text(yaml.safe_dump(info).replace(f"{live.name}.mcap", "corrupt.mcap"))
    (bad / "corrupt.mcap").write_bytes(b"\x89MCAP0\r\n" + b"\x00" * 100)
    res = spfp("bag", "play", str(bad))
    assert res.returncode == 2 and "cannot be read" in res.stderr, res.stderr
    # an existing output folder is never clobbered
    keep = tmp_path / "keep"
    keep.mkdir()
    (keep / "mine.txt").write_text("precious")
    res = spfp("bag", "record", "-o", str(keep))
    assert res.returncode == 2 and "never overwritten" in res.stderr
    assert [p.name for p in keep.iterdir()] == ["mine.txt"]
    assert (keep / "mine.txt").read_text() == "precious"


def test_replay_in_the_loop_synchronizes_a_live_arm_to_the_recorded_unicycle(live, tmp_path):
    """No unicycle controller and no unicycle plant: the recorded /unicycle/path_state (on the player's
    clock) drives a live manipulator controller and an arm-only plant_sim in realtime at 200 Hz."""
    out = tmp_path / "replay"
    res = spfp("launch", "--replay", str(live), "--nominal", "--duration", "9.5", "--record", str(out), timeout=120)
    assert res.returncode == 0, res.stderr
    got = messages(out)
    assert not got.get("/unicycle/odom") and not got.get("/unicycle/cmd")  # nothing of a live unicycle
    assert len(got["/unicycle/path_state"]) >= 9000  # the recorded one, played
    with AnyReader([out], default_typestore=typestore()) as r:
        conns = [c for c in r.connections if c.topic in ("/sync/status", "/manipulator/path_state")]
        rows = defaultdict(list)
        for conn, _, raw in r.messages(connections=conns):
            m = r.deserialize(raw, conn.msgtype)
            t = m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
            rows[conn.topic].append((t, m))
    status = rows["/sync/status"]
    t = np.array([s[0] for s in status])
    g = np.array([s[1].g for s in status])
    names = [s[1].constraint for s in status]
    line = (t >= 5.0) & (t < 7.0)
    circle = t >= 8.5
    assert line.sum() > 300 and circle.sum() > 150
    assert all(n == "line" for n, w in zip(names, line, strict=True) if w)
    assert all(n == "circle" for n, w in zip(names, circle, strict=True) if w)  # the recorded switch, followed
    assert np.abs(g[line]).max() <= 1e-3
    assert np.abs(g[circle]).max() <= 5e-3 * 0.1**2  # G3 (18) is in m^2: the nominal limit 5e-3 r^2
    dist = np.array([m.distance for tt, m in rows["/manipulator/path_state"] if tt >= 5.0])
    assert dist.max() <= 5e-5  # the arm stays within 0.05 mm of its path
    summary = {"g_line": float(np.abs(g[line]).max()), "g_circle": float(np.abs(g[circle]).max())}
    print(json.dumps(summary))
