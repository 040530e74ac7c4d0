"""A team member's shared parameters (spfp_ros.sync_params): `edges.<edge>.constraint` and each constraint's
coefficients, read into the team's config and written back from one; a bad value refused naming the
parameter. The pair's parameters are unchanged (`constraint`, `constraints.<name>.<field>`)."""

from __future__ import annotations

import pytest

from spfp_core.errors import ConfigError
from spfp_core.runs.scenario import SCENARIOS, load_scenario
from spfp_core.runs.team_run import initial_team_config, team_edges
from spfp_core.runs.team_scenario import load_team
from spfp_core.team.team_law import TEAM_KIND
from spfp_ros import sync_params

pytestmark = pytest.mark.ros


class _Declared:
    """What a node would hold after sync_params' declare_*: name -> value."""

    def __init__(self) -> None:
        self.values: dict[str, object] = {}

    def declare_parameter(self, name: str, value: object, descriptor: object = None) -> None:
        assert name not in self.values, name
        self.values[name] = value


@pytest.fixture(scope="module")
def team4():
    return load_team(SCENARIOS / "team4.yaml")


def test_a_team_declares_every_edges_constraint_and_reads_back_the_teams_first_config(team4):
    node = _Declared()
    sync_params.declare_team(node, team4)
    edges = team_edges(team4)
    names = sync_params.team_shared_names(edges)
    assert set(names) <= set(node.values) and "constraint" not in node.values
    assert node.values["edges.base1_arm1.constraint"] == "line"
    assert node.values["edges.base1_arm1.constraints.circle.center"] == [0.2, 0.4]
    cfg = sync_params.team_config_from({n: node.values[n] for n in names}, edges)
    assert cfg == initial_team_config(team4) and cfg.kind == TEAM_KIND


def test_a_config_written_back_as_parameters_reads_as_the_same_config(team4):
    node = _Declared()
    sync_params.declare_team(node, team4)
    edges = team_edges(team4)
    names = sync_params.team_shared_names(edges)
    values = {n: node.values[n] for n in names}
    values["edges.base1_arm1.constraint"] = "circle"
    values["edges.base1_arm1.constraints.circle.radius"] = 0.12
    cfg = sync_params.team_config_from(values, edges)
    assert cfg.name == "base1_arm1:circle,bases:periodic,base2_arm2:line"
    written = {p.name: p.value for p in sync_params.team_mirror_parameters(cfg, edges)}
    assert written["edges.base1_arm1.constraints.circle.radius"] == 0.12
    assert sync_params.team_config_from({**values, **written}, edges) == cfg


@pytest.mark.parametrize(
    "name, value, words",
    [
        ("edges.bases.constraint", "line", "edges.bases.constraint"),
        ("edges.base1_arm1.constraints.line.c1", float("nan"), "edges.base1_arm1.constraints.line.c1"),
        ("edges.base1_arm1.constraints.line.c2", "1", "edges.base1_arm1.constraints.line.c2"),
        ("velocity_profile.period", float("inf"), "velocity_profile.period"),
    ],
)
def test_a_bad_team_parameter_is_refused_naming_it(team4, name, value, words):
    node = _Declared()
    sync_params.declare_team(node, team4)
    edges = team_edges(team4)
    values = {n: node.values[n] for n in sync_params.team_shared_names(edges)}
    values[name] = value
    with pytest.raises(ConfigError) as err:
        sync_params.team_config_from(values, edges)
    assert err.value.field == words


def test_the_pairs_parameters_are_as_they_were(paper):
    node = _Declared()
    kinds = sync_params.declare(node, paper)
    names = sync_params.shared_names(kinds)
    assert names[0] == "constraint" and not any(n.startswith("edges.") for n in node.values)
    cfg = sync_params.config_from({n: node.values[n] for n in names}, kinds)
    back = {p.name: p.value for p in sync_params.mirror_parameters(cfg)}
    assert back["constraint"] == cfg.name and sync_params.config_from({**node.values, **back}, kinds) == cfg
    assert load_scenario(SCENARIOS / "paper.yaml").schedule[0][1] == cfg.name
