"""/diagnostics (diagnostic_msgs/DiagnosticArray, the standard aggregator's input): each node reports its
health about once a second of wall time: what it dropped, what its watchdogs see."""

from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from rclpy.qos import QoSProfile

from .convert import to_stamp

DIAGNOSTICS = "/diagnostics"
OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR
LEVEL_NAMES = {OK: "OK", WARN: "WARN", ERROR: "ERROR"}


class DiagnosticsPublisher:
    """`maybe_publish(report)` publishes `report()` (a list of (name, level, message, {key: value})) if a
    period has passed since the last time."""

    def __init__(self, node: Node, period: float = 1.0) -> None:
        self.node = node
        self.pub = node.create_publisher(DiagnosticArray, DIAGNOSTICS, QoSProfile(depth=10))
        self.period = period
        self._next = 0.0

    def maybe_publish(self, stamp_ns: int, report) -> bool:  # noqa: ANN001
        now = time.monotonic()
        if now < self._next:
            return False
        self._next = now + self.period
        self.publish(stamp_ns, report())
        return True

    def publish(self, stamp_ns: int, statuses: list[tuple[str, int, str, dict]]) -> None:
        arr = DiagnosticArray()
        arr.header.stamp = to_stamp(max(0, stamp_ns))
        hw = self.node.get_fully_qualified_name()
        arr.status = [
            DiagnosticStatus(
                level=level, name=f"{self.node.get_name()}: {name}", message=message, hardware_id=hw,
                values=[KeyValue(key=k, value=str(v)) for k, v in values.items()],
            )
            for name, level, message, values in statuses
        ]  # fmt: skip
        self.pub.publish(arr)
