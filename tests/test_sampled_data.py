"""The sampled-data law (scenario `discretization: midpoint`, docs/sampled-data.md) on the paper's scenario,
nominal plant, embedded: every residual falls with h^2 (500 Hz -> 1 kHz: at most 0.3 of it; the paper's hold:
about 0.5, test_embedded), at 100 Hz it meets the hold law's 1 kHz figures of issue 17, at 50 Hz the nominal
acceptance limits; and the scenario key is checked."""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from spfp_core.embedded import EmbeddedRun
from spfp_core.errors import ConfigError
from spfp_core.metrics import compute_metrics, trace_from_log
from spfp_core.scenario import Uncertainty, load_scenario, parse_scenario

# issue 17: the hold law's nominal figures at 1 kHz, which the sampled-data law must reach at 100 Hz
HOLD_1KHZ = {"distance": 6e-6, "g_before": 6e-5, "g_late_r2": 1.1e-4, "e_v": 4.5e-5}


def _run(args: tuple[str, float, str]) -> dict:
    path, rate, discretization = args
    sc = load_scenario(path).with_options(
        uncertainty=Uncertainty(), control_rate=rate, record_rate=rate, discretization=discretization
    )
    log = EmbeddedRun(sc).run()
    return compute_metrics(trace_from_log(log), sc, log.dist_a, log.dist_b)


def _figures(m: dict) -> dict[str, float]:
    """Every residual of the paper's windows, by name."""
    out = {}
    for robot, windows in m["distance_to_path_max_m"].items():
        out |= {f"{robot} distance {w}": v for w, v in windows.items()}
    out |= {f"|G| {w}": v for w, v in m["g_max"].items()}
    out |= {f"|e_v| {w}": v for w, v in m["e_v_max_mps"].items()}
    return out


@pytest.fixture(scope="module")
def runs():
    from conftest import paper_scenario_path

    p = str(paper_scenario_path())
    jobs = [(p, 500.0, "midpoint"), (p, 1000.0, "midpoint"), (p, 100.0, "midpoint"), (p, 50.0, "midpoint")]
    with ProcessPoolExecutor(max_workers=2) as ex:
        res = list(ex.map(_run, jobs))
    return dict(zip(("500", "1000", "100", "50"), res, strict=True))


def test_every_residual_falls_with_the_square_of_the_period(runs):
    coarse, fine = _figures(runs["500"]), _figures(runs["1000"])
    assert len(fine) == 10
    ratios = {name: fine[name] / coarse[name] for name in fine}
    assert all(0.15 < r <= 0.3 for r in ratios.values()), ratios
    assert runs["1000"]["passed"] is True


def test_at_100_hz_it_meets_the_hold_laws_1_khz_figures(runs):
    m = runs["100"]
    worst = {
        "distance": max(max(w.values()) for w in m["distance_to_path_max_m"].values()),
        "g_before": m["g_max"]["[15, 25)"],
        "g_late_r2": m["g_late_over_r2"],
        "e_v": max(m["e_v_max_mps"].values()),
    }
    over = {k: (v, HOLD_1KHZ[k]) for k, v in worst.items() if not v <= HOLD_1KHZ[k]}
    assert not over, over
    assert m["passed"] is True


def test_at_50_hz_it_meets_the_nominal_acceptance_limits(runs):
    m = runs["50"]
    failed = [c for c in m["checks"] if c["pass"] is not True]
    assert not failed, failed
    assert m["control_rate_hz"] == 50.0


def test_the_scenario_names_a_discretization_it_does_not_know(paper):
    import yaml
    from conftest import paper_scenario_path

    data = yaml.safe_load(paper_scenario_path().read_text())
    assert paper.discretization == "hold"  # the paper's law stays the default
    data["discretization"] = "euler"
    with pytest.raises(ConfigError) as err:
        parse_scenario(data)
    assert err.value.field == "discretization" and "hold, midpoint" in str(err.value)


def test_realtime_at_100_hz_with_a_late_teammate_keeps_the_embedded_synchronization():
    """Realtime in simulated time, every message 1 ms late: each member commands its step with the
    teammate's path state of the step before, carried to its own stamp on (15) with the acceleration the law
    gave it. e_v on [15, 25) stays at the embedded run's 1.5e-7 m/s (a teammate carried at its speed alone
    left 2.6e-5 m/s there in a realtime run over DDS at 100 Hz)."""
    from team_runs import run, scenario

    from spfp_core.team.transport import LinkModel, Transport

    sc = scenario(25.0, 100.0).with_options(discretization="midpoint")
    rec = run(sc, "realtime", transport=Transport(LinkModel(delay=0.001)))
    st = rec.status_array(1)
    window = (st[:, 1] >= 15.0) & (st[:, 1] < 25.0)
    assert window.sum() > 900 and set(st[window, 2]) == {0}  # synchronized throughout
    assert np.max(np.abs(st[window, 4])) < 5e-6, np.max(np.abs(st[window, 4]))
    assert np.max(np.abs(st[window, 3])) < 2e-5
