"""Compare bags: what a replayed recording kept of the original (payloads, counts, timing) and what a
live recording missed of a lockstep run (steps without a message). Used by the tests and the benchmark."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader

from .msgdefs import typestore

STATE_TOPICS = ("/unicycle/odom", "/manipulator/joint_states")
ANSWER_TOPICS = ("/manipulator/cmd", "/manipulator/path_state", "/sync/status", "/unicycle/cmd", "/unicycle/path_state")


def messages(bag: Path) -> dict[str, list[tuple[int, bytes]]]:
    """Per topic: (log time [ns], raw CDR), in the bag's order."""
    out: dict[str, list[tuple[int, bytes]]] = defaultdict(list)
    with AnyReader([bag], default_typestore=typestore()) as r:
        for conn, ns, raw in r.messages():
            out[conn.topic].append((ns, bytes(raw)))
    return dict(out)


def header_stamps(bag: Path, topic: str) -> np.ndarray:
    """Header stamps [ns] of every message on `topic` (/clock: its time)."""
    out = []
    with AnyReader([bag], default_typestore=typestore()) as r:
        conns = [c for c in r.connections if c.topic == topic]
        for conn, _, raw in r.messages(connections=conns):
            m = r.deserialize(raw, conn.msgtype)
            st = m.clock if topic == "/clock" else m.header.stamp
            out.append(st.sec * 1_000_000_000 + st.nanosec)
    return np.array(out, dtype=np.int64)


def missing_steps(bag: Path, steps: int, dt_ns: int, last_answered: bool = False) -> dict[str, int]:
    """Per contract topic, how many control steps of a run of `steps` steps have no message: the states of
    steps 0..steps, the answers (path states, commands, status) to steps 0..steps-1, and with
    `last_answered` (a lockstep run: it ends once its last state is answered) to step `steps` too."""
    want = np.arange(steps + 1, dtype=np.int64) * dt_ns
    out = {}
    for topic in STATE_TOPICS + ANSWER_TOPICS:
        need = want if topic in STATE_TOPICS or last_answered else want[:-1]
        out[topic] = int(np.count_nonzero(~np.isin(need, header_stamps(bag, topic))))
    return out


def stamp_gaps(bag: Path, topic: str, dt_ns: int) -> int:
    """Steps missing between a topic's first and last header stamp in the bag (what a recorder's StepGaps
    counts as it receives them)."""
    stamps = np.unique(header_stamps(bag, topic))
    if len(stamps) < 2:
        return 0
    steps = np.rint(np.diff(stamps) / dt_ns).astype(np.int64)
    return int(np.sum(steps[steps > 1] - 1))


def compare(original: dict, replayed: dict) -> tuple[list[str], np.ndarray]:
    """(topics whose count or payloads differ, timing differences [s] of every message: its time in the
    replayed bag minus its time in the original, both from their bag's first message)."""
    differ = [t for t in sorted(set(original) | set(replayed)) if _raws(original, t) != _raws(replayed, t)]
    first_a = min(m[0][0] for m in original.values() if m)
    first_b = min(m[0][0] for m in replayed.values() if m)
    diffs = [
        (np.array([ns for ns, _ in replayed[t]]) - first_b) - (np.array([ns for ns, _ in original[t]]) - first_a)
        for t in original
        if t not in differ and original[t]
    ]
    return differ, np.concatenate(diffs) * 1e-9 if diffs else np.zeros(0)


def _raws(bag: dict, topic: str) -> list[bytes]:
    return [raw for _, raw in bag.get(topic, [])]
