"""The shipped scenarios of real arms (issue 31): the UR5, the Panda and the SO-101 of example-robot-data,
each beside the paper's unicycle with the paper's profile and schedule, meet the paper's figures on a
nominal and an uncertain plant over 50 s; an arm's scenario fields are checked before anything runs."""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest
import yaml

from spfp_core.errors import ConfigError
from spfp_core.runs.metrics import verdict as passed
from spfp_core.runs.scenario import SCENARIOS
from spfp_core.runs.team_metrics import arm_report, team_checks
from spfp_core.runs.team_run import run_team
from spfp_core.runs.team_scenario import load_team, parse_team

ARMS = {"ur5": 6, "panda": 7, "so101": 5}
RUNS = [(arm, plant) for arm in sorted(ARMS) for plant in ("nominal", "uncertain")]


def _run(job: tuple[str, str]):  # noqa: ANN202
    arm, plant = job
    team = load_team(SCENARIOS / f"{arm}.yaml")
    log = run_team(team, uncertain=plant == "uncertain")
    return team_checks(log, team, plant), arm_report(log, team)


@pytest.fixture(scope="module")
def checks() -> dict:
    """Every run's checks, two at a time (they are independent; this host has two cores)."""
    with ProcessPoolExecutor(max_workers=2) as ex:
        return dict(zip(RUNS, ex.map(_run, RUNS), strict=True))


@pytest.mark.parametrize("arm, plant", RUNS)
def test_a_real_arm_beside_the_papers_unicycle_meets_the_papers_figures(checks, arm, plant):
    got, report = checks[(arm, plant)]
    # the arm's joints stay inside their limits and its efforts under theirs, none clipped
    a = report["arm"]
    assert len(a["joints"]) == ARMS[arm] and min(a["closest_to_limit_rad"]) > 0.05
    assert 0 < max(a["effort_peak_fraction"]) < 1 and a["clipped_steps"] == 0
    assert len(got) == 2 * 3 + 2 + 2 and passed(got) is True, [c for c in got if not c["pass"]]
    arm_distance = [c for c in got if c["name"].startswith("arm distance")]
    assert len(arm_distance) == 3 and all(c["limit"] == (5e-5 if plant == "nominal" else 1e-3) for c in arm_distance)


@pytest.mark.parametrize("arm", sorted(ARMS))
def test_each_arm_is_its_urdf_with_its_tool_and_computed_outputs(arm):
    m = load_team(SCENARIOS / f"{arm}.yaml").members[1]
    model = m.model()
    assert model.n == ARMS[arm] and model.tool == m.tool and m.redundancy == "computed"
    assert len(m.outputs().weights) == ARMS[arm] - 3 and str(m.urdf).endswith(".urdf") and m.urdf.is_file()


def _ur5(**changes: object) -> dict:
    data = yaml.safe_load((SCENARIOS / "ur5.yaml").read_text())
    data["members"][1].update(changes)
    return data


