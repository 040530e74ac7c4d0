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

import numpy as np

from .arm_control import ArmController
from .arm_model import ArmKinematics, ArmModel, inverse_kinematics
from .constraints import Constraint
from .curve import ClosedCurve
from .plants import ArmPlant
from .scenario import Scenario, active_constraint
from .sync_control import tangential_commands
from .unicycle import UnicycleInput, unicycle_step
from .unicycle_control import MODE_STARTUP, UnicycleController


@dataclass
class RunLog:
    """Per-step records of a run (index k <-> time k dt); SI units.

    unicycle: x (n, 4), u (n, 2), eta (n, 2), xi (n, 2), distance (n,), mode (n,);
    manipulator: q, qdot, tau (n, 4), eta (n, 2), xi (n, 4), zeta (n, 2), distance (n,), y (n, 3);
    sync: g, e1, e2, e_v, v_ref, grad_norm (n,), constraint (n,) index into `constraint_names`.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    eta_a: np.ndarray
    xi_a: np.ndarray
    dist_a: np.ndarray
    mode_a: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    tau: np.ndarray
    eta_b: np.ndarray
    xi_b: np.ndarray
    zeta_b: np.ndarray
    dist_b: np.ndarray
    y_b: np.ndarray
    sync: np.ndarray
    constraint: np.ndarray
    constraint_names: list[str]
    constraint_kinds: list[str]
    joint_names: list[str]
    length_a: float
    length_b: float

    SYNC_FIELDS = ("g", "e1", "e2", "e_v", "v_ref", "grad_norm")

    @classmethod
    def allocate(cls, n: int, names: list[str], kinds: list[str], joints: list[str], la: float, lb: float) -> RunLog:
        z = np.zeros
        return cls(
            z(n),
            z((n, 4)),
            z((n, 2)),
            z((n, 2)),
            z((n, 2)),
            z(n),
            z(n, dtype=np.uint8),
            z((n, 4)),
            z((n, 4)),
            z((n, 4)),
            z((n, 2)),
            z((n, 4)),
            z((n, 2)),
            z(n),
            z((n, 3)),
            z((n, 6)),
            z(n, dtype=np.uint8),
            names,
            kinds,
            joints,
            la,
            lb,
        )


class EmbeddedRun:
    """Builds plants and controllers from a scenario; `run` steps them to the end."""

    def __init__(self, sc: Scenario) -> None:
        self.sc = sc
        self.curve_a = ClosedCurve(sc.curve_a, "unicycle.curve")
        self.curve_b = ClosedCurve(sc.curve_b, "manipulator.curve")
        nominal = ArmModel.from_urdf(sc.urdf)
        u = sc.uncertainty
        plant_model = (
            nominal
            if u.nominal
            else nominal.with_uncertainty(np.random.default_rng(u.seed), u.armature, u.damping, u.mass)
        )
        q0 = inverse_kinematics(ArmKinematics(nominal), np.asarray(sc.arm_wrist_initial), np.asarray(sc.arm_q_guess))
        self.arm_plant = ArmPlant(plant_model, q0, np.asarray(sc.arm_qdot_initial))
        self.x = sc.unicycle_initial
        self.uc = UnicycleController(self.curve_a, sc.unicycle_gains)
        self.ac = ArmController(nominal, self.curve_b, sc.arm_gains)
        self.names = list(sc.constraints)
        self.built: dict[str, Constraint] = {
            n: s.build(self.curve_a.length, self.curve_b.length) for n, s in sc.constraints.items()
        }
        self.joint_names = nominal.joint_names

    def run(self, progress: Callable[[float], None] | None = None) -> RunLog:
        sc = self.sc
        dt, sub = sc.dt, sc.plant_substeps
        n = int(round(sc.duration * sc.control_rate)) + 1
        log = RunLog.allocate(
            n,
            self.names,
            [self.built[k].kind for k in self.names],
            self.joint_names,
            self.curve_a.length,
            self.curve_b.length,
        )
        x, plant, uc, ac = self.x, self.arm_plant, self.uc, self.ac
        tick = max(1, n // 200)
        for k in range(n):
            t = k * dt
            name = active_constraint(sc.schedule, t)
            pa = uc.observe(x)
            q, v = plant.q, plant.v
            pb = ac.observe(q, v)
            so = tangential_commands(
                self.built[name],
                (pa.eta1, pa.eta2),
                (pb.eta1, pb.eta2),
                t,
                sc.profile,
                sc.sync_gains,
                uc.mode == MODE_STARTUP,
            )
            ua = uc.command(pa, so.va)
            tau = ac.command(pb, q, v, so.vb)
            if not (math.isfinite(ua.u1) and math.isfinite(ua.u2) and np.all(np.isfinite(tau))):
                raise FloatingPointError(f"non-finite command at t = {t:.4f} s: u_a = {ua}, tau = {tau}")
            log.t[k] = t
            log.x[k] = x
            log.u[k] = ua
            log.eta_a[k] = (pa.eta1, pa.eta2)
            log.xi_a[k] = (pa.l, pa.xi2)
            log.dist_a[k] = pa.distance
            log.mode_a[k] = uc.mode
            log.q[k] = q
            log.qdot[k] = v
            log.tau[k] = tau
            log.eta_b[k] = (pb.eta1, pb.eta2)
            log.xi_b[k] = pb.xi
            log.zeta_b[k] = pb.zeta
            log.dist_b[k] = pb.distance
            log.y_b[k] = pb.y
            log.sync[k] = (so.g, so.e1, so.e2, so.e_v, so.v_ref, so.grad_norm)
            log.constraint[k] = self.names.index(name)
            if k + 1 < n:
                x = unicycle_step(x, UnicycleInput(ua.u1, ua.u2), dt, sub)
                plant.step(tau, dt, sub)
            if progress is not None and k % tick == 0:
                progress(k / (n - 1))
        self.x = x
        if progress is not None:
            progress(1.0)
        return log
