"""Issue 7, for RViz users: the paths as nav_msgs/Path (transient local) and MarkerArrays of both robots,
from a short lockstep run of the real nodes, recorded."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from conftest import paper_scenario_path
from rosbags.highlevel import AnyReader
from spfp_bags.msgdefs import typestore

from spfp_bringup.launch import LaunchOptions, run_launch
from spfp_core.runs.scenario import load_scenario

pytestmark = pytest.mark.ros

EXTRA = ("/unicycle/path", "/manipulator/path", "/unicycle/markers", "/manipulator/markers")


def test_paths_and_markers_of_both_robots_are_published(tmp_path):
    data = yaml.safe_load(paper_scenario_path().read_text())
    data.update(duration=2.0)
    sc_path = tmp_path / "scenario.yaml"
    sc_path.write_text(yaml.safe_dump(data))
    sc = load_scenario(sc_path)
    bag = tmp_path / "bag"
    assert run_launch(LaunchOptions(sc_path, nominal=True, record=bag, record_extra=EXTRA), sc) == 0
    got: dict[str, list] = {t: [] for t in (*EXTRA, "/unicycle/odom", "/manipulator/joint_states")}
    with AnyReader([bag], default_typestore=typestore()) as r:
        conns = [c for c in r.connections if c.topic in got]
        durability = {c.topic: c.ext.offered_qos_profiles[0].durability.name for c in conns}
        for conn, _, raw in r.messages(connections=conns):
            got[conn.topic].append(r.deserialize(raw, conn.msgtype))
    curves = dict(zip(("/unicycle/path", "/manipulator/path"), sc.curves(), strict=True))
    for topic, curve in curves.items():
        assert durability[topic] == "TRANSIENT_LOCAL" and len(got[topic]) == 1
        poses = got[topic][0].poses
        pts = np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z] for p in poses])
        assert len(pts) == 401 and np.allclose(pts[0], pts[-1])
        dim = curve.dim
        assert max(curve.project(list(p[:dim])).distance for p in pts[::20]) < 1e-9  # on the curve
        if dim == 2:
            assert np.all(pts[:, 2] == 0.0)
    assert got["/unicycle/path"][0].header.frame_id == "odom"
    assert got["/manipulator/path"][0].header.frame_id == "manipulator/base_link"
    # markers at 10 Hz of simulated time over 2 s: body, foot and the line between, for each robot
    odom = {(m.header.stamp.sec, m.header.stamp.nanosec): m for m in got["/unicycle/odom"]}
    # (the launch's recorder subscribes to these extra topics once it sees them: with a core busy it missed
    # the first three of 21 in CI; volatile, so only the start can be missing)
    for topic in ("/unicycle/markers", "/manipulator/markers"):
        arrays = got[topic]
        ms = [a.markers[0].header.stamp.sec * 1000 + a.markers[0].header.stamp.nanosec // 1_000_000 for a in arrays]
        assert 15 <= len(arrays) <= 21 and ms[-1] >= 1900, (len(arrays), ms)
        assert all(m % 100 == 0 for m in ms) and all(b - a == 100 for a, b in zip(ms, ms[1:])), ms  # 10 Hz
        assert all(len(a.markers) == 3 for a in arrays)
    from spfp_core.robots.arm.model import ArmKinematics, ArmModel

    kin = ArmKinematics(ArmModel.from_urdf(sc.urdf))
    joints = {(m.header.stamp.sec, m.header.stamp.nanosec): m for m in got["/manipulator/joint_states"]}
    for arr in got["/manipulator/markers"]:  # the wrist sphere is the wrist of the recorded joint positions
        body = arr.markers[0]
        q = np.array(joints[(body.header.stamp.sec, body.header.stamp.nanosec)].position)
        p = body.pose.position
        assert np.allclose([p.x, p.y, p.z], kin.position(q), atol=1e-12)
    for arr in got["/unicycle/markers"]:
        body = arr.markers[0]
        o = odom[(body.header.stamp.sec, body.header.stamp.nanosec)]
        assert math.isclose(body.pose.position.x, o.pose.pose.position.x, abs_tol=1e-12)
        assert math.isclose(body.pose.orientation.z, o.pose.pose.orientation.z, abs_tol=1e-12)
