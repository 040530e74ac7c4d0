"""Issue 4: record, replay and repair rosbags with real processes over DDS on this machine.

One 10 s lockstep run at 1 kHz, recorded live (module fixture), serves the acceptance checks: no loss,
its chunks zstd-compressed and readable by rosbags and by the mcap library; equal to the embedded run to
1e-9; replayed into a live arm with no unicycle. Bags written by the embedded run are played while
recorded again (MCAP) and into a recorder killed with SIGKILL (MCAP and sqlite3), then repaired by `bag
reindex`."""

from __future__ import annotations

import contextlib
import json
import select
import signal
import subprocess
import sys
import time
from collections import defaultdict
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
import yaml
from clock_wait import ClockWaiter
from clockwatch import ClockWatch
from conftest import paper_scenario_path
from lockstep_check import assert_lockstep_equals_embedded
from rosbags.highlevel import AnyReader
from spfp_bags.bag_compare import compare, header_stamps, messages, missing_steps, stamp_gaps
from spfp_bags.bag_read import bag_recording, read_trace
from spfp_bags.msgdefs import typestore

pytestmark = pytest.mark.ros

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


# the player starts once the test's recorder (`bag record`'s node) subscribes to what it plays: a recorder of
# a topic not yet on the graph subscribes only when the player's publisher appears
WAIT_FOR_RECORDER = ("--wait-for-node", "spfp_recorder")


def spfp(*args, timeout=240):
    return subprocess.run(
        [sys.executable, "-m", "spfp_bringup.cli", *args], capture_output=True, text=True, timeout=timeout
    )


def start(*args) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "spfp_bringup.cli", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def _chunk_compressions(data_file: Path) -> set[str]:
    """The compression field of an MCAP file's chunk records, as the mcap library reads them (up to the
    cut of a killed recorder's file)."""
    from mcap.exceptions import McapError
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader

    seen = set()
    with data_file.open("rb") as f, contextlib.suppress(McapError):
        for r in StreamReader(f, emit_chunks=True).records:
            if isinstance(r, Chunk):
                seen.add(r.compression)
    return seen


def _wait_for_line(proc: subprocess.Popen, text: str, timeout: float) -> None:
    """Until a line of `proc`'s stderr holds `text` (AssertionError after `timeout` s or at its exit)."""
    end = time.monotonic() + timeout
    seen = []
    while time.monotonic() < end:
        if not select.select([proc.stderr], [], [], 0.5)[0]:
            continue
        line = proc.stderr.readline()
        if not line:
            break
        seen.append(line)
        if text in line:
            return
    raise AssertionError(f"no {text!r} from {proc.args} within {timeout} s: {seen}")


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
        _wait_for_line(user, "recording to", 30.0)  # its node is up: it subscribes as the topics appear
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
    # every step's message is there: the states of steps 0..N and their answers (the run ends once step N
    # is answered)
    assert missing_steps(live, STEPS, 1_000_000, last_answered=True) == dict.fromkeys(STREAMS, 0)
    assert all(counts[topic] >= STEPS for topic in STREAMS)
    steps = np.arange(0, STEPS + 1, dtype=np.int64) * 1_000_000
    clock = np.unique(header_stamps(live, "/clock"))
    assert np.isin(steps[::10], clock).all()  # /clock every 10 steps
    # definitions and QoS are in the bag: rosbags decodes without our typestore, QoS as offered
    with AnyReader([live]) as r:
        conn = next(c for c in r.connections if c.topic == "/unicycle/path_state")
        msg = r.deserialize(next(r.messages(connections=[conn]))[2], conn.msgtype)
        assert msg.path_length == pytest.approx(0.41386, abs=1e-4)
        qos = conn.ext.offered_qos_profiles[0]
        assert qos.reliability.name == "RELIABLE" and qos.depth == 1000


