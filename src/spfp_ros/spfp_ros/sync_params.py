"""The live parameters both controllers share: `constraint`, `constraints.<name>.<field>`,
`velocity_profile.{mean,amplitude,period}`, `switch_time`, `switch_delay`, declared from the scenario and
validated before they are accepted (a rejected set changes nothing)."""

from __future__ import annotations

import math
from collections.abc import Iterable

from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.node import Node
from rclpy.parameter import Parameter

from spfp_core.constraint_kinds import KINDS
from spfp_core.errors import ConfigError
from spfp_core.scenario import Scenario
from spfp_core.sync_config import SyncConfig, build_constraint, build_profile

FIELDS = {name: tuple(f.name for f in k.fields) for name, k in KINDS.items()}
UNITS = {(name, f.name): f.text for name, k in KINDS.items() for f in k.fields}


def declare(node: Node, sc: Scenario) -> dict[str, str]:
    """Declare the shared parameters from the scenario; returns constraint name -> kind."""
    kinds = {name: spec.kind for name, spec in sc.constraints.items()}
    node.declare_parameter(
        "constraint", sc.schedule[0][1],
        ParameterDescriptor(description=f"active synchronization constraint, one of {sorted(kinds)}"),
    )  # fmt: skip
    for name, spec in sc.constraints.items():
        for field in FIELDS[spec.kind]:
            value = spec.params[field]
            value = [float(x) for x in value] if isinstance(value, tuple) else float(value)
            node.declare_parameter(
                f"constraints.{name}.{field}", value,
                ParameterDescriptor(description=f"{spec.kind} constraint {name!r}: {UNITS[(spec.kind, field)]}"),
            )  # fmt: skip
    p = sc.profile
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
    return kinds


def config_from(values: dict[str, object], kinds: dict[str, str]) -> SyncConfig:
    """A (version-less) config from parameter values; ConfigError naming the parameter if invalid."""
    name = values["constraint"]
    if not isinstance(name, str) or name not in kinds:
        raise ConfigError("constraint", f"unknown constraint {name!r} (defined: {sorted(kinds)})")
    kind = kinds[name]
    flat: list[float] = []
    for field in FIELDS[kind]:
        key = f"constraints.{name}.{field}"
        v = values[key]
        vals = [v] if isinstance(v, (float, int, str, bool)) or v is None else list(v)
        if not all(isinstance(x, float) and math.isfinite(x) for x in vals):
            raise ConfigError(key, f"must be finite numbers, got {v!r}")
        if field == "center" and len(vals) != 2 or field == "weights" and len(vals) != 2:
            raise ConfigError(key, f"must hold 2 numbers, got {v!r}")
        flat += vals
    profile = tuple(values[f"velocity_profile.{f}"] for f in ("mean", "amplitude", "period"))
    for f, x in zip(("mean", "amplitude", "period"), profile):
        if not (isinstance(x, float) and math.isfinite(x)):
            raise ConfigError(f"velocity_profile.{f}", f"must be a finite number, got {x!r}")
    return SyncConfig(name, kind, tuple(flat), profile)  # type: ignore[arg-type]


def current_values(node: Node, names: Iterable[str]) -> dict[str, object]:
    return {n: node.get_parameter(n).value for n in names}


def shared_names(kinds: dict[str, str]) -> list[str]:
    out = ["constraint"]
    for name, kind in kinds.items():
        out += [f"constraints.{name}.{f}" for f in FIELDS[kind]]
    return out + [f"velocity_profile.{f}" for f in ("mean", "amplitude", "period")]


def validate(cfg: SyncConfig, la: float, lb: float) -> None:
    """Raise ConfigError unless the constraint and the profile can be built."""
    build_constraint(cfg, la, lb)
    build_profile(cfg)


def mirror_parameters(cfg: SyncConfig) -> list[Parameter]:
    """The parameters that make a node show `cfg` (adopted from its peer)."""
    params = [Parameter("constraint", Parameter.Type.STRING, cfg.name)]
    p = list(cfg.params)
    if cfg.kind == "circle":
        params += [
            Parameter(f"constraints.{cfg.name}.center", Parameter.Type.DOUBLE_ARRAY, p[:2]),
            Parameter(f"constraints.{cfg.name}.radius", Parameter.Type.DOUBLE, p[2]),
        ]
    elif cfg.kind == "velocity":
        params.append(Parameter(f"constraints.{cfg.name}.weights", Parameter.Type.DOUBLE_ARRAY, p))
    else:
        params += [
            Parameter(f"constraints.{cfg.name}.c1", Parameter.Type.DOUBLE, p[0]),
            Parameter(f"constraints.{cfg.name}.c2", Parameter.Type.DOUBLE, p[1]),
        ]
    for f, x in zip(("mean", "amplitude", "period"), cfg.profile):
        params.append(Parameter(f"velocity_profile.{f}", Parameter.Type.DOUBLE, float(x)))
    return params
