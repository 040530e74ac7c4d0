"""How our nodes run: the executor they spin and main() in the distro's form (Jazzy)."""

from __future__ import annotations

import os
import sys
import time

from spfp_core.errors import SpfpError


def make_executor():  # noqa: ANN201
    """rclpy's EventsExecutor (experimental in Jazzy): a ping-pong round trip between two processes here
    takes a median 130 us with it against 540 us with the SingleThreadedExecutor. Our nodes use no ROS
    timers (with this wheel, timers under the EventsExecutor never fired in a test). SPFP_EXECUTOR=single
    selects the classic executor."""
    from rclpy.executors import SingleThreadedExecutor

    if os.environ.get("SPFP_EXECUTOR", "events") == "single":
        return SingleThreadedExecutor()
    from rclpy.experimental import EventsExecutor

    return EventsExecutor()


def _profiler():  # noqa: ANN202
    """SPFP_PROFILE_DIR=DIR (a developer's tool, docs/performance.md): cProfile the node's loop into
    DIR/<node name>.prof (read with `python -m pstats`); it slows the node down. DIR is created if missing."""
    folder = os.environ.get("SPFP_PROFILE_DIR")
    if not folder:
        return None
    import cProfile

    os.makedirs(folder, exist_ok=True)
    profile = cProfile.Profile()
    profile.enable()
    return profile


def stopped_by_signal(err: RuntimeError, wait_s: float = 1.0) -> bool:
    """Is this RuntimeError out of rclpy (RCLError and InvalidHandle are RuntimeErrors) part of a Ctrl-C or
    SIGTERM? Yes if the context is already down. rclpy's handler shuts the context down from a thread of its
    own, a moment after the signal, and Python's handler, which rclpy's chains to, may raise KeyboardInterrupt
    inside rclpy's C++ first: taking a message, pybind11 then raises "Unable to convert call argument '0' to
    Python object" (seen in CI with the context still up). For that error only, this waits up to `wait_s` for
    the context to go down."""
    import rclpy

    if not rclpy.ok():
        return True
    if "Unable to convert call argument" not in str(err):
        return False
    end = time.monotonic() + wait_s
    try:
        while rclpy.ok():
            if time.monotonic() >= end:
                return False
            time.sleep(0.01)
    except KeyboardInterrupt:  # the same Ctrl-C, seen by Python's handler once more
        return True
    return True


# SIGINT / SIGTERM received (run_nodes): the loops end at their next check, the nodes are destroyed and
# the context shut down after them, never under a running callback
_STOP: list[int] = []


def running() -> bool:
    """Whether a node's loop goes on: the context is up and no stop signal came."""
    import rclpy

    return rclpy.ok() and not _STOP


def run_node(factory) -> None:  # noqa: ANN001
    """main() of a node: init, build it with `factory`, spin it (its own `run(executor)` loop if it has
    one, else the executor with `poll()` between callbacks), destroy it, shut down. A configuration error
    (SpfpError) is printed with the program's name and exits 2."""
    run_nodes([factory], _spin_one)


def _spin_one(executor, nodes: list) -> None:  # noqa: ANN001

    (node,) = nodes
    if hasattr(node, "run"):
        node.run(executor)
        return
    while running():
        executor.spin_once(timeout_sec=0.02)
        node.poll()


def run_nodes(factories: list, spin, name: str | None = None, args: list[str] | None = None) -> None:  # noqa: ANN001
    """Build the nodes of `factories` in one process (in that order, on one executor), run `spin(executor,
    nodes)`, destroy them, shut down. Ctrl-C or SIGTERM is a normal stop (exit 0, nothing printed): the
    loops see it through running() at their next check, between callbacks, and the context is shut down
    only after the nodes are destroyed. A configuration error (SpfpError, or a parameter outside its
    descriptor's range) is printed with the program's name and exits 2. The profile (SPFP_PROFILE_DIR) is
    named `name`, by default the first node's."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from .stop_signals import ignore_stop_signals, stop_requests

    # Ctrl-C (in a terminal it reaches every process of the group at once) and SIGTERM are a request that
    # the loops see: rclpy's own handler would shut the context down under a running callback
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    with stop_requests(_STOP):
        _run(factories, spin, name)
    # the nodes are gone and the process only exits from here: a stop signal that comes now (the
    # launcher's SIGTERM after the terminal's SIGINT) must not turn the exit code 0 into -15
    ignore_stop_signals()


def _run(factories: list, spin, name: str | None) -> None:  # noqa: ANN001
    import rclpy
    from rclpy.exceptions import ParameterException
    from rclpy.executors import ExternalShutdownException

    nodes: list = []
    try:
        for factory in factories:
            nodes.append(factory())
        executor = make_executor()
        for node in nodes:
            executor.add_node(node)
        profile = _profiler()
        try:
            spin(executor, nodes)
        finally:
            if profile is not None:
                profile.disable()
                label = name or nodes[0].get_name()
                profile.dump_stats(os.path.join(os.environ["SPFP_PROFILE_DIR"], f"{label}.prof"))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (SpfpError, ParameterException) as err:  # a bad scenario or parameter value (its name in the text)
        print(f"{os.path.basename(sys.argv[0])}: error: {err}", flush=True)
        raise SystemExit(2) from None
    except RuntimeError as err:  # rclpy's RCLError and InvalidHandle are RuntimeErrors
        if not stopped_by_signal(err):
            raise
        # the context was shut down (SIGINT/SIGTERM) while a callback ran: that is the stop, not a failure
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
