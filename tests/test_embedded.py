"""The embedded simulator on a short run, and the paper scenario's acceptance figures (issue 2).

The full runs (50 s of the paper scenario, several plants) take about a minute on two cores; they are the
acceptance tests of the issue and run in CI."""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from spfp_core.robots.arm.plant import ArmPlant
from spfp_core.robots.unicycle.control import MODE_STARTUP
from spfp_core.runs.embedded import EmbeddedRun
from spfp_core.runs.metrics import LIMITS, Trace, compute_metrics, trace_from_log
from spfp_core.runs.scenario import Uncertainty, load_scenario


def _trace(log) -> Trace:
    return trace_from_log(log)


def _run(args):
    """One full paper run in a worker process; returns its metrics (distances from the controllers).

    corner = (mass sign, armature-and-damping sign) puts every parameter at the edge of the paper's
    box (+-0.5 % masses, +-1 % armature and damping) instead of drawing it."""
    path, nominal, seed, rate, corner, *how = args
    sc = load_scenario(path).with_options(**({"discretization": how[0]} if how else {}))
    sc = sc.with_options(uncertainty=Uncertainty() if nominal else Uncertainty(0.01, 0.01, 0.005, seed))
    if rate:
        sc = sc.with_options(control_rate=rate, record_rate=rate)
    run = EmbeddedRun(sc)
    if corner is not None:
        ms, ads = corner
        arm = run.ac.arm.perturbed(np.full(4, 1 + 0.01 * ads), np.full(4, 1 + 0.01 * ads), np.full(4, 1 + 0.005 * ms))
        run.arm_plant = ArmPlant(arm, run.arm_plant.q, run.arm_plant.v)
    log = run.run()
    m = compute_metrics(_trace(log), sc, log.dist_a, log.dist_b)
    m["corner"] = corner
    return m


def test_short_run_starts_at_rest_off_both_paths_and_gets_onto_them(paper):
    sc = paper.with_options(duration=6.0)
    log = EmbeddedRun(sc).run()
    assert log.x[0, 3] == 0.0 and np.all(log.qdot[0] == 0.0)
    assert log.dist_a[0] > 0.015 and log.dist_b[0] > 0.005
    assert log.mode_a[0] == MODE_STARTUP and log.mode_a[-1] != MODE_STARTUP
    assert log.dist_a[-1] < 1e-4 and log.dist_b[-1] < 1e-4
    assert np.all(np.isfinite(log.tau)) and np.all(np.isfinite(log.u))


@pytest.fixture(scope="module")
def paper_runs():
    from conftest import paper_scenario_path

    p = str(paper_scenario_path())
    jobs = [(p, True, 0, None, None), (p, True, 0, None, None, "hold"), (p, True, 0, 500.0, None, "hold")]
    jobs += [(p, False, s, None, None) for s in (1, 2, 3, 4, 5)]
    jobs += [(p, False, 0, None, c) for c in ((1, -1), (-1, 1))]
    with ProcessPoolExecutor(max_workers=2) as ex:
        res = list(ex.map(_run, jobs))
    return {"nominal": res[0], "hold": res[1], "hold_500hz": res[2], "seeds": res[3:8], "corners": res[8:]}


@pytest.mark.parametrize("law", ["nominal", "hold"])
def test_nominal_plant_meets_the_issue_figures(paper_runs, law):
    """With the default discretization (extrapolate) and with the paper's law held."""
    m = paper_runs[law]
    failed = [c for c in m["checks"] if not c["pass"]]
    assert not failed, failed
    assert m["unicycle"]["singular_region_steps"] > 0
    assert m["unicycle"]["distance_max_in_singular_region_m"] < LIMITS["nominal"]["distance"]


def test_halving_the_control_period_halves_each_residual_of_the_paper_law_held(paper_runs):
    fine, coarse = paper_runs["hold"], paper_runs["hold_500hz"]
    pairs = []
    for robot in ("unicycle", "manipulator"):
        for w in fine["distance_to_path_max_m"][robot]:
            pairs.append((fine["distance_to_path_max_m"][robot][w], coarse["distance_to_path_max_m"][robot][w]))
    for w in fine["g_max"]:
        pairs.append((fine["g_max"][w], coarse["g_max"][w]))
    for w in fine["e_v_max_mps"]:
        pairs.append((fine["e_v_max_mps"][w], coarse["e_v_max_mps"][w]))
    ratios = [f / c for f, c in pairs]
    assert all(0.35 < r < 0.65 for r in ratios), ratios


def test_uncertain_plant_meets_the_issue_figures_for_five_seeds(paper_runs):
    for m in paper_runs["seeds"]:
        failed = [c for c in m["checks"] if not c["pass"]]
        assert not failed, (m["seed"], failed)
        assert m["plant"] == "uncertain"
    assert len({m["g_max"]["[15, 25)"] for m in paper_runs["seeds"]}) == 5  # five different draws


def test_uncertain_plant_meets_the_figures_at_the_worst_corners_of_the_uncertainty_box(paper_runs):
    """All masses +0.5 % (resp. -0.5 %), armature and damping -1 % (resp. +1 %): the gravity error is
    largest there (a scan of sign patterns found these the worst), so every draw in the box passes."""
    for m in paper_runs["corners"]:
        failed = [c for c in m["checks"] if not c["pass"]]
        assert not failed, (m["corner"], failed)


def test_switches_scheduled_closer_than_the_request_lead_each_take_effect_at_their_step():
    """The schedule is requested of the arm ahead of each switch (1 s, as the launcher); a member holds one
    pending switch, so the next is requested only once the previous one has taken effect."""
    from conftest import paper_scenario_path

    sc = load_scenario(paper_scenario_path()).with_options(
        duration=1.2, schedule=((0.0, "line"), (0.4, "circle"), (0.9, "periodic"))
    )
    log = EmbeddedRun(sc).run()
    names = [log.constraint_names[i] for i in log.constraint]
    switches = [(k, names[k]) for k in range(1, len(names)) if names[k] != names[k - 1]]
    assert switches == [(400, "circle"), (900, "periodic")]