def test_plot_reads_the_scenario_a_users_recorder_took_from_the_controllers_topic(wall, tmp_path):
    # `bag record` writes no custom_data: the scenario comes from the latched /spfp/scenario, as run
    info = yaml.safe_load((wall / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert "spfp.scenario" not in (info.get("custom_data") or {})
    res = spfp("plot", str(wall), "--out", str(tmp_path / "figs"))
    assert res.returncode == 0, res.stderr
    m = json.loads((tmp_path / "figs" / "metrics.json").read_text())
    assert m["plant"] == "nominal"  # the launch's --nominal, not the file's uncertainty
    assert [(s["time_s"], s["to"]) for s in m["switches"]] == [(7.0, "circle")]
    assert len(list((tmp_path / "figs" / "figures").glob("*.png"))) == 5


def test_a_users_recorder_beside_a_lockstep_launch_reports_the_steps_it_missed(wall):
    # it cannot hold the loop; the period comes from the recorded /spfp/scenario
    rec = bag_recording(wall)
    assert rec is not None and rec["period_s"] == pytest.approx(1e-3)
    found = {t: stamp_gaps(wall, t, 1_000_000) for t in STREAMS if t != "/clock"}
    assert rec["missing_steps"] == {t: n for t, n in sorted(found.items()) if n}
    assert rec["complete"] is (not any(found.values()))


def test_the_live_lockstep_run_of_three_processes_equals_the_embedded_run(live):
    # the switch to the circle at 7 s takes effect at step 7000 on both sides (test_distributed.py: composed)
    assert_lockstep_equals_embedded(live, live.parent / "scenario.yaml", (7000, "circle"))


def test_the_live_bag_reads_the_same_by_columns_as_message_by_message(live):
    from trace_compare import assert_traces_equal

    assert_traces_equal(read_trace(live), read_trace(live, columns=False))  # republished states included


def test_the_mcap_library_decodes_the_live_bag(live):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    info = yaml.safe_load((live / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    expected = {t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]}
    assert _chunk_compressions(live / info["relative_file_paths"][0]) == {"zstd"}  # the recorder's chunks
    seen: dict[str, int] = defaultdict(int)
    etas = []
    with open(live / info["relative_file_paths"][0], "rb") as f:
        for _, channel, _, decoded in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            seen[channel.topic] += 1
            if channel.topic == "/manipulator/path_state":
                etas.append(decoded.eta1)
    assert dict(seen) == expected
    assert min(etas) >= 0.0 and max(etas) < 0.8281


def test_play_while_recording_again_gives_the_same_messages_and_timing(medium, tmp_path):
    # the sqlite3 storage records in the SIGKILL test below
    storage = "mcap"
    again = tmp_path / "again"
    with ClockWatch() as watch:
        rec = start("bag", "record", "-o", str(again), "--storage", storage)
        try:
            _wait_for_line(rec, "recording to", 30.0)  # the player waits for its subscriptions (--wait-for-node)
            play = spfp("bag", "play", str(medium), "--rate", "1", *WAIT_FOR_RECORDER, timeout=120)
            assert play.returncode == 0, play.stderr
            time.sleep(1.0)
        finally:
            rec.send_signal(signal.SIGTERM)  # a clean close by SIGTERM, as a service manager would stop it
            assert rec.wait(timeout=60) == 0, rec.stderr.read()
    assert (again / ("again.mcap" if storage == "mcap" else "again.db3")).is_file()
    # the player follows the original's stored stamps on the monotonic clock; the new recording stamps on the
    # wall clock: put on the monotonic clock before comparing (the figures below say how far the wall clock
    # moved against it meanwhile)
    a, b = messages(medium), watch.on_monotonic(messages(again))
    differ, dt = compare(a, b)
    assert differ == [], f"count or payloads differ on {differ}"
    assert len(dt) == sum(map(len, a.values()))
    late = np.abs(dt - np.median(dt))
    order = np.argsort(np.concatenate([[ns for ns, _ in a[t]] for t in a if a[t]]))
    drift = np.polyfit(np.arange(len(dt)) / len(dt), dt[order], 1)[0]  # over the whole bag
    print(
        f"{storage}: {len(dt)} messages; timing p99 {np.percentile(late, 99) * 1e3:.2f} ms, "
        f"max {late.max() * 1e3:.1f} ms, drift {drift * 1e3:.2f} ms; wall clock moved {watch.wander_ms:.2f} ms; "
        f"player: {play.stderr.strip().splitlines()[-1]}"
    )
    # the p99 <= 5 ms figure is the benchmark's (`./spfp bench --bag`, docs/performance.md), not this test's: this host
    # stalls a process for tens of ms now and then (a CI run: the player itself up to 74 ms late, p99 10.8 ms),
    # so the test bounds the bulk of the timeline and the catch-up after a stall
    assert np.median(late) <= 0.002
    assert np.percentile(late, 95) <= 0.010
    assert late.max() <= 0.5


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_a_recorder_killed_with_sigkill_leaves_a_bag_that_reindex_repairs(medium, tmp_path, storage):
    killed = tmp_path / "killed"
    rec = start("bag", "record", "-o", str(killed), "--storage", storage)
    _wait_for_line(rec, "recording to", 30.0)
    play = spfp("bag", "play", str(medium), *WAIT_FOR_RECORDER, timeout=120)
    assert play.returncode == 0, play.stderr
    time.sleep(0.1)
    rec.send_signal(signal.SIGKILL)  # still recording: the bag is never closed
    rec.wait(timeout=10)
    assert not (killed / "metadata.yaml").exists()
    if storage == "mcap":  # a bag of compressed chunks, repaired into one
        assert _chunk_compressions(killed / "killed.mcap") == {"zstd"}
    assert spfp("bag", "info", str(killed)).returncode == 2  # unreadable until repaired
    res = spfp("bag", "reindex", str(killed))
    assert res.returncode == 0, res.stderr
    assert "recovered" in res.stdout
    if storage == "mcap":
        assert _chunk_compressions(killed / "killed.mcap") == {"zstd"}
    src, got = messages(medium), messages(killed)
    end = max(m[-1][0] for m in src.values())
    for topic, msgs in src.items():
        # a prefix of what was played, and at least everything up to one second before the end
        raws = [raw for _, raw in got.get(topic, [])]
        assert raws == [raw for _, raw in msgs[: len(raws)]], topic
        assert len(raws) >= sum(1 for ns, _ in msgs if ns <= end - 1_000_000_000), topic
    assert spfp("bag", "info", str(killed)).returncode == 0
    assert spfp("bag", "reindex", str(killed)).returncode == 2  # closed now: nothing to do, and it says so


_READY_PROBE = """
import sys, time, rclpy
from nav_msgs.msg import Odometry
from std_srvs.srv import Trigger
rclpy.init(); n = rclpy.create_node("ready_probe")
def listed(): return any(name == "/ready_rec/ready" for name, _ in n.get_service_names_and_types())
end = time.monotonic() + 30.0
while "ready_rec" not in n.get_node_names():  # the recorder is up ...
    assert time.monotonic() < end, "no recorder"
    rclpy.spin_once(n, timeout_sec=0.05)
end = time.monotonic() + 2.0
while time.monotonic() < end:  # ... and not ready while /unicycle/odom has no publisher
    rclpy.spin_once(n, timeout_sec=0.05)
    assert not listed(), "ready before any publisher"
n.create_publisher(Odometry, "/unicycle/odom", 10)
c = n.create_client(Trigger, "/ready_rec/ready")
assert c.wait_for_service(timeout_sec=20), "never ready"
f = c.call_async(Trigger.Request()); rclpy.spin_until_future_complete(n, f, timeout_sec=10)
print(f.result().message)
"""


def test_the_launch_recorder_is_ready_only_once_its_topics_have_a_matched_publisher(tmp_path):
    """What `launch --record`'s plant waits for before step 0 (docs/bags.md)."""
    rec = subprocess.Popen(
        [sys.executable, "-m", "spfp_bags.bag_record", str(tmp_path / "bag"), "/unicycle/odom",
         "--node-name", "ready_rec", "--ready-when-matched", "/unicycle/odom"],
        stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        probe = subprocess.run([sys.executable, "-c", _READY_PROBE], capture_output=True, text=True, timeout=90)
        assert probe.returncode == 0 and probe.stdout.strip() == "recording", probe.stderr
    finally:
        rec.send_signal(signal.SIGINT)
        assert rec.wait(timeout=30) == 0, rec.stderr.read()


_SWEEP = """
import sys, time, rclpy
from pathlib import Path
from spfp_bags.bag_record import BagRecorder
from spfp_msgs.msg import UnicycleCommand
from spfp_ros.topics import STREAM_QOS
rclpy.init()
from builtin_interfaces.msg import Time
from spfp_ros.topics import PROGRESS_QOS
rec = BagRecorder(
    Path(sys.argv[1]), ["/unicycle/cmd"], use_sim_time=True, node_name="sweep_rec", period_ns=1_000_000,
    progress_topics=("/unicycle/cmd",), lockstep=True,
)
node = rclpy.create_node("sweep_pub")
pub = node.create_publisher(UnicycleCommand, "/unicycle/cmd", STREAM_QOS)
heard = []
node.create_subscription(Time, "/sweep_rec/progress", lambda m: heard.append(m.nanosec), PROGRESS_QOS)
end = time.monotonic() + 20.0
while pub.get_subscription_count() < 1:
    assert time.monotonic() < end, "no recorder matched"
    time.sleep(0.02)
for k in range(50):
    m = UnicycleCommand()
    m.header.stamp.nanosec = k * 1_000_000
    pub.publish(m)
taken, end = 0, time.monotonic() + 20.0
while taken < 50 and time.monotonic() < end:  # no executor: only the sweep takes what is queued
    taken += rec.maybe_sweep(0.0)
    time.sleep(0.02)
end = time.monotonic() + 10.0  # nothing new: the progress is sent again every 0.1 s (once before)
while len(heard) < 4 and time.monotonic() < end:
    rec.maybe_send_progress()
    rclpy.spin_once(node, timeout_sec=0.01)
print(taken, rec.counts["/unicycle/cmd"], len(heard) >= 4 and set(heard) == {49_000_000})
rec.close()
"""


def test_the_recorder_takes_what_is_queued_for_it_and_repeats_its_progress(tmp_path):
    """The EventsExecutor takes as many messages as the middleware reported; the sweep takes what is queued
    besides. The progress is sent again while it stands still: a plant that missed it would otherwise wait
    until it gives the recorder up (seen with four cores' worth of busy loops beside a composed run)."""
    res = subprocess.run(
        [sys.executable, "-c", _SWEEP, str(tmp_path / "bag")], capture_output=True, text=True, timeout=90
    )
    assert res.returncode == 0 and res.stdout.split() == ["50", "50", "True"], res.stderr[-2000:]


def test_bad_input_is_refused_with_exit_code_2_and_nothing_is_overwritten(live, wall, tmp_path):
    cases = [
        (("bag", "play", str(live), "--remap", "/unicycle/odom:=not a topic"), "invalid topic name"),
        (("launch", "--replay", str(wall)), "not its simulated stamps"),  # a wall-clock bag cannot drive nodes
        (("launch", "--replay", str(live), "--composed"), "--composed is for the team"),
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
    with ThreadPoolExecutor(max_workers=3) as ex:  # independent commands: three at a time
        results = list(ex.map(lambda case: spfp(*case[0], timeout=60), cases))
    for (args, why), res in zip(cases, results, strict=True):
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
    # the recorded one, played (about 9,500 path states). The launch's recorder takes about 4,000 messages/s
    # here (the played path states and /clock at 1 kHz, the arm's topics at 200 Hz); with the other core
    # busy it fell more than its writers' 1 s of history behind and lost some (CI: 8100 and 8383 kept)
    assert len(got["/unicycle/path_state"]) >= 5000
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
    # the line window starts 1 s after the recorded unicycle's start-up ended (4.81 s), where its acceleration
    # along its path stepped from 0 to -0.12 m/s^2: the arm learns it from the path states, up to a control
    # period (5 ms) plus the 2 ms difference late (|G2| 1.8e-3 at 5.06 s in one run, 4e-4 at 5.8 s)
    line = (t >= 5.8) & (t < 7.0)
    circle = t >= 8.5
    # 240 and 200 steps at 200 Hz; a plant stalled on a busy host skips what the clock passed meanwhile
    # (seen in CI: 95 of the circle's 200 steps)
    assert line.sum() > 100 and circle.sum() > 80, (line.sum(), circle.sum())
    assert all(n == "line" for n, w in zip(names, line, strict=True) if w)
    assert all(n == "circle" for n, w in zip(names, circle, strict=True) if w)  # the recorded switch, followed
    team = np.array([s[1].team for s in status])
    age = np.array([s[1].peer_age for s in status])
    print(
        f"g line {np.abs(g[line]).max():.3g}, circle {np.abs(g[circle]).max():.3g}; steps not synchronized: "
        f"{int(np.count_nonzero(team))} (first at t = {t[np.argmax(team != 0)] if team.any() else None}), "
        f"peer age max {age.max():.3f} s"
    )
    # realtime on the player's clock. The player plays by header stamp (the bag's log times lag the stamps
    # by as much as its recorder lagged: 0.5 s in a CI run) and its clock waits for it when it stalls, so the
    # arm has every path state up to its time (peer age <= 3 ms measured, also with the player stopped for
    # 0.5 s). What remains is the arm's own processes stalling on a busy host: stopping the plant for 0.3 s
    # made |G2| 0.12, back under 1.5e-3 within 1.7 s (the follower law, at the rate of (20)). Such a stall
    # shows as a peer age away from 0 or as a gap in the arm's status stamps (the controller skipped states):
    # |G2| <= 1.2e-3 (calm runs: 2.6e-4) and |G3| <= 5e-3 r^2 wherever nothing of the kind came in the 2.5 s
    # before, and at least one of the two windows must have such steps.
    stamps_ns = np.array([s[1].header.stamp.sec * 1_000_000_000 + s[1].header.stamp.nanosec for s in status])
    gaps = np.diff(stamps_ns) > 7_500_000  # 1.5 control periods at 200 Hz
    marks = np.sort(np.concatenate([t[np.abs(age) > 0.05], t[1:][gaps]]))
    recent = np.searchsorted(marks, t, side="right") - np.searchsorted(marks, t - 2.5, side="left") > 0
    calm = line & ~recent
    calm_circle = circle & ~recent
    print(
        f"disturbances (|peer age| > 0.05 s or a status gap): {len(marks)}; calm steps on the line window: "
        f"{int(calm.sum())}, on the circle window: {int(calm_circle.sum())}"
    )
    assert calm.sum() + calm_circle.sum() >= 100, "fewer than 100 steps of the two windows were calm"
    if calm.any():
        assert np.abs(g[calm]).max() <= 1.2e-3
    if calm_circle.any():  # G3 (18) is in m^2
        assert np.abs(g[calm_circle]).max() <= 5e-3 * 0.1**2
    # and throughout, whatever stalled: the team stays near its constraint (the plant stopped for 0.3 s: 0.12)
    assert np.abs(g[line]).max() <= 0.3 and np.abs(g[circle]).max() <= 0.3 * 0.1**2
    # the arm within 0.05 mm of its path on the calm steps from 5 s; throughout within 5 mm (a run with one
    # core kept busy: 6 stalls of the arm's processes, the arm 0.94 mm off meanwhile, holding a torque command
    # for longer than a period)
    pt = np.array([tt for tt, _ in rows["/manipulator/path_state"]])
    dist = np.array([m.distance for _, m in rows["/manipulator/path_state"]])
    stalled = np.searchsorted(marks, pt, side="right") - np.searchsorted(marks, pt - 2.5, side="left") > 0
    assert np.count_nonzero((pt >= 5.0) & ~stalled) >= 100
    assert dist[(pt >= 5.0) & ~stalled].max() <= 5e-5
    assert dist[pt >= 5.0].max() <= 5e-3
    summary = {"g_line": float(np.abs(g[line]).max()), "g_circle": float(np.abs(g[circle]).max())}
    print(json.dumps(summary))


def _embedded_bag(out: Path, duration: float, every: int) -> Path:
    """`duration` s of the paper scenario written by the embedded run, every `every`-th step (8 topics)."""
    from spfp_bags.bag_write import write_bag

    from spfp_core.runs.embedded import EmbeddedRun
    from spfp_core.runs.scenario import load_scenario

    sc = load_scenario(paper_scenario_path()).with_options(duration=duration)
    write_bag(EmbeddedRun(sc).run(), out, paper_scenario_path().read_text(), every=every)
    return out


@pytest.fixture(scope="module")
def small(tmp_path_factory) -> Path:
    """2 s at 100 Hz."""
    return _embedded_bag(tmp_path_factory.mktemp("small") / "bag", 2.0, 10)


@pytest.fixture(scope="module")
def medium(tmp_path_factory) -> Path:
    """4 s at 250 Hz: 8,000 messages, 2,000 a second (about the live run's rate on the wall clock)."""
    return _embedded_bag(tmp_path_factory.mktemp("medium") / "bag", 4.0, 4)


def _record_while(tmp_path: Path, record_args: list[str], play_args: list[str], after=None) -> dict:  # noqa: ANN001
    out = tmp_path / "rec"
    rec = start("bag", "record", "-o", str(out), *record_args)
    try:
        _wait_for_line(rec, "recording to", 30.0)
        player = start("bag", "play", *play_args, *WAIT_FOR_RECORDER)
        if after is not None:
            after(player)
        assert player.wait(timeout=60) == 0, player.stderr.read()
        time.sleep(0.5)
    finally:
        rec.send_signal(signal.SIGINT)
        assert rec.wait(timeout=60) == 0
    return messages(out)


def test_play_rate_topics_remap_and_start_offset(small, tmp_path):
    got = _record_while(
        tmp_path,
        ["--topics", "/replayed/odom", "/unicycle/odom"],
        [str(small), "--rate", "2", "--topics", "/unicycle/odom", "--remap", "/unicycle/odom:=/replayed/odom",
         "--start-offset", "1.0"],
    )  # fmt: skip
    assert "/unicycle/odom" not in got or not got["/unicycle/odom"]  # remapped away
    src = messages(small)["/unicycle/odom"]
    later = [raw for ns, raw in src if ns >= src[0][0] + 1_000_000_000]
    assert [raw for _, raw in got["/replayed/odom"]] == later  # from 1.0 s on, all of them, in order
    span = (got["/replayed/odom"][-1][0] - got["/replayed/odom"][0][0]) * 1e-9
    assert span == pytest.approx(1.0 / 2, abs=0.15)  # 1 s of bag at rate 2 (a host stall can add ~0.1 s)


def test_play_publishes_a_clock_and_loops(small, tmp_path):
    def stop_after_three_loops(player):  # noqa: ANN001, ANN202
        time.sleep(4.0 + 3 * 2.0 + 2.0)  # start-up (process, 1.5 s of discovery), three 2 s loops, margin
        player.send_signal(signal.SIGINT)

    got = _record_while(
        tmp_path,
        ["--topics", "/clock", "/manipulator/path_state"],
        [str(small), "--loop", "--clock", "50", "--topics", "/manipulator/path_state"],
        after=stop_after_three_loops,
    )
    n = len(messages(small)["/manipulator/path_state"])
    assert len(got["/manipulator/path_state"]) >= 3 * n  # played again and again
    clock = got["/clock"]
    rate = (len(clock) - 1) / ((clock[-1][0] - clock[0][0]) * 1e-9)
    assert rate == pytest.approx(50.0, rel=0.1)


def _skewed_copy(src: Path, out: Path, skews: dict[str, tuple[float, float]]) -> None:
    """The topics of `skews` from `src` into a new bag whose log times are the header stamps, plus `skew`
    seconds from the stamp `skew_from` on, (skew_from, skew) = skews[topic] (a recorder that fell behind
    and stayed behind)."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    ts = typestore()
    with AnyReader([src], default_typestore=ts) as r, Writer(out, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conns = [c for c in r.connections if c.topic in skews]
        wcs = {c.topic: w.add_connection(c.topic, c.msgtype, typestore=ts) for c in conns}
        for conn, _, raw in r.messages(connections=conns):
            st = r.deserialize(raw, conn.msgtype).header.stamp
            ns = st.sec * 1_000_000_000 + st.nanosec
            skew_from, skew = skews[conn.topic]
            w.write(wcs[conn.topic], ns + (int(skew * 1e9) if ns >= skew_from * 1e9 else 0), raw)


def test_by_stamp_puts_two_topics_logged_apart_back_in_stamp_order(small, tmp_path):
    """One topic logged 0.3 s behind its stamps, the other on them: by log time the two interleave 0.3 s
    apart; --by-stamp yields every message in stamp order (no ROS involved: the player's plan)."""
    from spfp_bags.bag_play import Plan, PlayOptions

    skewed = tmp_path / "skewed"
    _skewed_copy(small, skewed, {"/manipulator/path_state": (0.0, 0.0), "/unicycle/path_state": (0.0, 0.3)})
    n = sum(len(messages(small)[t]) for t in ("/manipulator/path_state", "/unicycle/path_state"))
    order = {}
    for by_stamp in (False, True):
        plan = Plan(skewed, PlayOptions(by_stamp=by_stamp))
        try:
            rows = list(plan.messages(plan.start_ns))
        finally:
            plan.reader.close()
        order[by_stamp] = [header_stamps_of([(0, raw)])[0] for _, _, raw in rows]
        assert len(rows) == n and plan.skipped == 0
        if by_stamp:
            assert [ns for _, ns, _ in rows] == order[True]  # the time played is the stamp
    assert order[False] != sorted(order[False])  # logged out of stamp order
    assert order[True] == sorted(order[True])


def test_play_by_stamp_times_each_message_by_its_header_stamp(small, tmp_path):
    """A bag logged 0.3 s behind its stamps from t = 1 s on: played by log time, the messages around 1 s come
    0.3 s apart; with --by-stamp 10 ms apart, as stamped. A topic without a header is refused."""
    topic = "/manipulator/path_state"
    skewed = tmp_path / "skewed"
    _skewed_copy(small, skewed, {topic: (1.0, 0.3)})
    spans = {}
    for how in ("log", "stamp"):
        extra = ["--by-stamp"] if how == "stamp" else []
        got = _record_while(tmp_path / how, ["--topics", topic], [str(skewed), "--topics", topic, *extra])
        stamps = [s * 1e-9 for s in header_stamps_of(got[topic])]
        assert stamps == sorted(stamps) and len(stamps) == len(messages(small)[topic])  # all, in order
        wall = np.array([ns for ns, _ in got[topic]]) * 1e-9
        k = int(np.searchsorted(stamps, 1.0 - 1e-6))  # the first message of the skewed part
        spans[how] = (wall[k] - wall[k - 1], wall[-1] - wall[0], stamps[-1] - stamps[0])
    print(spans)
    gap, span, stamped = spans["log"]
    assert gap == pytest.approx(0.31, abs=0.1) and span == pytest.approx(stamped + 0.3, abs=0.15)
    gap, span, stamped = spans["stamp"]
    assert gap < 0.1 and span == pytest.approx(stamped, abs=0.15)
    res = spfp("bag", "play", str(small), "--by-stamp", "--topics", "/clock")
    assert res.returncode == 2 and "/clock" in res.stderr and "no std_msgs/Header" in res.stderr, res.stderr


def header_stamps_of(rows: list) -> list[int]:
    """Header stamps [ns] of recorded (log time, raw) rows of spfp_msgs/PathState."""
    ts = typestore()
    out = []
    for _, raw in rows:
        st = ts.deserialize_cdr(raw, "spfp_msgs/msg/PathState").header.stamp
        out.append(st.sec * 1_000_000_000 + st.nanosec)
    return out


def test_the_players_clock_waits_through_a_stall_of_the_player(live, tmp_path):
    """The player stopped (SIGSTOP) for 0.6 s while it plays with --clock: its /clock goes on from where it
    stood, in steps of at most a few milliseconds (rosbag2's, and ours before, leapt by the stall), and
    no path state comes after a clock that passed its stamp by more than a step."""

    def stall(player):  # noqa: ANN001, ANN202
        waiter.wait()  # 1 s into the playing
        player.send_signal(signal.SIGSTOP)
        time.sleep(0.6)
        player.send_signal(signal.SIGCONT)

    # the waiter is subscribed before the player starts: the stall lands 1 s into the playing however slow
    # the host
    with ClockWaiter(6.0, timeout=60) as waiter:
        got = _record_while(
            tmp_path,
            ["--topics", "/clock", "/unicycle/path_state"],
            [str(live), "--topics", "/unicycle/path_state", "--clock", "1000", "--by-stamp", "--start-offset", "5.0"],
            after=stall,
        )
    ts = typestore()
    clock = np.array(
        [(ns, (m := ts.deserialize_cdr(raw, "rosgraph_msgs/msg/Clock").clock).sec * 10**9 + m.nanosec)
         for ns, raw in got["/clock"]]
    ) * 1e-9  # fmt: skip
    received = np.diff(clock[:, 0])
    assert received.max() >= 0.5  # the stall is in the record: the test tested something
    steps = np.diff(clock[:, 1])
    print(f"longest reception gap of /clock {received.max():.3f} s; largest clock step {steps.max() * 1e3:.1f} ms")
    assert (steps >= 0).all() and steps.max() <= 0.05
    # the clock never ran ahead of the messages: at each path state's arrival, the newest clock received
    # before it is not past its stamp (measured: 0.0 ms; the bound leaves room for the recorder taking the
    # two topics' backlogs in another order; the leap of the stall would be 0.6 s)
    path = [
        (ns * 1e-9, s * 1e-9)
        for (ns, _), s in zip(got["/unicycle/path_state"], header_stamps_of(got["/unicycle/path_state"]), strict=True)
    ]
    i = np.searchsorted(clock[:, 0], [w for w, _ in path], side="right") - 1
    ahead = np.array([clock[j, 1] - s for j, (_, s) in zip(i, path, strict=True) if j >= 0])
    print(f"clock ahead of the arriving path state: max {ahead.max() * 1e3:.1f} ms")
    assert ahead.max() <= 0.1


def test_play_start_paused_waits_for_resume(small, tmp_path):
    def resume_later(player):  # noqa: ANN001, ANN202
        time.sleep(2.0)
        code = (
            "import rclpy; from std_srvs.srv import Trigger\n"
            "rclpy.init(); n = rclpy.create_node('resumer')\n"
            "c = n.create_client(Trigger, '/spfp_player/resume'); assert c.wait_for_service(timeout_sec=20)\n"
            "f = c.call_async(Trigger.Request()); rclpy.spin_until_future_complete(n, f, timeout_sec=20)\n"
            "print(f.result().message)\n"
        )
        t_resume.append(time.time_ns())
        res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
        assert res.stdout.strip() == "playing", res.stderr

    t_resume: list[int] = []
    got = _record_while(
        tmp_path, ["--topics", "/unicycle/path_state"], [str(small), "--start-paused"], after=resume_later
    )
    first = got["/unicycle/path_state"][0][0]
    assert first >= t_resume[0]  # nothing before the resume request
    assert len(got["/unicycle/path_state"]) == len(messages(small)["/unicycle/path_state"])


def test_reindex_survives_a_data_file_cut_anywhere(live, tmp_path):
    """A recorder can die in the middle of any record: reindex recovers what precedes the cut, or says
    there is nothing to recover; it never fails otherwise."""
    from spfp_bags.bag_read import BagError
    from spfp_bags.bag_reindex import reindex

    data = (live / f"{live.name}.mcap").read_bytes()
    cuts = sorted({8, 20, 100, 1000, len(data) // 3, len(data) // 2, len(data) - 1, *range(60_000, 60_400, 37)})
    for cut in cuts:
        bag = tmp_path / f"cut{cut}"
        bag.mkdir()
        (bag / f"cut{cut}.mcap").write_bytes(data[:cut])
        try:
            report = reindex(bag)
        except BagError as err:
            assert "no readable topic" in str(err), (cut, err)
            continue
        assert "recovered" in report
        assert (bag / "metadata.yaml").is_file() and (bag / f"cut{cut}.mcap.damaged").is_file()
        messages(bag)  # readable
