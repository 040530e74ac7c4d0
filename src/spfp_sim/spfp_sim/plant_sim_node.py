"""/plant_sim: every member's robot of a scenario, owning the clock: the paper's unicycle (1) and manipulator
(2) (with the scenario's uncertainty), or each member of a team scenario.

An adapter of spfp_core.team.plant.PlantSession. For each member m it publishes `m/odom` (a unicycle) or
`m/joint_states` (an arm), stamped in simulated time, and subscribes `m/cmd` (held over the period:
zero-order hold); it publishes /clock. The names are relative to the node's namespace: for the pair, in the
root namespace, /unicycle/odom, /manipulator/joint_states, /unicycle/cmd, /manipulator/cmd. lockstep
(default): the plants advance one control period once every command of the step is in, so the run is
deterministic and equals the embedded run; realtime: a wall-clock loop at the control rate. It waits for
the contract topics to have subscribers before step 0, and exits after `duration`.

Replaying a recorded robot into the loop (docs/bags.md, "Replay in the loop"): `robots:=manipulator` simulates
the arm alone, and `follow_clock:=true` (realtime only) paces the plant by the /clock a bag player publishes.
"""

from __future__ import annotations

import json
import time
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from spfp_ros.convert import MalformedMessageError, stamp_ns, yaw_to_quaternion
from spfp_ros.diagnostics import ERROR, OK, WARN, DiagnosticsPublisher
from spfp_ros.node_main import run_node, running
from spfp_ros.stoppable_node import StoppableNode, log_line
from spfp_ros.topics import CLOCK, PROGRESS_QOS, STREAM_QOS, SYNC_STATUS, loop_qos, member_topics

from spfp_core.errors import ConfigError
from spfp_core.runs.scenario import default_scenario_path
from spfp_core.runs.team_scenario import TeamScenario
from spfp_core.team.bodies import UnicycleBody
from spfp_core.team.plant import PlantSession, PlantStates
from spfp_core.team.plant_setup import plant_run
from spfp_msgs.msg import UnicycleCommand
from spfp_ros import cdr, cdr_write, param_service

LEVELS = {0: OK, 1: WARN, 2: ERROR}
PARAMETERS: dict[str, tuple[Any, str]] = {
    "scenario": (str(default_scenario_path()), "scenario YAML"),
    "mode": ("lockstep", "lockstep or realtime"),
    "duration": (0.0, "simulated seconds (0: the scenario's)"),
    "control_rate": (0.0, "[Hz] (0: the scenario's)"),
    "nominal": (False, "plant = the controllers' model"),
    "seed": (-1, "seed of the uncertainty draw (-1: the scenario's)"),
    "wait_for_subscribers": (1, "subscribers each contract topic needs before step 0"),
    "republish_period": (0.2, "[s, wall] lockstep: republish the state while waiting for commands"),
    "robots": ("", "the members whose robots to simulate, comma separated (empty: every member's)"),
    "follow_clock": (False, "realtime: pace by an external /clock (a bag player)"),
    "command_timeout": (0.0, "[s] a command older than this is replaced by the safe input (docs/faults.md); 0: "
                        "0.05 s of simulated time in realtime, 6 s of wall time waited for in lockstep"),
    "wait_for_node": ("", "also wait until this node (a recorder) subscribes to every stream topic"),
    "wait_for_client": ("", "also wait until this service has a client"),
    "wait_for_service": ("", "also wait until this service is on the graph (the launch's recorder's ~/ready)"),
    "wait_for_clock_subscriber": ("", "also wait until this node subscribes to /clock (a launcher timing a schedule)"),
    "summary_file": ("", "write {steps, wall_s, sim_s, ...} as JSON here at the end"),
    "clock_every": (10, "publish /clock every N steps (10: 100 Hz at 1 kHz)"),
    "recorder_progress": ("", "lockstep: a recorder's progress topic (builtin_interfaces/Time): wait for it"),
    "recorder_window": (200, "lockstep: steps the recorder of recorder_progress may lag behind (< the QoS depth)"),
}  # fmt: skip


