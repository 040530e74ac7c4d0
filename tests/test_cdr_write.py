"""spfp_ros.cdr_write against rclpy's own deserialization: every encoded message reads back, through
rclpy (the C type support the subscribers use) and through spfp_ros.cdr, as the message it describes.
(Byte equality with serialize_message is not the test: rclpy leaves its padding bytes uninitialized.)"""

from __future__ import annotations

import numpy as np
import pytest
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from spfp_ros.convert import stamp_ns, yaw_to_quaternion

from spfp_core.sync.config import SyncConfig
from spfp_msgs.msg import PathState, SyncStatus, UnicycleCommand
from spfp_ros import cdr, cdr_write

pytestmark = pytest.mark.ros

rng = np.random.default_rng(11)
FRAMES = ["", "o", "odom", "a_frame_of_odd_length"]


@pytest.mark.parametrize("frame", FRAMES)
def test_odometry(frame: str) -> None:
    for _ in range(10):
        x, y, yaw, v, w = rng.normal(size=5)
        ns = int(rng.integers(0, 2**40))
        buf = cdr_write.odometry(ns, frame, "unicycle/base_link", (x, y, 0.0), yaw_to_quaternion(yaw), v, w)
        m = deserialize_message(buf, Odometry)
        assert stamp_ns(m.header.stamp) == ns and m.header.frame_id == frame
        assert m.child_frame_id == "unicycle/base_link"
        p = m.pose.pose
        assert (p.position.x, p.position.y, p.position.z) == (x, y, 0.0)
        assert (p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w) == yaw_to_quaternion(yaw)
        assert m.twist.twist.linear.x == v and m.twist.twist.angular.z == w
        assert not np.any(m.pose.covariance) and not np.any(m.twist.covariance)
        got_ns, st = cdr.odometry(buf)
        assert got_ns == ns and st.x1 == x and st.x2 == y and st.x4 == v
        assert abs(np.angle(np.exp(1j * (st.x3 - yaw)))) < 1e-12


@pytest.mark.parametrize("n", [0, 1, 3, 4])
@pytest.mark.parametrize("frame", FRAMES)
def test_joint_state(n: int, frame: str) -> None:
    names = [f"j{i}" * (i + 1) for i in range(n)]
    for pos, vel, eff in [((), (), ()), (rng.normal(size=n), rng.normal(size=n), ()), ((), (), rng.normal(size=n))]:
        buf = cdr_write.joint_state(5_000_000_007, frame, names, list(pos), list(vel), list(eff))
        m = deserialize_message(buf, JointState)
        assert stamp_ns(m.header.stamp) == 5_000_000_007 and m.header.frame_id == frame
        assert list(m.name) == names
        assert list(m.position) == list(pos) and list(m.velocity) == list(vel) and list(m.effort) == list(eff)
        js = cdr.joint_state(buf)
        assert js.names == tuple(names) and js.position == tuple(pos) and js.effort == tuple(eff)


def test_unicycle_command_clock_and_status() -> None:
    buf = cdr_write.unicycle_command(1_500_000_000, "unicycle/base_link", 0.25, -1.5)
    m = deserialize_message(buf, UnicycleCommand)
    assert (stamp_ns(m.header.stamp), m.header.frame_id, m.u1, m.u2) == (
        1_500_000_000,
        "unicycle/base_link",
        0.25,
        -1.5,
    )
    assert cdr.unicycle_command(buf) == (1_500_000_000, 0.25, -1.5)
    assert stamp_ns(deserialize_message(cdr_write.clock(25_000_000_001), Clock).clock) == 25_000_000_001
    vals = tuple(rng.normal(size=6))
    s = deserialize_message(cdr_write.sync_status(7, "odom", "circle", "circle", vals, 1, 0.125), SyncStatus)
    assert (s.constraint, s.kind, stamp_ns(s.header.stamp)) == ("circle", "circle", 7)
    assert (s.g, s.e1, s.e2, s.e_v, s.v_ref, s.grad_norm) == vals
    assert (s.team, s.peer_age) == (SyncStatus.TEAM_PEER_LOST, 0.125)


@pytest.mark.parametrize("params", [(), (0.5,), (1.0, -2.0), (0.3, 0.4, 0.1)])
@pytest.mark.parametrize("xi", [[], [0.1, 0.2], [0.1, 0.2, 0.3, 0.4]])
def test_path_state(params: tuple, xi: list) -> None:
    cfg = SyncConfig("a name", "circle", params, (0.05, 0.01, 10.0), 7, 25_000_000_000, 1)
    buf = cdr_write.path_state(3_000_000_004, "odom", 1.25, 0.05, 9.5, xi, 1e-4, 2, cfg)
    m = deserialize_message(buf, PathState)
    assert (m.eta1, m.eta2, m.path_length, list(m.xi), m.distance, m.mode) == (1.25, 0.05, 9.5, xi, 1e-4, 2)
    assert (m.constraint, m.constraint_kind, tuple(m.constraint_params)) == ("a name", "circle", params)
    assert (tuple(m.profile), m.config_version, m.config_origin, m.config_effective_ns) == (
        cfg.profile, 7, 1, 25_000_000_000,
    )  # fmt: skip
    peer, got = cdr.path_state(buf)
    assert got == cfg and (peer.stamp_ns, peer.eta1, peer.xi) == (3_000_000_004, 1.25, tuple(xi))


def test_non_finite_is_refused() -> None:
    with pytest.raises(ValueError, match="non-finite"):
        cdr_write.unicycle_command(0, "", float("nan"), 0.0)
    with pytest.raises(ValueError, match="non-finite"):
        cdr_write.joint_state(0, "", ["a"], effort=[float("inf")])
