"""Encoders of many messages of one layout at once (CDR, XCDR1, little endian): each field is a column
of n values, the result an (n, L) uint8 array whose row k is byte for byte what spfp_ros.cdr_write (and
rosbags' serializer) gives for message k. For writing a whole run to a bag at numpy's speed.

A layout is fixed by the lengths of its strings and sequences: the caller passes those as constants (one
string, one sequence length for all n rows) and the numbers as columns or constants. Values are written
as they are, non-finite ones included: a bag records what the run did."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

_HEADER = np.frombuffer(b"\x00\x01\x00\x00", dtype=np.uint8)  # CDR_LE, no options


class ColumnWriter:
    """Appends fields to n messages; offsets aligned relative to the body (after the 4-byte header)."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.parts: list[np.ndarray] = [np.broadcast_to(_HEADER, (n, 4))]
        self.size = 4

    def _put(self, block: np.ndarray) -> None:
        self.parts.append(block)
        self.size += block.shape[1]

    def _const(self, raw: bytes) -> None:
        if raw:
            self._put(np.broadcast_to(np.frombuffer(raw, dtype=np.uint8), (self.n, len(raw))))

    def _align(self, k: int) -> None:
        self._const(bytes(-(self.size - 4) & (k - 1)))

    def _column(self, vals: np.ndarray | float | int, dtype: str, width: int) -> None:
        a = np.asarray(vals, dtype=dtype)
        if a.ndim == 1 and width == 1 and a.shape[0] == self.n:
            a = a[:, None]  # a column of n values
        a = np.ascontiguousarray(np.broadcast_to(a, (self.n, width)))
        self._put(a.view(np.uint8).reshape(self.n, width * a.itemsize))

    def u8(self, vals: np.ndarray | int) -> None:
        self._column(vals, "u1", 1)

    def u32(self, vals: np.ndarray | int) -> None:
        self._align(4)
        self._column(vals, "<u4", 1)

    def i64(self, vals: np.ndarray | int) -> None:
        self._align(8)
        self._column(vals, "<i8", 1)

    def stamp(self, ns: np.ndarray) -> None:
        """builtin_interfaces/Time from integer nanoseconds."""
        ns = np.asarray(ns, dtype=np.int64)
        self._align(4)
        self._column(ns // 1_000_000_000, "<i4", 1)
        self._column(ns % 1_000_000_000, "<u4", 1)

    def f64s(self, vals: np.ndarray | Sequence[float], width: int) -> None:
        """`width` doubles a row: an (n, width) array, a (width,) constant row, or (n,) when width is 1."""
        if width == 0:
            return
        self._align(8)
        self._column(vals, "<f8", width)

    def f64_seq(self, vals: np.ndarray | Sequence[float], width: int) -> None:
        self.u32(width)
        self.f64s(vals, width)

    def string(self, s: str) -> None:
        raw = s.encode()
        self.u32(len(raw) + 1)
        self._const(raw + b"\x00")

    def header(self, ns: np.ndarray, frame_id: str) -> None:
        self.stamp(ns)
        self.string(frame_id)

    def rows(self) -> np.ndarray:
        """The (n, L) messages."""
        return np.concatenate(self.parts, axis=1)


def odometry(
    ns: np.ndarray, frame_id: str, child_frame_id: str, pose: np.ndarray, linear_x: np.ndarray,
    angular_z: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """nav_msgs/Odometry of a planar robot; pose (n, 7) = position xyz, orientation xyzw; covariances zero."""
    w = ColumnWriter(len(ns))
    w.header(ns, frame_id)
    w.string(child_frame_id)
    w.f64s(pose, 7)
    w.f64s(np.zeros(36), 36)
    z = np.zeros(len(ns))
    w.f64s(np.column_stack((linear_x, z, z, z, z, angular_z)), 6)
    w.f64s(np.zeros(36), 36)
    return w.rows()


def joint_state(
    ns: np.ndarray, frame_id: str, names: Sequence[str], position: np.ndarray | None,
    velocity: np.ndarray | None, effort: np.ndarray | None,
) -> np.ndarray:  # fmt: skip
    """sensor_msgs/JointState; each of position, velocity, effort (n, joints) or None (empty)."""
    w = ColumnWriter(len(ns))
    w.header(ns, frame_id)
    w.u32(len(names))
    for name in names:
        w.string(name)
    for vals in (position, velocity, effort):
        if vals is None:
            w.u32(0)
        else:
            w.f64_seq(vals, vals.shape[1])
    return w.rows()


def unicycle_command(ns: np.ndarray, frame_id: str, u: np.ndarray) -> np.ndarray:
    """spfp_msgs/UnicycleCommand; u (n, 2) = (u1, u2)."""
    w = ColumnWriter(len(ns))
    w.header(ns, frame_id)
    w.f64s(u, 2)
    return w.rows()


def path_state(
    ns: np.ndarray, frame_id: str, eta: np.ndarray, path_length: float, xi: np.ndarray, distance: np.ndarray,
    mode: np.ndarray | int, constraint: str, kind: str, params: Sequence[float], profile: Sequence[float],
    version: int, origin: int, effective_ns: int,
) -> np.ndarray:  # fmt: skip
    """spfp_msgs/PathState; eta (n, 2), xi (n, d); the synchronization config one constant for all rows."""
    n = len(ns)
    w = ColumnWriter(n)
    w.header(ns, frame_id)
    w.f64s(np.column_stack((eta, np.full(n, path_length))), 3)
    w.f64_seq(xi, xi.shape[1])
    w.f64s(distance, 1)
    w.u8(mode)
    w.string(constraint)
    w.string(kind)
    w.f64_seq(params, len(params))
    w.f64s(profile, len(profile))
    w.u32(version)
    w.u8(origin)
    w.i64(effective_ns)
    return w.rows()


def sync_status(
    ns: np.ndarray, frame_id: str, constraint: str, kind: str, values: np.ndarray, team: int, peer_age: float
) -> np.ndarray:
    """spfp_msgs/SyncStatus; values (n, 6) = (g, e1, e2, e_v, v_ref, grad_norm)."""
    w = ColumnWriter(len(ns))
    w.header(ns, frame_id)
    w.string(constraint)
    w.string(kind)
    w.f64s(values, 6)
    w.u8(team)
    w.f64s(peer_age, 1)
    return w.rows()


def clock(ns: np.ndarray) -> np.ndarray:
    """rosgraph_msgs/Clock."""
    w = ColumnWriter(len(ns))
    w.stamp(ns)
    return w.rows()


class ColumnError(ValueError):
    """A message of the column is not little-endian CDR, is truncated, or varies in a length that the
    reader needs fixed."""


class ColumnReader:
    """Reads fields of m messages at once from one byte buffer: message i starts at start[i] and has
    length[i] bytes. Each read checks every row's bounds; positions advance per row, so messages whose
    strings differ in length are read together."""

    def __init__(self, buf: np.ndarray, start: np.ndarray, length: np.ndarray, what: str) -> None:
        self.buf, self.what = buf, what
        start = np.asarray(start, dtype=np.int64)
        self.base, self.end = start + 4, start + np.asarray(length, dtype=np.int64)
        if len(start) and (np.any(self.end < self.base) or np.any(buf[start] != 0) or np.any(buf[start + 1] != 1)):
            raise ColumnError(f"{what}: not little-endian CDR")
        self.pos = self.base.copy()

    def _advance(self, size: int | np.ndarray, align: int) -> np.ndarray:
        pos = self.base + ((self.pos - self.base + align - 1) & -align)
        if np.any(pos + size > self.end):
            raise ColumnError(f"{self.what}: truncated message")
        self.pos = pos + size
        return pos

    def _take(self, size: int, align: int) -> np.ndarray:
        pos = self._advance(size, align)
        return self.buf[pos[:, None] + np.arange(size)]

    def u8(self) -> np.ndarray:
        return self._take(1, 1)[:, 0]

    def u32(self) -> np.ndarray:
        return self._take(4, 4).view("<u4")[:, 0]

    def stamp(self) -> tuple[np.ndarray, np.ndarray]:
        """builtin_interfaces/Time: (sec, nanosec) columns."""
        raw = self._take(8, 4)
        return raw[:, :4].copy().view("<i4")[:, 0], raw[:, 4:].copy().view("<u4")[:, 0]

    def f64s(self, k: int) -> np.ndarray:
        """(m, k) doubles."""
        if k == 0:
            return np.zeros((len(self.pos), 0))
        return self._take(8 * k, 8).view("<f8")

    def skip_f64s(self, k: int) -> None:
        if k:
            self._advance(8 * k, 8)

    def f64_seq(self) -> np.ndarray:
        """A sequence of doubles of one length in every row, as (m, length)."""
        n = self.u32()
        if len(n) and np.any(n != n[0]):
            raise ColumnError(f"{self.what}: sequence lengths vary ({sorted(set(n.tolist()))})")
        return self.f64s(int(n[0]) if len(n) else 0)

    def skip_string(self) -> None:
        self._advance(self.u32().astype(np.int64), 1)

    def strings(self) -> list[str]:
        n = self.u32().astype(np.int64)
        pos = self._advance(n, 1)
        return [self.buf[p : p + k - 1].tobytes().decode() for p, k in zip(pos.tolist(), n.tolist(), strict=True)]

    def skip_strings(self) -> None:
        """A sequence of strings of one count in every row (e.g. JointState.name)."""
        count = self.u32()
        if len(count) and np.any(count != count[0]):
            raise ColumnError(f"{self.what}: string counts vary ({sorted(set(count.tolist()))})")
        for _ in range(int(count[0]) if len(count) else 0):
            self.skip_string()
