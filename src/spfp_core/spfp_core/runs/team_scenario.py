"""Team scenario files (YAML) -> a frozen team (docs/scenario.md, "A team"): members, edges, a schedule of
the edges' constraints. The paper's pair file (its `unicycle:` and `manipulator:` sections) loads as a
two-member team with the paper's choices (`team_of_pair`).

Everything is checked before anything runs, each error naming the member, the edge or the field: member
names, kinds, paths and starts (every arm's path reached from its base), each edge's two members and
constraints, the graph (a spanning tree, all edges of one domain), every edge's constraint at time 0, and
every state of the schedule's zero set (dG of full rank along it: sync.zero_set).
"""

from __future__ import annotations

import functools
import math
import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..errors import ConfigError, ProjectionError
from ..geometry.curve import ClosedCurve, closed_curve
from ..geometry.parametric import Jet, ParametricCurve
from ..geometry.spline import PeriodicSpline
from ..robots.arm.control import PAPER_OUTPUTS, ArmGains, Redundancy
from ..robots.arm.model import OUTPUT_FRAME, ArmKinematics, ArmModel, inverse_kinematics
from ..robots.arm.redundancy import decoupling_margin, null_space_weights, path_configurations
from ..robots.unicycle.control import UnicycleGains
from ..robots.unicycle.model import UnicycleState
from ..sync.graph import Edge, TeamGraph
from ..sync.graph_law import ORIENTATIONS, GraphLaw, TeamGains
from ..sync.tangential import SyncGains, VelocityProfile
from .scenario import (
    ConstraintSpec,
    Scenario,
    Uncertainty,
    _Fields,
    _line_of,
    _number,
    check_arm_path,
    load_scenario,
    parse_arm,
    parse_constraints,
    parse_run,
    parse_unicycle,
)

NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")  # a member's name is its ROS namespace
SPEED_METRICS = ("euclidean", "rms")
DEFAULT_KVEL = -5.0  # [1/s] K^v of (27), each member's
SWITCH_SEEDS = 4  # points of a state's zero set from which the next state's is traced


