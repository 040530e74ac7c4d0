"""The raw rclpy round trip on this machine: two processes, reliable, depth 1, 8 doubles (TOOLCHAIN.md's
measurement), with the same executor as our nodes. `python -m spfp_bringup.pingpong pong SECONDS` answers;
`python -m spfp_bringup.pingpong ping N` prints the round trips' median and p99 in microseconds."""

from __future__ import annotations

import json
import sys
import time

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from spfp_ros.node_main import make_executor
from std_msgs.msg import Float64MultiArray

QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)


def main(argv: list[str]) -> int:
    role, arg = argv[0], float(argv[1])
    rclpy.init()
    node = Node(f"spfp_{role}")
    ex = make_executor()
    ex.add_node(node)
    if role == "pong":
        pub = node.create_publisher(Float64MultiArray, "/spfp_pingpong/pong", QOS)
        node.create_subscription(Float64MultiArray, "/spfp_pingpong/ping", pub.publish, QOS)
        end = time.monotonic() + arg
        try:
            while time.monotonic() < end and rclpy.ok():
                ex.spin_once(timeout_sec=0.1)
        except ExternalShutdownException:  # SIGTERM from the benchmark: its measurement is done
            return 0
    else:
        pub = node.create_publisher(Float64MultiArray, "/spfp_pingpong/ping", QOS)
        got: list[float] = []
        node.create_subscription(
            Float64MultiArray, "/spfp_pingpong/pong", lambda m: got.append(time.perf_counter()), QOS
        )
        deadline = time.monotonic() + 20.0
        while (
            node.count_subscribers("/spfp_pingpong/ping") < 1 or node.count_publishers("/spfp_pingpong/pong") < 1
        ) and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
        time.sleep(0.5)
        msg = Float64MultiArray(data=[0.0] * 8)
        rtts = []
        for _ in range(int(arg)):
            got.clear()
            t0 = time.perf_counter()
            pub.publish(msg)
            while not got:
                ex.spin_once(timeout_sec=1.0)
            rtts.append(got[0] - t0)
        rtts.sort()
        print(
            json.dumps(
                {"median_us": rtts[len(rtts) // 2] * 1e6, "p99_us": rtts[int(0.99 * len(rtts))] * 1e6, "n": len(rtts)}
            )
        )
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
