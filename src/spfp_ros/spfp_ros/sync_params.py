"""The live parameters the controllers share, declared from the scenario and validated before they are
accepted (a rejected set changes nothing): the pair's `constraint` and `constraints.<name>.<field>`, a
team's `edges.<edge>.constraint` and `edges.<edge>.constraints.<name>.<field>` for each of its edges, and
`velocity_profile.{mean,amplitude,period}`, `switch_time`, `switch_delay`."""

from __future__ import annotations

import math
from collections.abc import Iterable

from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.node import Node
from rclpy.parameter import Parameter

from spfp_core.errors import ConfigError
from spfp_core.runs.scenario import ConstraintSpec, Scenario
from spfp_core.runs.team_scenario import TeamScenario
from spfp_core.sync.config import SyncConfig, build_constraint, build_profile
from spfp_core.sync.constraint_kinds import KINDS
from spfp_core.sync.tangential import VelocityProfile
from spfp_core.team.team_law import EdgeKinds, team_config

FIELDS = {name: tuple(f.name for f in k.fields) for name, k in KINDS.items()}
UNITS = {(name, f.name): f.text for name, k in KINDS.items() for f in k.fields}


def declare(node: Node, sc: Scenario) -> dict[str, str]:
    """Declare the pair's shared parameters from the scenario; returns constraint name -> kind."""
    kinds = {name: spec.kind for name, spec in sc.constraints.items()}
    node.declare_parameter(
        "constraint", sc.schedule[0][1],
        ParameterDescriptor(description=f"active synchronization constraint, one of {sorted(kinds)}"),
    )  # fmt: skip
    _declare_constraints(node, "constraints", sc.constraints)
    _declare_profile_and_switch(node, sc.profile)
    return kinds


def declare_team(node: Node, team: TeamScenario) -> dict[str, dict[str, str]]:
    """Declare a team's shared parameters: each edge's active constraint (the schedule's first) and every
    constraint's coefficients; returns edge -> (constraint name -> kind)."""
    first = team.presets_at(0.0)
    out = {}
    for e in team.edges:
        out[e.name] = {name: spec.kind for name, spec in e.constraints.items()}
        node.declare_parameter(
            f"edges.{e.name}.constraint", first[e.name],
            ParameterDescriptor(description=f"edge {e.name} ({e.a}, {e.b}): its active constraint, one of "
                                f"{sorted(out[e.name])}"),
        )  # fmt: skip
        _declare_constraints(node, f"edges.{e.name}.constraints", e.constraints)
    _declare_profile_and_switch(node, team.profile)
    return out


def _declare_constraints(node: Node, prefix: str, specs: dict[str, ConstraintSpec]) -> None:
    for name, spec in specs.items():
        for field in FIELDS[spec.kind]:
            value = spec.params[field]
            value = [float(x) for x in value] if isinstance(value, tuple) else float(value)
            node.declare_parameter(
                f"{prefix}.{name}.{field}", value,
                ParameterDescriptor(description=f"{spec.kind} constraint {name!r}: {UNITS[(spec.kind, field)]}"),
            )  # fmt: skip


def _declare_profile_and_switch(node: Node, p: VelocityProfile) -> None:
    for field, value, desc in (
        ("mean", p.mean, "mean of v(t) [m/s]"),
        ("amplitude", p.amplitude, "amplitude of v(t) [m/s]"),
        ("period", p.period, "period of v(t) [s]"),
    ):
        node.declare_parameter(f"velocity_profile.{field}", float(value), ParameterDescriptor(description=desc))
    node.declare_parameter(
        "switch_time", 0.0,
        ParameterDescriptor(
            description="simulated time [s] at which the next change of the constraint takes effect; if it is "
            "not in the future, the change takes effect after switch_delay",
            floating_point_range=[FloatingPointRange(from_value=0.0, to_value=1e9)],
        ),
    )  # fmt: skip


def config_from(values: dict[str, object], kinds: dict[str, str]) -> SyncConfig:
    """The pair's (version-less) config from parameter values; ConfigError naming the parameter if invalid."""
    name = values["constraint"]
    if not isinstance(name, str) or name not in kinds:
        raise ConfigError("constraint", f"unknown constraint {name!r} (defined: {sorted(kinds)})")
    flat = _coefficients(values, f"constraints.{name}", kinds[name])
    return SyncConfig(name, kinds[name], flat, _profile(values))


