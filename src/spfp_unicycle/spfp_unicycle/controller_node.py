"""/unicycle_controller: path following (6)-(14) and synchronization (19)-(27) of the unicycle.

Subscribes /unicycle/odom (its plant) and /manipulator/path_state (its peer); publishes
/unicycle/path_state and /unicycle/cmd. The control law is spfp_core.unicycle_control."""

from __future__ import annotations

from typing import Any

from nav_msgs.msg import Odometry
from spfp_ros.controller_node import SyncedControllerNode
from spfp_ros.convert import MalformedMessageError
from spfp_ros.node_main import run_node
from spfp_ros.topics import ARM_PATH, STREAM_QOS, UNICYCLE_CMD, UNICYCLE_ODOM, UNICYCLE_PATH, loop_qos

from spfp_core.sync_control import SyncOutput
from spfp_core.unicycle_control import MODE_STARTUP, UnicycleController, UnicyclePath
from spfp_msgs.msg import UnicycleCommand
from spfp_ros import cdr, cdr_write

DEGRADED_SPEED = 0.01  # [m/s], far outside M_delta (radius 3e-4) and a third of the start-up speed


class UnicycleControllerNode(SyncedControllerNode):
    ORIGIN = 0
    OWN_PATH = UNICYCLE_PATH
    PEER_PATH = ARM_PATH
    FRAME = "odom"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("unicycle_controller", **kwargs)
        self.ctrl = UnicycleController(self.curve_a, self.sc.unicycle_gains)
        self.cmd_pub = self.create_publisher(UnicycleCommand, UNICYCLE_CMD, STREAM_QOS)
        self.create_subscription(Odometry, UNICYCLE_ODOM, self._on_odom, loop_qos(self.mode), raw=True)  # see cdr.py

    def _on_odom(self, buf: bytes) -> None:
        try:
            ns, x = cdr.odometry(buf)
        except MalformedMessageError as err:
            self.dropped += 1
            self.get_logger().warning(f"dropped odometry ({self.dropped} so far): {err}", throttle_duration_sec=1.0)
            return
        self._x = x  # for the markers
        self.handle_state(ns, lambda: self.ctrl.observe(x))

    def default_degraded_speed(self) -> float:
        """A creep, not rest: the unicycle's transversal feedback is singular at rest (M_delta)."""
        return DEGRADED_SPEED

    def reset_robot(self) -> None:
        self.ctrl = UnicycleController(self.curve_a, self.sc.unicycle_gains)  # a restarted plant: start-up law

    def marker_values(self, obs: UnicyclePath) -> tuple[list[float], float, float | None]:
        x = self._x
        return [x.x1, x.x2], obs.eta1, x.x3

    def own_eta(self, obs: UnicyclePath) -> tuple[float, float]:
        return obs.eta1, obs.eta2

    def unicycle_starting(self, obs: UnicyclePath, peer: cdr.PeerState | None) -> bool:
        return self.ctrl.mode == MODE_STARTUP

    def pick(self, so: SyncOutput) -> float:
        return so.va

    def path_values(self, obs: UnicyclePath) -> tuple[float, float, list[float], float, int]:
        return obs.eta1, obs.eta2, [obs.l, obs.xi2], obs.distance, self.ctrl.mode

    def make_command(self, obs: UnicyclePath, v_par: float, stamp_ns: int) -> bytes:
        u = self.ctrl.command(obs, v_par)
        return cdr_write.unicycle_command(stamp_ns, "unicycle/base_link", float(u.u1), float(u.u2))

    def publish_command(self, cmd: bytes) -> None:
        self.cmd_pub.publish(cmd)


def main() -> None:
    run_node(UnicycleControllerNode)


if __name__ == "__main__":
    main()
