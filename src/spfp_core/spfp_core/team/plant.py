"""The plant simulator's side of the loop, ROS-free: one simulated robot per member (team.bodies), the
paper's unicycle (1) and arm (2) of a scenario, or every member of a team.

- lockstep: step k's states are sent; the plants advance one control period only when every simulated
  robot's command stamped with step k has arrived, so a run is deterministic. Until then the states are sent
  again every `republish_period` [s of `now`]; a robot whose command does not come within `command_timeout`
  [s of `now`] gets its safe input (the unicycle brakes, the arm holds its pose) and is not waited for until
  its controller answers again.
- realtime: `tick` advances the plants with the latest commands, every control period of the caller's clock;
  a command older than `command_timeout` [s, simulated] is replaced by the safe input.
- follow_clock (realtime): the steps are taken as an external clock (a bag player's) reaches them.
- a recorder waited for (lockstep, `recorder_window` > 0): a step is not begun while the recorder's
  progress (the stamp through which it holds every stream's messages, `on_recorder_progress`) is more than
  `recorder_window` steps behind it, so the publishers never hold more unrecorded messages than that and
  lose none (the states are sent again every `republish_period` meanwhile); a recorder silent for
  `command_timeout` [s of `now`] while waited for is waited for no more.
Commands are saturated to the robots' limits (safety.py). Times `now` are passed in, never read.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..robots.arm.model import ArmKinematics, ArmModel, inverse_kinematics
from ..robots.arm.plant import ArmPlant
from ..robots.unicycle.model import UnicycleState
from ..runs.scenario import Scenario, Uncertainty
from ..runs.team_scenario import ArmMember, TeamScenario
from .bodies import ArmBody, Body, UnicycleBody

LOCKSTEP_COMMAND_WAIT = 6.0  # [s] default lockstep command_timeout: longer than the controllers' peer_wait
REALTIME_COMMAND_AGE = 0.05  # [s, simulated] default realtime command_timeout
MAX_CATCH_UP = 10  # follow_clock: steps taken at once when the clock moved on by several
LATENCY_RING = 64  # steps whose sending time is kept for the latency figures
LATENCY_MAX = 1_000_000  # latencies kept per robot (about 17 minutes at 1 kHz)
ROBOT_NAMES = ("unicycle", "manipulator")  # the pair's robots, members 0 and 1


def build_plants(sc: Scenario) -> tuple[UnicycleState, ArmPlant, ArmModel]:
    """The plants of a scenario at their initial state: (unicycle state, arm plant, nominal arm model).
    The arm plant's model carries the scenario's uncertainty; the nominal model is the controllers'."""
    nominal = ArmModel.from_urdf(sc.urdf)
    plant_model = uncertain_model(nominal, sc.uncertainty)
    q0 = inverse_kinematics(ArmKinematics(nominal), np.asarray(sc.arm_wrist_initial), np.asarray(sc.arm_q_guess))
    return sc.unicycle_initial, ArmPlant(plant_model, q0, np.asarray(sc.arm_qdot_initial)), nominal


def uncertain_model(nominal: ArmModel, u: Uncertainty) -> ArmModel:
    """The plant's model of an arm: the nominal one with the errors of `u` (a draw of its seed, or a corner
    of the box)."""
    if u.nominal:
        return nominal
    if u.corner is not None:
        sa, sd, sm = u.corner
        return nominal.perturbed(
            *(np.full(nominal.n, 1.0 + s * w) for s, w in ((sa, u.armature), (sd, u.damping), (sm, u.mass)))
        )
    return nominal.with_uncertainty(np.random.default_rng(u.seed), u.armature, u.damping, u.mass)


def pair_bodies(plants: tuple[UnicycleState, ArmPlant, ArmModel]) -> list[Body]:
    """The pair's robots from build_plants' (unicycle state, arm plant, nominal arm model)."""
    x, arm, nominal = plants
    return [UnicycleBody(ROBOT_NAMES[0], x), ArmBody(ROBOT_NAMES[1], arm, nominal)]


