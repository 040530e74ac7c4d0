"""Faults (README, "Faults"): a controller or the plant SIGKILLed in the middle of a realtime run at 200 Hz,
then restarted; a controller stalled (SIGSTOP) in the middle of a lockstep run. Real processes; what
happened is read back from the bag of the run."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import yaml
from clock_wait import ClockWaiter, wait_for_clock
from conftest import paper_scenario_path
from rosbags.highlevel import AnyReader

from spfp_bringup.bag_read import read_trace
from spfp_bringup.launch import Launch, LaunchOptions, _die_with_parent
from spfp_core.embedded import EmbeddedRun
from spfp_core.metrics import distances
from spfp_core.scenario import Uncertainty, load_scenario

RATE = 200.0


def _scenario(tmp_path: Path, duration: float) -> Path:
    data = yaml.safe_load(paper_scenario_path().read_text())
    data.update(duration=duration, control_rate=RATE, record_rate=RATE)
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _lockstep_scenario(tmp_path: Path, duration: float) -> Path:
    data = yaml.safe_load(paper_scenario_path().read_text())
    data.update(duration=duration)
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _messages(bag: Path, topic: str) -> list[tuple[int, float, object]]:
    """(log time [ns], header stamp [s], message) of one topic, in log order."""
    out = []
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        for conn, log_ns, raw in reader.messages(connections=conns):
            m = reader.deserialize(raw, conn.msgtype)
            st = m.header.stamp
            out.append((log_ns, st.sec + 1e-9 * st.nanosec, m))
    return out


def _report(what: str, **figures: object) -> None:
    """The measured figures (README, "Faults"; visible with pytest -s)."""
    print(json.dumps({"fault": what, **{k: np.round(v, 6).tolist() for k, v in figures.items()}}))


def _gap(stamps: np.ndarray, min_gap: float = 0.2) -> tuple[float, float]:
    """(last stamp before, first stamp after) the longest gap in a stream of stamps [s]."""
    d = np.diff(stamps)
    i = int(np.argmax(d))
    assert d[i] > min_gap, f"no gap in the stream (longest {d[i]:.3f} s)"
    return float(stamps[i]), float(stamps[i + 1])


NODE_NAMES = ("plant_sim", "unicycle_controller", "manipulator_controller")


def _shm_threads(pid: int) -> list[str]:
    """The names of a process's Fast DDS shared-memory threads (dds.shm.<port>, dds.shm.wdog)."""
    names = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        try:
            names.append((task / "comm").read_text().strip())
        except FileNotFoundError:  # a thread that ended meanwhile
            continue
    return [n for n in names if n.startswith("dds.shm")]


class FaultRun:
    """A launch (realtime unless told) with a recorder (also of /diagnostics) whose nodes the test can kill,
    stall and restart.

    The nodes talk over UDP only (--transport udp): with Fast DDS's shared memory a process stopped or killed
    while it held a port's lock blocks whoever sends to that port, for seconds (a stall test's plant in CI
    for the whole 2 s stop; a killed unicycle controller's peer in CI for 1 s, which let the held arm drift
    2.3 mm off its path), and the run would test that instead (README, "Status and known limits")."""

    def __init__(self, tmp_path: Path, duration: float, mode: str = "realtime", **options: object) -> None:
        self.sc_path = _scenario(tmp_path, duration) if mode == "realtime" else _lockstep_scenario(tmp_path, duration)
        self.sc = load_scenario(self.sc_path)
        self.bag = tmp_path / "bag"
        opts = LaunchOptions(
            self.sc_path, mode=mode, nominal=True, record=self.bag, record_extra=("/diagnostics",),
            record_wall_clock=True, transport="udp", **options,
        )  # fmt: skip
        self.launch = Launch(opts, self.sc)

    def assert_no_shared_memory(self) -> None:
        """No node runs Fast DDS's shared-memory threads (call once the run is going: they start with rclpy)."""
        for name in NODE_NAMES:
            assert not _shm_threads(self.launch.procs[name].pid), f"{name} runs Fast DDS shared-memory threads"

    def __enter__(self) -> FaultRun:
        self.launch.start()
        self.launch.start_plant()
        return self

    def __exit__(self, *exc: object) -> None:
        self.launch.stop()

    def kill(self, node: str) -> list[str]:
        p = self.launch.procs[node]
        p.send_signal(signal.SIGKILL)
        p.wait(timeout=10)
        return list(p.args)

    def restart(self, node: str, args: list[str]) -> None:
        self.launch.procs[node] = subprocess.Popen(args, env=self.launch.env(), preexec_fn=_die_with_parent)

    def wait_plant(self, timeout: float) -> int:
        return self.launch.procs["plant_sim"].wait(timeout=timeout)


