"""A controller node fed bad peer messages in-process (no other process): a peer config our curves
cannot build, an out-of-range speed or another path's length is dropped and counted, never raised."""

from __future__ import annotations

import struct
import time

import rclpy
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from spfp_ros.convert import fill_config, to_stamp, yaw_to_quaternion
from spfp_unicycle.controller_node import UnicycleControllerNode

from spfp_core.scenario import default_scenario_path, load_scenario
from spfp_core.sync_config import SyncConfig
from spfp_msgs.msg import PathState

LB = load_scenario(default_scenario_path()).curves()[1].length  # the peer's (the arm's) path length


def _peer(cfg: SyncConfig, eta2: float = 0.05, stamp_ns: int = 0) -> bytes:
    m = PathState(eta1=0.1, eta2=eta2, path_length=LB, xi=[0.0, 0.0, 0.0, 0.0], distance=0.0, mode=1)
    m.header.stamp = to_stamp(stamp_ns)
    fill_config(m, cfg)
    return serialize_message(m)


def _odom(stamp_ns: int) -> bytes:
    m = Odometry()
    m.header.stamp = to_stamp(stamp_ns)
    m.pose.pose.position.x, m.pose.pose.position.y = 0.08, 0.5
    _, _, m.pose.pose.orientation.z, m.pose.pose.orientation.w = yaw_to_quaternion(1.5707963)
    return serialize_message(m)


def test_bad_peer_configs_and_overflowing_speeds_are_dropped():
    rclpy.init()
    try:
        node = UnicycleControllerNode(parameter_overrides=[Parameter("mode", value="realtime")])
        line = SyncConfig("line", "line", (1.0, 1.0), (0.05, 0.025, 10.0), 0, 0, 1)
        bad = [
            line._replace(kind="square"),  # unknown kind
            line._replace(params=(1.0,)),  # wrong count
            line._replace(kind="circle", params=(0.2, 0.4, 5.0)),  # circle outside (0, L_a) x (0, L_b)
            line._replace(params=(0.0, 0.0)),  # dG = 0 on G^-1(0)
            line._replace(profile=(0.05, 0.025, 0.0)),  # period 0
        ]
        for i, cfg in enumerate(bad, start=1):
            node._on_peer(_peer(cfg))
            assert node.dropped == i, cfg
        assert node._peer == {}
        node._on_peer(_peer(line, eta2=1e308))  # a valid config, an absurd (finite) speed: out of range
        assert node.dropped == len(bad) + 1 and node._peer == {}
        node._on_peer(_peer(line, eta2=0.05))  # a plausible one is kept
        assert node.dropped == len(bad) + 1 and len(node._peer) == 1
        wrong = _peer(line)
        node._on_peer(wrong.replace(struct.pack("<d", LB), struct.pack("<d", LB * 1.01)))  # another path
        assert node.dropped == len(bad) + 2 and len(node._peer) == 1
        node.destroy_node()
    finally:
        rclpy.try_shutdown()


def test_a_stalled_plant_keeps_the_timeline_and_a_restarted_one_starts_it_again():
    """Lockstep: a plant silent for longer than plant_timeout is reported lost and not commanded; when its
    states come again at the step it was at (it had only stalled: CI saw Fast DDS block the plant 1 s on a
    stopped controller), the controller goes on from there: same start-up law, the held step commanded (forced
    after peer_wait without the peer). A state earlier than the last one after a loss is a restarted plant."""
    rclpy.init()
    try:
        params = [Parameter("plant_timeout", value=0.05), Parameter("peer_wait", value=0.3)]
        node = UnicycleControllerNode(parameter_overrides=params)
        sent: list[bytes] = []
        node.publish_command = sent.append
        line = SyncConfig("line", "line", (1.0, 1.0), (0.05, 0.025, 10.0), 0, 0, 1)
        dt = 1_000_000
        node._on_odom(_odom(0))
        node._on_peer(_peer(line, stamp_ns=0))
        assert len(sent) == 1  # step 0 answered
        law = node.ctrl
        node._on_odom(_odom(dt))  # step 1: the peer's path state never comes (the peer stalled too)
        time.sleep(0.1)
        node.poll()
        assert node.plant_lost and node.forced_steps == 0 and len(sent) == 1  # lost: nothing sent, nothing forced
        node._on_odom(_odom(dt))  # the plant republishes step 1: back where it was
        assert not node.plant_lost and node.ctrl is law
        deadline = time.monotonic() + 2.0
        while len(sent) == 1 and time.monotonic() < deadline:
            node._on_odom(_odom(dt))  # republished (faster than plant_timeout)
            node.poll()
            time.sleep(0.01)
        assert len(sent) == 2 and node.forced_steps == 1  # step 1 commanded without the peer, after peer_wait
        assert struct.unpack_from("<iI", sent[1], 4) == (0, dt)  # its header stamp: step 1
        time.sleep(0.1)
        node.poll()
        assert node.plant_lost
        node._on_odom(_odom(0))  # a restarted plant: time 0 again, the start-up law again
        assert not node.plant_lost and node.ctrl is not law and node._last_stamp_ns == 0
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
