"""spfp_ros.cdr against rclpy's own serialization: every field decoded as rclpy encodes it, and every
damaged buffer rejected with MalformedMessageError (never another exception, never a NaN)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from spfp_ros.convert import MalformedMessageError, fill_config, to_stamp, yaw_to_quaternion

from spfp_core.sync.config import SyncConfig
from spfp_msgs.msg import PathState, UnicycleCommand
from spfp_ros import cdr

pytestmark = pytest.mark.ros

NAMES = ["joint1", "joint2", "joint3", "joint4"]
rng = np.random.default_rng(7)


def _odom(x: float, y: float, yaw: float, v: float, frame: str = "odom") -> Odometry:
    m = Odometry()
    m.header.stamp = to_stamp(12_345_678_901)
    m.header.frame_id = frame
    m.child_frame_id = "unicycle/base_link"
    m.pose.pose.position.x, m.pose.pose.position.y = x, y
    _, _, m.pose.pose.orientation.z, m.pose.pose.orientation.w = yaw_to_quaternion(yaw)
    m.pose.covariance = rng.normal(size=36)
    m.twist.twist.linear.x = v
    m.twist.covariance = rng.normal(size=36)
    return m


@pytest.mark.parametrize("frame", ["", "o", "odom", "a_frame_of_odd_length"])
def test_odometry_fields(frame: str) -> None:
    for _ in range(20):
        x, y, yaw, v = rng.normal(size=4)
        ns, st = cdr.odometry(serialize_message(_odom(x, y, yaw, v, frame)))
        assert ns == 12_345_678_901
        assert (st.x1, st.x2, st.x4) == (x, y, v)
        assert math.isclose(math.cos(st.x3), math.cos(yaw), abs_tol=1e-12)
        assert math.isclose(math.sin(st.x3), math.sin(yaw), abs_tol=1e-12)


def test_joint_state_and_command() -> None:
    q, v, tau = rng.normal(size=(3, 4))
    js = JointState(name=NAMES, position=q.tolist(), velocity=v.tolist(), effort=tau.tolist())
    js.header.stamp = to_stamp(3_000_000_001)
    js.header.frame_id = "manipulator/base_link"
    buf = serialize_message(js)
    ns, q2, v2 = cdr.joint_positions(buf, NAMES)
    assert ns == 3_000_000_001 and q2.tolist() == q.tolist() and v2.tolist() == v.tolist()
    ns, tau2 = cdr.joint_efforts(buf, NAMES)
    assert tau2.tolist() == tau.tolist()
    with pytest.raises(MalformedMessageError, match="expected joints"):
        cdr.joint_positions(buf, NAMES[::-1])
    with pytest.raises(MalformedMessageError, match="expected efforts"):
        cdr.joint_efforts(serialize_message(JointState(name=NAMES, effort=[1.0])), NAMES)


def test_unicycle_command() -> None:
    m = UnicycleCommand(u1=-0.125, u2=2.5)
    m.header.stamp = to_stamp(7)
    assert cdr.unicycle_command(serialize_message(m)) == (7, -0.125, 2.5)


def test_path_state_and_config() -> None:
    cfg = SyncConfig("circle", "circle", (0.2, 0.4, 0.1), (0.05, 0.025, 10.0), 3, 25_000_000_000, 1)
    m = PathState(eta1=0.3, eta2=0.05, path_length=0.41386, xi=[1e-4, -2e-5], distance=1e-4, mode=2)
    m.header.stamp = to_stamp(25_001_000_000)
    m.header.frame_id = "odom"
    fill_config(m, cfg)
    peer, got = cdr.path_state(serialize_message(m))
    assert got == cfg
    assert peer == cdr.PeerState(25_001_000_000, 0.3, 0.05, 0.41386, (1e-4, -2e-5), 1e-4, 2)


def test_non_finite_values_are_rejected() -> None:
    with pytest.raises(MalformedMessageError, match="non-finite"):
        cdr.odometry(serialize_message(_odom(float("nan"), 0.0, 0.0, 0.0)))
    with pytest.raises(MalformedMessageError, match="non-finite"):
        cdr.unicycle_command(serialize_message(UnicycleCommand(u1=float("inf"))))
    m = PathState(path_length=1.0, xi=[0.0, float("nan")])
    fill_config(m, SyncConfig("line", "line", (1.0, 1.0), (0.05, 0.0, 1.0), 0, 0, 0))
    with pytest.raises(MalformedMessageError, match="non-finite"):
        cdr.path_state(serialize_message(m))


def test_wrong_encapsulation_and_truncation() -> None:
    buf = serialize_message(_odom(0.1, 0.2, 0.3, 0.4))
    with pytest.raises(MalformedMessageError, match="not a CDR message"):
        cdr.odometry(b"\x00\x07" + buf[2:])
    with pytest.raises(MalformedMessageError, match="not a CDR message"):
        cdr.odometry(b"")
    for n in (4, 11, 20, 100, len(buf) - 1):
        with pytest.raises(MalformedMessageError, match="truncated|does not fit|NUL"):
            cdr.odometry(buf[:n])


def test_big_endian_is_read_too() -> None:
    # a hand-built CDR_BE UnicycleCommand: stamp (1 s, 2 ns), frame_id "", u1, u2
    import struct

    body = struct.pack(">iI", 1, 2) + struct.pack(">I", 1) + b"\x00" + b"\x00" * 3 + struct.pack(">dd", 0.5, -1.5)
    assert cdr.unicycle_command(b"\x00\x00\x00\x00" + body) == (1_000_000_002, 0.5, -1.5)


@pytest.mark.parametrize(
    "decode, msg",
    [
        (cdr.odometry, _odom(0.1, 0.2, 0.3, 0.4)),
        (lambda b: cdr.joint_positions(b, NAMES), JointState(name=NAMES, position=[0.1] * 4, velocity=[0.0] * 4)),
        (cdr.path_state, PathState(path_length=1.0, xi=[0.0, 0.0], constraint="line", constraint_kind="line")),
        (cdr.unicycle_command, UnicycleCommand(u1=1.0, u2=2.0)),
    ],
)
def test_random_damage_only_raises_malformed(decode, msg) -> None:  # noqa: ANN001
    """Bounded fuzz (2000 damaged copies each): flipped bytes, cut tails, inflated lengths."""
    buf = bytearray(serialize_message(msg))
    r = np.random.default_rng(11)
    for _ in range(2000):
        b = bytearray(buf)
        for i in r.integers(0, len(b), size=r.integers(1, 4)):
            b[i] = int(r.integers(0, 256))
        if r.random() < 0.3:
            b = b[: r.integers(0, len(b))]
        try:
            out = decode(bytes(b))
        except MalformedMessageError:
            continue
        flat = [x for x in _floats(out)]
        assert all(math.isfinite(x) for x in flat)


def _floats(obj):  # noqa: ANN001, ANN202
    if isinstance(obj, float):
        yield obj
    elif isinstance(obj, np.ndarray):
        yield from obj.tolist()
    elif isinstance(obj, tuple):
        for o in obj:
            yield from _floats(o)
