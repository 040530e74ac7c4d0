"""Baseline 2 (issue 6): regulated pure pursuit for the unicycle, what a Nav2 user would run.

The rules of Nav2's RegulatedPurePursuitController: a lookahead distance scaled with speed,
L_d = clamp(|v| t_lookahead, L_min, L_max); the carrot is the first point of the path at distance L_d from
the robot, ahead along the path (behind when reversing, as allow_reversing does); the commanded curvature
is that of the arc tangent to the heading through the carrot, kappa = 2 y_c / (x_c^2 + y_c^2) (carrot in the
robot's frame); the speed is regulated down on tight arcs, v <- v r / r_min when the radius r = 1/|kappa| is
below r_min, but not below v_min. Nav2's cost and goal-approach regulations have no counterpart here (no
costmap, a closed path). The desired speed is that of the time-parameterized reference, corrected by its
position error along the path: v_d = ds_r/dt + k_s (s_r - s), so that the robot keeps its rendezvous.
(1) takes the acceleration: u1 = k_v (v - x4); u2 = x4 kappa.

Nav2's distances are for 0.5 m/s robots; `RppParams.nav2_scaled` divides them by 10 for the paper's
0.05 m/s (times unchanged); `tight` is the shortest lookahead we found stable on this ellipse.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..geometry.curve import ClosedCurve
from ..robots.safety import saturate_unicycle
from ..robots.unicycle.model import UnicycleInput, UnicycleState
from .reference import Reference


@dataclass(frozen=True)
class RppParams:
    lookahead_time: float  # [s] (Nav2: 1.5)
    min_lookahead: float  # [m] (Nav2: 0.3)
    max_lookahead: float  # [m] (Nav2: 0.9)
    min_radius: float  # [m] regulated_linear_scaling_min_radius (Nav2: 0.9)
    min_speed: float  # [m/s] regulated_linear_scaling_min_speed (Nav2: 0.25)
    speed_gain: float = 20.0  # [1/s] k_v
    sync_gain: float = 2.0  # [1/s] k_s

    @staticmethod
    def nav2_scaled() -> RppParams:
        return RppParams(1.5, 0.03, 0.09, 0.09, 0.025)

    @staticmethod
    def tight() -> RppParams:
        return RppParams(0.3, 0.005, 0.03, 0.09, 0.025)


class RegulatedPurePursuit:
    def __init__(self, curve: ClosedCurve, params: RppParams) -> None:
        self.curve, self.p = curve, params

    def lookahead(self, speed: float) -> float:
        p = self.p
        return min(p.max_lookahead, max(p.min_lookahead, abs(speed) * p.lookahead_time))

    def carrot(self, x: UnicycleState, s0: float, ld: float, direction: float) -> list[float]:
        """The first point along the path from s0 (in `direction`) at distance >= ld from the robot."""
        length = self.curve.length

        def dist(delta: float) -> float:
            pt = self.curve.point((s0 + direction * delta) % length)
            return math.hypot(pt[0] - x.x1, pt[1] - x.x2)

        lo, hi = 0.0, 0.25 * ld
        while dist(hi) < ld:  # walk out in quarter-lookahead steps, bounded by half the path
            lo, hi = hi, hi + 0.25 * ld
            if hi >= 0.5 * length:
                return self.curve.point((s0 + direction * 0.5 * length) % length)
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if dist(mid) < ld else (lo, mid)
        return self.curve.point((s0 + direction * hi) % length)

    def command(self, x: UnicycleState, s: float, r: Reference) -> UnicycleInput:
        """s: the robot's own arc length (its projection), r: its reference."""
        p = self.p
        err = math.remainder(r.s - s, self.curve.length)
        v_d = r.ds + p.sync_gain * err
        direction = 1.0 if v_d >= 0.0 else -1.0
        cx, cy = self.carrot(x, s, self.lookahead(x.x4), direction)
        c, sn = math.cos(x.x3), math.sin(x.x3)
        dx, dy = cx - x.x1, cy - x.x2
        xc, yc = c * dx + sn * dy, -sn * dx + c * dy
        kappa = 2.0 * yc / max(xc * xc + yc * yc, 1e-12)
        v = v_d
        radius = 1.0 / abs(kappa) if kappa else math.inf
        if radius < p.min_radius:
            v = v_d * radius / p.min_radius
            if abs(v_d) >= p.min_speed and abs(v) < p.min_speed:
                v = math.copysign(p.min_speed, v_d)
        return UnicycleInput(*saturate_unicycle(p.speed_gain * (v - x.x4), x.x4 * kappa)[:2])
