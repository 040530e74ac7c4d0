"""The team member session alone (spfp_core.team.session), fed by hand with simulated stamps and `now`:
bad teammate states dropped and counted, the plant's stall and restart, forcing after peer_wait, the
same-step switch of a requested constraint, and a member with more than one teammate."""

from __future__ import annotations

from typing import Any

import pytest

from spfp_core.errors import ConfigError
from spfp_core.robots.unicycle.model import UnicycleState
from spfp_core.runs.scenario import default_scenario_path, load_scenario
from spfp_core.sync.config import SyncConfig
from spfp_core.sync.tangential import SyncOutput
from spfp_core.team.law import Law
from spfp_core.team.messages import PeerState
from spfp_core.team.pair import arm_member, config_of, initial_config, pair_settings, unicycle_member
from spfp_core.team.robots import PathValues, Robot
from spfp_core.team.session import MemberSession, session_settings

SC = load_scenario(default_scenario_path())
LA, LB = (c.length for c in SC.curves())
DT = 1_000_000
LINE = SyncConfig("line", "line", (1.0, 1.0), (0.05, 0.025, 10.0), 0, 0, 1)
X0 = UnicycleState(0.08, 0.5, 1.5707963, 0.0)


def peer(stamp_ns: int = 0, eta2: float = 0.05, length: float = LB, mode: int = 1) -> PeerState:
    return PeerState(stamp_ns, 0.1, eta2, length, (0.0, 0.0, 0.0, 0.0), 0.0, mode)


def unicycle(**kw: Any) -> MemberSession:
    return unicycle_member(SC, pair_settings(SC, "lockstep", 0, **kw), initial=LINE._replace(origin=0))


def test_bad_teammate_states_are_dropped_and_counted_never_used():
    s = unicycle()
    bad = [
        LINE._replace(kind="square"),  # unknown kind
        LINE._replace(params=(1.0,)),  # wrong count
        LINE._replace(kind="circle", params=(0.2, 0.4, 5.0)),  # not a constraint of the scenario of that kind
        LINE._replace(params=(0.0, 0.0)),  # dG = 0 on G^-1(0)
        LINE._replace(profile=(0.05, 0.025, 0.0)),  # period 0
        LINE._replace(version=2**32 - 1),  # a version at its limit
    ]
    assert s.on_plant_state(0, X0, 0.0).command is None  # waits for the teammate's state of step 0
    for i, cfg in enumerate(bad, start=1):
        out = s.on_teammate(1, peer(), cfg, 0.0)
        assert s.dropped == i and out.command is None and (out.logs or i > 1), cfg  # one warning a second
    out = s.on_teammate(1, peer(length=LB * 1.01), LINE, 0.0)  # another path's length: another scenario
    assert s.dropped == len(bad) + 1 and out.command is None
    out = s.on_teammate(0, peer(), LINE, 0.0)  # itself is not a teammate
    assert s.dropped == len(bad) + 2 and out.command is None
    out = s.on_teammate(1, peer(), LINE, 0.0)  # a good one is used: step 0 is commanded
    assert out.command is not None and out.command_stamp == 0 and s.dropped == len(bad) + 2


def test_a_stalled_plant_keeps_the_timeline_and_a_restarted_one_starts_it_again():
    """Lockstep: a plant silent for longer than plant_timeout is lost; its held step is neither sent nor
    forced, even once peer_wait has passed or the teammate's state comes. States again at the step it was at
    (a plant that stalled) go on with the same law; a state elsewhere in time after a loss (back to 0, or
    seconds ahead) is a restarted plant: the start-up law again."""
    s = unicycle(plant_timeout=0.05, peer_wait=0.3)
    assert s.on_plant_state(0, X0, 0.0).command is None
    assert s.on_teammate(1, peer(0), LINE, 0.0).command is not None  # step 0 answered
    law = s.robot.ctrl
    s.on_plant_state(DT, X0, 0.01)  # step 1, its teammate state late
    out = s.poll(0.4)  # past plant_timeout and peer_wait: lost, not forced
    assert s.plant_lost and out.command is None and s.forced_steps == 0 and out.status.team == 2
    assert s.on_teammate(1, peer(DT), LINE, 0.41).command is None  # the teammate answers: nothing while lost
    out = s.on_plant_state(DT, X0, 0.42)  # the plant republishes step 1: back, step 1 answered
    assert not s.plant_lost and s.robot.ctrl is law and out.command_stamp == DT and s.forced_steps == 0
    forced = []
    for i in range(20):  # step 2: its teammate state never comes; the plant republishes it every 20 ms
        now = 0.43 + 0.02 * i
        s.on_plant_state(2 * DT, X0, now)
        if s.poll(now + 0.001).command is not None:
            forced.append(now + 0.001 - 0.43)
    assert len(forced) == 1 and 0.3 < forced[0] < 0.33  # forced once, peer_wait after the state came
    assert s.forced_steps == 1 and s.robot.ctrl is law
    s.poll(1.0)
    assert s.plant_lost
    s.on_plant_state(0, X0, 1.01)  # a restarted plant: time 0 again, the start-up law again
    assert not s.plant_lost and s.robot.ctrl is not law and s.last_stamp_ns == 0
    law = s.robot.ctrl
    s.poll(2.0)
    s.on_plant_state(5_000_000_000, X0, 2.01)  # restarted behind a clock that went on: 5 s ahead
    assert s.robot.ctrl is not law and s.last_stamp_ns == 5_000_000_000


