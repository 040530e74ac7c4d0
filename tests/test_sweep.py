"""./spfp sweep: 8 seeds in 2 jobs against the single runs of the same seeds (as `demo --embedded`
runs them), the corners of the box, a run that fails, and bad input."""

from __future__ import annotations

import json
import math
import re
import statistics
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from spfp_bringup.run_embedded import run_embedded
from spfp_bringup.sweep import Case, run_sweep
from spfp_core.errors import ConfigError
from spfp_core.robots.arm.model import ArmModel
from spfp_core.runs.scenario import Uncertainty, load_scenario
from spfp_core.team.plant import build_plants


def spfp(*args):
    return subprocess.run(
        [sys.executable, "-m", "spfp_bringup.cli", *args], capture_output=True, text=True, timeout=300
    )


@pytest.fixture(scope="module")
def short(tmp_path_factory) -> Path:
    """The paper scenario over 8 s, switched to the circle at 4 s, its windows from 2 s on."""
    from conftest import paper_scenario_path

    data = yaml.safe_load(paper_scenario_path().read_text())
    data["duration"] = 8.0
    data["settling_time"] = 2.0  # (the paper's 15 s would leave no window in 8 s)
    data["schedule"] = [{"time": 0.0, "constraint": "line"}, {"time": 4.0, "constraint": "circle"}]
    path = tmp_path_factory.mktemp("sweep") / "short.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def swept(short, tmp_path_factory):
    out = tmp_path_factory.mktemp("swept") / "out"
    res = spfp("sweep", "--scenario", str(short), "--seeds", "8", "--jobs", "2", "--out", str(out))
    assert res.returncode == 0, res.stderr
    return out, res.stdout


def _same(a, b) -> bool:  # noqa: ANN001
    if a is None or b is None:
        return a is b
    if isinstance(a, float) and math.isnan(a):
        return isinstance(b, float) and math.isnan(b)
    return a == pytest.approx(b, rel=1e-9, abs=1e-15)


def test_eight_seeds_in_two_jobs_give_the_single_runs_figures(swept, short, tmp_path):
    out, stdout = swept
    doc = json.loads((out / "sweep.json").read_text())
    assert [r["case"]["seed"] for r in doc["runs"]] == list(range(1, 9))
    base = load_scenario(short)
    singles = {}
    for seed in range(1, 9):
        sc = base.with_options(uncertainty=replace(base.uncertainty, seed=seed))
        singles[seed] = run_embedded(sc, short.read_text(), tmp_path / f"seed{seed}", figures=False).metrics
    for r in doc["runs"]:
        single = singles[r["case"]["seed"]]
        assert [c["name"] for c in r["metrics"]["checks"]] == [c["name"] for c in single["checks"]]
        for mine, theirs in zip(r["metrics"]["checks"], single["checks"], strict=True):
            assert _same(mine["value"], theirs["value"]), (r["label"], mine["name"])
            assert mine["pass"] == theirs["pass"]
    # the draws differ: the sweep did not run one seed eight times
    g = [r["metrics"]["g_late_over_r2"] for r in doc["runs"]]
    assert len(set(g)) == 8
    # the table: min / median / max / worst run per check, printed and in the JSON
    for row in doc["summary"]:
        i = next(k for k, c in enumerate(singles[1]["checks"]) if c["name"] == row["name"])
        vals = {s: singles[s]["checks"][i]["value"] for s in singles if singles[s]["checks"][i]["value"] is not None}
        assert row["passed"] == sum(singles[s]["checks"][i]["pass"] is True for s in singles)
        if "limit" in row:
            finite = [v for v in vals.values() if math.isfinite(v)]
            if not finite:  # a window beyond this short run: the check applies in no run
                assert math.isnan(row["min"]) and math.isnan(row["max"])
                continue
            assert _same(row["min"], min(finite)) and _same(row["max"], max(finite))
            assert _same(row["median"], statistics.median(finite))
            assert row["worst"] == f"seed {max(vals, key=lambda s: vals[s])}"
            line = next(ln for ln in stdout.splitlines() if ln.startswith(row["name"]))
            assert line.endswith(row["worst"]) and f"{row['max']:10.4g}" in line
    assert (out / "sweep.png").stat().st_size > 10_000


