"""Shared fixtures: the paper's curves, the arm model and the paper scenario (installed by colcon)."""

from __future__ import annotations

import os
from pathlib import Path

# The tests' nodes talk on a DDS domain of their own (unless ROS_DOMAIN_ID is set), so that a test run never
# mixes with other ROS 2 processes on this machine, another test run included (two /unicycle_controller
# nodes on one graph answer each other's service calls and read each other's states).
os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))

import numpy as np
import pytest

from spfp_core.geometry.curve import ClosedCurve
from spfp_core.geometry.parametric import Ellipse, Limacon
from spfp_core.robots.arm.model import ArmModel
from spfp_core.runs.scenario import Scenario, default_scenario_path, default_urdf, load_scenario


def check_normal_frame(curve: ClosedCurve, points: int, atol1: float, second: bool = False, h: float = 1e-5) -> None:
    """A 3-D curve's normal frame at `points` arc lengths: orthonormal with the tangent, its arc-length
    derivative (and with `second` its second derivative) equal to central differences, closed at s = L."""
    for s in np.linspace(0.0, curve.length, points, endpoint=False):
        jet = curve.jet(s)
        n, n1, n2 = (np.array(v) for v in curve.normal_frame(jet))
        frame = np.vstack([jet[1], n])
        assert np.allclose(frame @ frame.T, np.eye(3), atol=1e-12)
        lo, hi = (curve.normal_frame(curve.jet(s + d)) for d in (-h, h))
        assert np.allclose((np.array(hi[0]) - np.array(lo[0])) / (2 * h), n1, atol=atol1)
        if second:
            fd2 = (np.array(hi[1]) - np.array(lo[1])) / (2 * h)
            assert np.allclose(fd2, n2, atol=1e-5 * max(1, np.abs(n2).max()))
    start = np.array(curve.normal_frame(curve.jet(0.0))[0])
    end = np.array(curve.normal_frame(curve.jet(curve.length - 1e-9))[0])
    assert np.allclose(start, end, atol=1e-7)


def paper_scenario_path() -> Path:
    return default_scenario_path()


@pytest.fixture(scope="session")
def curve_a() -> ClosedCurve:
    return ClosedCurve(Ellipse(0.08, 0.0, 0.05, 0.5), "C_a")


@pytest.fixture(scope="session")
def curve_b() -> ClosedCurve:
    return ClosedCurve(Limacon(0.10, 0.05, 0.07, 0.10, 0.0, 0.5, 0.2), "C_b")


@pytest.fixture(scope="session")
def arm() -> ArmModel:
    return ArmModel.from_urdf(default_urdf())


@pytest.fixture(scope="session")
def paper() -> Scenario:
    return load_scenario(paper_scenario_path())


@pytest.fixture()
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)
