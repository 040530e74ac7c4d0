"""Plants for simulation: the arm (2) integrated with classical RK4 at a step finer than the control
period, input held constant over the period (zero-order hold). The unicycle's integrator is in unicycle.py.
The plant's model may differ from the controller's (uncertainty, robots.arm.model.ArmModel.with_uncertainty).
With the C extension built (SPFP_COMPILE=1), the same RK4 runs in C on the same model (serial_chain.py,
_serial_aba.c); otherwise, and for models it does not cover, Pinocchio evaluates the dynamics."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .model import ArmModel
from .serial_chain import serial_chain


class ArmPlant:
    """State (q [rad], qdot [rad/s]) of the arm; `step` integrates (2) under a constant torque.

    RK4 on x = (q, v), x' = (v, a(q, v)), a = aba(q, v, tau - D v):
        a1 = a(q, v),                 v2 = v + h/2 a1
        a2 = a(q + h/2 v, v2),        v3 = v + h/2 a2
        a3 = a(q + h/2 v2, v3),       v4 = v + h a3
        a4 = a(q + h v3, v4)
        q+ = q + h/6 (v + 2 v2 + 2 v3 + v4),  v+ = v + h/6 (a1 + 2 a2 + 2 a3 + a4).
    For 4 joints the vectors are unrolled into floats: numpy's per-operation cost on 4 elements would triple
    the time of a step (Pinocchio's aba itself is about 1.5 us); other arms run on numpy vectors.
    """

    def __init__(self, arm: ArmModel, q: np.ndarray, v: np.ndarray) -> None:
        self.arm = arm
        self.data = arm.model.createData()
        self.q = np.array(q, dtype=float)
        self.v = np.array(v, dtype=float)
        self.chain = serial_chain(arm)  # None: Pinocchio's aba below

    def acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """qddot = M^-1 (tau - C v - G - D v) of the plant's own model [rad/s^2]."""
        return pin.aba(self.arm.model, self.data, q, v, tau - self.arm.damping * v).copy()

    def step(self, tau: np.ndarray, dt: float, substeps: int) -> None:
        """Advance by dt [s] with `substeps` RK4 steps."""
        if self.chain is not None:
            x = self.chain.rk4(self.q.tolist(), self.v.tolist(), tau.tolist(), dt, substeps)
            n = len(x) // 2
            self.q = np.array(x[:n])
            self.v = np.array(x[n:])
            return
        if self.q.size != 4:
            self._step_n(tau, dt, substeps)
            return
        model, data, aba, arr = self.arm.model, self.data, pin.aba, np.array
        d0, d1, d2, d3 = self.arm.damping.tolist()
        t0, t1, t2, t3 = tau.tolist()
        q0, q1, q2, q3 = self.q.tolist()
        w0, w1, w2, w3 = self.v.tolist()
        h = dt / substeps
        hh, h6 = 0.5 * h, h / 6.0
        for _ in range(substeps):
            a = aba(model, data, arr((q0, q1, q2, q3)), arr((w0, w1, w2, w3)),
                    arr((t0 - d0 * w0, t1 - d1 * w1, t2 - d2 * w2, t3 - d3 * w3))).tolist()  # fmt: skip
            b0, b1, b2, b3 = w0 + hh * a[0], w1 + hh * a[1], w2 + hh * a[2], w3 + hh * a[3]
            b = aba(model, data, arr((q0 + hh * w0, q1 + hh * w1, q2 + hh * w2, q3 + hh * w3)), arr((b0, b1, b2, b3)),
                    arr((t0 - d0 * b0, t1 - d1 * b1, t2 - d2 * b2, t3 - d3 * b3))).tolist()  # fmt: skip
            c0, c1, c2, c3 = w0 + hh * b[0], w1 + hh * b[1], w2 + hh * b[2], w3 + hh * b[3]
            c = aba(model, data, arr((q0 + hh * b0, q1 + hh * b1, q2 + hh * b2, q3 + hh * b3)), arr((c0, c1, c2, c3)),
                    arr((t0 - d0 * c0, t1 - d1 * c1, t2 - d2 * c2, t3 - d3 * c3))).tolist()  # fmt: skip
            e0, e1, e2, e3 = w0 + h * c[0], w1 + h * c[1], w2 + h * c[2], w3 + h * c[3]
            f = aba(model, data, arr((q0 + h * c0, q1 + h * c1, q2 + h * c2, q3 + h * c3)), arr((e0, e1, e2, e3)),
                    arr((t0 - d0 * e0, t1 - d1 * e1, t2 - d2 * e2, t3 - d3 * e3))).tolist()  # fmt: skip
            q0 += h6 * (w0 + 2.0 * (b0 + c0) + e0)
            q1 += h6 * (w1 + 2.0 * (b1 + c1) + e1)
            q2 += h6 * (w2 + 2.0 * (b2 + c2) + e2)
            q3 += h6 * (w3 + 2.0 * (b3 + c3) + e3)
            w0 += h6 * (a[0] + 2.0 * (b[0] + c[0]) + f[0])
            w1 += h6 * (a[1] + 2.0 * (b[1] + c[1]) + f[1])
            w2 += h6 * (a[2] + 2.0 * (b[2] + c[2]) + f[2])
            w3 += h6 * (a[3] + 2.0 * (b[3] + c[3]) + f[3])
        self.q = arr((q0, q1, q2, q3))
        self.v = arr((w0, w1, w2, w3))

    def _step_n(self, tau: np.ndarray, dt: float, substeps: int) -> None:
        """The RK4 of the class docstring for any number of joints, on numpy vectors."""
        h = dt / substeps
        q, v, acc = self.q.copy(), self.v.copy(), self.acceleration
        for _ in range(substeps):
            a1 = acc(q, v, tau)
            v2 = v + 0.5 * h * a1
            a2 = acc(q + 0.5 * h * v, v2, tau)
            v3 = v + 0.5 * h * a2
            a3 = acc(q + 0.5 * h * v2, v3, tau)
            v4 = v + h * a3
            a4 = acc(q + h * v3, v4, tau)
            q = q + h / 6.0 * (v + 2.0 * (v2 + v3) + v4)
            v = v + h / 6.0 * (a1 + 2.0 * (a2 + a3) + a4)
        self.q, self.v = q, v
