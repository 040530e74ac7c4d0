"""team4 with a member killed at 30 s, in simulated time: the plant session of the four robots and the four
member sessions through TeamSimulator (runs.team_run.team_simulator), realtime at 200 Hz, nominal plants.
The others drop the lost member's edges and go on as the team that is left, synchronized among themselves,
at the share of v(t) they had; a member that comes back is taken back."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from spfp_core.runs.scenario import SCENARIOS
from spfp_core.runs.team_run import TeamRecorder, team_simulator
from spfp_core.runs.team_scenario import parse_team
from spfp_core.team.messages import TEAM_PEER_LOST, TEAM_SYNCHRONIZED
from spfp_core.team.simulator import Fault

TEAM4 = SCENARIOS / "team4.yaml"
KILL_AT = 30.0
RETURN_AT = 38.0


def _team(rate: float = 200.0, duration: float = 50.0):  # noqa: ANN202
    data = yaml.safe_load(TEAM4.read_text())
    data.update(control_rate=rate, record_rate=rate, duration=duration)
    return parse_team(data, str(TEAM4))


class _Statuses(TeamRecorder):
    """The log, and each member's status flags (stamp [s], team) as it sent them."""

    def __init__(self, team, steps: int) -> None:  # noqa: ANN001
        super().__init__(team, steps)
        self.flags: dict[int, list[tuple[float, int]]] = {}
        self.lines: list[tuple[float, object, str]] = []

    def on_output(self, now, member, out) -> None:  # noqa: ANN001
        super().on_output(now, member, out)
        if out.status is not None:
            self.flags.setdefault(member, []).append((out.status.stamp_ns * 1e-9, out.status.team))

    def on_log(self, now, who, level, text) -> None:  # noqa: ANN001
        self.lines.append((now, who, text))


def _run(killed: str, comes_back: bool):  # noqa: ANN202
    team = _team()
    i = team.names.index(killed)
    faults = [Fault(KILL_AT, "kill", i)] + ([Fault(RETURN_AT, "restart", i)] if comes_back else [])
    rec = _Statuses(team, int(round(team.duration * team.control_rate)))
    sim = team_simulator(team, "realtime", uncertain=False, faults=faults, listener=rec)
    sim.run()
    return team, rec.finish(team), rec, i


def _window(log, lo: float, hi: float) -> np.ndarray:  # noqa: ANN001
    return (log.t >= lo) & (log.t <= hi)


def _edges_among(team, alive: set[str]) -> list[int]:  # noqa: ANN001
    return [j for j, e in enumerate(team.edges) if e.a in alive and e.b in alive]


def _limits(team, t: float) -> np.ndarray:  # noqa: ANN001
    """The nominal limit of each edge's |G| at t: 1e-3, a circle's 5e-3 r^2."""
    out = []
    for e in team.edges:
        spec = e.constraints[team.presets_at(t)[e.name]]
        out.append(5e-3 * float(spec.params["radius"]) ** 2 if spec.kind == "circle" else 1e-3)
    return np.array(out)


@pytest.fixture(scope="module")
def leaf_lost():
    return _run("arm2", comes_back=False)


def test_a_leaf_killed_leaves_three_members_on_their_paths_synchronized_at_their_share_of_the_speed(leaf_lost):
    team, log, rec, lost = leaf_lost
    alive = [i for i in range(4) if i != lost]
    after = _window(log, KILL_AT, 50.0)
    assert np.all(np.isnan(log.distance[log.t > KILL_AT + 0.01, lost]))  # it sends nothing once killed
    assert np.nanmax(log.distance[after][:, alive]) < 1e-3
    kept = _edges_among(team, {team.names[i] for i in alive})
    assert len(kept) == 2
    late = _window(log, KILL_AT + 5.0, 50.0)
    g = np.abs(log.g[late][:, kept])
    assert np.all(np.isfinite(g)) and np.all(g.max(axis=0) < _limits(team, 45.0)[kept]), g.max(axis=0)
    for i in alive:
        assert np.nanmax(np.abs(log.member_e_v[late, i])) < 2e-3
        flags = [f for s, f in rec.flags[i] if s > KILL_AT + 0.2]
        assert flags and all(f == TEAM_PEER_LOST for f in flags)  # a member is missing: said on every status
    # the survivors keep the share of v(t) they had when the loss was found (their speed over v(t); it moves
    # along the circle while the team is whole), and hold it
    v = np.array([team.profile.value(t)[0] for t in log.t])
    share = np.sqrt(np.sum(log.eta2[:, alive] ** 2, axis=1)) / v
    at_loss = share[np.searchsorted(log.t, KILL_AT + 0.04)]  # (found after peer_timeout, 0.05 s)
    held = np.mean(share[_window(log, KILL_AT + 0.2, KILL_AT + 0.7)])
    assert 0.3 < at_loss < 0.99  # arm2's share is not nothing ...
    assert abs(held / at_loss - 1.0) < 0.01  # ... and the others do not take it up (1 / share: +15 %)
    assert np.ptp(share[late]) < 1e-3 * at_loss  # the sub-team's v(t) is the share of that moment, held
    assert any(who == "plant" and "no command for the arm2" in text for _, who, text in rec.lines)


def test_a_member_killed_in_the_middle_of_the_tree_splits_it_and_comes_back_to_a_whole_team():
    team, log, rec, lost = _run("base1", comes_back=True)
    others = [i for i in range(4) if i != lost]
    gone = _window(log, KILL_AT, RETURN_AT)
    assert np.nanmax(log.distance[gone][:, others]) < 1e-3  # nobody leaves its path, even alone
    pair = _edges_among(team, {"base2", "arm2"})
    g = np.abs(log.g[_window(log, KILL_AT + 3.0, RETURN_AT)][:, pair])
    assert np.all(g.max(axis=0) < _limits(team, 35.0)[pair])  # the sub-team of the other two stays in step
    whole = _window(log, RETURN_AT + 7.0, 50.0)
    assert np.nanmax(log.distance[whole]) < 1e-3 and np.all(np.isfinite(log.distance[whole]))
    g = np.abs(log.g[whole])
    assert np.all(g.max(axis=0) < _limits(team, 45.0)), g.max(axis=0)  # the whole team's nominal figures, back
    for i in range(4):
        flags = [f for s, f in rec.flags[i] if s > RETURN_AT + 7.0]
        assert flags and all(f == TEAM_SYNCHRONIZED for f in flags)
