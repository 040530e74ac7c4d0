"""The embedded run shares the team law's outputs among members whose inputs are the same (team_law.
SharedEvaluations): the run is the one in which every member evaluates its own, as separate processes do,
through the start-up, a switch, a member lost and back."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from spfp_core.runs.scenario import SCENARIOS
from spfp_core.runs.team_run import TeamRecorder, team_simulator
from spfp_core.runs.team_scenario import parse_team
from spfp_core.team.simulator import Fault
from spfp_core.team.team_law import SharedEvaluations

TEAM4 = SCENARIOS / "team4.yaml"
RATE = 200.0  # [Hz]
SWITCH_AT, KILL_AT, BACK_AT = 2.0, 3.0, 4.5  # [s]


def _team():  # noqa: ANN202
    data = yaml.safe_load(TEAM4.read_text())
    data.update(control_rate=RATE, record_rate=RATE, duration=6.0)
    data["schedule"][-1]["time"] = SWITCH_AT
    return parse_team(data, str(TEAM4))


def _run(mode: str, shared: bool):  # noqa: ANN202
    team = _team()
    arm2 = team.names.index("arm2")
    faults = [Fault(KILL_AT, "kill", arm2), Fault(BACK_AT, "restart", arm2)]
    rec = TeamRecorder(team, int(round(team.duration * RATE)))
    # (lockstep: the plant waits 0.2 s of the simulator's clock for a command, so arm2 is lost for some steps)
    opts = {"command_timeout": 0.2} if mode == "lockstep" else None
    sim = team_simulator(team, mode, uncertain=False, faults=faults, step_time=1.0 / RATE, listener=rec,
                         plant_options=opts, shared_law=shared)  # fmt: skip
    sim.run()
    return rec.finish(team), sim


@pytest.mark.parametrize("mode", ["lockstep", "realtime"])
def test_the_shared_law_runs_the_team_as_every_member_evaluating_its_own(mode):
    (mine, sim), (own, _) = _run(mode, True), _run(mode, False)
    for field in ("eta1", "eta2", "g", "e_v", "member_e_v", "active"):
        a, b = getattr(mine, field), getattr(own, field)
        assert a.shape == b.shape
        assert np.array_equal(np.isnan(a), np.isnan(b)), field
        assert np.allclose(a, b, rtol=0.0, atol=1e-12, equal_nan=True), field
    assert np.isnan(mine.eta1[:, 3]).any() and not np.isnan(mine.eta1[:, :3]).any()  # (arm2 lost a while)
    shared = sim.members[0].law.shared
    steps = len(mine.t)
    if mode == "lockstep":  # the members see the same states: one evaluation a step until the loss (then
        # arm2, started again with no n of its own, evaluates its own)
        assert shared.shared > 2.0 * steps
        assert shared.evaluations < 2.0 * steps
    else:  # each member's own sensing time: nothing equal to share
        assert shared.shared < 0.01 * steps


def test_shared_evaluations_keep_one_time_and_bounded():
    memo = SharedEvaluations()
    out = object()
    memo.put(1.0, ("a",), out)  # type: ignore[arg-type]
    assert memo.get(1.0, ("a",)) is out and memo.get(1.0, ("b",)) is None
    assert memo.get(1.001, ("a",)) is None  # another time: nothing kept
    memo.put(1.001, ("b",), out)  # type: ignore[arg-type]
    assert memo.get(1.0, ("a",)) is None and memo.get(1.001, ("b",)) is out
    for k in range(200):
        memo.put(1.001, (k,), out)  # type: ignore[arg-type]
    assert len(memo.outputs) <= 64
    assert (memo.evaluations, memo.shared) == (202, 2)
