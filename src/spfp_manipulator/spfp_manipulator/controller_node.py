"""/manipulator_controller: transverse feedback linearization (7) and synchronization (19)-(27) of the arm.

Subscribes /manipulator/joint_states (its plant) and /unicycle/path_state (its peer); publishes
/manipulator/path_state, /manipulator/cmd (sensor_msgs/JointState, efforts [N m]), /sync/status, and the
URDF on /manipulator/robot_description (transient local). For a team scenario, the arm member `member` (the
node named <member>_controller by the launcher): <member>/joint_states, every teammate's <mate>/path_state,
<member>/path_state, <member>/cmd, <member>/sync_status, <member>/robot_description. The control law is
spfp_core.team.robots.ArmRobot."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
from sensor_msgs.msg import JointState
from spfp_ros.controller_node import SyncedControllerNode
from spfp_ros.member_params import read_only
from spfp_ros.node_main import run_node
from spfp_ros.topics import LATCHED_QOS, STREAM_QOS, loop_qos
from std_msgs.msg import String

from spfp_core.robots.arm.control import ArmController
from spfp_core.robots.arm.model import ArmModel
from spfp_core.runs.team_run import team_member_session
from spfp_core.team.pair import arm_member
from spfp_core.team.robots import ArmObservation, ArmState
from spfp_core.team.session import MemberSession
from spfp_ros import cdr, cdr_write


class ManipulatorControllerNode(SyncedControllerNode):
    KIND = "manipulator"
    PUBLISH_STATUS = True

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("manipulator_controller", **kwargs)
        self.base_frame = self.role.frame
        self.cmd_pub = self.create_publisher(JointState, self.role.topics.cmd, STREAM_QOS)
        self.desc_pub = self.create_publisher(String, f"{self.role.name}/robot_description", LATCHED_QOS)
        self.desc_pub.publish(String(data=self.arm.urdf_text))
        self.create_subscription(
            JointState, self.role.topics.state, self.on_state_message, loop_qos(self.mode), raw=True
        )

    def declare_robot_parameters(self) -> None:
        gains, urdf = self._member_gains_and_urdf()
        text = "[rad/s] the disturbance observer beyond the paper (0: the paper's controller)"
        self.declare_parameter("observer_bandwidth", float(gains.observer_bandwidth), read_only(text, True))
        text = (
            "the unicycle's motion is given, not commanded by (19) (a bag played into the arm: launch --replay): "
            "the arm synchronizes alone, as during the unicycle's start-up"
        )
        self.declare_parameter("follow_peer", False, read_only(text))
        member = self.team.members[self.role.index] if self.team is not None else None
        self.arm = member.model() if member is not None else ArmModel.from_urdf(urdf)  # type: ignore[union-attr]
        self.outputs = member.outputs() if member is not None else None  # type: ignore[union-attr]
        self.names = self.arm.joint_names

    def _member_gains_and_urdf(self) -> tuple[Any, Any]:
        if self.team is not None:
            m = self.team.members[self.role.index]
            return m.gains, m.urdf  # type: ignore[union-attr]
        assert self.sc is not None
        return self.sc.arm_gains, self.sc.urdf

    def follows_peer(self) -> bool:
        return bool(self.get_parameter("follow_peer").value)

    def make_session(self, settings: Any, initial: Any) -> MemberSession:
        bw = float(self.get_parameter("observer_bandwidth").value)
        gains = replace(self._member_gains_and_urdf()[0], observer_bandwidth=bw)
        run = self.team if self.team is not None else self.sc
        assert run is not None
        ctrl = ArmController(self.arm, self.role.path, gains, run.dt, self.outputs)  # ConfigError above 1 / period
        if self.team is not None:
            return team_member_session(self.team, self.role.index, settings, initial, ctrl, shared=self.shared_law)
        return arm_member(self.sc, settings, ctrl, initial=initial)

    def decode_state(self, buf: bytes) -> tuple[int, ArmState]:
        ns, q, v, applied = cdr.joint_feedback(buf, self.names)
        return ns, ArmState(q, v, applied)

    def publish_command(self, stamp_ns: int, tau: np.ndarray) -> None:
        self.cmd_pub.publish(cdr_write.joint_state(stamp_ns, self.base_frame, self.names, effort=tau.tolist()))

    def marker_values(self, obs: ArmObservation) -> tuple[list[float], float, float | None]:
        return list(obs.path.y), obs.path.eta1, None


def main() -> None:
    run_node(ManipulatorControllerNode)


if __name__ == "__main__":
    main()
