"""Decoders of the control loop's incoming messages straight from their serialized form (CDR, XCDR1, as
rmw_fastrtps sends it), for subscriptions created with raw=True.

Why: rclpy turns every received message into nested Python objects; for nav_msgs/Odometry (two 36-element
covariance arrays) that costs ~36 us per message on this machine, against ~1 us to read the few fields a
controller needs. On a lockstep step of ~1 ms over two CPUs that is the difference between running slower
and faster than real time (docs/performance.md). The decoders are checked field by field against rclpy's own
serialization (tests/test_cdr.py).

Every decoder validates what it reads: the encapsulation header, each length against the buffer, each
value finite; anything else raises MalformedMessageError (the node drops and counts the message)."""

from __future__ import annotations

import math
import struct
from typing import NamedTuple

import numpy as np

from spfp_core.robots.unicycle.model import UnicycleState
from spfp_core.sync.config import SyncConfig
from spfp_core.team.messages import PeerState

from .convert import MalformedMessageError

_ENCAPSULATION = {b"\x00\x00": ">", b"\x00\x01": "<"}  # CDR_BE, CDR_LE

# Plausibility bounds: a finite value beyond these is out of range for our robots (dropped and counted
# like a NaN): positions [m], speeds [m/s], joint angles [rad], joint rates [rad/s].
MAX_POSITION = 1.0e3
MAX_SPEED = 1.0e2
MAX_JOINT_ANGLE = 1.0e2
MAX_JOINT_RATE = 1.0e3


def _bounded(what: str, field: str, vals, limit: float) -> None:  # noqa: ANN001
    for v in vals:
        if abs(v) > limit:
            raise MalformedMessageError(f"{what}: {field} {v:g} out of range (|{field}| <= {limit:g})")


class CdrReader:
    """A cursor over one serialized message; offsets are aligned relative to the body (after the 4-byte
    encapsulation header), as CDR requires."""

    __slots__ = ("buf", "end", "o", "order", "what")

    def __init__(self, buf: bytes, what: str) -> None:
        self.buf, self.what = buf, what
        order = _ENCAPSULATION.get(bytes(buf[:2])) if len(buf) >= 4 else None
        if order is None:
            raise MalformedMessageError(f"{what}: not a CDR message (header {bytes(buf[:4])!r})")
        self.order, self.o, self.end = order, 4, len(buf)

    def _take(self, fmt: str, size: int, align: int) -> tuple:
        o = 4 + ((self.o - 4 + align - 1) & -align)
        if o + size > self.end:
            raise MalformedMessageError(f"{self.what}: truncated ({self.end} bytes)")
        self.o = o + size
        return struct.unpack_from(self.order + fmt, self.buf, o)

    def u8(self) -> int:
        return self._take("B", 1, 1)[0]

    def u32(self) -> int:
        return self._take("I", 4, 4)[0]

    def i64(self) -> int:
        return self._take("q", 8, 8)[0]

    def stamp_ns(self) -> int:
        sec, nsec = self._take("iI", 8, 4)
        if nsec >= 1_000_000_000:
            raise MalformedMessageError(f"{self.what}: stamp nanosec {nsec} out of range")
        return sec * 1_000_000_000 + nsec

    def f64s(self, n: int) -> tuple[float, ...]:
        vals = self._take(f"{n}d", 8 * n, 8 if n else 1)
        if not all(math.isfinite(v) for v in vals):
            raise MalformedMessageError(f"{self.what}: non-finite value in {list(vals)}")
        return vals

    def count(self, item_size: int) -> int:
        n = self.u32()
        if n * item_size > self.end - self.o:
            raise MalformedMessageError(f"{self.what}: sequence of {n} does not fit in {self.end} bytes")
        return n

    def f64_seq(self) -> tuple[float, ...]:
        return self.f64s(self.count(8))

    def string(self) -> str:
        n = self.count(1)
        raw = self.buf[self.o : self.o + n]
        self.o += n
        if n == 0 or raw[-1] != 0:
            raise MalformedMessageError(f"{self.what}: string without its terminating NUL")
        try:
            return bytes(raw[:-1]).decode()
        except UnicodeDecodeError as err:
            raise MalformedMessageError(f"{self.what}: string is not UTF-8 ({err})") from None

    def skip_f64(self, n: int) -> None:
        self._take(f"{8 * n}x", 8 * n, 8)

    def header(self) -> int:
        """std_msgs/Header: the stamp [ns] (frame_id is read past)."""
        ns = self.stamp_ns()
        self.string()
        return ns


