"""The law of a team of N members on a constraint graph (sync.graph_law) as the sessions' `Law`, and the
shared config that names each edge's constraint.

A team's config is a SyncConfig of kind "team": its name lists every edge's constraint in edge order
("base1_arm1:line,bases:periodic,base2_arm2:line") and its params are their coefficients, one after the
other (each kind's count, constraint_kinds). The agreement of the members on the active config (versions,
the same-step switch: sync_config) is the pair's, unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..sync.config import SyncConfig, build_profile
from ..sync.constraint_kinds import kind
from ..sync.constraints import Line
from ..sync.graph import Edge, TeamGraph
from ..sync.graph_law import GraphLaw, TeamGains, TeamOutput
from ..sync.tangential import VelocityProfile
from .law import Law

TEAM_KIND = "team"


@dataclass(frozen=True)
class EdgeKinds:
    """An edge of the team: its two members (indices: a the first argument of its constraints) and the
    constraints it may carry, name -> kind."""

    name: str
    a: int
    b: int
    kinds: dict[str, str]


def team_config(edges: tuple[EdgeKinds, ...], chosen: dict[str, tuple[str, tuple[float, ...]]],
                profile: tuple[float, float, float]) -> SyncConfig:  # fmt: skip
    """The version-less config with each edge's constraint: chosen[edge] = (constraint name, coefficients)."""
    names, params = [], []
    for e in edges:
        name, coefficients = chosen[e.name]
        names.append(f"{e.name}:{name}")
        params += [float(x) for x in coefficients]
    return SyncConfig(",".join(names), TEAM_KIND, tuple(params), profile)


class TeamBuilt:
    """A config made ready to evaluate: its law, its velocity profile, and what names it among the configs
    (`key`: its constraints, coefficients and profile)."""

    __slots__ = ("law", "profile", "key")

    def __init__(self, law: GraphLaw, profile: VelocityProfile, key: tuple[Any, ...] = ()) -> None:
        self.law, self.profile, self.key = law, profile, key


SHARED_LIMIT = 64  # evaluations kept for one time t at most


class SharedEvaluations:
    """The law's outputs of one time t, shared by the TeamLaws of the members of one process (the embedded
    run): the law is a function of its inputs (the config, every member's (eta1, eta2), t, the previous n,
    the members followed), so a member whose inputs equal, bit for bit, those of a teammate's evaluation
    takes that output instead of evaluating the law again. Members whose inputs differ (a delay, a loss)
    evaluate their own. `evaluations` and `shared` count the two."""

    def __init__(self) -> None:
        self.t = math.nan
        self.outputs: dict[tuple[Any, ...], TeamOutput] = {}
        self.evaluations = 0
        self.shared = 0

    def get(self, t: float, key: tuple[Any, ...]) -> TeamOutput | None:
        if t != self.t:
            return None
        out = self.outputs.get(key)
        if out is not None:
            self.shared += 1
        return out

    def put(self, t: float, key: tuple[Any, ...], out: TeamOutput) -> None:
        if t != self.t or len(self.outputs) >= SHARED_LIMIT:
            self.t, self.outputs = t, {}
        self.outputs[key] = out
        self.evaluations += 1


