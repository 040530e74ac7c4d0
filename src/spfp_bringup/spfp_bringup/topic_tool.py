"""`./spfp topic list|echo|hz` and `./spfp node list`: ros2cli's output formats (ros2cli has no wheels).
`echo` prints each message as YAML followed by `---`, or as one CSV line; `hz` prints the arrival rate
once a second. Both subscribe with a QoS every publisher of the topic is compatible with, and end quietly
on Ctrl-C or SIGTERM."""

from __future__ import annotations

import array
import importlib
import statistics
import sys
import time
from collections import deque
from collections.abc import Sequence

import numpy as np
import yaml
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from spfp_ros.stop_signals import stop_requests

from .ros_graph import SETTLE, SPIN_TIME, cli_node, is_hidden, settled_node_names, settled_topics

TRUNCATE = 128  # ros2 topic echo's --truncate-length default


class TopicError(Exception):
    """The topic or its type cannot be echoed (exit code 2); the message says why."""


def node_list(include_hidden: bool = False, count: bool = False, spin_time: float = SPIN_TIME) -> str:
    with cli_node() as node:
        names = settled_node_names(node, spin_time, include_hidden)
    return str(len(names)) if count else "\n".join(names)


def topic_list(show_types: bool = False, count: bool = False, include_hidden: bool = False,
               spin_time: float = SPIN_TIME) -> str:  # fmt: skip
    with cli_node() as node:
        topics = [(n, t) for n, t in settled_topics(node, spin_time) if include_hidden or not is_hidden(n)]
    if count:
        return str(len(topics))
    return "\n".join(f"{n} [{', '.join(t)}]" if show_types else n for n, t in topics)


def message_class(type_name: str):  # noqa: ANN201
    """The Python class of `pkg/msg/Name` (or `pkg/Name`)."""
    parts = type_name.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or parts[1] != "msg" or not all(parts):
        raise TopicError(f"the message type {type_name!r} is not of the form pkg/msg/Name")
    try:
        return getattr(importlib.import_module(f"{parts[0]}.{parts[1]}"), parts[2])
    except (ImportError, AttributeError):
        raise TopicError(f"the message type {type_name!r} is not installed here") from None


def _topic_type(node: Node, topic: str, timeout: float) -> str:
    """The one type published on `topic`, waiting up to `timeout` for it to appear on the graph."""
    end = time.monotonic() + timeout
    while True:
        types = dict(node.get_topic_names_and_types()).get(topic)
        if types:
            if len(types) > 1:
                raise TopicError(f"cannot echo {topic}: it has more than one type ({', '.join(types)})")
            return types[0]
        if time.monotonic() >= end:
            raise TopicError(f"the type of {topic} cannot be determined: no one publishes it (give it as an argument)")
        time.sleep(0.02)


def matching_qos(node: Node, topic: str) -> QoSProfile:
    """ros2cli's choice: reliable if every publisher is, transient local if every publisher is (so that a
    latched message is received), else best effort and volatile, which match any publisher."""
    pubs = node.get_publishers_info_by_topic(topic)
    reliable = bool(pubs) and all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in pubs)
    latched = bool(pubs) and all(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in pubs)
    return QoSProfile(
        depth=10,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def _plain(value, field_type: str, truncate: int | None, no_arr: bool):  # noqa: ANN001, ANN202
    """rosidl_runtime_py's conversion of one field for YAML: messages as dicts in field order, arrays as
    lists, numpy scalars as Python numbers."""
    if hasattr(value, "get_fields_and_field_types"):
        return to_dict(value, truncate, no_arr)
    if isinstance(value, list | tuple | np.ndarray | array.array):
        if no_arr:
            return f"<sequence type: {field_type}, length: {len(value)}>"
        inner = field_type.removeprefix("sequence<").removesuffix(">").split("[")[0]
        items = [_plain(v, inner, truncate, no_arr) for v in value[:truncate]]
        return items + ["..."] if truncate is not None and len(value) > truncate else items
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, str) and truncate is not None and len(value) > truncate:
        return value[:truncate] + "..."
    return value


