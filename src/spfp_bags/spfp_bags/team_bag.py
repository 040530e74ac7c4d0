"""A team's bag (`./spfp launch --record` of a team scenario) read into the team's log
(spfp_core.runs.team_run.TeamLog), as its embedded run fills it: each member's path states (/<member>/
path_state), the members' statuses (/<member>/sync_status: the arms publish theirs), every edge's G from
the members' eta1 on the stored scenario's constraints."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml
from rosbags.highlevel import AnyReader

from spfp_core.runs.team_run import TeamLog, TeamRecorder
from spfp_core.runs.team_scenario import TeamScenario, is_team_file, parse_team
from spfp_core.team.messages import PeerState, StatusOut
from spfp_ros import cdr

from .bag_read import BagError, bag_folder, bag_scenario_text
from .msgdefs import typestore


def is_team_bag(bag: Path) -> bool:
    """The bag stores a team scenario (a file with `members:`)."""
    text = bag_scenario_text(bag_folder(bag))
    return text is not None and is_team_file(yaml.safe_load(text))


def bag_team(bag: Path) -> TeamScenario:
    """The team scenario the bag's run ran (stored by its recorder); BagError if it stores none."""
    folder = bag_folder(bag)
    text = bag_scenario_text(folder)
    if text is None or not is_team_file(yaml.safe_load(text)):
        raise BagError(f"{folder} stores no team scenario")
    return parse_team(yaml.safe_load(text), source=f"{folder} (its stored scenario)")


def read_team_log(bag: Path, team: TeamScenario | None = None) -> TeamLog:
    """The log of the team's run in `bag` (`team`: its scenario; None: the one the bag stores). Steps a
    member's path state is missing from are NaN in its columns, as in the embedded run of a lost member."""
    folder = bag_folder(bag)
    team = team or bag_team(folder)
    index = {name: i for i, name in enumerate(team.names)}
    paths: list[tuple[int, PeerState]] = []
    statuses: list[tuple[int, StatusOut]] = []
    joints: list[tuple[int, int, np.ndarray, np.ndarray | None]] = []
    names = {i: m.model().joint_names for i, m in enumerate(team.members) if m.kind == "manipulator"}
    with AnyReader([folder], default_typestore=typestore()) as reader:
        conns = [c for c in reader.connections if _member_topic(c.topic, index) is not None]
        for c, _, raw in reader.messages(connections=conns):
            member, leaf = _member_topic(c.topic, index)  # type: ignore[misc]
            if leaf == "path_state":
                paths.append((member, cdr.path_state(bytes(raw))[0]))
            elif leaf == "joint_states":
                if member in names:
                    try:
                        ns, q, _, applied = cdr.joint_feedback(bytes(raw), names[member])
                    except cdr.MalformedMessageError:
                        continue  # (a state the plant could not have sent: not part of the run's trace)
                    joints.append((member, ns, q, applied))
            else:
                m = reader.deserialize(raw, c.msgtype)
                ns = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
                values = (m.g, m.e1, m.e2, m.e_v, m.v_ref, m.grad_norm)
                statuses.append((member, StatusOut(ns, m.constraint, m.kind, values, m.team, m.peer_age)))
    if not paths:
        raise BagError(f"{folder} holds no path state of the team's members ({', '.join(team.names)})")
    dt_ns = int(round(1e9 / team.control_rate))
    rec = TeamRecorder(team, max(p.stamp_ns for _, p in paths) // dt_ns)  # the bag's steps, whatever the file says
    for member, p in paths:
        rec.path_state(member, p)
    for member, so in statuses:
        rec.status(member, so.stamp_ns, so)
    for member, ns, q, applied in joints:
        rec.arm_state(member, ns, q, applied)
    return rec.finish(team)


def _member_topic(topic: str, index: dict[str, int]) -> tuple[int, str] | None:
    """(member, "path_state", "sync_status" or "joint_states") of a member's topic, else None."""
    parts = topic.strip("/").split("/")
    if len(parts) == 2 and parts[0] in index and parts[1] in ("path_state", "sync_status", "joint_states"):
        return index[parts[0]], parts[1]
    return None
