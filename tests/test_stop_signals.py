"""spfp_ros.stop_signals: Ctrl-C and SIGTERM become requests inside the block, and only there."""

from __future__ import annotations

import os
import signal
import threading

import pytest
from spfp_ros.stop_signals import stop_requests


@pytest.fixture(autouse=True)
def python_handlers():
    """Python's own handlers, whatever an earlier test of the session left (a test that ran rclpy in this
    process can leave SIGINT ignored), and the ones found put back after."""
    found = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    yield
    for sig, handler in found.items():
        signal.signal(sig, handler if handler is not None else signal.SIG_DFL)


def test_signals_are_requests_inside_the_block_and_the_old_handlers_come_back():
    before = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    with stop_requests() as stop:
        os.kill(os.getpid(), signal.SIGINT)  # would raise KeyboardInterrupt here without the block
        os.kill(os.getpid(), signal.SIGTERM)  # would end the test run
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(100):  # Python runs handlers between bytecodes
            if len(stop) == 3:
                break
    assert stop == [signal.SIGINT, signal.SIGTERM, signal.SIGINT]
    assert {sig: signal.getsignal(sig) for sig in before} == before
    with pytest.raises(KeyboardInterrupt):
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(100):
            pass


def test_outside_the_main_thread_nothing_changes():
    seen = []

    def body() -> None:
        with stop_requests() as stop:
            seen.append((stop, signal.getsignal(signal.SIGINT)))

    t = threading.Thread(target=body)
    t.start()
    t.join(timeout=5)
    assert seen == [([], signal.default_int_handler)]
