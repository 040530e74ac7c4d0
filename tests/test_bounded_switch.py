"""A constraint switched on near a critical point of G (dG = 0): the bounded tangential commands
(sync.tangential.bound_commands, our addition) keep both robots on their paths (docs/architecture.md, "What
the paper leaves open"). Found by CI: the arbitrary-switch test's switch to (16) landed at t = 12.76 s, where (19)
asks for hundreds of m/s^2."""

from __future__ import annotations

import dataclasses
import math
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from spfp_core.errors import ConfigError
from spfp_core.runs.embedded import EmbeddedRun
from spfp_core.runs.scenario import Uncertainty, load_scenario, parse_scenario
from spfp_core.sync.constraints import Periodic
from spfp_core.sync.tangential import (
    SyncGains,
    SyncOutput,
    VelocityProfile,
    bound_commands,
    position_sync,
    tangential_commands,
)

LA, LB = 0.41386, 0.82809
SWITCH = 12.775  # [s] a switch from (17) to (16) here finds the team next to a critical point of (16)


def _switched(paper, max_accel: float, at: float = SWITCH, after: float = 8.0):  # noqa: ANN001, ANN202
    gains = dataclasses.replace(paper.sync_gains, max_accel=max_accel)
    return paper.with_options(
        uncertainty=Uncertainty(), sync_gains=gains, schedule=((0.0, "line"), (at, "periodic")), duration=at + after
    )  # fmt: skip


def test_near_a_critical_point_the_commands_are_scaled_to_the_bound_keeping_their_direction():
    c = Periodic(LA, LB, 0.05, 0.3)
    # a point where G = sin(arg) is close to 1, so |dG| is small: arg = pi/2 - 0.01
    a = 0.1
    f = 0.05 * np.cos(2 * np.pi / LA * a + 0.3)
    b = f + (np.pi / 2 - 0.01) * LB / (2 * np.pi)
    eta_a, eta_b = (a, 0.05), (b, 0.05)
    raw = position_sync(c, eta_a, eta_b, 0.05, 0.0, SyncGains())
    assert max(abs(raw.va), abs(raw.vb)) > 10.0, raw  # what (19) asks for there
    so = tangential_commands(c, eta_a, eta_b, 0.0, VelocityProfile(0.05, 0.0, 10.0), SyncGains(max_accel=2.0))
    assert max(abs(so.va), abs(so.vb)) == pytest.approx(2.0, rel=1e-12)
    assert so.scale < 1.0 and so.va / so.vb == pytest.approx(raw.va / raw.vb, rel=1e-12)
    assert (so.g, so.e1, so.e2, so.e_v) == (raw.g, raw.e1, raw.e2, raw.e_v)
    # a non-finite pair is passed on as it is (the controllers refuse to publish it)
    unbounded = SyncOutput(math.inf, raw.vb, raw.g, raw.e1, raw.e2, raw.e_v, raw.v_ref, raw.grad_norm)
    inf = bound_commands(unbounded, 2.0)
    assert inf.va == math.inf and inf.vb == raw.vb and inf.scale == 1.0
    # away from it the bound does nothing
    calm = tangential_commands(c, (a, 0.05), (f, 0.05), 0.0, VelocityProfile(0.05, 0.0, 10.0), SyncGains())
    assert calm.scale == 1.0 and calm == position_sync(c, (a, 0.05), (f, 0.05), 0.05, 0.0, SyncGains())


def test_without_the_bound_a_switch_near_a_critical_point_throws_the_arm_off_its_path(paper):
    """(19) asks for hundreds of m/s^2; the plant clips the inputs to the actuators' limits (as the plant node
    does), the transversal loop is no longer exact and the arm leaves its path by millimetres."""
    log = EmbeddedRun(_switched(paper, max_accel=1e12)).run()
    after = log.t >= SWITCH
    assert np.max(np.abs(log.u[after, 0])) > 100.0 and np.max(np.abs(log.tau[after])) > 1000.0
    assert np.max(log.dist_b[after]) > 1e-3, np.max(log.dist_b[after])


@pytest.mark.parametrize("at", [12.765, SWITCH, 12.78])
def test_with_the_bound_both_robots_stay_on_their_paths_and_the_team_converges(paper, at):
    sc = _switched(paper, max_accel=paper.sync_gains.max_accel, at=at)
    log = EmbeddedRun(sc).run()
    after = log.t >= at
    assert np.max(log.dist_a[after]) < 1e-4 and np.max(log.dist_b[after]) < 1e-4, (
        np.max(log.dist_a[after]), np.max(log.dist_b[after])
    )  # fmt: skip
    # within what the plant node applies unclipped: |u1| <= 2 m/s^2, the URDF's effort limits
    assert np.max(np.abs(log.u[after, 0])) <= 2.0 + 1e-12
    limit = np.array([60.0, 60.0, 40.0, 20.0])
    assert np.max(np.abs(log.tau[after]) / limit) < 0.5
    g = np.abs(log.sync[:, 0])
    assert np.max(g[log.t > at + 6.0]) < 1e-3, np.max(g[log.t > at + 6.0])


def _nominal_paper_run(max_accel: float | None) -> np.ndarray:
    """The nominal paper run's log (with the scenario's bound, or `max_accel`), in a worker process."""
    from conftest import paper_scenario_path

    sc = load_scenario(paper_scenario_path()).with_options(uncertainty=Uncertainty())
    if max_accel is not None:
        sc = sc.with_options(sync_gains=dataclasses.replace(sc.sync_gains, max_accel=max_accel))
    return EmbeddedRun(sc).run().data


def test_the_bound_never_acts_on_the_paper_scenario():
    """The paper's run asks for at most 0.26 m/s^2: bounded or not, the same run to the bit (the two runs
    side by side on this host's two cores)."""
    with ProcessPoolExecutor(max_workers=2) as ex:
        bounded, free = ex.map(_nominal_paper_run, [None, 1e12])
    assert np.array_equal(bounded, free)


def test_a_bound_that_is_not_positive_is_refused(paper):
    import yaml
    from conftest import paper_scenario_path

    data = yaml.safe_load(paper_scenario_path().read_text())
    data["sync_gains"]["max_accel"] = 0.0
    with pytest.raises(ConfigError, match="max_accel"):
        parse_scenario(data)
