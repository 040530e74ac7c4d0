"""The arm's C dynamics and kinematics (spfp_core/robots/arm/_serial_aba.c, built with SPFP_COMPILE=1) against
Pinocchio: the same accelerations as pin.aba, the same RK4 steps as robots/arm/plant.py's Pinocchio path, the same
inverse dynamics as pin.rnea, the same output point, Jacobian and dJ/dt qdot as Pinocchio's frame
algorithms, the same embedded run."""

from __future__ import annotations

import os

import numpy as np
import pinocchio as pin
import pytest

from spfp_core.robots.arm.model import ArmDynamics, ArmKinematics, ArmModel
from spfp_core.robots.arm.plant import ArmPlant
from spfp_core.robots.arm.serial_chain import chain_params, serial_chain
from spfp_core.runs.embedded import EmbeddedRun

built = pytest.mark.skipif(os.environ.get("SPFP_COMPILE") != "1", reason="built without SPFP_COMPILE=1 (no C plant)")


@pytest.fixture
def models(arm: ArmModel) -> list[ArmModel]:
    rng = np.random.default_rng(3)
    return [arm, arm.with_uncertainty(rng, 0.01, 0.01, 0.005), arm.perturbed(np.full(4, 2.0), np.ones(4), np.ones(4))]


@built
def test_the_plant_uses_the_c_dynamics_when_built(arm):
    chain = serial_chain(arm)
    assert chain is not None and chain.joints == 4
    assert ArmPlant(arm, np.zeros(4), np.zeros(4)).chain is not None


@built
def test_accelerations_equal_pinocchio_aba(models):
    rng = np.random.default_rng(0)
    for m in models:
        chain, data = serial_chain(m), m.model.createData()
        for _ in range(300):
            q, v, tau = rng.uniform(-3, 3, 4), rng.uniform(-4, 4, 4), rng.uniform(-20, 20, 4)
            want = pin.aba(m.model, data, q, v, tau)
            got = np.array(chain.aba(q.tolist(), v.tolist(), tau.tolist()))
            assert np.allclose(got, want, rtol=1e-12, atol=1e-12 * np.abs(want).max()), (q, v, tau)


@built
def test_an_unaligned_revolute_joint_equals_pinocchio():
    """A chain built by hand: random placements, inertias and an unaligned axis, as pin.aba sees it."""
    rng = np.random.default_rng(7)
    model = pin.Model()
    parent = 0
    axes = [pin.JointModelRZ(), pin.JointModelRevoluteUnaligned(*(np.array([1.0, 2.0, -0.5]) / np.sqrt(5.25)))]
    for i, joint in enumerate([*axes, pin.JointModelRX()]):
        placement = pin.SE3.Random()
        parent = model.addJoint(parent, joint, placement, f"j{i}")
        model.appendBodyToJoint(parent, pin.Inertia.Random(), pin.SE3.Random())  # the body off the joint
    model.armature = rng.uniform(0.0, 0.5, 3)
    arm = ArmModel(model, rng.uniform(0.0, 1.0, 3), ["j0", "j1", "j2"], np.full(3, 10.0), 0, "")
    chain, data = serial_chain(arm), model.createData()
    assert chain is not None and chain.joints == 3
    for _ in range(100):
        q, v, tau = rng.uniform(-3, 3, 3), rng.uniform(-4, 4, 3), rng.uniform(-20, 20, 3)
        want = pin.aba(model, data, q, v, tau)
        assert np.allclose(chain.aba(q.tolist(), v.tolist(), tau.tolist()), want, rtol=1e-12, atol=1e-11)


def _kinematics_pairs(m: ArmModel, monkeypatch) -> tuple:
    """(C, Pinocchio) pairs of the kinematics and of the dynamics of `m`."""
    fast = ArmKinematics(m), ArmDynamics(m)
    monkeypatch.setenv("SPFP_PLANT", "pinocchio")
    slow = ArmKinematics(m), ArmDynamics(m)
    monkeypatch.delenv("SPFP_PLANT")
    assert fast[0].chain is not None and fast[1].chain is not None and slow[0].chain is None and slow[1].chain is None
    return fast, slow