def to_dict(msg, truncate: int | None = TRUNCATE, no_arr: bool = False) -> dict:  # noqa: ANN001
    return {f: _plain(getattr(msg, f), t, truncate, no_arr) for f, t in msg.get_fields_and_field_types().items()}


def _csv(value) -> str:  # noqa: ANN001
    if isinstance(value, dict):
        return ",".join(_csv(v) for v in value.values())
    if isinstance(value, list):
        return ",".join(_csv(v) for v in value)
    return str(value)


def _field(msg, path: str | None):  # noqa: ANN001, ANN202
    for name in path.split(".") if path else []:
        if not hasattr(msg, "get_fields_and_field_types") or name not in msg.get_fields_and_field_types():
            raise TopicError(f"--field {path}: the message has no field {name!r}")
        msg = getattr(msg, name)
    return msg


def render(msg, field: str | None = None, csv: bool = False, truncate: int | None = TRUNCATE,  # noqa: ANN001
           no_arr: bool = False) -> str:  # fmt: skip
    """One message as `ros2 topic echo` prints it."""
    value = _field(msg, field)
    if hasattr(value, "get_fields_and_field_types"):
        value = to_dict(value, truncate, no_arr)
    else:
        value = _plain(value, "", truncate, no_arr)
    if csv:
        return _csv(value)
    text = yaml.dump(value, width=sys.maxsize, sort_keys=False, allow_unicode=True, default_flow_style=False)
    return text.removesuffix("\n...\n") + "---"


def _spin(node: Node, stop: list[int], done) -> None:  # noqa: ANN001
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    try:
        while not stop and not done():
            executor.spin_once(timeout_sec=0.1)
    finally:
        executor.shutdown(timeout_sec=0)


def echo(topic: str, type_name: str | None, once: bool = False, field: str | None = None, csv: bool = False,
         truncate: int | None = TRUNCATE, no_arr: bool = False, timeout: float = 5.0) -> int:  # fmt: skip
    """Print messages of `topic` until Ctrl-C (or the first, with `once`). Exit 0; TopicError on bad input."""
    with stop_requests() as stop, cli_node() as node:
        cls = message_class(type_name or _topic_type(node, topic, timeout))
        seen: list[int] = []

        def on_message(msg) -> None:  # noqa: ANN001
            if once and seen:
                return
            seen.append(1)
            print(render(msg, field, csv, truncate, no_arr), flush=True)

        if field:  # an unknown field is refused before anything is printed
            _field(cls(), field)
        node.create_subscription(cls, topic, on_message, matching_qos(node, topic))
        _spin(node, stop, lambda: once and seen)
    return 0


def rate_line(stamps: Sequence[float]) -> str:
    """`ros2 topic hz`'s report of the arrival times `stamps` [s]."""
    gaps = np.diff(stamps)
    mean = float(np.mean(gaps))
    std = statistics.pstdev(gaps.tolist()) if len(gaps) > 1 else 0.0
    return (
        f"average rate: {1.0 / mean:.3f}\n"
        f"\tmin: {gaps.min():.3f}s max: {gaps.max():.3f}s std dev: {std:.5f}s window: {len(stamps)}"
    )


def hz(topic: str, window: int = 10000, timeout: float = 5.0) -> int:
    """Print the arrival rate of `topic` (wall clock) once a second until Ctrl-C."""
    with stop_requests() as stop, cli_node() as node:
        cls = message_class(_topic_type(node, topic, timeout))
        stamps: deque[float] = deque(maxlen=window)
        last = [time.monotonic(), 0]  # the last report's time, and how many messages had arrived then
        total = [0]

        def on_message(_msg) -> None:  # noqa: ANN001
            stamps.append(time.monotonic())
            total[0] += 1

        def report() -> None:
            now = time.monotonic()
            if now - last[0] < 1.0:
                return
            new = total[0] - last[1]
            last[:] = [now, total[0]]
            print(rate_line(stamps) if new and len(stamps) > 1 else "no new messages", flush=True)

        node.create_subscription(cls, topic, on_message, matching_qos(node, topic), raw=True)
        node.create_timer(SETTLE, report)
        _spin(node, stop, lambda: False)
    return 0
