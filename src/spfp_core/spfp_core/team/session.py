"""One team member's protocol (docs/architecture.md), for any number of teammates.

Every control step: the plant's state for step k arrives (`on_plant_state`) -> the member computes its
path state and sends it with its latest synchronization config -> with every teammate's path state of the
same step (lockstep) or the latest one each has sent (realtime), it evaluates the tangential law on the
config all of them agree on (sync.config.select_active) -> it sends its command stamped with step k. A
repeated state for a step already handled (the plant republishes until it gets commands) is answered with
the same messages, so a message lost at start-up does not stall the loop and nothing is computed twice.

Time: `stamp_ns` is the simulated time a message carries; `now` [s] is a monotonic time passed in by the
caller (the wall clock of a node, the simulated wall clock of TeamSimulator). The watchdogs compare `now`
only: peer_wait, plant_timeout. The session never reads a clock.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

from ..errors import ConfigError, ControlError, SpfpError
from ..robots.unicycle.control import MODE_STARTUP
from ..sync.config import SyncConfig, newest, select_active
from .law import Law
from .messages import (
    ERROR,
    INFO,
    OK,
    TEAM_PEER_LOST,
    TEAM_PLANT_LOST,
    TEAM_SYNCHRONIZED,
    WARN,
    Outbox,
    PathOut,
    PeerState,
    StatusOut,
)
from .robots import Robot

RESTART_JUMP_NS = 1_000_000_000  # plant states this far back in time: the plant was restarted
ACCEL_BASE_NS = 2_000_000  # follow_peer: the teammate's acceleration is differenced over at least 2 ms
PEER_HISTORY = 64  # teammate path states kept (the newest 32 after a prune)
LOCKSTEP_WAIT = 5.0  # [s] default peer_wait: longer than the plant's republish period and a loaded host's stall
THROTTLE = 1.0  # [s of `now`] a repeated warning of one kind is logged at most this often


# how a command is made of the laws evaluated at control instants (docs/sampled-data.md)
DISCRETIZATIONS = ("hold", "midpoint", "extrapolate")
DEFAULT_DISCRETIZATION = "extrapolate"  # holds every figure the paper's hold does, at h^2


@dataclass(frozen=True)
class SessionSettings:
    """The fault behaviour of a member (docs/faults.md). mode: lockstep | realtime; period_ns, period:
    the control period [ns], [s]; peer_timeout_ns: a teammate path state older than this (simulated)
    degrades; peer_wait [s]: lockstep, the wait for a teammate's path state of a step before commanding
    without it; plant_timeout [s]: no plant state for this long, plant lost; degraded_speed [m/s] and
    degraded_gain [1/s]: the motion along the path while degraded; follow_peer: the teammate's motion is
    given (a bag), its acceleration estimated; discretization: how a command is made of the laws
    (docs/sampled-data.md): hold (the paper's: at the sampled state), midpoint (at the team's state predicted
    `ahead` past the sampled one) or extrapolate (the commands of the last two samples extrapolated to
    `ahead`); latency [s]: from a state's stamp to the moment its command is applied (the prediction covers
    it); ahead [s]: latency, plus half a period unless the discretization is hold."""

    mode: str
    period_ns: int
    period: float
    peer_timeout_ns: int
    peer_wait: float
    plant_timeout: float
    degraded_speed: float
    degraded_gain: float
    follow_peer: bool = False
    discretization: str = DEFAULT_DISCRETIZATION
    latency: float = 0.0
    ahead: float = 0.0

    def with_latency(self, latency: Any) -> SessionSettings:
        """These settings with the command latency `latency` [s] (ConfigError naming command_latency)."""
        check_latency(latency, self.period)
        half = 0.0 if self.discretization == "hold" else 0.5 * self.period
        return replace(self, latency=float(latency), ahead=half + float(latency))


MAX_LATENCY_PERIODS = 10  # a command latency beyond this many control periods is refused


def check_latency(latency: Any, period: float) -> None:
    """ConfigError naming command_latency unless it is a finite number in [0, MAX_LATENCY_PERIODS periods]."""
    if isinstance(latency, bool) or not isinstance(latency, float | int) or not math.isfinite(latency):
        raise ConfigError("command_latency", f"must be a finite number of seconds, got {latency!r}")
    if not 0.0 <= latency <= MAX_LATENCY_PERIODS * period:
        raise ConfigError(
            "command_latency",
            f"must be in [0, {MAX_LATENCY_PERIODS * period:g}] s ({MAX_LATENCY_PERIODS} control periods), "
            f"got {latency:g}",
        )


def session_settings(
    control_rate: float,
    mode: str,
    degraded_speed: float,
    peer_timeout: float = 0.0,
    peer_wait: float = LOCKSTEP_WAIT,
    plant_timeout: float = 0.5,
    degraded_gain: float = 1.0,
    follow_peer: bool = False,
    discretization: str = DEFAULT_DISCRETIZATION,
    command_latency: Any = 0.0,
) -> SessionSettings:
    """Settings with the defaults of the nodes' parameters (peer_timeout 0: 5 control periods in lockstep,
    0.05 s in realtime); ConfigError naming the parameter that is out of range."""
    if mode not in ("lockstep", "realtime"):
        raise ConfigError("mode", f"must be lockstep or realtime, got {mode!r}")
    for name, v in (("peer_timeout", peer_timeout), ("peer_wait", peer_wait), ("plant_timeout", plant_timeout),
                    ("degraded_speed", degraded_speed), ("degraded_gain", degraded_gain)):  # fmt: skip
        if isinstance(v, bool) or not isinstance(v, float | int) or not math.isfinite(v) or v < 0.0:
            raise ConfigError(name, f"must be a finite number >= 0, got {v!r}")
    period = 1.0 / control_rate
    timeout = peer_timeout or (5 * period if mode == "lockstep" else 0.05)
    if mode == "realtime" and timeout < 2 * period:
        raise ConfigError("peer_timeout", f"must be at least 2 control periods ({2 * period:g} s) in realtime")
    if discretization not in DISCRETIZATIONS:
        raise ConfigError("discretization", f"must be one of {', '.join(DISCRETIZATIONS)}, got {discretization!r}")
    return SessionSettings(
        mode, int(round(period * 1e9)), period, int(round(timeout * 1e9)), float(peer_wait), float(plant_timeout),
        float(degraded_speed), float(degraded_gain), follow_peer, discretization,
    ).with_latency(command_latency)  # fmt: skip


def _moved(eta: tuple[float, float], length: float, accel: float, h: float) -> tuple[float, float]:
    """(eta1, eta2) after h [s] of the double integrator (15) at the tangential acceleration `accel`."""
    return (eta[0] + (eta[1] + 0.5 * accel * h) * h) % length, eta[1] + accel * h


class Teammate:
    """What a member knows of one teammate: its path states by stamp, its newest config, whether lockstep
    waits for it, and (follow_peer) its acceleration along its path."""

    def __init__(self, index: int, path_length: float) -> None:
        self.index, self.path_length = index, path_length
        self.states: dict[int, tuple[PeerState, SyncConfig]] = {}
        self.latest: SyncConfig | None = None  # its newest config (by version, then origin)
        self.config_ok: SyncConfig | None = None  # the last config found valid (a cache)
        self.stalled = False  # lockstep: a step was forced without it; not waited for until it sends again
        self.accel = 0.0
        self.accel_ref: tuple[int, float] | None = None
        self.seen = False  # a path state since the timeline started

    def forget(self) -> None:
        self.states.clear()
        self.seen = self.stalled = False

    def nearest(self, ns: int) -> tuple[PeerState, SyncConfig] | None:
        """The newest state not after `ns`, or the earliest if all are after it (a teammate played from a bag
        may run ahead by a few milliseconds)."""
        if not self.states:
            return None
        before = [k for k in self.states if k <= ns]
        return self.states[max(before) if before else min(self.states)]


class MemberSession:
    """The protocol of member `robot.index` with `teammates` (index -> its path's length [m]).

    robot: its team.robots.Robot; law: the tangential law and the validation of configs (team.law.Law);
    initial: the config all members start from (version 0)."""

    def __init__(
        self, robot: Robot, law: Law, settings: SessionSettings, initial: SyncConfig, teammates: dict[int, float]
    ) -> None:
        if not teammates or robot.index in teammates:
            raise ConfigError(
                "team", f"member {robot.index} needs teammates other than itself, got {sorted(teammates)}"
            )
        law.check_team(robot.index, teammates)
        law.check(initial)
        self.robot, self.law, self.s = robot, law, settings
        self.index = robot.index
        self.mates = {i: Teammate(i, length) for i, length in sorted(teammates.items())}
        self._mate_list = list(self.mates.values())
        # lockstep: (stamp, k): the teammates before the k-th have their path states of that stamp
        self._waited: tuple[int, int] = (-1, 0)
        self.active = self.latest = initial
        self.built = law.build(initial)
        self.last_stamp_ns = 0
        self._first_stamp_ns: int | None = None
        self._own_eta1: float | None = None  # the robot's eta1 [m] at its newest path state
        self._pending: tuple[int, Any, PathOut] | None = None  # (stamp, observation, our path state)
        self._answered: tuple[int, PathOut, Any] | None = None  # (stamp, path state, command)
        self._pending_since = 0.0
        self._last_state_at: float | None = None  # `now` of the newest plant state
        self._throttled: dict[str, float] = {}
        self._out = Outbox()
        self.peer_lost = self.plant_lost = False
        self.sub_team: tuple[int, ...] | None = None  # teammates lost: the members it synchronizes with
        self.peer_age = 0.0
        self.peer_losses = self.deadline_misses = self.forced_steps = self.bounded_steps = self.dropped = 0
        # each teammate's tangential command [m/s^2] in the law's last output: a teammate's path state older
        # than ours (realtime) is carried to our stamp on (15) with it, its speed too
        self._mate_accel: dict[int, float] = {}
        # extrapolate: (stamp, active config, degraded, starting) of the last command
        self._extrapolated: tuple[int, SyncConfig, bool, bool, tuple[int, ...] | None] | None = None

    # --- inputs -------------------------------------------------------------------------------------
    def on_plant_state(self, ns: int, state: Any, now: float) -> Outbox:
        """The own plant's state stamped `ns`."""
        out = self._out = Outbox()
        resumed = self.last_stamp_ns <= ns <= self.last_stamp_ns + 2 * self.s.period_ns
        if ns < self.last_stamp_ns - RESTART_JUMP_NS or (self.plant_lost and not resumed):
            # a plant lost and back elsewhere in time (a restart: from 0, or from /clock behind a bag player), or
            # one whose time leapt back; a plant lost and back at its last step or the next two had stalled
            self._forget_timeline(
                f"plant time went from {self.last_stamp_ns * 1e-9:.3f} s to {ns * 1e-9:.3f} s: a restarted plant"
            )
        if ns >= self.last_stamp_ns:
            self._last_state_at = now
            if self.plant_lost:  # back where it was: its timeline and our state go on
                self.plant_lost = False
                self._pending_since = now  # the teammates get peer_wait again for a held step
                self._log(INFO, f"plant states again from t = {ns * 1e-9:.3f} s")
        if self._answered is not None and self._answered[0] == ns:
            out.path, out.command, out.command_stamp = self._answered[1], self._answered[2], ns
            return out
        if self._pending is not None and self._pending[0] == ns:
            out.path = self._pending[2]
            self._try_command(now)  # held while the plant was lost: it may be answered now
            return out
        if ns < self.last_stamp_ns:
            return out  # an old state (replayed or reordered): ignored
        self.last_stamp_ns = ns
        if self._first_stamp_ns is None:
            self._first_stamp_ns = ns
        try:
            obs = self.robot.observe(state)
        except SpfpError as err:  # e.g. a state outside the projection's tube: no command (the plant brakes)
            self.dropped += 1
            self._log(ERROR, f"no control at t = {ns * 1e-9:.3f} s: {err}", now, "observe")
            return out
        v = self.robot.path_values(obs)
        finite = math.isfinite(v.eta1) and math.isfinite(v.eta2) and math.isfinite(v.distance)
        for x in v.xi:
            finite = finite and math.isfinite(x)
        if not finite:
            self._log(ERROR, f"no path state at t = {ns * 1e-9:.3f} s: not finite", now, "path")
            return out  # nothing goes out (the plant's command timeout takes over)
        path = PathOut(PeerState(ns, v.eta1, v.eta2, self.robot.length, v.xi, v.distance, v.mode), self.latest)
        out.path, out.observation = path, obs
        self._own_eta1 = v.eta1
        self._pending = (ns, obs, path)
        self._pending_since = now
        self._answered = None
        self._try_command(now)
        return out

    def on_teammate(self, member: int, peer: PeerState, cfg: SyncConfig, now: float) -> Outbox:
        """A teammate's path state with its config; dropped and counted if it cannot be used."""
        out = self._out = Outbox()
        mate = self.mates.get(member)
        if mate is None:
            return self.reject(f"path state from member {member}, not a teammate", now)
        why = self._invalid(mate, peer, cfg)
        if why is not None:
            return self.reject(why, now)
        ns = peer.stamp_ns
        if self.s.follow_peer:
            self._estimate_accel(mate, ns, peer.eta2)
        mate.stalled = False  # it sends again: lockstep waits for its path states again
        mate.seen = True
        mate.states[ns] = (peer, cfg)
        if cfg is not mate.latest:
            mate.latest = newest(cfg, mate.latest)
        if len(mate.states) > PEER_HISTORY:
            for k in sorted(mate.states)[: -PEER_HISTORY // 2]:
                del mate.states[k]
        self._try_command(now)
        return out

    def reject(self, why: str, now: float) -> Outbox:
        """A malformed input (the adapter's decoder refused it, or the session did): dropped and counted."""
        self._out = Outbox()
        self.dropped += 1
        self._log(WARN, f"dropped {why} ({self.dropped} so far)", now, "dropped " + why.split(":", 1)[0])
        return self._out

    def on_deadline_missed(self, total: int, now: float) -> Outbox:
        """Realtime: no teammate path state within peer_timeout (a QoS deadline, measured by the transport):
        degraded now, without waiting for the next step's age check. Only while the own plant's states still
        come (fresher than half the timeout, at least 2 periods): a plant that stopped is a lost plant."""
        out = self._out = Outbox()
        self.deadline_misses = total
        timeout = self.s.peer_timeout_ns * 1e-9
        fresh = min(timeout, max(0.5 * timeout, 2 * self.s.period_ns * 1e-9))
        last = self._last_state_at
        if not self.peer_lost and last is not None and now - last < fresh and self._first_stamp_ns is not None:
            self._log(WARN, "QoS deadline: no peer path state within peer_timeout", now, "deadline")
            self._set_peer_lost(True, self.last_stamp_ns)
        return out

    def poll(self, now: float) -> Outbox:
        """The watchdogs: the plant lost after plant_timeout; lockstep, a step forced after peer_wait."""
        out = self._out = Outbox()
        last = self._last_state_at
        if not self.plant_lost and last is not None and now - last > self.s.plant_timeout:
            self.plant_lost = True
            self._log(
                ERROR,
                f"no plant state for {self.s.plant_timeout:g} s (wall) after t = {self.last_stamp_ns * 1e-9:.3f} s:"
                " not commanding until it is back",
            )
            out.status = self._status(self.last_stamp_ns, (0.0,) * 6)
            # the timeline is kept: a plant that only stalled goes on from the step it was at; a restarted one
            # is told by its stamps
        if (
            self._pending is not None and self.s.mode == "lockstep" and any(m.seen for m in self.mates.values())
            and not self.plant_lost and now - self._pending_since > self.s.peer_wait
        ):  # fmt: skip
            self.forced_steps += 1
            ns = self._pending[0]
            for m in self.mates.values():  # the next steps do not wait for them again (peer_timeout degrades)
                if ns not in m.states:
                    m.stalled = True
            self._try_command(now, force=True)
        return out

    def next_wake(self) -> float | None:
        """The `now` at which poll() has something to check (None: nothing until the next input)."""
        times = []
        if not self.plant_lost and self._last_state_at is not None:
            times.append(self._last_state_at + self.s.plant_timeout)
        if self._pending is not None and self.s.mode == "lockstep" and not self.plant_lost:
            times.append(self._pending_since + self.s.peer_wait)
        return min(times) if times else None

    # --- parameters ---------------------------------------------------------------------------------
    def check(self, cfg: SyncConfig) -> None:
        """ConfigError (naming the field) unless every member can build `cfg`'s constraint and profile, and
        the law accepts it from where the team is now (Law.check_at)."""
        self.law.check_at(cfg, self.team_point())

    def team_point(self) -> tuple[float, ...] | None:
        """Every member's newest eta1 [m] (member order: the own and each teammate's newest path state);
        None before each has been seen."""
        if self._own_eta1 is None:
            return None
        point = {self.index: self._own_eta1}
        for j, mate in self.mates.items():
            if not mate.states:
                return None
            point[j] = mate.states[max(mate.states)][0].eta1
        return tuple(point[i] for i in sorted(point))

    def request(self, cfg: SyncConfig, switch_time: float = 0.0, switch_delay: float = 0.0) -> SyncConfig:
        """A change of the shared config asked of this member (version-less `cfg`, checked first): it takes
        effect at `switch_time` [s, simulated] if that is still ahead, else `switch_delay` [s] after the
        current step, on every member at the same step. Returns the versioned config now sent."""
        self.law.check(cfg)
        for name, v in (("switch_time", switch_time), ("switch_delay", switch_delay)):
            if isinstance(v, bool) or not isinstance(v, float | int) or not math.isfinite(v) or v < 0:
                raise ConfigError(name, f"must be a number >= 0 s, got {v!r}")
        now = self.last_stamp_ns
        effective = int(round(switch_time * 1e9)) if switch_time * 1e9 > now else now + int(round(switch_delay * 1e9))
        base = self.latest
        for m in self.mates.values():
            base = newest(base, m.latest)
        self.latest = cfg._replace(version=base.version + 1, effective_ns=effective, origin=self.index)
        return self.latest

    def set_latency(self, latency: Any) -> None:
        """The command latency [s] the prediction covers from the next step on (ConfigError naming
        command_latency if out of range: the settings stay as they were)."""
        self.s = self.s.with_latency(latency)

    # --- reports ------------------------------------------------------------------------------------
    def report(self) -> tuple[int, str, dict[str, Any]]:
        """(level, message, values) for /diagnostics."""
        if self.plant_lost:
            level, msg = ERROR, "plant lost: not commanding"
        elif self.peer_lost:
            sub = self.sub_team
            if sub is not None and len(sub) >= 2:
                level, msg = WARN, f"teammate lost: synchronized with members {', '.join(map(str, sub))}"
            else:
                level, msg = WARN, "peer lost: degraded (on its path, slowing down)"
        elif self._last_state_at is None:
            level, msg = OK, "waiting for the plant"
        else:
            level, msg = OK, "synchronized"
        values = {
            "t [s]": f"{max(self.last_stamp_ns, 0) * 1e-9:.3f}", "mode": self.s.mode, "constraint": self.active.name,
            "peer_age [s]": f"{self.peer_age:.4f}", "peer_timeout [s]": self.s.peer_timeout_ns * 1e-9,
            "peer_losses": self.peer_losses, "deadline_misses": self.deadline_misses,
            "forced_steps": self.forced_steps, "bounded_steps": self.bounded_steps,
            "dropped_messages": self.dropped,
        }  # fmt: skip
        return level, msg, values

    # --- the control step ---------------------------------------------------------------------------
    def _try_command(self, now: float, force: bool = False) -> None:
        """Command the pending step. Lockstep waits for every teammate's path state of the same step, unless
        the team is already degraded, the teammate stalled or `force` (poll: waited peer_wait); realtime takes
        the nearest of each."""
        if self._pending is None or self.plant_lost:  # a lost plant is not commanded (the step is kept)
            return
        ns, obs, own = self._pending
        first = self._first_stamp_ns if self._first_stamp_ns is not None else ns
        waiting = self.s.mode == "lockstep" or ns - first <= self.s.peer_timeout_ns
        # a law for teams of any size goes on with the teammates it has (`partial`); the pair's degrades
        partial = self.law.partial
        loose = self.peer_lost and not partial  # degraded: it waits for nobody
        if self.s.mode == "lockstep" and not force and not loose:  # waits for a teammate still to come?
            k = self._waited[1] if self._waited[0] == ns else 0  # (the ones before k were all here)
            while k < len(self._mate_list):
                m = self._mate_list[k]
                if ns not in m.states and not m.stalled:
                    self._waited = (ns, k)
                    return  # (as the loop below would)
                k += 1
            self._waited = (ns, k)
        got: dict[int, tuple[PeerState, SyncConfig]] = {}
        missing = False
        for m in self.mates.values():
            g = m.states.get(ns)
            if g is None and (self.s.mode == "realtime" or force or loose or m.stalled):
                g = m.nearest(ns)
            if g is None:
                if not force and not loose and waiting and not (partial and m.stalled):
                    return  # wait: this step's path state (lockstep) or its first one (realtime)
                missing = True
            else:
                got[m.index] = g
        self._pending = None
        age_ns = 0  # the oldest teammate state's age (negative: ahead)
        for i, (p, _) in enumerate(got.values()):
            age_ns = ns - p.stamp_ns if i == 0 else max(age_ns, ns - p.stamp_ns)
        if missing:
            age_ns = ns - first
        self._set_peer_lost(missing or age_ns > self.s.peer_timeout_ns, ns)  # nobody to sync with
        self.peer_age = age_ns * 1e-9
        team: tuple[int, ...] | None = None  # the members the law runs on this step (None: all of them)
        if partial and self.peer_lost:  # the teammates left, as far as the edges among them reach
            alive = [self.index] + [i for i, (p, _) in got.items() if ns - p.stamp_ns <= self.s.peer_timeout_ns]
            team = self.law.team_of(self.index, alive)
        self.sub_team = team
        synced = not missing if team is None else len(team) >= 2
        if synced:
            chosen = active = self.active
            for i, (_, cfg) in got.items():
                if (team is None or i in team) and (cfg is not active or own.config is not active):
                    chosen = select_active(chosen, own.config, cfg, ns)
            if chosen is not active and chosen != active:
                self._switch_to(chosen)
        own_eta = self.robot.own_eta(obs)
        t = self._time(ns)
        so: Any = None
        starting = False
        given: tuple[int, ...] = ()
        etas: dict[int, tuple[float, float]] = {}
        accel = 0.0
        if synced:
            for i, (p, _) in got.items():
                if team is not None and i not in team:
                    continue
                eta = self._carried(self.mates[i], p, ns)
                if eta is None:
                    self.dropped += 1
                    self._log(WARN, f"peer path state unusable at t = {t:.3f} s", now, "unusable")
                    return
                etas[i] = eta
            given = self._given(own.state, {i: g for i, g in got.items() if i in etas})
            starting = self.law.starting(given)
            accel = max((m.accel for m in self.mates.values()), key=abs) if self.s.follow_peer else 0.0
            try:
                so = self.law.evaluate(self.built, self.index, own_eta, etas, t, given, accel)
            except ControlError as err:
                self._log(ERROR, f"no command at t = {t:.3f} s: {err}", now, "law")
                return
            if so.scale < 1.0:
                self.bounded_steps += 1
            self._mate_accel = {} if starting else {i: self.law.component(so, i) for i in etas}
        # degraded (peer lost): the transversal loop stays as it is, the motion along the path slows down
        s = self.s
        v_ahead: float | None = None
        degraded = so is None or (self.peer_lost and team is None)  # (so is None only with a teammate lost)
        if degraded:
            v_par = s.degraded_gain * (s.degraded_speed - own_eta[1])
        else:
            v_par = self.law.component(so, self.index)
            if s.ahead > 0.0 and not starting and s.discretization != "extrapolate":
                try:
                    so_ahead = self._law_ahead(own_eta, v_par, etas, t, accel)
                except ControlError as err:
                    self._log(ERROR, f"no command at t = {t:.3f} s: {err}", now, "law")
                    return
                v_ahead = self.law.component(so_ahead, self.index)
        try:
            if s.discretization == "extrapolate":
                factor = self._extrapolation(ns, degraded, starting, team)
                cmd = self.robot.command_extrapolated(obs, v_par, ns, factor)
            elif v_ahead is None:
                cmd = self.robot.command(obs, v_par, ns)
            else:
                cmd = self.robot.command_ahead(obs, v_par, v_ahead, s.ahead, ns)
        except ValueError as err:  # a non-finite command is never sent
            self._log(ERROR, f"no command at t = {t:.3f} s: {err}", now, "command")
            return
        out = self._out
        out.command, out.command_stamp = cmd, ns
        self._answered = (ns, own, cmd)
        values = self.law.status(so) if so is not None else (0.0,) * 6
        out.status = self._status(ns, values)

    def _law_ahead(
        self, own_eta: tuple[float, float], v_par: float, etas: dict[int, tuple[float, float]], t: float,
        accel: float,
    ) -> Any:  # fmt: skip
        """The law at the team's state predicted `ahead` past the sampled one (docs/sampled-data.md): each
        member's (eta1, eta2) moved on (15) with its tangential command of the sampled state held (ours
        v_par, each teammate's _mate_accel), at time t + ahead."""
        h = self.s.ahead
        own = _moved(own_eta, self.robot.length, v_par, h)
        mates = {i: _moved(eta, self.mates[i].path_length, self._mate_accel[i], h) for i, eta in etas.items()}
        return self.law.predict(self.built, self.index, own, mates, t + h, (), accel)

    def _given(self, own: PeerState, got: dict[int, tuple[PeerState, SyncConfig]]) -> tuple[int, ...]:
        """The members whose tangential motion the law does not command this step: those in their start-up
        law (a unicycle approaching its path) and, with follow_peer, every teammate (its motion is played)."""
        given = [self.index] if own.mode == MODE_STARTUP else []
        for i, (p, _) in got.items():
            if self.s.follow_peer or p.mode == MODE_STARTUP:
                given.append(i)
        return tuple(sorted(given))

    def _extrapolation(self, ns: int, degraded: bool, starting: bool, team: tuple[int, ...] | None) -> float:
        """The factor the robot extrapolates its commands of this sample and the last by (docs/sampled-data.md):
        ahead over the time between them; 0 (the command of the sample, held) on the first step, after a gap
        of more than two periods, and where the law changed in between (a switch of the constraint, the
        degraded or the start-up law on one side only, another sub-team)."""
        last = self._extrapolated
        self._extrapolated = (ns, self.active, degraded, starting, team)
        if (
            last is None or last[1] is not self.active or last[2] != degraded or last[3] != starting
            or last[4] != team
        ):  # fmt: skip
            return 0.0
        gap = ns - last[0]
        return self.s.ahead / (gap * 1e-9) if 0 < gap <= 2 * self.s.period_ns else 0.0

    def _time(self, ns: int) -> float:
        """The law's time [s] of a stamp: k * period on the control grid (as the scenario's dt), else ns * 1e-9."""
        k, rest = divmod(ns, self.s.period_ns)
        return k * self.s.period if rest == 0 else ns * 1e-9

    def _carried(self, m: Teammate, p: PeerState, ns: int) -> tuple[float, float] | None:
        """A teammate's (eta1, eta2) carried from its stamp to ours on (15): at its speed and the acceleration
        the law last commanded it (follow_peer: the acceleration estimated from its path states); None if
        that is not finite (an absurd speed times the lag)."""
        age = ns - p.stamp_ns
        if not age:
            return p.eta1, p.eta2
        lag = age * 1e-9
        acc = m.accel if self.s.follow_peer else self._mate_accel.get(m.index, 0.0)
        eta = ((p.eta1 + (p.eta2 + 0.5 * acc * lag) * lag) % p.path_length, p.eta2 + acc * lag)
        return eta if math.isfinite(eta[0]) else None

    def _estimate_accel(self, m: Teammate, ns: int, eta2: float) -> None:
        """follow_peer: d(eta2)/dt of the teammate, from its newest path state and one at least ACCEL_BASE_NS
        older (its speed is exact in the message, so a short difference is clean), bounded by the law's
        tangential bound."""
        ref = m.accel_ref
        if ref is not None and ns <= ref[0]:
            if ref[0] - ns > RESTART_JUMP_NS:  # its time went back (a restarted plant, a bag looped)
                m.accel_ref, m.accel = (ns, eta2), 0.0
            return  # else an old or repeated state
        if ref is None or ns - ref[0] >= ACCEL_BASE_NS:
            if ref is not None:
                a = (eta2 - ref[1]) / ((ns - ref[0]) * 1e-9)
                bound = self.law.max_accel
                m.accel = max(-bound, min(bound, a)) if math.isfinite(a) else 0.0
            m.accel_ref = (ns, eta2)

    def _invalid(self, m: Teammate, peer: PeerState, cfg: SyncConfig) -> str | None:
        """Why a teammate's path state cannot be used (None: it can)."""
        if abs(peer.path_length - m.path_length) > 1e-6 * m.path_length:
            return (
                f"path state: path_length {peer.path_length:.6g} m is not member {m.index}'s path "
                f"({m.path_length:.6f} m): a different scenario?"
            )
        if cfg == m.config_ok:
            return None
        if cfg.version >= 2**32 - 1:
            return f"path state config: version {cfg.version} at its limit"
        try:
            self.law.check(cfg)
        except SpfpError as err:
            return f"path state config: {err}"
        m.config_ok = cfg
        return None

    def _status(self, ns: int, values: tuple[float, ...]) -> StatusOut:
        team = TEAM_PLANT_LOST if self.plant_lost else TEAM_PEER_LOST if self.peer_lost else TEAM_SYNCHRONIZED
        return StatusOut(ns, self.active.name, self.active.kind, values, team, min(self.peer_age, 1e9))

    def _set_peer_lost(self, lost: bool, ns: int) -> None:
        if lost == self.peer_lost:
            return
        self.peer_lost = lost
        t = ns * 1e-9
        if lost:
            self.peer_losses += 1
            self._log(
                WARN,
                f"peer lost at t = {t:.3f} s (its newest path state is older than {self.s.peer_timeout_ns * 1e-9:g}"
                f" s): degraded, slowing to {self.s.degraded_speed:g} m/s along the path",
            )
        else:
            self._log(INFO, f"peer back at t = {t:.3f} s: re-synchronizing")

    def _switch_to(self, cfg: SyncConfig) -> None:
        self.built = self.law.build(cfg)
        self.active = cfg
        if cfg.key() > self.latest.key():
            self.latest = cfg
        if cfg.origin != self.index:
            self._out.adopted = cfg
        self._log(
            INFO,
            f"constraint {cfg.name!r} ({cfg.kind}) active from t = {self.last_stamp_ns * 1e-9:.3f} s "
            f"(version {cfg.version})",
        )

    def _forget_timeline(self, why: str) -> None:
        self._log(WARN, why)
        self.last_stamp_ns = -1
        self._first_stamp_ns = None
        self._own_eta1 = None
        self._pending = self._answered = None
        for m in self.mates.values():
            m.forget()
        self.peer_lost, self.peer_age = False, 0.0
        self._mate_accel = {}
        self._extrapolated = None
        self.robot.reset()
        self.law.reset()

    def _log(self, level: int, text: str, now: float | None = None, key: str | None = None) -> None:
        """A log line for the adapter; with `key`, at most one per THROTTLE of `now` per key."""
        if key is not None and now is not None:
            last = self._throttled.get(key)
            if last is not None and now - last < THROTTLE:
                return
            self._throttled[key] = now
        self._out.logs.append((level, text))
