"""Any serial arm from its URDF (issue 31): real robot models of example-robot-data load with their tool
frame and locked joints, their C dynamics and kinematics equal Pinocchio's, and what is not such an arm is
refused naming the joint, frame or field."""

from __future__ import annotations

import os

import numpy as np
import pinocchio as pin
import pytest

from spfp_core.errors import ConfigError
from spfp_core.robots.arm.model import ArmKinematics, ArmModel, inverse_kinematics, read_actuators
from spfp_core.robots.arm.serial_chain import serial_chain
from spfp_core.robots.arm.urdf_paths import resolve_urdf
from spfp_core.runs.scenario import default_urdf

built = pytest.mark.skipif(os.environ.get("SPFP_COMPILE") != "1", reason="built without SPFP_COMPILE=1 (no C chain)")

ROBOTS = "package://example-robot-data/robots/"
ARMS = {  # URDF, tool frame, locked joints, joints driven
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0", {}, 6),
    "panda": (
        "panda_description/urdf/panda.urdf",
        "panda_hand_tcp",
        {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02},
        7,
    ),
    "so101": ("so_arm_description/urdf/so101.urdf", "gripper_frame_link", {"gripper": 0.0}, 5),
}


def load(name: str, **changes: object) -> ArmModel:
    urdf, tool, locked, _ = ARMS[name]
    kw: dict = {"tool": tool, "locked": locked, **changes}
    return ArmModel.from_urdf(resolve_urdf(ROBOTS + urdf), **kw)


@pytest.mark.parametrize("name", sorted(ARMS))
def test_a_real_arm_loads_with_its_joints_limits_and_tool(name):
    urdf, tool, locked, n = ARMS[name]
    arm = load(name)
    assert arm.n == n == len(arm.joint_names) and arm.tool == tool
    assert not set(locked) & set(arm.joint_names)
    # the URDF's own limits, joint by joint
    want = pin.buildModelFromUrdf(str(resolve_urdf(ROBOTS + urdf)))
    for i, joint in enumerate(arm.joint_names):
        j = want.joints[want.getJointId(joint)]
        assert arm.effort_limit[i] == want.effortLimit[j.idx_v]
        assert arm.lower_limit[i] == want.lowerPositionLimit[j.idx_q] < arm.upper_limit[i]
    # the tool point moves in 3-D (its Jacobian has rank 3) away from the limits
    kin = ArmKinematics(arm)
    q = 0.3 * (np.clip(arm.lower_limit, -2, 2) + np.clip(arm.upper_limit, -2, 2)) + 0.2
    _, jac, _ = kin.output(q, np.zeros(n))
    assert jac.shape == (3, n) and np.linalg.svd(jac, compute_uv=False)[-1] > 1e-3


def test_a_locked_joint_holds_its_value_in_the_model():
    """The Panda's tool point with the fingers locked wide equals the full model's with them there."""
    arm = load("panda")
    full = pin.buildModelFromUrdf(str(resolve_urdf(ROBOTS + ARMS["panda"][0])))
    q = np.array([0.1, -0.4, 0.2, -2.0, 0.3, 1.6, 0.5])
    qf = np.concatenate([q, [0.02, 0.02]])
    data = full.createData()
    pin.framesForwardKinematics(full, data, qf)
    want = data.oMf[full.getFrameId("panda_hand_tcp")].translation
    assert np.allclose(ArmKinematics(arm).position(q), want, atol=1e-12)
    # the fingers' mass is now the hand's: gravity torques equal the full model's
    g_full = pin.computeGeneralizedGravity(full, full.createData(), qf)[:7]
    assert np.allclose(pin.computeGeneralizedGravity(arm.model, arm.model.createData(), q), g_full, atol=1e-9)


