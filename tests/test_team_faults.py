"""The Faults table of docs/faults.md in simulated time: the pair's sessions and the plant session in one process
(team.TeamSimulator), faults scheduled on its clock, the network through the transport's seeded models.
Deterministic: nothing here depends on the host's speed. Realtime at 200 Hz unless said, nominal plant."""

from __future__ import annotations

import numpy as np
import pytest
from team_runs import run, scenario

from spfp_core.runs.embedded import EmbeddedRun
from spfp_core.team.messages import TEAM_PEER_LOST, TEAM_SYNCHRONIZED
from spfp_core.team.simulator import Fault
from spfp_core.team.transport import LinkModel, Transport


def path_links(model: LinkModel) -> dict:
    """The model on the links of the path states between the members (the plant's links stay ideal)."""
    return {(0, 1): model, (1, 0): model}


def test_a_killed_arm_controller_leaves_the_unicycle_on_its_path_and_the_arm_held():
    sc = scenario(14.0)
    rec = run(sc, faults=(Fault(5.17, "kill", 1), Fault(8.9, "restart", 1)))
    t = rec.t()
    da, db = rec.distances(sc)
    assert np.max(da[t > 4.0]) < 1e-3  # the unicycle: the tail of its start-up (0.56 mm), nothing from the fault
    held = (t > 5.17) & (t < 8.9)
    q = rec.joints()
    assert np.max(np.abs(q[held] - q[held][0])) < 0.01  # held: the joints barely move
    assert np.max(db[held]) < 5e-3 and np.max(db[t > 1.0]) < 5e-3
    speed = rec.unicycle()[:, 3]
    at = np.searchsorted(t, 7.17)
    assert 0.009 < speed[at] < 0.015  # 2 s into the fault: creeping at degraded_speed 0.01 m/s
    assert rec.lines(0, "peer lost") and rec.lines("plant", "no command for the manipulator")
    lost_at = rec.lines(0, "peer lost")[0]
    assert 5.17 < lost_at <= 5.17 + 0.05 + 0.01  # within peer_timeout (the QoS deadline)
    st = rec.status_array(1)
    back = st[st[:, 1] > 8.9 + 4.0]
    assert len(back) and np.all(back[:, 2] == TEAM_SYNCHRONIZED) and np.max(np.abs(back[:, 3])) < 1e-3


def test_a_killed_unicycle_controller_brakes_the_unicycle_and_slows_the_arm_on_its_path():
    sc = scenario(14.0)
    rec = run(sc, faults=(Fault(4.17, "kill", 0), Fault(8.75, "restart", 0)))
    t = rec.t()
    _, db = rec.distances(sc)
    assert np.max(db[t > 1.0]) < 1e-4  # the arm stays on its path throughout
    arm_speed = np.array([p.eta2 for _, p in rec.paths[1]])
    arm_t = np.array([p.stamp_ns * 1e-9 for _, p in rec.paths[1]])
    slowing = np.abs(arm_speed[(arm_t > 5.0) & (arm_t < 8.75)])
    assert np.all(np.diff(slowing) <= 0.0) and slowing[-1] < 1e-3  # to rest at degraded_gain 1/s
    speed = rec.unicycle()[:, 3]
    assert abs(speed[np.searchsorted(t, 8.7)]) < 1e-3  # braked to rest
    st = rec.status_array(1)
    assert np.all(st[(st[:, 1] > 4.3) & (st[:, 1] < 8.75), 2] == TEAM_PEER_LOST)
    assert np.all(st[st[:, 1] > 9.5, 2] == TEAM_SYNCHRONIZED)
    assert rec.commands[0][-1][1] == rec.states[-1][1].stamp_ns - sc_period_ns(sc)  # commands follow to the end


def sc_period_ns(sc) -> int:  # noqa: ANN001
    return int(round(1e9 / sc.control_rate))


