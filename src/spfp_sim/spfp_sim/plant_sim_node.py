"""/plant_sim: the unicycle (1) and the manipulator (2) (with the scenario's uncertainty), owning the clock.

Publishes /clock, /unicycle/odom, /manipulator/joint_states stamped in simulated time; subscribes
/unicycle/cmd and /manipulator/cmd (held over the period: zero-order hold).
- lockstep (default): step k's states are published; the plant advances one control period only when
  both commands stamped with step k have arrived, so the run is deterministic and equals the embedded
  simulator. Until they arrive, the states are republished every `republish_period` seconds (wall).
- realtime: a wall-clock timer at the control rate advances the plants with the latest commands.
It waits for the contract topics to have subscribers before step 0, and exits after `duration` (lockstep:
once both commands of the last step are in, so that the last step's path states and statuses are out).

Replaying a recorded robot into the loop (README, "Replay in the loop"): `robots:=manipulator` simulates
the arm alone (the unicycle's path states come from a bag), and `follow_clock:=true` (realtime only)
paces the plant by the /clock a bag player publishes instead of owning time: step k is taken once /clock
has reached k * dt, and the plant publishes no /clock of its own.
"""

from __future__ import annotations

import time
from typing import Any

import rclpy
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from spfp_ros.convert import MalformedMessageError, stamp_ns, yaw_to_quaternion
from spfp_ros.diagnostics import OK, WARN, DiagnosticsPublisher
from spfp_ros.node_main import run_node
from spfp_ros.stoppable_node import StoppableNode
from spfp_ros.topics import ARM_CMD, ARM_JOINTS, CLOCK, LOCKSTEP_WAIT, STREAM_QOS, UNICYCLE_CMD, UNICYCLE_ODOM, loop_qos

from spfp_core.embedded import build_plants
from spfp_core.errors import ConfigError
from spfp_core.safety import ArmHold, brake_unicycle, saturate_efforts, saturate_unicycle
from spfp_core.scenario import Uncertainty, default_scenario_path, load_scenario
from spfp_core.unicycle import UnicycleInput, unicycle_step
from spfp_msgs.msg import UnicycleCommand
from spfp_ros import cdr, cdr_write, param_service

UNICYCLE_FRAME = "unicycle/base_link"
ARM_FRAME = "manipulator/base_link"
LATENCY_RING = 64  # steps whose publication time is kept for the latency figures
LATENCY_MAX = 1_000_000  # latencies kept per robot (about 17 minutes at 1 kHz)
MAX_CATCH_UP = 10  # follow_clock: steps taken at once when /clock moved on by several


