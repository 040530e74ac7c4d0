"""Tangential (synchronization) control of Section VI: (19) with the velocity-profile law (23)-(26) for
position constraints, and (27) for velocity constraints.

Both controllers evaluate the same law on the same (eta^a, eta^b) (Assumption 2) and each applies its own
component, so no leader is needed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ControlError
from ..records import record_eq, record_repr
from .constraints import Constraint


@dataclass(frozen=True)
class VelocityProfile:
    """v(t) = mean + amplitude cos(2 pi t / period) [m/s] (Section VII: 0.05 + 0.025 cos(2 pi t / 10))."""

    mean: float = 0.05
    amplitude: float = 0.025
    period: float = 10.0

    def value(self, t: float) -> tuple[float, float]:
        """(v(t) [m/s], dv/dt [m/s^2])."""
        w = 2.0 * math.pi / self.period
        return self.mean + self.amplitude * math.cos(w * t), -self.amplitude * w * math.sin(w * t)


@dataclass(frozen=True)
class SyncGains:
    """K_e = (k_e1 [1/s^2], k_e2 [1/s]) of (19), K_v [1/s] of (26), (K_a^v, K_b^v) [1/s] of (27), and the
    bound on the tangential commands (our addition, `bound_commands`) [m/s^2]."""

    ke: tuple[float, float] = (-10.0, -6.0)
    kv: float = -7.0
    kvel: tuple[float, float] = (-5.0, -5.0)
    max_accel: float = 1.0


SYNCOUTPUT_FIELDS = ("va", "vb", "g", "e1", "e2", "e_v", "v_ref", "grad_norm", "scale")


class SyncOutput:
    """Tangential commands (v_a, v_b) [m/s^2] and the status: G, e = (e1, e2), e_v (24) [m/s],
    v(t) [m/s], |dG|, and the factor `bound_commands` scaled (v_a, v_b) by (1: not bounded)."""

    __slots__ = ("e1", "e2", "e_v", "g", "grad_norm", "scale", "v_ref", "va", "vb")

    def __init__(
        self,
        va: float,
        vb: float,
        g: float,
        e1: float,
        e2: float,
        e_v: float,
        v_ref: float,
        grad_norm: float,
        scale: float = 1.0,
    ) -> None:
        self.va = va
        self.vb = vb
        self.g = g
        self.e1 = e1
        self.e2 = e2
        self.e_v = e_v
        self.v_ref = v_ref
        self.grad_norm = grad_norm
        self.scale = scale

    def __repr__(self) -> str:
        return record_repr(self, SYNCOUTPUT_FIELDS)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, SyncOutput) and record_eq(self, other, SYNCOUTPUT_FIELDS)


def position_sync(
    c: Constraint, eta_a: tuple[float, float], eta_b: tuple[float, float], v: float, vdot: float, gains: SyncGains
) -> SyncOutput:
    """(19) with v_s of (26).

    e = (G, <grad G, eta2>); N = R_{pi/2} grad G; e_v = <N, eta2> / |dG| - v (24);
    v_s = |dG| (vdot - Q) + K_v |dG| e_v with Q = <((1/|dG|) dN + N (x) d(1/|dG|)) eta2, eta2> (25)-(26);
    [v_a, v_b] = grad G (-eta2^T Hess G eta2 + K_e e) / |dG|^2 + N v_s / |dG|^2 (19).
    Closed loop on (15): e'' = K_e1 e + K_e2 e' (20, corrected) and e_v' = K_v e_v.
    """
    a1, a2 = eta_a
    b1, b2 = eta_b
    j = c.evaluate(a1, b1)
    n2 = j.ga * j.ga + j.gb * j.gb
    if n2 < 1e-24 or not math.isfinite(n2):
        raise ControlError(f"(19) undefined: dG = ({j.ga:.3g}, {j.gb:.3g}) vanishes at eta1 = ({a1:.6g}, {b1:.6g})")
    nrm = math.sqrt(n2)
    e1 = j.g
    e2 = j.ga * a2 + j.gb * b2
    # H eta2 and the quadratic form eta2^T H eta2
    ha = j.gaa * a2 + j.gab * b2
    hb = j.gab * a2 + j.gbb * b2
    quad = a2 * ha + b2 * hb
    na, nb = -j.gb, j.ga  # N = R_{pi/2} grad G
    n_eta = na * a2 + nb * b2
    e_v = n_eta / nrm - v
    # dN eta2 = R_{pi/2} H eta2 = (-hb, ha); d(1/|dG|) eta2 = -<grad G, H eta2> / |dG|^3
    q = ((-hb) * a2 + ha * b2) / nrm - n_eta * (j.ga * ha + j.gb * hb) / (nrm * n2)
    v_s = nrm * (vdot - q) + gains.kv * nrm * e_v
    w = -quad + gains.ke[0] * e1 + gains.ke[1] * e2
    return SyncOutput((j.ga * w + na * v_s) / n2, (j.gb * w + nb * v_s) / n2, j.g, e1, e2, e_v, v, nrm)


def follower_sync(
    c: Constraint,
    eta_a: tuple[float, float],
    eta_b: tuple[float, float],
    v: float,
    gains: SyncGains,
    accel_a: float = 0.0,
) -> SyncOutput:
    """The arm synchronizes alone to a unicycle whose tangential motion (19) does not command (our
    addition): while the unicycle runs its start-up law, and for a unicycle played from a bag.

    Solving the e-dynamics of Section VI for v_b alone, v_b = (K_e e - eta2^T Hess G eta2 - G_a a_a) / G_b,
    gives e'' = K_e1 e + K_e2 e' (20) whatever the unicycle does, a_a = d(eta2_a)/dt its acceleration along
    its path [m/s^2] (during the start-up 0: the arm does not know it, and the error it leaves vanishes with
    the start-up). Falls back to (19)'s split where G_b is small.
    """
    a1, a2 = eta_a
    b1, b2 = eta_b
    j = c.evaluate(a1, b1)
    nrm = math.hypot(j.ga, j.gb)
    if abs(j.gb) < 0.1 * nrm or nrm < 1e-12:
        return position_sync(c, eta_a, eta_b, v, 0.0, gains)
    e2 = j.ga * a2 + j.gb * b2
    quad = a2 * (j.gaa * a2 + j.gab * b2) + b2 * (j.gab * a2 + j.gbb * b2)
    vb = (gains.ke[0] * j.g + gains.ke[1] * e2 - quad - j.ga * accel_a) / j.gb
    e_v = (-j.gb * a2 + j.ga * b2) / nrm - v
    return SyncOutput(0.0, vb, j.g, j.g, e2, e_v, v, nrm)


def velocity_sync(
    c: Constraint, eta_a: tuple[float, float], eta_b: tuple[float, float], gains: SyncGains
) -> SyncOutput:
    """(27): v_a = K_a^v dG/d(eta2_a) G, v_b = K_b^v dG/d(eta2_b) G; then dG/dt = (K_a^v G_a^2 + K_b^v G_b^2) G."""
    j = c.evaluate(eta_a[1], eta_b[1])
    va = gains.kvel[0] * j.ga * j.g
    vb = gains.kvel[1] * j.gb * j.g
    return SyncOutput(va, vb, j.g, j.g, j.ga * va + j.gb * vb, 0.0, 0.0, math.hypot(j.ga, j.gb))


def tangential_commands(
    c: Constraint,
    eta_a: tuple[float, float],
    eta_b: tuple[float, float],
    t: float,
    profile: VelocityProfile,
    gains: SyncGains,
    unicycle_starting: bool = False,
    unicycle_accel: float = 0.0,
) -> SyncOutput:
    """Dispatch on the constraint's domain: (19)+(26) for position constraints, (27) for velocity ones;
    `follower_sync` (with the unicycle's acceleration `unicycle_accel` [m/s^2]) while the unicycle's motion
    is not commanded by (19): `unicycle_starting`, its start-up law or a unicycle played from a bag."""
    if c.domain == "velocity":
        return bound_commands(velocity_sync(c, eta_a, eta_b, gains), gains.max_accel)
    v, vdot = profile.value(t)
    if unicycle_starting:
        return bound_commands(follower_sync(c, eta_a, eta_b, v, gains, unicycle_accel), gains.max_accel)
    return bound_commands(position_sync(c, eta_a, eta_b, v, vdot, gains), gains.max_accel)


def bound_commands(so: SyncOutput, max_accel: float) -> SyncOutput:
    """Our addition to (19) and (27): (v_a, v_b) scaled down, its direction kept, so that neither exceeds
    `max_accel` [m/s^2].

    (19) divides by |dG|^2, and every smooth G on the torus of (eta1_a, eta1_b) has critical points (its
    maximum and minimum at least, where dG = 0; for (16) and (17) wherever G = +-1). The paper needs dG != 0
    only on G^-1(0), but a constraint switched on at an arbitrary moment (Remark VI.4) can find the team near
    a critical point: a switch from (17) to (16) at t = 12.77-12.78 s of the paper scenario asks for 380 to
    3e5 m/s^2. No actuator gives that: the plant clips the efforts, the transversal loop is no longer
    exact, and the robots leave their paths (the arm by 3 mm on its effort limits, the unicycle by 5 cm, out
    of its projection tube). Bounded, the transversal loop keeps each path invariant and the team still
    converges onto G^-1(0) (docs/architecture.md, "What the paper leaves open"). The paper's scenario asks for at most
    0.26 m/s^2, so the default bound (1 m/s^2: half the unicycle's u1 limit, leaving room for the
    transversal terms of u1) never acts there. A non-finite pair is passed on unchanged (the controllers
    refuse to publish it)."""
    va, vb = so.va, so.vb
    if not (abs(va) > max_accel or abs(vb) > max_accel) or not (math.isfinite(va) and math.isfinite(vb)):
        return so
    k = max_accel / max(abs(va), abs(vb))
    return SyncOutput(va * k, vb * k, so.g, so.e1, so.e2, so.e_v, so.v_ref, so.grad_norm, k)