def test_a_killed_plant_is_reported_lost_and_followed_again_from_time_zero():
    sc = scenario(9.0)
    rec = run(sc, faults=(Fault(3.0, "kill", "plant"), Fault(5.0, "restart", "plant")))
    for member in (0, 1):
        lost = rec.lines(member, "no plant state")
        assert lost and 3.5 <= lost[0] < 3.5 + 0.01, lost  # plant_timeout 0.5 s after its last state
        quiet = [n for n, _ in rec.commands[member] if lost[0] < n < 5.0]
        assert quiet == []  # no command once it was reported lost
        assert rec.lines(member, "a restarted plant")
        stamps = [s for n, s in rec.commands[member] if n >= 5.0]
        assert stamps[0] == 0 and stamps[-1] > 3_000_000_000  # followed from t = 0 on
    t = rec.t()
    assert t[-1] == pytest.approx(sc.duration)  # the restarted plant ran to its end


def _lockstep_stall(**kw) -> tuple:  # noqa: ANN003
    sc = scenario(4.0, rate=1000.0)
    rec = run(sc, "lockstep", faults=(Fault(1.0, "stall", 1, 2.0),), step_time=1e-3, **kw)
    return sc, rec


def test_lockstep_waits_for_a_stalled_controller_and_stays_equal_to_the_embedded_run():
    sc, rec = _lockstep_stall()
    arm_cmd = np.array([n for n, _ in rec.commands[1]])
    assert np.max(np.diff(arm_cmd)) >= 2.0  # its commands paused for the stall
    assert not rec.lines("plant", "no command") and not [x for x in rec.logs if "forced" in x[3]]
    log = EmbeddedRun(sc).run()
    x = rec.unicycle()
    assert len(x) == len(log.x)
    assert np.max(np.abs(x - log.x)) < 1e-9 and np.max(np.abs(rec.joints() - log.q)) < 1e-9


def test_lockstep_with_short_timeouts_holds_the_stalled_arm_and_commands_the_unicycle():
    sc, rec = _lockstep_stall(peer_wait=0.3, plant_options={"command_timeout": 0.6})
    held = rec.lines("plant", "no command for the manipulator")
    assert len(held) == 1 and rec.lines("plant", "commands for the manipulator are back")
    uni = np.array([n for n, _ in rec.commands[0]])
    assert np.max(np.diff(uni)) < 0.65  # the unicycle commanded throughout (one forced step, then degraded)
    assert rec.lines(0, "peer lost")
    assert rec.t()[-1] == pytest.approx(sc.duration)  # the run ends normally


@pytest.mark.parametrize(("loss", "burst"), [(0.1, False), (0.3, False), (0.0, True)])
def test_both_robots_stay_on_their_paths_when_path_states_are_lost(loss, burst):
    sc = scenario(10.0)
    model = LinkModel(loss=loss, burst_enter=0.02 if burst else 0.0, burst_exit=0.2)
    tr = Transport(links=path_links(model), seed=3)
    rec = run(sc, transport=tr)
    assert tr.lost > (100 if loss else 20)  # the network did lose path states
    t = rec.t()
    da, db = rec.distances(sc)
    assert np.max(da[t > 4.0]) < 1e-3 and np.max(db[t > 1.0]) < 1e-3
    st = rec.status_array(1)
    assert np.max(np.abs(st[st[:, 1] > 5.0, 3])) < 0.02


@pytest.mark.parametrize("delay", [0.02, 0.05])
def test_both_robots_stay_on_their_paths_when_path_states_are_delayed(delay):
    sc = scenario(10.0)
    tr = Transport(links=path_links(LinkModel(delay=delay, jitter=0.002, reorder=0.05, reorder_lag=0.004)), seed=5)
    rec = run(sc, transport=tr, peer_timeout=max(0.05, 4 * delay))
    t = rec.t()
    da, db = rec.distances(sc)
    assert np.max(da[t > 4.0]) < 1e-3 and np.max(db[t > 1.0]) < 1e-3
    st = rec.status_array(1)
    late = st[st[:, 1] > 5.0]
    assert np.max(np.abs(late[:, 3])) < 0.02 and np.all(late[:, 2] == TEAM_SYNCHRONIZED)


def test_the_same_seed_gives_the_same_run_and_another_seed_another():
    sc = scenario(6.0)

    def once(seed: int) -> np.ndarray:
        tr = Transport(links=path_links(LinkModel(loss=0.3, delay=0.005, jitter=0.004)), seed=seed)
        rec = run(sc, transport=tr)
        return np.hstack([rec.now()[:, None], rec.unicycle(), rec.joints()])

    a, b, c = once(1), once(1), once(2)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
