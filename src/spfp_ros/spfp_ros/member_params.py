"""The parameters every controller node declares besides the constraints' (sync_params): what its session's
settings and its topics are made from. Read-only except switch_delay and command_latency (docs/nodes.md)."""

from __future__ import annotations

from typing import Any

from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor

from spfp_core.runs.scenario import default_scenario_path
from spfp_core.team.session import LOCKSTEP_WAIT

NON_NEGATIVE = [FloatingPointRange(from_value=0.0, to_value=1e9)]


def read_only(description: str, ranged: bool = False) -> ParameterDescriptor:
    return ParameterDescriptor(
        read_only=True, description=description, floating_point_range=NON_NEGATIVE if ranged else []
    )


def declare_member_parameters(node: Any, publish_status: bool, degraded_speed: float) -> tuple[str, ...]:
    """Declare them on `node`; returns the names of those that are session settings (session_settings)."""
    p = node.declare_parameter
    p("scenario", str(default_scenario_path()), read_only("scenario YAML (curves, gains, initial constraint)"))
    p("member", "", read_only("the member of a team scenario this node controls (empty: the pair's unicycle or arm)"))
    p("mode", "lockstep", read_only("lockstep: wait for the peer's path state of each step; realtime: the latest"))
    p("control_rate", 0.0, read_only("[Hz] (0: the scenario's)", ranged=True))
    p("discretization", "", read_only(
        "how a command is made from the laws: hold (the paper's), midpoint (at the state predicted half a "
        "period ahead) or extrapolate (the last two samples' commands extrapolated half a period ahead), "
        "docs/sampled-data.md; empty: the scenario's"))  # fmt: skip
    p("command_latency", 0.0, ParameterDescriptor(
        description="[s] from a plant state's stamp to the moment its command is applied: the command is made "
        "for that moment (at most 10 control periods; the plant simulator reports the latency it sees on "
        "/diagnostics); settable while running", floating_point_range=NON_NEGATIVE))  # fmt: skip
    p("publish_status", publish_status, read_only("publish /sync/status"))
    p("switch_delay", 0.0, ParameterDescriptor(
        description="delay [s, simulated] before a parameter change of the constraint takes effect (realtime: "
        "a few periods, so that both nodes switch together)", floating_point_range=NON_NEGATIVE))  # fmt: skip
    specs = {
        "peer_timeout": (0.0, "[s, simulated] peer path state older than this: degraded (0: 5 control periods "
                         "in lockstep, 0.05 s in realtime)"),
        "peer_wait": (LOCKSTEP_WAIT, "[s, wall] lockstep: wait this long for the peer's path state of a step"),
        "plant_timeout": (0.5, "[s, wall] no plant state for this long: plant lost, not commanding"),
        "degraded_speed": (degraded_speed, "[m/s] speed along the path while degraded"),
        "degraded_gain": (1.0, "[1/s] rate at which the speed along the path goes to degraded_speed"),
    }  # fmt: skip
    for key, (default, text) in specs.items():
        p(key, default, read_only(text, ranged=True))
    p("peer_deadline", True, read_only(
        "realtime: request a QoS deadline (peer_timeout) on the peer's path states; a publisher without a "
        "deadline (a bag player) then does not match: set false"))  # fmt: skip
    return tuple(specs)


def declare_marker_rate(node: Any) -> float:
    desc = read_only("[Hz, simulated] RViz markers of the robot (0: none; the path is sent once)", ranged=True)
    return float(node.declare_parameter("marker_rate", 10.0, desc).value)
