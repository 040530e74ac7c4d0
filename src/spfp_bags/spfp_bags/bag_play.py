"""`./spfp bag play DIR`: publish a rosbag2 folder's messages with their recorded timing (scaled by the
rate) and their recorded QoS, as `ros2 bag play` does.

- Timing: message i goes out at wall time w0 + (t_i - t_0) / rate, t_i its recorded (log) time. The
  messages are published raw (the bytes of the bag, nothing decoded).
- --clock [HZ]: publishes rosgraph_msgs/Clock with the player's time at HZ (default 40, as rosbag2); the
  bag's own /clock is then not played, so that there is one time source. The clock never passes a message
  that has not been published yet, so that a node on this clock has every message up to its time; and a
  stall of the player's process of more than STALL_S (a message that late, or a sleep overrunning by as
  much) holds the player's time back by as much, so that after a stall the timeline goes on from where
  it stood instead of jumping ahead (rosbag2 jumps: a node following the clock would see its time leap).
  Without --clock the timeline keeps to the wall clock and a late message goes out at once, as in rosbag2.
- --by-stamp: message i goes out at its header stamp, not its log time (a bag recorded in simulated time
  logs each message at the recorder's latest /clock: 10 ms steps, and behind or ahead of the stamps by
  as much as the recorder lagged; a CI run saw 0.5 s). Every played topic needs a std_msgs/Header first;
  messages go out in stamp order (over the whole bag for an MCAP bag with indexed chunks; within
  REORDER_NS for any other), from the earliest stamp among the first 1000 on.
- An MCAP bag with indexed chunks (what spfp, rosbags and rosbag2 write) is played from its message
  indexes, with the file mapped (uncompressed chunks) or the played topics' chunks decompressed before
  the first message (zstd, lz4): no chunk is parsed on the timeline (parsing a 1 MiB chunk held the
  timeline up to 15 ms); any other bag through rosbags' reader.
- --start-paused: waits for `/spfp_player/resume` (std_srvs/srv/Trigger); `/spfp_player/pause` and
  `/spfp_player/toggle_paused` too. A pause stops the timeline.
- --remap FROM:=TO publishes FROM's messages on TO.
"""

from __future__ import annotations

import contextlib
import gc
import heapq
import itertools
import math
import struct
import sys
import threading
import time
from array import array
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from spfp_ros.stop_signals import stop_requests

from .bag_qos import for_playback
from .bag_read import BagError

DISCOVERY_S = 1.0  # [s] for this new participant to discover the subscribers already running (seen: > 0.3 s)
# [s] with --clock, a message this late holds the player's time back (the process stalled); a shorter delay
# (a late wake-up: up to 10 ms seen on two busy cores) is caught up, the clock meanwhile held at the message
STALL_S = 0.02
REORDER_NS = 1_000_000_000  # [ns] --by-stamp: messages are put in stamp order within this window
GRACE_S = 0.5  # [s] after the publishers have matched the subscribers on the graph, before the first message


@dataclass
class PlayOptions:
    rate: float = 1.0
    loop: bool = False
    clock_hz: float | None = None
    topics: list[str] | None = None
    start_offset: float = 0.0
    remaps: dict[str, str] = field(default_factory=dict)
    start_paused: bool = False
    quiet: bool = False
    wait_for_node: str | None = None  # a node (a recorder) to wait for on the graph before the first message
    by_stamp: bool = False  # time each message by its header stamp instead of its log time


def header_stamp_ns(raw: bytes) -> int:
    """The header stamp [ns] of a CDR-serialized message whose first field is a std_msgs/Header (4 bytes of
    encapsulation, then int32 sec and uint32 nanosec in the encapsulation's byte order)."""
    if len(raw) < 12:
        raise BagError(f"a message of {len(raw)} bytes has no header stamp")
    sec, nanosec = struct.unpack("<iI" if raw[1] & 1 else ">iI", raw[4:12])
    return sec * 1_000_000_000 + nanosec