class PlantSimNode(StoppableNode):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__("plant_sim", start_parameter_services=False, **kwargs)
        param_service.start(self)
        ro = ParameterDescriptor(read_only=True)
        self.declare_parameter("scenario", str(default_scenario_path()), ro)
        self.declare_parameter("mode", "lockstep", ro)
        self.declare_parameter(
            "duration", 0.0, ParameterDescriptor(read_only=True, description="simulated seconds (0: the scenario's)")
        )
        self.declare_parameter(
            "control_rate", 0.0, ParameterDescriptor(read_only=True, description="[Hz] (0: the scenario's)")
        )
        self.declare_parameter(
            "nominal", False, ParameterDescriptor(read_only=True, description="plant = the controllers' model")
        )
        self.declare_parameter(
            "seed",
            -1,
            ParameterDescriptor(read_only=True, description="seed of the uncertainty draw (-1: the scenario's)"),
        )
        self.declare_parameter(
            "wait_for_subscribers",
            1,
            ParameterDescriptor(read_only=True, description="subscribers each contract topic needs before step 0"),
        )
        self.declare_parameter(
            "republish_period",
            0.2,
            ParameterDescriptor(
                read_only=True, description="[s, wall] lockstep: republish the state while waiting for commands"
            ),
        )
        self.declare_parameter(
            "robots",
            "unicycle,manipulator",
            ParameterDescriptor(read_only=True, description="which plants to simulate (comma separated)"),
        )
        self.declare_parameter(
            "follow_clock",
            False,
            ParameterDescriptor(read_only=True, description="realtime: pace by an external /clock (a bag player)"),
        )
        self.declare_parameter(
            "command_timeout",
            0.0,
            ParameterDescriptor(
                read_only=True,
                description="[s] a command older than this is replaced by the safe input (README, Faults); "
                f"0: 0.05 s of simulated time in realtime, {LOCKSTEP_WAIT + 1:g} s of wall time waited for in "
                "lockstep (longer than the controllers' peer_wait)",
            ),
        )
        g = self.get_parameter
        robots = {r.strip() for r in g("robots").value.split(",") if r.strip()}
        if not robots or not robots <= {"unicycle", "manipulator"}:
            raise ConfigError("robots", f"must name unicycle and/or manipulator, got {g('robots').value!r}")
        self.sim_a, self.sim_b = "unicycle" in robots, "manipulator" in robots
        self.follow_clock = bool(g("follow_clock").value)
        if self.follow_clock and g("mode").value != "realtime":
            raise ConfigError("follow_clock", "needs mode realtime (in lockstep the plant owns the clock)")
        sc = load_scenario(g("scenario").value)
        if g("duration").value > 0:
            sc = sc.with_options(duration=g("duration").value)
        if g("control_rate").value > 0:
            sc = sc.with_options(control_rate=g("control_rate").value)
        u = sc.uncertainty
        if g("nominal").value:
            sc = sc.with_options(uncertainty=Uncertainty())
        elif g("seed").value >= 0:
            sc = sc.with_options(uncertainty=Uncertainty(u.armature, u.damping, u.mass, g("seed").value))
        self.sc = sc
        self.mode = g("mode").value
        if self.mode not in ("lockstep", "realtime"):
            raise ConfigError("mode", f"must be lockstep or realtime, got {self.mode!r}")
        self.x, self.arm, nominal = build_plants(sc)
        self.names = nominal.joint_names
        self.hold = ArmHold(nominal)  # the arm's safe input; the unicycle's is safety.brake_unicycle
        self.effort_limit = nominal.effort_limit
        timeout = g("command_timeout").value
        if timeout < 0 or timeout != timeout:
            raise ConfigError("command_timeout", f"must be >= 0 s, got {timeout}")
        self.command_timeout = timeout or (LOCKSTEP_WAIT + 1.0 if self.mode == "lockstep" else 0.05)
        self.safe = [False, False]  # robot driven by its safe input (no recent command)
        self.safe_steps = [0, 0]
        self._safe_from = [0, 0]  # lockstep: the step whose command a robot in its safe input missed [ns]
        self.clipped = 0
        self.republished = 0  # lockstep: states sent again while a step's commands are awaited (start-up, a loss)
        self._waiting_since = 0.0  # lockstep: wall time step k's state went out
        self.dt_ns = int(round(1e9 / sc.control_rate))
        self.steps = int(round(sc.duration * sc.control_rate))
        self.k = 0
        self.k_start = 0
        self.k_end = self.steps  # following an external clock, the run starts at its first time
        self._clock_ns: int | None = None
        self.started = False
        self.finished = False
        self.failed = False
        self.dropped = 0
        self.cmd_a: UnicycleInput | None = None
        self.cmd_b = None
        self.applied_b: list[float] = []  # the torque the arm held over the last period (JointState.effort)
        # state-to-command latency [s, wall] per robot: when step k's state went out (a ring of the last
        # LATENCY_RING steps) and, for each command of a step in the ring, how long after it arrived
        self._sent_at: list[tuple[int, float]] = [(-1, 0.0)] * LATENCY_RING
        self.latency: tuple[list[float], list[float]] = ([], [])
        self.cmd_stamp = [-1, -1]
        self.clock_pub = self.create_publisher(Clock, CLOCK, STREAM_QOS)
        self.odom_pub = self.create_publisher(Odometry, UNICYCLE_ODOM, STREAM_QOS)
        self.js_pub = self.create_publisher(JointState, ARM_JOINTS, STREAM_QOS)
        # raw: decoded by spfp_ros.cdr, which checks every field (and is much faster than rclpy's objects)
        self.create_subscription(UnicycleCommand, UNICYCLE_CMD, self._on_cmd_a, loop_qos(self.mode), raw=True)
        self.create_subscription(JointState, ARM_CMD, self._on_cmd_b, loop_qos(self.mode), raw=True)
        if self.follow_clock:
            self.create_subscription(Clock, CLOCK, self._on_clock, STREAM_QOS)
        self.need = g("wait_for_subscribers").value
        self.declare_parameter(
            "wait_for_node",
            "",
            ParameterDescriptor(
                read_only=True, description="also wait until this node (a recorder) subscribes to every stream topic"
            ),
        )
        self.wait_for_node = g("wait_for_node").value
        self.declare_parameter(
            "wait_for_client",
            "",
            ParameterDescriptor(
                read_only=True,
                description="also wait until this service has a client (a launcher's schedule, with --composed)",
            ),
        )
        self.wait_for_client = g("wait_for_client").value
        self.declare_parameter(
            "wait_for_clock_subscriber",
            "",
            ParameterDescriptor(
                read_only=True,
                description="also wait until this node subscribes to /clock (a launcher timing a schedule by it)",
            ),
        )
        self.wait_for_clock_node = g("wait_for_clock_subscriber").value
        self.declare_parameter(
            "summary_file",
            "",
            ParameterDescriptor(read_only=True, description="write {steps, wall_s, sim_s} as JSON here at the end"),
        )
        self.declare_parameter(
            "clock_every",
            10,
            ParameterDescriptor(read_only=True, description="publish /clock every N steps (10: 100 Hz at 1 kHz)"),
        )
        self.clock_every = max(1, self.get_parameter("clock_every").value)
        self.republish_period = self.get_parameter("republish_period").value
        self._t_start = 0.0
        self._last_publish = 0.0
        self._published_k = -1
        self.diag = DiagnosticsPublisher(self)

    def run(self, executor) -> None:  # noqa: ANN001
        """The node's own loop (the plant owns simulated time, so its pacing is on the wall clock, steady):
        wait for subscribers, then republish (lockstep) or tick (realtime) between callbacks."""
        period = 1.0 / self.sc.control_rate
        next_check = next_tick = time.monotonic()
        while rclpy.ok() and not self.finished:
            now = time.monotonic()
            self.diag.maybe_publish(self.k * self.dt_ns, self._report)
            if not self.started:
                if now >= next_check:
                    next_check = now + 0.05
                    self._wait_and_start()
                    next_tick = time.monotonic() + period
                executor.spin_once(timeout_sec=0.02)
            elif self.mode == "lockstep":
                if now - self._waiting_since > self.command_timeout:
                    self._command_timed_out()
                elif now - self._last_publish > self.republish_period:
                    self._publish_state()
                executor.spin_once(timeout_sec=0.02)
            elif self.follow_clock:
                self._follow_clock()
                executor.spin_once(timeout_sec=0.005)
            else:
                if now >= next_tick:
                    next_tick += period
                    if next_tick < now:  # fell behind: do not try to catch up
                        next_tick = now + period
                    self._tick()
                executor.spin_once(timeout_sec=max(0.0, min(next_tick - time.monotonic(), 0.01)))
        wall = time.monotonic() - self._t_start
        steps = self.k - self.k_start
        sim = steps * self.dt_ns * 1e-9
        self.get_logger().info(
            f"done: {steps} steps, t = {self.k * self.dt_ns * 1e-9:.3f} s; {sim:.3f} s simulated in {wall:.2f} s "
            f"wall ({sim / wall:.2f}x real time)"
        )
        summary = self.get_parameter("summary_file").value
        if summary:
            import json

            with open(summary, "w") as f:
                json.dump(
                    {
                        "steps": steps, "wall_s": wall, "sim_s": sim, "mode": self.mode,
                        "republished": self.republished, "safe_steps": self.safe_steps, **self._latency(),
                    },
                    f,
                )  # fmt: skip
        if self.failed:
            raise SystemExit(1)

    def _latency(self) -> dict:
        import numpy as np

        out = {}
        for name, lat in zip(("unicycle", "manipulator"), self.latency, strict=True):
            if lat:
                a = np.array(lat) * 1e6
                out[name] = {"p50_us": float(np.median(a)), "p99_us": float(np.percentile(a, 99)), "n": len(a)}
        return {"state_to_command_latency": out}

    # --- start-up -----------------------------------------------------------------------------------
    def _wait_and_start(self) -> None:
        if self.started:
            return
        from spfp_ros.topics import ARM_PATH, UNICYCLE_PATH

        both = self.sim_a and self.sim_b
        robots = [r for r, on in ((0, self.sim_a), (1, self.sim_b)) if on]
        counts = [self.count_subscribers((UNICYCLE_ODOM, ARM_JOINTS)[r]) for r in robots]
        peers = [self.count_subscribers((UNICYCLE_PATH, ARM_PATH)[r]) for r in robots] if both else []
        cmd_pubs = [self.count_publishers((UNICYCLE_CMD, ARM_CMD)[r]) for r in robots]
        if min(counts) < self.need or min(peers, default=self.need) < self.need or min(cmd_pubs) < 1:
            return
        if self.wait_for_node and not self._subscribed_everywhere(self.wait_for_node):
            return
        if self.wait_for_client and self.count_clients(self.wait_for_client) < 1:
            return
        if self.wait_for_clock_node and not self._subscribes(self.wait_for_clock_node, CLOCK):
            return
        if self.follow_clock:
            if self._clock_ns is None:
                return
            self.k = self.k_start = self._clock_ns // self.dt_ns
            self.k_end = self.k + self.steps
        self.started = True
        self._t_start = time.monotonic()
        self.get_logger().info(f"starting: {self.mode}, {self.sc.duration:g} s at {self.sc.control_rate:g} Hz")
        self._publish_state()

    def _subscribed_everywhere(self, node: str) -> bool:
        from spfp_ros.topics import TYPES

        return all(self._subscribes(node, topic) for topic in TYPES)

    def _subscribes(self, node: str, topic: str) -> bool:
        return any(i.node_name == node for i in self.get_subscriptions_info_by_topic(topic))

    # --- commands -----------------------------------------------------------------------------------
    def _on_cmd_a(self, buf: bytes) -> None:
        try:
            ns, u1, u2 = cdr.unicycle_command(buf)
        except MalformedMessageError:
            self.dropped += 1
            return
        u1, u2, clipped = saturate_unicycle(u1, u2)
        self.clipped += clipped
        self.cmd_a = UnicycleInput(u1, u2)
        self.cmd_stamp[0] = ns
        self._note_latency(0, ns)
        self._maybe_step()

    def _on_clock(self, msg: Clock) -> None:
        ns = stamp_ns(msg.clock)
        if self._clock_ns is not None and ns < self._clock_ns:
            self.get_logger().warning("/clock went backwards (a bag played again?): ignored", throttle_duration_sec=1.0)
            return
        self._clock_ns = ns

    def _on_cmd_b(self, buf: bytes) -> None:
        try:
            ns, tau = cdr.joint_efforts(buf, self.names)
        except MalformedMessageError:
            self.dropped += 1
            return
        self.cmd_b, clipped = saturate_efforts(tau, self.effort_limit)
        self.clipped += clipped
        self.cmd_stamp[1] = ns
        self._note_latency(1, ns)
        self._maybe_step()

    def _note_latency(self, robot: int, ns: int) -> None:
        k = ns // self.dt_ns
        sent_k, sent_t = self._sent_at[k % LATENCY_RING]
        if sent_k == k and len(self.latency[robot]) < LATENCY_MAX:
            self.latency[robot].append(time.monotonic() - sent_t)

    def _maybe_step(self) -> None:
        if self.mode != "lockstep" or not self.started or self.finished:
            return
        now = self.k * self.dt_ns
        for r, on in ((0, self.sim_a), (1, self.sim_b)):
            if on and self.safe[r] and self.cmd_stamp[r] >= self._safe_from[r]:
                # its controller answers again (late: the step it missed, or one since): waited for from now on,
                # so that it catches up with the plant instead of the plant running ahead of it
                self._set_safe(r, False)
        if any(on and self.cmd_stamp[r] != now and not self.safe[r] for r, on in self._robots()):
            return
        if self.k >= self.k_end:  # the last step answered: its path states and statuses are out, the run ends
            self.finished = True
            return
        self._advance()
        self._publish_state()

    def _report(self) -> list[tuple[str, int, str, dict]]:
        """/diagnostics: one status per simulated robot."""
        out = []
        for r, on in self._robots():
            if not on:
                continue
            name = ("unicycle", "manipulator")[r]
            if not self.started:
                level, msg = OK, "waiting for subscribers"
            elif self.safe[r]:
                level, msg = WARN, "no recent command: " + ("braking to rest" if r == 0 else "holding its pose")
            else:
                level, msg = OK, "commanded"
            values = {
                "t [s]": f"{self.k * self.dt_ns * 1e-9:.3f}", "mode": self.mode, "safe_input": self.safe[r],
                "safe_steps": self.safe_steps[r], "command_timeout [s]": self.command_timeout,
                "dropped_commands": self.dropped, "clipped_commands": self.clipped,
                "republished_states": self.republished,
            }  # fmt: skip
            out.append((name, level, msg, values))
        return out

    def _robots(self) -> tuple[tuple[int, bool], ...]:
        return ((0, self.sim_a), (1, self.sim_b))

    def _command_timed_out(self) -> None:
        """Lockstep: a command of step k did not come within the timeout: its robot gets the safe input
        (and is not waited for) until its controller answers again, step k or a later one."""
        now = self.k * self.dt_ns
        for r, on in self._robots():  # a controller that never answered yet is waited for (start-up)
            if on and 0 <= self.cmd_stamp[r] != now and not self.safe[r]:
                self._safe_from[r] = now
                self._set_safe(r, True)
        self._waiting_since = time.monotonic()
        self._maybe_step()

    def _set_safe(self, r: int, on: bool) -> None:
        self.safe[r] = on
        name = ("unicycle", "manipulator")[r]
        t = self.k * self.dt_ns * 1e-9
        if on:
            self.get_logger().warning(
                f"no command for the {name} at t = {t:.3f} s: "
                + ("braking to rest" if r == 0 else "holding its pose (gravity compensation and damping)")
            )
        else:
            if r == 1:
                self.hold.release()
            self.get_logger().info(f"commands for the {name} are back at t = {t:.3f} s")

    def _follow_clock(self) -> None:
        """Take the steps /clock has reached. Before the first commands, and after a jump of the clock by
        more than MAX_CATCH_UP steps (a stalled player), the plant's time is re-anchored to the clock instead
        of integrating a backlog with a stale command."""
        behind = self._clock_ns // self.dt_ns - self.k
        if behind <= 0 or self.finished:
            return
        if not self._have_commands() or behind > MAX_CATCH_UP:
            if self._have_commands():
                self.get_logger().warning(f"/clock jumped {behind} steps ahead: re-anchored", throttle_duration_sec=1.0)
            self.k = min(self._clock_ns // self.dt_ns, self.k_end)
            self._publish_state()
            if self.k >= self.k_end:  # re-anchored onto the last step: its state is out, the run is over
                self.finished = True
            return
        for _ in range(behind):
            self._tick()

    def _have_commands(self) -> bool:
        return (not self.sim_a or self.cmd_a is not None) and (not self.sim_b or self.cmd_b is not None)

    def _tick(self) -> None:
        if self.finished:
            return
        if self._have_commands():
            self._advance()
        self._publish_state()

    def _advance(self) -> None:
        dt, sub = self.sc.dt, self.sc.plant_substeps
        if self.mode == "realtime":  # a command older than the timeout (simulated time) is not used
            now = self.k * self.dt_ns
            for r, on in self._robots():
                stale = now - self.cmd_stamp[r] > self.command_timeout * 1e9
                if on and stale != self.safe[r]:
                    self._set_safe(r, stale)
        if self.sim_a:
            u = self.cmd_a
            if self.safe[0] or u is None:
                self.safe_steps[0] += 1
                u = UnicycleInput(*brake_unicycle(float(self.x[3])))
            self.x = unicycle_step(self.x, u, dt, sub)
        if self.sim_b:
            tau = self.cmd_b
            if self.safe[1] or tau is None:
                self.safe_steps[1] += 1
                tau = self.hold.torque(self.arm.q, self.arm.v)
            self.arm.step(tau, dt, sub)
            self.applied_b = tau.tolist()
        self.k += 1
        if self.k >= self.k_end and self.mode != "lockstep":  # lockstep ends once the last step is answered
            self.finished = True

    # --- states -------------------------------------------------------------------------------------
    def _publish_state(self) -> None:
        """Step k's states, serialized by spfp_ros.cdr_write (the same bytes as rclpy's, cheaper)."""
        ns = self.k * self.dt_ns
        x1, x2, x3, x4 = self.x
        u2 = float(self.cmd_a.u2) if self.cmd_a is not None else 0.0
        effort = self.applied_b
        try:
            js = cdr_write.joint_state(ns, ARM_FRAME, self.names, self.arm.q.tolist(), self.arm.v.tolist(), effort)
            quat = yaw_to_quaternion(float(x3))
            odom = cdr_write.odometry(ns, "odom", UNICYCLE_FRAME, (float(x1), float(x2), 0.0), quat, float(x4), u2)
        except ValueError as err:  # the integration blew up: stop rather than publish a NaN
            self.get_logger().error(f"plant state not finite at t = {ns * 1e-9:.3f} s ({err}): stopping")
            self.finished = self.failed = True
            return
        # the states first: they are on the control loop's critical path, /clock is not
        if self.sim_b:
            self.js_pub.publish(js)
        if self.sim_a:
            self.odom_pub.publish(odom)
        if not self.follow_clock and (self.k % self.clock_every == 0 or self.k >= self.k_end):
            self.clock_pub.publish(cdr_write.clock(ns))
        self._last_publish = time.monotonic()
        self._sent_at[self.k % LATENCY_RING] = (self.k, self._last_publish)
        if self._published_k != self.k:
            self._published_k, self._waiting_since = self.k, self._last_publish
        elif self.mode == "lockstep":
            self.republished += 1


def main() -> None:
    run_node(PlantSimNode)


if __name__ == "__main__":
    main()
