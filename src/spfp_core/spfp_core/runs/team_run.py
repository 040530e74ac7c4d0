"""A team scenario in one process: the plant session of every member's robot and one session per member on
the team law, their messages through TeamSimulator's transport (the embedded run of a team, docs/team-law.md,
when the transport is ideal and nothing fails). The schedule's switches are asked of one member ahead of
their time, as the launcher does. The log holds each member's path coordinates and distance from its path
and each edge's G, every step."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from ..errors import ControlError
from ..robots.arm.control import ArmController
from ..robots.arm.model import ArmModel
from ..robots.unicycle.control import UnicycleController
from ..sync.config import SyncConfig
from ..sync.graph_law import TeamGains
from ..team.messages import Outbox, PeerState, StatusOut
from ..team.plant import PlantSession, PlantStates, team_bodies
from ..team.robots import ARM_DEGRADED_SPEED, UNICYCLE_DEGRADED_SPEED, ArmRobot, UnicycleRobot
from ..team.session import MemberSession, SessionSettings, session_settings
from ..team.simulator import Fault, Listener, TeamSimulator
from ..team.team_law import EdgeKinds, SharedEvaluations, TeamLaw, team_config
from ..team.transport import Transport
from .team_scenario import ArmMember, TeamScenario

SWITCH_LEAD_S = 1.0  # [s] a scheduled switch is asked this long before it takes effect (the pair's lead)


@dataclass
class TeamLog:
    """Every step k (time t[k] [s]): each member's eta1 [m], eta2 [m/s] and distance from its path [m]
    (columns in member order; NaN where the member sent no path state of the step), each edge's G (columns
    in edge order; NaN where one of its members sent none), e_v [m/s] and v(t) [m/s] of the team law as the
    first member that commanded the step ran it (each member's e_v in `member_e_v`, NaN where it did not
    command), the index in the schedule's states of the config the first member ran, and whether every
    member that commanded ran it."""

    t: np.ndarray
    eta1: np.ndarray
    eta2: np.ndarray
    distance: np.ndarray
    g: np.ndarray
    e_v: np.ndarray
    v_ref: np.ndarray
    active: np.ndarray
    agree: np.ndarray
    member_e_v: np.ndarray
    # each arm member's joint positions [rad] and the efforts [N m] its plant applied over the step that
    # follows, rows as above (NaN where not known): member index -> (positions, efforts), each (rows, n)
    arms: dict[int, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)


def _config(team: TeamScenario, edges: tuple[EdgeKinds, ...], presets: dict[str, str]) -> SyncConfig:
    chosen = {e.name: (presets[e.name], e.constraints[presets[e.name]].flat_params()) for e in team.edges}
    p = team.profile
    return team_config(edges, chosen, (p.mean, p.amplitude, p.period))


def team_edges(team: TeamScenario) -> tuple[EdgeKinds, ...]:
    """The team's edges as the team law takes them: each edge's members by index and its constraints' kinds."""
    index = {n: i for i, n in enumerate(team.names)}
    return tuple(
        EdgeKinds(e.name, index[e.a], index[e.b], {n: s.kind for n, s in e.constraints.items()}) for e in team.edges
    )


def initial_team_config(team: TeamScenario) -> SyncConfig:
    """The config every member starts from: the schedule's constraints at t = 0, version 0."""
    return _config(team, team_edges(team), team.presets_at(0.0))


def team_member_session(
    team: TeamScenario,
    i: int,
    settings: SessionSettings,
    initial: SyncConfig | None = None,
    ctrl: Any = None,
    model: ArmModel | None = None,
    lengths: tuple[float, ...] | None = None,
    shared: SharedEvaluations | None = None,
) -> MemberSession:
    """Member i's session: its robot's controller (an arm's: `ctrl`, else one on `model`, else on its URDF's
    nominal model), the team law, `initial` (None: initial_team_config); `lengths`: the members' path
    lengths [m] (None: team.lengths()); `shared`: the law's outputs shared with the teammates of this
    process (team_law.SharedEvaluations)."""
    m = team.members[i]
    lengths = lengths or team.lengths()
    g = team.sync_gains
    gains = TeamGains(g.ke, g.kv, tuple(x.kvel for x in team.members), g.max_accel)
    path = m.path()
    if isinstance(m, ArmMember):
        if ctrl is None:
            ctrl = ArmController(model or m.model(), path, m.gains, team.dt, m.outputs())
        robot: Any = ArmRobot(ctrl, path.length, index=i)
    else:
        robot = UnicycleRobot(path, m.gains, ctrl or UnicycleController(path, m.gains), index=i)
    law = TeamLaw(team.names, lengths, team_edges(team), gains, team.weights, team.orientation, shared)
    law.checked = {(c.name, c.params) for c in schedule_configs(team)}  # (validate_team checked their zero sets)
    mates = {j: lengths[j] for j in range(len(lengths)) if j != i}
    return MemberSession(robot, law, settings, initial or initial_team_config(team), mates)


