"""The simulated robots of a plant session, one per member: a unicycle (1) or an arm (2), each with the
command it holds, its saturation to the robot's limits (safety.py) and its safe input (the unicycle brakes to
rest, the arm holds its pose)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..robots.arm.model import ArmModel
from ..robots.arm.plant import ArmPlant
from ..robots.safety import ArmHold, brake_unicycle, saturate_efforts, saturate_unicycle
from ..robots.unicycle.model import UnicycleInput, UnicycleState, unicycle_step
from .robots import ArmState


class UnicycleBody:
    """A dynamic unicycle: its state x (1) and the input it holds."""

    kind = "unicycle"
    safe_status = "braking to rest"  # its safe input, in the status ...
    safe_action = "braking to rest"  # ... and in the log

    def __init__(self, name: str, x: UnicycleState) -> None:
        self.name, self.x = name, x
        self.cmd: UnicycleInput | None = None

    def command_u(self, u1: float, u2: float) -> int:
        """Hold (u1 [m/s^2], u2 [rad/s]) within the limits; 1 if it was clipped."""
        u1, u2, clipped = saturate_unicycle(u1, u2)
        self.cmd = UnicycleInput(u1, u2)
        return int(clipped)

    def command(self, value: Any) -> int:
        return self.command_u(float(value.u1), float(value.u2))

    def has_command(self) -> bool:
        return self.cmd is not None

    def advance(self, safe: bool, dt: float, substeps: int) -> bool:
        """One period [s] with the held input, or the safe one; True if the safe one was applied."""
        u = self.cmd
        fallback = safe or u is None
        if u is None or safe:
            u = UnicycleInput(*brake_unicycle(float(self.x[3])))
        self.x = unicycle_step(self.x, u, dt, substeps)
        return fallback

    def release(self) -> None:
        pass

    def sensed(self) -> UnicycleState:
        return self.x

    def turn_rate(self) -> float:
        """The turn rate u2 [rad/s] commanded (the odometry's twist)."""
        return float(self.cmd.u2) if self.cmd is not None else 0.0

    def finite(self) -> bool:
        return all(math.isfinite(v) for v in self.x)


class ArmBody:
    """A serial arm: its plant (the model with its errors), the torque it holds and the torque it applied
    over the last period (None before the first)."""

    kind = "manipulator"
    safe_status = "holding its pose"
    safe_action = "holding its pose (gravity compensation and damping)"

    def __init__(self, name: str, plant: ArmPlant, nominal: ArmModel) -> None:
        self.name, self.plant = name, plant
        self.joint_names = nominal.joint_names
        self.hold = ArmHold(nominal)
        self.effort_limit = nominal.effort_limit
        self._limits: list[float] = nominal.effort_limit.tolist()
        self.cmd: np.ndarray | None = None
        self.applied: np.ndarray | None = None

    def command(self, tau: np.ndarray) -> int:
        """Hold the torque `tau` [N m] within the effort limits; 1 if it was clipped."""
        if all(-m <= t <= m for t, m in zip(tau.tolist(), self._limits)):
            self.cmd = tau
            return 0
        self.cmd, _ = saturate_efforts(tau, self.effort_limit)
        return 1

    def has_command(self) -> bool:
        return self.cmd is not None

    def advance(self, safe: bool, dt: float, substeps: int) -> bool:
        tau = self.cmd
        fallback = safe or tau is None
        if tau is None or safe:
            tau = self.hold.torque(self.plant.q, self.plant.v)
        self.plant.step(tau, dt, substeps)
        self.applied = tau.copy()
        return fallback

    def release(self) -> None:
        self.hold.release()

    def sensed(self) -> ArmState:
        return ArmState(self.plant.q, self.plant.v, self.applied)

    def turn_rate(self) -> float:
        return 0.0

    def finite(self) -> bool:
        p = self.plant
        parts = [p.q.tolist(), p.v.tolist(), [] if self.applied is None else self.applied.tolist()]
        return all(math.isfinite(v) for part in parts for v in part)


Body = UnicycleBody | ArmBody
