"""The plant and one session per member in one process, their messages through an in-memory Transport, in
simulated time: `now` is a virtual wall clock that only the simulator advances. Faults (a member or the plant
killed, restarted, stalled) are scheduled on that clock. Everything is deterministic for a given seed.

Lockstep: the plant sends step k's states `step_time` [s] after the last command of step k-1 arrived (0: the
embedded run, where no virtual time passes unless somebody waits). Realtime: the plant ticks every control
period of `now` with the latest commands.
"""

from __future__ import annotations

import heapq
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from mypy_extensions import mypyc_attr

from ..errors import ConfigError
from .messages import Outbox
from .plant import PlantSession, PlantStates
from .robots import ArmState
from .session import MemberSession
from .transport import Transport

PLANT = "plant"
_DELIVER, _WAKE, _PLANT_WAKE, _TICK, _FAULT = range(5)
WAKE_SLACK = 1e-6  # [s] a watchdog is polled this long after it is due (its comparisons are strict)


@dataclass(frozen=True)
class Fault:
    """At `at` [s of the simulator's now]: "kill", "restart" or "stall" (for `duration` [s]) `who`: the
    plant ("plant") or a member's index. A stalled process receives nothing until the stall ends, then
    everything that arrived meanwhile, in order; a killed one loses what arrives; a restarted one starts
    anew (a member with a fresh session, the plant from its initial state at time 0)."""

    at: float
    kind: str
    who: str | int
    duration: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in ("kill", "restart", "stall"):
            raise ConfigError("fault.kind", f"must be kill, restart or stall, got {self.kind!r}")
        if not self.at >= 0.0 or not self.duration >= 0.0:
            raise ConfigError("fault.at", f"times must be >= 0 s, got at={self.at!r}, duration={self.duration!r}")


@mypyc_attr(allow_interpreted_subclasses=True)
class Listener:
    """What a run shows its observer (nothing by default): the plant's states as they go out, each member's
    output and every log line, with the simulator's `now` [s]."""

    def on_states(self, now: float, states: PlantStates) -> None:
        pass

    def on_output(self, now: float, member: int, out: Outbox) -> None:
        pass

    def on_log(self, now: float, who: str | int, level: int, text: str) -> None:
        pass


class _Process:
    def __init__(self) -> None:
        self.alive = True
        self.stalled_until = 0.0
        self.wake_token = 0
        self.wake_at: float | None = None  # the watchdog poll in the queue (a later one is pushed when it fires)
        self.generation = 0  # realtime plant: ticks of an earlier life are void