class PlantSimNode(StoppableNode):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__("plant_sim", start_parameter_services=False, **kwargs)
        param_service.start(self)
        for name, (default, text) in PARAMETERS.items():
            self.declare_parameter(name, default, ParameterDescriptor(read_only=True, description=text))
        g = self.get_parameter
        run = plant_run(g("scenario").value, g("duration").value, g("control_rate").value, bool(g("nominal").value),
                        g("seed").value)  # fmt: skip
        names = [b.name for b in run.bodies]
        robots = {r.strip() for r in g("robots").value.split(",") if r.strip()} or set(names)
        if not robots <= set(names):
            raise ConfigError("robots", f"must name members of the scenario ({', '.join(names)}), got "
                              f"{g('robots').value!r}")  # fmt: skip
        self.sc, self.mode = run.scenario, g("mode").value
        progress = g("recorder_progress").value
        window = g("recorder_window").value if progress else 0
        if progress and not 0 < window < STREAM_QOS.depth:
            raise ConfigError("recorder_window", f"must be in 1..{STREAM_QOS.depth - 1} steps, got {window}")
        self.plant = PlantSession(
            self.sc, self.mode, [n in robots for n in names], g("command_timeout").value,
            g("republish_period").value, bool(g("follow_clock").value), recorder_window=window, bodies=run.bodies,
        )  # fmt: skip
        self.topics = [member_topics(b.name, b.kind) for b in run.bodies]
        self.joint_names = [getattr(b, "joint_names", []) for b in run.bodies]
        self._order = sorted(range(len(names)), key=lambda r: self.topics[r].kind == "unicycle")  # arms first
        self.clock_every = max(1, g("clock_every").value)
        self.dropped = 0
        self._t_start = 0.0
        self.clock_pub = self.create_publisher(Clock, CLOCK, STREAM_QOS)
        self.state_pubs: list[Any] = []
        for r, (b, t) in enumerate(zip(run.bodies, self.topics, strict=True)):
            kind = Odometry if isinstance(b, UnicycleBody) else JointState
            self.state_pubs.append(self.create_publisher(kind, t.state, STREAM_QOS))
            # raw: decoded by spfp_ros.cdr, which checks every field (and is much faster than rclpy's objects)
            if isinstance(b, UnicycleBody):
                self.create_subscription(
                    UnicycleCommand, t.cmd, self._command_of(r, True), loop_qos(self.mode), raw=True
                )
            else:
                self.create_subscription(JointState, t.cmd, self._command_of(r, False), loop_qos(self.mode), raw=True)
        if progress:  # the recorder's credit: a step begins only within the window of what it holds
            self.create_subscription(Time, progress, self.on_recorder_progress, PROGRESS_QOS)
        if self.plant.follow_clock:
            self.create_subscription(Clock, CLOCK, lambda m: self.plant.on_clock(stamp_ns(m.clock)), STREAM_QOS)
        self.diag = DiagnosticsPublisher(self)

    def run(self, executor) -> None:  # noqa: ANN001
        """The node's own loop (the plant owns simulated time, so its pacing is on the wall clock, steady):
        wait for subscribers, then republish (lockstep) or tick (realtime) between callbacks."""
        plant, period = self.plant, 1.0 / self.sc.control_rate
        next_check = next_tick = time.monotonic()
        while running() and not plant.finished:
            now = time.monotonic()
            self.diag.maybe_publish(plant.k * plant.dt_ns, self._report)
            if not plant.started:
                if now >= next_check:
                    next_check = now + 0.05
                    if self._ready():
                        self._t_start = time.monotonic()
                        self.publish_states(plant.start(self._t_start))
                        next_tick = time.monotonic() + period
                        if plant.started:
                            self.get_logger().info(f"starting: {self.mode}, {self.sc.duration:g} s at "
                                                   f"{self.sc.control_rate:g} Hz")  # fmt: skip
                executor.spin_once(timeout_sec=0.02)
            elif self.mode == "lockstep":
                self.publish_states(plant.poll(now))
                executor.spin_once(timeout_sec=0.02)
            elif plant.follow_clock:
                for states in plant.follow(now):
                    self.publish_states(states)
                executor.spin_once(timeout_sec=0.005)
            else:
                if now >= next_tick:
                    next_tick += period
                    if next_tick < now:  # fell behind: do not try to catch up
                        next_tick = now + period
                    self.publish_states(plant.tick(now))
                executor.spin_once(timeout_sec=max(0.0, min(next_tick - time.monotonic(), 0.01)))
        self._flush_logs()
        self._summarize()
        if plant.failed:
            raise SystemExit(1)

    def _summarize(self) -> None:
        plant = self.plant
        wall = time.monotonic() - self._t_start
        steps = plant.k - plant.k_start
        sim = steps * plant.dt_ns * 1e-9
        self.get_logger().info(
            f"done: {steps} steps, t = {plant.k * plant.dt_ns * 1e-9:.3f} s; {sim:.3f} s simulated in {wall:.2f} s "
            f"wall ({sim / wall:.2f}x real time)"
        )
        summary = self.get_parameter("summary_file").value
        if summary:
            latency = {}
            names = [b.name for b in plant.bodies]
            for name, lat in zip(names, plant.latency, strict=True):
                if lat:
                    a = np.array(lat) * 1e6
                    latency[name] = {"p50_us": float(np.median(a)), "p99_us": float(np.percentile(a, 99)), "n": len(a)}
            with open(summary, "w") as f:
                json.dump({
                    "steps": steps, "wall_s": wall, "sim_s": sim, "mode": self.mode, "republished": plant.republished,
                    "safe_steps": plant.safe_steps, "state_to_command_latency": latency,
                    "command_age_s": {n: plant.command_age_values(r) for r, n in enumerate(names)},
                    "recorder_waits": plant.recorder_waits,
                }, f)  # fmt: skip

    def _ready(self) -> bool:
        """Everyone the run needs has subscribed (and, following a clock, the clock has a time)."""
        plant = self.plant
        robots = [r for r, on in enumerate(plant.robots) if on]
        everyone = all(plant.robots)
        need = self.get_parameter("wait_for_subscribers").value
        counts = [self.count_subscribers(self.topics[r].state) for r in robots]
        peers = [self.count_subscribers(self.topics[r].path) for r in robots] if everyone else []
        cmd_pubs = [self.count_publishers(self.topics[r].cmd) for r in robots]
        if min(counts) < need or min(peers, default=need) < need or min(cmd_pubs) < 1:
            return False
        g = self.get_parameter
        node, client, service, clock_node = (
            g("wait_for_node").value,
            g("wait_for_client").value,
            g("wait_for_service").value,
            g("wait_for_clock_subscriber").value,
        )
        if node and not all(self._subscribes(node, topic) for topic in self._streams()):
            return False
        if client and self.count_clients(client) < 1:
            return False
        if service and not any(name == service for name, _ in self.get_service_names_and_types()):
            return False
        if clock_node and not self._subscribes(clock_node, CLOCK):
            return False
        return not plant.follow_clock or plant.clock_ns is not None

    def _streams(self) -> list[str]:
        """Every stream topic of the run, resolved: /clock, each member's state, command and path state, and
        the pair's /sync/status."""
        names = [n for t in self.topics for n in (t.state, t.cmd, t.path)]
        if not isinstance(self.sc, TeamScenario):
            names.append(SYNC_STATUS)
        return [CLOCK] + [self.resolve_topic_name(n) for n in names]

    def _subscribes(self, node: str, topic: str) -> bool:
        return any(i.node_name == node for i in self.get_subscriptions_info_by_topic(topic))

    # --- commands -----------------------------------------------------------------------------------
    def _command_of(self, r: int, unicycle: bool) -> Any:  # noqa: ANN401
        """The subscription callback of member r's command."""
        if unicycle:
            return lambda buf: self.on_unicycle_command(r, buf)
        return lambda buf: self.on_arm_command(r, buf)

    def on_unicycle_command(self, r: int, buf: bytes) -> None:
        try:
            ns, u1, u2 = cdr.unicycle_command(buf)
        except MalformedMessageError:
            self.plant.dropped += 1
            return
        self.publish_states(self.plant.on_unicycle_command(ns, u1, u2, time.monotonic(), r))

    def on_arm_command(self, r: int, buf: bytes) -> None:
        try:
            ns, tau = cdr.joint_efforts(buf, self.joint_names[r])
        except MalformedMessageError:
            self.plant.dropped += 1
            return
        self.publish_states(self.plant.on_command(r, ns, tau, time.monotonic()))

    def on_recorder_progress(self, msg: Time) -> None:
        self.publish_states(self.plant.on_recorder_progress(stamp_ns(msg), time.monotonic()))

    def _report(self) -> list[tuple[str, int, str, dict]]:
        return [(name, LEVELS[level], msg, values) for name, level, msg, values in self.plant.report()]

    # --- states -------------------------------------------------------------------------------------
    def publish_states(self, st: PlantStates | None) -> None:
        """Step k's states, serialized by spfp_ros.cdr_write (the same bytes as rclpy's, cheaper)."""
        self._flush_logs()
        if st is None:
            return
        ns, plant = st.stamp_ns, self.plant
        # the states first: they are on the control loop's critical path, /clock is not
        for r in self._order:
            if not plant.robots[r]:
                continue
            s, frame = st.members[r], self.topics[r].frame
            if self.topics[r].kind == "unicycle":  # nav_msgs/Odometry in the world frame "odom"
                x1, x2, x3, x4 = s
                msg = cdr_write.odometry(
                    ns, "odom", frame, (float(x1), float(x2), 0.0), yaw_to_quaternion(float(x3)), float(x4),
                    st.turn_rates[r],
                )  # fmt: skip
            else:
                applied = [] if s.applied is None else s.applied.tolist()
                msg = cdr_write.joint_state(ns, frame, self.joint_names[r], s.q.tolist(), s.v.tolist(), applied)
            self.state_pubs[r].publish(msg)
        if not plant.follow_clock and (plant.k % self.clock_every == 0 or plant.k >= plant.k_end):
            self.clock_pub.publish(cdr_write.clock(ns))

    def _flush_logs(self) -> None:
        log = self.get_logger()
        for level, text in self.plant.logs:
            log_line(log, level, text)
        self.plant.logs.clear()


def main() -> None:
    run_node(PlantSimNode)


if __name__ == "__main__":
    main()
