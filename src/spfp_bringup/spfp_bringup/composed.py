"""The three nodes composed into one process (`./spfp launch --composed`), as a ROS 2 component container
would hold them: the same node classes, topics and parameters, one executor; for a team scenario, every
member's controller and the plant. Parameters come as ROS
arguments addressed to each node (`--ros-args -p plant_sim:duration:=10.0 -p unicycle_controller:...`).

Why: in lockstep a step is three hops (states, path states, commands). Between processes each hop wakes a
DDS thread and then the receiver's executor; within one process Fast DDS hands a sample to its reader in
the publishing call, so a step costs a fraction of the three-process one (docs/performance.md). The
controllers still exchange path states over their topics (Assumption 2), and other processes (a
recorder, RViz, `ros2 param set`) see the same graph. The price: one process for all three, so a crash
of one node ends the others.

The plant's loop drives the executor; the controllers' watchdogs (poll) run every POLL_PERIOD between
callbacks, as their own loops would."""

from __future__ import annotations

import sys
import time

POLL_PERIOD = 0.01  # [s, wall] the controllers' watchdogs and diagnostics


class _PollingExecutor:
    """The executor, with the controllers' poll() called at most every POLL_PERIOD between callbacks."""

    def __init__(self, executor, controllers: list) -> None:  # noqa: ANN001
        self.executor, self.controllers = executor, controllers
        self.next_poll = 0.0

    def spin_once(self, timeout_sec: float | None = None) -> None:
        self.executor.spin_once(timeout_sec=timeout_sec)
        now = time.monotonic()
        if now >= self.next_poll:
            self.next_poll = now + POLL_PERIOD
            for node in self.controllers:
                node.poll()


def _spin(executor, nodes: list) -> None:  # noqa: ANN001
    """The plant's loop drives the executor (the plant is the last node), the controllers polled on it."""
    nodes[-1].run(_PollingExecutor(executor, nodes[:-1]))


TEAM_FLAG = "--team"  # before --ros-args: <member>:<kind>,... (a team's controllers, /<member>_controller)


def team_members(argv: list[str]) -> list[tuple[str, str]] | None:
    """The (member, kind) pairs of `--team base1:unicycle,arm1:manipulator,...` in `argv` (None: the pair)."""
    if TEAM_FLAG not in argv:
        return None
    at = argv.index(TEAM_FLAG)
    if at + 1 >= len(argv):
        raise SystemExit(f"composed: {TEAM_FLAG} needs <member>:<kind>,...")
    out = []
    for part in argv[at + 1].split(","):
        name, _, kind = part.partition(":")
        if not name or kind not in ("unicycle", "manipulator"):
            raise SystemExit(f"composed: {TEAM_FLAG} {part!r}: not <member>:unicycle or <member>:manipulator")
        out.append((name, kind))
    return out


def main(argv: list[str] | None = None) -> int:
    """The pair's three nodes, or with `--team` a team's controllers (each /<member>_controller, sharing
    the law's outputs where their inputs are the same: team_law.SharedEvaluations) and the plant."""
    from functools import partial

    from spfp_ros.node_main import run_nodes
    from spfp_sim.plant_sim_node import PlantSimNode
    from spfp_unicycle.controller_node import UnicycleControllerNode

    from spfp_core.team.team_law import SharedEvaluations
    from spfp_manipulator.controller_node import ManipulatorControllerNode

    args = sys.argv if argv is None else argv
    team = team_members(args)
    if team is None:
        factories = [UnicycleControllerNode, ManipulatorControllerNode, PlantSimNode]
    else:
        shared = SharedEvaluations()
        kinds = {"unicycle": UnicycleControllerNode, "manipulator": ManipulatorControllerNode}
        factories = [partial(kinds[kind], node_name=f"{name}_controller", shared_law=shared) for name, kind in team] + [
            PlantSimNode
        ]
    run_nodes(factories, _spin, name="composed", args=args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
