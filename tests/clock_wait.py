"""Wait, from a test, until a running launch's simulated time (/clock) reaches a given time: a child process
with its own rclpy node, so that the test process stays free of rclpy state."""

from __future__ import annotations

import selectors
import subprocess
import sys

START_TIMEOUT = 60.0  # [s] for the waiter's child to subscribe to /clock

WAIT_FOR_CLOCK = """
import sys, time, rclpy
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
rclpy.init(); node = rclpy.create_node("clock_waiter"); seen = []
node.create_subscription(Clock, "/clock", lambda m: seen.append(m.clock.sec + 1e-9 * m.clock.nanosec),
                         qos_profile_sensor_data)
print("ready", flush=True)
end = time.monotonic() + float(sys.argv[2])
while time.monotonic() < end and not (seen and seen[-1] >= float(sys.argv[1])):
    rclpy.spin_once(node, timeout_sec=0.05)
print(seen[-1] if seen else "none", flush=True)
sys.exit(0 if seen and seen[-1] >= float(sys.argv[1]) else 1)
"""


def clock_now(timeout: float = 60.0) -> float:
    """The running launch's simulated time [s] (/clock) as a new subscriber first hears it."""
    with ClockWaiter(0.0, timeout) as waiter:
        return waiter.wait()


def wait_for_clock(t: float, timeout: float = 90.0) -> None:
    """Return once /clock has reached `t` [s]; AssertionError after `timeout` s of wall time."""
    with ClockWaiter(t, timeout) as waiter:
        waiter.wait()


class ClockWaiter:
    """wait_for_clock's child, started before the run: its start-up (about a second of CPU: rclpy's imports,
    a new DDS participant) then does not land inside a realtime run, where it once cost the unicycle 1.09 mm
    and the arm 3.1 mm off their paths. Use: `with ClockWaiter(t) as w, <the run>: w.wait()`."""

    def __init__(self, t: float, timeout: float = 90.0) -> None:
        self.t, self.timeout = t, timeout
        self.proc = subprocess.Popen(
            [sys.executable, "-c", WAIT_FOR_CLOCK, str(t), str(timeout)], stdout=subprocess.PIPE, text=True
        )
        with selectors.DefaultSelector() as sel:
            sel.register(self.proc.stdout, selectors.EVENT_READ)
            line = self.proc.stdout.readline() if sel.select(timeout=START_TIMEOUT) else ""  # "" if it died too
        if line.strip() != "ready":
            self.__exit__()
            raise AssertionError(f"the clock waiter did not start within {START_TIMEOUT:g} s (it printed {line!r})")

    def wait(self) -> float:
        """The time of /clock once it has reached t; AssertionError after the timeout."""
        try:
            rc = self.proc.wait(timeout=self.timeout + 30)
        except subprocess.TimeoutExpired:
            rc = None
        assert rc == 0, f"the run never reached t = {self.t} s within {self.timeout} s"
        return float(self.proc.stdout.readline())

    def __enter__(self) -> ClockWaiter:
        return self

    def __exit__(self, *exc: object) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(timeout=30)
        self.proc.stdout.close()