@built
def test_the_output_point_and_the_inverse_dynamics_equal_pinocchio(models, monkeypatch):
    """The paper's arm and its perturbed copies, and a chain with random placements, an unaligned axis and
    the output point on a middle joint (the joints after it do not move it: zero columns)."""
    rng = np.random.default_rng(5)
    model = pin.Model()
    parent = 0
    unaligned = pin.JointModelRevoluteUnaligned(*(np.array([0.3, -1.0, 0.6]) / np.sqrt(1.45)))
    for i, joint in enumerate([pin.JointModelRY(), unaligned, pin.JointModelRZ(), pin.JointModelRX()]):
        parent = model.addJoint(parent, joint, pin.SE3.Random(), f"j{i}")
        model.appendBodyToJoint(parent, pin.Inertia.Random(), pin.SE3.Random())
    fid = model.addFrame(pin.Frame("point", 2, 0, pin.SE3.Random(), pin.FrameType.OP_FRAME))
    model.armature = rng.uniform(0.0, 0.5, 4)
    random_chain = ArmModel(model, rng.uniform(0.0, 1.0, 4), [f"j{i}" for i in range(4)], np.full(4, 10.0), fid, "")
    for m in [*models, random_chain]:
        (kin, dyn), (kin_p, dyn_p) = _kinematics_pairs(m, monkeypatch)
        for _ in range(200):
            q, v, a = rng.uniform(-3, 3, 4), rng.uniform(-4, 4, 4), rng.uniform(-20, 20, 4)
            for got, want in zip(kin.output(q, v), kin_p.output(q, v), strict=True):
                assert np.allclose(got, want, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(want).max())), (q, v)
            y, rows, acc = kin.output_lists(q.tolist(), v.tolist())
            assert np.array_equal(np.array(rows), kin.output(q, v)[1]) and y == kin.output(q, v)[0].tolist()
            want = dyn_p.inverse(q, v, a)
            assert np.allclose(dyn.inverse(q, v, a), want, rtol=1e-12, atol=1e-12 * np.abs(want).max()), (q, v, a)
    assert np.all(kin.output(q, v)[1][:, 2:] == 0.0)  # the random chain's point is on its second joint