@built
@pytest.mark.parametrize("name", sorted(ARMS))
def test_the_c_chain_covers_a_real_arm_and_equals_pinocchio(name):
    arm = load(name)
    chain = serial_chain(arm)
    assert chain is not None and chain.joints == arm.n
    rng = np.random.default_rng(1)
    data, fid = arm.model.createData(), arm.frame_id
    for _ in range(100):
        q, v, tau = rng.uniform(-2, 2, arm.n), rng.uniform(-2, 2, arm.n), rng.uniform(-10, 10, arm.n)
        want = pin.aba(arm.model, data, q, v, tau - arm.damping * v)
        got = np.array(chain.aba(q.tolist(), v.tolist(), (tau - arm.damping * v).tolist()))
        assert np.allclose(got, want, rtol=1e-10, atol=1e-10 * np.abs(want).max())
        y, jac, _ = chain.point(q.tolist(), v.tolist())
        pin.framesForwardKinematics(arm.model, data, q)
        assert np.allclose(y, data.oMf[fid].translation, atol=1e-12)
        pj = pin.computeFrameJacobian(arm.model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
        assert np.allclose(np.array(jac).reshape(3, -1), pj, atol=1e-12)


@pytest.mark.parametrize("name", sorted(ARMS))
def test_inverse_kinematics_reaches_a_point_of_the_arm(name):
    arm = load(name)
    kin = ArmKinematics(arm)
    q_true = 0.4 * (np.clip(arm.lower_limit, -2, 2) + np.clip(arm.upper_limit, -2, 2)) + 0.1
    target = kin.position(q_true)
    q = inverse_kinematics(kin, target, q_true + 0.05)
    assert np.linalg.norm(kin.position(q) - target) < 1e-11


def test_uncertainty_draws_one_factor_per_joint_and_link():
    arm = load("ur5")
    other = arm.with_uncertainty(np.random.default_rng(0), 0.01, 0.01, 0.005)
    masses = np.array([i.mass for i in arm.model.inertias[1:]])
    drawn = np.array([i.mass for i in other.model.inertias[1:]])
    assert drawn.shape == (6,) and np.all(np.abs(drawn / masses - 1) <= 0.005) and np.any(drawn != masses)


def test_the_papers_arm_is_unchanged():
    arm = ArmModel.from_urdf(default_urdf())
    assert arm.n == 4 and arm.tool == "wrist" and arm.joint_names[0] == "base_yaw"
    acts = read_actuators(default_urdf().read_text())
    assert arm.model.armature.tolist() == [acts[n].reflected_inertia for n in arm.joint_names]
    assert min(arm.model.armature) > 0 and np.all(np.isfinite(arm.lower_limit))


URDF = """<robot name="t">
  <link name="base"/>{links}
</robot>"""


def chain_urdf(tmp_path, joints: list[tuple[str, str, str, str]]) -> str:
    """A URDF of unit links: each joint (name, type, parent, child)."""
    links, seen = "", {"base"}
    for name, kind, parent, child in joints:
        if child not in seen:
            links += f"""
  <link name="{child}"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0"
    iyz="0"/></inertial></link>"""
            seen.add(child)
        effort = "0" if name.startswith("weak") else "5"
        limit = "" if kind == "continuous" else f'<limit lower="-2" upper="2" effort="{effort}" velocity="1"/>'
        links += f"""
  <joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>{limit}</joint>"""
    path = tmp_path / "t.urdf"
    path.write_text(URDF.format(links=links))
    return str(path)


def test_a_continuous_joint_is_one_coordinate_without_position_limits(tmp_path):
    path = chain_urdf(
        tmp_path, [("a", "continuous", "base", "l1"), ("b", "revolute", "l1", "l2"), ("c", "revolute", "l2", "l3")]
    )
    arm = ArmModel.from_urdf(path, tool="l3")
    assert arm.model.nq == arm.model.nv == 3
    assert arm.lower_limit[0] == -np.inf and arm.upper_limit[0] == np.inf and arm.effort_limit[0] == np.inf
    assert arm.lower_limit[1] == -2.0 and arm.effort_limit[1] == 5.0


@pytest.mark.parametrize(
    "joints, tool, locked, field, words",
    [
        ([("a", "revolute", "base", "l1"), ("b", "revolute", "l1", "l2"), ("c", "revolute", "l2", "l3")],
         "l4", {}, "manipulator.tool", "no frame named 'l4'"),
        ([("a", "revolute", "base", "l1"), ("b", "revolute", "l1", "l2"), ("c", "revolute", "l2", "l3")],
         "l2", {}, "manipulator.tool", "has 2 revolute joint(s) (a, b); it needs at least 3"),
        ([("a", "revolute", "base", "l1"), ("b", "revolute", "l1", "l2"), ("c", "revolute", "l2", "l3")],
         "l3", {"d": 0.0}, "manipulator.locked.d", "no joint of that name"),
        ([("a", "revolute", "base", "l1"), ("b", "revolute", "l1", "l2"), ("c", "revolute", "l2", "l3")],
         "l3", {"b": float("nan")}, "manipulator.locked.b", "finite"),
        ([("a", "revolute", "base", "l1"), ("b", "prismatic", "l1", "l2"), ("c", "revolute", "l2", "l3")],
         "l3", {}, "manipulator.urdf", "joint 'b' is prismatic"),
        ([("a", "revolute", "base", "l1"), ("b", "revolute", "l1", "l2"), ("c", "revolute", "l2", "l3"),
          ("f", "revolute", "l1", "l4")],
         "l3", {}, "manipulator.urdf", "branches off the chain at 'a'"),
        ([("a", "revolute", "base", "l1"), ("weak", "revolute", "l1", "l2"), ("c", "revolute", "l2", "l3")],
         "l3", {}, "manipulator.urdf", "joint 'weak' has effort limit 0"),
    ],
)  # fmt: skip
def test_what_is_not_a_serial_arm_is_refused_naming_it(tmp_path, joints, tool, locked, field, words):
    path = chain_urdf(tmp_path, joints)
    with pytest.raises(ConfigError) as err:
        ArmModel.from_urdf(path, tool=tool, locked=locked)
    assert err.value.field == field and words in str(err.value), str(err.value)


def test_locking_the_branch_or_the_fingers_makes_an_arm(tmp_path):
    path = chain_urdf(
        tmp_path,
        [("a", "revolute", "base", "l1"), ("b", "revolute", "l1", "l2"), ("c", "revolute", "l2", "l3"),
         ("f", "prismatic", "l1", "l4")],
    )  # fmt: skip
    assert ArmModel.from_urdf(path, tool="l3", locked={"f": 0.01}).joint_names == ["a", "b", "c"]
    with pytest.raises(ConfigError, match="joint 'panda_finger_joint1' is prismatic"):
        load("panda", locked={})


def test_a_package_uri_names_where_it_looked(monkeypatch):
    with pytest.raises(ConfigError, match="package 'no-such-robots' of 'package://no-such-robots/a.urdf' not found"):
        resolve_urdf("package://no-such-robots/a.urdf")
    with pytest.raises(ConfigError, match="is not package://<package>/<path>"):
        resolve_urdf("package://alone")
    assert resolve_urdf(ROBOTS + ARMS["ur5"][0]).is_file()
