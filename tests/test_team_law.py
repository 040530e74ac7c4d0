"""The tangential law of a team on a constraint graph (spfp_core.sync, docs/team-law.md): for two members it
is the paper's (19)/(26) and (27), at every step of the paper's run; larger trees converge on exact double
integrators, through a switch, oriented forward; graphs and zero sets that cannot work are refused, naming
the edge or the member."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from spfp_core.errors import ConfigError
from spfp_core.runs.embedded import EmbeddedRun
from spfp_core.runs.scenario import default_scenario_path, load_scenario
from spfp_core.sync.constraints import Circle, Line, Periodic, VelocityRatio
from spfp_core.sync.graph import Edge, TeamGraph
from spfp_core.sync.graph_law import GraphLaw, TeamGains
from spfp_core.sync.tangential import SyncGains, VelocityProfile, tangential_commands
from spfp_core.sync.zero_set import check_zero_set, project
from spfp_core.team import pair
from spfp_core.team.law import Law

GAINS = SyncGains()
PROFILE = VelocityProfile()
DT = 0.01  # [s] RK4 step of the double integrators: its error (dt^4) is what is left of G and e_v
CONVERGED = 1e-10  # from errors of about 0.1 at the start


def _gains(n: int) -> TeamGains:
    return TeamGains(GAINS.ke, GAINS.kv, (-5.0,) * n, GAINS.max_accel)


def _pair_law(c, orientation: str = "rotation") -> GraphLaw:  # noqa: ANN001
    return GraphLaw(TeamGraph(("a", "b"), (Edge("e", "a", "b", c),)), TeamGains.of_pair(GAINS), None, orientation)


@pytest.mark.parametrize(
    "c",
    [
        Line(0.4, 0.6, 1.0, 1.0),
        Periodic(0.4, 0.6, 0.05, 0.3),
        Circle(0.4, 0.6, 0.2, 0.3, 0.1),
        VelocityRatio(2.5, -1.6),
    ],
    ids=lambda c: c.kind,
)
def test_for_a_pair_it_is_the_papers_law_at_any_state(c):
    law, rng = _pair_law(c), random.Random(7)
    for _ in range(500):
        a, b = (rng.uniform(0.0, 0.4), rng.uniform(-0.2, 0.2)), (rng.uniform(0.0, 0.6), rng.uniform(-0.2, 0.2))
        t = rng.uniform(0.0, 50.0)
        so = tangential_commands(c, a, b, t, PROFILE, GAINS)
        out = law.evaluate((a[0], b[0]), (a[1], b[1]), t, PROFILE)
        tol = 1e-12 * max(1.0, abs(so.va), abs(so.vb))
        assert out.commands == pytest.approx((so.va, so.vb), abs=tol, rel=0)
        assert (out.g[0], out.e2[0], out.e_v, out.scale) == pytest.approx((so.g, so.e2, so.e_v, so.scale), abs=tol)
        assert out.sigma_min == pytest.approx(so.grad_norm, rel=1e-12)


class _Both(Law):
    """The pair's law (what the run applies) with the team law evaluated beside it on the same etas, in
    both orientations, n kept from step to step by each member as a node would: records (t, the largest
    difference of the commands) for each orientation."""

    def __init__(self, inner, diffs: dict[str, list[tuple[float, float]]]) -> None:  # noqa: ANN001
        self.inner, self.diffs, self.max_accel = inner, diffs, inner.max_accel
        self.laws: dict[tuple[int, str], GraphLaw] = {}
        self.n_ref: dict[tuple[int, str], tuple[float, ...] | None] = {}

    def check_team(self, index, teammates):  # noqa: ANN001, ANN201
        self.inner.check_team(index, teammates)

    def check(self, cfg):  # noqa: ANN001, ANN201
        self.inner.check(cfg)

    def build(self, cfg):  # noqa: ANN001, ANN201
        return self.inner.build(cfg)

    def component(self, so, index):  # noqa: ANN001, ANN201
        return self.inner.component(so, index)

    def starting(self, given):  # noqa: ANN001, ANN201
        return self.inner.starting(given)

    def evaluate(self, built, index, own, teammates, t, given, accel):  # noqa: ANN001, ANN201
        so = self.inner.evaluate(built, index, own, teammates, t, given, accel)
        if not self.inner.starting(given):
            a, b = (own, teammates[1]) if index == 0 else (teammates[0], own)
            for how in ("rotation", "continuous"):
                law = self.laws.setdefault((id(built[0]), how), _pair_law(built[0], how))
                out = law.evaluate((a[0], b[0]), (a[1], b[1]), t, built[1], self.n_ref.get((index, how)))
                self.n_ref[index, how] = out.n
                self.diffs[how].append((t, max(abs(out.commands[0] - so.va), abs(out.commands[1] - so.vb))))
        return so


def test_on_the_papers_run_the_team_law_gives_the_pairs_commands_at_every_step(monkeypatch):
    """The run's own law is the pair's, so the run is the paper's. At each step of both members after the
    unicycle's start-up (about 5 s), the team law in the paper's orientation gives the same commands to
    1e-12; oriented continuously (forward at first, then kept) it gives them until the switch to the circle
    at 25 s, which finds the pair moving across the circle (e_v = -v): there R_{pi/2} grad G goes round it
    counterclockwise, the continuous n clockwise."""
    diffs: dict[str, list[tuple[float, float]]] = {"rotation": [], "continuous": []}
    made = pair.pair_law
    monkeypatch.setattr(pair, "pair_law", lambda sc, la, lb: _Both(made(sc, la, lb), diffs))
    sc = load_scenario(default_scenario_path())
    EmbeddedRun(sc).run()
    times = np.array([t for t, _ in diffs["rotation"]])
    assert times.min() < 6.0 and times.max() == sc.duration
    assert len(times) == 2 * round((sc.duration - times.min()) * sc.control_rate + 1)  # both members, every step
    assert max(d for _, d in diffs["rotation"]) < 1e-12
    assert max(d for t, d in diffs["continuous"] if t < 25.0) < 1e-12
    assert min(d for t, d in diffs["continuous"] if t == 25.0) > 0.1


def _tangent_circle(la: float, lb: float, p: tuple[float, float], v: tuple[float, float], r: float) -> Circle:
    """(18) through the point p [m] tangent to the velocity v there (so a switch to it asks for no jump: G = 0
    and dG/dt = 0), its centre on whichever side leaves it inside (0, la) x (0, lb)."""
    speed = math.hypot(*v)
    normal = (-v[1] / speed, v[0] / speed)
    for side in (1.0, -1.0):
        try:
            return Circle(la, lb, p[0] + side * r * normal[0], p[1] + side * r * normal[1], r)
        except ConfigError:
            continue
    raise AssertionError(f"no circle of radius {r} through {p} fits")


def _simulate(law: GraphLaw, x1: np.ndarray, x2: np.ndarray, lengths, t0: float, t1: float, dt: float, n_ref=None):  # noqa: ANN001, ANN202
    """RK4 on the double integrators (15) eta1' = eta2, eta2' = v with the law in continuous time (evaluated
    at every stage, n held over the step); returns eta1, eta2, the last n and the e_v of every step."""
    ls = np.asarray(lengths)
    evs = []
    t = t0
    for _ in range(int(round((t1 - t0) / dt))):
        out = law.evaluate(x1, x2, t, PROFILE, n_ref)
        n_ref = out.n
        evs.append(out.e_v)

        def f(y1, y2, tt, held=n_ref):  # noqa: ANN001, ANN202
            return y2, np.array(law.evaluate(y1, y2, tt, PROFILE, held).commands)

        k1 = f(x1, x2, t)
        k2 = f(x1 + 0.5 * dt * k1[0], x2 + 0.5 * dt * k1[1], t + 0.5 * dt)
        k3 = f(x1 + 0.5 * dt * k2[0], x2 + 0.5 * dt * k2[1], t + 0.5 * dt)
        k4 = f(x1 + dt * k3[0], x2 + dt * k3[1], t + dt)
        x1 = np.mod(x1 + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]), ls)
        x2 = x2 + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        t += dt
    return x1, x2, n_ref, np.array(evs)


def test_a_four_member_tree_converges_and_switches_an_edge_to_a_circle_without_a_jump():
    lengths = (0.41, 0.55, 0.70, 0.62)
    members = ("u1", "u2", "a1", "a2")
    edges = [Edge("l1", "u1", "a1", Line(0.41, 0.70, 1.0, 1.0)), Edge("p", "u1", "u2", Periodic(0.41, 0.55, 0.05, 0.0)),
             Edge("l2", "u2", "a2", Line(0.55, 0.62, 1.0, 1.0))]  # fmt: skip
    law = GraphLaw(TeamGraph(members, tuple(edges)), _gains(4))
    report = check_zero_set(law, [(0.0, 0.01, 0.02, 0.03)], lengths)
    assert report.closed and report.sigma_min > 0.4  # (0.46 measured)
    x1, x2, n, evs = _simulate(law, np.array([0.0, 0.01, 0.02, 0.03]), np.zeros(4), lengths, 0.0, 25.0, DT)
    out = law.evaluate(x1, x2, 25.0, PROFILE, n)
    assert max(abs(g) for g in out.g) < CONVERGED and abs(out.e_v) < CONVERGED
    assert x2[0] > 0.0 and x2[2] > 0.0  # forward (u2 and a2 swing back and forth with u1's phase: (16))
    circle = _tangent_circle(0.41, 0.70, (x1[0], x1[2]), (x2[0], x2[2]), 0.05)
    edges[0] = Edge("l1", "u1", "a1", circle)
    switched = GraphLaw(TeamGraph(members, tuple(edges)), _gains(4))
    assert check_zero_set(switched, [tuple(x1)], lengths).closed
    after = switched.evaluate(x1, x2, 25.0, PROFILE, n)
    assert abs(after.e_v - out.e_v) < 1e-9 and max(abs(g) for g in after.g) < CONVERGED  # no jump: same e, same e_v
    x1, x2, n, evs = _simulate(switched, x1, x2, lengths, 25.0, 35.0, DT / 2, n)  # (a circle of 5 cm: finer)
    end = switched.evaluate(x1, x2, 35.0, PROFILE, n)
    assert max(abs(g) for g in end.g) < CONVERGED and abs(end.e_v) < CONVERGED
    assert np.all(np.abs(np.diff(evs)) < 1e-3)  # no reversal of n (a flip makes e_v jump by -2 v)


def test_an_eight_member_chain_converges_and_weights_make_v_the_rms_speed():
    lengths = tuple(0.4 + 0.05 * i for i in range(8))
    names = tuple(f"m{i}" for i in range(8))
    graph = TeamGraph(names, tuple(Edge(f"e{i}", names[i], names[i + 1], Line(lengths[i], lengths[i + 1], 1.0, 1.0))
                                   for i in range(7)))  # fmt: skip
    start = np.array([0.01 * i for i in range(8)])
    for weights in (None, (1.0 / 8,) * 8):
        law = GraphLaw(graph, _gains(8), weights)
        report = check_zero_set(law, [tuple(start)], lengths)
        assert report.closed and report.sigma_min > 0.25  # (0.29 measured)
        x1, x2, n, _ = _simulate(law, start, np.zeros(8), lengths, 0.0, 20.0, DT)
        out = law.evaluate(x1, x2, 20.0, PROFILE, n)
        assert max(abs(g) for g in out.g) < CONVERGED and abs(out.e_v) < CONVERGED
        v, _ = PROFILE.value(20.0)
        speed = math.sqrt(float(np.mean(x2**2))) if weights else float(np.linalg.norm(x2))
        assert speed == pytest.approx(v, abs=CONVERGED)


def test_forward_is_kept_where_the_papers_rotation_runs_the_pair_backwards():
    """On an odd zero of (17) (cos = -1), R_{pi/2} grad G points backwards: the paper's law drives both robots
    back along their paths; the team law, oriented forward, drives them on at v(t)."""
    c = Line(0.4, 0.6, 1.0, 1.0)
    law = _pair_law(c, "continuous")
    a = 0.2
    b = (a / 0.4 - 0.5) * 0.6
    assert abs(c.evaluate(a, b).g) < 1e-12 and c.evaluate(a, b).ga < 0.0
    paper = tangential_commands(c, (a, 0.0), (b, 0.0), 0.0, PROFILE, GAINS)
    ours = law.evaluate((a, b), (0.0, 0.0), 0.0, PROFILE)
    assert paper.va < 0.0 and paper.vb < 0.0
    assert ours.commands[0] > 0.0 and ours.commands[1] > 0.0
    assert ours.commands == pytest.approx((-paper.va, -paper.vb), rel=1e-12)


def _members(n: int) -> tuple[str, ...]:
    return tuple(f"m{i}" for i in range(n))


@pytest.mark.parametrize(
    "members, edges, field, words",
    [
        (("a", "a", "b"), [("e", "a", "b")], "members", "two members are named 'a'"),
        (("a", "b"), [("e", "a", "z")], "edges.e", "names member 'z'"),
        (("a", "b"), [("e", "a", "a")], "edges.e", "joins member 'a' to itself"),
        (("a", "b", "c"), [("e", "a", "b"), ("e", "b", "c")], "edges.e", "two edges have this name"),
        (("a", "b", "c"), [("ab", "a", "b"), ("bc", "b", "c"), ("ca", "c", "a")], "edges.ca",
         "closes a cycle (c - b - a - c)"),
        (("a", "b", "c", "d"), [("ab", "a", "b"), ("cd", "c", "d")], "edges", "c, d not connected to 'a'"),
    ],
)  # fmt: skip
def test_a_graph_that_is_not_a_spanning_tree_is_refused_naming_what_is_wrong(members, edges, field, words):
    line = Line(0.5, 0.5, 1.0, 1.0)
    with pytest.raises(ConfigError) as err:
        TeamGraph(members, tuple(Edge(n, a, b, line) for n, a, b in edges))
    assert err.value.field == field and words in str(err.value)


def test_position_and_velocity_edges_in_one_team_are_refused_naming_the_edge():
    with pytest.raises(ConfigError, match="edges.v: a velocity constraint beside position ones"):
        TeamGraph(
            ("a", "b", "c"), (Edge("p", "a", "b", Line(0.5, 0.5, 1, 1)), Edge("v", "b", "c", VelocityRatio(1, -1)))
        )


def test_velocity_edges_sum_the_papers_27_over_the_tree_and_converge():
    graph = TeamGraph(_members(3), (Edge("v1", "m0", "m1", VelocityRatio(2.0, -1.0)),
                                    Edge("v2", "m1", "m2", VelocityRatio(1.0, -3.0))))  # fmt: skip
    law = GraphLaw(graph, TeamGains(GAINS.ke, GAINS.kv, (-5.0, -4.0, -6.0), GAINS.max_accel))
    x2 = np.array([0.05, 0.0, 0.02])
    for _ in range(4000):  # explicit Euler, 1 ms, 4 s
        x2 = x2 + 1e-3 * np.array(law.evaluate(np.zeros(3), x2, 0.0, PROFILE).commands)
    out = law.evaluate(np.zeros(3), x2, 0.0, PROFILE)
    assert max(abs(g) for g in out.g) < 1e-9 and x2[0] > 0.0
    assert x2[1] == pytest.approx(2.0 * x2[0]) and x2[2] == pytest.approx(x2[1] / 3.0)


@pytest.mark.parametrize("c1, start", [(0.05, 0.01), (0.05, 0.0137), (0.1, 0.02), (0.2, 0.03)])
def test_a_layout_whose_zero_set_drops_the_rank_of_dg_is_refused_naming_both_edges(c1, start):
    """Two periodic edges (16) that make b follow a and c alike: on the zero set a = c, and where a and c turn
    (sin = 0) the rows of dG are both along b: rank 1, and (19) would ask for unbounded commands. Found
    wherever the trace's samples fall (the cofactors of dG change sign against n there)."""
    lengths = (0.4, 0.6, 0.4)
    graph = TeamGraph(("a", "b", "c"), (Edge("ab", "a", "b", Periodic(0.4, 0.6, c1, 0.0)),
                                        Edge("cb", "c", "b", Periodic(0.4, 0.6, c1, 0.0))))  # fmt: skip
    law = GraphLaw(graph, _gains(3))
    with pytest.raises(ConfigError) as err:
        check_zero_set(law, [(start, 0.05, start)], lengths)
    assert err.value.field == "edges.ab" and "with ab and cb, dG loses its rank" in str(err.value)
    # the same tree with c on its own phase is fine: its zero set closes, dG of rank 2 all along
    tree = (Edge("ab", "a", "b", Periodic(0.4, 0.6, 0.05, 0.0)), Edge("cb", "c", "b", Line(0.4, 0.6, 1.0, 1.0)))
    healthy = GraphLaw(TeamGraph(("a", "b", "c"), tree), _gains(3))
    report = check_zero_set(healthy, [(0.01, 0.05, 0.01)], lengths)
    assert report.closed and report.sigma_min > 0.1
    point = project(healthy, (0.01, 0.05, 0.01), lengths)
    assert max(abs(j.g) for j in healthy.jets(point)) < 1e-13