def _kill_and_restart(tmp_path: Path, node: str, duration: float, at: float):  # noqa: ANN202
    """Kill `node` once the run's clock has reached `at` [s] (realtime), restart it 3 s (wall) later, run to
    the end. Returns the run, its trace, both distances to the paths, and (last stamp before, first after) of
    the node's path states in the bag. (By the clock: a fixed 7 s of wall time once killed the arm's
    controller at t = 2.26 s, during the unicycle's start-up, when a slow start delayed the run by 3 s.)"""
    with ClockWaiter(at) as clock, FaultRun(tmp_path, duration=duration) as run:
        clock.wait()
        run.assert_no_shared_memory()
        args = run.kill(node)
        time.sleep(3.0)
        run.restart(node, args)
        assert run.wait_plant(timeout=60) == 0
    tr = read_trace(run.bag)
    da, db = distances(tr, run.sc.with_options(uncertainty=Uncertainty()))
    topic = "/manipulator/path_state" if node == "manipulator_controller" else "/unicycle/path_state"
    stamps = np.unique([s for _, s, _ in _messages(run.bag, topic)])
    return run, tr, da, db, _gap(stamps)


def test_a_killed_manipulator_controller_leaves_the_unicycle_on_its_path_and_the_team_resyncs(tmp_path):
    # 20 s: the restarted controller takes a few seconds of wall time to start (CI: back after t = 12 s), and
    # the re-synchronized team is checked over 4 s after that
    run, tr, da, db, (t_kill, t_back) = _kill_and_restart(tmp_path, "manipulator_controller", 20.0, at=5.0)
    assert t_kill > 1.0 and t_back - t_kill > 2.5
    # the survivor: on its path all along, slowing to the degraded creep while its peer is gone
    on = tr.odom_t > 4.0  # the unicycle is on its path from t = 3.6 s
    assert np.max(da[on]) < 1e-3, f"unicycle left its path by {np.max(da[on]) * 1e3:.2f} mm"
    speed = tr.odom[:, 3]
    before = speed[np.searchsorted(tr.odom_t, t_kill)]
    after = speed[np.searchsorted(tr.odom_t, t_kill + 2.0)]  # 2 s degraded at degraded_gain 1/s
    expected = 0.01 + (before - 0.01) * np.exp(-2.0)  # first order to the creep, from the speed at the kill
    assert abs(after - expected) < 1e-3 and abs(after - 0.01) < abs(before - 0.01) + 1e-4, (before, after, expected)
    # the orphaned arm: held in place by the plant's brake (gravity compensation and damping), for 2 s of the
    # at least 3 s it is held (the restart comes 3 s after the kill; the bag's t_back can be late, its
    # recorder discovering the restarted controller after it has started commanding: a CI run)
    dead = (tr.joint_t > t_kill + 0.5) & (tr.joint_t < min(t_back, t_kill + 2.5))
    q = tr.joint_q[dead]
    assert np.max(np.abs(q - q[0])) < 0.02, "the arm moved while held"
    # on its path while controlled; while held, the brake (joint space) lets a moving wrist drift off it by an
    # amount that grows with its speed at the kill (0.025-0.075 m/s along the profile): millimetres at most
    held = (tr.joint_t > t_kill) & (tr.joint_t < t_back + 1.0)
    controlled = (tr.joint_t > 1.0) & ~held
    assert np.max(db[controlled]) < 1e-3, f"the arm left its path by {np.max(db[controlled]) * 1e3:.2f} mm"
    assert np.max(db[held]) < 5e-3, f"the held arm drifted {np.max(db[held]) * 1e3:.2f} mm off its path"
    # the unicycle's diagnostics said so
    diag = [(m.status[0].level, m.status[0].message) for _, _, m in _messages(run.bag, "/diagnostics")
            if m.status and m.status[0].name.startswith("unicycle_controller")]  # fmt: skip
    assert any(lv == 1 and "peer lost" in msg for lv, msg in diag), diag
    statuses = [st for _, _, m in _messages(run.bag, "/diagnostics") for st in m.status]
    misses = [int(kv.value) for st in statuses if st.name.startswith("unicycle_controller") for kv in st.values
              if kv.key == "deadline_misses"]  # fmt: skip
    assert max(misses) > 0, "the QoS deadline (the watchdog's second signal) never fired"
    # re-synchronized: the restarted arm reports the team synchronized and G back near zero
    late = [(s, m) for _, s, m in _messages(run.bag, "/sync/status") if s > t_back + 4.0]
    assert late, f"no status 4 s after the return at t = {t_back:.2f} s (the run ends at {run.sc.duration} s)"
    assert all(m.team == 0 for _, m in late)
    assert max(abs(m.g) for _, m in late) < 5e-3
    _report("manipulator_controller killed", t_kill=t_kill, t_back=t_back, unicycle_max_mm=np.max(da[on]) * 1e3,
            unicycle_speed=(before, after), arm_held_max_dq=np.max(np.abs(q - q[0])),
            arm_max_mm=np.max(db[controlled]) * 1e3, arm_held_max_mm=np.max(db[held]) * 1e3,
            arm_held_max_at=float(tr.joint_t[held][np.argmax(db[held])]),
            g_after=max(abs(m.g) for _, m in late))  # fmt: skip


