"""Member sessions of a team of four on the team law (team.team_law): each its own session, exchanging path
states as the nodes do (lockstep), every member evaluating the same law on the same etas; a switch of one
edge asked of one member takes effect on all at the same step; a member in its start-up law is followed."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from spfp_core.errors import ConfigError
from spfp_core.robots.unicycle.control import MODE_NORMAL_FORM, MODE_STARTUP
from spfp_core.runs.scenario import SCENARIOS
from spfp_core.runs.team_scenario import load_team
from spfp_core.sync.constraints import Line
from spfp_core.sync.graph_law import TeamGains
from spfp_core.team.robots import PathValues, Robot
from spfp_core.team.session import MemberSession, session_settings
from spfp_core.team.team_law import EdgeKinds, TeamLaw, team_config

DT_NS = 1_000_000
DT = 1e-3


class DoubleIntegrator(Robot):
    """A member that is its tangential dynamics (15): state (eta1, eta2), command the acceleration; in its
    start-up law (MODE_STARTUP) until `startup_until` [s], moving at its own pace meanwhile."""

    def __init__(self, index: int, length: float, startup_until: float = 0.0) -> None:
        self.index, self.length, self.startup_until = index, length, startup_until
        self.t = 0.0

    def observe(self, x: tuple[float, float, float]) -> tuple[float, float, float]:
        return x

    def path_values(self, x: tuple[float, float, float]) -> PathValues:
        mode = MODE_STARTUP if x[2] < self.startup_until else MODE_NORMAL_FORM
        return PathValues(x[0], x[1], (), 0.0, mode)

    def own_eta(self, x: tuple[float, float, float]) -> tuple[float, float]:
        return x[0], x[1]

    def command(self, x: Any, v_par: float, stamp_ns: int) -> float:
        return 0.02 * (0.02 - x[1]) if x[2] < self.startup_until else v_par  # its own start-up: to 2 cm/s

    def reset(self) -> None:
        pass


def _team():  # noqa: ANN202
    team = load_team(SCENARIOS / "team4.yaml")
    lengths = team.lengths()
    index = {n: i for i, n in enumerate(team.names)}
    edges = tuple(
        EdgeKinds(e.name, index[e.a], index[e.b], {n: s.kind for n, s in e.constraints.items()}) for e in team.edges
    )
    gains = TeamGains(team.sync_gains.ke, team.sync_gains.kv, tuple(m.kvel for m in team.members), 1.0)
    return team, lengths, edges, gains


def _config(team, edges, at: float):  # noqa: ANN001, ANN202
    chosen = {}
    for e in team.edges:
        name = team.presets_at(at)[e.name]
        chosen[e.name] = (name, e.constraints[name].flat_params())
    p = team.profile
    return team_config(edges, chosen, (p.mean, p.amplitude, p.period))


def _run(steps: int, startup_until: float = 0.0, switch_at: float | None = None, lost=None):  # noqa: ANN001, ANN202
    """`lost`: (member, from [s], to [s]): its session and plant stop meanwhile (a killed node and robot)."""
    team, lengths, edges, gains = _team()
    initial = _config(team, edges, 0.0)
    settings = session_settings(1000.0, "lockstep", 0.0, plant_timeout=100.0, peer_wait=0.01, discretization="hold")
    n = len(lengths)
    laws = [TeamLaw(team.names, lengths, edges, gains, team.weights, team.orientation) for _ in range(n)]
    robots = [DoubleIntegrator(i, lengths[i], startup_until if i == 0 else 0.0) for i in range(n)]
    sessions = [
        MemberSession(robots[i], laws[i], settings, initial, {j: lengths[j] for j in range(n) if j != i})
        for i in range(n)
    ]
    x1 = np.array([0.0, 0.05, 0.1, 0.2])
    x2 = np.zeros(n)
    active: list[list[str]] = []
    clock = 0.0  # the sessions' `now` [s]: the step's time, and more while a step waits for a lost member
    trace = []
    for k in range(steps):
        t = k * DT
        before = (x1.copy(), x2.copy())
        clock = max(clock, t)
        if switch_at is not None and abs(t - switch_at + 0.5) < 1e-9:  # asked of member 2, 0.5 s ahead
            sessions[2].request(_config(team, edges, 25.0), switch_time=switch_at)
        here = [i for i in range(n) if lost is None or i != lost[0] or not lost[1] <= t < lost[2]]
        commands: dict[int, float] = {}
        outs = [(i, sessions[i].on_plant_state(k * DT_NS, (x1[i], x2[i], t), clock)) for i in here]
        for i, out in outs:
            if out.command is not None:
                commands[i] = out.command
            for j in here:
                if j != i:
                    res = sessions[j].on_teammate(i, out.path.state, out.path.config, clock)
                    if res.command is not None:
                        commands[j] = res.command
        if sorted(commands) != here:  # a member waits for one that is gone: forced after peer_wait
            clock += 0.02
            for j in here:
                if j not in commands:
                    res = sessions[j].poll(clock)
                    if res.command is not None:
                        commands[j] = res.command
        assert sorted(commands) == here, f"step {k}: commands of {sorted(commands)}"
        if lost is None:  # (a member back is taken in at its second step: the first is its teammates' last alone)
            assert len({law._n for law in laws}) == 1  # the same law on the same etas: one n for all
        active.append([s.active.name for s in sessions])
        u = np.array([commands.get(i, 0.0) for i in range(n)])  # (recorded before the step below)
        moving = np.array([i in here for i in range(n)])
        x1 = np.where(moving, np.mod(x1 + x2 * DT + 0.5 * u * DT * DT, lengths), x1)
        x2 = np.where(moving, x2 + u * DT, x2)
        report = sessions[0].report()[1] if lost is not None else ""
        trace.append((t, *before, [s.peer_lost for s in sessions], laws[0]._full_n, report, u))
    return team, laws, sessions, x1, x2, active, trace


def test_a_team_of_four_sessions_synchronizes_on_the_graph_and_switches_an_edge_at_one_step():
    team, laws, sessions, x1, x2, active, _ = _run(12_000, switch_at=6.0)
    law = sessions[0].built.law
    out = law.evaluate(x1, x2, 12.0, sessions[0].built.profile, laws[0]._n)
    assert max(abs(g) for g in out.g) < 1e-4 and abs(out.e_v) < 1e-4  # the held law at 1 kHz: residuals O(h)
    switched = [k for k, names in enumerate(active) if names[0] != active[0][0]]
    assert switched[0] == 6000 and all(len(set(names)) == 1 for names in active)  # every member at step 6000
    assert "base1_arm1:circle" in sessions[3].active.name
    assert sessions[0].forced_steps == 0 and not any(s.peer_lost for s in sessions)


def test_the_team_follows_a_member_in_its_start_up_law():
    """Member 0 (base1) runs its own start-up law for 2 s: the others follow it on (20) alone; then the team
    law takes over."""
    team, laws, sessions, x1, x2, _, trace = _run(6000, startup_until=2.0)
    law, profile = sessions[0].built.law, sessions[0].built.profile
    t, a1, a2, _, _, _, u = trace[1500]  # 1.5 s: base1 still in its start-up law
    follow = law.evaluate(a1, a2, t, profile, None, {0: 0.0}).commands
    whole = law.evaluate(a1, a2, t, profile, laws[0]._n).commands
    assert u[1:] == pytest.approx(follow[1:], abs=1e-12) and u[1:] != pytest.approx(whole[1:], abs=1e-6)
    out = law.evaluate(x1, x2, 6.0, profile, laws[0]._n)
    assert max(abs(g) for g in out.g) < 1e-3 and abs(out.e_v) < 1e-3


def test_a_lost_member_leaves_a_sub_team_that_goes_on_at_its_share_of_the_speed_and_takes_it_back():
    """arm2 (member 3) is gone from 6 s to 10 s: base1, base2 and arm1, still joined by two edges, go on
    synchronized among themselves at the speed their part of the team had (not faster); arm2 back, the
    whole team synchronizes again."""
    team, laws, sessions, x1, x2, _, trace = _run(16_000, lost=(3, 6.0, 10.0))
    t_of = {round(t, 3): rest for t, *rest in trace}
    a1, a2, lost_flags, full_n, report, _ = t_of[9.5]
    assert lost_flags[:3] == [True, True, True]  # arm2 is lost to the others
    assert report == "teammate lost: synchronized with members 0, 1, 2"  # (/diagnostics)
    law = sessions[0].built.law
    g = [j.g for j in law.jets(a1)]
    names = [e.name for e in law.graph.edges]
    assert abs(g[names.index("base1_arm1")]) < 1e-4 and abs(g[names.index("bases")]) < 1e-4
    share = float(np.linalg.norm(np.array(full_n)[:3]))  # of the whole team's unit n before the loss
    v, _ = sessions[0].built.profile.value(9.5)
    assert 0.3 < share < 1.0 and float(np.linalg.norm(a2[:3])) == pytest.approx(share * v, rel=1e-3)
    assert x1[3] != pytest.approx(t_of[6.0][0][3], abs=1e-6)  # arm2 moves again
    out = law.evaluate(x1, x2, 16.0, sessions[0].built.profile, laws[0]._n)
    assert max(abs(x) for x in out.g) < 1e-4 and abs(out.e_v) < 1e-4  # the whole team again
    assert not any(s.peer_lost for s in sessions) and len({law._n for law in laws}) == 1


def test_a_config_that_names_no_constraint_of_an_edge_is_refused_and_changes_nothing():
    team, lengths, edges, gains = _team()
    law = TeamLaw(team.names, lengths, edges, gains)
    good = _config(team, edges, 0.0)
    law.check(good)
    settings = session_settings(1000.0, "lockstep", 0.0)
    session = MemberSession(DoubleIntegrator(0, lengths[0]), law, settings, good, {j: lengths[j] for j in (1, 2, 3)})
    before = (session.active, session.latest, session.built)
    with pytest.raises(ConfigError, match="edges.bases"):
        session.request(good._replace(name=good.name.replace("bases:periodic", "bases:circle")), switch_time=1.0)
    assert (session.active, session.latest, session.built) == before
    with pytest.raises(ConfigError, match="edges.bases: no constraint 'bases:circle'"):
        law.check(good._replace(name=good.name.replace("bases:periodic", "bases:circle")))
    with pytest.raises(ConfigError, match="coefficients"):
        law.check(good._replace(params=(*good.params, 1.0)))
    with pytest.raises(ConfigError, match="the team has 3"):
        law.check(good._replace(name="base1_arm1:line"))
    with pytest.raises(ConfigError, match="radius"):
        law.check(_config(team, edges, 25.0)._replace(params=(0.2, 0.4, 0.5, 0.05, 0.0, 1.0, 1.0)))


def test_for_a_pair_the_follower_is_the_papers_where_the_arm_can_correct_alone():
    """follower_sync of the pair: v_b from (20) alone, the unicycle's acceleration given; the team law's
    follow gives the same wherever |G_b| >= |dG| / 10 (below, both fall back to their full laws)."""
    import random

    from spfp_core.sync.graph import Edge, TeamGraph
    from spfp_core.sync.graph_law import GraphLaw
    from spfp_core.sync.tangential import SyncGains, VelocityProfile, tangential_commands

    c, g, prof, rng = Line(0.4, 0.6, 1.0, 1.0), SyncGains(), VelocityProfile(), random.Random(5)
    law = GraphLaw(TeamGraph(("a", "b"), (Edge("e", "a", "b", c),)), TeamGains.of_pair(g), None, "rotation")
    for _ in range(300):
        a, b = (rng.uniform(0, 0.4), rng.uniform(-0.1, 0.1)), (rng.uniform(0, 0.6), rng.uniform(-0.1, 0.1))
        acc, t = rng.uniform(-0.05, 0.05), rng.uniform(0.0, 50.0)
        so = tangential_commands(c, a, b, t, prof, g, True, acc)
        out = law.evaluate((a[0], b[0]), (a[1], b[1]), t, prof, None, {0: acc})
        assert out.commands == pytest.approx((so.va, so.vb), abs=1e-12 * max(1.0, abs(so.vb)))