@pytest.mark.parametrize(
    "changes, field, words",
    [
        ({"tool": "tool9"}, "members.arm.tool", "no frame named 'tool9'"),
        ({"locked": {"elbow": 0.3}}, "members.arm.locked.elbow", "did you mean 'elbow_joint'"),
        ({"locked": [1]}, "members.arm.locked", "must be a mapping joint -> value"),
        ({"urdf": "package://no-robots/a.urdf"}, "members.arm.urdf", "package 'no-robots'"),
        ({"initial": {"wrist": [1.5615, 0.2933, 0.2839], "q_guess": [0.3, -1.2, 1.5, -1.9]}},
         "members.arm.initial.q_guess", "the arm has 6 joints, got 4 values"),
        ({"initial": {"wrist": [1.5615, 0.2933, 0.2839], "q_guess": [0.3, -1.2, 1.5, -1.9, -1.57, 0.2],
                      "qdot": [0.0] * 5}}, "members.arm.initial.qdot", "one value per joint"),
        ({"redundancy": "sometimes"}, "members.arm.redundancy", "must be computed or a mapping"),
        ({"redundancy": {"weights": [[0, 0, 0, 1, 0, 0]], "reference": [0.0]}}, "members.arm.redundancy",
         "needs 3 output(s) of 6 weights each"),
        # wrist_3 held at 7 rad, beyond its limit of 2 pi, all along the path
        ({"redundancy": {"weights": [[0, 0, 0, 1, 0, 0], [0, 0, 0, 0, 1, 0], [0, 0, 0, 0, 0, 1]],
                         "reference": [-1.9, -1.57, 7.0]}}, "members.arm.curve",
         "joint 'wrist_3_joint' would be at 7.0000 rad, above its limit 6.2832 rad"),
        # two rows alike: S is not of full row rank
        ({"redundancy": {"weights": [[0, 0, 0, 0, 0, 1], [0, 0, 0, 0, 0, 1], [0, 0, 0, 1, 0, 0]],
                         "reference": [0.2, 0.2, -1.9]}}, "members.arm.redundancy.weights", "must be independent"),
    ],
)  # fmt: skip
def test_an_arms_scenario_fields_are_checked_before_anything_runs(changes, field, words):
    with pytest.raises(ConfigError) as err:
        parse_team(_ur5(**changes))
    assert err.value.field == field and words in err.value.message, str(err.value)


def test_an_arm_whose_outputs_lose_the_rank_along_the_path_is_refused(monkeypatch):
    """The margin check itself: with the least margin raised above the UR5's, its scenario is refused."""
    import spfp_core.runs.team_scenario as ts

    monkeypatch.setattr(ts, "MIN_DECOUPLING", 10.0)
    with pytest.raises(ConfigError) as err:
        parse_team(_ur5())
    assert err.value.field == "members.arm.redundancy" and "nearly loses its rank" in err.value.message


def test_the_pairs_format_refuses_another_kind_of_arm_naming_the_team_format():
    from spfp_core.robots.arm.urdf_paths import resolve_urdf
    from spfp_core.runs.scenario import parse_scenario, validate_geometry

    data = yaml.safe_load((SCENARIOS / "paper.yaml").read_text())
    data["manipulator"]["urdf"] = str(
        resolve_urdf("package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf")
    )
    data["manipulator"]["initial"]["q_guess"] = [0.3, -1.2, 1.5, -1.9, -1.57, 0.2]
    with pytest.raises(ConfigError) as err:
        validate_geometry(parse_scenario(data))
    assert err.value.field == "manipulator.urdf" and "a team scenario" in err.value.message


def test_the_pairs_format_keeps_the_papers_arm_and_refuses_an_arms_new_fields():
    data = yaml.safe_load((SCENARIOS / "paper.yaml").read_text())
    data["manipulator"]["tool"] = "tool0"
    from spfp_core.runs.scenario import parse_scenario

    with pytest.raises(ConfigError, match="manipulator.tool: unknown key"):
        parse_scenario(data)


def test_the_arm_report_counts_clipped_steps_and_a_joint_beyond_its_limit():
    """Fed by hand: a step whose effort sits at a joint's limit counts as clipped; a position beyond a limit
    is a negative closest approach."""
    from spfp_core.runs.team_run import TeamRecorder

    team = load_team(SCENARIOS / "ur5.yaml")
    model = team.members[1].model()
    rec = TeamRecorder(team, 3)
    q = (model.lower_limit + model.upper_limit) / 2
    at_limit = np.zeros(model.n)
    at_limit[2] = -model.effort_limit[2]
    beyond = q.copy()
    beyond[1] = model.upper_limit[1] + 0.1
    rec.arm_state(1, 1_000_000, q, np.zeros(model.n))  # step 1: the efforts of step 0
    rec.arm_state(1, 2_000_000, beyond, at_limit)  # step 2: step 1's efforts at joint 2's limit
    a = arm_report(rec.log, team)["arm"]
    assert a["clipped_steps"] == 1 and a["effort_peak_fraction"][2] == 1.0
    assert a["closest_to_limit_rad"][1] == pytest.approx(-0.1) and a["closest_to_limit_rad"][0] > 0
