"""A small progress bar on stderr (a line per 10 % when stderr is not a terminal)."""

from __future__ import annotations

import sys
import time


class Progress:
    """`Progress(label)(fraction)` redraws the bar; `done()` ends the line."""

    def __init__(self, label: str, width: int = 30) -> None:
        self.label = label
        self.width = width
        self.tty = sys.stderr.isatty()
        self.start = time.monotonic()
        self.last = -1

    def __call__(self, frac: float) -> None:
        frac = min(max(frac, 0.0), 1.0)
        pct = int(frac * 100)
        if self.tty:
            if pct == self.last:
                return
            filled = int(frac * self.width)
            bar = "#" * filled + "." * (self.width - filled)
            sys.stderr.write(f"\r{self.label:<14} [{bar}] {pct:3d}% {time.monotonic() - self.start:6.1f} s")
            sys.stderr.flush()
        elif pct // 10 != self.last // 10:
            sys.stderr.write(f"{self.label}: {pct}% ({time.monotonic() - self.start:.1f} s)\n")
        self.last = pct

    def done(self) -> None:
        if self.tty:
            self(1.0)
            sys.stderr.write("\n")
