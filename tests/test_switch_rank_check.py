"""A switch asked at run time (a parameter) to constraints the load did not check: the member's session
checks the zero set the team would find from where it is now, and refuses one on which dG loses its rank,
naming the edges; the schedule's configs, checked at load, are not traced again."""

from __future__ import annotations

import copy

import pytest
import yaml

from spfp_core.errors import ConfigError
from spfp_core.runs.scenario import SCENARIOS
from spfp_core.runs.team_run import TeamRecorder, schedule_configs, team_edges, team_simulator
from spfp_core.runs.team_scenario import parse_team
from spfp_core.team.team_law import team_config

PERIODIC = {"type": "periodic", "c1": 0.05, "c2": 0.0}


@pytest.fixture(scope="module")
def team():
    """team4's members with both arms tied to base1, a2 by a line, and a periodic (16) preset on a2 that the
    schedule never takes: with a1's periodic it makes the arms move alike, and where both turn dG has rank 2
    of 3 (test_team_scenario refuses that layout at load)."""
    data = copy.deepcopy(yaml.safe_load((SCENARIOS / "team4.yaml").read_text()))
    data.update(duration=0.2)
    data["edges"] = [
        {"name": "a1", "between": ["arm1", "base1"], "constraints": {"p": dict(PERIODIC)}},
        {"name": "a2", "between": ["arm2", "base1"],
         "constraints": {"l": {"type": "line", "c1": 1.0, "c2": 1.0}, "p": dict(PERIODIC)}},
        {"name": "b", "between": ["base1", "base2"], "constraints": {"l": {"type": "line", "c1": 1.0, "c2": 1.0}}},
    ]  # fmt: skip
    data["schedule"] = [{"time": 0.0, "edge": e, "constraint": c} for e, c in (("a1", "p"), ("a2", "l"), ("b", "l"))]
    return parse_team(data)


def _config(team, a2: str):  # noqa: ANN001, ANN202
    chosen = {e.name: (name, e.constraints[name].flat_params()) for e, name in
              ((e, {"a1": "p", "a2": a2, "b": "l"}[e.name]) for e in team.edges)}  # fmt: skip
    p = team.profile
    return team_config(team_edges(team), chosen, (p.mean, p.amplitude, p.period))


def test_a_switch_onto_a_zero_set_that_loses_its_rank_is_refused_from_where_the_team_is(team):
    rec = TeamRecorder(team, int(round(team.duration * team.control_rate)))
    sim = team_simulator(team, "lockstep", uncertain=False, listener=rec)
    sim.run()
    log = rec.finish(team)
    session = sim.members[0]
    point = session.team_point()
    assert point is not None and len(point) == 4
    assert point == pytest.approx(tuple(log.eta1[-1]), abs=1e-12)  # every member's newest eta1
    with pytest.raises(ConfigError) as err:
        session.check(_config(team, "p"))
    assert err.value.field == "edges.a1" and "with a1 and a2, dG loses its rank" in err.value.message
    session.check(_config(team, "l"))  # the schedule's own config: accepted
    assert (_config(team, "l").name, _config(team, "l").params) in session.law.checked
    assert {c.name for c in schedule_configs(team)} == {_config(team, "l").name}


def test_before_the_team_is_known_only_what_every_member_can_build_is_checked(team):
    sim = team_simulator(team, "lockstep", uncertain=False)
    session = sim.member_factories[0]()
    assert session.team_point() is None
    session.check(_config(team, "p"))  # (nothing known to trace from: the load's checks are all there is)
