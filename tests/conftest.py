"""Shared fixtures: the paper's curves, the arm model and the paper scenario (installed by colcon)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from spfp_core.arm_model import ArmModel
from spfp_core.curve import ClosedCurve
from spfp_core.parametric import Ellipse, Limacon
from spfp_core.scenario import Scenario, default_scenario_path, default_urdf, load_scenario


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
