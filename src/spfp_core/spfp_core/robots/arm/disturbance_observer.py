"""Beyond the paper: a joint-space disturbance observer that removes the model-uncertainty residual.

The paper's arm controller realizes the accelerations of (7) through the nominal model,
tau = M qddot + C qdot + G + D qdot (control.py). A plant whose inertias, damping and masses differ
(the paper's +-1 % / +-0.5 %) answers with other accelerations, which the transversal and tangential loops
see as a disturbance: the +-2 mm/s of e_v in Section VII. Write the plant as the nominal model plus a lumped
torque d (the mismatch, referred to the input):

    M(q) qddot + C(q, qdot) qdot + G(q) + D qdot = tau + d.

Over one control period the plant held the torque tau_{k-1} (zero-order hold) and went from
(q_{k-1}, v_{k-1}) to (q_k, v_k), so with the midpoint q_m, v_m and the mean acceleration (v_k - v_{k-1}) / h,

    d_k = M(q_m) (v_k - v_{k-1}) / h + C(q_m, v_m) v_m + G(q_m) + D v_m - tau_{k-1}      (one RNEA call)

is a measurement of d (exact to O(h^2) for the nominal plant, where d = 0). A first-order low-pass at the
observer bandwidth w gives d_hat, and the command becomes tau_k = tau_(7) - d_hat: the plant then behaves as
the nominal model up to the filter's lag, and the paper's analysis (path invariance, the loops of (7) and
(19)) applies unchanged. Nothing is assumed about the structure of the mismatch (unlike adaptive terms),
and no integrator winds up along the path (unlike integral action on e_v, which would act on one channel).

The estimate is clamped to a fraction of the actuators' effort limits. Two states that are not one control
period apart (a lost message, a paused plant) give no measurement, and the estimate is kept (the mismatch
changes slowly); time going back (a restarted plant) resets it to zero. It uses the torque the plant
reports it applied (JointState.effort) where there is one, so that a late or saturated command is not
mistaken for a disturbance.
"""

from __future__ import annotations

import math

import numpy as np

from ...errors import ConfigError
from .model import ArmDynamics, ArmModel

DEFAULT_BANDWIDTH = 100.0  # [rad/s] (16 Hz): the paper's worst uncertainty corner then shows < 20 % in e_v
MAX_FRACTION = 0.2  # |d_hat_i| <= 0.2 * effort limit_i: the paper's mismatch needs < 1 % of it


class DisturbanceObserver:
    """d_hat of the lumped input disturbance [N m]; `update` once per control step, before the command."""

    def __init__(self, arm: ArmModel, bandwidth: float, period: float) -> None:
        if not (bandwidth > 0 and math.isfinite(bandwidth)):
            raise ConfigError("manipulator.gains.observer_bandwidth", f"must be > 0 rad/s, got {bandwidth}")
        if bandwidth * period > 1.0:
            raise ConfigError(
                "manipulator.gains.observer_bandwidth",
                f"{bandwidth} rad/s is above 1 / control period ({1.0 / period:.0f} rad/s): the filter would ring",
            )
        self.dyn = ArmDynamics(arm)
        self.bound = MAX_FRACTION * np.asarray(arm.effort_limit, dtype=float)
        self.bandwidth, self.period = bandwidth, period
        self.alpha = 1.0 - math.exp(-bandwidth * period)
        self.d_hat = np.zeros(arm.n)
        self._prev: tuple[int, np.ndarray, np.ndarray, np.ndarray] | None = None
        self.restarts = 0

    def reset(self) -> None:
        self.d_hat = np.zeros(self.d_hat.size)
        self._prev = None

    def update(self, stamp_ns: int, q: np.ndarray, v: np.ndarray, applied: np.ndarray | None) -> np.ndarray:
        """d_hat after the state (q, v) at stamp_ns; `applied` is the torque the plant held since the previous
        state (None: the one `commanded` last)."""
        prev = self._prev
        if prev is not None:
            t0, q0, v0, tau0 = prev
            h = (stamp_ns - t0) * 1e-9
            if h < 0.0:  # time went back: another run of the plant, another mismatch
                self.restarts += 1
                self.d_hat = np.zeros(self.d_hat.size)
            elif abs(h - self.period) > 1e-3 * self.period:
                self.restarts += 1  # not one period apart: no measurement, start again from this state
            else:
                tau = tau0 if applied is None else applied
                qm, vm = 0.5 * (q + q0), 0.5 * (v + v0)
                meas = self.dyn.inverse(qm, vm, (v - v0) / h) - tau
                if np.all(np.isfinite(meas)):
                    self.d_hat = np.clip(self.d_hat + self.alpha * (meas - self.d_hat), -self.bound, self.bound)
        self._prev = (
            stamp_ns,
            q.copy(),
            v.copy(),
            self._prev[3] if self._prev is not None else np.zeros(self.d_hat.size),
        )
        return self.d_hat

    def commanded(self, tau: np.ndarray) -> None:
        """The torque sent for the period that starts at the last state."""
        if self._prev is not None:
            self._prev = (*self._prev[:3], np.array(tau, dtype=float))