def team_bodies(team: TeamScenario, uncertain: bool = True) -> list[Body]:
    """Every member's robot at its initial state, in member order; `uncertain`: the arms' plants carry their
    members' errors (False: the nominal models)."""
    bodies: list[Body] = []
    for m in team.members:
        if not isinstance(m, ArmMember):
            bodies.append(UnicycleBody(m.name, m.initial))
            continue
        nominal = m.model()
        model = uncertain_model(nominal, m.uncertainty) if uncertain else nominal
        q0 = inverse_kinematics(ArmKinematics(nominal), np.asarray(m.wrist_in_base()), np.asarray(m.q_guess))
        bodies.append(ArmBody(m.name, ArmPlant(model, q0, np.asarray(m.qdot)), nominal))
    return bodies


class PlantStates:
    """Step k's states, one per member in member order (`members`: a unicycle's UnicycleState, an arm's
    ArmState with the torque it held over the last period, None before the first step) and each member's
    commanded turn rate [rad/s] (a unicycle's, for its odometry's twist; 0 for an arm)."""

    __slots__ = ("members", "republished", "stamp_ns", "turn_rates")

    def __init__(self, stamp_ns: int, members: list[Any], turn_rates: list[float], republished: bool) -> None:
        self.stamp_ns, self.members, self.turn_rates, self.republished = stamp_ns, members, turn_rates, republished

    # the pair's layout: member 0 the unicycle, member 1 the arm
    @property
    def unicycle(self) -> UnicycleState:
        return self.members[0]

    @property
    def u2(self) -> float:
        return self.turn_rates[0]

    @property
    def q(self) -> np.ndarray:
        return self.members[1].q

    @property
    def v(self) -> np.ndarray:
        return self.members[1].v

    @property
    def applied(self) -> list[float]:
        a = self.members[1].applied
        return [] if a is None else a.tolist()


