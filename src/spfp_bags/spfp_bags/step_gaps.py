"""What a recorder received of each stream, step by step: the newest header stamp of each topic and the
steps missing between the first and the newest (a stream carries one message a control step, stamped
k * period). From raw CDR, without deserializing: every stream message begins with a std_msgs/Header
(or, /clock, a builtin_interfaces/Time) right after the 4-byte encapsulation header."""

from __future__ import annotations

import struct
from collections.abc import Callable

_STAMP = struct.Struct("<iI")  # sec, nanosec (little-endian CDR, what every ROS 2 middleware here writes)
_STAMP_BE = struct.Struct(">iI")


def header_stamp_ns(raw: bytes) -> int:
    """The stamp [ns] of a raw CDR message that begins with a Header or a Time."""
    sec, nsec = (_STAMP if raw[1] & 1 else _STAMP_BE).unpack_from(raw, 4)
    return sec * 1_000_000_000 + nsec


class StepGaps:
    """Per topic: the newest stamp and the steps missing (gaps of more than one period between two stamps
    received in order; an older or repeated stamp, a republished step, is no gap). `period_ns` may be set
    later (from the scenario); gaps before it is known are not counted."""

    def __init__(self, period_ns: int | None = None, lockstep: bool = False) -> None:
        """lockstep: every stream carries every step from stamp 0 to the newest any stream has (a stopped
        run may lack the answers to its last state): the steps missing before a topic's first message, and
        those more than one step before that newest stamp after its own newest, count too."""
        self.period_ns, self.lockstep = period_ns, lockstep
        self.first: dict[str, int] = {}
        self.newest: dict[str, int] = {}
        self.missing: dict[str, int] = {}

    def tracker(self, topic: str) -> Callable[[bytes], None]:
        """The function to call with each raw message of `topic` (the recorder's hot path: a few operations)."""
        self.newest.setdefault(topic, -1)
        self.missing.setdefault(topic, 0)
        newest, missing = self.newest, self.missing

        def seen(raw: bytes) -> None:
            try:
                ns = header_stamp_ns(raw)
            except (struct.error, IndexError):  # not a stamped message: nothing to count
                return
            last = newest[topic]
            if ns <= last:
                return
            if last < 0:
                self.first[topic] = ns
            period = self.period_ns
            if last >= 0 and period:
                gap = (ns - last + period // 2) // period - 1
                if gap > 0:
                    missing[topic] += gap
            newest[topic] = ns

        return seen

    def progress_ns(self, topics: tuple[str, ...]) -> int:
        """The stamp up to which every one of `topics` has been received (-1 before each has a message)."""
        return min((self.newest.get(t, -1) for t in topics), default=-1)

    def losses(self) -> dict[str, int]:
        """The topics with missing steps and how many (lockstep: also those before the first message and
        after the newest, a topic without any message missing them all)."""
        out = dict(self.missing)
        period = self.period_ns
        end = max(self.newest.values(), default=-1) - (period or 0)  # the last step every stream must have
        if self.lockstep and period and end >= 0:
            for t in out:
                if self.newest[t] < 0:
                    out[t] = (end + period // 2) // period + 1
                else:
                    before = (self.first[t] + period // 2) // period
                    out[t] += before + max(0, (end - self.newest[t] + period // 2) // period)
        return {t: n for t, n in sorted(out.items()) if n > 0}