def test_the_corners_run_without_and_with_the_observer(short, tmp_path):
    out = tmp_path / "corners"
    res = spfp("sweep", "--scenario", str(short), "--corners", "--duration", "1", "--jobs", "2", "--out", str(out))
    assert res.returncode == 0, res.stderr
    runs = json.loads((out / "sweep.json").read_text())["runs"]
    labels = [r["label"] for r in runs]
    assert len(labels) == len(set(labels)) == 16
    assert sum("observer 100 rad/s" in label for label in labels) == 8
    assert {tuple(r["case"]["corner"]) for r in runs} == {(a, d, m) for a in (-1, 1) for d in (-1, 1) for m in (-1, 1)}
    # 1 s, within the settling time: no figure is made up, every check says why it does not apply
    assert "nan" not in res.stdout and "FAIL" not in res.stdout
    assert re.search(
        r"^\|G\| of line on \[2, 1\) +n/a: the run ends at 1 s, within the settling time 2 s$", res.stdout, re.M
    )
    assert res.stdout.rstrip().endswith("no acceptance check applies to these runs (1 s; settling time 2 s)")


def test_a_corner_puts_every_joint_at_one_bound_of_its_interval(paper):
    u = paper.uncertainty
    nominal = ArmModel.from_urdf(paper.urdf)
    sc = paper.with_options(uncertainty=replace(u, corner=(1, -1, 1)))
    _, plant, _ = build_plants(sc)
    assert np.allclose(plant.arm.model.armature, nominal.model.armature * (1 + u.armature))
    assert np.allclose(plant.arm.damping, nominal.damping * (1 - u.damping))
    masses = [plant.arm.model.inertias[i].mass / nominal.model.inertias[i].mass for i in range(1, 5)]
    assert np.allclose(masses, 1 + u.mass)
    with pytest.raises(ConfigError, match="corner"):
        Uncertainty(0.1, 0.1, 0.1, corner=(1, 0, 1))


def test_a_run_that_fails_is_reported_with_its_error_and_the_others_go_on(short):
    from spfp_core.runs.scenario import scenario_text

    sc = load_scenario(short).with_options(duration=0.5)
    text = scenario_text(sc, short.read_text())
    bad = Case(None, (2, 2, 2), 0.0)  # not a corner: the run raises ConfigError
    res = run_sweep(text, str(short), [Case(3, None, 0.0), bad, Case(4, None, 0.0)], jobs=2)
    assert [r["label"] for r in res] == ["seed 3", bad.label, "seed 4"]
    assert "metrics" in res[0] and "metrics" in res[2]
    assert res[1]["error"].startswith("ConfigError") and "corner" in res[1]["error"]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--seeds", "0"], "--seeds must be at least 1"),
        (["--jobs", "0"], "--jobs must be at least 1"),
        (["--scenario", "/nonexistent.yaml"], "cannot read /nonexistent.yaml"),
        (["--nominal-scenario"], "nothing to sweep"),
        (["--existing"], "exists and is not empty"),
    ],
)
def test_bad_input_is_exit_2_with_one_line_and_no_output(args, message, tmp_path, short):
    out = tmp_path / "out"
    if args == ["--nominal-scenario"]:
        data = yaml.safe_load(short.read_text())
        data["uncertainty"] = {"armature": 0.0, "damping": 0.0, "mass": 0.0, "seed": 1}
        nominal = tmp_path / "nominal.yaml"
        nominal.write_text(yaml.safe_dump(data))
        args = ["--scenario", str(nominal)]
    elif args == ["--existing"]:
        out.mkdir()
        (out / "keep.txt").write_text("mine")
        args = ["--scenario", str(short)]
    res = spfp("sweep", *args, "--out", str(out))
    assert res.returncode == 2, res.stderr
    assert message in res.stderr and "Traceback" not in res.stderr
    assert res.stderr.startswith("spfp sweep: error:")
    assert not out.exists() or [p.name for p in out.iterdir()] == ["keep.txt"]
