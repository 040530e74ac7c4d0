"""/unicycle_controller: path following (6)-(14) and synchronization (19)-(27) of the unicycle.

Subscribes /unicycle/odom (its plant) and /manipulator/path_state (its peer); publishes
/unicycle/path_state and /unicycle/cmd. For a team scenario, the unicycle member `member` (the node named
<member>_controller by the launcher): <member>/odom, every teammate's <mate>/path_state, <member>/path_state,
<member>/cmd. The control law is spfp_core.team.robots.UnicycleRobot."""

from __future__ import annotations

from typing import Any

from nav_msgs.msg import Odometry
from spfp_ros.controller_node import SyncedControllerNode
from spfp_ros.node_main import run_node
from spfp_ros.topics import STREAM_QOS, loop_qos

from spfp_core.robots.unicycle.control import UnicyclePath
from spfp_core.robots.unicycle.model import UnicycleInput, UnicycleState
from spfp_core.runs.team_run import team_member_session
from spfp_core.team.pair import unicycle_member
from spfp_core.team.robots import UNICYCLE_DEGRADED_SPEED
from spfp_core.team.session import MemberSession
from spfp_msgs.msg import UnicycleCommand
from spfp_ros import cdr, cdr_write


class UnicycleControllerNode(SyncedControllerNode):
    KIND = "unicycle"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("unicycle_controller", **kwargs)
        self._x: UnicycleState | None = None
        self.base_frame = f"{self.role.name}/base_link"
        self.cmd_pub = self.create_publisher(UnicycleCommand, self.role.topics.cmd, STREAM_QOS)
        self.create_subscription(Odometry, self.role.topics.state, self.on_state_message, loop_qos(self.mode), raw=True)

    def make_session(self, settings: Any, initial: Any) -> MemberSession:
        if self.team is not None:
            return team_member_session(self.team, self.role.index, settings, initial, shared=self.shared_law)
        return unicycle_member(self.sc, settings, initial=initial)

    def degraded_speed(self) -> float:
        return UNICYCLE_DEGRADED_SPEED

    def decode_state(self, buf: bytes) -> tuple[int, UnicycleState]:
        ns, x = cdr.odometry(buf)
        self._x = x  # for the markers
        return ns, x

    def publish_command(self, stamp_ns: int, u: UnicycleInput) -> None:
        self.cmd_pub.publish(cdr_write.unicycle_command(stamp_ns, self.base_frame, float(u.u1), float(u.u2)))

    def marker_values(self, obs: UnicyclePath) -> tuple[list[float], float, float | None]:
        x = self._x
        return [x.x1, x.x2], obs.eta1, x.x3


def main() -> None:
    run_node(UnicycleControllerNode)


if __name__ == "__main__":
    main()
