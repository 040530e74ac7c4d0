"""Issue 7, your own paths: the periodic spline behind the curve interface, its validation, and the worked
example (a rounded rectangle and a tilted loop) meeting the core accuracy figures on its own paths."""

from __future__ import annotations

import math
import re
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import check_normal_frame

from spfp_core.errors import ConfigError
from spfp_core.geometry.curve import ClosedCurve
from spfp_core.geometry.spline import PeriodicSpline
from spfp_core.geometry.spline_checks import check_spline_geometry
from spfp_core.runs.scenario import Uncertainty, default_scenario_path, load_scenario, parse_scenario

EXAMPLE = default_scenario_path().parent / "spline_example.yaml"
SQUARE = ((0.1, 0.0), (0.0, 0.1), (-0.1, 0.0), (0.0, -0.1), (0.05, -0.06))


@pytest.fixture(scope="module")
def example() -> dict:
    return yaml.safe_load(EXAMPLE.read_text())


@pytest.fixture(scope="module")
def loop(example) -> PeriodicSpline:
    return PeriodicSpline(tuple(tuple(p) for p in example["manipulator"]["curve"]["waypoints"]))


def test_the_spline_passes_through_every_waypoint_and_closes(loop):
    n = len(loop.waypoints)
    for i, p in enumerate(loop.waypoints):
        assert np.allclose(loop.derivatives(2 * math.pi * i / n)[0], p, atol=1e-14)
    for k in range(4):  # c and its three derivatives are periodic
        assert np.allclose(loop.derivatives(2 * math.pi - 1e-12)[k], loop.derivatives(0.0)[k], atol=1e-6)


def test_derivatives_match_finite_differences_and_are_continuous_across_knots(loop):
    h = 1e-6
    n = len(loop.waypoints)
    knots = [2 * math.pi * i / n for i in range(n)]
    for lam in [*np.random.default_rng(3).uniform(0, 2 * math.pi, 20), *(k + 1e-4 for k in knots)]:
        jet = loop.derivatives(lam)
        lo, hi = loop.derivatives(lam - h), loop.derivatives(lam + h)
        for k in range(3):
            fd = (np.array(hi[k]) - np.array(lo[k])) / (2 * h)
            assert np.allclose(fd, jet[k + 1], rtol=1e-5, atol=1e-6 * max(1.0, np.abs(jet[k + 1]).max())), (lam, k)
    for knot in knots:  # C^3: no jump of c''' at a knot (C^4 in fact: a quintic B-spline)
        lo, hi = loop.derivatives(knot - 1e-9), loop.derivatives(knot + 1e-9)
        assert np.allclose(lo[3], hi[3], atol=1e-5 * np.abs(hi[3]).max())


def test_behind_the_curve_interface_the_normal_frame_is_smooth_and_closed(loop):
    curve = ClosedCurve(loop, "loop")
    check_normal_frame(curve, 13, atol1=1e-5)
    # a tilted circle of radius 0.09 m: its length and curvature are close to the circle's
    assert curve.length == pytest.approx(2 * math.pi * 0.09, rel=2e-3)
    assert curve.max_curvature == pytest.approx(1 / 0.09, rel=0.05)
    p = curve.project(list(np.array(loop.waypoints[3]) + [0.0, 0.0, 0.003]))
    assert p.distance == pytest.approx(0.003, rel=0.05)


def _with(example: dict, robot: str, waypoints) -> dict:
    data = yaml.safe_load(yaml.safe_dump(example))
    data[robot]["curve"]["waypoints"] = waypoints
    return data


