"""Transverse feedback linearization (7) for an arm of n joints (issue 31): the n - 3 artificial outputs
computed from the null space of the tool point's Jacobian along the path, real arms following a closed path
in closed loop with their own plant, and the paper's arm solved the same by the general law."""

from __future__ import annotations

import numpy as np
import pytest
from test_arm_models import load

from spfp_core.errors import ConfigError
from spfp_core.geometry.curve import closed_curve
from spfp_core.geometry.parametric import Limacon
from spfp_core.robots.arm.control import PAPER_OUTPUTS, ArmController, ArmGains, Redundancy
from spfp_core.robots.arm.model import ArmDynamics, ArmKinematics, inverse_kinematics
from spfp_core.robots.arm.plant import ArmPlant
from spfp_core.robots.arm.redundancy import decoupling_margin, null_space_weights, path_configurations

START = {  # a configuration away from limits and singularities, the path through its tool point
    "ur5": ([0.3, -1.2, 1.5, -1.9, -1.57, 0.2], 0.1),
    "panda": ([0.1, -0.5, 0.1, -2.2, 0.1, 1.8, 0.8], 0.1),
    "so101": ([0.2, -0.6, 0.9, 0.6, 0.1], 0.04),
}
DT = 1e-3


def setup(name: str):  # noqa: ANN201
    """The arm, a tilted circle of radius r through its tool point at q0, and the computed outputs."""
    arm = load(name)
    kin = ArmKinematics(arm)
    q0, r = np.array(START[name][0]), START[name][1]
    y0 = kin.position(q0)
    curve = closed_curve(Limacon(r, 0.0, 0.3 * r, 0.0, y0[0] - r, y0[1], y0[2] - 0.3 * r), f"{name}.curve")
    weights = null_space_weights(kin, path_configurations(kin, curve, None, None, q0, 60))
    return arm, kin, curve, q0, Redundancy(weights, tuple((np.array(weights) @ q0).tolist()))


@pytest.mark.parametrize("name", sorted(START))
def test_the_computed_outputs_keep_the_decoupling_matrix_well_conditioned_along_the_path(name):
    arm, kin, curve, q0, red = setup(name)
    w = np.array(red.weights)
    assert w.shape == (arm.n - 3, arm.n) and np.allclose(w @ w.T, np.eye(arm.n - 3), atol=1e-12)
    qs = path_configurations(kin, curve, red.weights, red.reference, q0, 100)
    for q, k in zip(qs, range(100)):  # on the path, the outputs held
        assert np.linalg.norm(kin.position(q) - curve.point(curve.project_global(kin.position(q0).tolist()).s
                                                            + curve.length * k / 100)) < 1e-10  # fmt: skip
        assert np.allclose(w @ q, red.reference, atol=1e-10)
    assert decoupling_margin(kin, red.weights, qs) > 0.05


@pytest.mark.parametrize("name", sorted(START))
def test_a_real_arm_follows_its_closed_path_in_closed_loop(name):
    """4 s at 1 kHz on the arm's own nominal plant, from rest on the path, the speed brought to v_ref."""
    arm, kin, curve, q0, red = setup(name)
    ctrl = ArmController(arm, curve, ArmGains(), DT, red)
    plant = ArmPlant(arm, q0, np.zeros(arm.n))
    v_ref, worst, effort = 0.02, 0.0, 0.0
    for k in range(4000):
        p = ctrl.observe(plant.q, plant.v)
        if k * DT >= 1.0:
            worst = max(worst, p.distance)
        tau = ctrl.command(p, plant.q, plant.v, -5.0 * (p.eta2 - v_ref))
        effort = max(effort, float(np.max(np.abs(tau) / arm.effort_limit)))
        plant.step(tau, DT, 2)
    assert worst < 5e-5  # 0.05 mm
    # the held torque's error is O(h): 0.27 mm/s for the light SO-101 at 1 kHz, halving with h
    assert abs(p.eta2 - v_ref) < 5e-4 and p.eta1 > 0.07
    assert max(abs(z) for z in p.zeta) < 1e-3 and effort < 1.0


