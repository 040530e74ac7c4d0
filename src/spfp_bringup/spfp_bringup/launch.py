"""`./spfp launch`: the three nodes as separate processes (plus the recorder), the scenario's schedule
applied through the parameter service a user would call, a clean stop at the end or on Ctrl-C."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from spfp_ros.stop_signals import stop_requests

from spfp_core.runs.scenario import Scenario
from spfp_core.runs.team_scenario import TeamScenario

from .progress import Progress
from .transport import transport_env

NODES = {
    "unicycle_controller": ("spfp_unicycle", "controller"),
    "manipulator_controller": ("spfp_manipulator", "controller"),
    "plant_sim": ("spfp_sim", "plant_sim"),
}


# lockstep: the recorder yields the CPU to the loop (whose speed is the run's; the recorder catches up, the
# writers keep 1000 messages per topic for it); realtime: it keeps its share, the run's pace is the clock's
LOCKSTEP_RECORDER_NICE = 10
RECORDER_NODE = "spfp_launch_recorder"  # not `bag record`'s default name: a user's recorder may run beside


def _die_with_parent() -> None:
    """In the child before exec: get SIGTERM when the launcher dies, even by SIGKILL (Linux prctl), so
    that no node is ever left running."""
    import ctypes

    libc = ctypes.CDLL("libc.so.6", use_errno=True)
    libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG


def _die_with_parent_niced() -> None:
    """_die_with_parent, and a lower CPU priority (nice LOCKSTEP_RECORDER_NICE)."""
    _die_with_parent()
    os.nice(LOCKSTEP_RECORDER_NICE)


def executable(pkg: str, exe: str) -> str:
    from ament_index_python.packages import get_package_prefix

    return str(Path(get_package_prefix(pkg)) / "lib" / pkg / exe)


@dataclass
class LaunchOptions:
    scenario_path: Path
    mode: str = "lockstep"
    duration: float | None = None
    control_rate: float | None = None
    discretization: str | None = None  # hold | midpoint | extrapolate; None: the scenario's
    nominal: bool = False
    seed: int | None = None
    observer: float = 0.0  # [rad/s] the arm's disturbance observer (0: off, the paper's controller)
    record: Path | None = None
    scenario_text: str | None = None
    quiet: bool = True
    summary_file: Path | None = None
    record_summary: Path | None = None  # the recorder's counts and CPU use, as JSON
    replay: Path | None = None  # a bag whose /unicycle/path_state replaces the unicycle (see below)
    replay_clock_hz: float = 1000.0
    clock_every: int = 10
    record_extra: tuple[str, ...] = ()  # topics recorded besides the contract's (e.g. /diagnostics)
    record_wall_clock: bool = False  # log times from the middleware's reception (a plant restart resets /clock)
    view_port: int | None = None  # also serve the live web view (./spfp view) on this port
    composed: bool = False  # the three nodes in one process (composed.py) instead of three
    transport: str = "udp"  # the DDS transports of the processes started (transport.py)
    hosts: bool = False  # a team: every process on a host (network namespace) of its own (hosts.py)
    # more parameters per node ({"plant_sim": {"command_timeout": "0.5"}}; tests, developers), applied last
    node_params: dict[str, dict[str, str]] = field(default_factory=dict)


def _params(opts: LaunchOptions, sc: Scenario, node: str) -> list[str]:
    # The plant owns simulated time: it publishes /clock and does not subscribe to it (except when it
    # follows a bag player's clock in a replay).
    p = {
        "scenario": str(opts.scenario_path),
        "mode": opts.mode,
        "use_sim_time": "false" if node == "plant_sim" and not opts.replay else "true",
    }
    if opts.replay and node == "plant_sim":
        p.update(robots="manipulator", follow_clock="true")
    if opts.replay and node == "manipulator_controller":
        p["publish_status"] = "true"  # no unicycle controller to report the synchronization
        p["peer_deadline"] = "false"  # the player offers no QoS deadline
        p["follow_peer"] = "true"  # the recorded unicycle does not answer (19): the arm synchronizes alone
        # a bag player is no real-time peer: a stall of the player's process (seen: 0.1-0.3 s on two busy cores)
        # is not a lost robot, so the arm degrades only after 0.5 s without a recorded path state
        p["peer_timeout"] = "0.5"
    if node == "plant_sim":
        p["clock_every"] = str(opts.clock_every)
    if node != "plant_sim" and opts.mode == "realtime":
        p["switch_delay"] = str(10.0 / (opts.control_rate or sc.control_rate))
    if node == "manipulator_controller" and opts.observer:
        p["observer_bandwidth"] = str(float(opts.observer))
    if node != "plant_sim" and opts.control_rate:
        p["control_rate"] = str(float(opts.control_rate))
    if node != "plant_sim" and opts.discretization:
        p["discretization"] = opts.discretization
    if node == "plant_sim":
        p["duration"] = str(float(opts.duration or sc.duration))
        if opts.control_rate:
            p["control_rate"] = str(float(opts.control_rate))
        p["nominal"] = "true" if opts.nominal else "false"
        if opts.seed is not None:
            p["seed"] = str(opts.seed)
        p["wait_for_subscribers"] = "1"
        if opts.record:  # the run starts once the launch's own recorder has matched every stream's publisher
            p["wait_for_node"] = RECORDER_NODE
            p["wait_for_service"] = f"/{RECORDER_NODE}/ready"
            if opts.mode == "lockstep":  # and no step begins while the recorder lags too far behind
                p["recorder_progress"] = f"/{RECORDER_NODE}/progress"
        if opts.summary_file:
            p["summary_file"] = str(opts.summary_file)
    p.update(opts.node_params.get(node, {}))
    out = ["--ros-args"]
    for k, v in p.items():
        out += ["-p", f"{k}:={v}"]
    return out + ["--log-level", "warn" if opts.quiet else "info"]


def addressed(args: list[str], node: str) -> list[str]:
    """The parameters (`-p name:=value`) of a node's ROS arguments, addressed to `node` (`-p node:name:=value`)
    for a process that holds several."""
    out = []
    for flag, value in zip(args, args[1:]):
        if flag == "-p":
            out += ["-p", f"{node}:{value}"]
    return out


def _composed_params(opts: LaunchOptions, sc: Scenario) -> list[str]:
    """The three nodes' parameters in one argument list, each addressed to its node (`-p node:name:=value`)."""
    out = ["--ros-args"]
    for node in NODES:
        out += addressed(_params(opts, sc, node), node)
    return out + ["--log-level", "warn" if opts.quiet else "info"]