@pytest.mark.parametrize(
    ("robot", "waypoints", "key", "why"),
    [
        ("unicycle", [[0.1, 0.5], [0.0, 0.6], [-0.1, 0.5]], "unicycle.curve.waypoints", "at least 4 waypoints"),
        ("unicycle", [[0.1, 0.5], [0.0, 0.6], [-0.1, ".nan"], [0, 0.4]], "waypoints[2]", "finite"),
        ("unicycle", [[0.1, 0.5], [0.0, 0.6], [0.0, 0.6], [0, 0.4]], "waypoints[2]", "repeats waypoint 1"),
        ("manipulator", [[0.1, 0.5, 0.2], [0.0, 0.6], [-0.1, 0.5, 0.2], [0, 0.4, 0.2]], "waypoints[1]", "3 finite"),
    ],
)
def test_waypoints_are_checked_before_anything_moves(example, robot, waypoints, key, why):
    data = _with(example, robot, waypoints)
    if ".nan" in str(waypoints):
        data[robot]["curve"]["waypoints"][2][1] = float("nan")
    with pytest.raises(ConfigError, match=re.escape(why)) as err:
        parse_scenario(data)
    assert key in str(err.value)


def _figure_eight(cx: float, cy: float, r: float, n: int = 16) -> list[list[float]]:
    return [[cx + r * math.sin(2 * math.pi * k / n), cy + r * math.sin(4 * math.pi * k / n) / 2] for k in range(n)]


def test_a_crossing_path_a_tight_turn_and_the_arm_out_of_reach_name_the_waypoint(example, tmp_path):
    hairpin = [[0.12, 0.5], [0.1, 0.503], [0.0, 0.57], [-0.1, 0.5], [0.0, 0.43], [0.1, 0.497]]
    cases = [
        ("unicycle", _figure_eight(0.0, 0.5, 0.12), "crosses itself"),
        ("unicycle", hairpin, "crosses itself"),  # too few points for the tip: the spline loops around it
        # a spike to a far waypoint: the spline turns on a 3 mm radius there
        ("manipulator", [[0.14, 0.5, 0.25], [0.05, 0.59, 0.3], [-0.04, 0.5, 0.25], [0.05, 0.41, 2.0]], "too tightly"),
        # the example's loop lifted by 0.8 m (and the wrist's start with it)
        ("manipulator", [[x, y, z + 0.8] for x, y, z in example["manipulator"]["curve"]["waypoints"]], "reach"),
    ]
    for robot, wps, why in cases:
        data = _with(example, robot, wps)
        data["manipulator"]["initial"]["wrist"] = [0.134, 0.504, 0.246 + (0.8 if why == "reach" else 0.0)]
        path = tmp_path / "s.yaml"
        path.write_text(yaml.safe_dump(data))
        with pytest.raises(ConfigError) as err:
            load_scenario(path)
        text = str(err.value)
        assert f"{robot}.curve.waypoints[" in text and why in text, text
    # the rounded rectangle's corners (radius 0.04 m) are too tight for a 0.05 m tube: named at a corner
    rect = ClosedCurve(PeriodicSpline(tuple(tuple(p) for p in example["unicycle"]["curve"]["waypoints"])), "r")
    with pytest.raises(ConfigError, match="turns too tightly near waypoint") as err:
        check_spline_geometry(rect, "unicycle.curve", tube=0.05)
    corner = int(re.search(r"waypoints\[(\d+)\]", str(err.value)).group(1))
    assert corner in (1, 2, 3, 7, 8, 9, 11, 12, 13, 17, 18, 19), corner  # not on a straight side


def _figures(nominal: bool) -> dict:
    from spfp_core.runs.embedded import EmbeddedRun
    from spfp_core.runs.metrics import compute_metrics, trace_from_log

    sc = load_scenario(EXAMPLE)
    if nominal:
        sc = sc.with_options(uncertainty=Uncertainty())
    log = EmbeddedRun(sc).run()
    return compute_metrics(trace_from_log(log), sc, log.dist_a, log.dist_b)


def test_the_worked_example_meets_the_core_figures_on_its_own_paths():
    assert Path(EXAMPLE).is_file()
    with ProcessPoolExecutor(max_workers=2) as ex:
        results = list(ex.map(_figures, (True, False)))
    for m in results:
        failed = [c for c in m["checks"] if not c["pass"]]
        print(m["plant"], {c["name"]: c["value"] for c in m["checks"]})
        assert not failed, (m["plant"], failed)
