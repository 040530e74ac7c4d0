"""Wait, from a test, until a running launch's simulated time (/clock) reaches a given time: a child process
with its own rclpy node, so that the test process stays free of rclpy state."""

from __future__ import annotations

import subprocess
import sys

WAIT_FOR_CLOCK = """
import sys, time, rclpy
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
rclpy.init(); node = rclpy.create_node("clock_waiter"); seen = []
node.create_subscription(Clock, "/clock", lambda m: seen.append(m.clock.sec + 1e-9 * m.clock.nanosec),
                         qos_profile_sensor_data)
end = time.monotonic() + float(sys.argv[2])
while time.monotonic() < end and not (seen and seen[-1] >= float(sys.argv[1])):
    rclpy.spin_once(node, timeout_sec=0.05)
sys.exit(0 if seen and seen[-1] >= float(sys.argv[1]) else 1)
"""


def wait_for_clock(t: float, timeout: float = 90.0) -> None:
    """Return once /clock has reached `t` [s]; AssertionError after `timeout` s of wall time."""
    res = subprocess.run([sys.executable, "-c", WAIT_FOR_CLOCK, str(t), str(timeout)], timeout=timeout + 30)
    assert res.returncode == 0, f"the run never reached t = {t} s within {timeout} s"