def member_settings(team: TeamScenario, i: int, mode: str = "lockstep", **overrides: Any) -> SessionSettings:
    """Member i's settings with the nodes' defaults (its kind's degraded speed, the team's discretization);
    `overrides` are session_settings' arguments."""
    shared = {"discretization": team.discretization, **overrides}
    degraded = ARM_DEGRADED_SPEED if isinstance(team.members[i], ArmMember) else UNICYCLE_DEGRADED_SPEED
    degraded = shared.pop("degraded_speed", degraded)
    return session_settings(team.control_rate, mode, degraded, **shared)


def team_members(
    team: TeamScenario, mode: str = "lockstep", shared_law: bool = True, **overrides: Any
) -> dict[int, Callable[[], MemberSession]]:
    """Each member's session factory (called again for a restart): member_settings' with `overrides` for
    every member, its robot's controller on the nominal model, the team law, the schedule's first config.
    `shared_law`: a member whose inputs to the law equal a teammate's at the same step takes that
    teammate's output (team_law.SharedEvaluations; False: every member evaluates its own, as separate
    processes do)."""
    initial = initial_team_config(team)
    lengths = team.lengths()
    shared = SharedEvaluations() if shared_law else None

    def factory(i: int) -> Callable[[], MemberSession]:
        m = team.members[i]
        model = m.model() if isinstance(m, ArmMember) else None
        settings = member_settings(team, i, mode, **overrides)
        return lambda: team_member_session(team, i, settings, initial, model=model, lengths=lengths, shared=shared)

    return {i: factory(i) for i in range(len(team.members))}


def schedule_configs(team: TeamScenario) -> list[SyncConfig]:
    """The version-less config of every state of the schedule, the first at t = 0."""
    edges = team_edges(team)
    return [_config(team, edges, presets) for _, presets in team.states()]


def team_requests(team: TeamScenario, member: int | None = None) -> list[tuple[float, int, SyncConfig]]:
    """(switch time [s], member, config) of every scheduled switch after t = 0, asked of `member` (None:
    the last)."""
    edges = team_edges(team)
    asked = len(team.members) - 1 if member is None else member
    return [(t, asked, _config(team, edges, presets)) for t, presets in team.states()[1:]]


def team_simulator(
    team: TeamScenario,
    mode: str = "lockstep",
    uncertain: bool = True,
    transport: Transport | None = None,
    faults: Sequence[Fault] = (),
    step_time: float = 0.0,
    listener: Listener | None = None,
    plant_options: dict[str, Any] | None = None,
    shared_law: bool = True,
    **overrides: Any,
) -> TeamSimulator:
    """The team on its plants in one process; `uncertain`: the arms' plants carry their errors (False: the
    nominal plants); `overrides` apply to every member's settings, `plant_options` to the PlantSession
    (command_timeout, republish_period); `shared_law`: team_members'."""
    factories = team_members(team, mode, shared_law, **overrides)
    opts = plant_options or {}

    def plant() -> PlantSession:
        return PlantSession(team, mode, bodies=team_bodies(team, uncertain), **opts)

    sim = TeamSimulator(plant, factories, transport, faults, step_time, listener)
    sim.requests = team_requests(team)
    sim.switch_lead = SWITCH_LEAD_S
    return sim