def parse_remaps(items: list[str]) -> dict[str, str]:
    out = {}
    for item in items:
        src, sep, dst = item.partition(":=")
        if not sep or not src or not dst:
            raise BagError(f"--remap {item!r}: expected FROM:=TO")
        try:
            from rclpy.validate_full_topic_name import validate_full_topic_name

            validate_full_topic_name(dst)
        except Exception as err:  # rclpy's InvalidTopicNameException
            raise BagError(f"--remap {item!r}: invalid topic name {dst!r} ({err})") from None
        out[src] = dst
    return out


class Plan:
    """What will be played, checked against the bag before anything is published."""

    def __init__(self, bag: Path, opts: PlayOptions) -> None:
        from rosbags.highlevel import AnyReader

        from .bag_record import message_class

        if not (opts.rate > 0 and math.isfinite(opts.rate)):
            raise BagError(f"--rate must be a positive number, got {opts.rate}")
        if opts.clock_hz is not None and not (opts.clock_hz > 0 and math.isfinite(opts.clock_hz)):
            raise BagError(f"--clock must be a positive frequency [Hz], got {opts.clock_hz}")
        if not (opts.start_offset >= 0 and math.isfinite(opts.start_offset)):
            raise BagError(f"--start-offset must be >= 0 s, got {opts.start_offset}")
        if not bag.is_dir():
            raise BagError(f"{bag}: no such bag folder")
        if not (bag / "metadata.yaml").is_file():
            raise BagError(f"{bag}: not a rosbag2 folder (no metadata.yaml; a killed recording: ./spfp bag reindex)")
        try:
            self.reader = AnyReader([bag])
            self.reader.open()
        except Exception as err:  # rosbags raises several error types for damaged bags
            raise BagError(f"{bag}: cannot be read ({type(err).__name__}: {err})") from None
        conns = {c.topic: c for c in self.reader.connections}
        for name in list(opts.topics or []) + list(opts.remaps):
            if name not in conns:
                raise BagError(f"topic {name} is not in {bag} (it has: {', '.join(sorted(conns))})")
        names = opts.topics or sorted(conns)
        if opts.clock_hz is not None:
            names = [t for t in names if t != "/clock"]
        self.connections = [conns[t] for t in names]
        self.classes, self.qos = {}, {}
        for c in self.connections:
            try:
                self.classes[c.topic] = message_class(c.msgtype)
            except (ImportError, AttributeError, ValueError):
                raise BagError(f"topic {c.topic}: type {c.msgtype} is not installed here") from None
            self.qos[c.topic] = for_playback(list(getattr(c.ext, "offered_qos_profiles", []) or []))
            if opts.by_stamp:
                fields = list(self.classes[c.topic].get_fields_and_field_types().items())
                if not fields or fields[0] != ("header", "std_msgs/Header"):
                    raise BagError(f"--by-stamp: topic {c.topic} ({c.msgtype}) has no std_msgs/Header first")
        self.timeline = _indexed_timeline(bag, [c.topic for c in self.connections])
        self.by_stamp = opts.by_stamp
        self.skipped = 0  # by_stamp: messages stamped before the start (see messages())
        self.start_ns = self.reader.start_time
        if opts.by_stamp and self.connections:  # the timeline's origin: the earliest stamp near the start
            first = self.reader.messages(connections=self.connections)
            self.start_ns = min(header_stamp_ns(bytes(raw)) for _, (_, _, raw) in zip(range(1000), first, strict=False))
        self.duration_ns = self.reader.end_time - self.reader.start_time
        if opts.start_offset * 1e9 > self.duration_ns:
            raise BagError(
                f"--start-offset {opts.start_offset} s is past the bag's end ({self.duration_ns * 1e-9:.3f} s)"
            )

    def check_simulated_timeline(self, topic: str) -> None:
        """BagError unless the bag's times are the simulated times of `topic`'s header stamps (a bag of
        `launch --record`, `demo` or `bag record --use-sim-time`), as a replay into live nodes needs."""
        conns = [c for c in self.connections if c.topic == topic]
        offsets = []
        for i, (conn, ns, raw) in enumerate(self.reader.messages(connections=conns)):
            st = self.reader.deserialize(raw, conn.msgtype).header.stamp
            offsets.append(abs(ns - (st.sec * 1_000_000_000 + st.nanosec)))
            if i >= 50:
                break
        if not offsets or sorted(offsets)[len(offsets) // 2] > 1_000_000_000:
            raise BagError(
                f"the times of {topic} in the bag are not its simulated stamps (recorded on the wall clock?): "
                "replay a bag of `./spfp launch --record`, `./spfp demo` or `./spfp bag record --use-sim-time`"
            )

    def messages(self, from_ns: int):  # noqa: ANN201
        """(topic, time [ns], raw) from `from_ns` on, in the bag's order; the time is the log time, or with
        by_stamp the header stamp, in stamp order within REORDER_NS (topics logged by one recorder are in
        log order, which differs from stamp order by the recorder's lag). A message stamped before
        `from_ns` is skipped and counted in `skipped`."""
        if self.timeline is not None:
            yield from self._indexed(from_ns)
            return
        if not self.by_stamp:
            for conn, ns, raw in self.reader.messages(connections=self.connections, start=from_ns):
                yield conn.topic, ns, bytes(raw)
            return
        heap: list[tuple[int, int, str, bytes]] = []
        self.skipped = 0
        for seq, (conn, _, raw) in enumerate(self.reader.messages(connections=self.connections)):
            data = bytes(raw)
            ns = header_stamp_ns(data)
            if ns < from_ns:
                self.skipped += 1
                continue
            heapq.heappush(heap, (ns, seq, conn.topic, data))
            while heap[0][0] <= ns - REORDER_NS:
                stamp, _, topic, out = heapq.heappop(heap)
                yield topic, stamp, out
        while heap:
            stamp, _, topic, out = heapq.heappop(heap)
            yield topic, stamp, out

    def _indexed(self, from_ns: int):  # noqa: ANN202
        """messages() from the MCAP file's indexes: no chunk is parsed on the timeline, and --by-stamp is
        the stamps' order over the whole bag."""
        tl = self.timeline
        assert tl is not None
        if self.by_stamp:
            if np.any(tl.length < 12):
                raise BagError(f"a message of {int(tl.length.min())} bytes has no header stamp")
            times = tl.header_stamps()
            keep = np.flatnonzero(times >= from_ns)
            self.skipped = len(times) - len(keep)
            picked = keep[np.argsort(times[keep], kind="stable")]
        else:
            times = tl.log_time
            picked = np.flatnonzero(times >= from_ns)
        buf, names = tl.buf, tl.topics
        for topic, ns, a, n in zip(
            tl.topic[picked].tolist(), times[picked].tolist(), tl.start[picked].tolist(), tl.length[picked].tolist(),
            strict=True,
        ):  # fmt: skip
            yield names[topic], ns, buf[a : a + n].tobytes()


def _indexed_timeline(bag: Path, topics: list[str]):  # noqa: ANN202
    """The Timeline of a bag of one MCAP file with indexed chunks; None for any other bag."""
    from .bag_read import single_mcap_file
    from .mcap_scan import McapScanError, timeline

    try:
        return timeline(single_mcap_file(bag), topics)
    except (McapScanError, OSError):
        return None


def play(bag: Path, opts: PlayOptions) -> int:
    """Play until the end (or forever with loop) or Ctrl-C / SIGTERM; returns the exit code. A stop signal
    ends the timeline between two messages, and the services' thread before the node goes down."""
    plan = Plan(bag, opts)  # every check before anything starts
    with stop_requests() as stop:
        return _play(bag, plan, opts, stop)


class _StoppedError(Exception):
    """Ctrl-C or SIGTERM (stop_requests), seen between two messages."""


def _play(bag: Path, plan: Plan, opts: PlayOptions, stop: list[int]) -> int:
    import rclpy
    from rclpy.duration import Duration
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions
    from rosgraph_msgs.msg import Clock
    from spfp_ros.convert import to_stamp
    from std_srvs.srv import Trigger

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)  # the signals are `stop`'s
    node = Node("spfp_player")
    pubs = {t: node.create_publisher(cls, opts.remaps.get(t, t), plan.qos[t]) for t, cls in plan.classes.items()}
    # depth: a second at 1 kHz, so that a recorder lagging for a moment still gets every clock sample
    clock_pub = node.create_publisher(Clock, "/clock", 1000) if opts.clock_hz else None
    state = {"paused": opts.start_paused}

    def service(paused):  # noqa: ANN001, ANN202
        def handle(_req, res):  # noqa: ANN001, ANN202
            state["paused"] = (not state["paused"]) if paused is None else paused
            res.success, res.message = True, "paused" if state["paused"] else "playing"
            return res

        return handle

    node.create_service(Trigger, "~/pause", service(True))
    node.create_service(Trigger, "~/resume", service(False))
    node.create_service(Trigger, "~/toggle_paused", service(None))
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    count, late, held = 0, 0.0, 0.0
    lateness = array("d")  # [s] each message's publishing time past its place on the timeline
    server = None
    t_begin, cpu0 = time.monotonic(), time.process_time()
    from_ns = plan.start_ns + int(round(opts.start_offset * 1e9))
    if not opts.quiet:
        paused = " (paused: call /spfp_player/resume)" if opts.start_paused else ""
        print(f"spfp bag play: {bag}, {len(pubs)} topics at rate {opts.rate:g}{paused}", file=sys.stderr)
    try:
        if opts.wait_for_node:
            _wait_for_node(node, ex, opts.wait_for_node, [opts.remaps.get(t, t) for t in pubs], stop)
        _wait_for_matching(node, ex, pubs, opts.remaps, stop)
        # the services (pause, resume) are served by a thread; the timeline runs on sleeps alone: an executor
        # spin in this loop was seen to take up to 180 ms once in a while (rclpy's wait set)
        server = threading.Thread(target=_serve, args=(ex,), daemon=True)
        server.start()
        gc.disable()  # no collector pause in the middle of the timeline (the loop creates no cycles)
        while True:
            messages = plan.messages(from_ns)
            first = next(messages, None)  # (with --by-stamp, skipping to the start comes before the timeline)
            if first is None:
                break
            w0 = time.monotonic()
            clock_period = 1.0 / opts.clock_hz if opts.clock_hz else math.inf
            next_clock = w0 if clock_pub is not None else math.inf
            last_clock = 0.0  # [s, wall] the player's time in the last /clock published (rate applied on publishing)
            top = 0.0  # [s, wall] the latest target so far: a message stamped before it goes out at once
            for topic, ns, raw in itertools.chain([first], messages):
                target = top = max(top, (ns - from_ns) * 1e-9 / opts.rate)
                while True:
                    if stop:
                        raise _StoppedError
                    if not rclpy.ok():  # shut down by whoever embeds the player
                        raise ExternalShutdownException()
                    now = time.monotonic()
                    if state["paused"]:
                        time.sleep(0.02)
                        w0 += time.monotonic() - now  # the timeline stands still while paused
                        next_clock = time.monotonic() if clock_pub is not None else math.inf
                        continue
                    if clock_pub is not None and now >= next_clock:
                        last_clock = max(last_clock, min(now - w0, target))  # every message before this one is out
                        _publish(clock_pub, Clock(clock=to_stamp(from_ns + int(last_clock * opts.rate * 1e9))))
                        next_clock = max(next_clock + clock_period, now)  # no burst after a stall
                    wait = w0 + target - now
                    if wait <= 0:
                        break
                    nap = max(0.0, min(wait, next_clock - now, 0.05))
                    time.sleep(nap)
                    over = time.monotonic() - now - nap
                    if clock_pub is not None and over > STALL_S:  # stalled while waiting: the time stood still
                        w0 += over
                        held += over
                behind = now - w0 - target
                late = max(late, behind)
                lateness.append(behind)
                if clock_pub is not None and behind > STALL_S:  # stalled: the player's time waits for it
                    w0 = now - max(target, last_clock)  # (never back past a published clock)
                    held += behind - max(0.0, last_clock - target)
                _publish(pubs[topic], raw)
                count += 1
            if not opts.loop or stop or not rclpy.ok():
                break
        for pub in pubs.values() if rclpy.ok() and not stop else ():  # an unacknowledged sample would die with it
            pub.wait_for_all_acked(Duration(seconds=2.0))
    except (_StoppedError, ExternalShutdownException):
        pass
    finally:
        gc.enable()
        ex.shutdown(timeout_sec=1.0)
        if server is not None:
            server.join(timeout=2.0)
        node.destroy_node()
        rclpy.try_shutdown()
        plan.reader.close()
    if not opts.quiet:
        lag = sorted(lateness)
        p99 = lag[int(0.99 * (len(lag) - 1))] if lag else 0.0
        print(
            f"spfp bag play: {count} messages in {time.monotonic() - t_begin:.1f} s; at most {late * 1e3:.1f} ms late"
            f" (p99 {p99 * 1e3:.2f} ms); CPU {time.process_time() - cpu0:.1f} s"
            + (f"; its time held back {held:.3f} s (wall) through stalls" if clock_pub is not None else "")
            + (f"; {plan.skipped} messages stamped before the start not played" if plan.skipped else ""),
            file=sys.stderr,
        )
    return 0


