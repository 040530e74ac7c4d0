"""Path following control of the manipulator: transverse feedback linearization to (7).

Outputs (5) of the tool point y = h_b(q) augmented with n - 3 artificial outputs phi(q) = S q (Section III:
phi = q2 + q3 + q4 for the paper's arm; `Redundancy`): o = (eta1, xi1^1, xi1^2, zeta1) =
(varpi(y), s_1(y), s_2(y), S q - phi_ref). With J = dh_b/dq (3 x n), C = [grad varpi; ds] (3 x 3):

    d^2/dt^2 (varpi, s) = C (J qddot + dJ/dt qdot) + (ydot^T Hess varpi ydot, ydot^T Hess s_i ydot),
    d^2/dt^2 phi        = S qddot,

so A qddot + b = v with A = [C J; S] (n x n) and v = (v_b^par, K_b xi^1, K_b xi^2, K_zeta zeta) (11), (7),
K_zeta acting on each artificial output and its rate. The torque realizing qddot is
tau = M qddot + C qdot + G + D qdot (nominal model); with `observer_bandwidth` > 0 (beyond the paper,
disturbance_observer.py) the estimated mismatch is subtracted. The paper's arm (its phi, a tool point that
does not depend on q4) is solved as a 3 x 3 system and a row: A is block triangular there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import ConfigError, ControlError
from ...geometry.curve import ClosedCurve, WarmStart
from ...geometry.implicit import path_output
from ...records import record_eq, record_repr
from .disturbance_observer import DisturbanceObserver
from .model import ArmDynamics, ArmKinematics, ArmModel


@dataclass(frozen=True)
class ArmGains:
    """K_b of (11) (k_xi1 [1/s^2], k_xi2 [1/s]), K_zeta of v_zeta = K_zeta zeta, phi_ref [rad], and the
    bandwidth [rad/s] of the disturbance observer (0: the paper's controller, the default)."""

    transversal: tuple[float, float] = (-104.0, -20.0)
    zeta: tuple[float, float] = (-100.0, -20.0)
    pitch: float = 0.0
    observer_bandwidth: float = 0.0


PAPER_OUTPUTS = ((0.0, 1.0, 1.0, 1.0),)  # phi = q2 + q3 + q4 (Section III)


@dataclass(frozen=True)
class Redundancy:
    """The n - 3 artificial outputs phi(q) = S q [rad] completing the tool point's (eta1, s1, s2) to a square
    decoupling matrix: `weights` holds S's rows (n each), `reference` phi_ref [rad] (one per row)."""

    weights: tuple[tuple[float, ...], ...]
    reference: tuple[float, ...]

    def check(self, n: int, where: str = "manipulator.redundancy") -> None:
        """n - 3 rows of n finite weights and n - 3 finite references, else ConfigError."""
        if len(self.weights) != n - 3 or any(len(row) != n for row in self.weights):
            raise ConfigError(where, f"an arm of {n} joints needs {n - 3} output(s) of {n} weights each")
        if len(self.reference) != n - 3:
            raise ConfigError(f"{where}.reference", f"needs {n - 3} value(s), got {len(self.reference)}")
        if not all(math.isfinite(w) for row in self.weights for w in row) or not all(
            math.isfinite(r) for r in self.reference
        ):
            raise ConfigError(where, "weights and references must be finite")
        if n > 3 and float(np.linalg.svd(np.array(self.weights), compute_uv=False)[-1]) < 1e-6:
            raise ConfigError(f"{where}.weights", "the outputs' rows must be independent (S of full row rank)")


ARMPATH_FIELDS = ("eta1", "eta2", "xi", "zeta", "distance", "cj", "b", "lam", "y")


class ArmPath:
    """The arm in the coordinates of (7): eta1 [m], eta2 [m/s], xi = (s1, s2, ds1/dt, ds2/dt) [m, m/s],
    zeta = (phi - phi_ref for each artificial output, then each dphi/dt); distance of the tool point to the
    curve [m]; cj = C J (3 lists of n; of 3 for the paper's arm, whose J[:, 3] = 0) and b (3) of the module
    docstring; y: the tool point [m]."""

    __slots__ = ("b", "cj", "distance", "eta1", "eta2", "lam", "xi", "y", "zeta")

    def __init__(
        self,
        eta1: float,
        eta2: float,
        xi: tuple[float, float, float, float],
        zeta: tuple[float, ...],
        distance: float,
        cj: list[list[float]],
        b: list[float],
        lam: float,
        y: list[float],
    ) -> None:
        self.eta1 = eta1
        self.eta2 = eta2
        self.xi = xi
        self.zeta = zeta
        self.distance = distance
        self.cj = cj
        self.b = b
        self.lam = lam
        self.y = y

    def __repr__(self) -> str:
        return record_repr(self, ARMPATH_FIELDS)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, ArmPath) and record_eq(self, other, ARMPATH_FIELDS)


