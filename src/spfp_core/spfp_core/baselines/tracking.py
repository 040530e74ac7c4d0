"""Baseline 1 (issue 6): time-parameterized trajectory tracking of sigma(s_ref(t)) with standard controllers.

Unicycle: the tracking law of Kanayama et al. (1990) on the reference pose (sigma_a(s), the tangent angle)
with signed speed v_r = ds/dt and turn rate w_r = kappa v_r; errors in the robot's frame
(e_x, e_y, e_theta):

    v_c = v_r cos e_theta + k_x e_x,   w_c = w_r + v_r k_y e_y + |v_r| k_theta sin e_theta,

and, since (1) takes the acceleration, u1 = dv_r/dt + k_v (v_c - x4), u2 = w_c. Linearized about the
reference, e_y'' + |v_r| k_theta e_y' + v_r^2 k_y e_y = 0: with k_y = 104 / v^2 and k_theta = 20 / v at the
profile's mean speed v, the poles are the paper's transversal ones (-10 +- 2j, Table I) at that speed.

Arm: computed torque in task space on the same outputs as the paper (wrist position and tool pitch):
y'' = y_r'' + K_d (y_r' - y') + K_p (y_r - y), phi'' = K_zeta zeta, realized through the same nominal model;
K_p = 104, K_d = 20 (the paper's K_b). Inputs saturate at the plant's documented limits (safety.py).
"""

from __future__ import annotations

import math

import numpy as np

from ..geometry.curve import ClosedCurve
from ..robots.arm.control import _solve3
from ..robots.arm.model import ArmDynamics, ArmKinematics, ArmModel
from ..robots.safety import saturate_efforts, saturate_unicycle
from ..robots.unicycle.model import UnicycleInput, UnicycleState
from .reference import Reference


def reference_pose(curve: ClosedCurve, r: Reference) -> tuple[float, float, float, float, float]:
    """(x_r, y_r, theta_r, v_r, w_r) of a unicycle reference: heading along the path, signed speed."""
    jet = curve.jet(r.s % curve.length)
    kappa, _ = curve.curvature(jet)
    return jet[0][0], jet[0][1], curve.tangent_angle(jet), r.ds, kappa * r.ds


class KanayamaTracker:
    def __init__(self, curve: ClosedCurve, mean_speed: float, kx: float = 10.0, kv: float = 20.0) -> None:
        self.curve = curve
        self.kx, self.ky, self.kth, self.kv = kx, 104.0 / mean_speed**2, 20.0 / mean_speed, kv

    def command(self, x: UnicycleState, r: Reference) -> UnicycleInput:
        xr, yr, thr, vr, wr = reference_pose(self.curve, r)
        c, s = math.cos(x.x3), math.sin(x.x3)
        dx, dy = xr - x.x1, yr - x.x2
        ex, ey = c * dx + s * dy, -s * dx + c * dy
        eth = math.remainder(thr - x.x3, 2.0 * math.pi)
        vc = vr * math.cos(eth) + self.kx * ex
        wc = wr + vr * self.ky * ey + abs(vr) * self.kth * math.sin(eth)
        u1 = r.dds + self.kv * (vc - x.x4)
        return UnicycleInput(*saturate_unicycle(u1, wc)[:2])


class TaskSpaceTracker:
    def __init__(self, arm: ArmModel, curve: ClosedCurve, pitch: float, zeta: tuple[float, float]) -> None:
        self.curve, self.pitch, self.zeta = curve, pitch, zeta
        self.kin, self.dyn = ArmKinematics(arm), ArmDynamics(arm)
        self.kp, self.kd = 104.0, 20.0
        self.limit = np.asarray(arm.effort_limit, dtype=float)

    def command(self, q: np.ndarray, v: np.ndarray, r: Reference) -> np.ndarray:
        sig, d1, d2, _ = self.curve.jet(r.s % self.curve.length)
        y, jac, acc = self.kin.output(q, v)
        ydot = jac @ v
        w = [
            d2[i] * r.ds * r.ds
            + d1[i] * r.dds
            + self.kd * (d1[i] * r.ds - ydot[i])
            + self.kp * (sig[i] - y[i])
            - acc[i]
            for i in range(3)
        ]
        x = _solve3(jac[:, :3].tolist(), w)
        zeta, dzeta = float(q[1] + q[2] + q[3]) - self.pitch, float(v[1] + v[2] + v[3])
        qdd4 = self.zeta[0] * zeta + self.zeta[1] * dzeta - x[1] - x[2]
        tau = self.dyn.inverse(q, v, np.array([x[0], x[1], x[2], qdd4]))
        return saturate_efforts(tau, self.limit)[0]
