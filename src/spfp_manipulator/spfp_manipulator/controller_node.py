"""/manipulator_controller: transverse feedback linearization (7) and synchronization (19)-(27) of the arm.

Subscribes /manipulator/joint_states (its plant) and /unicycle/path_state (its peer); publishes
/manipulator/path_state, /manipulator/cmd (sensor_msgs/JointState, efforts [N m]), /sync/status, and the
URDF on /manipulator/robot_description (transient local). The control law is spfp_core.arm_control."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor
from sensor_msgs.msg import JointState
from spfp_ros.controller_node import SyncedControllerNode
from spfp_ros.convert import MalformedMessageError
from spfp_ros.node_main import run_node
from spfp_ros.topics import (
    ARM_CMD,
    ARM_JOINTS,
    ARM_PATH,
    LATCHED_QOS,
    ROBOT_DESCRIPTION,
    STREAM_QOS,
    UNICYCLE_PATH,
    loop_qos,
)
from std_msgs.msg import String

from spfp_core.arm_control import ArmController
from spfp_core.arm_model import ArmModel
from spfp_core.errors import ConfigError
from spfp_core.sync_control import SyncOutput
from spfp_msgs.msg import PathState
from spfp_ros import cdr, cdr_write

MODE_STARTUP = PathState.MODE_STARTUP


class ManipulatorControllerNode(SyncedControllerNode):
    ORIGIN = 1
    OWN_PATH = ARM_PATH
    PEER_PATH = UNICYCLE_PATH
    PUBLISH_STATUS = True
    FRAME = "manipulator/base_link"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("manipulator_controller", **kwargs)
        self.arm = ArmModel.from_urdf(self.sc.urdf)
        self.declare_parameter(
            "observer_bandwidth",
            float(self.sc.arm_gains.observer_bandwidth),
            ParameterDescriptor(
                read_only=True,
                description="[rad/s] the disturbance observer beyond the paper (0: the paper's controller)",
            ),
        )
        self.declare_parameter(
            "follow_peer",
            False,
            ParameterDescriptor(
                read_only=True,
                description="the unicycle's motion is given, not commanded by (19) (a bag played into the "
                "arm: launch --replay): the arm synchronizes alone, as during the unicycle's start-up",
            ),
        )
        follow = self.get_parameter("follow_peer").value
        if not isinstance(follow, bool):
            raise ConfigError("follow_peer", f"must be true or false, got {follow!r}")
        self.follow_peer = follow
        bw = self.get_parameter("observer_bandwidth").value
        if not isinstance(bw, float) or not math.isfinite(bw) or bw < 0:
            raise ConfigError("observer_bandwidth", f"must be a number >= 0 rad/s, got {bw!r}")
        gains = replace(self.sc.arm_gains, observer_bandwidth=bw)
        self.ctrl = ArmController(self.arm, self.curve_b, gains, self.sc.dt)  # ConfigError above 1 / period
        self.names = self.arm.joint_names
        self.cmd_pub = self.create_publisher(JointState, ARM_CMD, STREAM_QOS)
        self.desc_pub = self.create_publisher(String, ROBOT_DESCRIPTION, LATCHED_QOS)
        self.desc_pub.publish(String(data=self.arm.urdf_text))
        self.create_subscription(JointState, ARM_JOINTS, self._on_joints, loop_qos(self.mode), raw=True)  # see cdr.py

    def _on_joints(self, buf: bytes) -> None:
        try:
            ns, q, v, applied = cdr.joint_feedback(buf, self.names)
        except MalformedMessageError as err:
            self.dropped += 1
            self.get_logger().warning(f"dropped joint state ({self.dropped} so far): {err}", throttle_duration_sec=1.0)
            return
        self.handle_state(ns, lambda: (self.ctrl.observe(q, v), q, v, ns, applied))

    def reset_robot(self) -> None:
        if self.ctrl.observer is not None:  # a restarted plant: its mismatch is learnt again
            self.ctrl.observer.reset()

    def marker_values(self, obs: tuple) -> tuple[list[float], float, float | None]:
        return obs[0].y, obs[0].eta1, None

    def own_eta(self, obs: tuple) -> tuple[float, float]:
        return obs[0].eta1, obs[0].eta2

    def unicycle_starting(self, obs: Any, peer: cdr.PeerState | None) -> bool:
        return self.follow_peer or (peer is not None and peer.mode == MODE_STARTUP)

    def pick(self, so: SyncOutput) -> float:
        return so.vb

    def path_values(self, obs: tuple) -> tuple[float, float, list[float], float, int]:
        p = obs[0]
        return p.eta1, p.eta2, list(p.xi), p.distance, PathState.MODE_NORMAL_FORM

    def make_command(self, obs: tuple, v_par: float, stamp_ns: int) -> bytes:
        """obs = (ArmPath, q, qdot, the state's stamp [ns], the efforts the plant applied before it)."""
        p, q, v, ns, applied = obs
        tau = self.ctrl.command(p, q, v, v_par, ns, applied)
        return cdr_write.joint_state(stamp_ns, "manipulator/base_link", self.names, effort=tau.tolist())

    def publish_command(self, cmd: bytes) -> None:
        self.cmd_pub.publish(cmd)


def main() -> None:
    run_node(ManipulatorControllerNode)


if __name__ == "__main__":
    main()
