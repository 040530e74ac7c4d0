"""`./spfp bag record`: a rosbag2 recorder on rclpy and rosbags.

Raw CDR messages from live topics into a new bag folder (metadata.yaml + MCAP or sqlite3), with the
message definitions (so any reader decodes our own types) and the publishers' offered QoS (so a player
republishes with it). Subscriptions are raw: nothing is deserialized on the way to the disk.

- Topics: the ones named, or every topic on the graph (-a, re-scanned while recording), or by default
  the spfp contract topics. A contract topic is subscribed at once (its type is known), so that nothing
  published before discovery completes is missed; any other topic as soon as a publisher shows its type.
- QoS: adapted to the publishers as rosbag2 does (reliable if all are, transient local if all are),
  keep-all; the contract topics use their own reliable profile.
- Durability on the disk: the open MCAP chunk is closed and the file flushed (sqlite3: committed) every
  `flush_period` seconds of wall time, so a recorder killed with SIGKILL loses at most that much;
  `./spfp bag reindex` then makes the folder readable (metadata.yaml is only written by a clean close).
- Ctrl-C or SIGTERM closes the bag cleanly, after taking what is already in flight (until nothing has come
  for DRAIN_QUIET_S, at most DRAIN_MAX_S).
- Ready (`ready_when_matched`, what `./spfp launch --record` uses): once each of those topics' subscriptions
  has a matched publisher, the recorder serves `~/ready` (std_srvs/Trigger), so that whoever starts a run
  can hold it until then (the plant's `wait_for_service`): the graph of a third node shows the recorder's
  subscriptions before the recorder has matched the publishers, and messages sent meanwhile are missed.
"""

from __future__ import annotations

import gc
import importlib
import json
import re
import resource
import struct
import sys
import time
from pathlib import Path

import rclpy
import yaml
from builtin_interfaces.msg import Time
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import HistoryPolicy, QoSProfile
from rclpy.signals import SignalHandlerOptions
from rclpy.subscription import Subscription
from rosbags.rosbag2 import StoragePlugin, Writer
from spfp_ros.stop_signals import ignore_stop_signals, stop_requests
from spfp_ros.topics import CLOCK, LATCHED_QOS, PROGRESS_QOS, ROBOT_DESCRIPTION, SCENARIO, STREAM_QOS, TYPES

from . import bag_qos
from .bag_read import RECORDING_KEY, completeness_line
from .bag_writer import JazzyWriter
from .msgdefs import typestore
from .step_gaps import StepGaps
from .topics import type_name

CONTRACT = {topic: type_name(cls) for topic, cls in TYPES.items()}
CONTRACT[ROBOT_DESCRIPTION] = CONTRACT[SCENARIO] = "std_msgs/msg/String"
# what is recorded when no topic is named: the control loop's streams and the scenario they run
DEFAULT_TOPICS = sorted([*TYPES, SCENARIO])
LATCHED_TOPICS = (ROBOT_DESCRIPTION, SCENARIO)


def message_class(msgtype: str) -> type:
    """The Python class of a ROS 2 type name ("pkg/msg/Type"); ImportError if it is not installed."""
    pkg, kind, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


def contract_qos(topic: str) -> QoSProfile:
    q = LATCHED_QOS if topic in LATCHED_TOPICS else STREAM_QOS
    return QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=q.depth, reliability=q.reliability, durability=q.durability)


SWEEP_S = 0.02  # [s] every subscription's queue emptied this often besides the executor's events


