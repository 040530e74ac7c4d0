"""The base of our nodes: an rclpy Node whose subscription callbacks stop quietly when the process is told to
stop in the middle of one.

rclpy's signal handler shuts the context down when SIGINT or SIGTERM arrives, also while a callback runs;
that callback's next publish then raises RCLError ("publisher's context is invalid"), which the executor
would log with a traceback before it ends the spin. Here such an error, raised once the context is down, ends
the callback instead: the node's loop then sees the shutdown and stops as on any Ctrl-C. An error while the
context is up is raised as before."""

from __future__ import annotations

from typing import Any

from rclpy.node import Node


class StoppableNode(Node):
    def create_subscription(self, msg_type: Any, topic: str, callback: Any, qos_profile: Any, **kwargs: Any) -> Any:
        context = self.context

        def stoppable(msg: Any) -> None:
            try:
                callback(msg)
            except RuntimeError:  # rclpy's RCLError and InvalidHandle are RuntimeErrors
                if context.ok():
                    raise

        return super().create_subscription(msg_type, topic, stoppable, qos_profile, **kwargs)


def log_line(logger: Any, level: int, text: str) -> None:
    """A session's log line (level 0 info, 1 warning, 2 error) on an rclpy logger. One call site per
    severity: rclpy refuses a call site whose severity changes between calls."""
    if level == 0:
        logger.info(text)
    elif level == 1:
        logger.warning(text)
    else:
        logger.error(text)