class Launch:
    """Start, supervise and stop the processes of one run."""

    def __init__(self, opts: LaunchOptions, sc: Scenario) -> None:
        self.opts, self.sc = opts, sc
        self.procs: dict[str, subprocess.Popen] = {}
        self.notes: list[str] = []  # lines for the user, shown by the supervising loop
        self._env = transport_env(opts.transport, dict(os.environ))  # once, before anything starts

    def env(self) -> dict[str, str]:
        """The environment of every process started (the launch's own, on the chosen transports)."""
        return dict(self._env)

    @contextmanager
    def own_transport(self) -> Iterator[None]:
        """While in the block, this process's environment is that of its nodes' transport, so that the
        launcher's node made in it (its process's first DDS participant reads it) talks and announces itself
        as they do (every 0.25 s on UDP: a command's `node list` sees it at once); put back afterwards."""
        saved = dict(os.environ)
        os.environ.clear()
        os.environ.update(self._env)
        try:
            yield
        finally:
            os.environ.clear()
            os.environ.update(saved)

    def streams(self) -> list[str]:
        """The stream topics that have a publisher in this run (a replay has no unicycle plant or controller:
        the player publishes its path states and /clock)."""
        from spfp_ros.topics import TYPES, UNICYCLE_CMD, UNICYCLE_ODOM

        return sorted(t for t in TYPES if not (self.opts.replay and t in (UNICYCLE_ODOM, UNICYCLE_CMD)))

    def recorded_topics(self) -> list[str]:
        """The topics the recorder is told (none: its default, the pair's contract and the scenario)."""
        if not self.opts.record_extra:
            return []
        from spfp_bags.bag_record import DEFAULT_TOPICS

        return [*DEFAULT_TOPICS, *self.opts.record_extra]

    def member_names(self) -> list[str]:
        """The robots of the plant's summary, in its order."""
        return ["unicycle", "arm"]

    def applier(self, schedule: tuple) -> Any:  # noqa: ANN401
        """The schedule's applier (schedule.ScheduleApplier) for this run's controllers."""
        from .schedule import ScheduleApplier

        return ScheduleApplier(schedule, initial=self.sc.schedule[0][1] if self.sc.schedule else None)

    def recorder_command(self) -> list[str]:
        """The launch's recorder: `./spfp bag record`'s, on simulated time (the bag's timeline is the run's),
        ready once it has matched every stream of the run (bag_record's ready_when_matched)."""
        cmd = [sys.executable, "-m", "spfp_bags.bag_record", str(self.opts.record)]
        topics = self.recorded_topics()
        if topics:
            cmd += topics  # positional, right after the folder
        if not self.opts.record_wall_clock:
            cmd.append("--sim-time")
        cmd += ["--node-name", RECORDER_NODE, "--ready-when-matched", ",".join(self.streams())]
        cmd += ["--period", repr(1.0 / (self.opts.control_rate or self.sc.control_rate))]
        if self.opts.mode == "lockstep":  # its progress holds the plant: a lockstep bag misses no message
            from spfp_ros.topics import CLOCK

            cmd += ["--progress", ",".join(t for t in self.streams() if t != CLOCK)]
            cmd.append("--lockstep")
        if self.opts.scenario_text is not None:
            tmp = self.opts.record.parent / f".{self.opts.record.name}.scenario.yaml"
            tmp.write_text(self.opts.scenario_text)
            cmd += ["--scenario", str(tmp)]
        if self.opts.record_summary is not None:
            cmd += ["--summary", str(self.opts.record_summary)]
        return cmd

    def start(self) -> None:
        """Every process of the run at once (the plant starts step 0 only once everything it waits for is
        there: _params). With --composed, one process holds the three nodes."""
        env = self.env()
        if self.opts.summary_file is not None:  # its appearance is the end of this run (plant_done)
            self.opts.summary_file.unlink(missing_ok=True)
        if self.opts.record:
            niced = self.opts.mode == "lockstep"
            self.procs["recorder"] = subprocess.Popen(
                self.recorder_command(), env=env, preexec_fn=_die_with_parent_niced if niced else _die_with_parent
            )
        if self.opts.view_port is not None:
            cmd = [sys.executable, "-m", "spfp_viz.view", "--port", str(self.opts.view_port)]
            self.procs["view"] = subprocess.Popen(cmd, env=env, preexec_fn=_die_with_parent)
        if self.opts.composed:  # one process for the three nodes, supervised as the plant (its end is the run's)
            cmd = [sys.executable, "-m", "spfp_bringup.composed", *_composed_params(self.opts, self.sc)]
            self.procs["plant_sim"] = subprocess.Popen(cmd, env=env, preexec_fn=_die_with_parent)
            return
        for node, (pkg, exe) in NODES.items():
            if self.opts.replay and node == "unicycle_controller":
                continue
            self.procs[node] = subprocess.Popen(
                [executable(pkg, exe), *_params(self.opts, self.sc, node)], env=env, preexec_fn=_die_with_parent
            )
        if self.opts.replay:
            # the recorded mobile robot: its path states, on the player's clock (which the plant follows)
            cmd = [sys.executable, "-m", "spfp_bringup.cli", "bag", "play", str(self.opts.replay)]
            cmd += ["--topics", "/unicycle/path_state", "--clock", str(self.opts.replay_clock_hz), "--by-stamp"]
            if self.opts.record:  # the launch's recorder gets the played unicycle from its first message
                cmd += ["--wait-for-node", RECORDER_NODE]
            self.procs["player"] = subprocess.Popen(cmd, env=env, preexec_fn=_die_with_parent)

    def stop(self, timeout: float = 10.0) -> dict[str, int | None]:
        """The nodes (and a player) first, then the recorder and the viewer: whatever the nodes published
        before they stopped reaches the bag (the recorder also takes what is in flight when signalled)."""
        last = ("recorder", "view")
        for group in ([n for n in self.procs if n not in last], [n for n in self.procs if n in last]):
            deadline = time.monotonic() + timeout
            for name in group:
                p = self.procs[name]
                if p.poll() is None:  # the nodes: SIGTERM (rclpy's handler ends their loop between callbacks)
                    node = name in NODES or name.endswith("_controller")
                    p.send_signal(signal.SIGTERM if node else signal.SIGINT)
            for name in group:
                p = self.procs[name]
                try:
                    p.wait(timeout=max(0.1, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
        if self.opts.record and self.opts.scenario_text is not None:
            (self.opts.record.parent / f".{self.opts.record.name}.scenario.yaml").unlink(missing_ok=True)
        return {k: p.returncode for k, p in self.procs.items()}

    def plant_done(self) -> bool:
        """The plant has written its summary: its run is over (it only exits from now on), and the
        controllers, which no longer hear it, are stopped at once rather than report the plant lost."""
        summary = self.opts.summary_file
        return summary is not None and summary.exists()

    def ended_early(self) -> list[str]:
        """The processes that ended before the run while it went on without them (none: any ends it)."""
        return []

    def failed(self, now: float = 0.0) -> str | None:
        """Why the run must end (a process other than the plant exited), or None; `now` [s]: the simulated
        time the launch has seen. Lines to show meanwhile go to `notes`."""
        for name, p in self.procs.items():
            if (name == "player" and p.poll() == 0) or name == "view":
                continue  # the bag ended: run_launch stops the run; a viewer that exits does not end it
            if name != "plant_sim" and p.poll() is not None:
                return f"{name} exited with code {p.returncode}"
        return None


def _print_summary(launch: Launch, codes: dict[str, int | None]) -> None:
    """The run's closing line: simulated time, steps (and those on a safe input), wall time, the bag."""
    import json

    exits = ", ".join(f"{name} {code}" for name, code in codes.items())
    print(f"spfp launch: exit codes: {exits}", file=sys.stderr)
    path = launch.opts.summary_file
    if path is None or not path.is_file():
        return
    s = json.loads(path.read_text())
    rtf = s["sim_s"] / s["wall_s"] if s.get("wall_s") else 0.0
    bag = f"; bag {launch.opts.record}" if launch.opts.record else ""
    names = launch.member_names()
    safe = s.get("safe_steps") or [0] * len(names)
    on_safe = ", ".join(f"{name} {n}" for name, n in zip(names, safe))
    print(
        f"spfp launch: simulated {s['sim_s']:g} s ({s['steps']} steps; on a safe input: {on_safe}) in "
        f"{s['wall_s']:.1f} s ({rtf:.2f}x real time){bag}",
        file=sys.stderr,
    )
    rec = launch.opts.record_summary
    if launch.opts.record and rec is not None and rec.is_file():
        from spfp_bags.bag_record import completeness_line

        waits = s.get("recorder_waits", 0)
        held = f"; the plant waited for it before {waits} steps" if waits else ""
        print(f"spfp launch: recorder: {completeness_line(json.loads(rec.read_text()))}{held}", file=sys.stderr)


def run_launch(
    opts: LaunchOptions,
    sc: Scenario | TeamScenario,
    timeout: float | None = None,
    stopped: list[int] | None = None,
    launch_of: Any = None,
    schedule: tuple | None = None,
) -> int:
    """Run to the end (the plant exits after `duration`) or until Ctrl-C or SIGTERM; returns the exit code
    (0 after a stop signal too, whose numbers are appended to `stopped` when given). `launch_of(opts, sc)`:
    the processes (None: the pair's Launch); `schedule`: the switches to send (None: the pair's scenario's)."""
    from .schedule import LAUNCH_NODE

    # a replayed robot carries its constraint switches in its path states: no schedule to apply then; a
    # switch at t = 0 is the scenario's initial constraint, one at or after the end never takes effect
    end = opts.duration or sc.duration
    launch_of = launch_of or Launch
    if schedule is None:
        schedule = () if opts.replay else tuple((t, name) for t, name in sc.schedule if 0.0 < t < end)
    if schedule:
        # the launcher times the schedule's requests by /clock, to which it subscribes once it has found the
        # controllers' parameter service: the plant starts step 0 only then (so no request is ever late)
        plant = {**opts.node_params.get("plant_sim", {}), "wait_for_clock_subscriber": LAUNCH_NODE}
        opts = replace(opts, node_params={**opts.node_params, "plant_sim": plant})
    import tempfile

    with tempfile.TemporaryDirectory() as tmp, stop_requests(stopped) as stop:
        if opts.summary_file is None:  # the plant's figures for the closing line
            opts = replace(opts, summary_file=Path(tmp) / "plant.json")
        if opts.record and opts.record_summary is None:  # the recorder's: what it missed, if anything
            opts = replace(opts, record_summary=Path(tmp) / "recorder.json")
        if opts.scenario_text is not None:  # every node runs the scenario as run, overrides included
            as_run = Path(tmp) / "scenario.yaml"
            as_run.write_text(opts.scenario_text)
            opts = replace(opts, scenario_path=as_run)
        return _supervise(launch_of(opts, sc), schedule, stop, timeout)


def _supervise(launch: Launch, schedule: tuple[tuple[float, str], ...], stop: list[int], timeout: float | None) -> int:
    """Start the run, wait for its end, a failed node, a stop signal (`stop`, filled by stop_requests) or
    `timeout`, then stop every process; returns the exit code."""
    from rclpy.executors import ExternalShutdownException

    code, shut_down, applier, bar, ended = 0, False, None, None, False
    end = launch.opts.duration or launch.sc.duration
    try:
        launch.start()
        pids = ", ".join(f"{name} (pid {p.pid})" for name, p in launch.procs.items())
        print(f"spfp launch: started {pids}", file=sys.stderr)
        with launch.own_transport():
            applier = launch.applier(schedule)
        start = time.monotonic()
        bar, first = Progress("simulate"), None
        while not stop:
            applier.spin_once(0.05)
            for note in applier.notes:
                bar.note(f"spfp launch: {note}")
            applier.notes.clear()
            now = applier.seen
            if now > 0.0 and not launch.opts.replay and (first is None or now > first[1]):
                first = first or (time.monotonic(), now)
                rate = (now - first[1]) / max(time.monotonic() - first[0], 1e-9)
                speed = f", {rate:.2f}x real time, about {(end - now) / rate:.0f} s left" if rate > 0 else ""
                bar(now / end, f"t = {now:.1f} of {end:g} s{speed}")
            plant = launch.procs["plant_sim"]
            if plant.poll() is not None or launch.plant_done():
                ended = True
                break
            player = launch.procs.get("player")
            if player is not None and player.poll() == 0:
                print("spfp launch: the replayed bag ended", file=sys.stderr)
                break
            why = launch.failed(now)
            for note in launch.notes:
                bar.note(f"spfp launch: {note}")
            launch.notes.clear()
            if why:
                print(f"spfp launch: {why}", file=sys.stderr)
                code = 1
                break
            if timeout is not None and time.monotonic() - start > timeout:
                print(f"spfp launch: no end after {timeout:.0f} s (wall)", file=sys.stderr)
                code = 1
                break
    except ExternalShutdownException:  # the context shut down by whoever embeds the launch
        shut_down = True
    finally:
        if bar is not None:
            bar.end_line()
        if stop or shut_down:  # (Ctrl-C and SIGTERM only fill `stop`: stop_requests)
            print("spfp launch: interrupted, stopping the nodes", file=sys.stderr)
        if applier is not None:
            applier.close()
        codes = launch.stop()
    if ended and codes.get("plant_sim") != 0:
        print(f"spfp launch: plant_sim exited with code {codes.get('plant_sim')}", file=sys.stderr)
        code = 1
    if launch.ended_early():
        print(f"spfp launch: ended before the run: {', '.join(launch.ended_early())}", file=sys.stderr)
        code = 1
    if applier is None:
        return code
    _print_summary(launch, codes)
    for warning in applier.warnings:
        print(f"spfp launch: schedule: {warning}", file=sys.stderr)
    if applier.errors:
        print("spfp launch: schedule: " + "; ".join(applier.errors), file=sys.stderr)
        code = 1
    return code
