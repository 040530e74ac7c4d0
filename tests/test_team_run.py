"""team4.yaml run in one process (team.team_run): four members, each its own session on the team law, on
the paper's robots and plants; its figures on the pair's windows and limits (team_metrics)."""

from __future__ import annotations

import pytest

from spfp_core.scenario import SCENARIOS
from spfp_core.team.team_run import run_team
from spfp_core.team_metrics import team_checks
from spfp_core.team_scenario import load_team


@pytest.fixture(scope="module")
def team4():
    return load_team(SCENARIOS / "team4.yaml")


@pytest.mark.parametrize("plant", ["nominal", "uncertain"])
def test_team4_meets_the_pairs_figures_with_a_switch_to_a_circle(team4, plant):
    log = run_team(team4, uncertain=plant == "uncertain")
    failed = [(what, value, limit) for what, value, limit, ok in team_checks(log, team4, plant) if not ok]
    assert not failed
    assert log.active[24_999] == 0 and log.active[25_000] == 1 and log.agree.all()  # one step for all: 25 s
