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
    """Lockstep: a plant silent for longer than plant_timeout is reported lost; its held step is neither sent
    nor forced, even once peer_wait has passed or the peer's path state comes. When its states come again at
    the step it was at (it had only stalled: CI saw Fast DDS block the plant 1 s on a stopped controller), the
    controller goes on from there with the same control law: the held step commanded, a later one forced
    after peer_wait without the peer. A state elsewhere in time after a loss (back to 0, or seconds ahead, as a
    plant restarted behind a bag player's clock) is a restarted plant: the start-up law again."""
    rclpy.init()
    try:
        params = [Parameter("plant_timeout", value=0.05), Parameter("peer_wait", value=0.3)]
        node = UnicycleControllerNode(parameter_overrides=params)
        sent: list[bytes] = []
        node.publish_command = sent.append
        line = SyncConfig("line", "line", (1.0, 1.0), (0.05, 0.025, 10.0), 0, 0, 1)
        dt = 1_000_000

        def stamp(cmd: bytes) -> int:
            sec, nsec = struct.unpack_from("<iI", cmd, 4)  # the command's header stamp (after the CDR header)
            return sec * 1_000_000_000 + nsec

        def lose_the_plant(after: float) -> None:
            time.sleep(after)
            node.poll()
            assert node.plant_lost

        node._on_odom(_odom(0))
        node._on_peer(_peer(line, stamp_ns=0))
        assert len(sent) == 1  # step 0 answered
        law = node.ctrl
        node._on_odom(_odom(dt))  # step 1, its peer state late
        lose_the_plant(0.35)  # longer than plant_timeout and than peer_wait: lost, not forced
        assert node.forced_steps == 0 and len(sent) == 1
        node._on_peer(_peer(line, stamp_ns=dt))  # the peer answers while the plant is lost: nothing is sent
        assert len(sent) == 1
        node._on_odom(_odom(dt))  # the plant republishes step 1: back where it was, step 1 answered
        assert not node.plant_lost and node.ctrl is law
        assert len(sent) == 2 and stamp(sent[1]) == dt and node.forced_steps == 0
        node._on_odom(_odom(2 * dt))  # step 2: its peer state never comes
        deadline = time.monotonic() + 2.0
        while len(sent) == 2 and time.monotonic() < deadline:
            node._on_odom(_odom(2 * dt))  # republished (faster than plant_timeout)
            node.poll()
            time.sleep(0.01)
        assert len(sent) == 3 and stamp(sent[2]) == 2 * dt and node.forced_steps == 1  # forced after peer_wait
        assert node.ctrl is law
        lose_the_plant(0.1)
        node._on_odom(_odom(0))  # a restarted plant: time 0 again, the start-up law again
        assert not node.plant_lost and node.ctrl is not law and node._last_stamp_ns == 0
        law = node.ctrl
        lose_the_plant(0.1)
        node._on_odom(_odom(5_000_000_000))  # restarted behind a clock that went on: 5 s ahead
        assert not node.plant_lost and node.ctrl is not law and node._last_stamp_ns == 5_000_000_000
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
