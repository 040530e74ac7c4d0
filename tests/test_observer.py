"""Issue 6, beyond the paper: the arm's disturbance observer removes the model-uncertainty residual.

The paper scenario (50 s, 1 kHz) on the same arm, with the observer at its default bandwidth: the nominal
plant, the two worst corners of the uncertainty box and five seeded draws. The uncertain runs must stay
within 1.5x of the nominal run's |e_v|, |G2| on [15, 25) and |G3| / r^2 on [40, 50], below the issue's
absolute figures, and keep the arm on its path. The paper's controller stays the default
(test_embedded.py checks its figures). Unit checks of the observer itself come first."""

from __future__ import annotations

import subprocess
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace

import numpy as np
import pytest
import yaml
from conftest import paper_scenario_path

from spfp_core.errors import ConfigError
from spfp_core.robots.arm.control import ArmController, ArmGains
from spfp_core.robots.arm.disturbance_observer import DEFAULT_BANDWIDTH, DisturbanceObserver
from spfp_core.robots.arm.plant import ArmPlant
from spfp_core.runs.embedded import EmbeddedRun
from spfp_core.runs.metrics import compute_metrics
from spfp_core.runs.scenario import Uncertainty, load_scenario

pytestmark = pytest.mark.ros

DT = 1e-3
DT_NS = 1_000_000


def _drive(arm, obs, steps, disturbance, rng):
    """The nominal plant under random torques plus `disturbance` the observer is not told of."""
    plant = ArmPlant(arm, np.array([1.29, -0.99, 1.5, -0.51]), np.zeros(4))
    tau0 = np.array([0.0, 3.0, 1.5, 0.2])  # about the gravity torques, so the arm moves but does not fall
    out = []
    for k in range(steps):
        obs.update(k * DT_NS, plant.q, plant.v, None)
        tau = tau0 + rng.normal(0.0, 0.05, 4)
        obs.commanded(tau)
        plant.step(tau + disturbance, DT, 2)
        out.append(obs.d_hat.copy())
    return np.array(out)


def test_the_observer_sees_no_disturbance_on_the_nominal_plant(arm, rng):
    d = _drive(arm, DisturbanceObserver(arm, DEFAULT_BANDWIDTH, DT), 300, np.zeros(4), rng)
    assert np.max(np.abs(d)) < 1e-4  # N m; the torques are ~3 N m


def test_the_observer_converges_to_a_constant_torque_disturbance(arm, rng):
    dist = np.array([0.05, -0.08, 0.03, 0.01])
    d = _drive(arm, DisturbanceObserver(arm, DEFAULT_BANDWIDTH, DT), 200, dist, rng)
    # first order at 100 rad/s: 63 % after 10 ms, > 99.99 % after 100 ms
    assert np.allclose(d[10], 0.63 * dist, rtol=0.1, atol=2e-3)
    assert np.allclose(d[-1], dist, rtol=1e-3, atol=1e-4)


def test_a_gap_keeps_the_estimate_and_time_going_back_resets_it(arm, rng):
    dist = np.array([0.05, -0.08, 0.03, 0.01])
    obs = DisturbanceObserver(arm, DEFAULT_BANDWIDTH, DT)
    _drive(arm, obs, 100, dist, rng)  # d_hat is now most of dist
    learnt = obs.d_hat.copy()
    assert np.allclose(learnt, dist, rtol=0.01, atol=1e-3)
    q, v = np.array([1.29, -0.99, 1.5, -0.51]), np.zeros(4)
    obs.update(200 * DT_NS, q, v, None)  # 100 periods after the last state: no measurement across the gap
    obs.update(201 * DT_NS, q, v + 1.0, np.full(4, np.nan))  # a non-finite applied torque is not used
    assert obs.restarts == 1 and np.all(obs.d_hat == learnt)
    obs.update(0, q, v, None)  # time went back: a restarted plant
    assert obs.restarts == 2 and np.all(obs.d_hat == 0.0)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), 2000.0])
