"""Curves: arc length, unit-speed derivatives, projection (4), curvature and the normal frame."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import check_normal_frame

from spfp_core.errors import ProjectionError


def polyline_length(curve, n=200000):
    p = curve.sample(n)
    return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))


@pytest.mark.parametrize("name,length", [("curve_a", 0.41386), ("curve_b", 0.82809)])
def test_lengths_match_the_paper_and_a_fine_polyline(name, length, request):
    c = request.getfixturevalue(name)
    assert c.length == pytest.approx(length, abs=1e-5)
    assert c.length == pytest.approx(polyline_length(c), rel=1e-8)


@pytest.mark.parametrize("name", ["curve_a", "curve_b"])
def test_parameterization_is_unit_speed_and_derivatives_match_finite_differences(name, request):
    c = request.getfixturevalue(name)
    h = 1e-5
    for s in np.linspace(0.0, c.length, 7, endpoint=False):
        jet = [np.array(v) for v in c.jet(s)]
        assert np.linalg.norm(jet[1]) == pytest.approx(1.0, abs=1e-12)
        for order in (1, 2, 3):
            lo = np.array(c.jet(s - h)[order - 1])
            hi = np.array(c.jet(s + h)[order - 1])
            fd = (hi - lo) / (2 * h)
            assert np.allclose(fd, jet[order], atol=1e-6 * max(1.0, np.abs(jet[order]).max())), (s, order)


@pytest.mark.parametrize("name", ["curve_a", "curve_b"])
def test_projection_is_identity_on_the_curve(name, request):
    c = request.getfixturevalue(name)
    for s in np.linspace(0.0, c.length, 13, endpoint=False):
        pr = c.project_global(c.point(s))
        ds = (pr.s - s + c.length / 2) % c.length - c.length / 2
        assert abs(ds) < 1e-10
        assert pr.distance < 1e-12


@pytest.mark.parametrize("name", ["curve_a", "curve_b"])
def test_projection_of_a_point_offset_along_a_normal_returns_its_foot(name, request, rng):
    c = request.getfixturevalue(name)
    for s in rng.uniform(0.0, c.length, 20):
        jet = c.jet(s)
        normals = np.array(c.normal_frame(jet)[0])
        offset = 0.5 * c.tube_radius * rng.uniform(-1, 1, len(normals)) / math.sqrt(len(normals))
        y = np.array(jet[0]) + offset @ normals
        pr = c.project_global(y.tolist())
        ds = (pr.s - s + c.length / 2) % c.length - c.length / 2
        assert abs(ds) < 1e-9
        assert pr.distance == pytest.approx(float(np.linalg.norm(offset)), abs=1e-12)


@pytest.mark.parametrize("name", ["curve_a", "curve_b"])
def test_warm_started_projection_agrees_with_the_global_search(name, request, rng):
    c = request.getfixturevalue(name)
    y = np.array(c.point(0.0))
    lam = None
    for s in np.linspace(0.0, 2 * c.length, 400):
        y = np.array(c.point(s)) + rng.normal(0.0, 0.2 * c.tube_radius / 3, c.dim)
        warm = c.project(y.tolist(), lam)
        glob = c.project_global(y.tolist())
        lam = warm.lam
        assert warm.s == pytest.approx(glob.s, abs=1e-10) or abs(abs(warm.s - glob.s) - c.length) < 1e-10
        assert warm.distance == pytest.approx(glob.distance, abs=1e-13)


@pytest.mark.parametrize("name", ["curve_a", "curve_b"])
def test_distances_of_a_trajectory_are_the_row_by_row_projections(name, request, rng):
    c = request.getfixturevalue(name)
    pts = np.array([c.point(s) for s in np.linspace(0.0, 1.5 * c.length, 300)])
    pts += rng.normal(0.0, 0.2 * c.tube_radius / 3, pts.shape)
    pts[150] = pts[10]  # a jump: the warm start fails there and the global search takes over
    lam, expect = None, []
    for y in pts.tolist():
        pr = c.project(y, lam)
        lam = pr.lam
        expect.append(pr.distance)
    assert c.distances(pts).tolist() == expect
    far = pts.copy()
    far[7] = 10.0
    with pytest.raises(ProjectionError, match="outside the tube"):
        c.distances(far)


def test_projection_outside_the_tube_raises_a_clear_error(curve_a, curve_b):
    with pytest.raises(ProjectionError, match="outside the tube"):
        curve_a.project([0.0, 0.5])  # the ellipse's centre
    with pytest.raises(ProjectionError, match="outside the tube"):
        curve_b.project([0.0, 0.0, 0.0], warm_lam=0.3)
    with pytest.raises(ProjectionError, match="finite"):
        curve_a.project([math.nan, 0.5])


def test_signed_curvature_is_the_derivative_of_the_tangent_angle(curve_a):
    h = 1e-6
    for s in np.linspace(0.0, curve_a.length, 9, endpoint=False):
        k, dk = curve_a.curvature(curve_a.jet(s))
        dphi = math.remainder(
            curve_a.tangent_angle(curve_a.jet(s + h)) - curve_a.tangent_angle(curve_a.jet(s - h)), 2 * math.pi
        )
        assert dphi / (2 * h) == pytest.approx(k, rel=1e-7)
        assert (curve_a.curvature(curve_a.jet(s + h))[0] - curve_a.curvature(curve_a.jet(s - h))[0]) / (
            2 * h
        ) == pytest.approx(dk, abs=1e-5 * max(1, abs(dk)))
    # counter-clockwise ellipse: positive curvature, a^2 b / ... at lam = 0: a / b^2
    assert curve_a.curvature(curve_a.jet(0.0))[0] == pytest.approx(0.08 / 0.05**2, rel=1e-10)


def test_normal_frame_is_orthonormal_smooth_and_periodic(curve_b):
    check_normal_frame(curve_b, 17, atol1=1e-6, second=True)


def test_arc_length_inverse_round_trips(curve_b):
    for s in np.linspace(0.0, curve_b.length, 11, endpoint=False):
        assert curve_b.arclength(curve_b.param_at(s)) == pytest.approx(s, abs=1e-13)
