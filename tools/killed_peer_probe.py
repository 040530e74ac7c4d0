"""Whether a SIGKILLed process stalls the others (docs/status.md).

Three bare rclpy processes, as the launch's: a plant streams sensor_msgs/JointState (reliable, keep last 10)
on /state at RATE Hz; a victim and a survivor answer every state (on /peer_a and /peer_b, each subscribing
to the other's, as the two controllers do), the survivor also on /back. The victim is SIGKILLed KILLS times
at random moments and restarted 0.3 s later. The plant prints the longest gaps between the survivor's
answers and its own longest publish(). Run inside the project's environment:

    ./spfp _sh -c "python tools/killed_peer_probe.py [RATE] [KILLS] [udp|shm]"

(`udp`, the default: the profile of `./spfp launch`; `shm`: `--transport shm`, Fast DDS's shared memory.)
"""

from __future__ import annotations

import os
import random
import subprocess
import sys
import threading
import time


def _qos():  # noqa: ANN202
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=10,
        durability=DurabilityPolicy.VOLATILE,
    )  # fmt: skip


def peer(role: str, seconds: float) -> None:
    """The victim or the survivor: answers every state, hears the other."""
    import rclpy
    from sensor_msgs.msg import JointState

    rclpy.init()
    node = rclpy.create_node("probe_" + role)
    mine, other = ("/peer_a", "/peer_b") if role == "victim" else ("/peer_b", "/peer_a")
    out = node.create_publisher(JointState, mine, _qos())
    back = node.create_publisher(JointState, "/back", _qos()) if role == "survivor" else None
    node.create_subscription(JointState, other, lambda _m: None, _qos())

    def on_state(msg: JointState) -> None:
        out.publish(msg)
        if back is not None:
            back.publish(msg)

    node.create_subscription(JointState, "/state", on_state, _qos())
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    rclpy.try_shutdown()


def main(rate: float, kills: int, transport: str) -> None:
    import rclpy
    from sensor_msgs.msg import JointState

    seconds = 5.0 + kills * 1.2

    def spawn(role: str) -> subprocess.Popen:
        return subprocess.Popen([sys.executable, __file__, "--peer", role, str(seconds + 10.0)])

    survivor, victim = spawn("survivor"), [spawn("victim")]
    rclpy.init()
    node = rclpy.create_node("probe_plant")
    pub = node.create_publisher(JointState, "/state", _qos())
    answers: list[float] = []
    node.create_subscription(JointState, "/back", lambda _m: answers.append(time.monotonic()), _qos())
    msg = JointState(name=["j1", "j2", "j3", "j4"], position=[0.0] * 4, velocity=[0.0] * 4, effort=[0.0] * 4)
    deadline = time.monotonic() + 30.0
    while pub.get_subscription_count() < 2 and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)

    def killer() -> None:
        time.sleep(3.0)
        for _ in range(kills):
            time.sleep(random.uniform(0.3, 0.6))
            victim[0].kill()
            victim[0].wait()
            time.sleep(0.3)
            victim[0] = spawn("victim")
            time.sleep(0.3)

    thread = threading.Thread(target=killer, daemon=True)
    thread.start()
    t0, k, longest = time.monotonic(), 0, 0.0
    while thread.is_alive() and time.monotonic() - t0 < seconds + 30.0:
        a = time.monotonic()
        pub.publish(msg)
        longest = max(longest, time.monotonic() - a)
        k += 1
        rclpy.spin_once(node, timeout_sec=max(0.0, t0 + k / rate - time.monotonic()))
    for p in (survivor, victim[0]):
        p.kill()
        p.wait(timeout=10)
    gaps = sorted((b - a for a, b in zip(answers, answers[1:])), reverse=True)
    print(f"{transport}: {kills} kills at {rate:g} Hz, {len(answers)} answers of the survivor")
    print(f"  gaps over 0.05 s: {sum(1 for g in gaps if g > 0.05)}; longest [s]: {[round(g, 3) for g in gaps[:3]]}")
    print(f"  the plant's longest publish(): {longest:.3f} s")
    rclpy.try_shutdown()


if __name__ == "__main__":
    if sys.argv[1:2] == ["--peer"]:
        peer(sys.argv[2], float(sys.argv[3]))
    else:
        a = sys.argv[1:]
        transport = a[2] if len(a) > 2 else "udp"
        from spfp_bringup.transport import transport_env

        os.environ.update(transport_env(transport, dict(os.environ)))  # all three processes
        main(float(a[0]) if a else 5000.0, int(a[1]) if len(a) > 1 else 150, transport)