def test_a_requested_switch_takes_effect_on_both_members_at_the_same_step():
    settings = {i: pair_settings(SC, "lockstep", i) for i in (0, 1)}
    a, b = unicycle_member(SC, settings[0]), arm_member(SC, settings[1])
    circle = config_of(SC, "circle")
    with pytest.raises(ConfigError, match="switch_time"):
        b.request(circle, switch_time=float("nan"))
    assert b.latest == initial_config(SC)  # a refused request changes nothing
    sent = b.request(circle, switch_time=0.004)
    assert (sent.version, sent.origin, sent.effective_ns) == (1, 1, 4 * DT)
    x, q = SC.unicycle_initial, None
    from spfp_core.team.plant import build_plants
    from spfp_core.team.robots import ArmState

    _, plant, _ = build_plants(SC)
    q = ArmState(plant.q, plant.v)
    switched = {}
    for k in range(8):
        oa, ob = a.on_plant_state(k * DT, x, 0.0), b.on_plant_state(k * DT, q, 0.0)
        for who, s, out in (("a", b, oa), ("b", a, ob)):
            res = s.on_teammate(1 - s.index, out.path.state, out.path.config, 0.0)
            if s.active.name == "circle" and who not in switched:
                switched[who] = k
                assert res.adopted is None or res.adopted.origin == 1
    assert switched == {"a": 4, "b": 4}  # the same step, the one of switch_time
    assert a.active == b.active == sent


class MeanLaw(Law):
    """A law for any team (a test double): every member to the mean of the team's speeds."""

    max_accel = 1.0

    def check_team(self, index: int, teammates: dict[int, float]) -> None:
        pass

    def check(self, cfg: SyncConfig) -> None:
        pass

    def build(self, cfg: SyncConfig) -> Any:
        return None

    def evaluate(self, built, index, own, teammates, t, given, accel) -> SyncOutput:  # noqa: ANN001
        mean = (own[1] + sum(e[1] for e in teammates.values())) / (1 + len(teammates))
        v = mean - own[1]
        return SyncOutput(v, v, 0.0, 0.0, 0.0, 0.0, mean, 1.0, 1.0)

    def component(self, so: SyncOutput, index: int) -> float:
        return so.va


class Point(Robot):
    """A robot that is its path coordinate (a test double): state (eta1, eta2), command = v_par."""

    def __init__(self, index: int) -> None:
        self.index, self.length, self.ctrl = index, 1.0, None

    def observe(self, x: tuple[float, float]) -> tuple[float, float]:
        return x

    def path_values(self, x: tuple[float, float]) -> PathValues:
        return PathValues(x[0], x[1], (), 0.0, 1)

    def own_eta(self, x: tuple[float, float]) -> tuple[float, float]:
        return x

    def command(self, x: Any, v_par: float, stamp_ns: int) -> float:
        return v_par

    def reset(self) -> None:
        pass


def at(p: PeerState, stamp_ns: int) -> PeerState:
    """`p` stamped `stamp_ns`."""
    return PeerState(stamp_ns, p.eta1, p.eta2, p.path_length, p.xi, p.distance, p.mode)


def test_a_member_with_two_teammates_waits_for_both_and_degrades_when_one_is_lost():
    settings = session_settings(1000.0, "lockstep", 0.0, plant_timeout=10.0, peer_wait=0.5)
    s = MemberSession(Point(0), MeanLaw(), settings, LINE._replace(origin=0), {1: 1.0, 2: 1.0})
    mate = {i: PeerState(0, 0.5, 0.02 * i, 1.0, (), 0.0, 1) for i in (1, 2)}
    assert s.on_plant_state(0, (0.0, 0.0), 0.0).command is None
    assert s.on_teammate(1, mate[1], LINE, 0.0).command is None  # one of two: still waiting
    out = s.on_teammate(2, mate[2], LINE, 0.0)
    assert out.command == pytest.approx((0.02 + 0.04) / 3) and not s.peer_lost  # the mean of three speeds
    s.on_plant_state(DT, (0.0, 0.0), 0.1)
    s.on_teammate(1, at(mate[1], DT), LINE, 0.1)  # member 2 never answers step 1
    out = s.poll(0.7)  # forced after peer_wait, with member 2's state carried to the step
    assert out.command_stamp == DT and s.forced_steps == 1 and not s.peer_lost
    for k in range(2, 9):  # member 2 stays silent: 5 periods later (peer_timeout) the member degrades
        outs = [
            s.on_plant_state(k * DT, (0.0, 0.0), 0.8),
            s.on_teammate(1, at(mate[1], k * DT), LINE, 0.8),
        ]
        (out,) = [o for o in outs if o.command is not None]  # (degraded, it no longer waits for member 1 either)
    assert s.peer_lost and out.status.team == 1 and out.command == pytest.approx(0.0)  # degraded: to rest
    s.on_teammate(2, at(mate[2], 9 * DT), LINE, 0.9)
    s.on_teammate(1, at(mate[1], 9 * DT), LINE, 0.9)
    out = s.on_plant_state(9 * DT, (0.0, 0.0), 0.9)
    assert not s.peer_lost and out.status.team == 0  # member 2 back: synchronized again
