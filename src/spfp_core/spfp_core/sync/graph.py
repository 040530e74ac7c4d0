"""A team's constraint graph: its members and its edges, each edge one constraint G(eta_a, eta_b) of
Section VI between two members. The edges form a spanning tree of the members: N - 1 independent
constraints, so the team's zero set is one-dimensional (docs/team-law.md)."""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ConfigError
from .constraints import Constraint


@dataclass(frozen=True)
class Edge:
    """Constraint `constraint` between members `a` (its first argument) and `b` (its second), by name."""

    name: str
    a: str
    b: str
    constraint: Constraint


@dataclass(frozen=True)
class TeamGraph:
    """Members (names, in their order: member i is `members[i]`) and edges. Refused (ConfigError naming the
    member or the edge): two members with one name, an edge naming an unknown member or joining a member to
    itself, two edges with one name, edges of both domains, an edge that closes a cycle, members not
    connected."""

    members: tuple[str, ...]
    edges: tuple[Edge, ...]

    def __post_init__(self) -> None:
        if len(self.members) < 2:
            raise ConfigError("members", f"a team has at least 2 members, got {len(self.members)}")
        seen: set[str] = set()
        for m in self.members:
            if m in seen:
                raise ConfigError("members", f"two members are named {m!r}")
            seen.add(m)
        names: set[str] = set()
        for e in self.edges:
            if e.name in names:
                raise ConfigError(f"edges.{e.name}", "two edges have this name")
            names.add(e.name)
            for end in (e.a, e.b):
                if end not in seen:
                    raise ConfigError(f"edges.{e.name}", f"names member {end!r}, not one of {', '.join(self.members)}")
            if e.a == e.b:
                raise ConfigError(f"edges.{e.name}", f"joins member {e.a!r} to itself")
        domains = {e.constraint.domain for e in self.edges}
        if len(domains) > 1:
            first = next(e for e in self.edges if e.constraint.domain != self.edges[0].constraint.domain)
            raise ConfigError(
                f"edges.{first.name}",
                f"a {first.constraint.domain} constraint beside {self.edges[0].constraint.domain} ones: a team's "
                "edges are all position or all velocity constraints",
            )
        self._check_tree()

    def _check_tree(self) -> None:
        index = self.index
        root = list(range(len(self.members)))

        def find(i: int) -> int:
            while root[i] != i:
                root[i] = root[root[i]]
                i = root[i]
            return i

        for k, e in enumerate(self.edges):
            ra, rb = find(index[e.a]), find(index[e.b])
            if ra == rb:
                path = " - ".join(self.path(e.a, e.b, list(self.edges[:k])))
                raise ConfigError(
                    f"edges.{e.name}",
                    f"closes a cycle ({path} - {e.a}): the edges must form a tree (N - 1 constraints for N members)",
                )
            root[ra] = rb
        groups = self.components(range(len(self.members)))
        if len(groups) > 1:
            apart = ", ".join(self.members[i] for group in groups[1:] for i in group)
            raise ConfigError(
                "edges",
                f"member(s) {apart} not connected to {self.members[groups[0][0]]!r}: the edges must connect every "
                f"member (a spanning tree: {len(self.members) - 1} edges for {len(self.members)} members)",
            )

    @property
    def index(self) -> dict[str, int]:
        """Member name -> its index."""
        return {m: i for i, m in enumerate(self.members)}

    @property
    def domain(self) -> str:
        """ "position" or "velocity": the domain of every edge's constraint."""
        return self.edges[0].constraint.domain

    def ends(self) -> list[tuple[int, int]]:
        """(index of a, index of b) of each edge, in edge order."""
        index = self.index
        return [(index[e.a], index[e.b]) for e in self.edges]

    def components(self, alive: range | list[int] | set[int]) -> list[tuple[int, ...]]:
        """The members of `alive` (indices) grouped by the edges among them, each group sorted, the groups in
        the order of their smallest member: the sub-teams left when the others are gone."""
        alive_set = set(alive)
        adjacent: dict[int, list[int]] = {i: [] for i in alive_set}
        for a, b in self.ends():
            if a in alive_set and b in alive_set:
                adjacent[a].append(b)
                adjacent[b].append(a)
        groups: list[tuple[int, ...]] = []
        left = set(alive_set)
        for start in sorted(alive_set):
            if start not in left:
                continue
            group, todo = [], [start]
            left.discard(start)
            while todo:
                i = todo.pop()
                group.append(i)
                for j in adjacent[i]:
                    if j in left:
                        left.discard(j)
                        todo.append(j)
            groups.append(tuple(sorted(group)))
        return groups

    def path(self, a: str, b: str, edges: list[Edge]) -> list[str]:
        """The members on the path from a to b through `edges` (a tree), a first."""
        adjacent: dict[str, list[str]] = {m: [] for m in self.members}
        for e in edges:
            adjacent[e.a].append(e.b)
            adjacent[e.b].append(e.a)
        before: dict[str, str | None] = {a: None}
        todo = [a]
        while todo:
            m = todo.pop()
            for x in adjacent[m]:
                if x not in before:
                    before[x] = m
                    todo.append(x)
        out, at = [], b if b in before else a
        while at is not None:
            out.append(at)
            at = before[at]
        return out[::-1]
