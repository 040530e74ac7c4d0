"""team4.yaml run in one process (runs.team_run): four members, each its own session on the team law, on
the paper's robots and plants; its figures on the pair's windows and limits (team_metrics)."""

from __future__ import annotations

import json
import subprocess
import sys
from concurrent.futures import ProcessPoolExecutor

import pytest

from spfp_core.runs.metrics import verdict as passed
from spfp_core.runs.scenario import SCENARIOS
from spfp_core.runs.team_metrics import team_checks
from spfp_core.runs.team_run import run_team
from spfp_core.runs.team_scenario import load_team

TEAM4 = SCENARIOS / "team4.yaml"


PLANTS = ("nominal", "uncertain")


def _run(plant: str):  # noqa: ANN202
    """team4's 50 s run on one plant, in a worker process."""
    return run_team(load_team(TEAM4), uncertain=plant == "uncertain")


@pytest.fixture(scope="module")
def team4():
    return load_team(TEAM4)


@pytest.fixture(scope="module")
def logs() -> dict:
    """Both plants' runs, two at a time (they are independent; this host has two cores)."""
    with ProcessPoolExecutor(max_workers=2) as ex:
        return dict(zip(PLANTS, ex.map(_run, PLANTS), strict=True))


@pytest.mark.parametrize("plant", PLANTS)
def test_team4_meets_the_pairs_figures_with_a_switch_to_a_circle(team4, logs, plant):
    log = logs[plant]
    checks = team_checks(log, team4, plant)
    assert len(checks) == 4 * 3 + 3 * 2 + 2 and passed(checks) is True, [c for c in checks if not c["pass"]]
    assert log.active[24_999] == 0 and log.active[25_000] == 1 and log.agree.all()  # one step for all: 25 s


def _spfp(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "spfp_bringup.cli", *args], capture_output=True, text=True, timeout=300
    )


def test_demo_runs_a_team_file_in_one_process_and_says_what_a_short_run_cannot_check(tmp_path):
    out = tmp_path / "run"
    res = _spfp("demo", "--embedded", "--nominal", "--duration", "2", "--scenario", str(TEAM4), "--out", str(out))
    assert res.returncode == 0, res.stderr
    assert "embedded team of 4: base1, base2, arm1, arm2" in res.stdout and "nominal plants" in res.stdout
    m = json.loads((out / "metrics.json").read_text())
    assert m["members"] == ["base1", "base2", "arm1", "arm2"] and m["end_s"] == pytest.approx(2.0)
    assert m["passed"] is None and all(c["pass"] is None for c in m["checks"])  # 2 s: no window reached
    assert "n/a   base1 distance on [15, 25) [m]: the run ends at 2 s, within the settling time 15 s" in res.stdout


@pytest.mark.parametrize(
    "args, words",
    [
        ((), "a team scenario's demo runs with --embedded only"),
        (("--embedded", "--seed", "-3"), "--seed: must be an integer >= 0, got -3"),
        (("--embedded", "--view"), "--view is not available for a team scenario yet"),
        (("--embedded", "--duration", "0"), "--duration must be > 0"),
    ],
)
def test_demo_refuses_what_a_team_run_cannot_do_before_anything_runs(tmp_path, args, words):
    out = tmp_path / "new" / "run"
    res = _spfp("demo", "--scenario", str(TEAM4), "--out", str(out), *args)
    assert res.returncode == 2 and words in res.stderr, res.stderr
    assert not (tmp_path / "new").exists()  # the output folder, its parents included, untouched


def test_sweep_runs_a_team_file_over_seeds_each_arm_its_own_draw(tmp_path):
    out = tmp_path / "sweep"
    res = _spfp("sweep", "--scenario", str(TEAM4), "--seeds", "2", "--duration", "1", "--jobs", "2", "--out", str(out))
    assert res.returncode == 0, res.stderr
    doc = json.loads((out / "sweep.json").read_text())
    assert [r["label"] for r in doc["runs"]] == ["seed 1", "seed 2"]
    for r in doc["runs"]:
        assert r["metrics"]["team"] == ["base1", "base2", "arm1", "arm2"] and r["metrics"]["passed"] is None
    assert "no acceptance check applies to these runs" in res.stdout


def test_case_team_gives_each_arm_the_cases_corner_or_seed_plus_its_ordinal(team4):
    from spfp_bringup.sweep import Case, case_team

    seeded = case_team(team4, Case(5, None, 0.0))
    assert [m.uncertainty.seed for m in seeded.members if m.kind == "manipulator"] == [5, 6]
    cornered = case_team(team4, Case(None, (1, -1, 1), 100.0))
    arms = [m for m in cornered.members if m.kind == "manipulator"]
    assert all(m.uncertainty.corner == (1, -1, 1) and m.gains.observer_bandwidth == 100.0 for m in arms)


def test_a_check_takes_the_steps_recorded_and_is_na_where_too_few_were(team4, logs):
    """A realtime bag misses some steps (counted by its recorder): a check is the largest over the steps
    that have a value if at least 90 % of its window's do, else n/a, saying how many."""
    from dataclasses import replace

    import numpy as np

    from spfp_core.runs.team_metrics import MIN_COVERAGE

    log = logs["uncertain"]
    window = np.flatnonzero((log.t >= 15.0) & (log.t < 25.0))
    arm1 = team4.names.index("arm1")
    name = "arm1 distance on [15, 25) [m]"

    def with_gaps(share: float):  # noqa: ANN202
        distance = log.distance.copy()
        rng = np.random.default_rng(3)
        gone = rng.choice(window, size=int(share * len(window)), replace=False)
        distance[gone, arm1] = np.nan
        return replace(log, distance=distance), distance[window, arm1]

    few, kept = with_gaps(0.05)
    check = next(c for c in team_checks(few, team4, "uncertain") if c["name"] == name)
    assert check["value"] == float(np.nanmax(np.abs(kept))) and check["pass"] is True
    many, _ = with_gaps(1.0 - MIN_COVERAGE + 0.05)
    check = next(c for c in team_checks(many, team4, "uncertain") if c["name"] == name)
    assert check["pass"] is None and check["value"] is None
    assert "only 85% of the window's steps recorded (at least 90% needed)" in check["why"]