def _solve3(m: list[list[float]], w: list[float]) -> list[float]:
    """x with m x = w for a 3 x 3 matrix (Cramer's rule; m is well conditioned away from singularities)."""
    (a, b, c), (d, e, f), (g, h, i) = m
    ei_fh, fg_di, dh_eg = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * ei_fh + b * fg_di + c * dh_eg
    if abs(det) < 1e-12:
        raise ControlError(f"(7) undefined: decoupling matrix is singular (det = {det:.3g})")
    w0, w1, w2 = w
    return [
        (w0 * ei_fh + w1 * (c * h - b * i) + w2 * (b * f - c * e)) / det,
        (w0 * fg_di + w1 * (a * i - c * g) + w2 * (c * d - a * f)) / det,
        (w0 * dh_eg + w1 * (b * g - a * h) + w2 * (a * e - b * d)) / det,
    ]


class ArmController:
    """tau = k(q, qdot, v_par, memory); memory is the projection's warm start, the last nominal torques
    (command_extrapolated), and the disturbance observer's state where one is enabled (it needs the
    control period)."""

    def __init__(
        self,
        arm: ArmModel,
        curve: ClosedCurve,
        gains: ArmGains,
        period: float | None = None,
        redundancy: Redundancy | None = None,
    ) -> None:
        self.arm = arm
        self.curve = curve
        self.gains = gains
        n = arm.n
        if redundancy is None and n == 3:
            redundancy = Redundancy((), ())  # the tool point alone makes A square
        if redundancy is None:
            if n != 4:
                raise ConfigError(
                    "manipulator.redundancy", f"an arm of {n} joints needs its {n - 3} artificial outputs"
                )
            redundancy = Redundancy(PAPER_OUTPUTS, (gains.pitch,))
        redundancy.check(n)
        self.redundancy = redundancy
        self._weights = np.array(redundancy.weights, dtype=float).reshape(n - 3, n)
        self._rows: list[list[float]] = [[float(x) for x in row] for row in redundancy.weights]
        # S qddot = r has the solutions qddot = P r + Z y (P = S^T (S S^T)^-1, Z an orthonormal basis of
        # ker S, n x 3): the point's three rows then leave C J Z y = w - C J P r, a 3 x 3 system
        s = self._weights
        p_rows: list[list[float]] = (s.T @ np.linalg.inv(s @ s.T)).tolist() if n > 3 else [[] for _ in range(n)]
        z_rows: list[list[float]] = np.linalg.svd(s)[2][n - 3 :].T.tolist() if n > 3 else np.eye(3).tolist()
        self._p = [[float(x) for x in row] for row in p_rows]
        self._z = [[float(x) for x in row] for row in z_rows]
        moving = int(arm.model.frames[arm.frame_id].parentJoint)
        # the paper's arm: phi = q2 + q3 + q4 and a tool point on joint 3, the block-triangular solve
        self.paper = n == 4 and redundancy.weights == PAPER_OUTPUTS and moving == 3
        self._pitch = float(redundancy.reference[0]) if self.paper else 0.0
        self.observer = None
        if gains.observer_bandwidth:
            if period is None:
                raise ConfigError("manipulator.gains.observer_bandwidth", "the observer needs the control period")
            self.observer = DisturbanceObserver(arm, gains.observer_bandwidth, period)
        self.kin = ArmKinematics(arm)
        self.dyn = ArmDynamics(arm)
        self.warm = WarmStart()
        self.last_torque: np.ndarray | None = None  # command_extrapolated's last nominal torques

    def observe(self, q: np.ndarray, v: np.ndarray) -> ArmPath:
        """Path coordinates of (q, qdot) (updates the projection warm start)."""
        p = self.path_at(q, v, self.warm.guess())
        self.warm.update(p.lam)
        return p

    def decoupling(self, p: ArmPath) -> tuple[np.ndarray, np.ndarray]:
        """(A (n, n), b (n)) with A qddot + b = d^2/dt^2 (eta1, s1, s2, phi)."""
        n = self.arm.n
        a = np.zeros((n, n))
        a[:3, : len(p.cj[0])] = p.cj
        a[3:] = self._weights
        return a, np.array([*p.b, *([0.0] * (n - 3))])

    def path_at(self, q: np.ndarray, v: np.ndarray, guess: float | None) -> ArmPath:
        """Path coordinates of (q, qdot), the projection started from the curve parameter `guess`."""
        if not self.paper:
            return self._path_at_n(q, v, guess)
        yl, rows, (ax, ay, az) = self.kin.output_lists(q.tolist(), v.tolist())
        j = [r[:3] for r in rows]
        v0, v1, v2, v3 = v.tolist()
        ydot = [r[0] * v0 + r[1] * v1 + r[2] * v2 for r in j]
        po = path_output(self.curve, yl, ydot, guess)
        (j00, j01, j02), (j10, j11, j12), (j20, j21, j22) = j
        cj, b = [], []
        for (c0, c1, c2), quad in zip((po.grad_pi, po.ds[0], po.ds[1]), (po.pi_quad, *po.s_quad)):
            cj.append([c0 * j00 + c1 * j10 + c2 * j20, c0 * j01 + c1 * j11 + c2 * j21, c0 * j02 + c1 * j12 + c2 * j22])
            b.append(c0 * ax + c1 * ay + c2 * az + quad)
        q1, q2, q3 = q[1], q[2], q[3]
        zeta = (float(q1 + q2 + q3) - self._pitch, v1 + v2 + v3)
        xi = (po.s[0], po.s[1], po.s_dot[0], po.s_dot[1])
        return ArmPath(po.proj.s, po.pi_dot, xi, zeta, po.proj.distance, cj, b, po.proj.lam, yl)

    def _path_at_n(self, q: np.ndarray, v: np.ndarray, guess: float | None) -> ArmPath:
        """path_at for any arm: cj = C J over all n joints, zeta of every artificial output."""
        ql, vl = q.tolist(), v.tolist()
        yl, rows, (ax, ay, az) = self.kin.output_lists(ql, vl)
        n = len(vl)
        r0, r1, r2 = rows
        ydot = [0.0, 0.0, 0.0]
        for k in range(n):
            vk = vl[k]
            ydot[0] += r0[k] * vk
            ydot[1] += r1[k] * vk
            ydot[2] += r2[k] * vk
        po = path_output(self.curve, yl, ydot, guess)
        cj, b = [], []
        for (c0, c1, c2), quad in zip((po.grad_pi, po.ds[0], po.ds[1]), (po.pi_quad, *po.s_quad)):
            cj.append([c0 * r0[k] + c1 * r1[k] + c2 * r2[k] for k in range(n)])
            b.append(c0 * ax + c1 * ay + c2 * az + quad)
        phi, rate = [], []
        for i, row in enumerate(self._rows):
            x = -self.redundancy.reference[i]
            dx = 0.0
            for k in range(n):
                x += row[k] * ql[k]
                dx += row[k] * vl[k]
            phi.append(x)
            rate.append(dx)
        xi = (po.s[0], po.s[1], po.s_dot[0], po.s_dot[1])
        return ArmPath(po.proj.s, po.pi_dot, xi, (*phi, *rate), po.proj.distance, cj, b, po.proj.lam, yl)

    def _accel_n(self, p: ArmPath, w: list[float]) -> list[float]:
        """The joint accelerations of `accel` for any arm: A qddot = (w, K_zeta zeta) through P and Z."""
        z1, z2 = self.gains.zeta
        zeta, pm, zb = p.zeta, self._p, self._z
        m = len(zeta) // 2
        n = len(pm)
        r = [z1 * zeta[k] + z2 * zeta[m + k] for k in range(m)]
        qp = []
        for i in range(n):
            row = pm[i]
            x = 0.0
            for k in range(m):
                x += row[k] * r[k]
            qp.append(x)
        mat, rhs = [], []
        for a in range(3):
            cj = p.cj[a]
            c0 = c1 = c2 = 0.0
            d = w[a]
            for i in range(n):
                ci, zi = cj[i], zb[i]
                c0 += ci * zi[0]
                c1 += ci * zi[1]
                c2 += ci * zi[2]
                d -= ci * qp[i]
            mat.append([c0, c1, c2])
            rhs.append(d)
        y0, y1, y2 = _solve3(mat, rhs)
        return [qp[i] + zb[i][0] * y0 + zb[i][1] * y1 + zb[i][2] * y2 for i in range(n)]

    def command(
        self,
        p: ArmPath,
        q: np.ndarray,
        v: np.ndarray,
        v_par: float,
        stamp_ns: int | None = None,
        applied: np.ndarray | None = None,
    ) -> np.ndarray:
        """Joint torques [N m] giving d^2(eta1)/dt^2 = v_par and the linear transversal loops of (7).
        With the observer: minus its estimate, updated by the state's stamp [ns] and the torque the plant
        reports it applied over the last period (`applied`; None: the one this controller commanded)."""
        return self._observed(self.dyn.inverse(q, v, self.accel(p, v_par)), q, v, stamp_ns, applied)

    def command_ahead(
        self,
        p: ArmPath,
        q: np.ndarray,
        v: np.ndarray,
        v_par: float,
        v_ahead: float,
        ahead: float,
        stamp_ns: int | None = None,
        applied: np.ndarray | None = None,
    ) -> np.ndarray:
        """The torques of `command` evaluated at the state predicted `ahead` [s] past (q, qdot) on the nominal
        model with the joint accelerations the law gives now (docs/sampled-data.md), for the tangential
        command `v_ahead` of that moment; the observer's estimate as in `command`."""
        qdd = self.accel(p, v_par)
        qa = q + ahead * (v + 0.5 * ahead * qdd)
        va = v + ahead * qdd
        pa = self.path_at(qa, va, p.lam)
        return self._observed(self.dyn.inverse(qa, va, self.accel(pa, v_ahead)), q, v, stamp_ns, applied)

    def command_extrapolated(
        self,
        p: ArmPath,
        q: np.ndarray,
        v: np.ndarray,
        v_par: float,
        factor: float,
        stamp_ns: int | None = None,
        applied: np.ndarray | None = None,
    ) -> np.ndarray:
        """The nominal torques of `command` plus `factor` times their change since the last call's (0, or no
        last call: those torques, held; docs/sampled-data.md); the observer's estimate as in `command`."""
        tau = self.dyn.inverse(q, v, self.accel(p, v_par))
        last = self.last_torque
        self.last_torque = tau
        out = tau + factor * (tau - last) if factor > 0.0 and last is not None else tau
        return self._observed(out, q, v, stamp_ns, applied)

    def _observed(
        self, tau: np.ndarray, q: np.ndarray, v: np.ndarray, stamp_ns: int | None, applied: np.ndarray | None
    ) -> np.ndarray:
        obs = self.observer
        if obs is None or stamp_ns is None:
            return tau
        tau = tau - obs.update(stamp_ns, q, v, applied)
        obs.commanded(tau)
        return tau

    def accel(self, p: ArmPath, v_par: float) -> np.ndarray:
        """The joint accelerations [rad/s^2] of (7): d^2(eta1)/dt^2 = v_par, the linear transversal loops."""
        k1, k2 = self.gains.transversal
        z1, z2 = self.gains.zeta
        s1, s2, ds1, ds2 = p.xi
        b0, b1, b2 = p.b
        w = [v_par - b0, k1 * s1 + k2 * ds1 - b1, k1 * s2 + k2 * ds2 - b2]
        if not self.paper:
            return np.array(self._accel_n(p, w))
        x = _solve3(p.cj, w)
        qdd4 = z1 * p.zeta[0] + z2 * p.zeta[1] - x[1] - x[2]
        return np.array([x[0], x[1], x[2], qdd4])
