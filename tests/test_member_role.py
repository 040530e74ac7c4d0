"""Which member a controller node is (spfp_ros.member_role): for the pair's file its robot, with the pair's
topics as they always were; for a team's, the member its `member` parameter names, with topics relative to
its namespace; a member of the other kind or of no team refused, naming the parameter."""

from __future__ import annotations

import numpy as np
import pytest
from spfp_ros.member_role import member_role
from spfp_ros.topics import ARM_CMD, ARM_JOINTS, ARM_PATH, UNICYCLE_CMD, UNICYCLE_ODOM, UNICYCLE_PATH

from spfp_core.errors import ConfigError
from spfp_core.runs.scenario import SCENARIOS
from spfp_core.runs.team_scenario import load_team

pytestmark = pytest.mark.ros

PAPER, TEAM4 = SCENARIOS / "paper.yaml", SCENARIOS / "team4.yaml"


def test_the_pairs_members_keep_their_topics_and_frames():
    uni, arm = member_role(PAPER, "", "unicycle"), member_role(PAPER, "", "manipulator")
    assert (uni.index, arm.index) == (0, 1) and uni.team is None and uni.pair is not None
    for role, (state, cmd, path) in ((uni, (UNICYCLE_ODOM, UNICYCLE_CMD, UNICYCLE_PATH)),
                                     (arm, (ARM_JOINTS, ARM_CMD, ARM_PATH))):  # fmt: skip
        assert ("/" + role.topics.state, "/" + role.topics.cmd, "/" + role.topics.path) == (state, cmd, path)
    assert uni.mates == {1: "manipulator/path_state"} and arm.mates == {0: "unicycle/path_state"}
    assert (uni.frame, arm.frame) == ("odom", "manipulator/base_link") and arm.marker_frame == arm.frame
    assert member_role(PAPER, "manipulator", "manipulator").index == 1


def test_a_team_member_subscribes_to_every_teammate_and_shows_its_arm_in_the_world():
    role = member_role(TEAM4, "arm2", "manipulator", control_rate=500.0)
    team = load_team(TEAM4)
    assert role.index == 3 and role.team is not None and role.control_rate == 500.0
    t = role.topics
    assert (t.state, t.cmd, t.path) == ("arm2/joint_states", "arm2/cmd", "arm2/path_state")
    assert role.mates == {0: "base1/path_state", 1: "base2/path_state", 2: "arm1/path_state"}
    assert role.frame == "arm2/base_link" and role.marker_frame == "odom"
    m = team.members[3]
    start = role.marker_point(list(m.wrist_in_base()))
    assert np.allclose(start, m.wrist, atol=1e-12)  # its base pose undone: the world's point
    base1 = member_role(TEAM4, "base1", "unicycle")
    assert base1.frame == base1.marker_frame == "odom" and base1.marker_point([1.0, 2.0]) == [1.0, 2.0]


@pytest.mark.parametrize(
    "path, member, kind, words",
    [
        (TEAM4, "arm2", "unicycle", "arm2 is a manipulator, not a unicycle"),
        (TEAM4, "arm9", "manipulator", "must name a member of the team (base1, base2, arm1, arm2)"),
        (TEAM4, "", "unicycle", "must name a member of the team"),
        (PAPER, "base1", "unicycle", "the pair's unicycle node is member 'unicycle'"),
    ],
)
def test_a_member_that_cannot_be_this_node_is_refused_naming_the_parameter(path, member, kind, words):
    with pytest.raises(ConfigError) as err:
        member_role(path, member, kind)
    assert err.value.field == "member" and words in err.value.message
