"""The node shape both controllers share: an adapter of spfp_core.team.MemberSession over DDS (Assumption 2).

Every message is decoded here (spfp_ros.cdr), handed to the session with the wall clock's monotonic time,
and whatever the session answers is encoded (spfp_ros.cdr_write) and published. The protocol itself (the
versioned constraint agreement, lockstep waiting, the watchdogs, the degraded law) is the session's.
"""

from __future__ import annotations

import time
from abc import abstractmethod
from pathlib import Path
from typing import Any

from rcl_interfaces.msg import SetParametersResult
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.exceptions import ParameterException
from rclpy.qos import QoSProfile

from spfp_core.errors import SpfpError
from spfp_core.scenario import Scenario, load_scenario, scenario_text
from spfp_core.team.messages import Outbox
from spfp_core.team.session import MemberSession, check_latency, session_settings
from spfp_msgs.msg import PathState, SyncStatus

from . import cdr, cdr_write, param_service, sync_params
from .convert import MalformedMessageError
from .diagnostics import ERROR, OK, WARN, DiagnosticsPublisher
from .member_params import declare_marker_rate, declare_member_parameters
from .rviz import RvizPublisher
from .stoppable_node import StoppableNode, log_line
from .topics import LATCHED_QOS, SCENARIO, STREAM_QOS, SYNC_STATUS, String, path_qos

LEVELS = {0: OK, 1: WARN, 2: ERROR}


