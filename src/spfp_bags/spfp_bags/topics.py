"""The contract topics of spfp: names, types, and how a run's state becomes messages (SI, REP-103)."""

from __future__ import annotations

import math

import numpy as np
from spfp_ros.topics import TYPES


def type_name(cls: type) -> str:
    """ROS 2 type name of a generated message class, e.g. "nav_msgs/msg/Odometry"."""
    return f"{cls.__module__.split('.')[0]}/msg/{cls.__name__}"


# The contract topics and their types, from the nodes' own table (spfp_ros.topics).
TOPICS: dict[str, str] = {topic: type_name(cls) for topic, cls in TYPES.items()}

ODOM_FRAME = "odom"
UNICYCLE_FRAME = "unicycle/base_link"
ARM_BASE_FRAME = "manipulator/base_link"


def stamp_ns(t: float) -> int:
    """Simulated time t [s] as integer nanoseconds."""
    return int(round(t * 1e9))


def yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by yaw [rad] about z."""
    return 0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)


def quaternion_yaw(x: float, y: float, z: float, w: float) -> float:
    """Yaw [rad] of a quaternion (x, y, z, w)."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


ZERO36 = np.zeros(36)
