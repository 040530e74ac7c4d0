"""How our nodes run: the executor they spin and main() in the distro's form (Jazzy)."""

from __future__ import annotations

import os
import sys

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
    """SPFP_PROFILE_DIR=DIR (a developer's tool, README "Performance"): cProfile the node's loop into
    DIR/<node name>.prof (read with `python -m pstats`); it slows the node down. DIR is created if missing."""
    folder = os.environ.get("SPFP_PROFILE_DIR")
    if not folder:
        return None
    import cProfile

    os.makedirs(folder, exist_ok=True)
    profile = cProfile.Profile()
    profile.enable()
    return profile


def run_node(factory) -> None:  # noqa: ANN001
    """main() of a node: init, build it with `factory`, spin it (its own `run(executor)` loop if it has
    one, else the executor with `poll()` between callbacks), destroy it, shut down. A configuration error
    (SpfpError) is printed with the program's name and exits 2."""
    import rclpy
    from rclpy.executors import ExternalShutdownException

    rclpy.init()
    node = None
    try:
        node = factory()
        executor = make_executor()
        executor.add_node(node)
        profile = _profiler()
        try:
            if hasattr(node, "run"):
                node.run(executor)
            else:
                while rclpy.ok():
                    executor.spin_once(timeout_sec=0.02)
                    node.poll()
        finally:
            if profile is not None:
                profile.disable()
                profile.dump_stats(os.path.join(os.environ["SPFP_PROFILE_DIR"], f"{node.get_name()}.prof"))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except SpfpError as err:
        print(f"{os.path.basename(sys.argv[0])}: error: {err}", flush=True)
        raise SystemExit(2) from None
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