class TeamRecorder(Listener):
    """Fills a TeamLog from what the members send: their path states and statuses, step by step."""

    def __init__(self, team: TeamScenario, steps: int) -> None:
        rows, n, e = steps + 1, len(team.members), len(team.edges)

        def unknown(*shape: int) -> np.ndarray:
            return np.full(shape, np.nan)

        self.log = TeamLog(
            np.arange(rows) * team.dt, unknown(rows, n), unknown(rows, n), unknown(rows, n), unknown(rows, e),
            unknown(rows), unknown(rows), np.full(rows, -1, dtype=np.int16), np.ones(rows, dtype=bool),
            unknown(rows, n),
        )  # fmt: skip
        for i, m in enumerate(team.members):
            if isinstance(m, ArmMember):
                joints = m.model().n
                self.log.arms[i] = (unknown(rows, joints), unknown(rows, joints))
        self.steps = steps
        self.dt_ns = int(round(1e9 / team.control_rate))
        self.states = {cfg_name: i for i, cfg_name in enumerate(self._names(team))}
        self._first: dict[int, str] = {}  # step -> the config its first commanding member ran
        self.commanded = np.zeros((steps + 1, n), dtype=bool)

    @staticmethod
    def _names(team: TeamScenario) -> list[str]:
        edges = team_edges(team)
        return [_config(team, edges, presets).name for _, presets in team.states()]

    def on_states(self, now: float, states: PlantStates) -> None:
        for member in self.log.arms:
            s = states.members[member]
            if s is not None:
                self.arm_state(member, states.stamp_ns, s.q, s.applied)

    def arm_state(self, member: int, stamp_ns: int, q: np.ndarray, applied: np.ndarray | None) -> None:
        """Arm member `member`'s joint positions at the step of `stamp_ns`, and the efforts it applied over
        the step before."""
        k = stamp_ns // self.dt_ns
        if 0 <= k <= self.steps:
            positions, efforts = self.log.arms[member]
            positions[k] = q
            if applied is not None and k >= 1:
                efforts[k - 1] = applied

    def on_output(self, now: float, member: int, out: Outbox) -> None:
        if out.path is not None:
            self.path_state(member, out.path.state)
        if out.command is not None and out.status is not None:
            self.status(member, out.command_stamp, out.status)

    def path_state(self, member: int, p: PeerState) -> None:
        """Member `member`'s path state of its step (the stamp's)."""
        k = p.stamp_ns // self.dt_ns
        if 0 <= k <= self.steps:
            log = self.log
            log.eta1[k, member], log.eta2[k, member], log.distance[k, member] = p.eta1, p.eta2, p.distance

    def status(self, member: int, stamp_ns: int, so: StatusOut) -> None:
        """Member `member`'s status of the step it commanded at `stamp_ns` (its first one counts)."""
        k = stamp_ns // self.dt_ns
        if not 0 <= k <= self.steps or self.commanded[k, member]:
            return
        log = self.log
        self.commanded[k, member] = True
        log.member_e_v[k, member] = so.values[3]
        index = self.states.get(so.constraint, -1)
        if k not in self._first:
            self._first[k] = so.constraint
            log.e_v[k], log.v_ref[k], log.active[k] = so.values[3], so.values[4], index
        elif so.constraint != self._first[k]:
            log.agree[k] = False

    def finish(self, team: TeamScenario) -> TeamLog:
        """The log with every edge's G from the members' eta1 (the graph of the config of each step), ending
        at the last step a member reported (a realtime run's last states go out as it ends)."""
        seen = np.flatnonzero(np.isfinite(self.log.eta1).any(axis=1))
        end = int(seen[-1]) + 1 if len(seen) else 1
        if end < len(self.log.t):
            cut = {i: (q[:end], tau[:end]) for i, (q, tau) in self.log.arms.items()}
            self.log = TeamLog(*(getattr(self.log, f.name)[:end] for f in fields(TeamLog) if f.name != "arms"), cut)
            self.steps = end - 1
        log = self.log
        edges = team_edges(team)
        states = team.states()
        laws = [team.law(presets) for _, presets in states]
        for k in range(self.steps + 1):
            a = int(log.active[k])
            law = laws[a if a >= 0 else 0]
            row = log.eta1[k]
            if np.all(np.isfinite(row)):
                log.g[k] = [j.g for j in law.jets(row)]
            else:
                filled = np.where(np.isfinite(row), row, 0.0)
                values = [j.g for j in law.jets(filled)]
                for j, e in enumerate(edges):
                    if np.isfinite(row[e.a]) and np.isfinite(row[e.b]):
                        log.g[k, j] = values[j]
        return log


def run_team(
    team: TeamScenario,
    uncertain: bool = True,
    duration: float | None = None,
    faults: Sequence[Fault] = (),
    step_time: float = 0.0,
    transport: Transport | None = None,
    plant_options: dict[str, Any] | None = None,
    **overrides: Any,
) -> TeamLog:
    """Run `team` in lockstep for `duration` [s] (None: its own); `uncertain`: the arms' plants carry their
    errors (False: the nominal plants); `faults` on the simulator's clock, which moves `step_time` [s] per
    step (give the control period to put faults at their simulated time). ControlError if a step was not
    controlled, or the run stopped early."""
    if duration is not None:
        team = replace(team, duration=duration)
    steps = int(round(team.duration * team.control_rate))
    rec = TeamRecorder(team, steps)
    sim = team_simulator(team, "lockstep", uncertain, transport, faults, step_time, _Checked(rec), plant_options,
                         **overrides)  # fmt: skip
    sim.run()
    if sim.plant.k != steps:
        raise ControlError(f"the run stopped at step {sim.plant.k} of {steps}")
    return rec.finish(team)


class _Checked(Listener):
    """The recorder, and a member's error (a step it could not control) raised as ControlError."""

    def __init__(self, rec: TeamRecorder) -> None:
        self.rec = rec

    def on_states(self, now: float, states: PlantStates) -> None:
        self.rec.on_states(now, states)

    def on_output(self, now: float, member: int, out: Outbox) -> None:
        self.rec.on_output(now, member, out)

    def on_log(self, now: float, who: str | int, level: int, text: str) -> None:
        if level == 2:
            raise ControlError(f"{who}: {text}")
