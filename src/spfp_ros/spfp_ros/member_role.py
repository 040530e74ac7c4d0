"""Which member a controller node is, and what it subscribes and publishes: the paper's pair (the unicycle
is member 0, the arm member 1; the scenario is the pair's) or a member of a team scenario, named by the
node's `member` parameter. Topics are relative to the node's namespace (topics.member_topics)."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import yaml

from spfp_core.errors import ConfigError
from spfp_core.geometry.curve import ClosedCurve
from spfp_core.runs.scenario import Scenario, load_scenario
from spfp_core.runs.team_scenario import ArmMember, BasePose, TeamScenario, is_team_file, load_team

from .topics import MemberTopics, member_topics

PAIR_MEMBERS = ("unicycle", "manipulator")  # the pair's members, by index: their names are their kinds


@dataclass(frozen=True)
class MemberRole:
    """index: the member's in its team; topics: its own; mates: each teammate's index -> its path-state topic;
    frame: the frame of its path states and markers (a unicycle's the world's "odom", an arm's its base);
    path: its closed path in that frame; team: the team scenario (None: the pair's, in `pair`)."""

    index: int
    name: str
    kind: str
    topics: MemberTopics
    mates: dict[int, str]
    frame: str
    path: ClosedCurve
    team: TeamScenario | None
    pair: Scenario | None
    marker_frame: str = ""  # RViz's frame of the path and markers (a team's arm: the world's, "odom")
    base: BasePose | None = None  # a team's arm: its base in the world, for the markers

    def marker_point(self, p: list[float]) -> list[float]:
        """A point of `frame` in `marker_frame`."""
        return p if self.base is None else self.base.to_world(p).tolist()

    @property
    def control_rate(self) -> float:
        sc = self.team if self.team is not None else self.pair
        assert sc is not None
        return sc.control_rate


def _frame(name: str, kind: str) -> str:
    return "odom" if kind == "unicycle" else f"{name}/base_link"


def team_file(path: Path) -> bool:
    try:
        return is_team_file(yaml.safe_load(path.read_text()))
    except (OSError, yaml.YAMLError):
        return False  # (load_scenario says why)


def member_role(path: Path, member: str, kind: str, control_rate: float = 0.0, discretization: str = "") -> MemberRole:
    """The role of a node of `kind` ("unicycle" or "manipulator") for the scenario file `path`: for the
    pair's file, its member of that kind (`member` empty or that kind's name); for a team's, the member
    named `member`, which must be of that kind. `control_rate` [Hz] and `discretization` override the
    file's where given (0, ""). ConfigError naming the parameter or field."""
    if not team_file(path):
        if member not in ("", PAIR_MEMBERS[PAIR_MEMBERS.index(kind)]):
            raise ConfigError("member", f"the pair's {kind} node is member {kind!r}, got {member!r}")
        sc = load_scenario(path)
        if control_rate > 0:
            sc = sc.with_options(control_rate=control_rate)
        if discretization:
            sc = sc.with_options(discretization=discretization)
        index = PAIR_MEMBERS.index(kind)
        other = PAIR_MEMBERS[1 - index]
        frame = _frame(kind, kind)
        return MemberRole(
            index, kind, kind, member_topics(kind, kind), {1 - index: member_topics(other, other).path}, frame,
            sc.curves()[index], None, sc, frame,
        )  # fmt: skip
    team = load_team(path)
    if control_rate > 0:
        team = replace(team, control_rate=control_rate, record_rate=min(team.record_rate, control_rate))
    if discretization:
        team = replace(team, discretization=discretization)
    if member not in team.names:
        raise ConfigError("member", f"must name a member of the team ({', '.join(team.names)}), got {member!r}")
    index = team.names.index(member)
    m = team.members[index]
    if m.kind != kind:
        raise ConfigError("member", f"{member} is a {m.kind}, not a {kind}: run it with the {m.kind}'s controller")
    mates = {j: member_topics(o.name, o.kind).path for j, o in enumerate(team.members) if j != index}
    frame, path = _frame(member, kind), m.path()
    if isinstance(m, ArmMember):  # RViz shows every member in the world: an arm's path and wrist moved there
        return MemberRole(index, member, kind, member_topics(member, kind), mates, frame, path, team, None, "odom",
                          m.base)  # fmt: skip
    return MemberRole(index, member, kind, member_topics(member, kind), mates, frame, path, team, None, frame)
