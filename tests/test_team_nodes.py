"""team4 over DDS: `./spfp launch` of a team file starts the plant and one controller process per member
(/<member>_controller, topics <member>/...), records every member's path state, and in lockstep equals the
team's embedded run (team_run.team_simulator) to 1e-9 through a scheduled switch, which every member takes
at the same step; `./spfp plot` reads the team's bag into its checks and figures."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml
from rosbags.highlevel import AnyReader
from spfp_bags.msgdefs import typestore
from spfp_bags.team_bag import bag_team, read_team_log

from spfp_core.runs.scenario import SCENARIOS
from spfp_core.runs.team_run import TeamRecorder, team_simulator
from spfp_core.runs.team_scenario import load_team, nominal_team

pytestmark = pytest.mark.ros

TEAM4 = SCENARIOS / "team4.yaml"
SWITCH_AT = 1.5  # [s] base1_arm1 to its circle, early: the run is short


def _scenario(tmp_path: Path) -> Path:
    data = yaml.safe_load(TEAM4.read_text())
    for entry in data["schedule"]:
        if entry["time"] > 0.0:
            entry["time"] = SWITCH_AT
    path = tmp_path / "team4_short.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _edge_statuses(bag: Path) -> dict[str, list[tuple[int, float, str]]]:
    """Each edge's recorded status (/edges/<edge>/status): (step, G, its constraint), a step once."""
    out: dict[str, dict[int, tuple[int, float, str]]] = {}
    with AnyReader([bag], default_typestore=typestore()) as reader:
        conns = [c for c in reader.connections if c.topic.startswith("/edges/")]
        for c, _, raw in reader.messages(connections=conns):
            m = reader.deserialize(raw, c.msgtype)
            k = round((m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec) * 1000)
            out.setdefault(c.topic.split("/")[2], {})[k] = (k, m.g, m.constraint)
    return {e: sorted(rows.values()) for e, rows in out.items()}


def test_team4_in_lockstep_over_dds_equals_its_embedded_run_and_switches_at_one_step(tmp_path):
    path, bag, duration = _scenario(tmp_path), tmp_path / "bag", 2.5
    res = subprocess.run(
        [sys.executable, "-m", "spfp_bringup.cli", "launch", "--scenario", str(path), "--nominal", "--duration",
         str(duration), "--record", str(bag)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    assert "a team of 4 (base1, base2, arm1, arm2)" in res.stdout
    assert "taken effect late" not in res.stderr, res.stderr[-3000:]
    team = replace(load_team(path), duration=duration)
    steps = int(round(duration * team.control_rate))
    rec = TeamRecorder(team, steps)
    team_simulator(team, "lockstep", uncertain=False, listener=rec).run()
    log = rec.finish(team)
    at = int(round(SWITCH_AT * team.control_rate))
    assert log.active[at - 1] == 0 and log.active[at] == 1 and log.agree.all()  # every member at one step
    assert bag_team(bag) == nominal_team(team)  # the bag stores the scenario as run: --nominal included
    got = read_team_log(bag)
    assert np.all(np.isfinite(got.eta1)) and np.all(np.isfinite(got.eta2))  # every member's every step
    assert np.max(np.abs(got.eta1 - log.eta1)) <= 1e-9 and np.max(np.abs(got.eta2 - log.eta2)) <= 1e-9
    assert np.max(np.abs(got.g - log.g)) <= 1e-9  # and so the same switch, at the same step
    assert got.active[at - 1] == 0 and got.active[at] == 1 and got.agree.all()  # (the arms' statuses)
    assert np.max(np.abs(got.e_v - log.e_v)) <= 1e-9
    edges = _edge_statuses(bag)
    assert sorted(edges) == sorted(e.name for e in team.edges)
    for j, e in enumerate(team.edges):
        rows = edges[e.name]
        assert [k for k, _, _ in rows] == list(range(steps + 1)), e.name  # every step's
        assert max(abs(g - log.g[k, j]) for k, g, _ in rows) <= 1e-9, e.name
        assert {c for k, _, c in rows if k >= at} == {team.presets_at(SWITCH_AT)[e.name]}, e.name

    out = tmp_path / "plot"
    res = subprocess.run([sys.executable, "-m", "spfp_bringup.cli", "plot", str(bag), "--out", str(out)],
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    m = json.loads((out / "metrics.json").read_text())
    assert m["members"] == list(team.names) and m["plant"] == "nominal" and m["end_s"] == pytest.approx(duration)
    assert m["passed"] is None  # 2.5 s: every window of the checks before the settling time, and said so
    assert all("settling time" in c["why"] for c in m["checks"])
    assert sorted(p.name for p in (out / "figures").iterdir()) == [
        "e_v.png",
        "edges_g.png",
        "members_distance.png",
        "members_speed.png",
    ]


def test_team8_composed_in_one_process_equals_its_embedded_run(tmp_path):
    """`--composed`: the eight controllers and the plant in one process (sharing the law's outputs where
    their inputs are the same), over DDS all the same: every member's every step equals the embedded run."""
    bag, duration = tmp_path / "bag", 1.0
    path = SCENARIOS / "team8.yaml"
    res = subprocess.run(
        [sys.executable, "-m", "spfp_bringup.cli", "launch", "--scenario", str(path), "--nominal", "--composed",
         "--duration", str(duration), "--record", str(bag)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    assert "in one process" in res.stderr and "plant_sim (pid" in res.stderr, res.stderr[-3000:]
    assert "_controller (pid" not in res.stderr  # (no process of its own for a member)
    team = replace(load_team(path), duration=duration)
    rec = TeamRecorder(team, int(round(duration * team.control_rate)))
    team_simulator(team, "lockstep", uncertain=False, listener=rec).run()
    log = rec.finish(team)
    got = read_team_log(bag)
    assert got.eta1.shape == log.eta1.shape == (int(round(duration * team.control_rate)) + 1, 8)
    assert np.all(np.isfinite(got.eta1)) and np.all(np.isfinite(got.eta2))
    assert np.max(np.abs(got.eta1 - log.eta1)) <= 1e-9 and np.max(np.abs(got.eta2 - log.eta2)) <= 1e-9
    assert np.max(np.abs(got.g - log.g)) <= 1e-9 and np.max(np.abs(got.e_v - log.e_v)) <= 1e-9


def test_composed_and_hosts_together_are_refused_before_anything_runs(tmp_path):
    res = subprocess.run(
        [sys.executable, "-m", "spfp_bringup.cli", "launch", "--scenario", str(SCENARIOS / "team4.yaml"),
         "--composed", "--hosts"],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert res.returncode == 2 and "--composed puts the team in one process" in res.stderr, res.stderr
    assert "started" not in res.stderr
