"""The node shape both controllers share (Assumption 2 over DDS).

Every control step: the plant's state for step k arrives -> the controller computes its path state and
publishes it (with its latest synchronization config) -> with the peer's path state of the same step
(lockstep) or the latest one it has (realtime), it evaluates the tangential law for the config both
agree on (spfp_core.sync_config) -> it publishes its command stamped with step k. A repeated state for a
step already handled (the plant republishes until it gets commands) is answered with the same messages,
so a message lost at start-up does not stall the loop and nothing is computed twice.
"""

from __future__ import annotations

import math
import time
from abc import abstractmethod
from collections import deque
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.duration import Duration
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.exceptions import ParameterException
from rclpy.qos import QoSProfile

from spfp_core.errors import ConfigError, ControlError, SpfpError
from spfp_core.scenario import Scenario, default_scenario_path, load_scenario
from spfp_core.sync_config import SyncConfig, build_constraint, build_profile, newest, select_active
from spfp_core.sync_control import SyncOutput, tangential_commands
from spfp_msgs.msg import PathState, SyncStatus

from . import cdr, cdr_write, param_service, sync_params
from .convert import MalformedMessageError
from .diagnostics import ERROR, OK, WARN, DiagnosticsPublisher
from .rviz import RvizPublisher
from .stoppable_node import StoppableNode
from .topics import LOCKSTEP_WAIT, STREAM_QOS, SYNC_STATUS, loop_qos

RESTART_JUMP_NS = 1_000_000_000  # plant states this far back in time: the plant was restarted
ACCEL_BASE_NS = 2_000_000  # follow_peer: the peer's acceleration is differenced over at least 2 ms


