"""Scenario files (YAML) -> frozen configuration -> library objects.

Every key is checked: an unknown key, a wrong type, a non-finite number, a circle constraint outside
(0, L_a) x (0, L_b) or a path out of the arm's reach raises ConfigError naming the field, before anything
runs. SI units throughout (metres, seconds, radians).
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..errors import ConfigError, ProjectionError
from ..geometry.curve import ClosedCurve, closed_curve
from ..geometry.parametric import Ellipse, Limacon, ParametricCurve
from ..geometry.spline import PeriodicSpline, check_waypoints
from ..robots.arm.control import ArmGains
from ..robots.arm.model import ArmModel
from ..robots.arm.urdf_paths import resolve_urdf
from ..robots.unicycle.control import UnicycleGains
from ..robots.unicycle.model import UnicycleState
from ..sync.constraint_kinds import kind
from ..sync.constraints import Constraint
from ..sync.tangential import SyncGains, VelocityProfile
from ..team.session import DEFAULT_DISCRETIZATION, DISCRETIZATIONS


class _Fields:
    """Reads one YAML mapping; every access names its path; leftover keys are an error."""

    def __init__(self, data: Any, path: str) -> None:
        if not isinstance(data, dict):
            raise ConfigError(path, f"expected a mapping, got {type(data).__name__}")
        self.data = dict(data)
        self.path = path
        self.asked: set[str] = set()  # every key read or looked for: the valid ones, for suggestions

    def _name(self, key: str) -> str:
        self.asked.add(key)
        return f"{self.path}.{key}" if self.path else key

    def has(self, key: str) -> bool:
        self.asked.add(key)
        return key in self.data

    def number(self, key: str, default: float | None = None, positive: bool = False) -> float:
        name = self._name(key)
        if key not in self.data:
            if default is None:
                raise ConfigError(name, "is required")
            return default
        return _number(self.data.pop(key), name, positive)

    def integer(self, key: str, default: int, minimum: int = 1) -> int:
        name = self._name(key)
        val = self.data.pop(key, default)
        if isinstance(val, bool) or not isinstance(val, int) or val < minimum:
            raise ConfigError(name, f"must be an integer >= {minimum}, got {val!r}")
        return val

    def vector(self, key: str, n: int, default: tuple[float, ...] | None = None) -> tuple[float, ...]:
        return self.numbers(key, n, default, exactly=True)

    def numbers(
        self, key: str, at_least: int, default: tuple[float, ...] | None = None, exactly: bool = False
    ) -> tuple[float, ...]:
        """A list of `at_least` or more numbers (`exactly`: of `at_least`; an arm's joint values: their count
        is the arm's)."""
        name = self._name(key)
        if key not in self.data:
            if default is None:
                raise ConfigError(name, "is required")
            return default
        val = self.data.pop(key)
        if not isinstance(val, (list, tuple)) or len(val) < at_least or (exactly and len(val) != at_least):
            how = "" if exactly else "at least "
            raise ConfigError(name, f"must be a list of {how}{at_least} numbers, got {val!r}")
        return tuple(_number(x, f"{name}[{i}]") for i, x in enumerate(val))

    def string(self, key: str, default: str | None = None) -> str:
        name = self._name(key)
        val = self.data.pop(key, default)
        if not isinstance(val, str):
            raise ConfigError(name, f"must be a string, got {val!r}")
        return val

    def sub(self, key: str, required: bool = True) -> _Fields:
        name = self._name(key)
        if key not in self.data:
            if required:
                raise ConfigError(name, "is required")
            return _Fields({}, name)
        return _Fields(self.data.pop(key), name)

    def raw(self, key: str) -> Any:
        if key not in self.data:
            raise ConfigError(self._name(key), "is required")
        return self.data.pop(key)

    def done(self) -> None:
        if self.data:
            key = str(sorted(self.data, key=str)[0])
            valid = sorted(self.asked)
            near = difflib.get_close_matches(key, valid, n=1, cutoff=0.6)
            hint = f"did you mean {near[0]!r}?" if near else f"valid here: {', '.join(valid)}"
            raise ConfigError(f"{self.path}.{key}" if self.path else key, f"unknown key ({hint})")


def _number(val: Any, name: str, positive: bool = False) -> float:
    if isinstance(val, bool) or not isinstance(val, (int, float)):
        hint = ""
        if isinstance(val, str):
            try:
                float(val)
                hint = " (YAML reads an exponent without a sign as text: write 1.0e+6, not 1.0e6)"
            except ValueError:
                pass
        raise ConfigError(name, f"must be a number, got {val!r}{hint}")
    x = float(val)
    if not math.isfinite(x):
        raise ConfigError(name, f"must be finite, got {val!r}")
    if positive and x <= 0.0:
        raise ConfigError(name, f"must be > 0, got {val!r}")
    return x


def _dataclass_fields(f: _Fields, default: Any) -> Any:
    """Override fields of a frozen gains dataclass from a mapping (numbers and number tuples)."""
    updates: dict[str, Any] = {}
    for fl in fields(default):
        if not f.has(fl.name):
            continue
        cur = getattr(default, fl.name)
        updates[fl.name] = f.vector(fl.name, len(cur)) if isinstance(cur, tuple) else f.number(fl.name)
    f.done()
    return replace(default, **updates)


# --- curves --------------------------------------------------------------------------------------
def parse_curve(f: _Fields, dim: int) -> ParametricCurve:
    kind = f.string("type")
    if kind == "ellipse" and dim == 2:
        c: ParametricCurve = Ellipse(*(f.number(k) for k in ("a1", "a2", "a3", "a4")))
    elif kind == "limacon" and dim == 3:
        c = Limacon(*(f.number(k) for k in ("b1", "b2", "b3", "b4", "b5", "b6", "b7")))
    elif kind == "spline":
        c = PeriodicSpline(check_waypoints(f._name("waypoints"), f.raw("waypoints"), dim))
    else:
        want = ("ellipse" if dim == 2 else "limacon") + ", spline"
        raise ConfigError(f._name("type"), f"unknown {dim}-D curve type {kind!r} (known: {want})")
    f.done()
    return c


# --- constraints ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class ConstraintSpec:
    """A named constraint: its type and coefficients (SI)."""

    name: str
    kind: str
    params: dict[str, Any]

    def flat_params(self) -> tuple[float, ...]:
        """Coefficients in the order of sync.config.SyncConfig.params."""
        return kind(self.kind, f"constraints.{self.name}.type").flatten(self.params)

    def build(self, la: float, lb: float) -> Constraint:
        """The constraint on paths of lengths la, lb [m]; ConfigError naming the field if it cannot be."""
        return kind(self.kind, f"constraints.{self.name}.type").build(self.name, la, lb, self.flat_params())


def parse_constraint(name: str, f: _Fields) -> ConstraintSpec:
    k = kind(f.string("type"), f._name("type"))
    params: dict[str, Any] = {}
    for fd in k.fields:
        params[fd.name] = f.vector(fd.name, fd.size) if fd.size else f.number(fd.name)
    f.done()
    return ConstraintSpec(name, k.name, params)


def parse_constraints(cf: _Fields) -> dict[str, ConstraintSpec]:
    """A `constraints` mapping: name -> constraint, at least one."""
    constraints = {name: parse_constraint(name, cf.sub(name)) for name in list(cf.data)}
    cf.done()
    if not constraints:
        raise ConfigError(cf.path, "at least one constraint is required")
    return constraints


# --- the robots ----------------------------------------------------------------------------------
def parse_unicycle(uf: _Fields) -> tuple[ParametricCurve, UnicycleState, UnicycleGains]:
    """A unicycle's `curve`, `initial` and `gains` (the caller checks that nothing else is left)."""
    curve = parse_curve(uf.sub("curve"), 2)
    ui = uf.sub("initial")
    x0 = UnicycleState(ui.number("x1"), ui.number("x2"), ui.number("x3"), ui.number("x4", 0.0))
    ui.done()
    return curve, x0, _dataclass_fields(uf.sub("gains", required=False), UnicycleGains())


ArmStart = tuple[tuple[float, float, float], tuple[float, ...], tuple[float, ...]]


def parse_arm(mf: _Fields, rate: float) -> tuple[Path, ParametricCurve, ArmStart, ArmGains]:
    """An arm's `urdf`, `curve`, `initial` (wrist, q_guess, qdot) and `gains` (the caller checks that nothing
    else is left)."""
    urdf = resolve_urdf(mf.string("urdf"), mf._name("urdf")) if mf.has("urdf") else default_urdf()
    curve = parse_curve(mf.sub("curve"), 3)
    mi = mf.sub("initial")
    wrist = mi.vector("wrist", 3)
    q_guess = mi.numbers("q_guess", 3)
    qdot = mi.numbers("qdot", 3, (0.0,) * len(q_guess))
    if len(qdot) != len(q_guess):
        raise ConfigError(
            mi._name("qdot"), f"must have one value per joint, as q_guess ({len(q_guess)}), got {len(qdot)}"
        )
    mi.done()
    gains = _dataclass_fields(mf.sub("gains", required=False), ArmGains())
    bw = gains.observer_bandwidth
    if not (math.isfinite(bw) and 0.0 <= bw <= rate):
        raise ConfigError(
            f"{mf.path}.gains.observer_bandwidth", f"must be in [0, control_rate = {rate:g}] rad/s, got {bw}"
        )
    return urdf, curve, (wrist, q_guess, qdot), gains  # type: ignore[return-value]


# --- the scenario --------------------------------------------------------------------------------
@dataclass(frozen=True)
class Uncertainty:
    """Relative half-widths of the plant's uniform parameter errors and the seed of their draw; or, with
    `corner` = signs (+1 / -1) of the (armature, damping, mass) errors, a corner of the box instead of a
    draw: every joint's factor 1 + sign x half-width."""

    armature: float = 0.0
    damping: float = 0.0
    mass: float = 0.0
    seed: int = 0
    corner: tuple[int, int, int] | None = None

    def __post_init__(self) -> None:
        for name in ("armature", "damping", "mass"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 <= value < 0.5:
                raise ConfigError(f"uncertainty.{name}", f"must be in [0, 0.5), got {value!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError("uncertainty.seed", f"must be an integer >= 0, got {self.seed!r}")
        if self.corner is not None and (len(self.corner) != 3 or any(c not in (-1, 1) for c in self.corner)):
            raise ConfigError("uncertainty.corner", f"must be three signs (+1 or -1), got {self.corner!r}")

    @property
    def nominal(self) -> bool:
        return self.armature == 0.0 and self.damping == 0.0 and self.mass == 0.0


DEFAULT_SETTLING_TIME = 15.0  # [s]


@dataclass(frozen=True)
class Scenario:
    """Everything a run needs, validated."""

    duration: float
    control_rate: float
    plant_substeps: int
    record_rate: float
    curve_a: ParametricCurve
    curve_b: ParametricCurve
    unicycle_initial: UnicycleState
    unicycle_gains: UnicycleGains
    urdf: Path
    arm_wrist_initial: tuple[float, float, float]
    arm_q_guess: tuple[float, ...]
    arm_qdot_initial: tuple[float, ...]
    arm_gains: ArmGains
    sync_gains: SyncGains
    profile: VelocityProfile
    constraints: dict[str, ConstraintSpec]
    schedule: tuple[tuple[float, str], ...]
    uncertainty: Uncertainty
    # how the controllers turn the continuous laws into a command held for a period: "hold" evaluates them
    # at the sampled state (the paper's, residuals O(h)), "midpoint" at the state predicted half a period
    # ahead on the nominal model, "extrapolate" (the default) extrapolates the commands of the last two
    # samples half a period ahead (both: residuals O(h^2); docs/sampled-data.md)
    discretization: str = DEFAULT_DISCRETIZATION
    # [s] the start-up that no acceptance window includes (the paper's figures leave out the first 15 s)
    settling_time: float = DEFAULT_SETTLING_TIME
    source: str = field(default="", compare=False)

    @property
    def dt(self) -> float:
        return 1.0 / self.control_rate

    def curves(self) -> tuple[ClosedCurve, ClosedCurve]:
        """(C_a, C_b) as arc-length curves (built once per parameterization)."""
        return closed_curve(self.curve_a, "unicycle.curve"), closed_curve(self.curve_b, "manipulator.curve")

    def with_options(self, **kw: Any) -> Scenario:
        return replace(self, **kw)


SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"  # package data: the paper's and the examples


def default_scenario_path() -> Path:
    """The paper's scenario (package data of spfp_core, also installed as share/spfp_core/scenarios/paper.yaml)."""
    return SCENARIOS / "paper.yaml"


def default_urdf() -> Path:
    """The paper's arm (package data of spfp_core beside the scenarios): a scenario without manipulator.urdf."""
    return SCENARIOS / "spfp_arm.urdf"


def scenario_text(sc: Scenario, raw: str) -> str:
    """The scenario as run: the file's text `raw` with the values `sc` overrides (plant uncertainty, rates,
    duration, discretization, the observer's bandwidth) put in; what the bag stores and the nodes publish."""
    data = yaml.safe_load(raw)
    u = sc.uncertainty
    data["uncertainty"] = {"armature": u.armature, "damping": u.damping, "mass": u.mass, "seed": u.seed}
    data["control_rate"] = sc.control_rate
    data["record_rate"] = sc.record_rate
    data["duration"] = sc.duration
    data["discretization"] = sc.discretization
    data.setdefault("manipulator", {}).setdefault("gains", {})["observer_bandwidth"] = sc.arm_gains.observer_bandwidth
    return yaml.safe_dump(data, sort_keys=False)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as err:
        raise ConfigError("scenario", f"cannot read {path}: {err.strerror}") from None
    except yaml.YAMLError as err:
        raise ConfigError("scenario", f"{path} is not valid YAML: {err}") from None
    if isinstance(data, dict) and "members" in data:
        raise ConfigError(
            f"{path}: members",
            "a team scenario: team_scenario.load_team reads it; the runs, the nodes and the commands take the "
            "pair's format (unicycle:, manipulator:) until they run teams (docs/scenario.md, 'A team')",
        )
    try:
        return parse_scenario(data, source=str(path))
    except ConfigError as err:
        line = _line_of(path.read_text(), err.field)
        where = f"{path}, line {line}" if line else str(path)
        raise ConfigError(f"{where}: {err.field}", err.message) from None


def _line_of(text: str, field: str) -> int | None:
    """The line of the YAML text where `field` (a path such as schedule[1].time) or its nearest enclosing
    entry is written; None if neither is in the text (a default, or a check of the whole file)."""
    lines: dict[str, int] = {}

    def walk(node: yaml.Node, path: str) -> None:
        if isinstance(node, yaml.MappingNode):
            for k, v in node.value:
                sub = f"{path}.{k.value}" if path else str(k.value)
                lines[sub] = k.start_mark.line + 1
                walk(v, sub)
        elif isinstance(node, yaml.SequenceNode):
            for i, v in enumerate(node.value):
                sub = f"{path}[{i}]"
                lines[sub] = v.start_mark.line + 1
                walk(v, sub)

    try:
        root = yaml.compose(text)
    except yaml.YAMLError:
        return None
    if root is not None:
        walk(root, "")
    while field:
        if field in lines:
            return lines[field]
        cut = max(field.rfind("."), field.rfind("["))
        field = field[:cut] if cut > 0 else ""
    return None


RunFields = tuple[float, float, int, float, str, float, "Uncertainty", VelocityProfile]


def parse_run(f: _Fields) -> RunFields:
    """The run's settings of a scenario (the pair's or a team's): duration, control_rate, plant_substeps,
    record_rate, discretization, settling_time, uncertainty, velocity_profile."""
    duration = f.number("duration", positive=True)
    rate = f.number("control_rate", 1000.0, positive=True)
    substeps = f.integer("plant_substeps", 2, minimum=2)
    record_rate = f.number("record_rate", rate, positive=True)
    discretization = f.string("discretization", DEFAULT_DISCRETIZATION)
    if discretization not in DISCRETIZATIONS:
        raise ConfigError("discretization", f"must be one of {', '.join(DISCRETIZATIONS)}, got {discretization!r}")
    settling_time = f.number("settling_time", DEFAULT_SETTLING_TIME)
    if not settling_time >= 0.0:
        raise ConfigError("settling_time", f"must be >= 0 s, got {settling_time}")
    if record_rate > rate:
        raise ConfigError("record_rate", f"must not exceed control_rate ({rate}), got {record_rate}")
    unc = f.sub("uncertainty", required=False)
    uncertainty = Uncertainty(
        unc.number("armature", 0.0), unc.number("damping", 0.0), unc.number("mass", 0.0), unc.integer("seed", 0, 0)
    )  # (each value checked by Uncertainty itself)
    unc.done()
    pf = f.sub("velocity_profile", required=False)
    profile = VelocityProfile(
        pf.number("mean", 0.05), pf.number("amplitude", 0.025), pf.number("period", 10.0, positive=True)
    )
    pf.done()
    return duration, rate, substeps, record_rate, discretization, settling_time, uncertainty, profile


def parse_scenario(data: Any, source: str = "") -> Scenario:
    """Validate a scenario mapping (the YAML's content)."""
    f = _Fields(data, "")
    duration, rate, substeps, record_rate, discretization, settling_time, uncertainty, profile = parse_run(f)
    sync_gains = _dataclass_fields(f.sub("sync_gains", required=False), SyncGains())
    if not (sync_gains.ke[0] < 0 and sync_gains.ke[1] < 0 and sync_gains.kv < 0 and max(sync_gains.kvel) < 0):
        raise ConfigError("sync_gains", f"all gains must be negative, got {sync_gains}")
    if not sync_gains.max_accel > 0:
        raise ConfigError("sync_gains.max_accel", f"must be > 0 m/s^2, got {sync_gains.max_accel}")

    uf = f.sub("unicycle")
    curve_a, x0, ugains = parse_unicycle(uf)
    uf.done()

    mf = f.sub("manipulator")
    urdf, curve_b, (wrist, q_guess, qdot), agains = parse_arm(mf, rate)
    mf.done()

    constraints = parse_constraints(f.sub("constraints"))

    sched_raw = f.raw("schedule")
    if not isinstance(sched_raw, list) or not sched_raw:
        raise ConfigError("schedule", "must be a non-empty list of {time, constraint}")
    schedule = []
    for i, item in enumerate(sched_raw):
        sf = _Fields(item, f"schedule[{i}]")
        t = sf.number("time")
        name = sf.string("constraint")
        sf.done()
        if name not in constraints:
            raise ConfigError(
                f"schedule[{i}].constraint", f"unknown constraint {name!r} (defined: {sorted(constraints)})"
            )
        if schedule and t <= schedule[-1][0]:
            raise ConfigError(f"schedule[{i}].time", f"times must increase, got {t} after {schedule[-1][0]}")
        schedule.append((t, name))
    if schedule[0][0] != 0.0:
        raise ConfigError("schedule[0].time", f"the first entry must be at time 0, got {schedule[0][0]}")
    f.done()

    sc = Scenario(
        duration,
        rate,
        substeps,
        record_rate,
        curve_a,
        curve_b,
        x0,
        ugains,
        urdf,
        wrist,
        q_guess,
        qdot,
        agains,
        sync_gains,
        profile,
        constraints,
        tuple(schedule),
        uncertainty,
        discretization,
        settling_time,
        source,
    )
    validate_geometry(sc)
    return sc


def validate_geometry(sc: Scenario) -> None:
    """Checks that need the curves: constraints fit the path lengths, the arm reaches its whole path
    away from singularities, both robots start inside their projection tubes."""
    from ..geometry.spline_checks import check_spline_geometry

    ca, cb = sc.curves()
    check_spline_geometry(ca, "unicycle.curve")
    check_spline_geometry(cb, "manipulator.curve")
    for spec in sc.constraints.values():
        spec.build(ca.length, cb.length)
    try:
        ca.project_global([sc.unicycle_initial.x1, sc.unicycle_initial.x2])
    except ProjectionError as err:
        raise ConfigError("unicycle.initial", str(err)) from None
    kind = "the pair's format takes the paper's kind of arm: 4 revolute joints, a frame 'wrist' on the third"
    try:
        arm = ArmModel.from_urdf(sc.urdf)
    except ConfigError as err:
        if err.field == "manipulator.urdf" and "no such file" in err.message:
            raise
        raise ConfigError("manipulator.urdf", f"{kind} ({err.message}); another arm runs in a team scenario") from None
    if arm.n != 4 or int(arm.model.frames[arm.frame_id].parentJoint) != 3:
        raise ConfigError(
            "manipulator.urdf",
            f"{kind} (this one has {arm.n} joints); another arm runs in a team scenario (docs/arms.md)",
        )
    check_arm_path(cb, arm, sc.arm_wrist_initial, sc.arm_q_guess, "manipulator")


def check_arm_path(
    cb: ClosedCurve, urdf: Path | ArmModel, wrist: tuple[float, ...], q_guess: tuple[float, ...], where: str,
    world: Any = None,
) -> None:  # fmt: skip
    """The arm (of `urdf`, or the model given) starts inside its path's tube, reaches every point of its
    path (in its base frame) away from singularities, and reaches its start; ConfigError naming
    `where`.curve (or its waypoint) or `where`.initial otherwise, a point of the path given as `world` (a
    map from the base frame) makes it."""
    from ..geometry.spline_checks import nearest_waypoint
    from ..robots.arm.model import ArmKinematics, inverse_kinematics

    arm = urdf if isinstance(urdf, ArmModel) else ArmModel.from_urdf(urdf)
    if len(q_guess) != arm.n:
        raise ConfigError(f"{where}.initial.q_guess", f"the arm has {arm.n} joints, got {len(q_guess)} values")
    kin = ArmKinematics(arm)
    try:
        cb.project_global(list(wrist))
    except ProjectionError as err:
        raise ConfigError(f"{where}.initial.wrist", str(err)) from None
    pts = cb.sample(96)[:-1]
    field_name = f"{where}.curve"

    def near(point: np.ndarray) -> str:  # the waypoint to name, for a spline
        nonlocal field_name
        if isinstance(cb.param, PeriodicSpline):
            i = nearest_waypoint(cb.param, point)
            field_name = f"{where}.curve.waypoints[{i}]"
            return f" (near waypoint {i})"
        return ""

    def shown(point: np.ndarray) -> list[float]:
        return (np.asarray(world(point)) if world is not None else point).round(4).tolist()

    i0 = int(np.argmin(np.linalg.norm(pts - np.asarray(wrist), axis=1)))
    qi = np.asarray(q_guess)
    for k in range(len(pts)):
        j = (i0 + k) % len(pts)
        try:
            qi = inverse_kinematics(kin, pts[j], qi)
        except ConfigError:
            tail = near(pts[j])
            raise ConfigError(
                field_name, f"point {shown(pts[j])} of the path is out of the arm's reach{tail}"
            ) from None
        _, jac, _ = kin.output(qi, np.zeros(arm.n))
        smin = float(np.linalg.svd(jac, compute_uv=False)[-1])
        if smin < 0.02:
            tail = near(pts[j])
            raise ConfigError(
                field_name,
                f"point {shown(pts[j])} of the path is near a kinematic singularity (sigma_min = {smin:.3g} m){tail}",
            )
    try:
        inverse_kinematics(kin, np.asarray(wrist), np.asarray(q_guess))
    except ConfigError as err:
        raise ConfigError(f"{where}.initial", err.message) from None


def active_constraint(schedule: tuple[tuple[float, str], ...], t: float) -> str:
    """Name of the constraint the schedule has active at time t."""
    name = schedule[0][1]
    for ts, n in schedule:
        if t + 1e-12 >= ts:
            name = n
    return name