class BagRecorder(Node):
    def __init__(
        self,
        out: Path,
        topics: list[str] | None,
        storage: str = "mcap",
        use_sim_time: bool = False,
        custom_data: dict[str, str] | None = None,
        flush_period: float = 0.5,
        exclude: str | None = None,
        node_name: str = "spfp_recorder",
        ready_when_matched: tuple[str, ...] = (),
        period_ns: int | None = None,
        progress_topics: tuple[str, ...] = (),
        lockstep: bool = False,
    ) -> None:
        super().__init__(node_name, parameter_overrides=[Parameter("use_sim_time", value=use_sim_time)])
        # the steps each stream misses (its period from `period_ns` or else the scenario recorded), and the
        # progress over `progress_topics` on ~/progress, the credit a lockstep plant waits for
        self.gaps = StepGaps(period_ns, lockstep)
        self.progress_topics = progress_topics
        self._progress_pub = self.create_publisher(Time, "~/progress", PROGRESS_QOS) if progress_topics else None
        self._progress_sent, self._progress_at = -1, 0.0
        self.use_sim_time = use_sim_time
        self.all = topics is None
        self.wanted = set(topics or ())
        self.exclude = re.compile(exclude) if exclude else None
        plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
        self.writer = JazzyWriter(out, version=9, storage_plugin=plugin)
        self.writer.open()
        for key, value in (custom_data or {}).items():
            self.writer.set_custom_data(key, value)
        self.store = typestore()
        self.counts: dict[str, int] = {}
        self.skipped: dict[str, str] = {}
        self.flush_period = flush_period
        self._last_flush = time.monotonic()
        self.subs: dict[str, Subscription] = {}
        self._last_sweep = 0.0
        self._ready_topics, self._ready_by = ready_when_matched, time.monotonic() + READY_MAX_S
        for topic in sorted(self.wanted & set(CONTRACT)):
            qos = contract_qos(topic)
            self._subscribe(topic, CONTRACT[topic], qos, [bag_qos.to_bag(qos)])
        self.discover()

    # --- topics ---------------------------------------------------------------------------------------
    def discover(self) -> None:
        """Subscribe to every wanted topic that has appeared on the graph since the last call."""
        for topic, types in self.get_topic_names_and_types():
            if topic in self.counts or topic in self.skipped:
                continue
            if not (self.all or topic in self.wanted) or (self.exclude and self.exclude.search(topic)):
                continue
            if len(types) != 1:
                self._skip(topic, f"published with several types {types}")
                continue
            infos = self.get_publishers_info_by_topic(topic)
            if not infos:
                continue
            offered = [i.qos_profile for i in infos]
            qos = contract_qos(topic) if topic in CONTRACT or is_step_stream(topic) else bag_qos.adapted(offered)
            self._subscribe(topic, types[0], qos, [bag_qos.to_bag(q) for q in offered])

    def _skip(self, topic: str, why: str) -> None:
        self.skipped[topic] = why
        self.get_logger().warning(f"not recording {topic}: {why}")

    def _subscribe(self, topic: str, msgtype: str, qos: QoSProfile, offered: list) -> None:
        try:
            cls = message_class(msgtype)
            if msgtype not in self.store.types:
                self.store.register(_definitions(msgtype))
            conn = self.writer.add_connection(topic, msgtype, typestore=self.store, offered_qos_profiles=offered)
        except Exception as err:  # an uninstalled or unparsable type: say so, record the rest
            self._skip(topic, f"type {msgtype} unavailable ({err})")
            return
        self.counts[topic] = 0
        write, counts, clock = self.writer.write, self.counts, self.get_clock()
        seen = self.gaps.tracker(topic) if is_step_stream(topic) else self._scenario_seen if topic == SCENARIO else None
        if seen is None:
            seen = _nothing
        if self.use_sim_time:

            def on_message(raw: bytes) -> None:
                write(conn, clock.now().nanoseconds, raw)
                counts[topic] += 1
                seen(raw)

        else:
            # the middleware's reception time, so that a moment spent writing (a sqlite3 commit) does not
            # shift the timing of the messages that waited meanwhile

            def on_message(raw: bytes, info: dict) -> None:
                write(conn, info["received_timestamp"] or time.time_ns(), raw)
                counts[topic] += 1
                seen(raw)

        self.subs[topic] = self.create_subscription(cls, topic, on_message, qos, raw=True)

    def maybe_sweep(self, every: float = SWEEP_S) -> int:
        """Take every message already queued for a subscription, whatever the executor was told (every
        `every` seconds; 0: now): the EventsExecutor takes as many messages as the middleware reported, and
        one it was not told of would otherwise wait in the queue until the stop, the recorder's progress
        held behind it. The number taken."""
        now = time.monotonic()
        if now - self._last_sweep < every:
            return 0
        self._last_sweep = now
        taken = 0
        for sub in list(self.subs.values()):
            while True:
                with sub.handle:
                    got = sub.handle.take_message(sub.msg_type, sub.raw)
                if got is None:
                    break
                if self.use_sim_time:  # (our callbacks: the message alone, or with its info, as _subscribe made them)
                    sub.callback(got[0])
                else:
                    sub.callback(*got)
                taken += 1
        return taken

    def maybe_announce_ready(self) -> None:
        """Serve ~/ready once every topic of ready_when_matched has a matched publisher (at the latest after
        READY_MAX_S, with a warning naming the topics still unmatched)."""
        if not self._ready_topics:
            return
        missing = [t for t in self._ready_topics if t not in self.subs or self.subs[t].get_publisher_count() < 1]
        if missing and time.monotonic() < self._ready_by:
            return
        if missing:
            self.get_logger().warning(f"no publisher matched on {missing} after {READY_MAX_S:g} s; ready anyway")
        from std_srvs.srv import Trigger

        def answer(_req, res):  # noqa: ANN001, ANN202
            res.success, res.message = True, "recording"
            return res

        self.create_service(Trigger, "~/ready", answer)
        self._ready_topics = ()

    def _scenario_seen(self, raw: bytes) -> None:
        """The scenario the controllers run gives the streams' period, unless it was given."""
        if self.gaps.period_ns:
            return
        try:
            (n,) = struct.unpack_from("<I" if raw[1] & 1 else ">I", raw, 4)
            rate = float((yaml.safe_load(raw[8 : 8 + n - 1].decode()) or {}).get("control_rate", 1000.0))
        except (struct.error, ValueError, TypeError, AttributeError, yaml.YAMLError):
            return
        if rate > 0:
            self.gaps.period_ns = int(round(1e9 / rate))

    def completeness(self) -> dict:
        """{"complete": True / False / None (no period known), "missing_steps": {topic: n}, "period_s",
        "lockstep"}: the steps missing between the first and the last message of each stream recorded (lockstep:
        from step 0, every stream carrying every step)."""
        period = self.gaps.period_ns
        losses = self.gaps.losses()
        complete = None if not period else not losses
        return {
            "complete": complete, "missing_steps": losses, "period_s": period * 1e-9 if period else None,
            "lockstep": self.gaps.lockstep,
        }  # fmt: skip

    def spin_timeout(self) -> float:
        """How long the loop may wait for a message: briefly while a progress is still to be sent."""
        if self._progress_pub is not None and self.gaps.progress_ns(self.progress_topics) > self._progress_sent:
            return PROGRESS_QUIET_S
        return 0.05

    def maybe_send_progress(self) -> None:
        """~/progress: the stamp through which every progress topic is in the bag, when it has moved on (at
        once by PROGRESS_STEPS steps, else after PROGRESS_QUIET_S), so a plant waiting for it goes on; and
        the same again every PROGRESS_REPEAT_S, so that a plant that missed it is not left waiting."""
        if self._progress_pub is None:
            return
        ns = self.gaps.progress_ns(self.progress_topics)
        if ns < 0:
            return
        now = time.monotonic()
        period = self.gaps.period_ns or 1_000_000
        if ns <= self._progress_sent:
            if now - self._progress_at < PROGRESS_REPEAT_S:
                return
            ns = self._progress_sent
        elif ns - self._progress_sent < PROGRESS_STEPS * period and now - self._progress_at < PROGRESS_QUIET_S:
            return
        self._progress_sent, self._progress_at = ns, now
        self._progress_pub.publish(Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000))

    # --- the disk ---------------------------------------------------------------------------------------
    def maybe_flush(self) -> None:
        now = time.monotonic()
        if now - self._last_flush >= self.flush_period:
            self._last_flush = now
            flush(self.writer)

    def close(self) -> None:
        self.writer.close()


