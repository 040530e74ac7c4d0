"""The ROS graph as the short-lived node of a command sees it (`./spfp node list`, `topic list`, the `param`
commands): its own hidden node, discovery waited for only as long as the graph keeps changing, and the
node and topic lists in ros2cli's order and format."""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import rclpy
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

# Discovery without ros2cli's daemon: a participant is found when it next announces itself, every 0.25 s for
# the processes of `./spfp launch` (config/fastdds_localhost_udp.xml), every 3 s for Fast DDS's default
SPIN_TIME = 0.6  # [s] ros2cli's --spin-time: the least time given to discovery before a list is printed
SETTLE = 0.3  # [s] and the graph unchanged for this long
FIND_TIMEOUT = 3.5  # [s] the most a command waits for a node it was named, while the graph is empty or changing
# [s] a named node not seen by then, with the graph unchanged for SETTLE, is not there: as long as ros2cli's
# look-up without its daemon waits (`ros2 param get`: its DirectNode spins 0.5 s, then wait_for_node polls 1 s)
NOT_FOUND_AFTER = 1.5


@contextmanager
def cli_node() -> Iterator[Node]:
    """A hidden node (its name starts with `_`, as ros2cli's) in a context of its own, shut down on exit."""
    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = Node(f"_spfp_cli_{os.getpid()}", context=context, start_parameter_services=False)
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def absolute_name(name: str) -> str:
    return name if name.startswith("/") else "/" + name


def _full(name: str, namespace: str) -> str:
    return namespace.rstrip("/") + "/" + name


def is_hidden(full_name: str) -> bool:
    """rcl's hidden names: a component that starts with `_`."""
    return any(part.startswith("_") for part in full_name.split("/"))


def node_names(node: Node, include_hidden: bool = False) -> list[str]:
    names = {_full(n, ns) for n, ns in node.get_node_names_and_namespaces()}
    names.discard(_full(node.get_name(), node.get_namespace()))
    return sorted(n for n in names if include_hidden or not is_hidden(n))


def _settled(snapshot, spin_time: float, limit: float) -> list:  # noqa: ANN001
    """Poll `snapshot()` until at least `spin_time` has passed and it has not changed for SETTLE (and, while
    it is empty, until `limit`), at most spin_time + FIND_TIMEOUT; its last value."""
    t0 = time.monotonic()
    last, changed = snapshot(), t0
    while True:
        now = time.monotonic()
        if now - t0 >= spin_time and now - changed >= SETTLE and (last or now - t0 >= limit):
            return last
        if now - t0 >= spin_time + FIND_TIMEOUT:  # a graph that never settles
            return last
        time.sleep(0.02)
        value = snapshot()
        if value != last:
            last, changed = value, time.monotonic()


def settled_node_names(node: Node, spin_time: float = SPIN_TIME, include_hidden: bool = False) -> list[str]:
    return _settled(lambda: node_names(node, include_hidden), spin_time, spin_time + SETTLE)


def settled_topics(node: Node, spin_time: float = SPIN_TIME) -> list[tuple[str, list[str]]]:
    """(name, sorted types) of every topic, this command's own /rosout and /parameter_events included (as
    ros2cli lists them), once the nodes and then the topics have been unchanged for SETTLE."""
    settled_node_names(node, spin_time, include_hidden=True)
    return _settled(lambda: sorted((n, sorted(t)) for n, t in node.get_topic_names_and_types()), 0.0, SETTLE)


def find_node(node: Node, name: str, timeout: float = FIND_TIMEOUT, ready: Callable[[], bool] | None = None) -> bool:
    """Whether the node `name` is on the graph: True as soon as its name is seen or `ready()` (a client of
    the service the command calls is ready: a node's name and its endpoints are discovered separately, either
    first); False once NOT_FOUND_AFTER has passed with nodes seen and the graph unchanged for SETTLE without
    it, or after `timeout`."""
    target = absolute_name(name)
    t0 = time.monotonic()
    last, changed = None, t0
    while True:
        names = node_names(node, include_hidden=True)
        if target in names or (ready is not None and ready()):
            return True
        now = time.monotonic()
        if names != last:
            last, changed = names, now
        if names and now - changed >= SETTLE and now - t0 >= NOT_FOUND_AFTER:
            return False
        if now - t0 >= timeout:
            return False
        time.sleep(0.01)


def _split(full_name: str) -> tuple[str, str]:
    namespace, _, name = full_name.rpartition("/")
    return name, namespace or "/"


def nodes_with_service(node: Node, names: list[str], suffix: str, limit: float = 2.0) -> list[str]:
    """Those of `names` that offer the service `<name>/<suffix>`: a node is in as soon as the service is
    seen, out once its publishers have been on the graph for SETTLE without it (a node's endpoints are
    discovered together), or after `limit` [s]."""
    t0 = time.monotonic()
    found: set[str] = set()
    publishing: dict[str, float] = {}  # when a node's publishers were first seen
    left = set(names)
    while left and time.monotonic() - t0 < limit:
        for full in sorted(left):
            name, ns = _split(full)
            try:
                services = {s for s, _ in node.get_service_names_and_types_by_node(name, ns)}
                pubs = node.get_publisher_names_and_types_by_node(name, ns)
            except Exception:  # noqa: BLE001 - rclpy's NodeNameNonExistentError: the node is gone
                left.discard(full)
                continue
            if f"{full}/{suffix}" in services:
                found.add(full)
                left.discard(full)
            elif pubs and time.monotonic() - publishing.setdefault(full, time.monotonic()) >= SETTLE:
                left.discard(full)
        time.sleep(0.02)
    return [n for n in names if n in found]
