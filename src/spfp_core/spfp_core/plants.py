"""Plants for simulation: the arm (2) integrated with classical RK4 at a step finer than the control
period, input held constant over the period (zero-order hold). The unicycle's integrator is in unicycle.py.
The plant's model may differ from the controller's (uncertainty, arm_model.ArmModel.with_uncertainty)."""

from __future__ import annotations

import numpy as np

from .arm_model import ArmDynamics, ArmModel


class ArmPlant:
    """State (q [rad], qdot [rad/s]) of the arm; `step` integrates (2) under a constant torque."""

    def __init__(self, arm: ArmModel, q: np.ndarray, v: np.ndarray) -> None:
        self.dyn = ArmDynamics(arm)
        self.q = np.array(q, dtype=float)
        self.v = np.array(v, dtype=float)

    def step(self, tau: np.ndarray, dt: float, substeps: int) -> None:
        """Advance by dt [s] with `substeps` RK4 steps."""
        f = self.dyn.forward
        h = dt / substeps
        q, v = self.q, self.v
        for _ in range(substeps):
            a1 = f(q, v, tau)
            v2 = v + 0.5 * h * a1
            a2 = f(q + 0.5 * h * v, v2, tau)
            v3 = v + 0.5 * h * a2
            a3 = f(q + 0.5 * h * v2, v3, tau)
            v4 = v + h * a3
            a4 = f(q + h * v3, v4, tau)
            q = q + (h / 6.0) * (v + 2.0 * (v2 + v3) + v4)
            v = v + (h / 6.0) * (a1 + 2.0 * (a2 + a3) + a4)
        self.q, self.v = q, v
