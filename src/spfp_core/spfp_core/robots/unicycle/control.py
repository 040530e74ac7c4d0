"""Path following control of the unicycle (1): normal form (6), transversal law (11), the singular region
M_delta with coordinates (8), feedback (9) and the bump-function law (13)-(14), and a start-up law.

Our implicit function is the signed lateral distance, s_a(y) = l of (8), so the coordinates are closed-form
in (eta1, l, theta) with kappa the signed curvature at eta1 and D = 1 - kappa l:

    eta2 = L_f pi = x4 cos(theta) / D,            xi = (l, L_f alpha) = (l, x4 sin(theta)),
    d(eta2)/dt = L_f^2 pi + cos(theta)/D u1 - x4 sin(theta)/D u2,
    L_f^2 pi   = x4 sin(theta) kappa eta2 / D + x4 cos(theta) (kappa' eta2 l + kappa x4 sin(theta)) / D^2,
    d(xi2)/dt  = sin(theta) u1 + x4 cos(theta) (u2 - kappa eta2).

The decoupling matrix has determinant x4 / D: Lemma III.2's singularity at x4 = 0.

Start-up (the paper's switching assumes the robot is near its path; ours starts at rest, off it): while
mode is STARTUP, u1 = k_v (v_s - x4) brings the speed to v_s and u2 = kappa eta2 + v_delta with law (13)
at gentle gains (K1s, K2s) steers onto the path; once |l| and |sin(theta)| are below the hand-over
thresholds and x4 > v_s / 2, the controller switches for good to the paper's scheme (Section V summary).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ...geometry.curve import ClosedCurve, WarmStart
from ...records import record_eq, record_repr
from .bump import bump, sinc
from .model import UnicycleInput, UnicycleState, unicycle_step

MODE_STARTUP = 0
MODE_NORMAL_FORM = 1
MODE_SINGULAR = 2

_HALF_PI = 0.5 * math.pi
_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class UnicycleGains:
    """Gains of the unicycle controller, SI units.

    transversal: K_a of (11), (k_xi1 [1/s^2], k_xi2 [1/s]); delta: radius of M_delta, a norm of
    (x4 [m/s], xi1 [m], xi2 [m/s]) (0.3 in the paper's mm units = 3e-4); k1 [1/m^2], k2 [1/m]: (14)
    (1 mm^-2 and sqrt(2) mm^-1 in the paper). Start-up: speed v_s [m/s], speed_gain k_v [1/s],
    startup_k1 [1/m^2], startup_k2 [1/m], handover_distance [m], handover_heading (|sin theta|).
    """

    transversal: tuple[float, float] = (-104.0, -20.0)
    delta: float = 3e-4
    k1: float = 1e6
    k2: float = 1000.0 * math.sqrt(2.0)
    startup_speed: float = 0.03
    startup_speed_gain: float = 2.0
    startup_k1: float = 2500.0
    startup_k2: float = 100.0
    handover_distance: float = 2e-4
    handover_heading: float = 0.01


UNICYCLEPATH_FIELDS = ("eta1", "eta2", "l", "theta", "xi2", "kappa", "dkappa", "d", "x4", "lam", "distance")


class UnicyclePath:
    """The unicycle in path coordinates (8) and normal form (6).

    eta1 [m], eta2 [m/s], l [m], theta [rad], xi = (l, x4 sin theta); kappa [1/m], dkappa [1/m^2] at eta1;
    d = 1 - kappa l; lam: raw curve parameter (warm start of the next projection); distance [m]; state: the
    unicycle state these are the coordinates of.
    """

    __slots__ = ("d", "distance", "dkappa", "eta1", "eta2", "kappa", "l", "lam", "state", "theta", "x4", "xi2")

    def __init__(
        self,
        eta1: float,
        eta2: float,
        l: float,
        theta: float,
        xi2: float,
        kappa: float,
        dkappa: float,
        d: float,
        x4: float,
        lam: float,
        distance: float,
        state: UnicycleState | None = None,
    ) -> None:
        self.state = state
        self.eta1 = eta1
        self.eta2 = eta2
        self.l = l
        self.theta = theta
        self.xi2 = xi2
        self.kappa = kappa
        self.dkappa = dkappa
        self.d = d
        self.x4 = x4
        self.lam = lam
        self.distance = distance

    def __repr__(self) -> str:
        return record_repr(self, UNICYCLEPATH_FIELDS)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, UnicyclePath) and record_eq(self, other, UNICYCLEPATH_FIELDS)


def unicycle_path_state(curve: ClosedCurve, x: UnicycleState, warm_lam: float | None = None) -> UnicyclePath:
    """Coordinates (8) of the unicycle state x relative to its curve."""
    pr = curve.project([x.x1, x.x2], warm_lam)
    t = pr.jet[1]
    kappa, dkappa = curve.curvature(pr.jet)
    l = -t[1] * pr.r[0] + t[0] * pr.r[1]  # <R_{pi/2} sigma', y - sigma>
    theta = math.remainder(x.x3 - math.atan2(t[1], t[0]), _TWO_PI)
    if theta == -math.pi:
        theta = math.pi  # arg maps to (-pi, pi]
    d = 1.0 - kappa * l
    c, s = math.cos(theta), math.sin(theta)
    return UnicyclePath(pr.s, x.x4 * c / d, l, theta, x.x4 * s, kappa, dkappa, d, x.x4, pr.lam, pr.distance, x)


def singular_law(p: UnicyclePath, k1: float, k2: float) -> float:
    """v_delta of (13) with the bump gains (14); the offset c = -1 of b1^pi gives -K1 near theta = pi."""
    th = p.theta
    b10 = bump(th, k1, _HALF_PI, 0.0)
    b1p = bump(th, k1, _HALF_PI, -1.0)
    b2 = bump(th, 2.0 * k2, _HALF_PI, -0.5)
    x4l = p.x4 * p.l
    return -b10 * x4l * sinc(th) - b1p * x4l * sinc((th % _TWO_PI) - math.pi) - b2 * abs(p.x4) * math.sin(th)


def _lf2_pi(p: UnicyclePath) -> float:
    s, c = math.sin(p.theta), math.cos(p.theta)
    return p.x4 * s * p.kappa * p.eta2 / p.d + p.x4 * c * (p.dkappa * p.eta2 * p.l + p.kappa * p.x4 * s) / (p.d * p.d)


def normal_form_input(p: UnicyclePath, v_par: float, v_tr: float) -> UnicycleInput:
    """Feedback linearization to (6): the input giving d(eta2)/dt = v_par and d(xi2)/dt = v_tr."""
    s, c = math.sin(p.theta), math.cos(p.theta)
    a = v_par - _lf2_pi(p)
    b = v_tr + p.x4 * c * p.kappa * p.eta2
    return UnicycleInput(p.d * c * a + s * b, (-p.d * s * a + c * b) / p.x4)


def singular_input(p: UnicyclePath, v_par: float, v_delta: float) -> UnicycleInput:
    """Feedback (9): d(eta2)/dt = v_par, d(theta)/dt = v_delta (defined while cos(theta) != 0)."""
    u2 = v_delta + p.kappa * p.eta2
    a = v_par - _lf2_pi(p)
    return UnicycleInput((p.d * a + p.x4 * math.sin(p.theta) * u2) / math.cos(p.theta), u2)


def in_singular_region(p: UnicyclePath, delta: float) -> bool:
    """x_a in M_delta = {||(x4, xi)|| < delta} (Section IV)."""
    return p.x4 * p.x4 + p.l * p.l + p.xi2 * p.xi2 < delta * delta


class UnicycleController:
    """u_a = k(x_a, v_par, memory): the paper's unicycle controller with our start-up law.

    Memory (explicit): `mode` (STARTUP until the hand-over, then NORMAL_FORM or SINGULAR by region), the
    warm start of the projection, and the last input with its mode (command_extrapolated).
    """

    def __init__(self, curve: ClosedCurve, gains: UnicycleGains) -> None:
        self.curve = curve
        self.gains = gains
        self.mode = MODE_STARTUP
        self.warm = WarmStart()
        self.last_input: UnicycleInput | None = None
        self.last_mode = MODE_STARTUP

    def observe(self, x: UnicycleState) -> UnicyclePath:
        """Path coordinates of the current state (updates the projection warm start)."""
        p = unicycle_path_state(self.curve, x, self.warm.guess())
        self.warm.update(p.lam)
        return p

    def command(self, p: UnicyclePath, v_par: float) -> UnicycleInput:
        """Input for this control period, given the tangential command v_par of (19)/(26)/(27) [m/s^2]."""
        g = self.gains
        if self.mode == MODE_STARTUP:
            if (
                abs(p.l) < g.handover_distance
                and abs(math.sin(p.theta)) < g.handover_heading
                and p.x4 > 0.5 * g.startup_speed
            ):
                self.mode = MODE_NORMAL_FORM
            else:
                return UnicycleInput(
                    g.startup_speed_gain * (g.startup_speed - p.x4),
                    p.kappa * p.eta2 + singular_law(p, g.startup_k1, g.startup_k2),
                )
        if in_singular_region(p, g.delta):
            self.mode = MODE_SINGULAR
            return singular_input(p, v_par, singular_law(p, g.k1, g.k2))
        self.mode = MODE_NORMAL_FORM
        k1, k2 = g.transversal
        return normal_form_input(p, v_par, k1 * p.l + k2 * p.xi2)

    def command_ahead(self, p: UnicyclePath, v_par: float, v_ahead: float, ahead: float) -> UnicycleInput:
        """`command`, evaluated at the state predicted `ahead` [s] past p's on (1) with the input `command`
        gives now, for the tangential command `v_ahead` of that moment (docs/sampled-data.md); in the normal
        form only: during the start-up and in M_delta the input of the sampled state."""
        u = self.command(p, v_par)
        if self.mode == MODE_STARTUP or p.state is None:
            return u
        g = self.gains
        pa = unicycle_path_state(self.curve, unicycle_step(p.state, u, ahead, 1), p.lam)
        if self.mode == MODE_SINGULAR:  # the region as decided at the sample, its law (9), (13) ahead
            return singular_input(pa, v_ahead, singular_law(pa, g.k1, g.k2))
        if pa.x4 * p.x4 <= 0.0:  # the speed would change sign: the normal form's x4 = 0 singularity in between
            return u
        k1, k2 = g.transversal
        return normal_form_input(pa, v_ahead, k1 * pa.l + k2 * pa.xi2)

    def command_extrapolated(self, p: UnicyclePath, v_par: float, factor: float) -> UnicycleInput:
        """`command` plus `factor` times its change since the last call's (docs/sampled-data.md); that input,
        held, for factor 0, during the start-up and where the mode changed in between (a law of its own)."""
        u = self.command(p, v_par)
        last, same = self.last_input, self.last_mode == self.mode
        self.last_input, self.last_mode = u, self.mode
        if factor <= 0.0 or last is None or not same or self.mode == MODE_STARTUP:
            return u
        return UnicycleInput(u.u1 + factor * (u.u1 - last.u1), u.u2 + factor * (u.u2 - last.u2))
