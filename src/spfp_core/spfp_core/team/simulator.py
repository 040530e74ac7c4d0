"""The plant and one session per member in one process, their messages through an in-memory Transport, in
simulated time: `now` is a virtual wall clock that only the simulator advances. Faults (a member or the plant
killed, restarted, stalled) are scheduled on that clock. Everything is deterministic for a given seed.

Lockstep: the plant sends step k's states `step_time` [s] after the last command of step k-1 arrived (0: the
embedded run, where no virtual time passes unless somebody waits). Realtime: the plant ticks every control
period of `now` with the latest commands.
"""

from __future__ import annotations

import heapq
import math
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from ..errors import ConfigError
from ..subclassable import mypyc_attr
from .messages import Outbox, PathOut
from .plant import PlantSession, PlantStates
from .session import MemberSession
from .transport import Transport

PLANT = "plant"  # the plant's name in faults, logs and the transport's links
_P = -1  # the plant's index among the processes
_STATE, _PATH, _CMD, _WAKE, _PLANT_WAKE, _TICK, _FAULT = range(7)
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


class _Event:
    """What happens to process `dst` (a member's index, or _P): a delivery (_STATE of the plant's `states`,
    _PATH of member `src`'s `path`, _CMD of member `src`'s command `value` stamped `stamp`), a watchdog poll
    or a realtime tick (`token`: the poll's or the plant's life's), a fault."""

    __slots__ = ("dst", "fault", "kind", "path", "src", "stamp", "states", "token", "value")

    def __init__(
        self, kind: int, dst: int, src: int = 0, states: PlantStates | None = None, path: PathOut | None = None,
        stamp: int = 0, value: Any = None, token: int = 0, fault: Fault | None = None,
    ) -> None:  # fmt: skip
        self.kind, self.dst, self.src, self.states, self.path = kind, dst, src, states, path
        self.stamp, self.value, self.token, self.fault = stamp, value, token, fault


def _index(who: str | int) -> int:
    return _P if who == PLANT else int(who)


def _name(index: int) -> str | int:
    return PLANT if index == _P else index


