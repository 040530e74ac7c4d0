"""Ctrl-C and SIGTERM as a request that a loop checks between its spins, for the processes that stop others
(the launcher, the recorder) and must finish that stop whatever the moment of the signal."""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextmanager
def stop_requests(into: list[int] | None = None) -> Iterator[list[int]]:
    """While in the block, SIGINT and SIGTERM only append their number to the yielded list (`into`, if
    given, so that a caller can see after the block whether a stop was asked for). Python's own
    SIGINT handler raises KeyboardInterrupt wherever the main thread is: inside rclpy's C++ (a message being
    taken) that comes out as pybind11's RuntimeError "Unable to convert call argument" instead (a CI run of
    the launcher), and anywhere it would cut a stop of the children short. A second signal is one more
    request, not a harder stop. Outside the main thread (where handlers cannot be set) nothing changes.
    The handlers put back afterwards are Python's view of them: rclpy's own C-level handler (rclpy.init with
    its signal handlers) would not come back; the launcher and the recorder init rclpy without them."""
    stop: list[int] = [] if into is None else into
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return
    old = {sig: signal.signal(sig, lambda signum, _frame: stop.append(signum)) for sig in STOP_SIGNALS}
    try:
        yield stop
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)


def ignore_stop_signals() -> None:
    """SIGINT and SIGTERM ignored from now on (a process whose stop is done and that only exits): a late
    signal no longer ends it by the signal (exit code -2 / -15) instead of its own exit code."""
    if threading.current_thread() is threading.main_thread():
        for sig in STOP_SIGNALS:
            signal.signal(sig, signal.SIG_IGN)