def flush(writer: Writer) -> None:
    """Make what was written so far durable (rosbags keeps the open MCAP chunk in memory, up to 1 MiB,
    and sqlite3 keeps one transaction open until close)."""
    st = writer.storage
    if hasattr(st, "close_chunk"):  # MCAP
        if st.chunk.bio.tell():
            st.close_chunk()
        st.bio.flush()
    elif hasattr(st, "conn"):  # sqlite3
        st.conn.commit()


def _definitions(msgtype: str) -> dict:
    """Definitions of an installed type not in the typestore, from its .msg file (and its dependencies)."""
    from ament_index_python.packages import get_package_share_directory
    from rosbags.typesys import get_types_from_msg

    pkg, kind, name = msgtype.split("/")
    text = (Path(get_package_share_directory(pkg)) / kind / f"{name}.msg").read_text()
    return get_types_from_msg(text, msgtype)


def default_output() -> Path:
    return Path(time.strftime("rosbag2_%Y_%m_%d-%H_%M_%S"))


PROGRESS_STEPS = 20  # ~/progress at once when it moved on by this many steps ...
PROGRESS_QUIET_S = 0.005  # ... or by less, this long after the last
PROGRESS_REPEAT_S = 0.1  # ... and, unchanged, again this long after the last
# the streams of one message a control step whose missing steps a recorder counts (/clock: every few): the
# pair's, and a team member's (/<member>/odom, ...; topics.member_topics)
STEP_STREAMS = frozenset(TYPES) - {CLOCK}
MEMBER_STREAMS = ("odom", "joint_states", "cmd", "path_state", "sync_status")


