"""The paper's pair from a scenario: member 0 the unicycle, member 1 the arm; their sessions, the plant
session, and the scenario's schedule as requests to the arm's member (as the launcher sends them)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ..robots.arm.control import ArmController
from ..robots.arm.model import ArmModel
from ..robots.unicycle.control import UnicycleController
from ..runs.scenario import Scenario
from ..sync.config import SyncConfig
from .law import PairLaw
from .plant import PlantSession
from .robots import ARM_DEGRADED_SPEED, UNICYCLE_DEGRADED_SPEED, ArmRobot, UnicycleRobot
from .session import MemberSession, SessionSettings, session_settings
from .simulator import Fault, Listener, TeamSimulator
from .transport import Transport

SWITCH_LEAD_S = 1.0  # a scheduled switch is requested this long (simulated) before it takes effect


def config_of(sc: Scenario, name: str) -> SyncConfig:
    """The version-less config of the scenario's constraint `name` with its velocity profile."""
    spec = sc.constraints[name]
    p = sc.profile
    return SyncConfig(
        name,
        spec.kind,
        tuple(float(x) for x in spec.flat_params()),
        (float(p.mean), float(p.amplitude), float(p.period)),
    )


def initial_config(sc: Scenario) -> SyncConfig:
    """The config every member starts from: the schedule's first constraint, version 0."""
    return config_of(sc, sc.schedule[0][1])


def pair_law(sc: Scenario, la: float, lb: float) -> PairLaw:
    """The pair's law on paths of lengths la, lb [m] (the scenario's curves, built once by the caller)."""
    return PairLaw(sc.sync_gains, la, lb, {n: s.kind for n, s in sc.constraints.items()})


def pair_settings(sc: Scenario, mode: str, index: int, **overrides: Any) -> SessionSettings:
    """The settings of member `index` with the nodes' defaults; `overrides` are session_settings' arguments."""
    degraded = UNICYCLE_DEGRADED_SPEED if index == 0 else ARM_DEGRADED_SPEED
    overrides.setdefault("discretization", sc.discretization)
    return session_settings(sc.control_rate, mode, overrides.pop("degraded_speed", degraded), **overrides)


def unicycle_member(
    sc: Scenario, settings: SessionSettings, ctrl: UnicycleController | None = None, initial: SyncConfig | None = None
) -> MemberSession:
    """Member 0; `initial`: the config to start from (None: the scenario's, initial_config)."""
    ca, cb = sc.curves()
    robot = UnicycleRobot(ca, sc.unicycle_gains, ctrl)
    return MemberSession(
        robot, pair_law(sc, ca.length, cb.length), settings, initial or initial_config(sc), {1: cb.length}
    )


def arm_member(
    sc: Scenario,
    settings: SessionSettings,
    ctrl: ArmController | None = None,
    arm: ArmModel | None = None,
    initial: SyncConfig | None = None,
) -> MemberSession:
    """Member 1; without `ctrl`, the arm's controller of the scenario's gains on `arm` (None: its URDF's)."""
    ca, cb = sc.curves()
    if ctrl is None:
        ctrl = ArmController(arm or ArmModel.from_urdf(sc.urdf), cb, sc.arm_gains, sc.dt)
    robot = ArmRobot(ctrl, cb.length)
    return MemberSession(
        robot, pair_law(sc, ca.length, cb.length), settings, initial or initial_config(sc), {0: ca.length}
    )


def schedule_requests(sc: Scenario) -> list[tuple[float, int, SyncConfig]]:
    """(switch time [s], member, config) of every scheduled switch after t = 0, requested of the arm."""
    return [(t, 1, config_of(sc, name)) for t, name in sc.schedule if t > 0.0]


def pair_simulator(
    sc: Scenario,
    mode: str = "lockstep",
    transport: Transport | None = None,
    faults: tuple[Fault, ...] = (),
    step_time: float = 0.0,
    listener: Listener | None = None,
    plant_options: dict[str, Any] | None = None,
    **overrides: Any,
) -> TeamSimulator:
    """The pair on its plants in one process; `overrides` apply to both members' settings (peer_timeout,
    peer_wait, plant_timeout, ...), `plant_options` to the PlantSession (command_timeout, republish_period)."""
    settings = {i: pair_settings(sc, mode, i, **dict(overrides)) for i in (0, 1)}
    arm = ArmModel.from_urdf(sc.urdf)
    factories: dict[int, Callable[[], MemberSession]] = {
        0: lambda: unicycle_member(sc, settings[0]),
        1: lambda: arm_member(sc, settings[1], arm=arm),
    }
    opts = plant_options or {}
    sim = TeamSimulator(lambda: PlantSession(sc, mode, **opts), factories, transport, faults, step_time, listener)
    sim.requests = schedule_requests(sc)
    return sim
