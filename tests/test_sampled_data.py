"""The sampled-data laws (scenario `discretization: midpoint` and `extrapolate`, docs/sampled-data.md) on the
paper's scenario, nominal plant, embedded: every residual falls with h^2 (500 Hz -> 1 kHz -> 2 kHz: at most 0.3;
the paper's hold: about 0.5, test_embedded), at 100 Hz they meet the hold law's 1 kHz figures of issue 17, at
50 Hz the nominal acceptance limits; the prediction covers a command latency; the scenario key is checked."""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np
import pytest

from spfp_core.errors import ConfigError
from spfp_core.runs.embedded import EmbeddedRun
from spfp_core.runs.metrics import compute_metrics, trace_from_log
from spfp_core.runs.scenario import Uncertainty, load_scenario, parse_scenario
from spfp_core.team.robots import PathValues, Robot
from spfp_core.team.session import MemberSession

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


@pytest.fixture(scope="module", params=["midpoint", "extrapolate"])
def runs(request):
    from conftest import paper_scenario_path

    p, how = str(paper_scenario_path()), request.param
    jobs = [(p, 2000.0, how), (p, 500.0, how), (p, 1000.0, how), (p, 100.0, how), (p, 50.0, how)]
    with ProcessPoolExecutor(max_workers=2) as ex:
        res = list(ex.map(_run, jobs))
    return dict(zip(("2000", "500", "1000", "100", "50"), res, strict=True))


@pytest.mark.parametrize("rates", [("500", "1000"), ("1000", "2000")])
def test_every_residual_falls_with_the_square_of_the_period(runs, rates):
    coarse, fine = _figures(runs[rates[0]]), _figures(runs[rates[1]])
    assert len(fine) == 10
    ratios = {name: fine[name] / coarse[name] for name in fine}
    assert all(0.15 < r <= 0.3 for r in ratios.values()), ratios
    assert runs[rates[1]]["passed"] is True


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
    assert paper.discretization == "extrapolate"  # the default: every figure of the paper's hold, at h^2
    data["discretization"] = "euler"
    with pytest.raises(ConfigError) as err:
        parse_scenario(data)
    assert err.value.field == "discretization" and "hold, midpoint, extrapolate" in str(err.value)
    from spfp_bringup.cli import build_parser  # its choices are typed out (the CLI starts without numpy)
    from spfp_core.team.session import DISCRETIZATIONS

    for command in ("demo", "launch", "sweep"):
        for how in DISCRETIZATIONS:
            assert build_parser().parse_args([command, "--discretization", how]).discretization == how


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


def test_extrapolation_starts_again_after_a_gap_a_switch_and_a_restart():
    """`extrapolate`: the factor a member extrapolates its commands by is ahead (half a period plus the
    command latency) over the time since its last command; 0 (the sample's command, held) on the first step,
    after a gap of more than two periods, at a switch of the constraint and after a restarted plant."""
    from spfp_core.runs.scenario import default_scenario_path
    from spfp_core.team.pair import arm_member, config_of, pair_settings, unicycle_member
    from spfp_core.team.plant import build_plants
    from spfp_core.team.robots import ArmState

    sc = load_scenario(default_scenario_path())
    dt = int(round(1e9 / sc.control_rate))
    settings = {i: pair_settings(sc, "lockstep", i, discretization="extrapolate") for i in (0, 1)}
    a, arm_session = unicycle_member(sc, settings[0]), arm_member(sc, settings[1])
    factors: list[float] = []
    b = MemberSession(
        Recording(arm_session.robot, factors), arm_session.law, settings[1].with_latency(0.5 / sc.control_rate),
        arm_session.active, {0: arm_session.mates[0].path_length},
    )  # fmt: skip
    assert b.s.ahead == pytest.approx(1.0 / sc.control_rate)  # half a period plus the latency of half a period
    b.request(config_of(sc, "circle"), switch_time=6 * dt * 1e-9)
    _, plant, _ = build_plants(sc)
    arm = ArmState(plant.q, plant.v)
    steps = (0, 1, 2, 4, 5, 6, 7, 10, 11, 1100, 1101, 0, 1)  # gaps of 2, 3 periods, 1 s; a restart from 0
    for k in steps:
        oa, ob = a.on_plant_state(k * dt, sc.unicycle_initial, 0.0), b.on_plant_state(k * dt, arm, 0.0)
        a.on_teammate(1, ob.path.state, ob.path.config, 0.0)
        b.on_teammate(0, oa.path.state, oa.path.config, 0.0)
    assert b.active.name == "circle"
    assert factors == pytest.approx([0.0, 1.0, 1.0, 0.5, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0])
    assert arm_session.robot.ctrl.last_torque is not None


