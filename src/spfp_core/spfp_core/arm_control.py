"""Path following control of the manipulator: transverse feedback linearization to (7).

Outputs (5) augmented with phi(q) = q2 + q3 + q4 (Section III): o = (eta1, xi1^1, xi1^2, zeta1) =
(varpi(y), s_1(y), s_2(y), phi(q) - phi_ref), y = h_b(q). With J = dh_b/dq, C = [grad varpi; ds] (3 x 3):

    d^2/dt^2 (varpi, s) = C (J qddot + dJ/dt qdot) + (ydot^T Hess varpi ydot, ydot^T Hess s_i ydot),
    d^2/dt^2 phi        = qddot2 + qddot3 + qddot4,

so A qddot + b = v with A = [C J; 0 1 1 1] and v = (v_b^par, K_b xi^1, K_b xi^2, K_zeta zeta) (11), (7).
The torque realizing qddot is tau = M qddot + C qdot + G + D qdot (nominal model).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .arm_model import ArmDynamics, ArmKinematics, ArmModel
from .curve import ClosedCurve
from .implicit import path_output


@dataclass(frozen=True)
class ArmGains:
    """K_b of (11) (k_xi1 [1/s^2], k_xi2 [1/s]), K_zeta of v_zeta = K_zeta zeta, and phi_ref [rad]."""

    transversal: tuple[float, float] = (-104.0, -20.0)
    zeta: tuple[float, float] = (-100.0, -20.0)
    pitch: float = 0.0


@dataclass(frozen=True)
class ArmPath:
    """The arm in the coordinates of (7): eta1 [m], eta2 [m/s], xi = (s1, s2, ds1/dt, ds2/dt) [m, m/s],
    zeta = (phi - phi_ref, dphi/dt); distance of the wrist to the curve [m]; A, b of the module docstring;
    lam: warm start of the next projection; y: wrist position [m]."""

    eta1: float
    eta2: float
    xi: tuple[float, float, float, float]
    zeta: tuple[float, float]
    distance: float
    a: np.ndarray
    b: np.ndarray
    lam: float
    y: np.ndarray


class ArmController:
    """tau = k(q, qdot, v_par, memory); memory is the projection's warm start only."""

    def __init__(self, arm: ArmModel, curve: ClosedCurve, gains: ArmGains) -> None:
        self.arm = arm
        self.curve = curve
        self.gains = gains
        self.kin = ArmKinematics(arm)
        self.dyn = ArmDynamics(arm)
        self.warm_lam: float | None = None

    def observe(self, q: np.ndarray, v: np.ndarray) -> ArmPath:
        """Path coordinates of (q, qdot) (updates the projection warm start)."""
        y, jac, acc = self.kin.output(q, v)
        ydot = jac @ v
        po = path_output(self.curve, y.tolist(), ydot.tolist(), self.warm_lam)
        self.warm_lam = po.proj.lam
        c = np.array([po.grad_pi, po.ds[0], po.ds[1]])
        a = np.empty((4, 4))
        a[:3] = c @ jac
        a[3] = (0.0, 1.0, 1.0, 1.0)
        b = np.zeros(4)
        b[:3] = c @ acc + (po.pi_quad, po.s_quad[0], po.s_quad[1])
        phi = float(q[1] + q[2] + q[3]) - self.gains.pitch
        dphi = float(v[1] + v[2] + v[3])
        xi = (po.s[0], po.s[1], po.s_dot[0], po.s_dot[1])
        return ArmPath(po.proj.s, po.pi_dot, xi, (phi, dphi), po.proj.distance, a, b, po.proj.lam, y)

    def command(self, p: ArmPath, q: np.ndarray, v: np.ndarray, v_par: float) -> np.ndarray:
        """Joint torques [N m] giving d^2(eta1)/dt^2 = v_par and the linear transversal loops of (7)."""
        k1, k2 = self.gains.transversal
        z1, z2 = self.gains.zeta
        s1, s2, ds1, ds2 = p.xi
        w = np.array([v_par, k1 * s1 + k2 * ds1, k1 * s2 + k2 * ds2, z1 * p.zeta[0] + z2 * p.zeta[1]])
        qdd = np.linalg.solve(p.a, w - p.b)
        return self.dyn.inverse(q, v, qdd)
