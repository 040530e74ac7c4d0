"""Team scenarios (spfp_core.runs.team_scenario, docs/scenario.md "A team"): team4.yaml loads as a tree of four; the
paper's file loads as a two-member team whose law is the pair's; arms stand at their bases; what cannot
run is refused before anything runs, naming the member, the edge or the field, with the file's line."""

from __future__ import annotations

import copy
import math
import random
from pathlib import Path

import numpy as np
import pytest
import yaml

from spfp_core.errors import ConfigError
from spfp_core.runs.scenario import SCENARIOS, default_scenario_path, load_scenario
from spfp_core.runs.team_scenario import ArmMember, BasePose, load_team, parse_team
from spfp_core.sync.tangential import tangential_commands
from spfp_core.team.pair import config_of, pair_law

TEAM4 = SCENARIOS / "team4.yaml"


@pytest.fixture(scope="module")
def team4_data() -> dict:
    return yaml.safe_load(TEAM4.read_text())


def test_team4_is_a_tree_of_four_whose_first_edge_switches_to_a_circle_at_25_s():
    team = load_team(TEAM4)
    assert team.names == ("base1", "base2", "arm1", "arm2")
    assert [m.kind for m in team.members] == ["unicycle", "unicycle", "manipulator", "manipulator"]
    states = team.states()
    assert [t for t, _ in states] == [0.0, 25.0]
    assert states[0][1] == {"base1_arm1": "line", "bases": "periodic", "base2_arm2": "line"}
    assert states[1][1]["base1_arm1"] == "circle"
    graph = team.graph(states[1][1])
    assert graph.ends() == [(0, 2), (0, 1), (1, 3)] and graph.domain == "position"
    arms = [m for m in team.members if isinstance(m, ArmMember)]
    assert [a.uncertainty.seed for a in arms] == [1, 2]  # each arm its own draw


def test_the_papers_file_loads_as_a_two_member_team_whose_law_is_the_pairs():
    sc = load_scenario(default_scenario_path())
    team = load_team(default_scenario_path())
    assert team.names == ("unicycle", "manipulator") and [e.name for e in team.edges] == ["sync"]
    assert team.schedule == tuple((t, "sync", name) for t, name in sc.schedule)
    assert team.lengths() == pytest.approx([c.length for c in sc.curves()], rel=1e-15)
    la, lb = team.lengths()
    pair = pair_law(sc, la, lb)
    rng = random.Random(3)
    for t, presets in team.states():
        law = team.law(presets)
        built = pair.build(config_of(sc, presets["sync"]))
        for _ in range(100):
            a, b = (rng.uniform(0, la), rng.uniform(-0.1, 0.1)), (rng.uniform(0, lb), rng.uniform(-0.1, 0.1))
            so = tangential_commands(built[0], a, b, t, built[1], sc.sync_gains)
            out = law.evaluate((a[0], b[0]), (a[1], b[1]), t, team.profile)
            assert out.commands == pytest.approx((so.va, so.vb), abs=1e-12 * max(1.0, abs(so.va), abs(so.vb)))


def test_an_arm_at_its_base_follows_its_path_in_the_base_frame():
    """The arm's path and start are written in the world frame; its controller sees them from its base: a base
    turned by 90 degrees and moved sees the path turned back (arc length unchanged)."""
    team = load_team(TEAM4)
    arm1 = next(m for m in team.members if m.name == "arm1")
    pose = BasePose((1.0, -0.5, 0.1), (0.0, 0.0, math.pi / 2))
    r = pose.rotation()
    world = ArmMember(
        "turned", arm1.urdf, pose, _moved(arm1.curve, r, np.array(pose.xyz)), tuple(r @ arm1.wrist + pose.xyz),
        arm1.q_guess, arm1.qdot, arm1.gains, arm1.uncertainty,
    )  # fmt: skip
    for lam in np.linspace(0.0, 2 * math.pi, 7):
        assert world.curve_in_base().derivatives(lam)[0] == pytest.approx(arm1.curve.derivatives(lam)[0], abs=1e-12)
    assert world.wrist_in_base() == pytest.approx(arm1.wrist, abs=1e-12)
    assert world.path().length == pytest.approx(arm1.path().length, rel=1e-12)
    # URDF's rpy: R = Rz(yaw) Ry(pitch) Rx(roll); a pitch of 90 degrees turns x into -z, a roll y into z
    assert BasePose(rpy=(0.0, math.pi / 2, 0.0)).rotation() @ [1, 0, 0] == pytest.approx([0, 0, -1], abs=1e-15)
    assert BasePose(rpy=(math.pi / 2, 0.0, 0.0)).rotation() @ [0, 1, 0] == pytest.approx([0, 0, 1], abs=1e-15)


def _moved(curve, r: np.ndarray, t: np.ndarray):  # noqa: ANN001, ANN202
    from spfp_core.runs.team_scenario import Moved

    return Moved(curve, tuple(tuple(x) for x in r.tolist()), tuple(t.tolist()))


def _refused(data: dict, tmp_path: Path) -> ConfigError:
    path = tmp_path / "team.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(ConfigError) as err:
        load_team(path)
    return err.value


def _edit(data: dict, change) -> dict:  # noqa: ANN001
    out = copy.deepcopy(data)
    change(out)
    return out


