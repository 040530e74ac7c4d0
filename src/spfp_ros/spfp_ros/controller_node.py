"""The node shape both controllers share: an adapter of spfp_core.team.MemberSession over DDS (Assumption 2),
for the pair's unicycle or arm, or for any member of a team scenario (member_role).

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
from spfp_core.runs.scenario import Scenario, scenario_text
from spfp_core.runs.team_run import team_edges
from spfp_core.runs.team_scenario import team_text
from spfp_core.team.messages import Outbox
from spfp_core.team.session import MemberSession, check_latency, session_settings
from spfp_msgs.msg import PathState, SyncStatus

from . import cdr, cdr_write, param_service, sync_params
from .convert import MalformedMessageError
from .diagnostics import ERROR, OK, WARN, DiagnosticsPublisher
from .member_params import declare_marker_rate, declare_member_parameters
from .member_role import MemberRole, member_role
from .rviz import RvizPublisher
from .stoppable_node import StoppableNode, log_line
from .topics import LATCHED_QOS, SCENARIO, STREAM_QOS, SYNC_STATUS, String, path_qos

LEVELS = {0: OK, 1: WARN, 2: ERROR}


class SyncedControllerNode(StoppableNode):
    """Base of /unicycle_controller and /manipulator_controller (a team's /<member>_controller); a subclass
    makes the robot, decodes its plant's state and encodes its command."""

    KIND = ""  # "unicycle" | "manipulator"
    PUBLISH_STATUS = False

    def __init__(self, name: str, node_name: str | None = None, shared_law: Any = None, **kwargs: Any) -> None:
        """`node_name`: the node's own name instead of `name` (a team's members composed in one process);
        `shared_law`: the team law's outputs shared with the members of the same process
        (team_law.SharedEvaluations)."""
        super().__init__(node_name or name, start_parameter_services=False, **kwargs)
        self.shared_law = shared_law
        param_service.start(self)  # the standard services, answering malformed requests with a reason
        settings_names = declare_member_parameters(self, self.PUBLISH_STATUS, self.degraded_speed())
        g = self.get_parameter
        scenario_file = Path(g("scenario").value)
        self.role: MemberRole = member_role(
            scenario_file, g("member").value, self.KIND, g("control_rate").value, g("discretization").value
        )
        role = self.role
        self.team = role.team
        self.sc: Scenario | None = role.pair
        self.declare_robot_parameters()
        self.mode = g("mode").value
        # the scenario as this controller runs it, for any recorder (plot reads it from a bag without metadata)
        raw = scenario_file.read_text()
        if self.team is not None:
            text = team_text(self.team, raw)
        else:
            assert self.sc is not None
            text = scenario_text(self.sc, raw)
        self.scenario_pub = self.create_publisher(String, SCENARIO, LATCHED_QOS)
        self.scenario_pub.publish(String(data=text))
        run = self.sc if self.sc is not None else self.team
        assert run is not None
        settings = session_settings(
            run.control_rate,
            self.mode,
            **{k: g(k).value for k in settings_names},
            follow_peer=self.follows_peer(),
            discretization=run.discretization,
            command_latency=g("command_latency").value,
        )
        if self.team is None:
            self.kinds = sync_params.declare(self, self.sc)
            self.shared = sync_params.shared_names(self.kinds)
        else:
            self.edges = team_edges(self.team)
            sync_params.declare_team(self, self.team)
            self.shared = sync_params.team_shared_names(self.edges)
        initial = self._config_from(sync_params.current_values(self, self.shared))
        self.session: MemberSession = self.make_session(settings, initial)
        self.use_deadline = self.mode == "realtime" and bool(g("peer_deadline").value)
        self._mirroring = False
        self.diag = DiagnosticsPublisher(self)
        self.add_on_set_parameters_callback(self._check_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        moved = role.marker_point if role.base is not None else None
        self.rviz = RvizPublisher(self, role.name, role.marker_frame, role.path, declare_marker_rate(self), moved)
        # the loop's messages are published as bytes encoded by cdr_write (same bytes as rclpy's, cheaper)
        self.path_pub = self.create_publisher(PathState, role.topics.path, self._path_qos(offered=True))
        status_topic = SYNC_STATUS if self.team is None else f"{role.name}/sync_status"
        self.status_pub = (
            self.create_publisher(SyncStatus, status_topic, STREAM_QOS) if g("publish_status").value else None
        )
        # a team: the status of each edge this member is the first of, on edges/<edge>/status
        self._edges_sent: Any = None  # the law's edge values last published (a new object each evaluation)
        self.edge_pubs = {
            e.name: self.create_publisher(SyncStatus, f"edges/{e.name}/status", STREAM_QOS)
            for e in (self.edges if self.team is not None else ())
            if e.a == role.index
        }
        self._deadline_misses: dict[int, int] = {}  # per teammate's subscription
        for j, topic in role.mates.items():
            events = (
                SubscriptionEventCallbacks(deadline=lambda e, j=j: self._on_peer_deadline(j, e))
                if self.use_deadline
                else None
            )
            self.create_subscription(
                PathState, topic, lambda buf, j=j: self.on_peer_message(j, buf), self._path_qos(offered=False),
                raw=True, event_callbacks=events,
            )  # fmt: skip

    def _config_from(self, values: dict[str, object]) -> Any:
        if self.team is None:
            return sync_params.config_from(values, self.kinds)
        return sync_params.team_config_from(values, self.edges)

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

    def on_peer_message(self, member: int, buf: bytes) -> None:
        now = time.monotonic()
        try:
            peer, cfg = cdr.path_state(buf)
        except MalformedMessageError as err:
            self._flush_logs(self.session.reject(f"peer path state: {err}", now))
            return
        self._send(self.session.on_teammate(member, peer, cfg, now))

    def _on_peer_deadline(self, member: int, event) -> None:  # noqa: ANN001
        self._deadline_misses[member] = event.total_count
        self._send(self.session.on_deadline_missed(sum(self._deadline_misses.values()), time.monotonic()))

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
                    st.stamp_ns, self.role.frame, st.eta1, st.eta2, st.path_length, st.xi, st.distance, st.mode, cfg
                )
                self.path_pub.publish(msg)
            except ValueError as err:
                self.get_logger().error(f"no path state at t = {st.stamp_ns * 1e-9:.3f} s: {err}")
        if out.command is not None:
            self.publish_command(out.command_stamp, out.command)
        if out.status is not None and self.status_pub is not None:
            s = out.status
            try:
                msg = cdr_write.sync_status(
                    s.stamp_ns, self.role.frame, s.constraint, s.kind, s.values, s.team, s.peer_age
                )
                self.status_pub.publish(msg)
            except ValueError as err:
                self.get_logger().error(f"no status at t = {s.stamp_ns * 1e-9:.3f} s: {err}")
        if out.status is not None and self.edge_pubs:
            self._send_edges(out.status)
        if out.adopted is not None:
            self._mirror(out.adopted)
        self._flush_logs(out)

    def _send_edges(self, s: Any) -> None:
        """Each owned edge's SyncStatus: its constraint and kind, its G and dG/dt, the team's e_v, v(t) and dG's
        smallest singular value, as the step's law ran on it (an edge to a lost member: none)."""
        values = getattr(self.session.law, "edge_values", {})
        if values is self._edges_sent:  # the law did not run this step (degraded): nothing new of any edge
            return
        self._edges_sent = values
        chosen = dict(part.partition(":")[::2] for part in s.constraint.split(","))
        for e in self.edges:
            pub = self.edge_pubs.get(e.name)
            ge = values.get(e.name)
            if pub is None or ge is None or e.name not in chosen:
                continue
            name = chosen[e.name]
            g, e2 = ge
            try:
                msg = cdr_write.sync_status(
                    s.stamp_ns, self.role.frame, name, e.kinds.get(name, ""), (g, g, e2, *s.values[3:]), s.team,
                    s.peer_age,
                )  # fmt: skip
                pub.publish(msg)
            except ValueError as err:
                self.get_logger().error(f"no status of edge {e.name} at t = {s.stamp_ns * 1e-9:.3f} s: {err}")

    def _flush_logs(self, out: Outbox) -> None:
        log = self.get_logger()
        for level, text in out.logs:
            log_line(log, level, text)

    def _path_qos(self, offered: bool) -> QoSProfile:
        if offered:
            return path_qos(self.mode, True, 2.0 / self.role.control_rate)
        return path_qos(self.mode, False, self.session.s.peer_timeout_ns * 1e-9 if self.use_deadline else None)

    # --- the shared parameters ----------------------------------------------------------------------
    def _mirror(self, cfg: Any) -> None:
        """Show a config adopted from a teammate in this node's parameters."""
        self._mirroring = True
        try:
            if self.team is None:
                self.set_parameters(sync_params.mirror_parameters(cfg))
            else:
                self.set_parameters(sync_params.team_mirror_parameters(cfg, self.edges))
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
        try:
            for candidate in self._candidates(values, touched):
                self.session.check(self._config_from(candidate))
        except SpfpError as err:
            return SetParametersResult(successful=False, reason=str(err))
        return SetParametersResult(successful=True)

    def _candidates(self, values: dict[str, object], touched: list) -> list[dict[str, object]]:
        """The configs a set of parameters must leave buildable: the active one as it would become, and each
        constraint whose coefficients change as if it were active (on its edge, for a team)."""
        if self.team is None:
            names = {values["constraint"]}
            names |= {p.name.split(".")[1] for p in touched if p.name.startswith("constraints.")}
            return [{**values, "constraint": name} for name in sorted(names, key=str)]
        out = [values]
        for p in touched:
            parts = p.name.split(".")  # edges.<edge>.constraints.<name>.<field>
            if len(parts) == 5 and parts[0] == "edges" and parts[2] == "constraints":
                out.append({**values, f"edges.{parts[1]}.constraint": parts[3]})
        return out

    def _apply_parameters(self, params: list) -> None:
        for p in params:
            if p.name == "command_latency":
                self.session.set_latency(p.value)
                self.get_logger().info(f"command latency {p.value:g} s: commands made {self.session.s.ahead:g} s ahead")
        if self._mirroring or not any(p.name in self.shared for p in params):
            return
        cfg = self._config_from(sync_params.current_values(self, self.shared))
        g = self.get_parameter
        self.session.request(cfg, float(g("switch_time").value), float(g("switch_delay").value))
