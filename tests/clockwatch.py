"""The wall clock against the monotonic clock, sampled while a test records.

A recorder stamps messages with their reception time on the wall clock (CLOCK_REALTIME, as `ros2 bag
record` does); a player paces itself by the monotonic clock. Where something adjusts the wall clock during
a recording (a freshly booted machine setting its time), the two drift apart and a faithful replay looks
mistimed. ClockWatch samples both clocks every few milliseconds and puts wall-clock stamps on the monotonic
clock, so that the tests compare timing on the clock the player keeps."""

from __future__ import annotations

import threading
import time

import numpy as np

PERIOD_S = 0.005


class ClockWatch:
    def __init__(self) -> None:
        self._samples: list[tuple[int, int]] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def __enter__(self) -> ClockWatch:
        self._sample()
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        self._sample()

    def _sample(self) -> None:
        self._samples.append((time.time_ns(), time.monotonic_ns()))

    def _run(self) -> None:
        while not self._stop.wait(PERIOD_S):
            self._sample()

    def _offsets(self) -> tuple[np.ndarray, np.ndarray]:
        s = np.array(self._samples, dtype=np.int64)
        real = np.maximum.accumulate(s[:, 0])  # a wall clock set back: its stamps map to the later moment
        return real, real - s[:, 1]

    @property
    def wander_ms(self) -> float:
        """How far the wall clock moved against the monotonic clock while watched [ms]."""
        _, off = self._offsets()
        return float(off.max() - off.min()) * 1e-6

    def to_monotonic(self, wall_ns: np.ndarray) -> np.ndarray:
        real, off = self._offsets()
        return wall_ns - np.interp(wall_ns, real, off).astype(np.int64)

    def on_monotonic(self, bag: dict[str, list[tuple[int, bytes]]]) -> dict[str, list[tuple[int, bytes]]]:
        """A bag's messages (bag_compare.messages) with their wall-clock times put on the monotonic clock."""
        out = {}
        for topic, msgs in bag.items():
            ns = self.to_monotonic(np.array([t for t, _ in msgs], dtype=np.int64)) if msgs else []
            out[topic] = [(int(t), raw) for t, (_, raw) in zip(ns, msgs, strict=True)]
        return out