def test_a_killed_unicycle_controller_brakes_the_unicycle_and_leaves_the_arm_on_its_path(tmp_path):
    run, tr, _, db, (t_kill, t_back) = _kill_and_restart(tmp_path, "unicycle_controller", 14.0, at=4.0)
    assert np.max(db[tr.joint_t > 1.0]) < 1e-3
    # the unicycle's plant brakes to rest: no stale command drives it on (the restarted controller may have
    # commanded a little before the recorder discovered its first path state: the minimum over the gap)
    gap = (tr.odom_t > t_kill) & (tr.odom_t < t_back)
    rest = float(np.min(np.abs(tr.odom[gap, 3])))
    assert rest < 1e-3, f"unicycle never below {rest:.4f} m/s"
    # the arm slowed down along its path while its peer was gone (degraded: to rest), from just after the kill
    # until it synchronized again. That moment is read off the arm's own status: the recorder may discover the
    # restarted controller's publisher well after the arm hears from it (a CI run: more than 0.5 s), so the
    # bag's t_back can be late
    status = _messages(run.bag, "/sync/status")
    after_kill = [(s, m) for _, s, m in status if s > t_kill + 0.1]
    t_sync = next((s for s, m in after_kill if m.team == 0), None)
    assert t_sync is not None and t_sync - t_kill > 2.0, (t_kill, t_sync)  # the restart comes 3 s after the kill
    assert t_sync < t_back + 1.0, (t_back, t_sync)
    degraded = [m for s, m in after_kill if s < t_sync]
    assert degraded and all(m.team == 1 for m in degraded), sorted({m.team for m in degraded})
    arm = [m for _, s, m in _messages(run.bag, "/manipulator/path_state") if t_sync - 0.5 < s < t_sync]
    assert max(abs(m.eta2) for m in arm) < 0.01
    # back: the restarted unicycle controller takes its robot again, the status says synchronized
    assert any(m.team == 0 for _, s, m in status if s > t_back + 1.0)
    cmds = np.array([s for _, s, _ in _messages(run.bag, "/unicycle/cmd")])
    assert np.sum(cmds > t_back) > 100
    _report("unicycle_controller killed", t_kill=t_kill, t_back=t_back, arm_max_mm=np.max(db[tr.joint_t > 1.0]) * 1e3,
            t_sync=t_sync, unicycle_min_speed=rest, arm_eta2_max=max(abs(m.eta2) for m in arm))  # fmt: skip


