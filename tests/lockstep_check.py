"""A lockstep run's bag against the embedded run of the same scenario (nominal plant): the same steps, the
scheduled switch at the same step, every state and |G| equal to 1e-9."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from spfp_bags.bag_read import read_trace

from spfp_core.runs.embedded import EmbeddedRun
from spfp_core.runs.scenario import Uncertainty, load_scenario


def assert_lockstep_equals_embedded(bag: Path, scenario: Path, switch: tuple[int, str], why: str = "") -> None:
    """`switch`: the step at which the status first shows the scheduled constraint, and its name."""
    tr = read_trace(bag)
    log = EmbeddedRun(load_scenario(scenario).with_options(uncertainty=Uncertainty())).run()
    steps = len(log.t)
    assert len(tr.odom_t) == len(tr.joint_t) == steps, (len(tr.odom_t), len(tr.joint_t), steps)
    assert len(tr.status_g) == steps, "the last step's status is in the bag (the plant ends once it is answered)"
    step, name = switch
    assert [c == name for c in tr.status_constraint].index(True) == step, why
    assert np.allclose(tr.odom_t, log.t, atol=1e-12)
    assert np.max(np.abs(tr.odom[:, :2] - log.x[:, :2])) <= 1e-9
    assert np.max(np.abs(tr.odom[:, 3] - log.x[:, 3])) <= 1e-9
    assert np.max(np.abs(tr.joint_q - log.q)) <= 1e-9
    assert np.max(np.abs(tr.status_g - log.sync[:, 0])) <= 1e-9