@built
def test_a_point_is_asked_for_only_of_a_chain_that_has_one(arm):
    from spfp_core.robots.arm._serial_aba import SerialChain

    params, g, d = chain_params(arm), [0.0, 0.0, -9.81], [0.0] * 4
    with pytest.raises(RuntimeError, match="no output point"):
        SerialChain(params, g, d).point([0.0] * 4, [0.0] * 4)
    with pytest.raises(ValueError, match="point_joint: 4 is not a joint of 4"):
        SerialChain(params, g, d, point_joint=4, point=[0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="without its point"):
        SerialChain(params, g, d, point_joint=2)
    with pytest.raises(ValueError, match="point: expected 3 values"):
        SerialChain(params, g, d, point_joint=2, point=[0.0, 0.0])


@built
def test_rk4_steps_equal_the_pinocchio_plant(models, monkeypatch):
    rng = np.random.default_rng(1)
    for m in models:
        q0, v0 = rng.uniform(-1, 1, 4), rng.uniform(-1, 1, 4)
        fast = ArmPlant(m, q0, v0)
        monkeypatch.setenv("SPFP_PLANT", "pinocchio")
        slow = ArmPlant(m, q0, v0)
        monkeypatch.delenv("SPFP_PLANT")
        assert fast.chain is not None and slow.chain is None
        for _ in range(500):
            tau = rng.uniform(-5, 5, 4)
            fast.step(tau, 1e-3, 2)
            slow.step(tau, 1e-3, 2)
        assert np.allclose(fast.q, slow.q, rtol=0, atol=1e-12) and np.allclose(fast.v, slow.v, rtol=0, atol=1e-11)
        assert not np.allclose(fast.q, q0, atol=1e-3)  # the arm moved: the comparison is not of two rests


@built
def test_the_embedded_paper_run_equals_the_pinocchio_plant_run(paper, monkeypatch):
    sc = paper.with_options(duration=2.0)
    fast = EmbeddedRun(sc)
    monkeypatch.setenv("SPFP_PLANT", "pinocchio")
    slow = EmbeddedRun(sc)
    assert fast.arm_plant.chain is not None and slow.arm_plant.chain is None
    a, b = fast.run().data, slow.run().data
    assert a.shape == b.shape and a.shape[0] == 2001
    assert np.max(np.abs(a - b)) < 1e-9


@built
def test_wrong_inputs_are_named(arm):
    chain = serial_chain(arm)
    with pytest.raises(ValueError, match="q: expected 4 values, got 3"):
        chain.aba([0.0] * 3, [0.0] * 4, [0.0] * 4)
    with pytest.raises(TypeError):
        chain.rk4([0.0] * 4, ["x"] * 4, [0.0] * 4, 1e-3, 2)
    with pytest.raises(ValueError, match="substeps"):
        chain.rk4([0.0] * 4, [0.0] * 4, [0.0] * 4, 1e-3, 0)
    from spfp_core.robots.arm._serial_aba import SerialChain

    with pytest.raises(ValueError, match="params: 28 values"):
        SerialChain([0.0] * 28, [0.0, 0.0, -9.81], [0.0])
    with pytest.raises(RuntimeError, match="not initialised"):
        SerialChain.__new__(SerialChain).aba([], [], [])
    # a failed re-initialisation changes nothing
    q, v, tau = [0.1, -0.2, 0.3, 0.4], [0.5, 0.1, -0.3, 0.2], [1.0, 2.0, 3.0, 4.0]
    before = chain.rk4(q, v, tau, 1e-3, 2)
    with pytest.raises(ValueError, match="damping: expected 4 values"):
        chain.__init__(chain_params(arm), [0.0, 0.0, 9.81], [0.0])
    assert chain.rk4(q, v, tau, 1e-3, 2) == before and chain.joints == 4


def _chain_of(joints: list, parents: list[int] | None = None) -> ArmModel:
    model = pin.Model()
    ids = [0]
    for i, joint in enumerate(joints):
        parent = ids[-1] if parents is None else parents[i]
        ids.append(model.addJoint(parent, joint, pin.SE3.Random(), f"j{i}"))
        model.appendBodyToJoint(ids[-1], pin.Inertia.Random(), pin.SE3.Identity())
    n = model.nv
    return ArmModel(model, np.zeros(n), [f"j{i}" for i in range(len(joints))], np.ones(n), 0, "")


def test_models_the_c_plant_does_not_cover_fall_back_to_pinocchio(arm, monkeypatch):
    prismatic = _chain_of([pin.JointModelPZ()])
    unbounded = _chain_of([pin.JointModelRZ(), pin.JointModelRUBZ()])  # nq = 2
    branching = _chain_of([pin.JointModelRZ(), pin.JointModelRY(), pin.JointModelRY()], parents=[0, 1, 1])
    for model in (prismatic, unbounded, branching):
        assert chain_params(model) is None and serial_chain(model) is None
    if os.environ.get("SPFP_COMPILE") == "1":  # the extension's own limit: 16 joints
        assert serial_chain(_chain_of([pin.JointModelRZ()] * 16)) is not None
    long_arm = _chain_of([pin.JointModelRZ()] * 17)
    assert chain_params(long_arm) is not None and serial_chain(long_arm) is None
    assert ArmPlant(long_arm, np.zeros(17), np.zeros(17)).chain is None
    monkeypatch.setenv("SPFP_PLANT", "pinocchio")
    assert serial_chain(arm) is None and ArmPlant(arm, np.zeros(4), np.zeros(4)).chain is None
