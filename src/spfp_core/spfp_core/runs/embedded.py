"""The embedded run: the plants and one team session per robot in one process, no DDS.

It is team.TeamSimulator in lockstep through an ideal in-memory transport: the same sessions (team/session.py)
the nodes run. Every control period dt: each member observes its own plant and sends its path state
(Assumption 2), each evaluates the tangential law on (eta^a, eta^b) for the config both agree on (the
scenario's schedule is requested of the arm's member ahead of each switch, as the launcher does), and the
plants integrate over dt with the commands held (zero-order hold). Every step is logged into preallocated
arrays (`RunLog`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from ..errors import ControlError
from ..robots.arm.control import ArmController
from ..robots.unicycle.control import MODE_STARTUP, UnicycleController
from ..robots.unicycle.model import UnicycleInput, UnicycleState, unicycle_step
from ..sync.constraints import Constraint
from ..sync.tangential import tangential_commands
from ..team.messages import ERROR, Outbox
from ..team.pair import arm_member, pair_settings, schedule_requests, unicycle_member
from ..team.plant import PlantSession, PlantStates, build_plants
from ..team.simulator import Listener, TeamSimulator
from .scenario import Scenario, active_constraint

# Columns of RunLog.data: name -> (first column, width).
_LAYOUT: dict[str, tuple[int, int]] = {}
for _name, _width in (
    ("t", 1), ("x", 4), ("u", 2), ("eta_a", 2), ("xi_a", 2), ("dist_a", 1), ("mode_a", 1),
    ("q", 4), ("qdot", 4), ("tau", 4), ("eta_b", 2), ("xi_b", 4), ("zeta_b", 2), ("dist_b", 1), ("y_b", 3),
    ("sync", 6), ("constraint", 1),
):  # fmt: skip
    _LAYOUT[_name] = (sum(w for _, w in _LAYOUT.values()), _width)
_COLUMNS = sum(w for _, w in _LAYOUT.values())


@dataclass
class RunLog:
    """Per-step records of a run (row k <-> time k dt) in one float matrix; SI units. Views by name:

    t; unicycle: x (n, 4), u (n, 2), eta_a (n, 2), xi_a (n, 2) = (l, x4 sin theta), dist_a, mode_a;
    manipulator: q, qdot, tau (n, 4), eta_b (n, 2), xi_b (n, 4), zeta_b (n, 2), dist_b, y_b (n, 3);
    sync (n, 6) = SYNC_FIELDS; constraint: index into `constraint_names`.
    """

    data: np.ndarray
    constraint_names: list[str]
    constraint_kinds: list[str]
    constraint_params: list[tuple[float, ...]]
    profile: tuple[float, float, float]
    joint_names: list[str]
    length_a: float
    length_b: float

    SYNC_FIELDS = ("g", "e1", "e2", "e_v", "v_ref", "grad_norm")

    def __getattr__(self, name: str) -> np.ndarray:
        if name not in _LAYOUT:
            raise AttributeError(name)
        col, width = _LAYOUT[name]
        view = self.data[:, col : col + width]
        if name in ("mode_a", "constraint"):
            return view[:, 0].astype(np.uint8)
        return view[:, 0] if width == 1 else view


class Team(Protocol):
    """Other controllers on the same plants (peers.py): commands from the states, the paper's path
    coordinates pa, pb (for their references) and the active constraint's name."""

    def commands(
        self, t: float, name: str, x: UnicycleState, q: np.ndarray, v: np.ndarray, pa: Any, pb: Any
    ) -> tuple[UnicycleInput, np.ndarray]: ...


