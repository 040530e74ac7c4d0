"""Messages <-> library values. Every incoming message is checked: a NaN, an infinity or a wrong size
raises MalformedMessageError (the node drops and counts it), so nothing non-finite reaches a controller."""

from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Time
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from spfp_core.sync_config import SyncConfig
from spfp_core.unicycle import UnicycleState
from spfp_msgs.msg import PathState


class MalformedMessageError(ValueError):
    """An incoming message with a non-finite or missing value."""


def stamp_ns(stamp: Time) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def to_stamp(ns: int) -> Time:
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def _finite(values, what: str) -> None:
    if not all(math.isfinite(v) for v in values):
        raise MalformedMessageError(f"{what}: non-finite value in {list(values)}")


def yaw_to_quaternion(yaw: float) -> tuple[float, float, float, float]:
    return 0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)


def odom_to_state(msg: Odometry) -> UnicycleState:
    """x_a of (1) from odometry: (x, y, yaw, forward speed)."""
    p, o = msg.pose.pose.position, msg.pose.pose.orientation
    vals = (p.x, p.y, o.x, o.y, o.z, o.w, msg.twist.twist.linear.x)
    _finite(vals, "odometry")
    yaw = math.atan2(2.0 * (o.w * o.z + o.x * o.y), 1.0 - 2.0 * (o.y * o.y + o.z * o.z))
    return UnicycleState(p.x, p.y, yaw, msg.twist.twist.linear.x)


def joints_to_arrays(msg: JointState, names: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """(q, qdot) in the order of `names`."""
    if list(msg.name) != names or len(msg.position) != len(names) or len(msg.velocity) != len(names):
        raise MalformedMessageError(f"joint state: expected joints {names} with positions and velocities")
    q, v = np.array(msg.position, dtype=float), np.array(msg.velocity, dtype=float)
    _finite(q.tolist() + v.tolist(), "joint state")
    return q, v


def efforts(msg: JointState, names: list[str]) -> np.ndarray:
    if list(msg.name) != names or len(msg.effort) != len(names):
        raise MalformedMessageError(f"joint command: expected efforts for {names}")
    tau = np.array(msg.effort, dtype=float)
    _finite(tau.tolist(), "joint command")
    return tau


def config_of(msg: PathState) -> SyncConfig:
    params = tuple(float(x) for x in msg.constraint_params)
    prof = tuple(float(x) for x in msg.profile)
    _finite(params + prof, "path state config")
    return SyncConfig(
        msg.constraint, msg.constraint_kind, params, prof, int(msg.config_version), int(msg.config_effective_ns),
        int(msg.config_origin),
    )  # fmt: skip


def fill_config(msg: PathState, cfg: SyncConfig) -> None:
    msg.constraint = cfg.name
    msg.constraint_kind = cfg.kind
    msg.constraint_params = [float(x) for x in cfg.params]
    msg.profile = [float(x) for x in cfg.profile]
    msg.config_version = cfg.version
    msg.config_origin = cfg.origin
    msg.config_effective_ns = cfg.effective_ns


def check_path_state(msg: PathState) -> None:
    _finite((msg.eta1, msg.eta2, msg.path_length, msg.distance, *msg.xi), "path state")
