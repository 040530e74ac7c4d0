"""Actuator limits and safe inputs (spfp_core.robots.safety), on their own; the plant's use of them is in
tests/test_faults.py and tests/test_fuzz.py."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from spfp_core.robots.safety import UNICYCLE_LIMITS, ArmHold, brake_unicycle, saturate_efforts, saturate_unicycle


def test_efforts_are_clipped_per_joint_and_reported():
    limits = np.array([20.0, 30.0, 40.0, 60.0])
    out, clipped = saturate_efforts(np.array([1.0, -2.0, 3.0, -4.0]), limits)
    assert not clipped and out.tolist() == [1.0, -2.0, 3.0, -4.0] and out.dtype == float
    out, clipped = saturate_efforts(np.array([25.0, -31.0, 40.0, -1e9]), limits)
    assert clipped and out.tolist() == [20.0, -30.0, 40.0, -60.0]
    out, clipped = saturate_efforts(np.array([1.0, math.nan, 3.0, 4.0]), limits)
    assert clipped and math.isnan(out[1])  # not a number: reported (the decoders drop such commands before)
    assert saturate_efforts(np.array([1, 2, 3, 4]), limits)[0].dtype == float
    rng = np.random.default_rng(4)
    for _ in range(200):  # the same as numpy's clip
        tau = rng.uniform(-80, 80, 4)
        out, clipped = saturate_efforts(tau, limits)
        assert np.array_equal(out, np.clip(tau, -limits, limits)) and clipped == bool(np.any(np.abs(tau) > limits))


def test_unicycle_inputs_are_clipped_and_the_brake_stops_the_robot():
    a, w = UNICYCLE_LIMITS
    assert saturate_unicycle(0.1, -0.2) == (0.1, -0.2, False)
    assert saturate_unicycle(10.0, -100.0) == (a, -w, True)
    u1, u2 = brake_unicycle(0.05)
    assert u1 < 0.0 and u2 == 0.0
    assert brake_unicycle(-0.05)[0] > 0.0 and brake_unicycle(0.0) == (0.0, 0.0)
    assert brake_unicycle(100.0)[0] >= -a  # bounded deceleration


def test_the_arm_hold_compensates_gravity_and_pulls_back_to_its_pose(arm):
    hold = ArmHold(arm)
    q = np.array([0.1, -0.5, 0.8, -0.3])
    tau = hold.torque(q, np.zeros(4))  # engages at q: pure gravity compensation there
    g = pin.computeGeneralizedGravity(arm.model, arm.model.createData(), q)
    assert np.allclose(tau, g) and math.isfinite(float(tau.sum()))
    pushed = hold.torque(q + 0.01, np.zeros(4))  # displaced: a restoring torque on top of gravity
    assert np.all(pushed - pin.computeGeneralizedGravity(arm.model, arm.model.createData(), q + 0.01) < 0.0)
    moving = hold.torque(q, np.ones(4))  # moving: damped
    assert np.all(moving - g < 0.0)