class TeamSimulator:
    """plant_factory() -> PlantSession; member_factories[i]() -> the MemberSession of member i (called again
    for a restart). The plant's robot r is member r's."""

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
        self.plant: PlantSession = plant_factory()
        self.mode = self.plant.mode
        self.members: dict[int, MemberSession] = {i: f() for i, f in member_factories.items()}
        self.procs: dict[int, _Process] = {_P: _Process(), **{i: _Process() for i in self.members}}
        self.period = self.plant.dt_ns * 1e-9
        # lockstep through an ideal transport with no step time and no faults: `now` never leaves 0, so no
        # watchdog can come due and none is scheduled (a step nobody answers ends the run)
        self._timeless = self.mode == "lockstep" and self.transport.ideal and step_time == 0.0 and not faults
        self._ideal = self.transport.ideal
        self.now = 0.0
        self._queue: list[tuple[float, int, _Event]] = []
        self._now_queue: deque[_Event] = deque()  # events due at `now`, in the order sent
        self._seq = 0
        self._last_path_at: dict[int, float] = {}  # realtime: arrival of the newest teammate path state
        self._deadline_missed: dict[int, float] = {}
        self.deadline_misses: dict[int, int] = {i: 0 for i in self.members}
        # (switch time [s], member, version-less config): requested of the member SWITCH_LEAD_S (simulated)
        # before it takes effect, with switch_time set, as the launcher does through the parameter service;
        # the next one only once the previous has taken effect (a member holds one pending switch)
        self.requests: list[tuple[float, int, Any]] = []
        self.switch_lead = 1.0
        self._requested_switch = -math.inf

    # --- the loop -----------------------------------------------------------------------------------
    def run(self, until: float | None = None, max_events: int = 50_000_000) -> None:
        """Run until the plant's run is over (or `until` [s of now]; or `max_events`, then RuntimeError)."""
        for f in self.faults:
            self._push(f.at, _Event(_FAULT, _index(f.who), fault=f))
        self._send_states(self.plant.start(0.0), 0.0)
        if self.mode == "realtime":
            self._push(self.period, _Event(_TICK, _P, token=0))
        q, nq = self._queue, self._now_queue
        plant_proc = self.procs[_P]
        for _ in range(max_events):
            if nq:
                ev = nq.popleft()
                t = self.now
            elif q:
                t, _, ev = heapq.heappop(q)
                if until is not None and t > until:
                    return
                self.now = t
            else:
                return
            kind = ev.kind
            if kind in (_STATE, _PATH):
                self._deliver(t, ev)
            elif kind == _CMD:
                self._command(t, ev)
            elif kind == _WAKE:
                self._wake(t, ev)
            elif kind == _PLANT_WAKE:
                self._plant_wake(t, ev)
            elif kind == _TICK:
                self._tick(t, ev)
            else:
                self._fault(t, ev)
            if self.plant.finished and plant_proc.alive:
                self._drain_logs()
                return
        raise RuntimeError(f"the simulation did not end within {max_events} events")

    def _push(self, t: float, ev: _Event) -> None:
        if t <= self.now:
            self._now_queue.append(ev)
            return
        self._seq += 1
        heapq.heappush(self._queue, (t, self._seq, ev))

    def _deferred(self, t: float, ev: _Event) -> bool:
        """A stalled process takes its input when the stall ends; a dead one never."""
        p = self.procs[ev.dst]
        if not p.alive:
            return True
        if t < p.stalled_until:
            self._push(p.stalled_until, ev)
            return True
        return False

    def _arrival(self, sender: int, receiver: int, t: float) -> float | None:
        if self._ideal:  # (what Transport.arrival answers, without its generic keys)
            self.transport.sent += 1
            return t
        return self.transport.arrival(_name(sender), _name(receiver), t)

    # --- deliveries ---------------------------------------------------------------------------------
    def _command(self, t: float, ev: _Event) -> None:
        if self._deferred(t, ev):
            return
        states = self.plant.on_command(ev.src, ev.stamp, ev.value, t)
        self._drain_logs()
        if states is not None:
            self._send_states(states, t + self.step_time)
        self._schedule_plant_wake()

    def _deliver(self, t: float, ev: _Event) -> None:
        if self._deferred(t, ev):
            return
        dst = ev.dst
        session = self.members[dst]
        if ev.kind == _STATE:
            st = ev.states
            assert st is not None
            out = session.on_plant_state(st.stamp_ns, st.members[dst], t)
        else:
            path = ev.path
            assert path is not None
            self._last_path_at[dst] = t
            out = session.on_teammate(ev.src, path.state, path.config, t)
        self._emit(dst, out, t)

    def _emit(self, member: int, out: Outbox, t: float) -> None:
        listener = self.listener
        if listener is not None:
            listener.on_output(t, member, out)
            for level, text in out.logs:
                listener.on_log(t, member, level, text)
        path = out.path
        if path is not None:
            for other in self.members:
                if other != member:
                    at = self._arrival(member, other, t)
                    if at is not None:
                        self._push(at, _Event(_PATH, other, src=member, path=path))
        if out.command is not None:
            at = self._arrival(member, _P, t)
            if at is not None:
                self._push(at, _Event(_CMD, _P, src=member, stamp=out.command_stamp, value=out.command))
        if not self._timeless:
            self._schedule_wake(member)

    def _send_states(self, states: PlantStates | None, t: float) -> None:
        if states is None:
            return
        now = states.stamp_ns * 1e-9
        while self.requests and now + self.switch_lead + 1e-12 >= self.requests[0][0] and now > self._requested_switch:
            switch_at, asked, cfg = self.requests.pop(0)
            self._requested_switch = switch_at
            if self.procs[asked].alive:
                self.members[asked].request(cfg, switch_time=switch_at)
        if self.listener is not None and not states.republished:
            self.listener.on_states(t, states)
        robots = self.plant.robots
        for member in self.members:
            if robots[member]:
                at = self._arrival(_P, member, t)
                if at is not None:
                    self._push(at, _Event(_STATE, member, states=states))

    # --- watchdogs and ticks ------------------------------------------------------------------------
    def _schedule_wake(self, member: int) -> None:
        """A poll of the member's watchdogs when they are due; one in the queue at a time (a wake that finds
        nothing due pushes the next)."""
        w = self.members[member].next_wake()
        p = self.procs[member]
        if w is not None and (p.wake_at is None or w + WAKE_SLACK < p.wake_at):
            p.wake_token += 1
            p.wake_at = max(w + WAKE_SLACK, self.now)
            self._push(p.wake_at, _Event(_WAKE, member, token=p.wake_token))

    def _wake(self, t: float, ev: _Event) -> None:
        member = ev.dst
        p = self.procs[member]
        if ev.token != p.wake_token or self._deferred(t, ev):
            return
        p.wake_at = None
        self._emit(member, self.members[member].poll(t), t)

    def _schedule_plant_wake(self) -> None:
        if self._timeless:
            return
        w = self.plant.next_wake()
        p = self.procs[_P]
        if w is not None and (p.wake_at is None or w + WAKE_SLACK < p.wake_at):
            p.wake_token += 1
            p.wake_at = max(w + WAKE_SLACK, self.now)
            self._push(p.wake_at, _Event(_PLANT_WAKE, _P, token=p.wake_token))

    def _plant_wake(self, t: float, ev: _Event) -> None:
        p = self.procs[_P]
        if ev.token != p.wake_token or self._deferred(t, ev):
            return
        p.wake_at = None
        states = self.plant.poll(t)
        self._drain_logs()
        self._send_states(states, t)
        self._schedule_plant_wake()

    def _tick(self, t: float, ev: _Event) -> None:
        p = self.procs[_P]
        if ev.token != p.generation or not p.alive:
            return
        if t < p.stalled_until:  # a stalled plant does not catch up: it ticks on from the stall's end
            self._push(p.stalled_until, ev)
            return
        self._send_states(self.plant.tick(t), t)
        self._drain_logs()
        self._check_deadlines(t)
        self._push(t + self.period, _Event(_TICK, _P, token=ev.token))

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
    def _fault(self, t: float, ev: _Event) -> None:
        f = ev.fault
        assert f is not None
        p = self.procs[ev.dst]
        if self.listener is not None:
            self.listener.on_log(t, f.who, 1, f"fault: {f.kind} {f.who}")
        if f.kind == "stall":
            p.stalled_until = max(p.stalled_until, t + f.duration)
        elif f.kind == "kill":
            p.alive, p.wake_at = False, None
            p.wake_token += 1
            p.generation += 1
        elif ev.dst == _P:
            p.alive, p.stalled_until, p.wake_at = True, 0.0, None
            p.wake_token += 1
            p.generation += 1
            self.plant = self.plant_factory()
            self._send_states(self.plant.start(t), t)
            if self.mode == "realtime":
                self._push(t + self.period, _Event(_TICK, _P, token=p.generation))
            self._schedule_plant_wake()
        else:
            who = ev.dst
            p.alive, p.stalled_until, p.wake_at = True, 0.0, None
            p.wake_token += 1
            self.members[who] = self.member_factories[who]()
            self._last_path_at.pop(who, None)

    def _drain_logs(self) -> None:
        plant = self.plant
        if not plant.logs:
            return
        if self.listener is not None:
            for level, text in plant.logs:
                self.listener.on_log(self.now, PLANT, level, text)
        plant.logs.clear()
