"""Manipulator: URDF actuators, kinematics derivatives, feedback linearization (7), invariance."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from spfp_core.robots.arm.control import ArmController, ArmGains
from spfp_core.robots.arm.model import ArmDynamics, ArmKinematics, inverse_kinematics
from spfp_core.robots.arm.plant import ArmPlant

Q0 = np.array([1.3, -0.9, 1.4, -0.5])


def test_armature_is_the_reflected_rotor_inertia_and_damping_comes_from_the_urdf(arm):
    assert arm.joint_names == ["base_yaw", "shoulder_pitch", "elbow_pitch", "wrist_pitch"]
    assert np.allclose(arm.model.armature, [160**2 * 2e-5, 160**2 * 4.5e-5, 160**2 * 2e-5, 100**2 * 1e-5])
    assert np.allclose(arm.damping, [0.8, 0.8, 0.5, 0.2])
    data = arm.model.createData()
    m = pin.crba(arm.model, data, Q0)
    m0 = arm.model.copy()
    m0.armature[:] = 0.0
    assert np.allclose(np.diag(m - pin.crba(m0, m0.createData(), Q0)), arm.model.armature)


def test_wrist_jacobian_and_dj_qdot_match_finite_differences(arm, rng):
    kin = ArmKinematics(arm)
    h = 1e-6
    for _ in range(5):
        q = Q0 + rng.normal(0, 0.2, 4)
        v = rng.normal(0, 1.0, 4)
        y, jac, acc = kin.output(q, v)
        fd = np.array([(kin.position(q + h * e) - kin.position(q - h * e)) / (2 * h) for e in np.eye(4)]).T
        assert np.allclose(jac, fd, atol=1e-8)
        assert np.allclose(jac[:, 3], 0.0)  # the wrist point does not depend on q4
        jp, jm = kin.output(q + h * v, v)[1], kin.output(q - h * v, v)[1]
        assert np.allclose((jp - jm) / (2 * h) @ v, acc, atol=1e-7)


def test_mass_matrix_matches_finite_differences_of_inverse_dynamics(arm, rng):
    dyn = ArmDynamics(arm)
    q, v = Q0, rng.normal(size=4)
    m = pin.crba(arm.model, arm.model.createData(), q)
    m = np.triu(m) + np.triu(m, 1).T
    cols = np.array([dyn.inverse(q, v, e) - dyn.inverse(q, v, np.zeros(4)) for e in np.eye(4)]).T
    assert np.allclose(cols, m, atol=1e-10)
    a = dyn.forward(q, v, np.array([1.0, 2.0, -1.0, 0.5]))
    assert np.allclose(dyn.inverse(q, v, a), [1.0, 2.0, -1.0, 0.5], atol=1e-10)


def test_feedback_linearization_gives_the_commanded_output_accelerations(arm, curve_b, rng):
    kin = ArmKinematics(arm)
    ctrl = ArmController(arm, curve_b, ArmGains())
    dyn = ArmDynamics(arm)
    for _ in range(5):
        s = rng.uniform(0, curve_b.length)
        target = np.array(curve_b.point(s)) + rng.normal(0, 0.003, 3)
        q = inverse_kinematics(kin, target, Q0)
        v = rng.normal(0, 0.3, 4)
        p = ctrl.observe(q, v)
        tau = ctrl.command(p, q, v, 0.07)
        qdd = dyn.forward(q, v, tau)
        a, b = ctrl.decoupling(p)
        out = a @ qdd + b  # second derivatives of (eta1, s1, s2, phi)
        k1, k2 = ctrl.gains.transversal
        z1, z2 = ctrl.gains.zeta
        want = [0.07, k1 * p.xi[0] + k2 * p.xi[2], k1 * p.xi[1] + k2 * p.xi[3], z1 * p.zeta[0] + z2 * p.zeta[1]]
        assert np.allclose(out, want, atol=1e-9)
        # and (A, b) are the true second derivatives: check eta1 along the flow by finite differences
        h = 1e-5
        etas = []
        for k in (-h, 0.0, h):
            qs = q + k * v + 0.5 * k * k * qdd
            etas.append(ArmController(arm, curve_b, ArmGains()).observe(qs, v + k * qdd).eta1)
        assert (etas[2] - 2 * etas[1] + etas[0]) / h**2 == pytest.approx(0.07, abs=2e-4)


def test_arm_started_on_its_path_with_tangent_velocity_stays_on_it(arm, curve_b):
    kin = ArmKinematics(arm)
    s0 = 0.2
    q = inverse_kinematics(kin, np.array(curve_b.point(s0)), Q0)
    q[3] = -(q[1] + q[2])  # phi = 0
    y, jac, _ = kin.output(q, np.zeros(4))
    t = np.array(curve_b.jet(s0)[1]) * 0.05
    v = np.zeros(4)
    v[:3] = np.linalg.solve(jac[:, :3], t)
    v[3] = -(v[1] + v[2])
    plant = ArmPlant(arm, q, v)
    ctrl = ArmController(arm, curve_b, ArmGains())
    worst = 0.0
    for k in range(2000):
        p = ctrl.observe(plant.q, plant.v)
        worst = max(worst, p.distance)
        plant.step(ctrl.command(p, plant.q, plant.v, 0.03 * np.cos(k * 1e-3 * 3)), 1e-3, 2)
    assert worst < 2e-6  # zero-order hold residual only


def test_unrolled_rk4_step_equals_textbook_rk4_on_the_plant_model(arm):
    plant = ArmPlant(arm, Q0, np.array([0.1, -0.2, 0.3, 0.05]))
    tau = np.array([0.2, 6.0, 2.0, 0.1])
    q, v, h = plant.q.copy(), plant.v.copy(), 5e-4
    for _ in range(2):
        f = plant.acceleration
        a1 = f(q, v, tau)
        a2 = f(q + h / 2 * v, v + h / 2 * a1, tau)
        a3 = f(q + h / 2 * (v + h / 2 * a1), v + h / 2 * a2, tau)
        a4 = f(q + h * (v + h / 2 * a2), v + h * a3, tau)
        q, v = (
            q + h / 6 * (v + 2 * (v + h / 2 * a1) + 2 * (v + h / 2 * a2) + v + h * a3),
            v + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4),
        )
    plant.step(tau, 1e-3, 2)
    assert np.allclose(plant.q, q, atol=1e-15, rtol=0) and np.allclose(plant.v, v, atol=1e-13, rtol=0)