class SyncedControllerNode(StoppableNode):
    """Base of /unicycle_controller and /manipulator_controller; a subclass makes the robot, decodes its
    plant's state and encodes its command."""

    OWN_PATH = PEER_PATH = FRAME = MARKERS = ""
    PUBLISH_STATUS = False

    def __init__(self, name: str, **kwargs: Any) -> None:
        super().__init__(name, start_parameter_services=False, **kwargs)
        param_service.start(self)  # the standard services, answering malformed requests with a reason
        settings_names = declare_member_parameters(self, self.PUBLISH_STATUS, self.degraded_speed())
        g = self.get_parameter
        scenario_file = Path(g("scenario").value)
        self.sc: Scenario = load_scenario(scenario_file)
        self.declare_robot_parameters()
        if g("control_rate").value > 0:
            self.sc = self.sc.with_options(control_rate=g("control_rate").value)
        if g("discretization").value:
            self.sc = self.sc.with_options(discretization=g("discretization").value)
        self.mode = g("mode").value
        # the scenario as this controller runs it, for any recorder (plot reads it from a bag without metadata)
        self.scenario_pub = self.create_publisher(String, SCENARIO, LATCHED_QOS)
        self.scenario_pub.publish(String(data=scenario_text(self.sc, scenario_file.read_text())))
        settings = session_settings(
            self.sc.control_rate,
            self.mode,
            **{k: g(k).value for k in settings_names},
            follow_peer=self.follows_peer(),
            discretization=self.sc.discretization,
            command_latency=g("command_latency").value,
        )
        self.kinds = sync_params.declare(self, self.sc)
        self.shared = sync_params.shared_names(self.kinds)
        initial = sync_params.config_from(sync_params.current_values(self, self.shared), self.kinds)
        self.session: MemberSession = self.make_session(settings, initial)
        self.use_deadline = self.mode == "realtime" and bool(g("peer_deadline").value)
        self._mirroring = False
        self.diag = DiagnosticsPublisher(self)
        self.add_on_set_parameters_callback(self._check_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        own_curve = self.sc.curves()[self.session.index]
        self.rviz = RvizPublisher(self, self.MARKERS, self.FRAME, own_curve, declare_marker_rate(self))
        # the loop's messages are published as bytes encoded by cdr_write (same bytes as rclpy's, cheaper)
        self.path_pub = self.create_publisher(PathState, self.OWN_PATH, self._path_qos(offered=True))
        self.status_pub = (
            self.create_publisher(SyncStatus, SYNC_STATUS, STREAM_QOS) if g("publish_status").value else None
        )
        events = SubscriptionEventCallbacks(deadline=self._on_peer_deadline) if self.use_deadline else None
        self.create_subscription(
            PathState, self.PEER_PATH, self.on_peer_message, self._path_qos(offered=False), raw=True,
            event_callbacks=events,
        )  # fmt: skip

    # --- what a robot's node provides ---------------------------------------------------------------
    @abstractmethod
    def make_session(self, settings: Any, initial: Any) -> MemberSession:
        """A new session of this robot (called again for a fresh timeline: nothing is declared here)."""

    @abstractmethod
    def decode_state(self, buf: bytes) -> tuple[int, Any]:
        """(stamp [ns], plant state for the session's robot); MalformedMessageError if it cannot be used."""

    @abstractmethod
    def publish_command(self, stamp_ns: int, cmd: Any) -> None: ...

    @abstractmethod
    def marker_values(self, obs: Any) -> tuple[list[float], float, float | None]:
        """(robot position [m], eta1 [m], heading [rad] or None) for the markers."""

    def declare_robot_parameters(self) -> None:
        """The robot's own parameters (declared once, before its session is made)."""

    def degraded_speed(self) -> float:
        return 0.0

    def follows_peer(self) -> bool:
        return False

    # --- messages -----------------------------------------------------------------------------------
    def on_state_message(self, buf: bytes) -> None:
        now = time.monotonic()
        try:
            ns, state = self.decode_state(buf)
        except MalformedMessageError as err:
            self._flush_logs(self.session.reject(f"plant state: {err}", now))
            return
        out = self.session.on_plant_state(ns, state, now)
        self._send(out)
        if out.observation is not None and self.rviz.due(ns):  # after the command: off the critical path
            self.rviz.publish(ns, *self.marker_values(out.observation))

    def on_peer_message(self, buf: bytes) -> None:
        now = time.monotonic()
        try:
            peer, cfg = cdr.path_state(buf)
        except MalformedMessageError as err:
            self._flush_logs(self.session.reject(f"peer path state: {err}", now))
            return
        self._send(self.session.on_teammate(1 - self.session.index, peer, cfg, now))

    def _on_peer_deadline(self, event) -> None:  # noqa: ANN001
        self._send(self.session.on_deadline_missed(event.total_count, time.monotonic()))

    def poll(self) -> None:
        """The session's watchdogs (wall time), called by the run loop between callbacks."""
        self._send(self.session.poll(time.monotonic()))
        level, msg, values = self.session.report()
        self.diag.maybe_publish(self.session.last_stamp_ns, lambda: [("synchronization", LEVELS[level], msg, values)])

    def _send(self, out: Outbox) -> None:
        if out.path is not None:
            st, cfg = out.path.state, out.path.config
            try:
                msg = cdr_write.path_state(
                    st.stamp_ns, self.FRAME, st.eta1, st.eta2, st.path_length, st.xi, st.distance, st.mode, cfg
                )
                self.path_pub.publish(msg)
            except ValueError as err:
                self.get_logger().error(f"no path state at t = {st.stamp_ns * 1e-9:.3f} s: {err}")
        if out.command is not None:
            self.publish_command(out.command_stamp, out.command)
        if out.status is not None and self.status_pub is not None:
            s = out.status
            try:
                msg = cdr_write.sync_status(s.stamp_ns, self.FRAME, s.constraint, s.kind, s.values, s.team, s.peer_age)
                self.status_pub.publish(msg)
            except ValueError as err:
                self.get_logger().error(f"no status at t = {s.stamp_ns * 1e-9:.3f} s: {err}")
        if out.adopted is not None:
            self._mirror(out.adopted)
        self._flush_logs(out)

    def _flush_logs(self, out: Outbox) -> None:
        log = self.get_logger()
        for level, text in out.logs:
            log_line(log, level, text)

    def _path_qos(self, offered: bool) -> QoSProfile:
        if offered:
            return path_qos(self.mode, True, 2.0 / self.sc.control_rate)
        return path_qos(self.mode, False, self.session.s.peer_timeout_ns * 1e-9 if self.use_deadline else None)

    # --- the shared parameters ----------------------------------------------------------------------
    def _mirror(self, cfg: Any) -> None:
        """Show a config adopted from the peer in this node's parameters."""
        self._mirroring = True
        try:
            self.set_parameters(sync_params.mirror_parameters(cfg))
        except (ParameterException, ValueError, TypeError) as err:  # the session checked it; never crash here
            self.get_logger().error(f"could not mirror the peer's config {cfg.name!r}: {err}")
        finally:
            self._mirroring = False

    def _check_parameters(self, params: list) -> SetParametersResult:
        for p in params:
            if p.name == "command_latency":
                try:
                    check_latency(p.value, self.session.s.period)
                except SpfpError as err:
                    return SetParametersResult(successful=False, reason=str(err))
        if self._mirroring:
            return SetParametersResult(successful=True)
        values = sync_params.current_values(self, self.shared)
        touched = [p for p in params if p.name in values]
        for p in touched:
            values[p.name] = p.value
        if not touched:
            return SetParametersResult(successful=True)
        # the active constraint as it would become, and every constraint whose coefficients change
        names = {values["constraint"]} | {p.name.split(".")[1] for p in touched if p.name.startswith("constraints.")}
        try:
            for name in sorted(names, key=str):
                self.session.check(sync_params.config_from({**values, "constraint": name}, self.kinds))
        except SpfpError as err:
            return SetParametersResult(successful=False, reason=str(err))
        return SetParametersResult(successful=True)

    def _apply_parameters(self, params: list) -> None:
        for p in params:
            if p.name == "command_latency":
                self.session.set_latency(p.value)
                self.get_logger().info(f"command latency {p.value:g} s: commands made {self.session.s.ahead:g} s ahead")
        if self._mirroring or not any(p.name in self.shared for p in params):
            return
        cfg = sync_params.config_from(sync_params.current_values(self, self.shared), self.kinds)
        g = self.get_parameter
        self.session.request(cfg, float(g("switch_time").value), float(g("switch_delay").value))
