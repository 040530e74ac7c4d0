"""A team scenario run in one process, in lockstep (the embedded run of a team, docs/team-law.md): every
member its own session on the team law, exchanging path states as the nodes do; every plant stepped with
its member's command; the schedule's switches asked of one member ahead of their time, as the launcher
does. The log holds each member's path coordinates and distance from its path and each edge's G, every
step."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..arm_control import ArmController
from ..arm_model import ArmKinematics, ArmModel, inverse_kinematics
from ..errors import ControlError
from ..plants import ArmPlant
from ..safety import saturate_efforts, saturate_unicycle
from ..sync.graph_law import TeamGains
from ..sync_config import SyncConfig
from ..team_scenario import ArmMember, TeamScenario, UnicycleMember
from ..unicycle import UnicycleInput, unicycle_step
from ..unicycle_control import UnicycleController
from .plant import uncertain_model
from .robots import ARM_DEGRADED_SPEED, UNICYCLE_DEGRADED_SPEED, ArmRobot, ArmState, UnicycleRobot
from .session import MemberSession, session_settings
from .team_law import EdgeKinds, TeamLaw, team_config

SWITCH_LEAD_S = 1.0  # [s] a scheduled switch is asked this long before it takes effect (the pair's lead)


@dataclass
class TeamLog:
    """Every step k (time t[k] [s]): each member's eta1 [m], eta2 [m/s] and distance from its path [m]
    (columns in member order), each edge's G (columns in edge order), e_v [m/s] and v(t) [m/s] of the team
    law, the index in the schedule's states of the config member 0 ran, and whether every member ran it."""

    t: np.ndarray
    eta1: np.ndarray
    eta2: np.ndarray
    distance: np.ndarray
    g: np.ndarray
    e_v: np.ndarray
    v_ref: np.ndarray
    active: np.ndarray
    agree: np.ndarray


class _UnicyclePlant:
    def __init__(self, m: UnicycleMember) -> None:
        self.x = m.initial

    def state(self) -> Any:
        return self.x

    def step(self, command: Any, dt: float, substeps: int) -> None:
        u1, u2, _ = saturate_unicycle(command.u1, command.u2)
        self.x = unicycle_step(self.x, UnicycleInput(u1, u2), dt, substeps)


class _ArmPlant:
    def __init__(self, m: ArmMember, nominal: ArmModel, uncertain: bool) -> None:
        model = uncertain_model(nominal, m.uncertainty) if uncertain else nominal
        q0 = inverse_kinematics(ArmKinematics(nominal), np.asarray(m.wrist_in_base()), np.asarray(m.q_guess))
        self.plant = ArmPlant(model, q0, np.asarray(m.qdot))
        self.limit = nominal.effort_limit
        self.applied: np.ndarray | None = None

    def state(self) -> Any:
        return ArmState(self.plant.q, self.plant.v, self.applied)

    def step(self, command: Any, dt: float, substeps: int) -> None:
        tau, _ = saturate_efforts(command, self.limit)
        self.plant.step(tau, dt, substeps)
        self.applied = tau


def _config(team: TeamScenario, edges: tuple[EdgeKinds, ...], presets: dict[str, str]) -> SyncConfig:
    chosen = {e.name: (presets[e.name], e.constraints[presets[e.name]].flat_params()) for e in team.edges}
    p = team.profile
    return team_config(edges, chosen, (p.mean, p.amplitude, p.period))


