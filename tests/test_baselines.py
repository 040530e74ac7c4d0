"""Issue 6, baselines: the references, the two baseline controllers' rules, and the comparison's main point on a
short run (a stalled unicycle: path following stays on the path, time-parameterized tracking cuts it)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spfp_core.baselines.compare import run_baseline
from spfp_core.baselines.pure_pursuit import RegulatedPurePursuit, RppParams
from spfp_core.baselines.reference import IdealTeam, Reference
from spfp_core.baselines.tracking import KanayamaTracker, TaskSpaceTracker, reference_pose
from spfp_core.robots.arm.model import ArmKinematics, inverse_kinematics
from spfp_core.robots.arm.plant import ArmPlant
from spfp_core.robots.unicycle.model import UnicycleState, unicycle_step
from spfp_core.sync.tangential import position_sync

DT = 1e-3


def test_the_ideal_team_converges_onto_the_constraint_and_moves_along_it_at_v(paper):
    curve_a, curve_b = paper.curves()
    built = {n: s.build(curve_a.length, curve_b.length) for n, s in paper.constraints.items()}
    team = IdealTeam(0.05, 0.3, curve_a.length, curve_b.length, paper.profile, paper.sync_gains)
    for k in range(10_000):  # 10 s on G2 (17)
        ra, rb = team.step(built["line"], k * DT, DT)
    v, vdot = paper.profile.value(10.0)
    so = position_sync(built["line"], (team.sa, team.va), (team.sb, team.vb), v, vdot, paper.sync_gains)
    assert abs(so.g) < 1e-6 and abs(so.e_v) < 1e-6
    assert 0.0 <= ra.s < curve_a.length and 0.0 <= rb.s < curve_b.length


def test_kanayama_tracking_holds_a_unicycle_on_its_reference_and_pulls_it_back(paper):
    curve_a, _ = paper.curves()
    tr = KanayamaTracker(curve_a, 0.05)
    s, speed = 0.0, 0.05
    xr, yr, th, _, _ = reference_pose(curve_a, Reference(s, speed, 0.0))
    for start, bound in (((xr, yr, th, speed), 1e-5), ((xr + 0.01, yr, th + 0.1, 0.0), 1e-4)):
        x = UnicycleState(*start)
        s = 0.0
        for _ in range(5000):  # 5 s at 0.05 m/s along the ellipse
            x = unicycle_step(x, tr.command(x, Reference(s, speed, 0.0)), DT, 2)
            s = (s + speed * DT) % curve_a.length
        xr, yr, _, _, _ = reference_pose(curve_a, Reference(s, speed, 0.0))
        assert math.hypot(x.x1 - xr, x.x2 - yr) < bound, start


def test_task_space_tracking_brings_the_wrist_onto_its_reference(paper, arm):
    _, curve_b = paper.curves()
    tr = TaskSpaceTracker(arm, curve_b, 0.0, (-100.0, -20.0))
    q0 = inverse_kinematics(ArmKinematics(arm), np.asarray(paper.arm_wrist_initial), np.asarray(paper.arm_q_guess))
    plant = ArmPlant(arm, q0, np.zeros(4))
    s, speed = 0.0, 0.0
    for _ in range(3000):
        plant.step(tr.command(plant.q, plant.v, Reference(s, speed, 0.0)), DT, 2)
    y = ArmKinematics(arm).position(plant.q)
    assert np.linalg.norm(y - np.array(curve_b.point(0.0))) < 1e-5  # from 8 mm off, in 3 s


def test_pure_pursuit_follows_nav2s_lookahead_rules(paper):
    curve_a, _ = paper.curves()
    p = RppParams.nav2_scaled()
    rpp = RegulatedPurePursuit(curve_a, p)
    assert rpp.lookahead(0.0) == p.min_lookahead and rpp.lookahead(1.0) == p.max_lookahead
    assert rpp.lookahead(0.04) == pytest.approx(0.04 * p.lookahead_time)
    # on the path at s = 0 heading along it: the carrot is ahead at the lookahead distance, behind when reversing
    xr, yr, th, _, _ = reference_pose(curve_a, Reference(0.0, 0.05, 0.0))
    x = UnicycleState(xr, yr, th, 0.05)
    for direction in (1.0, -1.0):
        cx, cy = rpp.carrot(x, 0.0, 0.05, direction)
        assert math.hypot(cx - xr, cy - yr) == pytest.approx(0.05, abs=1e-9)
        ahead = (cx - xr) * math.cos(th) + (cy - yr) * math.sin(th)
        assert ahead * direction > 0.0
    # s = 0 is the ellipse's tight end (radius 0.031 m < r_min = 0.09 m), turning left (counter-clockwise):
    # a positive turn rate, and the speed regulated down from the 0.05 m/s asked (the robot decelerates)
    u = rpp.command(x, 0.0, Reference(0.0, 0.05, 0.0))
    assert u.u2 > 0.0 and u.u1 < 0.0
    far = RegulatedPurePursuit(curve_a, RppParams(1.5, 0.03, 0.09, 0.01, 0.025))  # r_min below the radius
    assert far.command(x, 0.0, Reference(0.0, 0.05, 0.0)).u1 == pytest.approx(0.0, abs=1e-12)


def test_a_stalled_unicycle_stays_on_its_path_with_the_paper_but_not_with_tracking(paper):
    sc = paper.with_options(duration=15.0)
    figures = {baseline: run_baseline(sc, baseline, stalled=True)["stall"] for baseline in ("paper", "tracking")}
    print(figures)
    paper_d, tracking_d = figures["paper"]["unicycle_distance_max_m"], figures["tracking"]["unicycle_distance_max_m"]
    assert paper_d < 5e-4  # 0.12 mm measured: braking along its heading, then back on its path
    assert tracking_d > 5 * paper_d and tracking_d > 1e-3  # 2.6 mm measured: chasing a reference that ran on
