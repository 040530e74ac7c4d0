"""Unicycle: normal form (6), feedback (9), law (13) and invariance of the path."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spfp_core.robots.unicycle.control import (
    MODE_NORMAL_FORM,
    UnicycleController,
    UnicycleGains,
    normal_form_input,
    singular_input,
    singular_law,
    unicycle_path_state,
)
from spfp_core.robots.unicycle.model import UnicycleInput, UnicycleState, unicycle_rhs, unicycle_step


def _state_near(curve, s, l, theta, x4):
    jet = curve.jet(s)
    t = np.array(jet[1])
    n = np.array([-t[1], t[0]])
    p = np.array(jet[0]) + l * n
    return UnicycleState(float(p[0]), float(p[1]), curve.tangent_angle(jet) + theta, x4)


def _derivative(curve, x, u, f, h=1e-6):
    """d/dt f(path state) along (1) under u, by a central difference."""
    xd = unicycle_rhs(x, u)
    xp = UnicycleState(*(a + h * b for a, b in zip(x, xd)))
    xm = UnicycleState(*(a - h * b for a, b in zip(x, xd)))
    return (f(unicycle_path_state(curve, xp)) - f(unicycle_path_state(curve, xm))) / (2 * h)


def test_normal_form_input_realizes_the_requested_second_derivatives(curve_a, rng):
    for _ in range(20):
        x = _state_near(
            curve_a,
            rng.uniform(0, curve_a.length),
            rng.uniform(-0.01, 0.01),
            rng.uniform(-1, 1),
            rng.uniform(0.02, 0.1),
        )
        p = unicycle_path_state(curve_a, x)
        v_par, v_tr = rng.normal(0, 0.1, 2)
        u = normal_form_input(p, v_par, v_tr)
        assert _derivative(curve_a, x, u, lambda q: q.eta2) == pytest.approx(v_par, abs=1e-6)
        assert _derivative(curve_a, x, u, lambda q: q.xi2) == pytest.approx(v_tr, abs=1e-6)
        # and the first derivatives are the normal form's states
        assert _derivative(curve_a, x, u, lambda q: q.l) == pytest.approx(p.xi2, abs=1e-8)


def test_feedback_9_realizes_eta2_rate_and_theta_rate(curve_a, rng):
    for _ in range(20):
        theta = rng.choice([0.0, math.pi]) + rng.uniform(-0.4, 0.4)
        x = _state_near(
            curve_a, rng.uniform(0, curve_a.length), rng.uniform(-1e-3, 1e-3), theta, rng.uniform(-1e-3, 1e-3)
        )
        p = unicycle_path_state(curve_a, x)
        v_par, v_delta = rng.normal(0, 0.1, 2)
        u = singular_input(p, v_par, v_delta)
        assert _derivative(curve_a, x, u, lambda q: q.eta2) == pytest.approx(v_par, abs=1e-6)
        dtheta = _derivative(curve_a, x, u, lambda q: math.sin(q.theta)) / math.cos(p.theta)
        assert dtheta == pytest.approx(v_delta, abs=1e-6)


@pytest.mark.parametrize("branch", [0.0, math.pi])
def test_law_13_makes_V_of_proposition_V1_non_increasing(curve_a, rng, branch):
    k1, k2 = 1e6, 1414.2
    for _ in range(200):
        theta = math.remainder(branch + rng.uniform(-0.5, 0.5), 2 * math.pi)
        x = _state_near(
            curve_a, rng.uniform(0, curve_a.length), rng.uniform(-1e-3, 1e-3), theta, rng.uniform(-0.05, 0.05)
        )
        p = unicycle_path_state(curve_a, x)
        v = singular_law(p, k1, k2)
        dev = p.theta if branch == 0.0 else (p.theta % (2 * math.pi)) - math.pi
        # (10): l' = x4 sin(theta), theta' = v_delta; V = K1 l^2 / 2 + dev^2 / 2
        vdot = k1 * p.l * p.x4 * math.sin(p.theta) + dev * v
        assert vdot <= 1e-9 * (1 + abs(k1 * p.l * p.x4))


def test_on_path_with_tangent_velocity_the_unicycle_stays_on_it(curve_a):
    """Invariance (Section V): on the path, heading tangent; tangential command reverses the speed
    through zero, so the singular region is crossed too."""
    x = _state_near(curve_a, 0.1, 0.0, 0.0, 0.05)
    ctrl = UnicycleController(curve_a, UnicycleGains())
    ctrl.mode = MODE_NORMAL_FORM
    dt = 1e-3
    worst, modes = 0.0, set()
    for k in range(3000):
        p = ctrl.observe(x)
        worst = max(worst, p.distance)
        u = ctrl.command(p, -0.05 if k < 2000 else 0.05)  # decelerate through x4 = 0, then speed up again
        modes.add(ctrl.mode)
        x = unicycle_step(x, u, dt, 2)
    assert worst < 5e-7  # the zero-order hold's residual; a wrong law leaves the path by millimetres
    assert x.x4 < 0 and len(modes) == 2


def test_rk4_step_matches_a_fine_integration():
    x = UnicycleState(0.0, 0.0, 0.3, 0.05)
    u = UnicycleInput(0.2, 3.0)
    coarse = unicycle_step(x, u, 1e-2, 2)
    fine = unicycle_step(x, u, 1e-2, 400)
    assert np.allclose(coarse, fine, atol=1e-12)