def is_step_stream(topic: str) -> bool:
    parts = topic.strip("/").split("/")
    member = len(parts) == 2 and parts[1] in MEMBER_STREAMS
    edge = len(parts) == 3 and parts[0] == "edges" and parts[2] == "status"  # /edges/<edge>/status
    return topic in STEP_STREAMS or member or edge


def _nothing(_raw: bytes) -> None:
    """What a recorder does with a message of a topic it counts nothing of."""


READY_MAX_S = 30.0  # [s] at most, from the start, before ~/ready is served whatever has matched
DRAIN_QUIET_S = 0.2  # on a stop signal: record on until nothing has come for this long ...
DRAIN_MAX_S = 5.0  # ... and at most this long (the launcher waits 10 s before it kills)


def _drain(ex, node: BagRecorder) -> None:  # noqa: ANN001
    """Take the messages already sent to us (bounded in time)."""
    start = last = time.monotonic()
    seen = sum(node.counts.values())
    while rclpy.ok() and time.monotonic() - start < DRAIN_MAX_S and time.monotonic() - last < DRAIN_QUIET_S:
        ex.spin_once(timeout_sec=0.02)
        node.maybe_sweep(0.0)
        n = sum(node.counts.values())
        if n != seen:
            seen, last = n, time.monotonic()


def _executor(node: BagRecorder):  # noqa: ANN202
    """The nodes' EventsExecutor for a recorder in simulated time of contract topics only (what `launch
    --record` runs: its subscriptions are all made up front, and its callbacks take no message info): less
    than half the CPU per message (89 against 211 us here), the lockstep loop beside it 24 % shorter. The
    classic executor for any other: with this wheel the EventsExecutor fails (SystemError) on a callback
    that takes the message info, which the wall-clock reception time needs."""
    from rclpy.executors import SingleThreadedExecutor

    if node.use_sim_time and not node.all and node.wanted <= set(CONTRACT):
        from spfp_ros.node_main import make_executor

        return make_executor()
    return SingleThreadedExecutor()


def record(
    out: Path,
    topics: list[str] | None,
    storage: str = "mcap",
    use_sim_time: bool = False,
    custom_data: dict[str, str] | None = None,
    summary: Path | None = None,
    exclude: str | None = None,
    quiet: bool = False,
    node_name: str = "spfp_recorder",
    ready_when_matched: tuple[str, ...] = (),
    period_ns: int | None = None,
    progress_topics: tuple[str, ...] = (),
    lockstep: bool = False,
) -> int:
    """Record until Ctrl-C or SIGTERM; print (and write to `summary` as JSON) the counts, the steps each
    stream misses (also in the bag's custom_data) and the CPU used."""
    # SIGINT/SIGTERM end the recording, but only after what is already in flight has been taken (rclpy's
    # own handlers would shut the context down at once and lose the messages still queued for us). Ours are
    # in place from before the bag is opened until the summary is out: a signal at any moment, a second one
    # included, only asks for the stop.
    with stop_requests() as stop:
        args = (out, topics, storage, use_sim_time, custom_data, summary, exclude, quiet, node_name)
        code = _record(*args, ready_when_matched, (period_ns, progress_topics, lockstep), stop)
    ignore_stop_signals()  # the bag is closed: a late signal (the launcher's after the terminal's) changes nothing
    return code


