"""`./spfp scenario new` (issue 31): a scenario for an arm given only its URDF and tool frame. For arms of
example-robot-data other than the three shipped (nothing is tuned to them), the fitted scenario loads and
its 50 s nominal run meets the paper's figures; the command writes a file that loads and refuses bad input
before writing anything."""

from __future__ import annotations

import subprocess
import sys
from concurrent.futures import ProcessPoolExecutor

import pytest

from spfp_core.errors import ConfigError
from spfp_core.runs.arm_scenario import new_arm_scenario
from spfp_core.runs.metrics import verdict as passed
from spfp_core.runs.team_metrics import team_checks
from spfp_core.runs.team_run import run_team
from spfp_core.runs.team_scenario import load_team, parse_team

ROBOTS = "package://example-robot-data/robots/"
OTHERS = {  # URDF, tool frame, locked joints, joints driven
    "ur3": ("ur_description/urdf/ur3_robot.urdf", "tool0", {}, 6),
    "ur10": ("ur_description/urdf/ur10_robot.urdf", "tool0", {}, 6),
    "so100": ("so_arm_description/urdf/so100.urdf", "jaw", {}, 6),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", "link_eef", {}, 7),
    "z1": ("z1_description/urdf/z1.urdf", "gripperStator", {"jointGripper": 0.0}, 6),
}


def _fit_and_run(name: str):  # noqa: ANN202
    urdf, tool, locked, _ = OTHERS[name]
    data = new_arm_scenario(ROBOTS + urdf, tool, locked)
    team = parse_team(data)
    return data, team_checks(run_team(team, uncertain=False), team, "nominal")


@pytest.fixture(scope="module")
def fitted() -> dict:
    """Every arm's fitted scenario and its nominal run's checks, two at a time."""
    with ProcessPoolExecutor(max_workers=2) as ex:
        return dict(zip(sorted(OTHERS), ex.map(_fit_and_run, sorted(OTHERS)), strict=True))


@pytest.mark.parametrize("name", sorted(OTHERS))
def test_an_arm_given_by_its_urdf_and_tool_gets_a_path_it_follows(fitted, name):
    data, checks = fitted[name]
    arm = parse_team(data).members[1]
    assert arm.model().n == OTHERS[name][3] and arm.tool == OTHERS[name][1]
    assert len(checks) == 2 * 3 + 2 + 2 and passed(checks) is True, [c for c in checks if not c["pass"]]


def test_the_command_writes_a_scenario_that_loads_and_refuses_bad_input(tmp_path):
    def spfp(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run(
            [sys.executable, "-m", "spfp_bringup.cli", "scenario", "new", *args],
            capture_output=True, text=True, timeout=300,
        )  # fmt: skip

    out = tmp_path / "ur3.yaml"
    res = spfp("--urdf", ROBOTS + OTHERS["ur3"][0], "--tool", "tool0", "--out", str(out))
    assert res.returncode == 0, res.stderr
    assert f"wrote {out}" in res.stdout and load_team(out).members[1].model().n == 6
    again = spfp("--urdf", ROBOTS + OTHERS["ur3"][0], "--tool", "tool0", "--out", str(out))
    assert again.returncode == 2 and "exists" in again.stderr
    bad = tmp_path / "bad.yaml"
    for args, words in (
        (["--tool", "tool0", "--lock", "elbow"], "--lock wants JOINT=VALUE"),
        (["--tool", "tool9"], "arm.tool: no frame named 'tool9'"),
        (["--tool", "tool0", "--lock", "elbow_joint=x"], "--lock wants JOINT=VALUE"),
    ):
        res = spfp("--urdf", ROBOTS + OTHERS["ur3"][0], *args, "--out", str(bad))
        assert res.returncode == 2 and words in res.stderr, res.stderr
        assert not bad.exists()


def test_an_arm_that_cannot_reach_above_its_base_is_refused_saying_so():
    with pytest.raises(ConfigError, match="puts the tool above its base"):
        new_arm_scenario(ROBOTS + "hextilt_description/urdf/hextilt_flying_arm_5.urdf", "flying_arm_5__gripper")


def test_a_plant_step_too_coarse_for_a_stiff_arm_is_refused_naming_its_joint(fitted):
    """The xArm7's last link is light behind a damped joint: RK4 at 2 steps a period would diverge."""
    data, _ = fitted["xarm7"]
    assert data["plant_substeps"] > 2
    with pytest.raises(ConfigError) as err:
        parse_team({**data, "plant_substeps": 2})
    assert err.value.field == "plant_substeps" and f"it needs at least {data['plant_substeps']}" in err.value.message
    assert "members.arm's joint 'joint7'" in err.value.message or "members.arm's joint 'joint6'" in err.value.message
