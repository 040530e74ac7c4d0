"""How long publish() blocks when a subscriber process is stopped (docs/status.md).

A publisher streams sensor_msgs/JointState (reliable, keep last 1000) at RATE Hz to an echoing subscriber
in another process, SIGSTOPs that subscriber STOPS times at random moments for STOP_S each, and prints the
longest publish() calls. Run inside the project's environment:

    ./spfp _sh -c "python tools/stopped_reader_probe.py [RATE] [STOPS] [STOP_S] [default|udp]"

Fast DDS's shared-memory transport makes one or two of the stops block the publisher for the whole stop
or about 1 s; UDP alone does not (`udp`: the profile of `./spfp launch --transport udp`; rmw_fastrtps keeps
shared memory on with the localhost range).
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import threading
import time

TOPIC, BACK = "/probe", "/probe_back"


def _qos():  # noqa: ANN202
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=1000,
        durability=DurabilityPolicy.VOLATILE,
    )  # fmt: skip


def echo(seconds: float) -> None:
    """The subscriber: echoes every message back (as a controller answers a state)."""
    import rclpy
    from sensor_msgs.msg import JointState

    rclpy.init()
    node = rclpy.create_node("probe_echo")
    back = node.create_publisher(JointState, BACK, _qos())
    node.create_subscription(JointState, TOPIC, back.publish, _qos())
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    rclpy.try_shutdown()


def main(rate: float, stops: int, stop_s: float) -> None:
    import rclpy
    from sensor_msgs.msg import JointState

    seconds = 3.0 + stops * (stop_s + 0.2) + 2.0
    sub = subprocess.Popen([sys.executable, __file__, "--echo", str(seconds + 5.0)])
    rclpy.init()
    node = rclpy.create_node("probe_pub")
    pub = node.create_publisher(JointState, TOPIC, _qos())
    node.create_subscription(JointState, BACK, lambda _m: None, _qos())
    msg = JointState(name=["j1", "j2", "j3", "j4"], position=[0.0] * 4, velocity=[0.0] * 4, effort=[0.0] * 4)
    deadline = time.monotonic() + 30.0
    while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)

    def stopper() -> None:
        time.sleep(2.0)
        for _ in range(stops):
            time.sleep(random.uniform(0.0, 0.2))
            os.kill(sub.pid, signal.SIGSTOP)
            time.sleep(stop_s)
            os.kill(sub.pid, signal.SIGCONT)

    thread = threading.Thread(target=stopper, daemon=True)
    thread.start()
    t0 = time.monotonic()
    calls: list[tuple[float, float]] = []
    k = 0
    while thread.is_alive() and time.monotonic() - t0 < seconds:
        a = time.monotonic()
        pub.publish(msg)
        calls.append((time.monotonic() - a, a - t0))
        k += 1
        rclpy.spin_once(node, timeout_sec=max(0.0, t0 + k / rate - time.monotonic()))
    sub.send_signal(signal.SIGCONT)
    sub.kill()
    sub.wait(timeout=10)
    calls.sort(reverse=True)
    print(f"{len(calls)} publish() calls at {rate:g} Hz, {stops} stops of {stop_s:g} s; longest [s @ t]:")
    print("  " + "  ".join(f"{d:.3f} @ {t:.1f}" for d, t in calls[:6]))
    print(f"  calls over 0.1 s: {sum(1 for d, _ in calls if d > 0.1)}")
    rclpy.try_shutdown()


if __name__ == "__main__":
    if sys.argv[1:2] == ["--echo"]:
        echo(float(sys.argv[2]))
    else:
        a = sys.argv[1:]
        if len(a) > 3:  # both processes on these transports (spfp_bringup.transport)
            from spfp_bringup.transport import transport_env

            os.environ.update(transport_env(a[3], dict(os.environ)))
        main(float(a[0]) if a else 2000.0, int(a[1]) if len(a) > 1 else 60, float(a[2]) if len(a) > 2 else 0.2)
