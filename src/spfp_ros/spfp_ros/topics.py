"""Contract topics: names, message types and QoS.

QoS choices:
- plant states, commands, path states, /clock and /sync/status: reliable, keep last 1000, volatile.
  Lockstep needs every message (a lost one would be waited for; the plant republishes its state until
  commands arrive, so a message lost at start-up is recovered), and a recorder that falls behind for a
  moment must not lose any: a reliable writer drops unacknowledged samples once its history is full, so
  the history holds one second at 1 kHz. Readers of the control loop itself keep the same depth; they
  only ever look at the newest stamps.
- realtime mode: the control loop's own readers (plant states, commands, the peer's path states) are
  best effort, keep last 10: a late sample is worth less than the next one, and a reliable reader would
  hold every later sample back until a lost one is repaired (on a lossy network, for up to the writers'
  heartbeat period). The writers stay reliable, so a recorder still gets every message.
- /manipulator/robot_description and /spfp/scenario: reliable, transient local, depth 1 (a late RViz
  still gets the URDF, a late recorder the scenario).
"""

from __future__ import annotations

from typing import NamedTuple

from nav_msgs.msg import Odometry
from rclpy.duration import Duration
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
# the scenario each controller runs (std_msgs/String, its YAML as run), latched: any recorder stores it
SCENARIO = "/spfp/scenario"


class MemberTopics(NamedTuple):
    """A member's topics, relative to its node's namespace: its plant state (nav_msgs/Odometry for a unicycle,
    sensor_msgs/JointState for a manipulator), its command, its path state; its robot's frame."""

    kind: str
    state: str
    cmd: str
    path: str
    frame: str


def member_topics(member: str, kind: str) -> MemberTopics:
    """The topics of member `member` of kind "unicycle" or "manipulator": for the pair's members, in the root
    namespace, /unicycle/odom, /manipulator/joint_states, ... (the constants above)."""
    state = f"{member}/odom" if kind == "unicycle" else f"{member}/joint_states"
    return MemberTopics(kind, state, f"{member}/cmd", f"{member}/path_state", f"{member}/base_link")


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
    reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=1000,
    durability=DurabilityPolicy.VOLATILE,
)  # fmt: skip
REALTIME_LOOP_QOS = QoSProfile(
    reliability=ReliabilityPolicy.BEST_EFFORT, history=HistoryPolicy.KEEP_LAST, depth=10,
    durability=DurabilityPolicy.VOLATILE,
)  # fmt: skip


def loop_qos(mode: str) -> QoSProfile:
    """QoS of a control-loop subscription in `mode` (lockstep or realtime)."""
    return REALTIME_LOOP_QOS if mode == "realtime" else STREAM_QOS


def path_qos(mode: str, offered: bool, deadline_s: float | None) -> QoSProfile:
    """A path state's writer (`offered`) or the peer's reader. In realtime they carry a QoS deadline, the
    watchdog's second signal: the writer offers 2 control periods, the reader requests peer_timeout (>= 2
    periods, so they always match); `deadline_s` None: none (a reader that accepts a bag player)."""
    if mode != "realtime":
        return STREAM_QOS
    base = STREAM_QOS if offered else loop_qos(mode)
    if deadline_s is None:
        return base
    return QoSProfile(
        reliability=base.reliability, history=base.history, depth=base.depth, durability=base.durability,
        deadline=Duration(nanoseconds=int(round(deadline_s * 1e9))),
    )  # fmt: skip


# [s, wall] how long lockstep waits for a step's message before it stops waiting: a controller for its peer's
# path state (peer_wait), the plant for a command (command_timeout: one second more, so that the surviving
# robot's forced command comes first). A loaded host can stall a process for over a second, and waiting
# costs nothing in simulated time; a dead node holds the team this long before the survivor goes on alone.
LOCKSTEP_WAIT = 5.0

LATCHED_QOS = QoSProfile(
    reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=1,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)  # fmt: skip

# a recorder's progress (builtin_interfaces/Time: every stream's messages up to this stamp are in the bag),
# the credit a lockstep plant waits for: only the newest matters
PROGRESS_QOS = QoSProfile(
    reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=1,
    durability=DurabilityPolicy.VOLATILE,
)  # fmt: skip

__all__ = ["LATCHED_QOS", "PROGRESS_QOS", "LOCKSTEP_WAIT", "STREAM_QOS", "TYPES", "String"]