class Recording(Robot):
    """A robot that is `robot`, noting the factor of every extrapolated command."""

    def __init__(self, robot: Robot, factors: list[float]) -> None:
        self.robot, self.factors, self.index, self.length = robot, factors, robot.index, robot.length

    def observe(self, state: Any) -> Any:
        return self.robot.observe(state)

    def path_values(self, obs: Any) -> PathValues:
        return self.robot.path_values(obs)

    def own_eta(self, obs: Any) -> tuple[float, float]:
        return self.robot.own_eta(obs)

    def command_extrapolated(self, obs: Any, v_par: float, stamp_ns: int, factor: float) -> Any:
        self.factors.append(factor)
        return self.robot.command_extrapolated(obs, v_par, stamp_ns, factor)

    def reset(self) -> None:
        self.robot.reset()


def test_the_command_latency_is_checked_and_a_refused_one_changes_nothing():
    from spfp_core.runs.scenario import default_scenario_path
    from spfp_core.team.pair import pair_settings, unicycle_member

    sc = load_scenario(default_scenario_path())
    s = unicycle_member(sc, pair_settings(sc, "realtime", 0, discretization="midpoint", command_latency=0.002))
    assert s.s.ahead == pytest.approx(0.0025) and s.s.latency == 0.002
    for bad in (-0.001, float("nan"), 0.011, True, "1"):
        with pytest.raises(ConfigError) as err:
            s.set_latency(bad)
        assert err.value.field == "command_latency", bad
    assert s.s.latency == 0.002 and s.s.ahead == pytest.approx(0.0025)
    s.set_latency(0.0)
    assert s.s.ahead == pytest.approx(0.0005)
    hold = pair_settings(sc, "lockstep", 0, discretization="hold", command_latency=0.003)
    assert hold.ahead == pytest.approx(0.003)  # the paper's law, evaluated where its command is applied


@pytest.mark.parametrize("discretization", ["midpoint", "extrapolate"])
def test_a_command_latency_measured_by_the_plant_is_covered_by_the_prediction(discretization):
    """Realtime at 100 Hz in simulated time, every command 12 ms on its way: the plant applies each one a
    period after the state it was made from, and says so (command age). Told that latency
    (command_latency), the members make their commands for the moment they are applied: e_v and |G| on
    [15, 25) fall by more than 10x, and both robots stay closer to their paths."""
    from team_runs import Recorder, scenario

    from spfp_core.team.pair import pair_simulator
    from spfp_core.team.transport import LinkModel, Transport

    sc = scenario(25.0, 100.0).with_options(discretization=discretization)
    late = LinkModel(delay=0.012)
    figures, ages = [], []
    for latency in (0.0, 0.01):
        rec = Recorder()
        sim = pair_simulator(
            sc, "realtime", transport=Transport(links={(0, "plant"): late, (1, "plant"): late}), listener=rec,
            command_latency=latency,
        )  # fmt: skip
        sim.run()
        ages.append([sim.plant.command_age_values(r) for r in (0, 1)])
        st, t = rec.status_array(1), rec.t()
        w, ws = (st[:, 1] >= 15.0) & (st[:, 1] < 25.0), (t >= 15.0) & (t < 25.0)
        assert w.sum() > 900 and set(st[w, 2]) == {0}
        da, db = rec.distances(sc)
        figures.append([np.max(np.abs(st[w, 4])), np.max(np.abs(st[w, 3])), da[ws].max(), db[ws].max()])
    for age in ages[0]:
        assert age["command_age_max [s]"] == pytest.approx(0.01) and 0.0099 < age["command_age_mean [s]"] <= 0.01
    (ev0, g0, da0, db0), (ev1, g1, da1, db1) = figures
    assert ev1 < 0.1 * ev0 and g1 < 0.1 * g0, figures
    assert da1 < da0 and db1 < 0.5 * db0 and ev1 < 1e-5, figures
