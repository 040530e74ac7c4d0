"""Actuator limits and the safe inputs a plant applies when its command is missing (docs/faults.md).

- Limits: the unicycle's u1 and u2 are clipped to UNICYCLE_LIMITS, each arm joint's effort to the URDF's
  <limit effort=...>. The paper scenario stays far inside them (|u1| <= 0.14 m/s^2, |u2| <= 2.3 rad/s,
  |tau| <= 6.4 N m against 20-60 N m), so clipping never changes its results.
- Safe inputs (a command older than the plant's timeout, or none yet): the unicycle brakes to rest,
  u1 = -k x4 (clipped to UNICYCLE_BRAKE [m/s^2]) with u2 = 0; the arm holds the pose it had when the
  command went missing, tau = G(q) + K_p (q_hold - q) - K_d qdot with the nominal model's gravity: a brake,
  never the last command forever, never an arm falling under gravity.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from .arm.model import ArmModel

UNICYCLE_LIMITS = (2.0, 2.0 * math.pi)  # |u1| [m/s^2], |u2| [rad/s]
UNICYCLE_BRAKE = (2.0, 0.5)  # gain k [1/s], deceleration bound [m/s^2]
ARM_HOLD_GAINS = (20.0, 5.0)  # K_p [N m/rad], K_d [N m s/rad]


def saturate_unicycle(u1: float, u2: float) -> tuple[float, float, bool]:
    """(u1, u2) clipped to UNICYCLE_LIMITS, and whether anything was clipped."""
    a, w = UNICYCLE_LIMITS
    c1, c2 = min(max(u1, -a), a), min(max(u2, -w), w)
    return c1, c2, (c1 != u1 or c2 != u2)


def saturate_efforts(tau: np.ndarray, limits: np.ndarray) -> tuple[np.ndarray, bool]:
    """Efforts clipped to +-limits [N m], and whether anything was clipped (on floats: numpy's clip costs
    several microseconds for 4 values, on the lockstep critical path)."""
    raw, lim = tau.tolist(), limits.tolist()
    if len(raw) != len(lim):
        raise ValueError(f"{len(raw)} efforts for {len(lim)} limits")
    out = [min(max(t, -m), m) for t, m in zip(raw, lim)]
    return np.array(out, dtype=float), any(o != t for o, t in zip(out, raw))  # a NaN counts as clipped


def brake_unicycle(x4: float) -> tuple[float, float]:
    """The unicycle's safe input: decelerate to rest along its heading (u2 = 0)."""
    k, a = UNICYCLE_BRAKE
    return min(max(-k * x4, -a), a), 0.0


class ArmHold:
    """The arm's safe input: hold a pose with gravity compensation and damping (nominal model)."""

    def __init__(self, arm: ArmModel, gains: tuple[float, float] = ARM_HOLD_GAINS) -> None:
        self.arm = arm
        self.data = arm.model.createData()
        self.kp, self.kd = gains
        self.q_hold: np.ndarray | None = None

    def engage(self, q: np.ndarray) -> None:
        """Hold the pose q from now on."""
        self.q_hold = np.array(q, dtype=float)

    def release(self) -> None:
        self.q_hold = None

    def torque(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        if self.q_hold is None:
            self.engage(q)
        g = pin.computeGeneralizedGravity(self.arm.model, self.data, q)
        tau = g + self.kp * (self.q_hold - q) - self.kd * v
        return saturate_efforts(tau, self.arm.effort_limit)[0]
