"""Write a run (spfp_core.runs.embedded.RunLog) as a rosbag2 folder (MCAP, metadata version 9): all contract
topics, stamped in simulated time, no DDS involved. The messages are encoded a column at a time
(cdr_columns) and laid out a block of steps at a time (mcap_bulk): the same bytes as rosbags' serializer
gives message by message, at numpy's speed; the chunks compressed (bag_writer: zstd by default)."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from spfp_core.runs.embedded import RunLog

from . import cdr_columns as cols
from .bag_writer import DEFAULT_COMPRESSION
from .mcap_bulk import BulkWriter
from .msgdefs import typestore
from .topics import ARM_BASE_FRAME, ODOM_FRAME, TOPICS, UNICYCLE_FRAME, stamp_ns

SCENARIO_KEY = "spfp.scenario"
BLOCK_STEPS = 5000  # steps encoded at once: bounds the memory of the encoding, a progress tick each


def _segments(constraint: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) ranges of rows with one active constraint (one message layout)."""
    cuts = np.flatnonzero(np.diff(constraint.astype(np.int64))) + 1
    bounds = [0, *cuts.tolist(), len(constraint)]
    return [(a, b) for a, b in zip(bounds, bounds[1:], strict=False) if b > a]


def _payloads(log: RunLog, rows: np.ndarray, ci: int) -> tuple[list[np.ndarray], np.ndarray]:
    """The messages of `rows` (all with constraint index ci), in TOPICS' order, and their stamps [ns]."""
    ns = np.array([stamp_ns(float(t)) for t in log.t[rows]], dtype=np.int64)
    x, u = log.x[rows], log.u[rows]
    half = [0.5 * float(v) for v in x[:, 2]]
    quat = np.zeros((len(rows), 4))
    quat[:, 2] = [math.sin(h) for h in half]  # math's sin and cos, as topics.yaw_quaternion
    quat[:, 3] = [math.cos(h) for h in half]
    pose = np.column_stack((x[:, 0], x[:, 1], np.zeros(len(rows)), quat))
    names = list(log.joint_names)
    tau = log.tau[rows]
    cfg = {
        "constraint": log.constraint_names[ci],
        "kind": log.constraint_kinds[ci],
        "params": tuple(log.constraint_params[ci]),
        "profile": tuple(log.profile),
        "version": ci,
        "origin": 0,
        "effective_ns": 0,
    }
    out = {
        "/clock": cols.clock(ns),
        "/unicycle/odom": cols.odometry(ns, ODOM_FRAME, UNICYCLE_FRAME, pose, x[:, 3], u[:, 1]),
        "/unicycle/cmd": cols.unicycle_command(ns, UNICYCLE_FRAME, u),
        "/unicycle/path_state": cols.path_state(
            ns, ODOM_FRAME, log.eta_a[rows], log.length_a, log.xi_a[rows], log.dist_a[rows], log.mode_a[rows], **cfg
        ),
        "/manipulator/joint_states": cols.joint_state(ns, ARM_BASE_FRAME, names, log.q[rows], log.qdot[rows], tau),
        "/manipulator/cmd": cols.joint_state(ns, ARM_BASE_FRAME, names, None, None, tau),
        "/manipulator/path_state": cols.path_state(
            ns, ARM_BASE_FRAME, log.eta_b[rows], log.length_b, log.xi_b[rows], log.dist_b[rows], 1, **cfg
        ),
        # team 0 = TEAM_SYNCHRONIZED: an embedded run has no watchdogs to trip
        "/sync/status": cols.sync_status(ns, "", cfg["constraint"], cfg["kind"], log.sync[rows], 0, 0.0),
    }
    return [out[topic] for topic in TOPICS], ns


def write_bag(
    log: RunLog,
    out: Path,
    scenario_text: str,
    every: int = 1,
    progress: Callable[[float], None] | None = None,
    compression: str = DEFAULT_COMPRESSION,
) -> int:
    """Write every `every`-th step of `log` to the new bag folder `out` (MCAP chunks compressed with
    `compression`, bag_writer.CHUNK_COMPRESSIONS); returns the message count."""
    ts = typestore()
    picked = np.arange(0, len(log.t), every)
    constraint = log.constraint[picked]
    count = 0
    with BulkWriter(out, compression) as w:
        w.set_custom_data(SCENARIO_KEY, scenario_text)
        conns = [w.add_connection(topic, typ, typestore=ts) for topic, typ in TOPICS.items()]
        for a, b in _segments(constraint):
            for k in range(a, b, BLOCK_STEPS):
                rows = picked[k : min(b, k + BLOCK_STEPS)]
                payloads, ns = _payloads(log, rows, int(constraint[k]))
                w.write_steps(conns, ns, payloads)
                count += len(rows) * len(conns)
                if progress is not None:
                    progress((k + len(rows)) / len(picked))
    return count
