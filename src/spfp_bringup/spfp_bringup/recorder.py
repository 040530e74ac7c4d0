"""A rosbag2 recorder on rclpy and rosbags: raw CDR messages from live topics into a bag folder
(metadata.yaml + MCAP or sqlite3), message definitions included. Stops cleanly on SIGINT or SIGTERM."""

from __future__ import annotations

import sys
from pathlib import Path

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosbags.rosbag2 import StoragePlugin, Writer
from spfp_ros.topics import TYPES

from .msgdefs import typestore
from .topics import type_name

RECORD_QOS = QoSProfile(
    reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_ALL, depth=1000,
    durability=DurabilityPolicy.VOLATILE,
)  # fmt: skip


class Recorder(Node):
    def __init__(self, out: Path, topics: list[str], storage: str = "mcap", scenario_text: str | None = None) -> None:
        super().__init__("spfp_recorder", parameter_overrides=[rclpy.parameter.Parameter("use_sim_time", value=True)])
        plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
        self.writer = Writer(out, version=9, storage_plugin=plugin)
        self.writer.open()
        if scenario_text is not None:
            from .bag_write import SCENARIO_KEY

            self.writer.set_custom_data(SCENARIO_KEY, scenario_text)
        ts = typestore()
        self.count = 0
        for topic in topics:
            cls = TYPES[topic]
            conn = self.writer.add_connection(topic, type_name(cls), typestore=ts)
            self.create_subscription(cls, topic, self._writer_for(conn), RECORD_QOS, raw=True)

    def _writer_for(self, conn):  # noqa: ANN001, ANN202
        def write(raw: bytes) -> None:
            self.writer.write(conn, self.get_clock().now().nanoseconds, raw)
            self.count += 1

        return write

    def close(self) -> None:
        self.writer.close()


def main(argv: list[str] | None = None) -> int:
    """python -m spfp_bringup.recorder OUT [SCENARIO_FILE]: record the contract topics until SIGINT."""
    argv = sys.argv[1:] if argv is None else argv
    out = Path(argv[0])
    text = Path(argv[1]).read_text() if len(argv) > 1 else None
    from rclpy.executors import ExternalShutdownException

    rclpy.init()
    node = Recorder(out, list(TYPES), scenario_text=text)
    try:
        rclpy.spin(node)  # rclpy turns SIGINT and SIGTERM into a shutdown
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.close()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
