"""Faults with real processes (docs/faults.md): a controller SIGKILLed in the middle of a realtime run at
200 Hz, then restarted; a controller stalled (SIGSTOP) in the middle of a lockstep run. What happened is
read back from the bag of the run. Every other fault, and these two, in simulated time: test_team_faults.py."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from clock_wait import ClockWaiter
from conftest import paper_scenario_path
from rosbags.highlevel import AnyReader
from spfp_bags.bag_read import read_trace

from spfp_bringup.launch import Launch, LaunchOptions, _die_with_parent
from spfp_core.runs.embedded import EmbeddedRun
from spfp_core.runs.metrics import distances
from spfp_core.runs.scenario import Uncertainty, load_scenario

pytestmark = pytest.mark.ros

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
    """The measured figures (docs/faults.md; visible with pytest -s)."""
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
    2.3 mm off its path), and the run would test that instead (docs/status.md)."""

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


def _stall(
    tmp_path: Path, node: str, seconds: float, duration: float, **options: object
) -> tuple[FaultRun, dict, float]:
    """A lockstep run of `duration` in which `node` is stopped (SIGSTOP) for `seconds` of wall time once simulated time
    passes 1 s (on UDP only, see FaultRun). Returns the run, the plant's summary and the longest gap between two
    of the arm's commands in the bag [s, wall]."""
    summary = tmp_path / "summary.json"
    with (
        ClockWaiter(1.0) as clock,
        FaultRun(tmp_path, duration=duration, mode="lockstep", summary_file=summary, **options) as run,
    ):
        clock.wait()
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
    # 6 s: the clock waiter is subscribed before the plant starts, so the stall lands at t = 1 s
    run, summary, gap = _stall(tmp_path, "manipulator_controller", 2.0, duration=6.0)
    assert gap > 1.9, f"the arm's commands never paused for the stall (longest gap {gap:.3f} s)"
    assert summary["safe_steps"] == [0, 0], summary
    tr = read_trace(run.bag)
    log = EmbeddedRun(run.sc.with_options(uncertainty=Uncertainty())).run()
    assert len(tr.joint_t) == len(log.t) == 6001
    assert np.max(np.abs(tr.joint_q - log.q)) <= 1e-9
    assert np.max(np.abs(tr.odom[:, :2] - log.x[:, :2])) <= 1e-9
    _report("manipulator_controller stalled (lockstep)", gap_s=gap, safe_steps=summary["safe_steps"])