def test_a_killed_plant_is_noticed_and_a_restarted_plant_is_followed(tmp_path):
    # killed once its clock has reached 2 s (CI: after a fixed 4 s of wall time the plant had not yet sent a
    # state); 20 s: the run goes on well past the kill whatever the host's speed
    with ClockWaiter(2.0) as clock, FaultRun(tmp_path, duration=20.0) as run:
        clock.wait()
        run.assert_no_shared_memory()
        args = run.kill("plant_sim")
        kill_ns = time.time_ns()
        time.sleep(3.0)  # the controllers' plant timeout is 0.5 s, their diagnostics 1 Hz
        restart_ns = time.time_ns()
        run.restart("plant_sim", [a.replace("duration:=20.0", "duration:=3.0") for a in args])
        assert run.wait_plant(timeout=60) == 0
    # both controllers reported the plant lost (their timeout: 0.5 s of wall time; diagnostics at 1 Hz)
    diag = _messages(run.bag, "/diagnostics")
    before = [log for log, _, _ in _messages(run.bag, "/unicycle/odom") if log < kill_ns]
    assert before, "the plant had sent no state before it was killed (a slow start-up): nothing to lose"
    reported = {}
    for node in ("unicycle_controller", "manipulator_controller"):
        lost = [log for log, _, m in diag for st in m.status if st.name.startswith(node) and st.level == 2]
        seen = [((log - kill_ns) * 1e-9, st.level, st.message) for log, _, m in diag for st in m.status
                if st.name.startswith(node) and kill_ns - 2e9 < log < restart_ns + 2e9]  # fmt: skip
        assert lost, f"{node} did not report the plant lost; its statuses around the kill: {seen}"
        assert kill_ns < lost[0] < kill_ns + 2.0e9, seen
        reported[node] = lost[0]
        _report(f"plant killed: {node}", reported_after_s=(lost[0] - kill_ns) * 1e-9)
    # with the plant gone, a command only answers a state the plant sent before it died (one taken late on a
    # stalled host is answered late: CI once logged one 0.1 s after the kill), and once a controller has
    # reported the plant lost it sends none; then they follow the restarted plant, whose time starts at 0
    for topic, node, state in (
        ("/unicycle/cmd", "unicycle_controller", "/unicycle/odom"),
        ("/manipulator/cmd", "manipulator_controller", "/manipulator/joint_states"),
    ):
        msgs = _messages(run.bag, topic)
        sent = {round(s * 1e9) for log, s, _ in _messages(run.bag, state) if log < restart_ns}
        gone = [s for log, s, _ in msgs if kill_ns < log < restart_ns]
        assert all(round(s * 1e9) in sent for s in gone), (topic, gone)
        assert not [s for log, s, _ in msgs if reported[node] < log < restart_ns], topic
        after = [s for log, s, _ in msgs if log > restart_ns]
        assert len(after) > 300 and min(after) < 0.1
    status = _messages(run.bag, "/sync/status")
    assert any(m.team == 2 for log, _, m in status if kill_ns < log < restart_ns)
    assert status[-1][2].team == 0


