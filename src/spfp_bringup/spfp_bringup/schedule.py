"""Apply a scenario's constraint schedule to running controllers through the standard parameter
services (rcl_interfaces/srv/SetParametersAtomically), as `ros2 param set` would."""

from __future__ import annotations

import struct
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import ParameterEvent
from rcl_interfaces.srv import SetParametersAtomically
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_parameter_events
from rosgraph_msgs.msg import Clock

CLOCK_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)

TARGET = "/manipulator_controller"
CONTROLLERS = ("/unicycle_controller", "/manipulator_controller")
# the launcher's node: it subscribes to /clock once it has found TARGET's parameter service, and with a
# schedule the plant starts the run only once this node subscribes to /clock (launch.py)
LAUNCH_NODE = "spfp_launch"
LEAD_S = 1.0  # simulated seconds before the switch at which the request is sent
FIND_S = 30.0  # [s, wall] at most for finding the service; then /clock is subscribed (the run starts) anyway


Switch = str | dict[str, str]  # the pair's constraint name, or a team's {"edges.<edge>.constraint": name}


def _as_params(switch: Switch) -> dict[str, str]:
    return {"constraint": switch} if isinstance(switch, str) else dict(switch)


def _label(params: dict[str, str]) -> str:
    """How a switch is named in the notes: the pair's constraint, or each edge's ("bases:periodic, ...")."""
    if set(params) == {"constraint"}:
        return params["constraint"]
    return ", ".join(f"{k.split('.')[1]}:{v}" for k, v in sorted(params.items()))