CASES = {
    "two members with one name": (
        lambda d: d["members"][1].__setitem__("name", "base1"), "members[1].name", "two members are named 'base1'"),
    "a member name that is no ROS name": (
        lambda d: d["members"][0].__setitem__("name", "base 1"), "members[0].name", "must be a name of letters"),
    "an unknown kind": (
        lambda d: d["members"][0].__setitem__("kind", "drone"), "members.base1.kind",
        "must be unicycle or manipulator"),
    "an edge naming no member": (
        lambda d: d["edges"][1].__setitem__("between", ["base1", "base3"]), "edges.bases.between",
        "'base3' is not a member"),
    "an edge closing a cycle": (
        lambda d: d["edges"].append({"name": "loop", "between": ["arm1", "arm2"],
                                     "constraints": {"line": {"type": "line", "c1": 1.0, "c2": 1.0}}})
        or d["schedule"].append({"time": 0.0, "edge": "loop", "constraint": "line"}),
        "edges.loop", "closes a cycle (arm1 - base1 - base2 - arm2 - arm1)"),
    "a member left out": (
        lambda d: d["edges"].pop(2) and d["schedule"].pop(2), "edges", "arm2 not connected to 'base1'"),
    "an edge without a constraint at time 0": (
        lambda d: d["schedule"].pop(1), "schedule", "edge 'bases' has no constraint at time 0"),
    "a schedule entry without its edge": (
        lambda d: d["schedule"][3].pop("edge"), "schedule[3].edge", "is required: the team has 3 edges"),
    "a constraint the edge does not have": (
        lambda d: d["schedule"][3].__setitem__("edge", "bases"), "schedule[3].constraint",
        "edge 'bases' has no constraint 'circle'"),
    "a circle that does not fit the edge's paths": (
        lambda d: d["edges"][0]["constraints"]["circle"].__setitem__("radius", 0.3),
        "edges.base1_arm1.constraints.circle.radius", "does not fit"),
    "an arm whose path is out of reach of its base": (
        lambda d: d["members"][3]["base"].__setitem__("xyz", [3.0, 0.0, 0.0]), "members.arm2.curve",
        "point [1.15, 0.5, 0.37] of the path is out of the arm's reach"),
    "a velocity edge beside position ones": (
        lambda d: d["edges"][1]["constraints"].__setitem__("periodic", {"type": "velocity", "weights": [1.0, -1.0]}),
        "edges.bases", "a velocity constraint beside position ones"),
    "a weight for no member": (
        lambda d: d.__setitem__("speed_metric", {"base9": 2.0}), "speed_metric.base9", "not a member"),
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_team_that_cannot_run_is_refused_naming_what_is_wrong_and_its_line(case, team4_data, tmp_path):
    change, field, words = CASES[case]
    err = _refused(_edit(team4_data, change), tmp_path)
    assert err.field.startswith(f"{tmp_path / 'team.yaml'}"), err
    assert err.field.endswith(f": {field}") and words in err.message, err
    if case == "an unknown kind":  # the line of the named entry itself, not of its list
        text = (tmp_path / "team.yaml").read_text().splitlines()
        assert err.field.endswith(f"line {text.index('  kind: drone') + 1}: members.base1.kind")
    elif field.startswith(("members[", "members.", "edges.", "schedule[")):
        assert ", line " in err.field


@pytest.mark.parametrize("orientation", ["continuous", "rotation"])
def test_a_layout_whose_zero_set_drops_the_rank_is_refused_at_load_naming_both_edges(team4_data, orientation):
    """Both arms tied to the first base by the same periodic constraint (16) over paths of one length: on the
    zero set they move alike, and where both turn dG has rank 2 of 3; whatever the orientation of n."""
    data = copy.deepcopy(team4_data)
    data["orientation"] = orientation
    data["edges"] = [
        {"name": "a1", "between": ["arm1", "base1"], "constraints": {"p": {"type": "periodic", "c1": 0.05, "c2": 0.0}}},
        {"name": "a2", "between": ["arm2", "base1"], "constraints": {"p": {"type": "periodic", "c1": 0.05, "c2": 0.0}}},
        {"name": "b", "between": ["base1", "base2"], "constraints": {"l": {"type": "line", "c1": 1.0, "c2": 1.0}}},
    ]  # fmt: skip
    data["schedule"] = [{"time": 0.0, "edge": e, "constraint": c} for e, c in (("a1", "p"), ("a2", "p"), ("b", "l"))]
    with pytest.raises(ConfigError) as err:
        parse_team(data)
    assert err.value.field == "edges.a1" and "with a1 and a2, dG loses its rank" in err.value.message
    assert "(the constraints in force from t = 0 s)" in err.value.message


def test_a_team_on_velocity_constraints_alone_loads_with_nothing_to_trace(team4_data):
    data = copy.deepcopy(team4_data)
    for e in data["edges"]:
        e["constraints"] = {"v": {"type": "velocity", "weights": [1.0, -1.0]}}
    data["schedule"] = [{"time": 0.0, "edge": e["name"], "constraint": "v"} for e in data["edges"]]
    team = parse_team(data)
    assert len(team.edges) == 3 and team.law(team.presets_at(0.0)).graph.domain == "velocity"


def test_the_pairs_loader_says_what_a_team_file_is_rather_than_ask_for_its_unicycle():
    with pytest.raises(ConfigError) as err:
        load_scenario(TEAM4)
    assert err.value.field == f"{TEAM4}: members" and "a team scenario" in err.value.message