def _stall(
    tmp_path: Path, node: str, seconds: float, duration: float, **options: object
) -> tuple[FaultRun, dict, float]:
    """A lockstep run of `duration` in which `node` is stopped (SIGSTOP) for `seconds` of wall time once simulated time
    passes 1 s (on UDP only, see FaultRun). Returns the run, the plant's summary and the longest gap between two
    of the arm's commands in the bag [s, wall]."""
    summary = tmp_path / "summary.json"
    with FaultRun(tmp_path, duration=duration, mode="lockstep", summary_file=summary, **options) as run:
        wait_for_clock(1.0)
        pid = run.launch.procs[node].pid
        run.assert_no_shared_memory()
        os.kill(pid, signal.SIGSTOP)
        try:
            time.sleep(seconds)
        finally:
            os.kill(pid, signal.SIGCONT)
        assert run.wait_plant(timeout=120) == 0
    log_ns = np.array([ns for ns, _, _ in _messages(run.bag, "/manipulator/cmd")])
    return run, json.loads(summary.read_text()), float(np.max(np.diff(log_ns))) * 1e-9


def test_lockstep_waits_for_a_stalled_controller_and_stays_equal_to_the_embedded_run(tmp_path):
    """A controller that does not answer for 2 s of wall time (a loaded host; CI saw over 1 s) is waited
    for: no safe input, no step forced without its path state, the run equals the embedded one."""
    # 20 s: the clock waiter (a new process) must see the run still going, also on a slow host (CI: a 6 s run
    # had ended before the waiter saw /clock, and the stall came after it)
    run, summary, gap = _stall(tmp_path, "manipulator_controller", 2.0, duration=20.0)
    assert gap > 1.9, f"the arm's commands never paused for the stall (longest gap {gap:.3f} s)"
    assert summary["safe_steps"] == [0, 0], summary
    tr = read_trace(run.bag)
    log = EmbeddedRun(run.sc.with_options(uncertainty=Uncertainty())).run()
    assert len(tr.joint_t) == len(log.t) == 20001
    assert np.max(np.abs(tr.joint_q - log.q)) <= 1e-9
    assert np.max(np.abs(tr.odom[:, :2] - log.x[:, :2])) <= 1e-9
    _report("manipulator_controller stalled (lockstep)", gap_s=gap, safe_steps=summary["safe_steps"])


def test_lockstep_stops_waiting_after_its_timeouts_holds_the_silent_robot_and_takes_it_back(tmp_path):
    """The same stall against short timeouts: the plant holds the arm (its safe input) and steps on, the
    unicycle's controller goes on with the peer's newest path state (it waits less than the plant, so the
    unicycle is never without a command); when the arm's controller answers again the plant waits for it
    again and the team ends the run together."""
    params = {"plant_sim": {"command_timeout": "0.6"}, "unicycle_controller": {"peer_wait": "0.3"}}
    # (20 s: the clock waiter must see the run going; the unicycle goes on alone during the stall, and its 1 Hz
    # diagnostics report the forced step)
    run, summary, gap = _stall(tmp_path, "manipulator_controller", 2.0, duration=20.0, node_params=params)
    assert summary["safe_steps"][0] == 0 and summary["safe_steps"][1] > 0, summary
    assert summary["steps"] == 20000
    diag = [kv.value for _, _, m in _messages(run.bag, "/diagnostics") for st in m.status
            if st.name.startswith("unicycle_controller") for kv in st.values if kv.key == "forced_steps"]  # fmt: skip
    # one forced step: the next ones do not wait again, the peer timeout degrades the unicycle at once (a dead
    # peer holds the team one peer_wait, not one per step until peer_timeout)
    assert diag and max(int(v) for v in diag) == 1, diag
    # the arm's controller commanded the last steps again (the plant waited for it once it answered)
    stamps = np.array([s for _, s, _ in _messages(run.bag, "/manipulator/cmd")])
    assert np.sum(stamps > 5.0) > 900, np.sum(stamps > 5.0)
    _report("manipulator_controller stalled (lockstep, short timeouts)", gap_s=gap, safe_steps=summary["safe_steps"])
