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

    def __init__(self, period_ns: int | None = None, span_ns: tuple[int, int] | None = None) -> None:
        """span_ns: (first, last) stamp every stream carries (a lockstep run's steps 0..N): the steps missing
        before a topic's first message and after its newest count too."""
        self.period_ns, self.span_ns = period_ns, span_ns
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
        """The topics with missing steps and how many (with a span: also those before the first message and
        after the newest, a topic without any message missing the whole span)."""
        out = dict(self.missing)
        period = self.period_ns
        if self.span_ns is not None and period:
            lo, hi = self.span_ns
            whole = (hi - lo + period // 2) // period + 1
            for t in out:
                if self.newest[t] < 0:
                    out[t] = whole
                else:
                    out[t] += (self.first[t] - lo + period // 2) // period + (
                        hi - self.newest[t] + period // 2
                    ) // period
        return {t: n for t, n in sorted(out.items()) if n > 0}
