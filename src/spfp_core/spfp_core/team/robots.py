"""The robot side of a team member: how a plant state becomes a path state and a tangential command a
plant input. One class per kind of robot; the session (session.py) is the same for all."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..geometry.curve import ClosedCurve
from ..robots.arm.control import ArmController, ArmPath
from ..robots.unicycle.control import MODE_NORMAL_FORM, UnicycleController, UnicycleGains, UnicyclePath
from ..robots.unicycle.model import UnicycleInput, UnicycleState
from ..subclassable import mypyc_attr

# [m/s] the motion along the path while degraded: the unicycle creeps (its transversal feedback is singular
# at rest, M_delta of radius 3e-4; a third of the start-up speed), the arm comes to rest
UNICYCLE_DEGRADED_SPEED = 0.01
ARM_DEGRADED_SPEED = 0.0


class PathValues:
    __slots__ = ("distance", "eta1", "eta2", "mode", "xi")

    def __init__(self, eta1: float, eta2: float, xi: tuple[float, ...], distance: float, mode: int) -> None:
        self.eta1, self.eta2, self.xi, self.distance, self.mode = eta1, eta2, xi, distance, mode


@mypyc_attr(allow_interpreted_subclasses=True)
class Robot:
    """What a session needs of its robot (member `index`, path of `length` [m]): a plant state observed
    (an observation of the robot's own type), its path values (with its mode: MODE_STARTUP while a unicycle
    starts up), its (eta1, eta2), the command for an input v_par [m/s^2] along its path, and a reset after a
    restarted plant. A base class, not a Protocol: compiled, the session calls a subclass's
    methods directly."""

    index: int = 0
    length: float = 0.0

    def observe(self, state: Any) -> Any:
        raise NotImplementedError

    def path_values(self, obs: Any) -> PathValues:
        raise NotImplementedError

    def own_eta(self, obs: Any) -> tuple[float, float]:
        raise NotImplementedError

    def command(self, obs: Any, v_par: float, stamp_ns: int) -> Any:
        raise NotImplementedError

    def command_ahead(self, obs: Any, v_par: float, v_ahead: float, ahead: float, stamp_ns: int) -> Any:
        """The command for the law evaluated `ahead` [s] past the sampled state (v_ahead: the tangential
        input of that moment; v_par: of the sampled state), docs/sampled-data.md."""
        raise NotImplementedError

    def command_extrapolated(self, obs: Any, v_par: float, stamp_ns: int, factor: float) -> Any:
        """The command of `command` plus `factor` times its change since the last call's (0: that command, held;
        docs/sampled-data.md). A robot that does not say how its commands extrapolate holds them."""
        return self.command(obs, v_par, stamp_ns)

    def reset(self) -> None:
        raise NotImplementedError


class UnicycleRobot(Robot):
    """A unicycle member (member 0 of the paper's pair): path following (6)-(14), its tangential input of
    (19)-(27).
    State: UnicycleState; command: UnicycleInput (u1 [m/s^2], u2 [rad/s])."""

    def __init__(
        self, curve: ClosedCurve, gains: UnicycleGains, ctrl: UnicycleController | None = None, index: int = 0
    ) -> None:
        self.index, self.curve, self.gains = index, curve, gains
        self.length = curve.length
        self.ctrl = ctrl if ctrl is not None else UnicycleController(curve, gains)

    def observe(self, x: UnicycleState) -> UnicyclePath:
        return self.ctrl.observe(x)

    def path_values(self, p: UnicyclePath) -> PathValues:
        return PathValues(p.eta1, p.eta2, (p.l, p.xi2), p.distance, self.ctrl.mode)

    def own_eta(self, p: UnicyclePath) -> tuple[float, float]:
        return p.eta1, p.eta2

    def command(self, p: UnicyclePath, v_par: float, stamp_ns: int) -> UnicycleInput:
        return _finite_input(self.ctrl.command(p, v_par))

    def command_ahead(
        self, p: UnicyclePath, v_par: float, v_ahead: float, ahead: float, stamp_ns: int
    ) -> UnicycleInput:
        return _finite_input(self.ctrl.command_ahead(p, v_par, v_ahead, ahead))

    def command_extrapolated(self, p: UnicyclePath, v_par: float, stamp_ns: int, factor: float) -> UnicycleInput:
        return _finite_input(self.ctrl.command_extrapolated(p, v_par, factor))

    def reset(self) -> None:
        """A restarted plant comes back from its initial state: the start-up law again."""
        self.ctrl = UnicycleController(self.curve, self.gains)


def _finite_input(u: UnicycleInput) -> UnicycleInput:
    if not (math.isfinite(u.u1) and math.isfinite(u.u2)):
        raise ValueError(f"non-finite unicycle input ({u.u1}, {u.u2})")
    return u


def _finite_torques(tau: np.ndarray) -> np.ndarray:
    if not all(math.isfinite(x) for x in tau.tolist()):
        raise ValueError(f"non-finite joint torques {tau.tolist()}")
    return tau


class ArmState:
    """The arm's plant state: joint angles [rad] and rates [rad/s], and the torque [N m] the plant held over
    the last period (None: the one commanded)."""

    __slots__ = ("applied", "q", "v")

    def __init__(self, q: np.ndarray, v: np.ndarray, applied: np.ndarray | None = None) -> None:
        self.q, self.v, self.applied = q, v, applied


class ArmObservation:
    __slots__ = ("applied", "path", "q", "v")

    def __init__(self, path: ArmPath, q: np.ndarray, v: np.ndarray, applied: np.ndarray | None) -> None:
        self.path, self.q, self.v, self.applied = path, q, v, applied


class ArmRobot(Robot):
    """An arm member (member 1 of the paper's pair): transverse feedback linearization (7), its tangential
    input of (19)-(27). Command: joint torques [N m]."""

    def __init__(self, ctrl: ArmController, path_length: float, index: int = 1) -> None:
        self.index, self.ctrl, self.length = index, ctrl, path_length

    def observe(self, s: ArmState) -> ArmObservation:
        return ArmObservation(self.ctrl.observe(s.q, s.v), s.q, s.v, s.applied)

    def path_values(self, o: ArmObservation) -> PathValues:
        p = o.path
        return PathValues(p.eta1, p.eta2, tuple(p.xi), p.distance, MODE_NORMAL_FORM)

    def own_eta(self, o: ArmObservation) -> tuple[float, float]:
        return o.path.eta1, o.path.eta2

    def command(self, o: ArmObservation, v_par: float, stamp_ns: int) -> np.ndarray:
        return _finite_torques(self.ctrl.command(o.path, o.q, o.v, v_par, stamp_ns, o.applied))

    def command_ahead(self, o: ArmObservation, v_par: float, v_ahead: float, ahead: float, stamp_ns: int) -> np.ndarray:
        tau = self.ctrl.command_ahead(o.path, o.q, o.v, v_par, v_ahead, ahead, stamp_ns, o.applied)
        return _finite_torques(tau)

    def command_extrapolated(self, o: ArmObservation, v_par: float, stamp_ns: int, factor: float) -> np.ndarray:
        tau = self.ctrl.command_extrapolated(o.path, o.q, o.v, v_par, factor, stamp_ns, o.applied)
        return _finite_torques(tau)

    def reset(self) -> None:
        """A restarted plant: its mismatch is learnt again, nothing is extrapolated from before."""
        self.ctrl.last_torque = None
        if self.ctrl.observer is not None:
            self.ctrl.observer.reset()