def team_config_from(values: dict[str, object], edges: tuple[EdgeKinds, ...]) -> SyncConfig:
    """A team's (version-less) config (team_law.team_config) from parameter values; ConfigError naming the
    parameter if invalid."""
    chosen = {}
    for e in edges:
        key = f"edges.{e.name}.constraint"
        name = values[key]
        if not isinstance(name, str) or name not in e.kinds:
            raise ConfigError(key, f"unknown constraint {name!r} of edge {e.name} (defined: {sorted(e.kinds)})")
        chosen[e.name] = (name, _coefficients(values, f"edges.{e.name}.constraints.{name}", e.kinds[name]))
    return team_config(edges, chosen, _profile(values))


def _coefficients(values: dict[str, object], prefix: str, kind: str) -> tuple[float, ...]:
    flat: list[float] = []
    for field in FIELDS[kind]:
        key = f"{prefix}.{field}"
        v = values[key]
        vals = [v] if isinstance(v, (float, int, str, bool)) or v is None else list(v)  # type: ignore[call-overload]
        if not all(isinstance(x, float) and math.isfinite(x) for x in vals):
            raise ConfigError(key, f"must be finite numbers, got {v!r}")
        if field == "center" and len(vals) != 2 or field == "weights" and len(vals) != 2:
            raise ConfigError(key, f"must hold 2 numbers, got {v!r}")
        flat += vals
    return tuple(flat)


def _profile(values: dict[str, object]) -> tuple[float, float, float]:
    profile = tuple(values[f"velocity_profile.{f}"] for f in ("mean", "amplitude", "period"))
    for f, x in zip(("mean", "amplitude", "period"), profile):
        if not (isinstance(x, float) and math.isfinite(x)):
            raise ConfigError(f"velocity_profile.{f}", f"must be a finite number, got {x!r}")
    return profile  # type: ignore[return-value]


def current_values(node: Node, names: Iterable[str]) -> dict[str, object]:
    return {n: node.get_parameter(n).value for n in names}


def shared_names(kinds: dict[str, str]) -> list[str]:
    out = ["constraint"]
    for name, kind in kinds.items():
        out += [f"constraints.{name}.{f}" for f in FIELDS[kind]]
    return out + [f"velocity_profile.{f}" for f in ("mean", "amplitude", "period")]


def team_shared_names(edges: tuple[EdgeKinds, ...]) -> list[str]:
    out = []
    for e in edges:
        out.append(f"edges.{e.name}.constraint")
        for name, kind in e.kinds.items():
            out += [f"edges.{e.name}.constraints.{name}.{f}" for f in FIELDS[kind]]
    return out + [f"velocity_profile.{f}" for f in ("mean", "amplitude", "period")]


def validate(cfg: SyncConfig, la: float, lb: float) -> None:
    """Raise ConfigError unless the constraint and the profile can be built."""
    build_constraint(cfg, la, lb)
    build_profile(cfg)


def mirror_parameters(cfg: SyncConfig) -> list[Parameter]:
    """The parameters that make a node of the pair show `cfg` (adopted from its peer)."""
    params = [Parameter("constraint", Parameter.Type.STRING, cfg.name)]
    params += _constraint_parameters(f"constraints.{cfg.name}", cfg.kind, list(cfg.params))
    return params + _profile_parameters(cfg)


def team_mirror_parameters(cfg: SyncConfig, edges: tuple[EdgeKinds, ...]) -> list[Parameter]:
    """The parameters that make a team member's node show the team config `cfg` (adopted from a teammate)."""
    params, at = [], 0
    for e, part in zip(edges, cfg.name.split(",")):
        name = part.partition(":")[2]
        kind = e.kinds[name]
        count = KINDS[kind].count
        params.append(Parameter(f"edges.{e.name}.constraint", Parameter.Type.STRING, name))
        params += _constraint_parameters(f"edges.{e.name}.constraints.{name}", kind, list(cfg.params[at : at + count]))
        at += count
    return params + _profile_parameters(cfg)


def _constraint_parameters(prefix: str, kind: str, p: list[float]) -> list[Parameter]:
    out, at = [], 0
    for f in KINDS[kind].fields:
        if f.size:
            out.append(Parameter(f"{prefix}.{f.name}", Parameter.Type.DOUBLE_ARRAY, p[at : at + f.size]))
        else:
            out.append(Parameter(f"{prefix}.{f.name}", Parameter.Type.DOUBLE, p[at]))
        at += f.size or 1
    return out


def _profile_parameters(cfg: SyncConfig) -> list[Parameter]:
    return [
        Parameter(f"velocity_profile.{f}", Parameter.Type.DOUBLE, float(x))
        for f, x in zip(("mean", "amplitude", "period"), cfg.profile)
    ]