def test_a_bad_bandwidth_is_refused_with_its_name(arm, curve_b, bad):
    with pytest.raises(ConfigError, match="observer_bandwidth"):
        DisturbanceObserver(arm, bad, DT)
    if bad != 0.0:  # 0 in the gains: the paper's controller
        with pytest.raises(ConfigError, match="observer_bandwidth"):
            ArmController(arm, curve_b, replace(ArmGains(), observer_bandwidth=bad), DT)


def _figures(case):
    """One full paper run with the observer on and the paper's law held (the residual of the nominal plant is
    then the hold's, which the uncertain plant's is compared with): (e_v [m/s], |G2|, |G3| / r^2, arm
    distance [m])."""
    sc = load_scenario(paper_scenario_path()).with_options(discretization="hold")
    sc = sc.with_options(arm_gains=replace(sc.arm_gains, observer_bandwidth=DEFAULT_BANDWIDTH))
    sc = sc.with_options(uncertainty=Uncertainty(0.01, 0.01, 0.005, case) if isinstance(case, int) else Uncertainty())
    run = EmbeddedRun(sc)
    if isinstance(case, tuple):  # a corner of the box: every parameter at its edge
        ms, ads = case
        arm = run.ac.arm.perturbed(np.full(4, 1 + 0.01 * ads), np.full(4, 1 + 0.01 * ads), np.full(4, 1 + 0.005 * ms))
        run.arm_plant = ArmPlant(arm, run.arm_plant.q, run.arm_plant.v)
    log = run.run()
    from test_embedded import _trace

    m = compute_metrics(_trace(log), sc, log.dist_a, log.dist_b)
    return (
        max(m["e_v_max_mps"].values()),
        next(iter(m["g_max"].values())),
        m["g_late_over_r2"],
        max(m["distance_to_path_max_m"]["manipulator"].values()),
    )


@pytest.fixture(scope="module")
def observer_runs():
    cases = ["nominal", (1, -1), (-1, 1), 1, 2, 3, 4, 5]
    with ProcessPoolExecutor(max_workers=2) as ex:
        return dict(zip(map(str, cases), ex.map(_figures, cases), strict=True))


def test_with_the_observer_the_uncertainty_no_longer_shows(observer_runs):
    nominal = observer_runs.pop("nominal")
    print({k: [f"{x:.3g}" for x in v] for k, v in observer_runs.items()}, "nominal", nominal)
    assert nominal[0] <= 0.25e-3 and nominal[1] <= 1e-3 and nominal[2] <= 5e-3  # the nominal limits still hold
    for case, (ev, g2, g3, dist) in observer_runs.items():
        assert ev <= 1.5 * nominal[0] and g2 <= 1.5 * nominal[1] and g3 <= 1.5 * nominal[2], (case, ev, g2, g3)
        assert ev <= 0.2e-3 and g2 <= 1.5e-3 and g3 <= 3e-3, case
        assert dist <= 5e-5, (case, dist)  # path invariance: within the nominal plant's 0.05 mm


def test_lockstep_with_the_observer_equals_the_embedded_run(tmp_path):
    data = yaml.safe_load(paper_scenario_path().read_text())
    data.update(duration=2.0)
    sc_path = tmp_path / "scenario.yaml"
    sc_path.write_text(yaml.safe_dump(data))
    res = subprocess.run(
        [sys.executable, "-m", "spfp_bringup.cli", "launch", "--scenario", str(sc_path), "--seed", "4",
         "--observer", "--record", str(tmp_path / "bag")],
        capture_output=True, text=True, timeout=240,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    from spfp_bags.bag_read import read_trace

    tr = read_trace(tmp_path / "bag")
    sc = load_scenario(sc_path).with_options(uncertainty=Uncertainty(0.01, 0.01, 0.005, 4))
    log = EmbeddedRun(sc.with_options(arm_gains=replace(sc.arm_gains, observer_bandwidth=DEFAULT_BANDWIDTH))).run()
    paper = EmbeddedRun(sc).run()
    assert len(tr.joint_t) == len(log.t) == 2001
    assert np.max(np.abs(tr.joint_q - log.q)) <= 1e-9
    assert np.max(np.abs(tr.cmd_b - log.tau)) <= 1e-9
    assert np.max(np.abs(log.tau - paper.tau)) > 1e-3  # and the observer did act