def odometry(buf: bytes) -> tuple[int, UnicycleState]:
    """nav_msgs/Odometry -> (stamp [ns], x_a of (1)): position (x, y), yaw, forward speed."""
    r = CdrReader(buf, "odometry")
    ns = r.header()
    r.string()  # child_frame_id
    px, py, _pz, ox, oy, oz, ow = r.f64s(7)
    r.skip_f64(36)  # pose covariance
    vx = r.f64s(6)[0]  # twist: linear, angular
    r.skip_f64(36)  # twist covariance (read past, so that a truncated message is caught)
    _bounded("odometry", "position", (px, py), MAX_POSITION)
    _bounded("odometry", "speed", (vx,), MAX_SPEED)
    yaw = math.atan2(
        2.0 * (ow * oz + ox * oy), 1.0 - 2.0 * (oy * oy + oz * oz)
    )  # the yaw of (x, y, z, w), as rclpy's path did
    return ns, UnicycleState(px, py, yaw, vx)


class Joints(NamedTuple):
    stamp_ns: int
    names: tuple[str, ...]
    position: tuple[float, ...]
    velocity: tuple[float, ...]
    effort: tuple[float, ...]


def joint_state(buf: bytes, what: str = "joint state") -> Joints:
    r = CdrReader(buf, what)
    ns = r.header()
    names = tuple(r.string() for _ in range(r.count(4)))
    return Joints(ns, names, r.f64_seq(), r.f64_seq(), r.f64_seq())


def joint_positions(buf: bytes, names: list[str]) -> tuple[int, np.ndarray, np.ndarray]:
    """sensor_msgs/JointState -> (stamp [ns], q, qdot) for exactly the joints `names`, in that order."""
    return joint_feedback(buf, names)[:3]


def joint_feedback(buf: bytes, names: list[str]) -> tuple[int, np.ndarray, np.ndarray, np.ndarray | None]:
    """joint_positions and the efforts [N m] the plant applied, or None where the message has none usable
    (absent, another length, not finite): a state without efforts is still a state."""
    js = joint_state(buf)
    if list(js.names) != names or len(js.position) != len(names) or len(js.velocity) != len(names):
        raise MalformedMessageError(f"joint state: expected joints {names} with positions and velocities")
    _bounded("joint state", "position", js.position, MAX_JOINT_ANGLE)
    _bounded("joint state", "velocity", js.velocity, MAX_JOINT_RATE)
    effort = None
    if len(js.effort) == len(names) and all(map(math.isfinite, js.effort)):
        effort = np.array(js.effort)
    return js.stamp_ns, np.array(js.position), np.array(js.velocity), effort


def joint_efforts(buf: bytes, names: list[str]) -> tuple[int, np.ndarray]:
    """sensor_msgs/JointState used as a command -> (stamp [ns], efforts in the order of `names`)."""
    js = joint_state(buf, "joint command")
    if list(js.names) != names or len(js.effort) != len(names):
        raise MalformedMessageError(f"joint command: expected efforts for {names}")
    return js.stamp_ns, np.array(js.effort)


def unicycle_command(buf: bytes) -> tuple[int, float, float]:
    """spfp_msgs/UnicycleCommand -> (stamp [ns], u1 [m/s^2], u2 [rad/s])."""
    r = CdrReader(buf, "unicycle command")
    ns = r.header()
    u1, u2 = r.f64s(2)
    return ns, u1, u2


def path_state(buf: bytes) -> tuple[PeerState, SyncConfig]:
    """spfp_msgs/PathState -> (the path state, the sender's synchronization config)."""
    r = CdrReader(buf, "path state")
    ns = r.header()
    eta1, eta2, length = r.f64s(3)
    xi = r.f64_seq()
    distance = r.f64s(1)[0]
    mode = r.u8()
    name, kind = r.string(), r.string()
    params = r.f64_seq()
    mean, amplitude, period = r.f64s(3)
    version = r.u32()
    origin = r.u8()
    effective = r.i64()
    if length <= 0.0:
        raise MalformedMessageError(f"path state: path_length {length} is not positive")
    if not 0.0 <= eta1 <= length:
        raise MalformedMessageError(f"path state: eta1 {eta1:g} outside [0, path_length = {length:g}]")
    _bounded("path state", "eta2", (eta2,), MAX_SPEED)
    return PeerState(ns, eta1, eta2, length, xi, distance, mode), SyncConfig(
        name, kind, params, (mean, amplitude, period), version, effective, origin
    )