class TeamLaw(Law):
    """GraphLaw for the member sessions of a team of `members` (names, member i the i-th) with paths of
    `lengths` [m]: every member evaluates it on every member's (eta1, eta2) and applies its own component.
    It keeps n from step to step (the continuous orientation), across switches, until `reset`."""

    def __init__(
        self,
        members: tuple[str, ...],
        lengths: tuple[float, ...],
        edges: tuple[EdgeKinds, ...],
        gains: TeamGains,
        weights: tuple[float, ...] | None = None,
        orientation: str = "continuous",
        shared: SharedEvaluations | None = None,
    ) -> None:
        self.members, self.lengths, self.edges, self.gains = members, lengths, edges, gains
        self.weights, self.orientation = weights, orientation
        self.shared = shared  # the outputs this member's teammates in the same process computed (None: none)
        self._identity = (members, lengths, gains, weights, orientation)  # (what the shared outputs depend on too)
        # (name, params) of the configs whose zero sets were checked at load: check_at does not trace them again
        self.checked: set[tuple[str, tuple[float, ...]]] = set()
        self._last_traced: tuple[Any, ...] = ()  # check_at's last config traced, and from where
        self.max_accel = gains.max_accel
        self.partial = True
        self._n: tuple[float, ...] | None = None  # n of the last evaluation: the next one is oriented along it
        self._full_n: tuple[float, ...] | None = None  # the whole team's last n (its share sets a sub-team's speed)
        self._subs: dict[tuple[TeamBuilt, tuple[int, ...]], tuple[GraphLaw, float]] = {}  # (config, members) -> ...
        # each edge the last evaluation ran on (the whole team's, or a sub-team's): name -> (G, dG/dt)
        self.edge_values: dict[str, tuple[float, float]] = {}
        line = Line(1.0, 1.0, 1.0, 1.0)  # the graph's shape: its edges' ends, whatever their constraints
        self._shape = TeamGraph(members, tuple(Edge(e.name, members[e.a], members[e.b], line) for e in edges))

    def check_team(self, index: int, teammates: dict[int, float]) -> None:
        if sorted([index, *teammates]) != list(range(len(self.members))):
            raise ConfigError(
                "team", f"the team law has members 0..{len(self.members) - 1}, got {index} with {sorted(teammates)}"
            )

    def check(self, cfg: SyncConfig) -> None:
        """ConfigError naming the field unless `cfg` gives every edge one of its constraints, with
        coefficients every member can build, on a graph of one domain."""
        self.build(cfg)

    def build(self, cfg: SyncConfig) -> TeamBuilt:
        if cfg.kind != TEAM_KIND:
            raise ConfigError("constraint", f"a team's config is of kind {TEAM_KIND!r}, got {cfg.kind!r}")
        parts = cfg.name.split(",")
        if len(parts) != len(self.edges):
            raise ConfigError("constraint", f"names {len(parts)} edges' constraints, the team has {len(self.edges)}")
        built, at = [], 0
        for e, part in zip(self.edges, parts):
            edge, _, name = part.partition(":")
            if edge != e.name or name not in e.kinds:
                raise ConfigError(f"edges.{e.name}", f"no constraint {part!r} (it has {sorted(e.kinds)})")
            k = kind(e.kinds[name])
            flat = cfg.params[at : at + k.count]
            at += k.count
            try:
                c = k.build(name, self.lengths[e.a], self.lengths[e.b], flat)
            except ConfigError as err:
                raise ConfigError(f"edges.{e.name}.{err.field}", err.message) from None
            built.append(Edge(e.name, self.members[e.a], self.members[e.b], c))
        if at != len(cfg.params):
            raise ConfigError("constraint", f"{len(cfg.params)} coefficients for constraints that take {at}")
        graph = TeamGraph(self.members, tuple(built))
        law = GraphLaw(graph, self.gains, self.weights, self.orientation)
        return TeamBuilt(law, build_profile(cfg), (cfg.name, cfg.params, cfg.profile))

    def check_at(self, cfg: SyncConfig, eta1: tuple[float, ...] | None) -> None:
        """`check`, and where the team is known (`eta1`) and `cfg` is not one of the configs checked at load
        (`checked`: the schedule's, traced from points of every state's zero set), the zero set's rank along
        the curve the team would find from there (sync.zero_set.check_zero_set: ConfigError naming the edges
        where dG comes close to losing it). Before every member has been seen, the build alone."""
        built = self.build(cfg)
        if eta1 is None or len(self.edges) < 2 or (cfg.name, cfg.params) in self.checked:
            return
        if built.law.graph.domain != "position" or (cfg.name, cfg.params, eta1) == self._last_traced:
            return  # (a config asked twice from one point: traced once)
        from ..sync.zero_set import check_zero_set

        check_zero_set(built.law, [eta1], self.lengths, near="the team's point")
        self._last_traced = (cfg.name, cfg.params, eta1)

    def team_of(self, index: int, alive: list[int]) -> tuple[int, ...]:
        """The sub-team of member `index` when only `alive` are there: the members the edges among them
        connect it to (the tree without the lost members is a forest)."""
        for group in self._shape.components(alive):
            if index in group:
                return group
        return (index,)

    def evaluate(
        self,
        built: Any,
        index: int,
        own: tuple[float, float],
        teammates: dict[int, tuple[float, float]],
        t: float,
        given: tuple[int, ...],
        accel: float,
    ) -> TeamOutput:
        """The law at time t [s] on every member's (eta1, eta2), or, with members lost (not among
        `teammates`), on the sub-team of `index`; the members of `given` followed (their acceleration
        `accel` [m/s^2] if played, else 0)."""
        n = len(self.members)
        eta1, eta2 = np.zeros(n), np.zeros(n)
        eta1[index], eta2[index] = own
        for i, (e1, e2) in teammates.items():
            eta1[i], eta2[i] = e1, e2
        follow = {i: (accel if i != index else 0.0) for i in given} if given else None
        if len(teammates) == n - 1:
            out = self._shared_or(
                built, ("team", tuple(eta1.tolist()), tuple(eta2.tolist()), self._n, _items(follow)), t,
                lambda: built.law.evaluate(eta1, eta2, t, built.profile, self._n, follow),
            )  # fmt: skip
            self._n = self._full_n = out.n
            if self._subs:  # the team is whole again: a next loss keeps the shares of that moment
                self._subs = {}
            self.edge_values = {e.name: (g, e2) for e, g, e2 in zip(self.edges, out.g, out.e2)}
            return out
        team = tuple(sorted([index, *teammates]))
        law, speed = self._sub(built, team)
        p = built.profile
        profile = VelocityProfile(p.mean * speed, p.amplitude * speed, p.period)
        ref = None if self._n is None else tuple(self._n[i] for i in team)
        local = {team.index(i): a for i, a in follow.items()} if follow else None
        x1, x2 = eta1[list(team)], eta2[list(team)]
        sub = self._shared_or(
            built, (team, speed, tuple(x1.tolist()), tuple(x2.tolist()), ref, _items(local)), t,
            lambda: law.evaluate(x1, x2, t, profile, ref, local),
        )  # fmt: skip
        commands, nfull = [0.0] * n, [0.0] * n
        for k, i in enumerate(team):
            commands[i], nfull[i] = sub.commands[k], sub.n[k]
        self._n = tuple(nfull)
        self.edge_values = {e.name: (g, e2) for e, g, e2 in zip(law.graph.edges, sub.g, sub.e2)}
        return TeamOutput(tuple(commands), sub.g, sub.e2, sub.e_v, sub.v_ref, sub.sigma_min, sub.scale, self._n)

    def _shared_or(self, built: TeamBuilt, inputs: tuple[Any, ...], t: float, evaluate: Any) -> TeamOutput:
        """The output of `evaluate()`, or, where a teammate of this process evaluated the law of the same
        config on the same `inputs` at t, its output."""
        if self.shared is None:
            return evaluate()
        key = (self._identity, built.key, inputs)
        out = self.shared.get(t, key)
        if out is None:
            out = evaluate()
            self.shared.put(t, key, out)
        return out

    def predict(self, *args: Any) -> TeamOutput:  # (Law.predict's arguments)
        kept = self._n, self._full_n, self.edge_values
        try:
            return self.evaluate(*args)
        finally:
            self._n, self._full_n, self.edge_values = kept

    def _sub(self, built: TeamBuilt, team: tuple[int, ...]) -> tuple[GraphLaw, float]:
        """The law of the sub-team `team` (its members, the edges among them) and the share of v(t) it
        keeps: the metric length of its part of the whole team's last n, so that its members go on at the
        speeds they had (docs/team-law.md)."""
        key = (built, team)  # (the config's objects, kept alive by the key)
        if key not in self._subs:
            names = tuple(self.members[i] for i in team)
            edges = tuple(e for e in built.law.graph.edges if e.a in names and e.b in names)
            w = None if self.weights is None else tuple(self.weights[i] for i in team)
            g = self.gains
            gains = TeamGains(g.ke, g.kv, tuple(g.kvel[i] for i in team), g.max_accel)
            law = GraphLaw(TeamGraph(names, edges), gains, w, self.orientation)
            full = self._full_n
            if full is None:
                speed = 1.0
            else:
                weights = self.weights or (1.0,) * len(self.members)
                speed = float(np.sqrt(sum(weights[i] * full[i] ** 2 for i in team)))
            self._subs = {k: v for k, v in self._subs.items() if k[0] is built}
            self._subs[key] = (law, speed)
        return self._subs[key]

    def component(self, so: Any, index: int) -> float:
        return so.commands[index]

    def status(self, so: Any) -> tuple[float, ...]:
        """The team's summary in the six status values: the largest |G| of its edges (twice), the largest
        |dG/dt|, e_v, v(t), and dG's smallest singular value."""
        g = max(abs(x) for x in so.g)
        return g, g, max(abs(x) for x in so.e2), so.e_v, so.v_ref, so.sigma_min

    def reset(self) -> None:
        self._n = self._full_n = None
        self._subs = {}
        self.edge_values = {}


def _items(d: dict[int, float] | None) -> tuple[tuple[int, float], ...] | None:
    return None if d is None else tuple(sorted(d.items()))