def _record(  # noqa: PLR0913
    out: Path,
    topics: list[str] | None,
    storage: str,
    use_sim_time: bool,
    custom_data: dict[str, str] | None,
    summary: Path | None,
    exclude: str | None,
    quiet: bool,
    node_name: str,
    ready_when_matched: tuple[str, ...],
    steps: tuple[int | None, tuple[str, ...], bool],
    stop: list[int],
) -> int:
    from rclpy.executors import ExternalShutdownException

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = None
    t0 = time.monotonic()
    try:
        node = BagRecorder(
            out, topics, storage, use_sim_time, custom_data, exclude=exclude, node_name=node_name,
            ready_when_matched=ready_when_matched, period_ns=steps[0], progress_topics=steps[1], lockstep=steps[2],
        )  # fmt: skip
        ex = _executor(node)
        ex.add_node(node)
        next_scan = 0.0
        gc.disable()  # no collector pause while messages wait (the loop creates no reference cycles)
        if not quiet:
            print(f"spfp bag record: recording to {out} ({storage}); Ctrl-C stops", file=sys.stderr)
        while rclpy.ok() and not stop:
            ex.spin_once(timeout_sec=node.spin_timeout())
            node.maybe_sweep()
            node.maybe_send_progress()
            node.maybe_flush()
            node.maybe_announce_ready()
            now = time.monotonic()
            if now >= next_scan:
                next_scan = now + 0.25
                node.discover()
        _drain(ex, node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        gc.enable()
        res = None
        if node is not None:
            completeness = node.completeness()
            node.writer.set_custom_data(RECORDING_KEY, json.dumps(completeness))
            node.close()
            ru = resource.getrusage(resource.RUSAGE_SELF)
            res = {
                "bag": str(out),
                "messages": dict(node.counts),
                **completeness,
                "not_recorded": dict(node.skipped),
                "wall_s": time.monotonic() - t0,
                "cpu_s": ru.ru_utime + ru.ru_stime,
            }
            node.destroy_node()
        rclpy.try_shutdown()
    if res is None:
        return 0
    if summary is not None:
        summary.write_text(json.dumps(res, indent=1) + "\n")
    if not quiet:
        total = sum(res["messages"].values())
        wall = res["wall_s"]
        print(
            f"spfp bag record: {total} messages on {len(res['messages'])} topics in {out}; "
            f"CPU {res['cpu_s']:.1f} s over {wall:.1f} s ({100 * res['cpu_s'] / max(wall, 1e-9):.0f} %)",
            file=sys.stderr,
        )
        print(f"spfp bag record: {completeness_line(res)}", file=sys.stderr)
    return 0


def main(argv: list[str] | None = None) -> int:
    """python -m spfp_bags.bag_record OUT [--storage S] [--sim-time] [--scenario F] [--summary F] [TOPIC ...]
    (what ./spfp launch --record starts; users run ./spfp bag record)."""
    import argparse

    p = argparse.ArgumentParser(prog="spfp_bags.bag_record")
    p.add_argument("out")
    p.add_argument("topics", nargs="*")
    p.add_argument("--storage", default="mcap", choices=("mcap", "sqlite3"))
    p.add_argument("--sim-time", action="store_true")
    p.add_argument("--scenario", help="scenario YAML to store in the bag's custom_data")
    p.add_argument("--summary")
    p.add_argument("--node-name", default="spfp_recorder")
    p.add_argument("--ready-when-matched", default="", help="comma-separated topics: serve ~/ready once matched")
    p.add_argument("--period", type=float, help="[s] the streams' control period (default: the scenario's)")
    p.add_argument("--progress", default="", help="comma-separated topics: publish ~/progress over them")
    p.add_argument("--lockstep", action="store_true", help="every stream carries every step from stamp 0 on")
    a = p.parse_args(argv)
    custom = None
    if a.scenario:
        from .bag_write import SCENARIO_KEY

        custom = {SCENARIO_KEY: Path(a.scenario).read_text()}
    return record(
        Path(a.out),
        a.topics or DEFAULT_TOPICS,
        a.storage,
        a.sim_time,
        custom,
        Path(a.summary) if a.summary else None,
        quiet=True,
        node_name=a.node_name,
        ready_when_matched=tuple(t for t in a.ready_when_matched.split(",") if t),
        period_ns=int(round(a.period * 1e9)) if a.period else None,
        progress_topics=tuple(t for t in a.progress.split(",") if t),
        lockstep=a.lockstep,
    )


if __name__ == "__main__":
    sys.exit(main())
