"""Encoders of the control loop's outgoing messages straight to their serialized form (CDR, XCDR1, little
endian, as rmw_fastrtps sends it), published with `Publisher.publish(bytes)`.

Why: publishing an rclpy message object converts it to C and serializes it in the publishing call; for
the messages of the loop that is 5-40 us each on this machine, and every node publishes two or three per
control step on the lockstep critical path (docs/performance.md). These encoders produce the same bytes as
rclpy's serialize_message (tests/test_cdr.py checks them byte for byte and decodes them back).

The values are the caller's: the nodes publish only what their own computation produced, which is finite
by construction (a non-finite value raises ValueError here rather than going out on the wire)."""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence

from spfp_core.sync.config import SyncConfig

_HEADER = b"\x00\x01\x00\x00"  # CDR_LE, no options
_ZEROS = bytes(8)


class CdrWriter:
    """Appends fields to one message; offsets are aligned relative to the body (after the header)."""

    __slots__ = ("buf",)

    def __init__(self) -> None:
        self.buf = bytearray(_HEADER)

    def _align(self, n: int) -> None:
        pad = -(len(self.buf) - 4) & (n - 1)
        if pad:
            self.buf += _ZEROS[:pad]

    def u8(self, v: int) -> None:
        self.buf.append(v)

    def u32(self, v: int) -> None:
        self._align(4)
        self.buf += struct.pack("<I", v)

    def i64(self, v: int) -> None:
        self._align(8)
        self.buf += struct.pack("<q", v)

    def stamp(self, ns: int) -> None:
        self._align(4)
        self.buf += struct.pack("<iI", ns // 1_000_000_000, ns % 1_000_000_000)

    def f64s(self, vals: Sequence[float]) -> None:
        if not vals:
            return
        if not all(math.isfinite(v) for v in vals):
            raise ValueError(f"non-finite value in {list(vals)}")
        self._align(8)
        self.buf += struct.pack(f"<{len(vals)}d", *vals)

    def f64_seq(self, vals: Sequence[float]) -> None:
        self.u32(len(vals))
        self.f64s(vals)

    def zeros_f64(self, n: int) -> None:
        self._align(8)
        self.buf += bytes(8 * n)

    def string(self, s: str) -> None:
        raw = s.encode()
        self.u32(len(raw) + 1)
        self.buf += raw
        self.buf.append(0)

    def header(self, ns: int, frame_id: str) -> None:
        self.stamp(ns)
        self.string(frame_id)

    def bytes(self) -> bytes:
        return bytes(self.buf)


def odometry(
    ns: int, frame_id: str, child_frame_id: str, position: Sequence[float], orientation: Sequence[float],
    linear_x: float, angular_z: float,
) -> bytes:  # fmt: skip
    """nav_msgs/Odometry of a planar robot: pose (position xyz, orientation xyzw), twist (v_x, w_z); both
    covariances zero (unknown)."""
    w = CdrWriter()
    w.header(ns, frame_id)
    w.string(child_frame_id)
    w.f64s((*position, *orientation))
    w.zeros_f64(36)
    w.f64s((linear_x, 0.0, 0.0, 0.0, 0.0, angular_z))
    w.zeros_f64(36)
    return w.bytes()


def joint_state(
    ns: int, frame_id: str, names: Sequence[str], position: Sequence[float] = (), velocity: Sequence[float] = (),
    effort: Sequence[float] = (),
) -> bytes:  # fmt: skip
    """sensor_msgs/JointState."""
    w = CdrWriter()
    w.header(ns, frame_id)
    w.u32(len(names))
    for n in names:
        w.string(n)
    w.f64_seq(position)
    w.f64_seq(velocity)
    w.f64_seq(effort)
    return w.bytes()


def unicycle_command(ns: int, frame_id: str, u1: float, u2: float) -> bytes:
    """spfp_msgs/UnicycleCommand."""
    w = CdrWriter()
    w.header(ns, frame_id)
    w.f64s((u1, u2))
    return w.bytes()


def path_state(
    ns: int, frame_id: str, eta1: float, eta2: float, path_length: float, xi: Sequence[float], distance: float,
    mode: int, cfg: SyncConfig,
) -> bytes:  # fmt: skip
    """spfp_msgs/PathState with the sender's synchronization config."""
    w = CdrWriter()
    w.header(ns, frame_id)
    w.f64s((eta1, eta2, path_length))
    w.f64_seq(xi)
    w.f64s((distance,))
    w.u8(mode)
    w.string(cfg.name)
    w.string(cfg.kind)
    w.f64_seq(cfg.params)
    w.f64s(cfg.profile)
    w.u32(cfg.version)
    w.u8(cfg.origin)
    w.i64(cfg.effective_ns)
    return w.bytes()


def sync_status(
    ns: int, frame_id: str, constraint: str, kind: str, values: Sequence[float], team: int = 0, peer_age: float = 0.0
) -> bytes:
    """spfp_msgs/SyncStatus; values = (g, e1, e2, e_v, v_ref, grad_norm)."""
    w = CdrWriter()
    w.header(ns, frame_id)
    w.string(constraint)
    w.string(kind)
    w.f64s(values)
    w.u8(team)
    w.f64s((peer_age,))
    return w.bytes()


def clock(ns: int) -> bytes:
    """rosgraph_msgs/Clock."""
    w = CdrWriter()
    w.stamp(ns)
    return w.bytes()
