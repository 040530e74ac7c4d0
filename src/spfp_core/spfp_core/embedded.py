"""The embedded simulator: both plants and both controllers in one process, no DDS.

The simulator owns the clock. Every control period dt: each controller observes its own plant, the two
path states are exchanged (Assumption 2), each controller evaluates the tangential law on (eta^a, eta^b)
for the constraint the schedule has active, and the plants integrate over dt with the commands held
(zero-order hold). Every step is logged into preallocated arrays (`RunLog`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from .arm_control import ArmController
from .arm_model import ArmKinematics, ArmModel, inverse_kinematics
from .constraints import Constraint
from .plants import ArmPlant
from .scenario import Scenario, active_constraint
from .sync_control import tangential_commands
from .unicycle import UnicycleInput, UnicycleState, unicycle_step
from .unicycle_control import MODE_STARTUP, UnicycleController

# Columns of RunLog.data: name -> (first column, width).
_LAYOUT: dict[str, tuple[int, int]] = {}
for _name, _width in (
    ("t", 1), ("x", 4), ("u", 2), ("eta_a", 2), ("xi_a", 2), ("dist_a", 1), ("mode_a", 1),
    ("q", 4), ("qdot", 4), ("tau", 4), ("eta_b", 2), ("xi_b", 4), ("zeta_b", 2), ("dist_b", 1), ("y_b", 3),
    ("sync", 6), ("constraint", 1),
):  # fmt: skip
    _LAYOUT[_name] = (sum(w for _, w in _LAYOUT.values()), _width)
_COLUMNS = sum(w for _, w in _LAYOUT.values())


@dataclass
class RunLog:
    """Per-step records of a run (row k <-> time k dt) in one float matrix; SI units. Views by name:

    t; unicycle: x (n, 4), u (n, 2), eta_a (n, 2), xi_a (n, 2) = (l, x4 sin theta), dist_a, mode_a;
    manipulator: q, qdot, tau (n, 4), eta_b (n, 2), xi_b (n, 4), zeta_b (n, 2), dist_b, y_b (n, 3);
    sync (n, 6) = SYNC_FIELDS; constraint: index into `constraint_names`.
    """

    data: np.ndarray
    constraint_names: list[str]
    constraint_kinds: list[str]
    constraint_params: list[tuple[float, ...]]
    profile: tuple[float, float, float]
    joint_names: list[str]
    length_a: float
    length_b: float

    SYNC_FIELDS = ("g", "e1", "e2", "e_v", "v_ref", "grad_norm")

    def __getattr__(self, name: str) -> np.ndarray:
        if name not in _LAYOUT:
            raise AttributeError(name)
        col, width = _LAYOUT[name]
        view = self.data[:, col : col + width]
        if name in ("mode_a", "constraint"):
            return view[:, 0].astype(np.uint8)
        return view[:, 0] if width == 1 else view


def build_plants(sc: Scenario) -> tuple[UnicycleState, ArmPlant, ArmModel]:
    """The plants of a scenario at their initial state: (unicycle state, arm plant, nominal arm model).
    The arm plant's model carries the scenario's uncertainty; the nominal model is the controllers'."""
    nominal = ArmModel.from_urdf(sc.urdf)
    u = sc.uncertainty
    plant_model = (
        nominal if u.nominal else nominal.with_uncertainty(np.random.default_rng(u.seed), u.armature, u.damping, u.mass)
    )
    q0 = inverse_kinematics(ArmKinematics(nominal), np.asarray(sc.arm_wrist_initial), np.asarray(sc.arm_q_guess))
    return sc.unicycle_initial, ArmPlant(plant_model, q0, np.asarray(sc.arm_qdot_initial)), nominal


class Team(Protocol):
    """Other controllers on the same plants (peers.py): commands from the states, the paper's path
    coordinates pa, pb (for their references) and the active constraint's name."""

    def commands(
        self, t: float, name: str, x: UnicycleState, q: np.ndarray, v: np.ndarray, pa: Any, pb: Any
    ) -> tuple[UnicycleInput, np.ndarray]: ...