class SyncedControllerNode(StoppableNode):
    """Base of /unicycle_controller and /manipulator_controller."""

    ORIGIN = 0
    OWN_PATH = ""
    PEER_PATH = ""
    PUBLISH_STATUS = False
    FRAME = ""

    def __init__(self, name: str, **kwargs: Any) -> None:
        super().__init__(name, start_parameter_services=False, **kwargs)
        param_service.start(self)  # the standard services, answering malformed requests with a reason
        ro = ParameterDescriptor(read_only=True)
        self.declare_parameter(
            "scenario",
            str(default_scenario_path()),
            ParameterDescriptor(read_only=True, description="scenario YAML (curves, gains, initial constraint)"),
        )
        self.declare_parameter(
            "mode",
            "lockstep",
            ParameterDescriptor(
                read_only=True,
                description="lockstep: wait for the peer's path state of the same step; realtime: use the latest",
            ),
        )
        self.declare_parameter(
            "switch_delay",
            0.0,
            ParameterDescriptor(
                description="delay [s, simulated] before a parameter change of the constraint takes effect "
                "(realtime: a few periods, so that both nodes switch together)"
            ),
        )
        self.declare_parameter("publish_status", self.PUBLISH_STATUS, ro)
        self.declare_parameter(
            "control_rate", 0.0, ParameterDescriptor(read_only=True, description="[Hz] (0: the scenario's)")
        )
        self.sc: Scenario = load_scenario(self.get_parameter("scenario").value)
        rate = self.get_parameter("control_rate").value
        if not isinstance(rate, float) or not math.isfinite(rate) or rate < 0:
            raise ConfigError("control_rate", f"must be a number >= 0 Hz, got {rate!r}")
        if rate > 0:
            self.sc = self.sc.with_options(control_rate=rate)
        self.mode = self.get_parameter("mode").value
        if self.mode not in ("lockstep", "realtime"):
            raise ConfigError("mode", f"must be lockstep or realtime, got {self.mode!r}")
        self._declare_watchdogs()
        self.kinds = sync_params.declare(self, self.sc)
        self.shared = sync_params.shared_names(self.kinds)
        self.curve_a, self.curve_b = self.sc.curves()
        self.la, self.lb = self.curve_a.length, self.curve_b.length
        cfg = sync_params.config_from(sync_params.current_values(self, self.shared), self.kinds)
        sync_params.validate(cfg, self.la, self.lb)
        self.active = cfg  # version 0, origin 0 on both nodes: the same initial config
        self.latest = self.active
        self.peer_latest: SyncConfig | None = None
        self._use(self.active)
        self._mirroring = False
        self._last_stamp_ns = 0
        self.dropped = 0
        self.diag = DiagnosticsPublisher(self)
        self.add_on_set_parameters_callback(self._check_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)

        # the loop's messages are published as bytes encoded by cdr_write (same bytes as rclpy's, cheaper)
        self.path_pub = self.create_publisher(PathState, self.OWN_PATH, self._path_qos(offered=True))
        self._own_length = self.la if self.ORIGIN == 0 else self.lb
        self._peer_length = self.lb if self.ORIGIN == 0 else self.la
        self.rviz = self._make_rviz()
        self.status_pub = (
            self.create_publisher(SyncStatus, SYNC_STATUS, STREAM_QOS)
            if self.get_parameter("publish_status").value
            else None
        )
        self.create_subscription(
            PathState, self.PEER_PATH, self._on_peer, self._path_qos(offered=False), raw=True,  # see cdr.py
            event_callbacks=SubscriptionEventCallbacks(deadline=self._on_peer_deadline) if self.use_deadline else None,
        )  # fmt: skip
        self._peer: dict[int, tuple[cdr.PeerState, SyncConfig]] = {}
        self._peer_last: tuple[cdr.PeerState, SyncConfig] | None = None
        self._peer_cfg_ok: SyncConfig | None = None
        self._pending: tuple[int, Any, bytes, SyncConfig] | None = None  # (stamp, obs, our path state, its config)
        self._answered: tuple[int, bytes, bytes | None] | None = None  # (stamp, path state, command)

    def _declare_watchdogs(self) -> None:
        """Read-only parameters of the fault behaviour (README, "Faults")."""
        period = 1.0 / self.sc.control_rate
        specs = {
            "peer_timeout": (0.0, "[s, simulated] peer path state older than this: degraded "
                             "(0: 5 control periods in lockstep, 0.05 s in realtime)"),
            "peer_wait": (LOCKSTEP_WAIT, "[s, wall] lockstep: wait this long for the peer's path state of a "
                          "step (above the plant's republish period, so a lost message is recovered first; long "
                          "enough that a peer stalled by a loaded host is waited for)"),
            "plant_timeout": (0.5, "[s, wall] no plant state for this long: plant lost, not commanding"),
            "degraded_speed": (self.default_degraded_speed(), "[m/s] speed along the path while degraded"),
            "degraded_gain": (1.0, "[1/s] rate at which the speed along the path goes to degraded_speed"),
            "test_peer_delay": (0.0, "[s, wall] TEST ONLY: hold each received peer path state this long before "
                                "using it (network delay: this kernel has no netem)"),
        }  # fmt: skip
        values = {}
        for name, (default, text) in specs.items():
            self.declare_parameter(name, default, ParameterDescriptor(read_only=True, description=text))
            v = self.get_parameter(name).value
            if not isinstance(v, float) or not math.isfinite(v) or v < 0.0:
                raise ConfigError(name, f"must be a finite number >= 0, got {v!r}")
            values[name] = v
        self.declare_parameter(
            "peer_deadline",
            True,
            ParameterDescriptor(
                read_only=True,
                description="realtime: request a QoS deadline (peer_timeout) on the peer's path states; a "
                "publisher without a deadline (a bag player, ros2 topic pub) then does not match: set false",
            ),
        )
        self.use_deadline = self.mode == "realtime" and bool(self.get_parameter("peer_deadline").value)
        timeout = values["peer_timeout"] or (5 * period if self.mode == "lockstep" else 0.05)
        if self.mode == "realtime" and timeout < 2 * period:
            raise ConfigError("peer_timeout", f"must be at least 2 control periods ({2 * period:g} s) in realtime")
        self.peer_timeout_ns = int(round(timeout * 1e9))
        self.peer_wait, self.plant_timeout = values["peer_wait"], values["plant_timeout"]
        # a plant lost and back at most this far after its last state had stalled (lockstep: the same step or
        # the next; realtime: it does not catch up); anything else after a loss is a restarted plant
        self._resume_ns = 2 * int(round(period * 1e9))
        self.degraded_speed, self.degraded_gain = values["degraded_speed"], values["degraded_gain"]
        self.peer_delay = values["test_peer_delay"]
        self._delayed: deque[tuple[float, bytes]] = deque()
        self.peer_lost = self.plant_lost = False
        self.peer_age = 0.0
        self.peer_losses = 0
        self.deadline_misses = 0
        self.forced_steps = 0  # lockstep steps commanded without the peer's path state of the step
        self._peer_stalled = False  # lockstep: a step was forced; no waiting until a peer path state arrives again
        self.bounded_steps = 0  # steps whose tangential commands sync_control.bound_commands scaled down
        # follow_peer (the arm only): the peer's acceleration along its path [m/s^2], a backward difference
        # of its speed over at least ACCEL_BASE_NS, and the older state of the difference (stamp, speed)
        self.follow_peer = False
        self.peer_accel = 0.0
        self._accel_ref: tuple[int, float] | None = None
        self._first_stamp_ns: int | None = None
        self._pending_since = 0.0
        self._last_state_wall = 0.0

    def _path_qos(self, offered: bool) -> QoSProfile:
        """Path states in realtime carry a QoS deadline, the watchdog's second signal: the writer offers
        2 control periods, the peer's reader requests peer_timeout (>= 2 periods, so they always match)."""
        if self.mode != "realtime":
            return STREAM_QOS
        if not offered and not self.use_deadline:
            return loop_qos(self.mode)
        base = STREAM_QOS if offered else loop_qos(self.mode)
        deadline = 2.0 / self.sc.control_rate if offered else self.peer_timeout_ns * 1e-9
        return QoSProfile(
            reliability=base.reliability, history=base.history, depth=base.depth, durability=base.durability,
            deadline=Duration(nanoseconds=int(round(deadline * 1e9))),
        )  # fmt: skip

    def _on_peer_deadline(self, event) -> None:  # noqa: ANN001
        """No peer path state within peer_timeout (wall): degraded now, without waiting for the next step's
        age check (which brings the team back once fresh states arrive)."""
        self.deadline_misses = event.total_count
        # the peer is lost only while our own plant's states still come: fresher than half the timeout (at least
        # 2 periods), so that a plant that stopped (the end of a run, a crash) does not read as a lost peer
        timeout = self.peer_timeout_ns * 1e-9
        fresh = min(timeout, max(0.5 * timeout, 2.0 / self.sc.control_rate))
        own_fresh = time.monotonic() - self._last_state_wall < fresh
        if not self.peer_lost and own_fresh and self._first_stamp_ns is not None:
            self.get_logger().warning("QoS deadline: no peer path state within peer_timeout", throttle_duration_sec=1.0)
            self._set_peer_lost(True, self._last_stamp_ns)

    def default_degraded_speed(self) -> float:
        """Speed along the path while the peer is lost [m/s]: rest, unless the robot needs motion."""
        return 0.0

    # --- hooks of the two controllers ---------------------------------------------------------------
    @abstractmethod
    def own_eta(self, obs: Any) -> tuple[float, float]:
        """(eta1, eta2) of this robot from an observation."""

    @abstractmethod
    def unicycle_starting(self, obs: Any, peer: cdr.PeerState | None) -> bool:
        """Whether the unicycle is still in its start-up law."""

    @abstractmethod
    def pick(self, so: SyncOutput) -> float:
        """This robot's tangential command out of the law's output."""

    @abstractmethod
    def make_command(self, obs: Any, v_par: float, stamp_ns: int) -> bytes:
        """Command message for this robot, serialized (spfp_ros.cdr_write)."""

    @abstractmethod
    def publish_command(self, cmd: bytes) -> None: ...

    # --- the control step ---------------------------------------------------------------------------
    def handle_state(self, ns: int, observe) -> None:  # noqa: ANN001
        """Called by the subclass with the state's stamp and a thunk computing the observation."""
        if self._delayed:
            self._release_delayed()
        resumed = self._last_stamp_ns <= ns <= self._last_stamp_ns + self._resume_ns
        if ns < self._last_stamp_ns - RESTART_JUMP_NS or (self.plant_lost and not resumed):
            # a plant lost and back elsewhere in time (a restart: from 0, or from /clock behind a bag player), or
            # one whose time leapt back
            self._forget_timeline(
                f"plant time went from {self._last_stamp_ns * 1e-9:.3f} s to {ns * 1e-9:.3f} s: a restarted plant"
            )
        if ns >= self._last_stamp_ns:
            self._last_state_wall = time.monotonic()
            if self.plant_lost:  # back where it was (a stalled plant: its timeline and our state go on)
                self.plant_lost = False
                self._pending_since = self._last_state_wall  # the peer gets peer_wait again for a held step
                self.get_logger().info(f"plant states again from t = {ns * 1e-9:.3f} s")
        if self._answered is not None and self._answered[0] == ns:
            self.path_pub.publish(self._answered[1])
            if self._answered[2] is not None:
                self.publish_command(self._answered[2])
            return
        if self._pending is not None and self._pending[0] == ns:
            self.path_pub.publish(self._pending[2])
            self._try_command()  # held while the plant was lost: it may be answered now
            return
        if ns < self._last_stamp_ns:
            return  # an old state (replayed or reordered): ignore
        self._last_stamp_ns = ns
        if self._first_stamp_ns is None:
            self._first_stamp_ns = ns
        try:
            obs = observe()
        except SpfpError as err:  # e.g. a state outside the projection's tube: no command (the plant brakes)
            self.dropped += 1
            self.get_logger().error(f"no control at t = {ns * 1e-9:.3f} s: {err}", throttle_duration_sec=1.0)
            return
        eta1, eta2, xi, distance, mode = self.path_values(obs)
        msg_cfg = self.latest
        try:
            msg = cdr_write.path_state(ns, self.FRAME, eta1, eta2, self._own_length, xi, distance, mode, msg_cfg)
        except ValueError as err:  # a non-finite own state: nothing goes out (the plant's timeout takes over)
            self.get_logger().error(f"no path state at t = {ns * 1e-9:.3f} s: {err}", throttle_duration_sec=1.0)
            return
        self.path_pub.publish(msg)
        self._pending = (ns, obs, msg, msg_cfg)
        self._pending_since = self._last_state_wall
        self._answered = None
        self._try_command()
        if self.rviz.due(ns):  # after the command: off the loop's critical path
            self.rviz.publish(ns, *self.marker_values(obs))

    def _make_rviz(self) -> RvizPublisher:
        rate = self.declare_parameter(
            "marker_rate",
            10.0,
            ParameterDescriptor(
                read_only=True, description="[Hz, simulated] RViz markers of the robot (0: none; the path is sent once)"
            ),
        ).value
        if not isinstance(rate, float) or not math.isfinite(rate) or rate < 0:
            raise ConfigError("marker_rate", f"must be a number >= 0 Hz, got {rate!r}")
        prefix = "/unicycle" if self.ORIGIN == 0 else "/manipulator"
        return RvizPublisher(self, prefix, self.FRAME, self.curve_a if self.ORIGIN == 0 else self.curve_b, rate)

    @abstractmethod
    def marker_values(self, obs: Any) -> tuple[list[float], float, float | None]:
        """(robot position [m], eta1 [m], heading [rad] or None) for the markers."""

    def _on_peer(self, buf: bytes) -> None:
        if self.peer_delay > 0.0:  # test only: network delay, on the receiving side
            self._delayed.append((time.monotonic() + self.peer_delay, buf))
            self._release_delayed()
            return
        self._take_peer(buf)

    def _release_delayed(self) -> None:
        now = time.monotonic()
        while self._delayed and self._delayed[0][0] <= now:
            self._take_peer(self._delayed.popleft()[1])

    def _take_peer(self, buf: bytes) -> None:
        try:
            peer, cfg = cdr.path_state(buf)
            if abs(peer.path_length - self._peer_length) > 1e-6 * self._peer_length:
                raise MalformedMessageError(
                    f"path state: path_length {peer.path_length:.6g} m is not the peer's path "
                    f"({self._peer_length:.6f} m): a different scenario?"
                )
            if cfg != self._peer_cfg_ok:  # a config not seen before: valid for our curves? (cached)
                if self.kinds.get(cfg.name) != cfg.kind:
                    raise MalformedMessageError(f"path state config: no constraint {cfg.name!r} of kind {cfg.kind!r}")
                if cfg.version >= 2**32 - 1:
                    raise MalformedMessageError(f"path state config: version {cfg.version} at its limit")
                try:
                    sync_params.validate(cfg, self.la, self.lb)
                except SpfpError as err:
                    raise MalformedMessageError(f"path state config: {err}") from None
                self._peer_cfg_ok = cfg
        except MalformedMessageError as err:
            self.dropped += 1
            self.get_logger().warning(
                f"dropped peer path state ({self.dropped} so far): {err}", throttle_duration_sec=1.0
            )
            return
        ns = peer.stamp_ns
        if self.follow_peer:
            self._estimate_peer_accel(ns, peer.eta2)
        self._peer_stalled = False  # the peer answers again: lockstep waits for its path states again
        self._peer[ns] = (peer, cfg)
        self._peer_last = (peer, cfg)
        self.peer_latest = newest(cfg, self.peer_latest)
        if len(self._peer) > 64:
            for k in sorted(self._peer)[:-32]:
                del self._peer[k]
        self._try_command()

    def _estimate_peer_accel(self, ns: int, eta2: float) -> None:
        """follow_peer: d(eta2)/dt of the peer, from its newest path state and one at least ACCEL_BASE_NS
        older (its speed is exact in the message, so a short difference is clean: at 1 kHz it lags by 1 ms;
        over 10 ms, the arm's |G2| after the unicycle's start-up doubled), bounded by the scenario's
        tangential bound."""
        ref = self._accel_ref
        if ref is not None and ns <= ref[0]:
            if ref[0] - ns > RESTART_JUMP_NS:  # the peer's time went back (a restarted plant, a bag looped)
                self._accel_ref, self.peer_accel = (ns, eta2), 0.0
            return  # else an old or repeated state
        if ref is None or ns - ref[0] >= ACCEL_BASE_NS:
            if ref is not None:
                a = (eta2 - ref[1]) / ((ns - ref[0]) * 1e-9)
                bound = self.sc.sync_gains.max_accel
                self.peer_accel = max(-bound, min(bound, a)) if math.isfinite(a) else 0.0
            self._accel_ref = (ns, eta2)

    def _try_command(self, force: bool = False) -> None:
        """Command the pending step. Lockstep waits for the peer's path state of the same step, unless the
        peer is already lost or `force` (poll(): waited peer_wait of wall time); realtime takes the nearest."""
        if self._pending is None or self.plant_lost:  # a lost plant is not commanded (the step is kept)
            return
        ns, obs, own_msg, own_cfg = self._pending
        got = self._peer.get(ns)
        if got is None and (self.mode == "realtime" or force or self.peer_lost or self._peer_stalled):
            got = self._nearest_peer(ns)
        waiting = self.mode == "lockstep" or ns - self._first_stamp_ns <= self.peer_timeout_ns
        if got is None and not force and not self.peer_lost and waiting:
            return  # wait for the peer: this step's path state (lockstep) or its first one (realtime)
        self._pending = None
        peer, peer_cfg = got if got is not None else (None, own_cfg)
        age_ns = ns - peer.stamp_ns if peer is not None else ns - self._first_stamp_ns
        self._set_peer_lost(peer is None or age_ns > self.peer_timeout_ns, ns)  # no peer: nothing to sync with
        self.peer_age = age_ns * 1e-9
        if peer is not None:
            chosen = select_active(self.active, own_cfg, peer_cfg, ns)
            if chosen != self.active:
                self._switch_to(chosen)
        own = self.own_eta(obs)
        t = ns * 1e-9
        so = None
        if peer is not None:
            peer_eta = (peer.eta1, peer.eta2)
            if age_ns and self.follow_peer:  # the peer state nearest ours in time, carried to our stamp
                lag, acc = age_ns * 1e-9, self.peer_accel  # at its speed and acceleration
                peer_eta = ((peer.eta1 + (peer.eta2 + 0.5 * acc * lag) * lag) % peer.path_length, peer.eta2 + acc * lag)
            elif age_ns:  # at its speed
                peer_eta = ((peer.eta1 + peer.eta2 * age_ns * 1e-9) % peer.path_length, peer.eta2)
            if not math.isfinite(peer_eta[0]):  # an absurd (finite) speed times the lag
                self.dropped += 1
                self.get_logger().warning(f"peer path state unusable at t = {t:.3f} s", throttle_duration_sec=1.0)
                return
            eta_a, eta_b = (own, peer_eta) if self.ORIGIN == 0 else (peer_eta, own)
            try:
                so = tangential_commands(
                    self.constraint, eta_a, eta_b, t, self.profile, self.sc.sync_gains,
                    self.unicycle_starting(obs, peer), self.peer_accel,
                )  # fmt: skip
            except ControlError as err:
                self.get_logger().error(f"no command at t = {t:.3f} s: {err}", throttle_duration_sec=1.0)
                return
            if so.scale < 1.0:
                self.bounded_steps += 1
        # degraded (peer lost): the transversal loop stays as it is, the motion along the path slows down
        v_par = self.degraded_gain * (self.degraded_speed - own[1]) if self.peer_lost else self.pick(so)
        try:
            cmd = self.make_command(obs, v_par, ns)
        except ValueError as err:  # a non-finite command is never published
            self.get_logger().error(f"no command at t = {t:.3f} s: {err}", throttle_duration_sec=1.0)
            return
        self.publish_command(cmd)
        self._answered = (ns, own_msg, cmd)
        if self.status_pub is not None:
            values = (so.g, so.e1, so.e2, so.e_v, so.v_ref, so.grad_norm) if so is not None else (0.0,) * 6
            self._publish_status(ns, values)

    def _publish_status(self, ns: int, values: tuple[float, ...]) -> None:
        team = (
            SyncStatus.TEAM_PLANT_LOST if self.plant_lost
            else SyncStatus.TEAM_PEER_LOST if self.peer_lost else SyncStatus.TEAM_SYNCHRONIZED
        )  # fmt: skip
        try:
            msg = cdr_write.sync_status(
                ns, self.FRAME, self.active.name, self.active.kind, values, team, min(self.peer_age, 1e9)
            )
        except ValueError as err:
            self.get_logger().error(f"no status at t = {ns * 1e-9:.3f} s: {err}", throttle_duration_sec=1.0)
            return
        self.status_pub.publish(msg)

    def _set_peer_lost(self, lost: bool, ns: int) -> None:
        if lost == self.peer_lost:
            return
        self.peer_lost = lost
        t = ns * 1e-9
        if lost:
            self.peer_losses += 1
            self.get_logger().warning(
                f"peer lost at t = {t:.3f} s (its newest path state is older than {self.peer_timeout_ns * 1e-9:g} s):"
                f" degraded, slowing to {self.degraded_speed:g} m/s along the path"
            )
        else:
            self.get_logger().info(f"peer back at t = {t:.3f} s: re-synchronizing")

    # --- watchdogs (wall time), called by the run loop between callbacks ---------------------------
    def poll(self) -> None:
        if self._delayed:
            self._release_delayed()
        now = time.monotonic()
        if not self.plant_lost and self._last_state_wall and now - self._last_state_wall > self.plant_timeout:
            self.plant_lost = True
            self.get_logger().error(
                f"no plant state for {self.plant_timeout:g} s (wall) after t = {self._last_stamp_ns * 1e-9:.3f} s:"
                " not commanding until it is back"
            )
            if self.status_pub is not None:
                self._publish_status(self._last_stamp_ns, (0.0,) * 6)
            # the timeline is kept: a plant only stalled (a loaded host; Fast DDS's shared-memory transport
            # blocks a writer up to 1 s on a reader process that stopped holding its port's lock) goes on from
            # the step it was at, the robots' controllers unchanged; a restarted one is told by its stamps
        if (
            self._pending is not None and self.mode == "lockstep" and self._peer_last is not None
            and not self.plant_lost and now - self._pending_since > self.peer_wait
        ):  # fmt: skip
            self.forced_steps += 1
            self._peer_stalled = True  # the next steps do not wait again (the peer_timeout then degrades)
            self._try_command(force=True)
        self.diag.maybe_publish(self._last_stamp_ns, self._report)

    def _forget_timeline(self, why: str) -> None:
        self.get_logger().warning(why)
        self._last_stamp_ns = -1
        self._first_stamp_ns = None
        self._pending = self._answered = None
        self._peer.clear()
        self._peer_last = None
        self._delayed.clear()
        self.peer_lost, self.peer_age, self._peer_stalled = False, 0.0, False
        self.reset_robot()

    def reset_robot(self) -> None:
        """Called when the plant was restarted (back elsewhere in time after a loss, or its time leapt back): it
        comes back from its initial state."""

    def _report(self) -> list[tuple[str, int, str, dict]]:
        if self.plant_lost:
            level, msg = ERROR, "plant lost: not commanding"
        elif self.peer_lost:
            level, msg = WARN, "peer lost: degraded (on its path, slowing down)"
        elif self._last_state_wall == 0.0:
            level, msg = OK, "waiting for the plant"
        else:
            level, msg = OK, "synchronized"
        values = {
            "t [s]": f"{max(self._last_stamp_ns, 0) * 1e-9:.3f}", "mode": self.mode, "constraint": self.active.name,
            "peer_age [s]": f"{self.peer_age:.4f}", "peer_timeout [s]": self.peer_timeout_ns * 1e-9,
            "peer_losses": self.peer_losses, "deadline_misses": self.deadline_misses,
            "forced_steps": self.forced_steps, "bounded_steps": self.bounded_steps,
            "dropped_messages": self.dropped,
        }  # fmt: skip
        return [("synchronization", level, msg, values)]

    def _nearest_peer(self, ns: int) -> tuple[cdr.PeerState, SyncConfig] | None:
        """Realtime: the newest peer state not after `ns`, or the earliest one if all are after it (a peer
        played from a bag may run ahead by a few milliseconds)."""
        if not self._peer:
            return None
        before = [k for k in self._peer if k <= ns]
        return self._peer[max(before) if before else min(self._peer)]

    @abstractmethod
    def path_values(self, obs: Any) -> tuple[float, float, list[float], float, int]:
        """(eta1 [m], eta2 [m/s], xi, distance to the path [m], mode) of an observation."""

    # --- the synchronization config -----------------------------------------------------------------
    def _use(self, cfg: SyncConfig) -> None:
        self.constraint = build_constraint(cfg, self.la, self.lb)
        self.profile = build_profile(cfg)

    def _switch_to(self, cfg: SyncConfig) -> None:
        self._use(cfg)
        self.active = cfg
        if cfg.key() > self.latest.key():
            self.latest = cfg
        if cfg.origin != self.ORIGIN:
            self._mirroring = True
            try:
                self.set_parameters(sync_params.mirror_parameters(cfg))
            except (ParameterException, ValueError, TypeError) as err:  # _take_peer checks; never crash here
                self.get_logger().error(f"could not mirror the peer's config {cfg.name!r}: {err}")
            finally:
                self._mirroring = False
        self.get_logger().info(
            f"constraint {cfg.name!r} ({cfg.kind}) active from t = {self._last_stamp_ns * 1e-9:.3f} s "
            f"(version {cfg.version})"
        )

    def _check_parameters(self, params: list) -> SetParametersResult:
        if self._mirroring:
            return SetParametersResult(successful=True)
        for p in params:  # the timing of a switch: a finite time [s, simulated], not negative
            if p.name in ("switch_time", "switch_delay"):
                v = p.value
                if isinstance(v, bool) or not isinstance(v, float | int) or not math.isfinite(v) or v < 0:
                    return SetParametersResult(successful=False, reason=f"{p.name}: must be a number >= 0 s, got {v!r}")
        values = sync_params.current_values(self, self.shared)
        touched = False
        for p in params:
            if p.name in values:
                values[p.name] = p.value
                touched = True
        if not touched:
            return SetParametersResult(successful=True)
        # validate the active constraint as it would become, and every constraint whose coefficients change
        names = {values["constraint"]} | {p.name.split(".")[1] for p in params if p.name.startswith("constraints.")}
        try:
            for name in sorted(names, key=str):
                cfg = sync_params.config_from({**values, "constraint": name}, self.kinds)
                sync_params.validate(cfg, self.la, self.lb)
        except SpfpError as err:
            return SetParametersResult(successful=False, reason=str(err))
        return SetParametersResult(successful=True)

    def _apply_parameters(self, params: list) -> None:
        if self._mirroring or not any(p.name in self.shared for p in params):
            return
        cfg = sync_params.config_from(sync_params.current_values(self, self.shared), self.kinds)
        switch_time = self.get_parameter("switch_time").value
        now = self._last_stamp_ns
        if switch_time * 1e9 > now:
            effective = int(round(switch_time * 1e9))
        else:
            effective = now + int(round(self.get_parameter("switch_delay").value * 1e9))
        base = newest(self.latest, self.peer_latest)
        self.latest = cfg._replace(version=base.version + 1, effective_ns=effective, origin=self.ORIGIN)
