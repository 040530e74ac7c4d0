"""Synchronization: constraints (16)-(18), (27) and the closed-loop identities of (19)-(26)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spfp_core.errors import ConfigError, ControlError
from spfp_core.sync.constraints import Circle, Line, Periodic, VelocityRatio
from spfp_core.sync.tangential import SyncGains, follower_sync, position_sync, velocity_sync

LA, LB = 0.41386, 0.82809
CONSTRAINTS = [
    Line(LA, LB, 1.0, 1.0),
    Line(LA, LB, 2.0, 1.0),
    Periodic(LA, LB, 0.05, 0.3),
    Circle(LA, LB, 0.2, 0.4, 0.1),
]


@pytest.mark.parametrize("c", CONSTRAINTS, ids=lambda c: c.kind)
def test_gradients_and_hessians_match_finite_differences(c, rng):
    h = 1e-6
    for a, b in rng.uniform([0.05, 0.05], [LA - 0.05, LB - 0.05], (10, 2)):
        j = c.evaluate(a, b)
        ja, jb = c.evaluate(a + h, b), c.evaluate(a, b + h)
        ma, mb = c.evaluate(a - h, b), c.evaluate(a, b - h)
        assert (ja.g - ma.g) / (2 * h) == pytest.approx(j.ga, rel=1e-6, abs=1e-8)
        assert (jb.g - mb.g) / (2 * h) == pytest.approx(j.gb, rel=1e-6, abs=1e-8)
        assert (ja.ga - ma.ga) / (2 * h) == pytest.approx(j.gaa, rel=1e-5, abs=1e-5)
        assert (jb.ga - mb.ga) / (2 * h) == pytest.approx(j.gab, rel=1e-5, abs=1e-5)
        assert (ja.gb - ma.gb) / (2 * h) == pytest.approx(j.gab, rel=1e-5, abs=1e-5)
        assert (jb.gb - mb.gb) / (2 * h) == pytest.approx(j.gbb, rel=1e-5, abs=1e-5)


def _step(c, eta_a, eta_b, t, gains, vfun):
    """One exact evaluation of the closed loop (15) with (19), (26): returns state derivatives."""
    v, vdot = vfun(t)
    so = position_sync(c, eta_a, eta_b, v, vdot, gains)
    return so, (eta_a[1], so.va, eta_b[1], so.vb)


@pytest.mark.parametrize("c", CONSTRAINTS, ids=lambda c: c.kind)
def test_on_double_integrators_e_obeys_e_ddot_equals_K_e_e_and_e_v_dot_equals_K_v_e_v(c, rng):
    gains = SyncGains()

    def vfun(t):
        return 0.05 + 0.025 * math.cos(0.6 * t), -0.015 * math.sin(0.6 * t)

    h = 1e-6
    for _ in range(20):
        a1, b1 = rng.uniform([0.05, 0.05], [LA - 0.05, LB - 0.05])
        a2, b2 = rng.normal(0, 0.05, 2)
        t = rng.uniform(0, 10)
        so, (da1, da2, db1, db2) = _step(c, (a1, a2), (b1, b2), t, gains, vfun)
        # move along the exact flow of (15) for +-h (second order in h) and differentiate e1, e2, e_v
        outs = []
        for sgn in (-1, 1):
            k = sgn * h
            outs.append(
                position_sync(
                    c,
                    (a1 + k * a2 + 0.5 * k * k * da2, a2 + k * da2),
                    (b1 + k * b2 + 0.5 * k * k * db2, b2 + k * db2),
                    *vfun(t + k),
                    gains,
                )
            )
        de1 = (outs[1].e1 - outs[0].e1) / (2 * h)
        de2 = (outs[1].e2 - outs[0].e2) / (2 * h)
        dev = (outs[1].e_v - outs[0].e_v) / (2 * h)
        assert de1 == pytest.approx(so.e2, rel=1e-6, abs=1e-9)
        assert de2 == pytest.approx(gains.ke[0] * so.e1 + gains.ke[1] * so.e2, rel=1e-5, abs=1e-8)
        assert dev == pytest.approx(gains.kv * so.e_v, rel=1e-5, abs=1e-8)


@pytest.mark.parametrize("c", CONSTRAINTS, ids=lambda c: c.kind)
def test_follower_law_gives_the_arm_alone_the_error_dynamics_20_whatever_the_unicycle_does(c, rng):
    """follower_sync (a unicycle played from a bag, or in its start-up law): the unicycle's acceleration
    a_a is given, not commanded; the arm's v_b alone makes e'' = K_e1 e + K_e2 e', given a_a. Told a_a = 0
    instead, the identity misses by G_a a_a (what the team split of (19) leaves to a unicycle that does not
    answer)."""
    gains = SyncGains()
    h = 1e-6
    checked = 0
    for _ in range(40):
        a1, b1 = rng.uniform([0.05, 0.05], [LA - 0.05, LB - 0.05])
        a2, b2 = rng.normal(0, 0.05, 2)
        acc = rng.uniform(-0.05, 0.05)
        j = c.evaluate(a1, b1)
        if abs(j.gb) < 0.1 * math.hypot(j.ga, j.gb) or abs(j.ga * acc) < 1e-4:
            continue  # (19)'s split there, or a test that could not tell the two apart
        if abs(follower_sync(c, (a1, a2), (b1, b2), 0.05, gains).vb) > 10.0:
            continue  # far off G = 0 (v_b of 268 m/s^2 was drawn): the differences of +-h lose the digits
        for told in (acc, 0.0):
            so = follower_sync(c, (a1, a2), (b1, b2), 0.05, gains, told)
            outs = [
                follower_sync(
                    c,
                    (a1 + k * a2 + 0.5 * k * k * acc, a2 + k * acc),
                    (b1 + k * b2 + 0.5 * k * k * so.vb, b2 + k * so.vb),
                    0.05,
                    gains,
                    told,
                )
                for k in (-h, h)
            ]
            de2 = (outs[1].e2 - outs[0].e2) / (2 * h)
            want = gains.ke[0] * so.e1 + gains.ke[1] * so.e2
            if told == acc:
                assert so.va == 0.0 and de2 == pytest.approx(want, rel=1e-5, abs=1e-8)
            else:
                assert de2 - want == pytest.approx(j.ga * acc, rel=1e-5, abs=1e-8)
        checked += 1
    assert checked >= 5


def test_velocity_sync_27_makes_G_decay_at_the_rate_of_lemma_VI5():
    c = VelocityRatio(1 / LA, -1 / LB)
    gains = SyncGains()
    so = velocity_sync(c, (0.1, 0.03), (0.4, 0.02), gains)
    gdot = c.ga * so.va + c.gb * so.vb
    assert gdot == pytest.approx((gains.kvel[0] * c.ga**2 + gains.kvel[1] * c.gb**2) * so.g)
    assert so.e2 == pytest.approx(gdot)


def test_19_is_undefined_where_dG_vanishes():
    with pytest.raises(ControlError, match="vanishes"):
        position_sync(Circle(LA, LB, 0.2, 0.4, 0.1), (0.2, 0.0), (0.4, 0.0), 0.05, 0.0, SyncGains())


@pytest.mark.parametrize(
    "args",
    [(0.05, 0.4, 0.1), (0.2, 0.75, 0.1), (0.2, 0.4, 0.0), (0.2, 0.4, -0.1)],
)
def test_circle_outside_the_square_is_rejected(args):
    with pytest.raises(ConfigError):
        Circle(LA, LB, *args)


def test_line_constraint_zero_set_is_traversed_at_the_profile_speed():
    """Proposition VI.2: on S*, eta2 is along N / |dG| with speed v."""
    c = Line(LA, LB, 1.0, 1.0)
    j = c.evaluate(0.1, 0.1 * LB / LA)
    n = np.array([-j.gb, j.ga]) / math.hypot(j.ga, j.gb)
    eta2 = 0.06 * n
    so = position_sync(c, (0.1, eta2[0]), (0.1 * LB / LA, eta2[1]), 0.06, 0.0, SyncGains())
    assert abs(so.e1) < 1e-12 and abs(so.e2) < 1e-12 and abs(so.e_v) < 1e-12