@dataclass(frozen=True)
class BasePose:
    """Where an arm's base stands in the world: position [m] and roll, pitch, yaw [rad] (URDF's convention:
    R = Rz(yaw) Ry(pitch) Rx(roll))."""

    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def rotation(self) -> np.ndarray:
        r, p, y = self.rpy
        cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
        return np.array(
            [
                [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                [-sp, cp * sr, cp * cr],
            ]
        )

    def to_base(self, world: tuple[float, ...] | np.ndarray) -> np.ndarray:
        """A world point [m] in the base's frame."""
        return self.rotation().T @ (np.asarray(world, dtype=float) - np.asarray(self.xyz))

    def to_world(self, base: tuple[float, ...] | list[float] | np.ndarray) -> np.ndarray:
        """A point of the base's frame [m] in the world."""
        return self.rotation() @ np.asarray(base, dtype=float) + np.asarray(self.xyz)


_IDENTITY = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


@dataclass(frozen=True)
class Moved:
    """A parametric curve moved rigidly: c(lam) = R inner(lam) + shift (its arc length unchanged)."""

    inner: ParametricCurve
    rot: tuple[tuple[float, ...], ...]
    shift: tuple[float, ...]

    @property
    def dim(self) -> int:
        return self.inner.dim

    def derivatives(self, lam: float) -> Jet:
        r = self.rot
        if r == _IDENTITY:  # a base moved without turning: the derivatives are the inner curve's
            d0, d1, d2, d3 = self.inner.derivatives(lam)
            return [d0[0] + self.shift[0], d0[1] + self.shift[1], d0[2] + self.shift[2]], d1, d2, d3
        out = []
        for k, d in enumerate(self.inner.derivatives(lam)):
            v = [sum(r[i][j] * d[j] for j in range(3)) for i in range(3)]
            out.append([v[i] + self.shift[i] for i in range(3)] if k == 0 else v)
        return out[0], out[1], out[2], out[3]


@dataclass(frozen=True)
class UnicycleMember:
    """A dynamic unicycle on its own closed path in the plane (world frame)."""

    name: str
    curve: ParametricCurve
    initial: UnicycleState
    gains: UnicycleGains
    kvel: float = DEFAULT_KVEL

    kind = "unicycle"

    def path(self) -> ClosedCurve:
        return closed_curve(self.curve, f"members.{self.name}.curve")

    def start_eta1(self) -> float:
        """Where on its path [m] the member starts (its start projected)."""
        return self.path().project_global([self.initial.x1, self.initial.x2]).s


@dataclass(frozen=True)
class ArmMember:
    """An arm at `base` with its wrist on its own closed path; `curve` and `wrist` in the world frame."""

    name: str
    urdf: Path
    base: BasePose
    curve: ParametricCurve
    wrist: tuple[float, float, float]
    q_guess: tuple[float, ...]
    qdot: tuple[float, ...]
    gains: ArmGains
    uncertainty: Uncertainty
    kvel: float = DEFAULT_KVEL
    tool: str = OUTPUT_FRAME  # the URDF frame of the output point
    locked: tuple[tuple[str, float], ...] = ()  # joints held at a value [rad or m]
    # the artificial outputs (docs/arms.md): given, COMPUTED from the path, or None: the paper's phi for an
    # arm of 4 joints named without a tool, else computed
    redundancy: Redundancy | str | None = None

    kind = "manipulator"

    def model(self) -> ArmModel:
        """The nominal model of the member's arm (built once per URDF, tool and locked joints)."""
        return arm_model(self.urdf, self.tool, self.locked, f"members.{self.name}")

    def outputs(self) -> Redundancy:
        """The artificial outputs its controller holds (resolved once per member)."""
        return member_outputs(self)

    def curve_in_base(self) -> ParametricCurve:
        """The path in the arm's base frame (what its controller follows); the curve itself at the origin."""
        if self.base == BasePose():
            return self.curve
        rt = self.base.rotation().T
        shift = -rt @ np.asarray(self.base.xyz)
        return Moved(self.curve, tuple(tuple(row) for row in rt.tolist()), tuple(shift.tolist()))

    def wrist_in_base(self) -> tuple[float, float, float]:
        x, y, z = self.base.to_base(self.wrist).tolist()
        return x, y, z

    def path(self) -> ClosedCurve:
        return closed_curve(self.curve_in_base(), f"members.{self.name}.curve")

    def start_eta1(self) -> float:
        return self.path().project_global(list(self.wrist_in_base())).s


Member = UnicycleMember | ArmMember

COMPUTED = "computed"
RK4_STABLE = 2.5  # h lambda for a damped mode: RK4 is stable to 2.785 on the negative real axis
MIN_DECOUPLING = 0.02  # the smallest singular value of [J; S] a path may take its arm to (as for J alone)


@functools.lru_cache(maxsize=32)
def arm_model(urdf: Path, tool: str, locked: tuple[tuple[str, float], ...], where: str) -> ArmModel:
    """ArmModel.from_urdf, built once per arguments (a model is not changed after it is built)."""
    return ArmModel.from_urdf(urdf, tool, dict(locked), where)


@functools.lru_cache(maxsize=32)
def member_outputs(m: ArmMember) -> Redundancy:
    """An arm member's artificial outputs: its own, the paper's phi = q2 + q3 + q4 held at gains.pitch (an
    arm of 4 joints named without a tool, as the pair's), or computed along its path from its start
    (robots/arm/redundancy.py: S from the null spaces of J, phi_ref = S q at the start)."""
    if isinstance(m.redundancy, Redundancy):
        return m.redundancy
    arm = m.model()
    if m.redundancy is None and arm.n == 4 and m.tool == OUTPUT_FRAME:
        return Redundancy(PAPER_OUTPUTS, (m.gains.pitch,))
    if arm.n == 3:
        return Redundancy((), ())
    kin = ArmKinematics(arm)
    q0 = inverse_kinematics(kin, np.asarray(m.wrist_in_base()), np.asarray(m.q_guess))
    weights = null_space_weights(kin, path_configurations(kin, m.path(), None, None, q0, 60, f"members.{m.name}"))
    return Redundancy(weights, tuple(float(x) for x in np.asarray(weights) @ q0))


@dataclass(frozen=True)
class EdgeSpec:
    """Edge `name` between members `a` and `b` (the first and second argument of its constraints), and the
    constraints it may carry (by name)."""

    name: str
    a: str
    b: str
    constraints: dict[str, ConstraintSpec]


@dataclass(frozen=True)
class TeamScenario:
    """A validated team: what a run of N members needs. `schedule`: (time [s], edge, constraint), each
    edge's first at time 0; `weights`: the speed metric (None: the identity); `sync_gains`' kvel is
    unused (each member's `kvel`)."""

    duration: float
    control_rate: float
    plant_substeps: int
    record_rate: float
    discretization: str
    settling_time: float
    profile: VelocityProfile
    sync_gains: SyncGains
    members: tuple[Member, ...]
    edges: tuple[EdgeSpec, ...]
    schedule: tuple[tuple[float, str, str], ...]
    weights: tuple[float, ...] | None
    orientation: str
    source: str = field(default="", compare=False)

    @property
    def dt(self) -> float:
        return 1.0 / self.control_rate

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(m.name for m in self.members)

    def lengths(self) -> tuple[float, ...]:
        """Each member's path length [m]."""
        return tuple(m.path().length for m in self.members)

    def presets_at(self, t: float) -> dict[str, str]:
        """Edge -> the name of its constraint in force at time t [s] by the schedule."""
        out: dict[str, str] = {}
        for ts, edge, name in self.schedule:
            if ts <= t + 1e-12:
                out[edge] = name
        return out

    def graph(self, presets: dict[str, str], lengths: tuple[float, ...] | None = None) -> TeamGraph:
        """The constraint graph with each edge's constraint `presets[edge]`; ConfigError naming the edge."""
        ls = lengths or self.lengths()
        index = {m.name: i for i, m in enumerate(self.members)}
        edges = []
        for e in self.edges:
            spec = e.constraints[presets[e.name]]
            try:
                c = spec.build(ls[index[e.a]], ls[index[e.b]])
            except ConfigError as err:
                raise ConfigError(f"edges.{e.name}.{err.field}", err.message) from None
            edges.append(Edge(e.name, e.a, e.b, c))
        return TeamGraph(self.names, tuple(edges))

    def law(self, presets: dict[str, str], lengths: tuple[float, ...] | None = None) -> GraphLaw:
        g = self.sync_gains
        gains = TeamGains(g.ke, g.kv, tuple(m.kvel for m in self.members), g.max_accel)
        return GraphLaw(self.graph(presets, lengths), gains, self.weights, self.orientation)

    def states(self) -> list[tuple[float, dict[str, str]]]:
        """(time [s], edge -> constraint) of each distinct state of the schedule, the first at 0."""
        out: list[tuple[float, dict[str, str]]] = []
        for t in sorted({ts for ts, _, _ in self.schedule}):
            out.append((t, self.presets_at(t)))
        return out


def _member_name(value: Any, where: str) -> str:
    if not isinstance(value, str) or not NAME.match(value):
        raise ConfigError(where, f"must be a name of letters, digits and _ starting with a letter, got {value!r}")
    return value


def _base(f: _Fields) -> BasePose:
    pose = BasePose(f.vector("xyz", 3, (0.0, 0.0, 0.0)), f.vector("rpy", 3, (0.0, 0.0, 0.0)))  # type: ignore[arg-type]
    f.done()
    return pose


def _member(f: _Fields, rate: float, kvel: float, uncertainty: Uncertainty) -> Member:
    name = _member_name(f.raw("name"), f._name("name"))
    kind = f.string("kind")
    if kind == "unicycle":
        curve, x0, gains = parse_unicycle(f)
        f.done()
        return UnicycleMember(name, curve, x0, gains, kvel)
    if kind == "manipulator":
        base = _base(f.sub("base", required=False))
        urdf, curve, (wrist, q_guess, qdot), agains = parse_arm(f, rate)
        tool = f.string("tool", OUTPUT_FRAME)
        locked = _locked(f)
        redundancy = _redundancy(f)
        f.done()
        return ArmMember(
            name, urdf, base, curve, wrist, q_guess, qdot, agains, uncertainty, kvel, tool, locked, redundancy
        )
    raise ConfigError(f._name("kind"), f"must be unicycle or manipulator, got {kind!r}")


def _locked(f: _Fields) -> tuple[tuple[str, float], ...]:
    """`locked`: a mapping joint -> value [rad or m]."""
    if not f.has("locked"):
        return ()
    raw, where = f.raw("locked"), f._name("locked")
    if not isinstance(raw, dict):
        raise ConfigError(where, f"must be a mapping joint -> value, got {raw!r}")
    return tuple((str(k), _number(v, f"{where}.{k}")) for k, v in raw.items())


def _redundancy(f: _Fields) -> Redundancy | str | None:
    """`redundancy`: computed, or {weights: [[n numbers] x (n - 3)], reference: [n - 3 numbers]}."""
    if not f.has("redundancy"):
        return None
    raw, where = f.raw("redundancy"), f._name("redundancy")
    if raw == COMPUTED:
        return COMPUTED
    if not isinstance(raw, dict):
        raise ConfigError(where, f"must be {COMPUTED} or a mapping with weights and reference, got {raw!r}")
    g = _Fields(raw, where)
    rows = g.raw("weights")
    if not isinstance(rows, list) or not rows or not all(isinstance(r, list) for r in rows):
        raise ConfigError(f"{where}.weights", f"must be a list of rows of numbers, got {rows!r}")
    weights = tuple(
        tuple(_number(x, f"{where}.weights[{i}][{j}]") for j, x in enumerate(r)) for i, r in enumerate(rows)
    )
    reference = g.numbers("reference", 1)
    g.done()
    return Redundancy(weights, reference)


def _list(f: _Fields, key: str) -> list[Any]:
    raw = f.raw(key)
    if not isinstance(raw, list) or not raw:
        raise ConfigError(key, "must be a non-empty list")
    return raw


def _kvel(raw: Any, names: list[str]) -> dict[str, float]:
    """sync_gains.kvel: one number for every member, or a mapping member -> number (the rest the default)."""
    if raw is None:
        return dict.fromkeys(names, DEFAULT_KVEL)
    if isinstance(raw, dict):
        for k in raw:
            if k not in names:
                raise ConfigError(f"sync_gains.kvel.{k}", f"not a member (members: {', '.join(names)})")
        return {n: _number(raw.get(n, DEFAULT_KVEL), f"sync_gains.kvel.{n}") for n in names}
    return dict.fromkeys(names, _number(raw, "sync_gains.kvel"))


def parse_team(data: Any, source: str = "") -> TeamScenario:
    """Validate a team scenario mapping (a YAML file with `members:` and `edges:`)."""
    f = _Fields(data, "")
    duration, rate, substeps, record_rate, discretization, settling_time, uncertainty, profile = parse_run(f)
    gf = f.sub("sync_gains", required=False)
    d = SyncGains()
    sync = SyncGains(gf.vector("ke", 2, d.ke), gf.number("kv", d.kv), d.kvel, gf.number("max_accel", d.max_accel))  # type: ignore[arg-type]
    kvel_raw = gf.raw("kvel") if gf.has("kvel") else None
    gf.done()
    if not (sync.ke[0] < 0 and sync.ke[1] < 0 and sync.kv < 0):
        raise ConfigError("sync_gains", f"ke and kv must be negative, got ke {sync.ke}, kv {sync.kv}")
    if not sync.max_accel > 0:
        raise ConfigError("sync_gains.max_accel", f"must be > 0 m/s^2, got {sync.max_accel}")

    raw_members = _list(f, "members")
    names: list[str] = []
    for i, item in enumerate(raw_members):
        if not isinstance(item, dict):
            raise ConfigError(f"members[{i}]", f"expected a mapping, got {type(item).__name__}")
        name = _member_name(item.get("name"), f"members[{i}].name")
        if name in names:
            raise ConfigError(f"members[{i}].name", f"two members are named {name!r}")
        names.append(name)
    kvel = _kvel(kvel_raw, names)
    for n, k in kvel.items():
        if not k < 0:
            raise ConfigError(f"sync_gains.kvel.{n}", f"must be negative, got {k}")
    members: list[Member] = []
    arms = 0
    for i, item in enumerate(raw_members):
        # every arm draws its own plant errors: the first with the scenario's seed, the next with seed + 1, ...
        own = Uncertainty(uncertainty.armature, uncertainty.damping, uncertainty.mass, uncertainty.seed + arms)
        m = _member(_Fields(item, f"members.{names[i]}"), rate, kvel[names[i]], own)
        arms += m.kind == "manipulator"
        members.append(m)

    edges: list[EdgeSpec] = []
    for i, item in enumerate(_list(f, "edges")):
        if not isinstance(item, dict):
            raise ConfigError(f"edges[{i}]", f"expected a mapping, got {type(item).__name__}")
        name = _member_name(item.get("name"), f"edges[{i}].name")
        if any(e.name == name for e in edges):
            raise ConfigError(f"edges[{i}].name", f"two edges are named {name!r}")
        ef = _Fields({k: v for k, v in item.items() if k != "name"}, f"edges.{name}")
        between = ef.raw("between")
        if not isinstance(between, list) or len(between) != 2 or not all(isinstance(x, str) for x in between):
            raise ConfigError(f"edges.{name}.between", f"must be a list of two member names, got {between!r}")
        for x in between:
            if x not in names:
                raise ConfigError(f"edges.{name}.between", f"{x!r} is not a member (members: {', '.join(names)})")
        constraints = parse_constraints(ef.sub("constraints"))
        ef.done()
        edges.append(EdgeSpec(name, between[0], between[1], constraints))

    schedule: list[tuple[float, str, str]] = []
    for i, item in enumerate(_list(f, "schedule")):
        sf = _Fields(item, f"schedule[{i}]")
        t = sf.number("time")
        if len(edges) > 1 and not sf.has("edge"):
            raise ConfigError(f"schedule[{i}].edge", f"is required: the team has {len(edges)} edges")
        edge = sf.string("edge", edges[0].name)
        name = sf.string("constraint")
        sf.done()
        spec = next((e for e in edges if e.name == edge), None)
        if spec is None:
            raise ConfigError(
                f"schedule[{i}].edge", f"unknown edge {edge!r} (edges: {', '.join(e.name for e in edges)})"
            )
        if name not in spec.constraints:
            raise ConfigError(
                f"schedule[{i}].constraint",
                f"edge {edge!r} has no constraint {name!r} (it has {sorted(spec.constraints)})",
            )
        before = [ts for ts, e, _ in schedule if e == edge]
        if before and t <= before[-1]:
            raise ConfigError(f"schedule[{i}].time", f"edge {edge!r}: times must increase, got {t} after {before[-1]}")
        if not before and t != 0.0:
            raise ConfigError(f"schedule[{i}].time", f"edge {edge!r}: its first entry must be at time 0, got {t}")
        schedule.append((t, edge, name))
    for e in edges:
        if not any(x == e.name for _, x, _ in schedule):
            raise ConfigError("schedule", f"edge {e.name!r} has no constraint at time 0")

    weights = _speed_metric(f, names)
    orientation = f.string("orientation", "continuous")
    if orientation not in ORIENTATIONS:
        raise ConfigError("orientation", f"must be one of {', '.join(ORIENTATIONS)}, got {orientation!r}")
    f.done()
    team = TeamScenario(
        duration, rate, substeps, record_rate, discretization, settling_time, profile, sync, tuple(members),
        tuple(edges), tuple(sorted(schedule, key=lambda s: s[0])), weights, orientation, source,
    )  # fmt: skip
    validate_team(team)
    return team


def _speed_metric(f: _Fields, names: list[str]) -> tuple[float, ...] | None:
    """speed_metric: euclidean (the identity: v(t) the length of all members' speeds, the paper's), rms
    (weights 1 / N: their root-mean-square speed), or a mapping member -> weight > 0 (the rest 1)."""
    if not f.has("speed_metric"):
        return None
    raw = f.raw("speed_metric")
    if raw == "euclidean":
        return None
    if raw == "rms":
        return (1.0 / len(names),) * len(names)
    if isinstance(raw, dict):
        for k in raw:
            if k not in names:
                raise ConfigError(f"speed_metric.{k}", f"not a member (members: {', '.join(names)})")
        weights = tuple(_number(raw.get(n, 1.0), f"speed_metric.{n}", positive=True) for n in names)
        return weights
    raise ConfigError("speed_metric", f"must be euclidean, rms or a mapping member -> weight, got {raw!r}")


def check_arm_outputs(m: ArmMember, arm: ArmModel, path: ClosedCurve, where: str, world: Any) -> list[np.ndarray]:
    """Along the whole path with its outputs held (the configurations (7) keeps it in): every joint within
    its limits and [J; S] well conditioned; ConfigError naming the joint or the margin, and the point."""
    if len(m.qdot) != arm.n:
        raise ConfigError(f"{where}.initial.qdot", f"the arm has {arm.n} joints, got {len(m.qdot)} values")
    red = m.outputs()
    red.check(arm.n, f"{where}.redundancy")
    kin = ArmKinematics(arm)
    q0 = inverse_kinematics(kin, np.asarray(m.wrist_in_base()), np.asarray(m.q_guess))
    qs = path_configurations(kin, path, red.weights, red.reference, q0, 96, where)
    for q in qs:
        point = np.round(world(kin.position(q)), 4).tolist()
        low, high = q < arm.lower_limit, q > arm.upper_limit
        if np.any(low | high):
            j = int(np.argmax(low | high))
            side, limit = ("below", arm.lower_limit[j]) if low[j] else ("above", arm.upper_limit[j])
            raise ConfigError(
                f"{where}.curve",
                f"at point {point} of the path joint {arm.joint_names[j]!r} would be at {q[j]:.4f} rad, "
                f"{side} its limit {limit:.4f} rad (with the arm's outputs held; {where}.redundancy)",
            )
    margin = decoupling_margin(kin, red.weights, qs)
    if margin < MIN_DECOUPLING:
        raise ConfigError(
            f"{where}.redundancy",
            f"the decoupling matrix nearly loses its rank along the path (sigma_min of [J; S] = {margin:.3g} "
            f"< {MIN_DECOUPLING}): choose other outputs or another path",
        )
    return qs


def check_plant_step(m: ArmMember, arm: ArmModel, qs: list[np.ndarray], h: float, substeps: int) -> None:
    """The plant's RK4 step h [s] resolves the arm's fastest damped mode: h lambda <= RK4_STABLE for the
    largest eigenvalue lambda of M(q)^-1 D over the configurations `qs`, at the uncertainty box's worst
    corner (damping up, inertia down; a light link behind a damped joint and no rotor inertia make it
    stiff); ConfigError naming the joint and the substeps it needs otherwise."""
    import pinocchio as pin

    u = m.uncertainty
    worst = (1.0 + u.damping) / (1.0 - max(u.armature, u.mass))
    data = arm.model.createData()
    lam, joint = 0.0, arm.joint_names[0]
    for q in qs:
        mass = pin.crba(arm.model, data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        vals, vecs = np.linalg.eig(np.linalg.solve(mass, np.diag(arm.damping)))
        k = int(np.argmax(vals.real))
        if worst * float(vals.real[k]) > lam:
            lam, joint = worst * float(vals.real[k]), arm.joint_names[int(np.argmax(np.abs(vecs[:, k])))]
    if h * lam > RK4_STABLE:
        need = math.ceil(substeps * h * lam / RK4_STABLE)
        raise ConfigError(
            "plant_substeps",
            f"{substeps} RK4 steps a period cannot integrate members.{m.name}'s joint {joint!r} (damping over "
            f"inertia {lam:.3g} 1/s): it needs at least {need}",
        )


def validate_team(team: TeamScenario) -> None:
    """The checks that need the paths: each member's path and start (arms: from their bases), every edge's
    constraints on its members' path lengths, the graph, and the zero set of every state of the schedule."""
    from ..geometry.spline_checks import check_spline_geometry

    lengths, starts = [], []
    for m in team.members:
        where = f"members.{m.name}"
        path = m.path()
        if isinstance(m.curve, PeriodicSpline):  # as drawn, in the world frame
            check_spline_geometry(closed_curve(m.curve, f"{where}.curve"), f"{where}.curve")
        if isinstance(m, UnicycleMember):
            try:
                starts.append(path.project_global([m.initial.x1, m.initial.x2]).s)
            except ProjectionError as err:
                raise ConfigError(f"{where}.initial", str(err)) from None
        else:
            rot, xyz = m.base.rotation(), np.asarray(m.base.xyz)
            world = lambda p, r=rot, t=xyz: r @ p + t  # noqa: E731
            arm = m.model()
            check_arm_path(path, arm, m.wrist_in_base(), m.q_guess, where, world)
            qs = check_arm_outputs(m, arm, path, where, world)
            check_plant_step(m, arm, qs[:: max(1, len(qs) // 8)], team.dt / team.plant_substeps, team.plant_substeps)
            starts.append(path.project_global(list(m.wrist_in_base())).s)
        lengths.append(path.length)
    ls, start = tuple(lengths), tuple(starts)
    index = {m.name: i for i, m in enumerate(team.members)}
    for e in team.edges:
        for spec in e.constraints.values():
            try:
                spec.build(ls[index[e.a]], ls[index[e.b]])
            except ConfigError as err:
                raise ConfigError(f"edges.{e.name}.{err.field}", err.message) from None
    if len(team.edges) == 1:  # dG is one row, nonzero wherever (19) is defined
        return
    # a switch finds the team somewhere on the zero set it leaves: every state's traces start from the start
    # and from points of every other state's zero set (the schedule's next one, or any, by a parameter that
    # names a state of the schedule: the nodes do not trace those again, team_law.TeamLaw.checked)
    states = team.states()
    samples: list[list[tuple[float, ...]]] = []
    for t, presets in states:
        report = _checked(team, presets, ls, [start, *(p for ps in samples for p in ps)], t)
        points = report.points  # (velocity constraints have no zero set to trace: none)
        samples.append([points[k * len(points) // SWITCH_SEEDS] for k in range(SWITCH_SEEDS) if points])
    for i, (t, presets) in enumerate(states[:-1]):  # and from the states after each
        later = [p for ps in samples[i + 1 :] for p in ps]
        if later:
            _checked(team, presets, ls, later, t)


def _checked(team: TeamScenario, presets: dict[str, str], ls: tuple[float, ...], seeds: list, t: float) -> Any:
    """check_zero_set of the state in force from t [s], its error saying which."""
    from ..sync.zero_set import check_zero_set

    try:
        return check_zero_set(team.law(presets, ls), seeds, ls)
    except ConfigError as err:
        raise ConfigError(err.field, f"{err.message} (the constraints in force from t = {t:g} s)") from None


def team_of_pair(sc: Scenario) -> TeamScenario:
    """The paper's pair as a team: members `unicycle` and `manipulator` (the pair's namespaces), one edge
    `sync` carrying the scenario's constraints, its schedule, the identity metric and the paper's rotation
    (docs/team-law.md): the law of the team is then the pair's (19)/(26) and (27)."""
    uni = UnicycleMember("unicycle", sc.curve_a, sc.unicycle_initial, sc.unicycle_gains, sc.sync_gains.kvel[0])
    arm = ArmMember(
        "manipulator", sc.urdf, BasePose(), sc.curve_b, sc.arm_wrist_initial, sc.arm_q_guess, sc.arm_qdot_initial,
        sc.arm_gains, sc.uncertainty, sc.sync_gains.kvel[1],
    )  # fmt: skip
    edge = EdgeSpec("sync", "unicycle", "manipulator", dict(sc.constraints))
    return TeamScenario(
        sc.duration, sc.control_rate, sc.plant_substeps, sc.record_rate, sc.discretization, sc.settling_time,
        sc.profile, sc.sync_gains, (uni, arm), (edge,), tuple((t, "sync", name) for t, name in sc.schedule), None,
        "rotation", sc.source,
    )  # fmt: skip


def with_seed(team: TeamScenario, seed: int) -> TeamScenario:
    """The team with each arm's plant errors drawn from `seed` plus the arm's ordinal (as a file's one seed
    is; a corner of the box is dropped); Uncertainty's ConfigError if `seed` is not an integer >= 0."""
    members: list[Member] = []
    arm = 0
    for m in team.members:
        if isinstance(m, ArmMember):
            u = m.uncertainty
            m = replace(m, uncertainty=Uncertainty(u.armature, u.damping, u.mass, seed + arm))
            arm += 1
        members.append(m)
    return replace(team, members=tuple(members))


def nominal_team(team: TeamScenario) -> TeamScenario:
    """The team with every arm's plant the controllers' model (no plant errors; the seeds kept)."""
    members = tuple(
        replace(m, uncertainty=Uncertainty(seed=m.uncertainty.seed)) if isinstance(m, ArmMember) else m
        for m in team.members
    )
    return replace(team, members=members)


def team_text(team: TeamScenario, raw: str) -> str:
    """The team file's text `raw` with the values a run overrides (rates, duration, discretization, the
    plant errors: the first arm's, the others drawing seed + their ordinal) put in: what a member's node
    publishes on /spfp/scenario, and what a bag of the run stores."""
    data = yaml.safe_load(raw)
    data["control_rate"] = team.control_rate
    data["record_rate"] = team.record_rate
    data["duration"] = team.duration
    data["discretization"] = team.discretization
    arms = [m for m in team.members if isinstance(m, ArmMember)]
    if arms:
        u = arms[0].uncertainty
        data["uncertainty"] = {"armature": u.armature, "damping": u.damping, "mass": u.mass, "seed": u.seed}
    return yaml.safe_dump(data, sort_keys=False)


def is_team_file(data: Any) -> bool:
    """A YAML mapping in the team format (members and edges) rather than the pair's."""
    return isinstance(data, dict) and "members" in data


def load_team(path: str | Path) -> TeamScenario:
    """Read and validate a scenario file of either format: a team, or the paper's pair (as a two-member
    team). Errors name the file, the line and the field."""
    path = Path(path)
    try:
        text = path.read_text()
        data = yaml.safe_load(text)
    except OSError as err:
        raise ConfigError("scenario", f"cannot read {path}: {err.strerror}") from None
    except yaml.YAMLError as err:
        raise ConfigError("scenario", f"{path} is not valid YAML: {err}") from None
    if not is_team_file(data):
        return team_of_pair(load_scenario(path))
    try:
        return parse_team(data, source=str(path))
    except ConfigError as err:
        line = _line_of(text, _yaml_path(data, err.field))
        where = f"{path}, line {line}" if line else str(path)
        raise ConfigError(f"{where}: {err.field}", err.message) from None


def _yaml_path(data: dict, field_name: str) -> str:
    """An error's field (members.<name>..., edges.<name>...) as its path in the YAML (members[i]...)."""
    for key in ("members", "edges"):
        items = data.get(key)
        if field_name.startswith(key + ".") and isinstance(items, list):
            name, _, rest = field_name[len(key) + 1 :].partition(".")
            for i, item in enumerate(items):
                if isinstance(item, dict) and item.get("name") == name:
                    return f"{key}[{i}]" + (f".{rest}" if rest else "")
    return field_name
