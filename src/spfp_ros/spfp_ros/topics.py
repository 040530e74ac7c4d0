"""Contract topics: names, message types and QoS.

QoS choices:
- plant states, commands and path states: reliable, keep last 10, volatile. Lockstep needs every message
  (a lost one would be waited for; the plant republishes its state until commands arrive, so a message
  lost at start-up is recovered); depth 10 absorbs bursts without holding stale data.
- /clock: reliable, keep last 10 (compatible with rclpy's and rosbag2's best-effort or reliable readers).
- /sync/status: reliable, keep last 10.
- /manipulator/robot_description: reliable, transient local, depth 1 (a late RViz still gets the URDF).
"""

from __future__ import annotations

from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from spfp_msgs.msg import PathState, SyncStatus, UnicycleCommand

CLOCK = "/clock"
UNICYCLE_ODOM = "/unicycle/odom"
UNICYCLE_CMD = "/unicycle/cmd"
UNICYCLE_PATH = "/unicycle/path_state"
ARM_JOINTS = "/manipulator/joint_states"
ARM_CMD = "/manipulator/cmd"
ARM_PATH = "/manipulator/path_state"
SYNC_STATUS = "/sync/status"
ROBOT_DESCRIPTION = "/manipulator/robot_description"

TYPES = {
    CLOCK: Clock,
    UNICYCLE_ODOM: Odometry,
    UNICYCLE_CMD: UnicycleCommand,
    UNICYCLE_PATH: PathState,
    ARM_JOINTS: JointState,
    ARM_CMD: JointState,
    ARM_PATH: PathState,
    SYNC_STATUS: SyncStatus,
}

STREAM_QOS = QoSProfile(
    reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=10,
    durability=DurabilityPolicy.VOLATILE,
)  # fmt: skip
LATCHED_QOS = QoSProfile(
    reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=1,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)  # fmt: skip

__all__ = ["LATCHED_QOS", "STREAM_QOS", "TYPES", "String"]