class TeamSimulator:
    """plant_factory() -> PlantSession; member_factories[i]() -> the MemberSession of member i (called again
    for a restart). The plant's robot r is member r's (0 the unicycle, 1 the arm)."""

    def __init__(
        self,
        plant_factory: Callable[[], PlantSession],
        member_factories: dict[int, Callable[[], MemberSession]],
        transport: Transport | None = None,
        faults: Sequence[Fault] = (),
        step_time: float = 0.0,
        listener: Listener | None = None,
    ) -> None:
        self.plant_factory, self.member_factories = plant_factory, member_factories
        self.transport = transport or Transport()
        self.faults, self.step_time, self.listener = sorted(faults, key=lambda f: f.at), step_time, listener
        self.plant = plant_factory()
        self.mode = self.plant.mode
        self.members = {i: f() for i, f in member_factories.items()}
        self.procs: dict[str | int, _Process] = {PLANT: _Process(), **{i: _Process() for i in self.members}}
        self.period = self.plant.dt_ns * 1e-9
        # lockstep through an ideal transport with no step time and no faults: `now` never leaves 0, so no
        # watchdog can come due and none is scheduled (a step nobody answers ends the run)
        self._timeless = self.mode == "lockstep" and self.transport.ideal and step_time == 0.0 and not faults
        self.now = 0.0
        self._queue: list[tuple[float, int, int, Any, Any]] = []
        self._now_queue: deque[tuple[int, Any, Any]] = deque()  # events due at `now`, in the order sent
        self._seq = 0
        self._last_path_at: dict[int, float] = {}  # realtime: arrival of the newest teammate path state
        self._deadline_missed: dict[int, float] = {}
        self.deadline_misses: dict[int, int] = {i: 0 for i in self.members}
        # (switch time [s], member, version-less config): requested of the member SWITCH_LEAD_S (simulated)
        # before it takes effect, with switch_time set, as the launcher does through the parameter service
        self.requests: list[tuple[float, int, Any]] = []
        self.switch_lead = 1.0

    # --- the loop -----------------------------------------------------------------------------------
    def run(self, until: float | None = None, max_events: int = 50_000_000) -> None:
        """Run until the plant's run is over (or `until` [s of now]; or `max_events`, then RuntimeError)."""
        for f in self.faults:
            self._push(f.at, _FAULT, f, None)
        self._send_states(self.plant.start(0.0), 0.0)
        if self.mode == "realtime":
            self._push(self.period, _TICK, 0, None)
        q, nq = self._queue, self._now_queue
        pop, take = heapq.heappop, nq.popleft
        for _ in range(max_events):
            if nq:
                kind, a, b = take()
                t = self.now
            elif q:
                t, _, kind, a, b = pop(q)
                if until is not None and t > until:
                    return
                self.now = t
            else:
                return
            if kind == _DELIVER:
                self._deliver(t, a, b)
            elif kind == _WAKE:
                self._wake(t, a, b)
            elif kind == _PLANT_WAKE:
                self._plant_wake(t, a)
            elif kind == _TICK:
                self._tick(t, a)
            else:
                self._fault(t, a)
            if self.plant is not None and self.plant.finished and self.procs[PLANT].alive:
                self._drain_logs(PLANT)
                return
        raise RuntimeError(f"the simulation did not end within {max_events} events")

    def _push(self, t: float, kind: int, a: Any, b: Any) -> None:
        if t <= self.now:
            self._now_queue.append((kind, a, b))
            return
        self._seq += 1
        heapq.heappush(self._queue, (t, self._seq, kind, a, b))

    def _deferred(self, who: str | int, t: float, kind: int, a: Any, b: Any) -> bool:
        """A stalled process takes its input when the stall ends; a dead one never."""
        p = self.procs[who]
        if not p.alive:
            return True
        if t < p.stalled_until:
            self._push(p.stalled_until, kind, a, b)
            return True
        return False

    # --- deliveries ---------------------------------------------------------------------------------
    def _deliver(self, t: float, dst: str | int, msg: tuple) -> None:
        if self._deferred(dst, t, _DELIVER, dst, msg):
            return
        if dst == PLANT:
            _, member, stamp, value = msg
            plant = self.plant
            if member == 0:
                states = plant.on_unicycle_command(stamp, float(value.u1), float(value.u2), t)
            else:
                states = plant.on_arm_command(stamp, value, t)
            self._drain_logs(PLANT)
            if states is not None:
                self._send_states(states, t + self.step_time)
            self._schedule_plant_wake()
            return
        assert isinstance(dst, int)
        session = self.members[dst]
        if msg[0] == "state":
            st: PlantStates = msg[1]
            if dst == 0:
                out = session.on_plant_state(st.stamp_ns, st.unicycle, t)
            else:
                applied = np.array(st.applied) if len(st.applied) == len(st.q) else None
                out = session.on_plant_state(st.stamp_ns, ArmState(st.q, st.v, applied), t)
        else:
            _, src, path = msg
            self._last_path_at[dst] = t
            out = session.on_teammate(src, path.state, path.config, t)
        self._emit(dst, out, t)

    def _emit(self, member: int, out: Outbox, t: float) -> None:
        if self.listener is not None:
            self.listener.on_output(t, member, out)
            for level, text in out.logs:
                self.listener.on_log(t, member, level, text)
        tr = self.transport
        if out.path is not None:
            for other in self.members:
                if other != member:
                    at = tr.arrival(member, other, t)
                    if at is not None:
                        self._push(at, _DELIVER, other, ("path", member, out.path))
        if out.command is not None:
            at = tr.arrival(member, PLANT, t)
            if at is not None:
                self._push(at, _DELIVER, PLANT, ("cmd", member, out.command_stamp, out.command))
        self._schedule_wake(member)

    def _send_states(self, states: PlantStates | None, t: float) -> None:
        if states is None:
            return
        while self.requests and states.stamp_ns * 1e-9 + self.switch_lead + 1e-12 >= self.requests[0][0]:
            switch_at, asked, cfg = self.requests.pop(0)
            if self.procs[asked].alive:
                self.members[asked].request(cfg, switch_time=switch_at)
        if self.listener is not None and not states.republished:
            self.listener.on_states(t, states)
        for member in self.members:
            if self.plant.robots[member]:
                at = self.transport.arrival(PLANT, member, t)
                if at is not None:
                    self._push(at, _DELIVER, member, ("state", states))

    # --- watchdogs and ticks ------------------------------------------------------------------------
    def _schedule_wake(self, member: int) -> None:
        """A poll of the member's watchdogs when they are due; one in the queue at a time (a wake that finds
        nothing due pushes the next)."""
        if self._timeless:
            return
        w = self.members[member].next_wake()
        p = self.procs[member]
        if w is not None and (p.wake_at is None or w + WAKE_SLACK < p.wake_at):
            p.wake_token += 1
            p.wake_at = max(w + WAKE_SLACK, self.now)
            self._push(p.wake_at, _WAKE, member, p.wake_token)

    def _wake(self, t: float, member: int, token: int) -> None:
        p = self.procs[member]
        if token != p.wake_token or self._deferred(member, t, _WAKE, member, token):
            return
        p.wake_at = None
        self._emit(member, self.members[member].poll(t), t)

    def _schedule_plant_wake(self) -> None:
        if self.plant is None or self._timeless:
            return
        w = self.plant.next_wake()
        p = self.procs[PLANT]
        if w is not None and (p.wake_at is None or w + WAKE_SLACK < p.wake_at):
            p.wake_token += 1
            p.wake_at = max(w + WAKE_SLACK, self.now)
            self._push(p.wake_at, _PLANT_WAKE, p.wake_token, None)

    def _plant_wake(self, t: float, token: int) -> None:
        p = self.procs[PLANT]
        if token != p.wake_token or self._deferred(PLANT, t, _PLANT_WAKE, token, None):
            return
        p.wake_at = None
        states = self.plant.poll(t)
        self._drain_logs(PLANT)
        self._send_states(states, t)
        self._schedule_plant_wake()

    def _tick(self, t: float, generation: int) -> None:
        p = self.procs[PLANT]
        if generation != p.generation or not p.alive:
            return
        if t < p.stalled_until:  # a stalled plant does not catch up: it ticks on from the stall's end
            self._push(p.stalled_until, _TICK, generation, None)
            return
        self._send_states(self.plant.tick(t), t)
        self._drain_logs(PLANT)
        self._check_deadlines(t)
        self._push(t + self.period, _TICK, generation, None)

    def _check_deadlines(self, t: float) -> None:
        """Realtime: the readers' QoS deadline on teammates' path states (peer_timeout of `now`)."""
        for i, session in self.members.items():
            last = self._last_path_at.get(i)
            if last is None or not self.procs[i].alive or t < self.procs[i].stalled_until:
                continue
            gap = t - last
            if gap > session.s.peer_timeout_ns * 1e-9 and self._deadline_missed.get(i) != last:
                self._deadline_missed[i] = last
                self.deadline_misses[i] += 1
                self._emit(i, session.on_deadline_missed(self.deadline_misses[i], t), t)

    # --- faults -------------------------------------------------------------------------------------
    def _fault(self, t: float, f: Fault) -> None:
        p = self.procs[f.who]
        if self.listener is not None:
            self.listener.on_log(t, f.who, 1, f"fault: {f.kind} {f.who}")
        if f.kind == "stall":
            p.stalled_until = max(p.stalled_until, t + f.duration)
        elif f.kind == "kill":
            p.alive, p.wake_at = False, None
            p.wake_token += 1
            p.generation += 1
        elif f.who == PLANT:
            p.alive, p.stalled_until, p.wake_at = True, 0.0, None
            p.wake_token += 1
            p.generation += 1
            self.plant = self.plant_factory()
            self._send_states(self.plant.start(t), t)
            if self.mode == "realtime":
                self._push(t + self.period, _TICK, p.generation, None)
            self._schedule_plant_wake()
        else:
            who = int(f.who)
            p.alive, p.stalled_until, p.wake_at = True, 0.0, None
            p.wake_token += 1
            self.members[who] = self.member_factories[who]()
            self._last_path_at.pop(who, None)

    def _drain_logs(self, who: str | int) -> None:
        plant = self.plant
        if plant is None or not plant.logs:
            return
        if self.listener is not None:
            for level, text in plant.logs:
                self.listener.on_log(self.now, who, level, text)
        plant.logs.clear()