def test_the_law_gives_the_commanded_output_accelerations_for_seven_joints():
    arm, kin, curve, q0, red = setup("panda")
    ctrl = ArmController(arm, curve, ArmGains(), DT, red)
    dyn, rng = ArmDynamics(arm), np.random.default_rng(2)
    k1, k2 = ctrl.gains.transversal
    z1, z2 = ctrl.gains.zeta
    for _ in range(5):
        q = inverse_kinematics(kin, np.array(curve.point(rng.uniform(0, curve.length))) + rng.normal(0, 0.002, 3), q0)
        v = rng.normal(0, 0.2, arm.n)
        p = ctrl.observe(q, v)
        qdd = dyn.forward(q, v, ctrl.command(p, q, v, 0.03))
        a, b = ctrl.decoupling(p)
        m = arm.n - 3
        want = [0.03, k1 * p.xi[0] + k2 * p.xi[2], k1 * p.xi[1] + k2 * p.xi[3]]
        want += [z1 * p.zeta[i] + z2 * p.zeta[m + i] for i in range(m)]
        assert np.allclose(a @ qdd + b, want, atol=1e-8)


def test_the_general_law_on_the_papers_arm_is_the_papers(arm, curve_b):
    """phi = 2 (q2 + q3 + q4) held at 2 phi_ref asks for the same joint accelerations as the paper's phi;
    solved as one 4 x 4 system instead of the paper's 3 x 3 and a row, the runs agree to rounding."""
    gains = ArmGains()
    q0 = inverse_kinematics(ArmKinematics(arm), np.array(curve_b.point(0.0)), np.array([1.29, -0.99, 1.5, -0.51]))
    paper = ArmController(arm, curve_b, gains, DT)
    twice = ArmController(arm, curve_b, gains, DT, Redundancy(((0.0, 2.0, 2.0, 2.0),), (2.0 * gains.pitch,)))
    assert paper.paper and not twice.paper and paper.redundancy.weights == PAPER_OUTPUTS
    plants = [ArmPlant(arm, q0, np.zeros(4)), ArmPlant(arm, q0, np.zeros(4))]
    for _ in range(1000):
        for ctrl, plant in zip((paper, twice), plants):
            p = ctrl.observe(plant.q, plant.v)
            plant.step(ctrl.command(p, plant.q, plant.v, -5.0 * (p.eta2 - 0.05)), DT, 2)
    assert np.allclose(plants[0].q, plants[1].q, atol=1e-9) and np.allclose(plants[0].v, plants[1].v, atol=1e-9)
    assert np.linalg.norm(plants[0].v) > 0.05


def test_an_arm_of_three_joints_needs_no_artificial_output(arm, curve_b):
    """The paper's arm with its last joint locked: A = C J is square; it follows the paper's path."""
    from spfp_core.robots.arm.model import ArmModel
    from spfp_core.runs.scenario import default_urdf

    three = ArmModel.from_urdf(default_urdf(), locked={arm.joint_names[3]: 0.0})
    assert three.n == 3
    q0 = inverse_kinematics(ArmKinematics(three), np.array(curve_b.point(0.0)), np.array([1.29, -0.99, 1.5]))
    ctrl = ArmController(three, curve_b, ArmGains(), DT)
    assert ctrl.redundancy == Redundancy((), ()) and not ctrl.paper
    plant, worst = ArmPlant(three, q0, np.zeros(3)), 0.0
    for k in range(2000):
        p = ctrl.observe(plant.q, plant.v)
        if k * DT >= 1.0:
            worst = max(worst, p.distance)
        plant.step(ctrl.command(p, plant.q, plant.v, -5.0 * (p.eta2 - 0.02)), DT, 2)
    assert worst < 5e-5 and p.zeta == () and abs(p.eta2 - 0.02) < 5e-4


def test_an_arm_without_fitting_outputs_is_refused_naming_them(curve_b):
    arm = load("ur5")
    with pytest.raises(ConfigError, match="an arm of 6 joints needs its 3 artificial outputs"):
        ArmController(arm, curve_b, ArmGains())
    with pytest.raises(ConfigError, match="needs 3 output"):
        ArmController(arm, curve_b, ArmGains(), redundancy=Redundancy(((1.0,) * 6,), (0.0,)))
    with pytest.raises(ConfigError, match="finite"):
        ArmController(arm, curve_b, ArmGains(), redundancy=Redundancy(((float("nan"),) * 6,) * 3, (0.0,) * 3))
