"""The dynamic unicycle (1): state x_a = (x1, x2, x3, x4) = (position [m], heading [rad], speed [m/s]),
inputs u1 = d(x4)/dt [m/s^2], u2 = d(x3)/dt [rad/s], output y_a = (x1, x2)."""

from __future__ import annotations

import math
from typing import NamedTuple


class UnicycleState(NamedTuple):
    """x_a of (1)."""

    x1: float
    x2: float
    x3: float
    x4: float


class UnicycleInput(NamedTuple):
    """u_a of (1): u1 = acceleration [m/s^2], u2 = turn rate [rad/s]."""

    u1: float
    u2: float


def unicycle_rhs(x: UnicycleState, u: UnicycleInput) -> UnicycleState:
    """dx/dt = f(x) + g1 u1 + g2 u2 of (1)."""
    return UnicycleState(x.x4 * math.cos(x.x3), x.x4 * math.sin(x.x3), u.u2, u.u1)


def unicycle_step(x: UnicycleState, u: UnicycleInput, dt: float, substeps: int) -> UnicycleState:
    """Integrate (1) over dt with u held constant (zero-order hold): `substeps` classical RK4 steps."""
    h = dt / substeps
    x1, x2, x3, x4 = x
    u1, u2 = u
    for _ in range(substeps):
        # Heading and speed are linear in time under constant u; only the position needs RK4.
        th_m, v_m = x3 + 0.5 * h * u2, x4 + 0.5 * h * u1
        th_e, v_e = x3 + h * u2, x4 + h * u1
        k1x, k1y = x4 * math.cos(x3), x4 * math.sin(x3)
        kmx, kmy = v_m * math.cos(th_m), v_m * math.sin(th_m)  # stages 2 and 3 coincide
        k4x, k4y = v_e * math.cos(th_e), v_e * math.sin(th_e)
        x1 += h / 6.0 * (k1x + 4.0 * kmx + k4x)
        x2 += h / 6.0 * (k1y + 4.0 * kmy + k4y)
        x3, x4 = th_e, v_e
    return UnicycleState(x1, x2, x3, x4)
