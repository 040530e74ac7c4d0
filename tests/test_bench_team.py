"""The teams `./spfp bench --team` times (spfp_bringup.bench_team): N = 2, 4, 8, 16 members, half unicycles,
half arms, each a tree that loads and runs; N = 8 is team8.yaml's own members."""

from __future__ import annotations

import numpy as np
import pytest

from spfp_bringup.bench_team import SIZES, step_traffic, team_of_size
from spfp_core.runs.scenario import SCENARIOS
from spfp_core.runs.team_run import run_team
from spfp_core.runs.team_scenario import load_team


@pytest.mark.parametrize("n", SIZES)
def test_each_bench_team_is_half_unicycles_half_arms_on_a_tree_that_loads(n):
    team = team_of_size(n)
    kinds = [m.kind for m in team.members]
    assert kinds.count("unicycle") == kinds.count("manipulator") == n // 2
    assert len(team.edges) == n - 1  # (parse_team refuses a graph that is not a tree, or drops dG's rank)
    assert [name for t, presets in team.states() for name, c in presets.items() if c == "circle"] == ["base1_arm1"]


def test_the_bench_team_of_eight_is_team8s_members():
    team8, ours = load_team(SCENARIOS / "team8.yaml"), team_of_size(8)
    assert sorted(ours.names) == sorted(team8.names)
    lengths = dict(zip(team8.names, team8.lengths()))
    assert all(abs(lengths[n] - length) < 1e-12 for n, length in zip(ours.names, ours.lengths()))
    edges = {frozenset((e.a, e.b)): e for e in team8.edges}  # the same edges, with the same constraints
    assert sorted(edges) == sorted(frozenset((e.a, e.b)) for e in ours.edges)
    for e in ours.edges:
        assert e.constraints == edges[frozenset((e.a, e.b))].constraints


def test_the_team_of_sixteen_runs_on_its_paths():
    team = team_of_size(16)
    log = run_team(team, uncertain=False, duration=0.05)
    assert log.agree.all() and np.isfinite(log.eta2).all()
    start, end = abs(log.distance[0]), abs(log.distance[-1])  # [m]: the unicycles start 2 cm off, as team8's
    assert (end <= start + 1e-4).all() and start.max() > 0.01


def test_what_a_lockstep_step_of_a_team_sends_over_dds():
    """Each member's state, command and path state (an arm also its status), each edge's status and /clock
    every 10 steps; a path state reaches every teammate, /clock every controller."""
    two, eight = step_traffic(team_of_size(2)), step_traffic(team_of_size(8))
    assert two["messages_written"] == pytest.approx(2 * 3 + 1 + 1 + 0.1)
    assert two["deliveries"] == pytest.approx(2 * (2 + 1) + 0.2)
    assert eight["messages_written"] == pytest.approx(8 * 3 + 4 + 7 + 0.1)
    assert eight["deliveries"] == pytest.approx(8 * (2 + 7) + 0.8)
    assert 4 * two["bytes_written"] < eight["bytes_written"]  # 4x the members, each path state longer