def _publish(pub, msg) -> None:  # noqa: ANN001
    """Publish; ExternalShutdownException if Ctrl-C or SIGTERM shut the context down since the last check."""
    import rclpy
    from rclpy.executors import ExternalShutdownException

    try:
        pub.publish(msg)
    except Exception:
        if rclpy.ok():
            raise
        raise ExternalShutdownException() from None


def _serve(ex) -> None:  # noqa: ANN001
    # any error here comes from the context going down with the player at its end
    with contextlib.suppress(Exception):
        ex.spin()


WAIT_FOR_NODE_S = 30.0  # [s] at most, for --wait-for-node


def _wait_for_node(node, ex, name: str, topics: list[str], stop: list[int]) -> None:  # noqa: ANN001
    """Until a node called `name` is on the graph and subscribes to one of `topics` (a recorder still starting
    on a busy host, its node up but its subscriptions not yet, would otherwise miss the first seconds), at
    most WAIT_FOR_NODE_S; then on regardless."""
    end = time.monotonic() + WAIT_FOR_NODE_S
    wanted = set(topics)
    while time.monotonic() < end:
        if stop:
            raise _StoppedError
        for n, ns in node.get_node_names_and_namespaces():
            if n == name and any(t in wanted for t, _ in node.get_subscriber_names_and_types_by_node(n, ns)):
                return
        ex.spin_once(timeout_sec=0.05)
    print(
        f"spfp bag play: node {name!r} not subscribed to {sorted(wanted)} after {WAIT_FOR_NODE_S:g} s; playing anyway",
        file=sys.stderr,
    )


def _wait_for_matching(node, ex, pubs: dict, remaps: dict[str, str], stop: list[int], timeout: float = 3.0) -> None:  # noqa: ANN001
    """Before the first message: until every subscriber already on the graph is matched with our publisher
    (volatile durability: a subscriber matched late misses the start), at most `timeout` seconds, then
    GRACE_S more: the publisher sees the match before the subscriber has matched it back, and a reliable
    subscriber drops what comes from a publisher it does not know yet (seen: the first 0.1 s lost)."""
    t0 = time.monotonic()
    end = t0 + timeout
    while time.monotonic() < t0 + DISCOVERY_S:  # until then the graph may not show the subscribers yet
        if stop:
            raise _StoppedError
        ex.spin_once(timeout_sec=0.05)
    while time.monotonic() < end and not stop:
        if all(p.get_subscription_count() >= node.count_subscribers(remaps.get(t, t)) for t, p in pubs.items()):
            break
        ex.spin_once(timeout_sec=0.05)
    if any(p.get_subscription_count() for p in pubs.values()):
        ex.spin_once(timeout_sec=GRACE_S)