class EmbeddedRun:
    """Builds plants and controllers from a scenario; `run` steps them to the end. With a `team`, the
    team's commands drive the plants instead of the paper's controllers, which then only observe (their
    path coordinates, G and e_v are logged all the same)."""

    def __init__(
        self,
        sc: Scenario,
        team: Callable[[EmbeddedRun], Team] | None = None,
        disturbance: Callable[[float, UnicycleState, UnicycleInput], UnicycleInput] | None = None,
    ) -> None:
        """disturbance(t, x, u) -> the unicycle input actually applied (an obstacle, a push: peers.py)."""
        self.sc = sc
        self.disturbance = disturbance
        self.curve_a, self.curve_b = sc.curves()
        self.x, self.arm_plant, nominal = build_plants(sc)
        self.uc = UnicycleController(self.curve_a, sc.unicycle_gains)
        self.ac = ArmController(nominal, self.curve_b, sc.arm_gains, sc.dt)
        self.names = list(sc.constraints)
        self.built: dict[str, Constraint] = {
            n: s.build(self.curve_a.length, self.curve_b.length) for n, s in sc.constraints.items()
        }
        self.joint_names = nominal.joint_names
        self.team = team(self) if team is not None else None

    def run(self, progress: Callable[[float], None] | None = None) -> RunLog:
        sc = self.sc
        dt, sub = sc.dt, sc.plant_substeps
        dt_ns = round(dt * 1e9)
        n = int(round(sc.duration * sc.control_rate)) + 1
        log = RunLog(
            np.zeros((n, _COLUMNS)),
            self.names,
            [self.built[k].kind for k in self.names],
            [sc.constraints[k].flat_params() for k in self.names],
            (sc.profile.mean, sc.profile.amplitude, sc.profile.period),
            self.joint_names,
            self.curve_a.length,
            self.curve_b.length,
        )
        rows = log.data
        x, plant, uc, ac = self.x, self.arm_plant, self.uc, self.ac
        tick = max(1, n // 200)
        index = {name: i for i, name in enumerate(self.names)}
        for k in range(n):
            t = k * dt
            name = active_constraint(sc.schedule, t)
            pa = uc.observe(x)
            q, v = plant.q, plant.v
            pb = ac.observe(q, v)
            so = tangential_commands(
                self.built[name], (pa.eta1, pa.eta2), (pb.eta1, pb.eta2), t, sc.profile, sc.sync_gains,
                uc.mode == MODE_STARTUP,
            )  # fmt: skip
            if self.team is None:
                ua = uc.command(pa, so.va)
                tau = ac.command(pb, q, v, so.vb, k * dt_ns)
            else:
                ua, tau = self.team.commands(t, name, x, q, v, pa, pb)
            if self.disturbance is not None:
                ua = self.disturbance(t, x, ua)
            taus = tau.tolist()
            if not all(map(math.isfinite, (*ua, *taus))):
                raise FloatingPointError(f"non-finite command at t = {t:.4f} s: u_a = {ua}, tau = {taus}")
            rows[k] = (
                t, *x, *ua, pa.eta1, pa.eta2, pa.l, pa.xi2, pa.distance, uc.mode,
                *q.tolist(), *v.tolist(), *taus, pb.eta1, pb.eta2, *pb.xi, *pb.zeta, pb.distance, *pb.y,
                so.g, so.e1, so.e2, so.e_v, so.v_ref, so.grad_norm, index[name],
            )  # fmt: skip
            if k + 1 < n:
                x = unicycle_step(x, UnicycleInput(ua.u1, ua.u2), dt, sub)
                plant.step(tau, dt, sub)
            if progress is not None and k % tick == 0:
                progress(k / (n - 1))
        self.x = x
        if progress is not None:
            progress(1.0)
        return log
