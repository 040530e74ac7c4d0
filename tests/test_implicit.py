"""The path following output (5): gradients, Hessians and quadratic forms against finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from spfp_core.geometry.implicit import output_hessians, path_output


def _offset_point(c, s, rng, frac=0.4):
    jet = c.jet(s)
    normals = np.array(c.normal_frame(jet)[0])
    return np.array(jet[0]) + frac * c.tube_radius * rng.uniform(-1, 1, len(normals)) / np.sqrt(len(normals)) @ normals


@pytest.mark.parametrize("name", ["curve_a", "curve_b"])
def test_gradients_and_hessians_match_finite_differences(name, request, rng):
    c = request.getfixturevalue(name)
    h = 1e-6
    for s in rng.uniform(0.0, c.length, 6):
        y = _offset_point(c, s, rng)
        ydot = rng.normal(size=c.dim)
        po = path_output(c, y.tolist(), ydot.tolist())
        hp, hs = output_hessians(c, po.proj)
        for k in range(c.dim):
            e = np.zeros(c.dim)
            e[k] = h
            pp = path_output(c, (y + e).tolist(), ydot.tolist(), po.proj.lam)
            pm = path_output(c, (y - e).tolist(), ydot.tolist(), po.proj.lam)
            dpi = (pp.proj.s - pm.proj.s) / (2 * h)
            assert dpi == pytest.approx(po.grad_pi[k], rel=1e-6, abs=1e-8)
            assert np.allclose((np.array(pp.s) - pm.s) / (2 * h), np.array(po.ds)[:, k], atol=1e-8)
            assert np.allclose((np.array(pp.grad_pi) - pm.grad_pi) / (2 * h), hp[:, k], rtol=1e-5, atol=1e-5)
            assert np.allclose((np.array(pp.ds) - np.array(pm.ds)) / (2 * h), hs[:, :, k], rtol=1e-5, atol=1e-5)
        assert np.allclose(hp, hp.T) and all(np.allclose(m, m.T) for m in hs)


@pytest.mark.parametrize("name", ["curve_a", "curve_b"])
def test_quadratic_forms_and_rates_are_those_of_the_hessians_and_gradients(name, request, rng):
    c = request.getfixturevalue(name)
    for s in rng.uniform(0.0, c.length, 10):
        y = _offset_point(c, s, rng)
        ydot = rng.normal(size=c.dim)
        po = path_output(c, y.tolist(), ydot.tolist())
        hp, hs = output_hessians(c, po.proj)
        assert po.pi_quad == pytest.approx(ydot @ hp @ ydot, rel=1e-12, abs=1e-12)
        assert np.allclose(po.s_quad, [ydot @ m @ ydot for m in hs], rtol=1e-12, atol=1e-12)
        assert po.pi_dot == pytest.approx(np.dot(po.grad_pi, ydot))


@pytest.mark.parametrize("name", ["curve_a", "curve_b"])
def test_second_time_derivative_along_a_trajectory_matches(name, request, rng):
    """d^2/dt^2 varpi(y(t)) = <grad varpi, yddot> + ydot^T Hess varpi ydot, checked on y(t) = y0 + v t + a t^2 / 2."""
    c = request.getfixturevalue(name)
    h = 1e-4
    for s in rng.uniform(0.0, c.length, 5):
        y0 = _offset_point(c, s, rng)
        v, a = rng.normal(size=c.dim) * 0.05, rng.normal(size=c.dim) * 0.05
        po = path_output(c, y0.tolist(), v.tolist())
        vals = [path_output(c, (y0 + v * t + 0.5 * a * t * t).tolist(), v.tolist(), po.proj.lam) for t in (-h, 0.0, h)]
        s_vals = np.array([p.s for p in vals])
        pis = np.unwrap(np.array([p.proj.s for p in vals]) * 2 * np.pi / c.length) * c.length / (2 * np.pi)
        assert (pis[2] - 2 * pis[1] + pis[0]) / h**2 == pytest.approx(
            np.dot(po.grad_pi, a) + po.pi_quad, rel=1e-4, abs=1e-6
        )
        assert np.allclose(
            (s_vals[2] - 2 * s_vals[1] + s_vals[0]) / h**2, np.array(po.ds) @ a + po.s_quad, rtol=1e-4, atol=1e-6
        )
