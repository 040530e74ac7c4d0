"""The bump function (12) and the gains (14) it builds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spfp_core.robots.unicycle.bump import bump, h, sinc


def test_h_is_a_smooth_monotone_step():
    xs = np.linspace(-1.5, 1.5, 301)
    vals = [h(x) for x in xs]
    assert vals[0] == 0.0 and min(vals) == 0.0
    assert np.all(np.diff(vals) >= 0.0)
    assert h(1.0) == pytest.approx(h(5.0)) and h(1.0) > 0


@pytest.mark.parametrize("theta", [0.0, 0.3, -0.5])
def test_gains_near_theta_zero(theta):
    k1, k2 = 1.0, math.sqrt(2.0)
    assert bump(theta, k1, math.pi / 2, 0.0) == pytest.approx(k1)  # b1^0 = K1
    assert bump(theta, k1, math.pi / 2, -1.0) == pytest.approx(0.0, abs=1e-15)  # b1^pi = 0
    assert bump(theta, 2 * k2, math.pi / 2, -0.5) == pytest.approx(k2)  # b2 = K2


@pytest.mark.parametrize("theta", [math.pi, -math.pi + 0.4, math.pi - 0.5])
def test_gains_near_theta_pi_follow_the_formulas_of_14(theta):
    k1, k2 = 1.0, math.sqrt(2.0)
    assert bump(theta, k1, math.pi / 2, 0.0) == pytest.approx(0.0, abs=1e-15)
    assert bump(theta, k1, math.pi / 2, -1.0) == pytest.approx(-k1)  # c = -1 gives -K1 (the text says K1)
    assert bump(theta, 2 * k2, math.pi / 2, -0.5) == pytest.approx(-k2)


def test_bump_is_even_and_continuous_in_between():
    xs = np.linspace(0.4, 2.8, 500)
    vals = np.array([bump(x, 1.0, math.pi / 2, 0.0) for x in xs])
    assert np.allclose(vals, [bump(-x, 1.0, math.pi / 2, 0.0) for x in xs])
    assert np.max(np.abs(np.diff(vals))) < 0.02


def test_sinc():
    assert sinc(0.0) == 1.0
    assert sinc(1e-8) == pytest.approx(1.0)
    assert sinc(0.7) == pytest.approx(math.sin(0.7) / 0.7)