class EmbeddedRun:
    """Builds plants and controllers from a scenario; `run` steps them to the end. With a `team`, the
    team's commands drive the plants instead of the paper's controllers, which then only observe (their
    path coordinates, G and e_v are logged all the same)."""

    def __init__(
        self,
        sc: Scenario,
        team: Callable[[EmbeddedRun], Team] | None = None,
        disturbance: Callable[[float, UnicycleState, UnicycleInput], UnicycleInput] | None = None,
    ) -> None:
        """disturbance(t, x, u) -> the unicycle input actually applied (an obstacle, a push: peers.py)."""
        self.sc = sc
        self.disturbance = disturbance
        self.curve_a, self.curve_b = sc.curves()
        self.x, self.arm_plant, self.nominal = build_plants(sc)
        self.uc = UnicycleController(self.curve_a, sc.unicycle_gains)
        self.ac = ArmController(self.nominal, self.curve_b, sc.arm_gains, sc.dt)
        self.names = list(sc.constraints)
        self.built: dict[str, Constraint] = {
            n: s.build(self.curve_a.length, self.curve_b.length) for n, s in sc.constraints.items()
        }
        self.joint_names = self.nominal.joint_names
        self.team = team(self) if team is not None else None

    def run(self, progress: Callable[[float], None] | None = None) -> RunLog:
        """Step the run to its end; ControlError if a member could not control a step (its reason)."""
        if self.team is not None or self.disturbance is not None:
            return self._run_observed(progress)
        sc = self.sc
        n = int(round(sc.duration * sc.control_rate)) + 1
        log = self._new_log(n)
        plant = PlantSession(sc, "lockstep", plants=(self.x, self.arm_plant, self.nominal))
        members = {
            0: unicycle_member(sc, pair_settings(sc, "lockstep", 0), self.uc),
            1: arm_member(sc, pair_settings(sc, "lockstep", 1), self.ac),
        }
        logger = _RunLogger(log.data, {name: i for i, name in enumerate(self.names)}, self.uc, n, progress)
        sim = TeamSimulator(_given(plant), {i: _given(m) for i, m in members.items()}, listener=logger)
        sim.requests = schedule_requests(sc)
        sim.run()
        logger.flush()
        if logger.k != n - 1:
            raise ControlError(f"the run stopped at step {logger.k} of {n - 1}")
        self.x = plant.x
        if progress is not None:
            progress(1.0)
        return log

    def _new_log(self, n: int) -> RunLog:
        sc = self.sc
        return RunLog(
            np.zeros((n, _COLUMNS)),
            self.names,
            [self.built[k].kind for k in self.names],
            [sc.constraints[k].flat_params() for k in self.names],
            (sc.profile.mean, sc.profile.amplitude, sc.profile.period),
            self.joint_names,
            self.curve_a.length,
            self.curve_b.length,
        )

    def _run_observed(self, progress: Callable[[float], None] | None) -> RunLog:
        """Other controllers (a `team`) drive the plants, and the paper's controllers only observe and evaluate
        the law on the same states; or a disturbance acts on the unicycle's input (peers.py). The central loop
        of the pair, kept for these baselines."""
        sc = self.sc
        dt, sub = sc.dt, sc.plant_substeps
        dt_ns = round(dt * 1e9)
        n = int(round(sc.duration * sc.control_rate)) + 1
        log = self._new_log(n)
        rows = log.data
        x, plant, uc, ac = self.x, self.arm_plant, self.uc, self.ac
        tick = max(1, n // 200)
        index = {name: i for i, name in enumerate(self.names)}
        for k in range(n):
            t = k * dt
            name = active_constraint(sc.schedule, t)
            pa = uc.observe(x)
            q, v = plant.q, plant.v
            pb = ac.observe(q, v)
            so = tangential_commands(
                self.built[name], (pa.eta1, pa.eta2), (pb.eta1, pb.eta2), t, sc.profile, sc.sync_gains,
                uc.mode == MODE_STARTUP,
            )  # fmt: skip
            if self.team is None:
                ua = uc.command(pa, so.va)
                tau = ac.command(pb, q, v, so.vb, k * dt_ns)
            else:
                ua, tau = self.team.commands(t, name, x, q, v, pa, pb)
            if self.disturbance is not None:
                ua = self.disturbance(t, x, ua)
            taus = tau.tolist()
            if not all(map(math.isfinite, (*ua, *taus))):
                raise FloatingPointError(f"non-finite command at t = {t:.4f} s: u_a = {ua}, tau = {taus}")
            rows[k] = (
                t, *x, *ua, pa.eta1, pa.eta2, pa.l, pa.xi2, pa.distance, uc.mode,
                *q.tolist(), *v.tolist(), *taus, pb.eta1, pb.eta2, *pb.xi, *pb.zeta, pb.distance, *pb.y,
                so.g, so.e1, so.e2, so.e_v, so.v_ref, so.grad_norm, index[name],
            )  # fmt: skip
            if k + 1 < n:
                x = unicycle_step(x, UnicycleInput(ua.u1, ua.u2), dt, sub)
                plant.step(tau, dt, sub)
            if progress is not None and k % tick == 0:
                progress(k / (n - 1))
        self.x = x
        if progress is not None:
            progress(1.0)
        return log


def _given(obj: Any) -> Callable[[], Any]:
    """A factory of `obj` itself (the embedded run restarts nothing)."""
    return lambda: obj


class _RunLogger(Listener):
    """Fills a RunLog's rows from the simulator's messages: row k when step k + 1's states go out."""

    def __init__(
        self, rows: np.ndarray, index: dict[str, int], uc: UnicycleController, n: int,
        progress: Callable[[float], None] | None,
    ) -> None:  # fmt: skip
        self.rows, self.index, self.uc, self.n, self.progress = rows, index, uc, n, progress
        self.tick = max(1, n // 200)
        self.k = -1
        self.states: PlantStates | None = None
        self.pa: Any = None
        self.pb: Any = None
        self.ua: Any = None
        self.tau: Any = None
        self.mode_a = 0
        self.status: Any = None

    def on_states(self, now: float, states: PlantStates) -> None:
        self.flush()
        self.k += 1
        self.states = states
        if self.progress is not None and self.k % self.tick == 0:
            self.progress(self.k / (self.n - 1))

    def on_output(self, now: float, member: int, out: Outbox) -> None:
        if out.observation is not None:
            if member == 0:
                self.pa = out.observation
            else:
                self.pb = out.observation.path
        if out.command is not None:
            if member == 0:
                self.ua, self.mode_a = out.command, self.uc.mode
            else:
                self.tau, self.status = out.command, out.status

    def on_log(self, now: float, who: str | int, level: int, text: str) -> None:
        if level == ERROR:
            raise ControlError(f"{who}: {text}")

    def flush(self) -> None:
        st = self.states
        if st is None:
            return
        pa, pb, so = self.pa, self.pb, self.status
        if pa is None or pb is None or self.ua is None or self.tau is None or so is None:
            raise ControlError(f"step {self.k} was not controlled")
        x, ua = st.unicycle, self.ua
        self.rows[self.k] = (
            st.stamp_ns * 1e-9, *x, *ua, pa.eta1, pa.eta2, pa.l, pa.xi2, pa.distance, self.mode_a,
            *st.q.tolist(), *st.v.tolist(), *self.tau.tolist(), pb.eta1, pb.eta2, *pb.xi, *pb.zeta, pb.distance,
            *pb.y, *so.values, self.index[so.constraint],
        )  # fmt: skip
        self.states = self.pa = self.pb = self.ua = self.tau = self.status = None