class ScheduleApplier:
    """Sends each scheduled switch (after t = 0) ahead of time with switch_time set, so that every
    controller switches exactly at the scheduled step. Notes each switch for the launcher to print: the
    schedule's when accepted, any other (a `param set` or `constraint set` from anywhere) when a
    controller's constraint parameters change (/parameter_events), with the node it was asked of. A switch
    is the pair's constraint name or a team's edges' constraints ({"edges.<edge>.constraint": name}), sent to
    `target` (the pair's arm controller, or a team member's)."""

    def __init__(
        self, schedule: tuple[tuple[float, Switch], ...], initial: Switch | None = None, target: str = TARGET,
        controllers: tuple[str, ...] = CONTROLLERS,
    ) -> None:  # fmt: skip
        """`schedule`: the switches to send; `initial`: the constraint(s) the run starts with."""
        if not rclpy.ok():
            # Ctrl-C and SIGTERM stay the launch's (stop_signals): it stops its nodes itself (rclpy's handler
            # would shut this context down first and make the next spin raise instead)
            from rclpy.signals import SignalHandlerOptions

            rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
        self.node = Node(LAUNCH_NODE)  # simulated time from its own /clock subscription below
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self._events = 0  # messages taken: spin_once goes on while it takes some
        self.pending = [(t, _as_params(sw)) for t, sw in schedule if t > 0.0]
        self.target, self.controllers = target, controllers
        # the team's constraints, as the controllers' parameters last said
        self.active: dict[str, str] = _as_params(initial) if initial is not None else {}
        self._asked: list[dict[str, str]] = []  # the schedule's switches sent, not yet seen on /parameter_events
        self._from = dict(self.active)  # the constraints before the schedule's switch in flight
        self.now = 0.0
        self.errors: list[str] = []
        self.warnings: list[str] = []
        # the switch whose request is in flight: (its time, parameters, simulated and wall time of sending)
        self._due: tuple[float, dict[str, str], float, float] | None = None
        self.client = self.node.create_client(SetParametersAtomically, f"{target}/set_parameters_atomically")
        self._clock = None  # the /clock subscription, made once the service is found (spin_once)
        self._find_by = time.monotonic() + FIND_S
        self._future = None
        self.notes: list[str] = []  # a line per switch taken, for the launcher to print
        # [s] the newest simulated time seen, for the progress: /clock when subscribed, and the nodes'
        # /diagnostics (1 Hz, stamped in simulated time), which cost the loop nothing
        self.seen = 0.0
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 10)
        self._last_sent = -1.0  # the newest switch sent: the next is sent only after it (one pending a node)
        self.node.create_subscription(
            ParameterEvent, "/parameter_events", self._on_parameter_event, qos_profile_parameter_events
        )

    def _watched(self, name: str) -> bool:
        return name == "constraint" or (name.startswith("edges.") and name.endswith(".constraint"))

    def _on_parameter_event(self, msg: ParameterEvent) -> None:
        self._events += 1
        if msg.node not in self.controllers:
            return
        changed = {p.name: p.value.string_value for p in msg.changed_parameters if self._watched(p.name)}
        after = {**self.active, **changed}
        if not changed or after == self.active:
            return  # a teammate adopting a switch already noted
        before, self.active = self.active, after
        asked = [a for a in self._asked if {**before, **a} == after]
        if asked:  # the schedule's own: its note comes with the answer
            self._asked.remove(asked[0])
            return
        t = msg.stamp.sec + 1e-9 * msg.stamp.nanosec
        moved = {k: v for k, v in after.items() if before.get(k) != v}
        self.notes.append(
            f"switch {_label({k: before.get(k, '?') for k in moved})} -> {_label(moved)} asked of {msg.node} at "
            f"t = {t:.3f} s (a parameter set)"
        )

    def _on_clock(self, raw: bytes) -> None:
        self._events += 1
        if len(raw) < 12:
            return  # not a Clock (CDR: a 4-byte header, int32 sec, uint32 nanosec): ignored
        sec, nanosec = struct.unpack_from("<iI" if raw[1] == 1 else ">iI", raw, 4)
        self.now = sec + 1e-9 * nanosec
        self.seen = max(self.seen, self.now)

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        self._events += 1
        self.seen = max(self.seen, msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec)

    def spin_once(self, timeout: float) -> None:
        if self._clock is None and self.pending:
            found = self.client.service_is_ready()
            if found or time.monotonic() >= self._find_by:
                if not found:
                    self.warnings.append(
                        f"{self.target}'s parameter service not found within {FIND_S:g} s: the run started without "
                        "it, a scheduled switch may come late"
                    )
                # only the newest time matters: depth 1, so that a backlog of /clock never delays a switch
                self._clock = self.node.create_subscription(Clock, "/clock", self._on_clock, CLOCK_QOS, raw=True)
        self.executor.spin_once(timeout_sec=timeout)
        for _ in range(20):  # and whatever else is ready, until nothing is (bounded)
            before = self._events
            self.executor.spin_once(timeout_sec=0.0)
            if self._events == before:
                break
        if self._future is not None and self._future.done():
            res = self._future.result()
            if res is None or not res.result.successful:
                self.errors.append(f"switch refused: {res.result.reason if res else 'no answer'}")
            elif self._due is not None and self.now <= self._due[0]:
                t, params, sent_at, _ = self._due
                before = {k: self._from.get(k, "?") for k in params}
                self.notes.append(
                    f"switch {_label(before)} -> {_label(params)} at t = {t:g} s (the scenario's schedule), "
                    f"accepted at t = {self.now:.3f} s"
                )
            elif self._due is not None:
                t, params, sent_at, sent_wall = self._due
                self.warnings.append(
                    f"the switch to {_label(params)} due at t = {t:g} s, sent at t = {sent_at:.3f} s, was answered "
                    f"at t = {self.now:.3f} s ({time.monotonic() - sent_wall:.3f} s of wall time later): it may "
                    "have taken effect late"
                )
            self._future, self._due = None, None
        ahead = self.now >= self.pending[0][0] - LEAD_S if self.pending else False
        if ahead and self._future is None and self.now > self._last_sent:
            t, params = self.pending.pop(0)
            if not self.client.service_is_ready():
                self.pending.insert(0, (t, params))
                return
            req = SetParametersAtomically.Request()
            req.parameters = [Parameter("switch_time", value=float(t)).to_parameter_msg()] + [
                Parameter(k, value=v).to_parameter_msg() for k, v in params.items()
            ]
            self._future, self._due = self.client.call_async(req), (t, params, self.now, time.monotonic())
            self._from = dict(self.active)
            self._asked.append(params)
            self._last_sent = t

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=0)
        self.node.destroy_node()
        rclpy.try_shutdown()
