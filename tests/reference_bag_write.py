"""The reference for spfp_bags.bag_write: a run written message by message with rosbags' message
objects, serializer and Writer (tests/test_bag_write.py compares the two bags)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import StoragePlugin
from spfp_bags.bag_write import SCENARIO_KEY
from spfp_bags.bag_writer import JazzyWriter
from spfp_bags.msgdefs import typestore
from spfp_bags.topics import ARM_BASE_FRAME, ODOM_FRAME, TOPICS, UNICYCLE_FRAME, ZERO36, stamp_ns, yaw_quaternion

from spfp_core.runs.embedded import RunLog


def write_bag(
    log: RunLog, out: Path, scenario_text: str, every: int = 1, progress: Callable[[float], None] | None = None
) -> int:
    """Write every `every`-th step of `log` to the new bag folder `out`; returns the message count."""
    ts = typestore()
    T = ts.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
    Clock, Odom = T["rosgraph_msgs/msg/Clock"], T["nav_msgs/msg/Odometry"]
    PoseCov, Pose = T["geometry_msgs/msg/PoseWithCovariance"], T["geometry_msgs/msg/Pose"]
    TwistCov, Twist = T["geometry_msgs/msg/TwistWithCovariance"], T["geometry_msgs/msg/Twist"]
    Point, Quat, Vec3 = T["geometry_msgs/msg/Point"], T["geometry_msgs/msg/Quaternion"], T["geometry_msgs/msg/Vector3"]
    JointState, PathState = T["sensor_msgs/msg/JointState"], T["spfp_msgs/msg/PathState"]
    SyncStatus, UCmd = T["spfp_msgs/msg/SyncStatus"], T["spfp_msgs/msg/UnicycleCommand"]
    empty = np.zeros(0)
    names = list(log.joint_names)
    profile = np.array(log.profile)
    n = len(log.t)
    count = 0
    with JazzyWriter(out, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        w.set_custom_data(SCENARIO_KEY, scenario_text)
        conn = {topic: w.add_connection(topic, typ, typestore=ts) for topic, typ in TOPICS.items()}
        ser = ts.serialize_cdr
        for k in range(0, n, every):
            ns = stamp_ns(float(log.t[k]))
            stamp = Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
            x1, x2, x3, x4 = (float(v) for v in log.x[k])
            u1, u2 = (float(v) for v in log.u[k])
            qx, qy, qz, qw = yaw_quaternion(x3)
            odom = Odom(
                header=Header(stamp=stamp, frame_id=ODOM_FRAME),
                child_frame_id=UNICYCLE_FRAME,
                pose=PoseCov(
                    pose=Pose(position=Point(x=x1, y=x2, z=0.0), orientation=Quat(x=qx, y=qy, z=qz, w=qw)),
                    covariance=ZERO36,
                ),
                twist=TwistCov(
                    twist=Twist(linear=Vec3(x=x4, y=0.0, z=0.0), angular=Vec3(x=0.0, y=0.0, z=u2)), covariance=ZERO36
                ),
            )
            arm_header = Header(stamp=stamp, frame_id=ARM_BASE_FRAME)
            js = JointState(header=arm_header, name=names, position=log.q[k], velocity=log.qdot[k], effort=log.tau[k])
            cmd_b = JointState(header=arm_header, name=names, position=empty, velocity=empty, effort=log.tau[k])
            ea, eb = log.eta_a[k], log.eta_b[k]
            ci = int(log.constraint[k])
            cfg = {
                "constraint": log.constraint_names[ci],
                "constraint_kind": log.constraint_kinds[ci],
                "constraint_params": np.array(log.constraint_params[ci]),
                "profile": profile,
                "config_version": ci,
                "config_origin": 0,
                "config_effective_ns": 0,
            }
            ps_a = PathState(
                header=Header(stamp=stamp, frame_id=ODOM_FRAME),
                eta1=float(ea[0]),
                eta2=float(ea[1]),
                path_length=log.length_a,
                xi=log.xi_a[k],
                distance=float(log.dist_a[k]),
                mode=int(log.mode_a[k]),
                **cfg,
            )
            ps_b = PathState(
                header=arm_header,
                eta1=float(eb[0]),
                eta2=float(eb[1]),
                path_length=log.length_b,
                xi=log.xi_b[k],
                distance=float(log.dist_b[k]),
                mode=1,
                **cfg,
            )
            g, e1, e2, e_v, v_ref, gn = (float(v) for v in log.sync[k])
            status = SyncStatus(
                header=Header(stamp=stamp, frame_id=""),
                constraint=log.constraint_names[ci],
                kind=log.constraint_kinds[ci],
                g=g,
                e1=e1,
                e2=e2,
                e_v=e_v,
                v_ref=v_ref,
                grad_norm=gn,
                team=0,  # TEAM_SYNCHRONIZED: an embedded run has no watchdogs to trip
                peer_age=0.0,
            )
            msgs = (
                ("/clock", Clock(clock=stamp)),
                ("/unicycle/odom", odom),
                ("/unicycle/cmd", UCmd(header=Header(stamp=stamp, frame_id=UNICYCLE_FRAME), u1=u1, u2=u2)),
                ("/unicycle/path_state", ps_a),
                ("/manipulator/joint_states", js),
                ("/manipulator/cmd", cmd_b),
                ("/manipulator/path_state", ps_b),
                ("/sync/status", status),
            )
            for topic, msg in msgs:
                w.write(conn[topic], ns, ser(msg, TOPICS[topic]))
            count += len(msgs)
            if progress is not None and k % 1000 == 0:
                progress(k / n)
    return count
