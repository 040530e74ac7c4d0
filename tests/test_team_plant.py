"""The plant session of a team (team.plant.PlantSession over team.bodies), driven by hand: one robot per
member, in member order; lockstep steps once every member's command of the step is in, a member whose
command times out gets its robot's safe input and is not waited for; each robot saturated to its own
limits; the pair's robots are members 0 and 1 of the same code."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from spfp_core.errors import ConfigError
from spfp_core.robots.unicycle.model import UnicycleInput
from spfp_core.runs.scenario import SCENARIOS
from spfp_core.runs.team_scenario import load_team
from spfp_core.team.bodies import ArmBody, UnicycleBody
from spfp_core.team.plant import PlantSession, team_bodies
from spfp_core.team.plant_setup import plant_run
from spfp_core.team.robots import ArmState

TEAM4 = SCENARIOS / "team4.yaml"


@pytest.fixture(scope="module")
def team4():
    return replace(load_team(TEAM4), duration=1.0)


def _answer(plant: PlantSession, r: int, k: int, now: float = 0.0, big: bool = False):  # noqa: ANN202
    ns = k * plant.dt_ns
    if isinstance(plant.bodies[r], UnicycleBody):
        return plant.on_command(r, ns, UnicycleInput(1e3 if big else 0.0, 0.0), now)
    return plant.on_command(r, ns, np.full(4, 1e4 if big else 0.0), now)


def test_a_team_plant_holds_one_robot_per_member_and_steps_once_every_command_is_in(team4):
    plant = PlantSession(team4, "lockstep")
    assert [b.name for b in plant.bodies] == ["base1", "base2", "arm1", "arm2"]
    assert [type(b) for b in plant.bodies] == [UnicycleBody, UnicycleBody, ArmBody, ArmBody]
    st = plant.start(0.0)
    assert st is not None and len(st.members) == 4 and isinstance(st.members[2], ArmState)
    assert st.members[2].applied is None  # no torque held before the first step
    for r in (3, 0, 2):
        assert _answer(plant, r, 0) is None and plant.k == 0  # base2's command is awaited
    st = _answer(plant, 1, 0)
    assert st is not None and plant.k == 1 and st.stamp_ns == plant.dt_ns
    assert st.members[2].applied is not None and st.members[2].applied.shape == (4,)
    for r in range(4):
        assert plant.cmd_stamp[r] == 0


def test_each_robot_is_held_to_its_own_limits_and_a_silent_member_gets_its_safe_input(team4):
    plant = PlantSession(team4, "lockstep")
    plant.start(0.0)
    for r in range(4):
        _answer(plant, r, 0, big=True)
    assert plant.clipped == 4 and plant.k == 1
    b = plant.bodies[2]
    assert isinstance(b, ArmBody) and np.all(np.abs(b.applied) <= b.effort_limit)
    for r in (0, 1, 3):  # arm1 does not answer step 1
        _answer(plant, r, 1)
    assert plant.k == 1
    plant.poll(plant.command_timeout + 0.1)
    assert plant.safe == [False, False, True, False] and plant.k == 2
    assert any("no command for the arm1" in text and "holding its pose" in text for _, text in plant.logs)
    name, level, msg, _ = plant.report()[2]
    assert (name, level, msg) == ("arm1", 1, "no recent command: holding its pose")
    for r in (0, 1, 3):
        _answer(plant, r, 2)
    assert plant.k == 3 and plant.safe_steps == [0, 0, 2, 0]  # not waited for while silent


def test_bad_robot_flags_are_refused_naming_the_members(team4):
    with pytest.raises(ConfigError, match="one flag per member"):
        PlantSession(team4, "lockstep", (True, True))
    with pytest.raises(ConfigError, match="base1, base2, arm1, arm2"):
        PlantSession(team4, "lockstep", (False,) * 4)
    plant = PlantSession(team4, "lockstep")
    with pytest.raises(ConfigError, match="arm1 is not a unicycle"):
        plant.on_unicycle_command(0, 0.0, 0.0, 0.0, r=2)


def test_a_plant_runs_a_team_file_or_the_pairs_with_the_nodes_overrides():
    run = plant_run(TEAM4, duration=2.0, control_rate=500.0, seed=7)
    assert run.scenario.duration == 2.0 and run.scenario.control_rate == 500.0
    seeds = [m.uncertainty.seed for m in run.scenario.members if m.kind == "manipulator"]
    assert seeds == [7, 8]  # each arm its own draw
    nominal = plant_run(TEAM4, nominal=True)
    a, b = nominal.bodies[2], team_bodies(load_team(TEAM4), uncertain=False)[2]
    assert isinstance(a, ArmBody) and isinstance(b, ArmBody)
    assert np.array_equal(a.plant.arm.damping, b.plant.arm.damping)
    drawn = plant_run(TEAM4).bodies[2]
    assert isinstance(drawn, ArmBody) and not np.array_equal(drawn.plant.arm.damping, b.plant.arm.damping)
    pair = plant_run(SCENARIOS / "paper.yaml", duration=1.5)
    assert [b.name for b in pair.bodies] == ["unicycle", "manipulator"] and pair.scenario.duration == 1.5
    with pytest.raises(ConfigError, match="seed"):
        plant_run(TEAM4, seed=-2)
