"""A small progress bar on stderr: one line that updates on a terminal, a line per 10 % in a log."""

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
        self.drawn = ""

    def __call__(self, frac: float, detail: str = "") -> None:
        frac = min(max(frac, 0.0), 1.0)
        pct = int(frac * 100)
        tail = f"; {detail}" if detail else ""
        if self.tty:
            if pct == self.last and not detail:
                return
            filled = int(frac * self.width)
            bar = "#" * filled + "." * (self.width - filled)
            line = f"{self.label:<14} [{bar}] {pct:3d}% {time.monotonic() - self.start:6.1f} s{tail}"
            if line == self.drawn:
                return
            self.drawn = line
            sys.stderr.write(f"\r{line}\x1b[K")  # (the rest of a longer line before it erased)
            sys.stderr.flush()
        elif pct // 10 != self.last // 10:
            sys.stderr.write(f"{self.label}: {pct}% ({time.monotonic() - self.start:.1f} s){tail}\n")
        self.last = pct

    def end_line(self) -> None:
        """End the bar's line on a terminal (before other output), if one was drawn."""
        if self.tty and self.last >= 0:
            sys.stderr.write("\n")
            sys.stderr.flush()
            self.last = -1

    def note(self, text: str) -> None:
        """A line of its own above the bar (the bar is redrawn at the next update)."""
        sys.stderr.write(("\r\x1b[K" if self.tty else "") + text + "\n")
        sys.stderr.flush()
        self.last = -1 if self.tty else self.last

    def done(self) -> None:
        if self.tty:
            self(1.0)
            sys.stderr.write("\n")