def run_team(team: TeamScenario, uncertain: bool = True, duration: float | None = None) -> TeamLog:
    """Run `team` for `duration` [s] (None: its own); `uncertain`: the arms' plants carry their errors
    (False: the nominal plants). ControlError if a member could not control a step."""
    lengths = team.lengths()
    index = {n: i for i, n in enumerate(team.names)}
    edges = tuple(
        EdgeKinds(e.name, index[e.a], index[e.b], {n: s.kind for n, s in e.constraints.items()}) for e in team.edges
    )
    g = team.sync_gains
    gains = TeamGains(g.ke, g.kv, tuple(m.kvel for m in team.members), g.max_accel)
    initial = _config(team, edges, team.presets_at(0.0))
    sessions, plants = [], []
    for i, m in enumerate(team.members):
        if isinstance(m, UnicycleMember):
            path = m.path()
            robot: Any = UnicycleRobot(path, m.gains, UnicycleController(path, m.gains), index=i)
            plants.append(_UnicyclePlant(m))
            degraded = UNICYCLE_DEGRADED_SPEED
        else:
            nominal = ArmModel.from_urdf(m.urdf)
            path = m.path()
            robot = ArmRobot(ArmController(nominal, path, m.gains, team.dt), path.length, index=i)
            plants.append(_ArmPlant(m, nominal, uncertain))
            degraded = ARM_DEGRADED_SPEED
        settings = session_settings(team.control_rate, "lockstep", degraded, discretization=team.discretization)
        law = TeamLaw(team.names, lengths, edges, gains, team.weights, team.orientation)
        mates = {j: lengths[j] for j in range(len(lengths)) if j != i}
        sessions.append(MemberSession(robot, law, settings, initial, mates))
    states = team.states()
    requests = [(t - SWITCH_LEAD_S, t, _config(team, edges, presets)) for t, presets in states[1:]]
    steps = int(round((duration if duration is not None else team.duration) * team.control_rate))
    dt_ns = int(round(1e9 / team.control_rate))
    n, e = len(sessions), len(team.edges)
    log = TeamLog(
        np.arange(steps + 1) * team.dt, np.zeros((steps + 1, n)), np.zeros((steps + 1, n)), np.zeros((steps + 1, n)),
        np.zeros((steps + 1, e)), np.zeros(steps + 1), np.zeros(steps + 1), np.zeros(steps + 1, dtype=np.int8),
        np.zeros(steps + 1, dtype=bool),
    )  # fmt: skip
    names = [_config(team, edges, presets).name for _, presets in states]
    last = len(sessions) - 1
    pending = -1.0  # [s] the time of the switch asked last: the next is asked once it has taken effect
    for k in range(steps + 1):
        t = k * team.dt
        if requests and requests[0][0] <= t + 1e-12 and t >= pending:
            _, pending, cfg = requests.pop(0)
            sessions[last].request(cfg, switch_time=pending)
        commands: dict[int, Any] = {}
        status: Any = None  # member 0's, with its command
        outs = [(i, s.on_plant_state(k * dt_ns, plants[i].state(), t)) for i, s in enumerate(sessions)]
        for i, out in outs:
            if out.path is None:
                raise ControlError(f"member {team.names[i]} sent no path state at t = {t:.3f} s")
            if out.command is not None:
                commands[i], status = out.command, out.status if i == 0 else status
            for j, s in enumerate(sessions):
                if j != i:
                    res = s.on_teammate(i, out.path.state, out.path.config, t)
                    if res.command is not None:
                        commands[j], status = res.command, res.status if j == 0 else status
            log.eta1[k, i], log.eta2[k, i] = out.path.state.eta1, out.path.state.eta2
            log.distance[k, i] = out.path.state.distance
        if len(commands) != n:
            missing = ", ".join(team.names[i] for i in range(n) if i not in commands)
            raise ControlError(f"no command from {missing} at t = {t:.3f} s")
        log.g[k] = [j.g for j in sessions[0].built.law.jets(log.eta1[k])]
        log.e_v[k], log.v_ref[k] = status.values[3], status.values[4]
        log.active[k] = names.index(sessions[0].active.name)
        log.agree[k] = all(s.active == sessions[0].active for s in sessions)
        if k < steps:
            for i, plant in enumerate(plants):
                plant.step(commands[i], team.dt, team.plant_substeps)
    return log