class PlantSession:
    def __init__(
        self,
        sc: Scenario | TeamScenario,
        mode: str = "lockstep",
        robots: Sequence[bool] | None = None,
        command_timeout: float = 0.0,
        republish_period: float = 0.2,
        follow_clock: bool = False,
        plants: tuple[UnicycleState, ArmPlant, ArmModel] | None = None,
        recorder_window: int = 0,
        bodies: Sequence[Body] | None = None,
    ) -> None:
        """sc: the pair's scenario, or a team's (its robots team_bodies'); robots: which members' robots are
        simulated, one flag per member (None: all); plants: the pair's (unicycle state, arm plant, nominal arm
        model) to start from (None: the scenario's); bodies: the robots to start from, in member order (None:
        the scenario's); recorder_window: lockstep, the steps a recorder may lag behind (0: none waited for)."""
        if mode not in ("lockstep", "realtime"):
            raise ConfigError("mode", f"must be lockstep or realtime, got {mode!r}")
        if bodies is None:
            if isinstance(sc, TeamScenario):
                bodies = team_bodies(sc)
            else:
                bodies = pair_bodies(plants if plants is not None else build_plants(sc))
        self.bodies: list[Body] = list(bodies)
        n = len(self.bodies)
        flags = [True] * n if robots is None else [bool(r) for r in robots]
        if len(flags) != n:
            raise ConfigError("robots", f"must give one flag per member ({n}), got {len(flags)}")
        if not any(flags):
            raise ConfigError("robots", "must name at least one of " + ", ".join(b.name for b in self.bodies))
        if follow_clock and mode != "realtime":
            raise ConfigError("follow_clock", "needs mode realtime (in lockstep the plant owns the clock)")
        if not command_timeout >= 0:
            raise ConfigError("command_timeout", f"must be >= 0 s, got {command_timeout}")
        if recorder_window < 0 or (recorder_window and mode != "lockstep"):
            raise ConfigError("recorder_window", f"must be 0, or > 0 steps in lockstep; got {recorder_window}")
        self.sc, self.mode, self.robots, self.follow_clock = sc, mode, tuple(flags), follow_clock
        arms = [b for b in self.bodies if isinstance(b, ArmBody)]
        self.names: list[str] = list(arms[0].joint_names) if arms else []  # the (pair's) arm's joints
        default = LOCKSTEP_COMMAND_WAIT if mode == "lockstep" else REALTIME_COMMAND_AGE
        self.command_timeout = command_timeout or default
        self.republish_period = republish_period
        self.dt_ns = int(round(1e9 / sc.control_rate))
        self.dt, self.substeps = sc.dt, sc.plant_substeps
        self.steps = int(round(sc.duration * sc.control_rate))
        self.k = self.k_start = 0
        self.k_end = self.steps
        self.clock_ns: int | None = None
        self.started = self.finished = self.failed = False
        self.safe = [False] * n  # robot driven by its safe input (no recent command)
        self.safe_steps = [0] * n
        self._safe_from = [0] * n  # lockstep: the step whose command a robot in its safe input missed [ns]
        self.clipped = self.republished = self.dropped = 0
        self.cmd_stamp = [-1] * n
        self._waiting_since = self._last_publish = 0.0
        self._published_k = -1
        self._sent_at: list[tuple[int, float]] = [(-1, 0.0)] * LATENCY_RING
        self.latency: list[list[float]] = [[] for _ in range(n)]  # state-to-command [s of `now`] per robot
        # per robot, the age [ns, simulated] of the command applied from each step's state: the command
        # latency d a controller's command_latency covers (0 in lockstep); its sum, count and largest
        self.command_age = [[0, 0, 0] for _ in range(n)]
        self.logs: list[tuple[int, str]] = []  # (level 0 info / 1 warning / 2 error, text), drained by the adapter
        self.recorder_window = recorder_window
        self.recorded_ns = -1  # the recorder's progress: every stream's messages up to this stamp are in
        self._recorder_heard = 0.0  # `now` of its last progress (or of the wait's start)
        self.recorder_held = False  # a step waits for the recorder
        self.recorder_waits = 0  # steps that waited for it

    # the pair's robots (member 0 the unicycle, member 1 the arm)
    @property
    def x(self) -> UnicycleState:
        b = self.bodies[0]
        assert isinstance(b, UnicycleBody)
        return b.x

    @property
    def arm(self) -> ArmPlant:
        b = self.bodies[1]
        assert isinstance(b, ArmBody)
        return b.plant

    # --- inputs -------------------------------------------------------------------------------------
    def start(self, now: float) -> PlantStates | None:
        """Step 0's states (following a clock: the clock's step, once it has one)."""
        if self.follow_clock:
            if self.clock_ns is None:
                return None
            self.k = self.k_start = self.clock_ns // self.dt_ns
            self.k_end = self.k + self.steps
        self.started = True
        return self._states(now)

    def on_command(self, r: int, ns: int, value: Any, now: float) -> PlantStates | None:
        """Member r's command stamped `ns` (a unicycle's UnicycleInput, an arm's torques [N m]), held within
        its robot's limits; the next step's states once every command of the step is in (lockstep)."""
        self.clipped += self.bodies[r].command(value)
        return self._commanded(r, ns, now)

    def on_unicycle_command(self, ns: int, u1: float, u2: float, now: float, r: int = 0) -> PlantStates | None:
        """on_command of the unicycle of member r (the pair's: 0) with (u1 [m/s^2], u2 [rad/s])."""
        b = self.bodies[r]
        if not isinstance(b, UnicycleBody):
            raise ConfigError("member", f"{b.name} is not a unicycle")
        self.clipped += b.command_u(u1, u2)
        return self._commanded(r, ns, now)

    def on_arm_command(self, ns: int, tau: np.ndarray, now: float) -> PlantStates | None:
        """The pair's arm (member 1): on_command with its torques [N m]."""
        return self.on_command(1, ns, tau, now)

    def on_recorder_progress(self, ns: int, now: float) -> PlantStates | None:
        """The recorder holds every stream's messages up to stamp `ns`; a step held for it may begin."""
        if ns > self.recorded_ns:
            self.recorded_ns = ns
        self._recorder_heard = now
        return self._maybe_step(now) if self.recorder_held else None

    def _recorder_behind(self, need_ns: int, now: float) -> bool:
        """Lockstep with a recorder waited for: it does not yet hold every stream up to stamp `need_ns` (to
        begin step k + 1, step k + 1 - window; to end, the last step)."""
        if not self.recorder_window:
            return False
        if need_ns <= self.recorded_ns:
            self.recorder_held = False
            return False
        if not self.recorder_held:
            self.recorder_held, self._recorder_heard = True, max(self._recorder_heard, now)
            self.recorder_waits += 1
        elif now - self._recorder_heard > self.command_timeout:
            t = self.k * self.dt_ns * 1e-9
            self.logs.append((1, f"no progress from the recorder for {self.command_timeout:g} s at t = {t:.3f} s: "
                                 "not waited for any more (the bag will miss messages)"))  # fmt: skip
            self.recorder_window, self.recorder_held = 0, False
            return False
        return True

    def on_clock(self, ns: int) -> None:
        if self.clock_ns is not None and ns < self.clock_ns:
            self.logs.append((1, "/clock went backwards (a bag played again?): ignored"))
            return
        self.clock_ns = ns

    def poll(self, now: float) -> PlantStates | None:
        """Lockstep: the command timeout, else the republishing of the awaited step's states."""
        if not self.started or self.finished or self.mode != "lockstep":
            return None
        if self.recorder_held:  # every command is in: only the recorder is waited for (or given up on) ...
            out = self._maybe_step(now)
            if out is None and self.recorder_held and now - self._last_publish > self.republish_period:
                return self._states(now)  # ... and the controllers' watchdogs hear the plant meanwhile
            return out
        if now - self._waiting_since > self.command_timeout:
            return self._command_timed_out(now)
        if now - self._last_publish > self.republish_period:
            return self._states(now)
        return None

    def tick(self, now: float) -> PlantStates | None:
        """Realtime: one control period with the latest commands (none yet: the states again)."""
        if self.finished:
            return None
        if self._have_commands():
            self._advance()
        return self._states(now)

    def follow(self, now: float) -> list[PlantStates]:
        """follow_clock: the steps the clock has reached. Before the first commands, and after a jump of the
        clock by more than MAX_CATCH_UP steps (a stalled player), the plant's time is re-anchored to the clock
        instead of integrating a backlog with a stale command."""
        if self.clock_ns is None or self.finished:
            return []
        behind = self.clock_ns // self.dt_ns - self.k
        if behind <= 0:
            return []
        if not self._have_commands() or behind > MAX_CATCH_UP:
            if self._have_commands():
                self.logs.append((1, f"/clock jumped {behind} steps ahead: re-anchored"))
            self.k = min(self.clock_ns // self.dt_ns, self.k_end)
            out = [s for s in (self._states(now),) if s is not None]
            if self.k >= self.k_end:
                self.finished = True
            return out
        out = []
        for _ in range(behind):
            s = self.tick(now)
            if s is not None:
                out.append(s)
        return out

    def next_wake(self) -> float | None:
        if not self.started or self.finished or self.mode != "lockstep":
            return None
        if self.recorder_held:
            return self._recorder_heard + self.command_timeout
        return min(self._waiting_since + self.command_timeout, self._last_publish + self.republish_period)

    # --- stepping -----------------------------------------------------------------------------------
    def _commanded(self, r: int, ns: int, now: float) -> PlantStates | None:
        self.cmd_stamp[r] = ns
        k = ns // self.dt_ns
        sent_k, sent_t = self._sent_at[k % LATENCY_RING]
        if sent_k == k and len(self.latency[r]) < LATENCY_MAX:
            self.latency[r].append(now - sent_t)
        return self._maybe_step(now)

    def _maybe_step(self, now: float) -> PlantStates | None:
        if self.mode != "lockstep" or not self.started or self.finished:
            return None
        stamp = self.k * self.dt_ns
        for r, on in enumerate(self.robots):
            if on and self.safe[r] and self.cmd_stamp[r] >= self._safe_from[r]:
                # its controller answers again (the step it missed, or one since): waited for from now on, so
                # that it catches up with the plant instead of the plant running ahead of it
                self._set_safe(r, False)
        if any(on and self.cmd_stamp[r] != stamp and not self.safe[r] for r, on in enumerate(self.robots)):
            return None
        if self.k >= self.k_end:  # the last step answered: its path states and statuses are out, the run ends
            if not self._recorder_behind(self.k * self.dt_ns, now):  # once the recorder holds them too
                self.finished = True
            return None
        if self._recorder_behind((self.k + 1 - self.recorder_window) * self.dt_ns, now):
            return None
        self._advance()
        return self._states(now)

    def _command_timed_out(self, now: float) -> PlantStates | None:
        """Lockstep: a command of step k did not come within the timeout: its robot gets the safe input (and
        is not waited for) until its controller answers again. A controller that never answered is waited for."""
        stamp = self.k * self.dt_ns
        for r, on in enumerate(self.robots):
            if on and 0 <= self.cmd_stamp[r] != stamp and not self.safe[r]:
                self._safe_from[r] = stamp
                self._set_safe(r, True)
        self._waiting_since = now
        return self._maybe_step(now)

    def _set_safe(self, r: int, on: bool) -> None:
        self.safe[r] = on
        t = self.k * self.dt_ns * 1e-9
        b = self.bodies[r]
        if on:
            self.logs.append((1, f"no command for the {b.name} at t = {t:.3f} s: {b.safe_action}"))
        else:
            b.release()
            self.logs.append((0, f"commands for the {b.name} are back at t = {t:.3f} s"))

    def _have_commands(self) -> bool:
        return all(not on or b.has_command() for b, on in zip(self.bodies, self.robots))

    def _advance(self) -> None:
        dt, sub = self.dt, self.substeps
        stamp = self.k * self.dt_ns
        if self.mode == "realtime":  # a command older than the timeout (simulated time) is not used
            for r, on in enumerate(self.robots):
                stale = stamp - self.cmd_stamp[r] > self.command_timeout * 1e9
                if on and stale != self.safe[r]:
                    self._set_safe(r, stale)
        for r, on in enumerate(self.robots):
            if on and not self.safe[r] and self.cmd_stamp[r] >= 0:
                age, rec = stamp - self.cmd_stamp[r], self.command_age[r]
                rec[0], rec[1], rec[2] = rec[0] + age, rec[1] + 1, max(rec[2], age)
        for r, on in enumerate(self.robots):
            if on and self.bodies[r].advance(self.safe[r], dt, sub):
                self.safe_steps[r] += 1
        self.k += 1
        if self.k >= self.k_end and self.mode != "lockstep":  # lockstep ends once the last step is answered
            self.finished = True

    def _states(self, now: float) -> PlantStates | None:
        """Step k's states to send; None (and the run failed) if the integration blew up."""
        if not all(b.finite() for b in self.bodies):
            self.logs.append((2, f"plant state not finite at t = {self.k * self.dt_ns * 1e-9:.3f} s: stopping"))
            self.finished = self.failed = True
            return None
        republished = self._published_k == self.k
        self._last_publish = now
        self._sent_at[self.k % LATENCY_RING] = (self.k, now)
        if not republished:
            self._published_k, self._waiting_since = self.k, now
        elif self.mode == "lockstep":
            self.republished += 1
        members = [b.sensed() for b in self.bodies]
        return PlantStates(self.k * self.dt_ns, members, [b.turn_rate() for b in self.bodies], republished)

    def report(self) -> list[tuple[str, int, str, dict]]:
        """/diagnostics: one status per simulated robot (name, level 0/1/2, message, values)."""
        out = []
        for r, on in enumerate(self.robots):
            if not on:
                continue
            if not self.started:
                level, msg = 0, "waiting for subscribers"
            elif self.safe[r]:
                level, msg = 1, "no recent command: " + self.bodies[r].safe_status
            else:
                level, msg = 0, "commanded"
            values = {
                "t [s]": f"{self.k * self.dt_ns * 1e-9:.3f}", "mode": self.mode, "safe_input": self.safe[r],
                "safe_steps": self.safe_steps[r], "command_timeout [s]": self.command_timeout,
                "dropped_commands": self.dropped, "clipped_commands": self.clipped,
                "republished_states": self.republished,
                **self.command_age_values(r),
            }  # fmt: skip
            out.append((self.bodies[r].name, level, msg, values))
        return out

    def command_age_values(self, r: int) -> dict[str, float]:
        """Robot r's command age [s, simulated]: how old the command applied from a step's state was (the
        latency of its controller's command_latency parameter), mean and largest."""
        total, n, top = self.command_age[r]
        return {"command_age_mean [s]": total / n * 1e-9 if n else 0.0, "command_age_max [s]": top * 1e-9}
