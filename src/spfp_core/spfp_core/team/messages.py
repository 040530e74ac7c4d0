"""What the members of a team and their plant exchange, decoded, and what a session hands back."""

from __future__ import annotations

from typing import Any

from ..sync.config import SyncConfig

# spfp_msgs/SyncStatus.team
TEAM_SYNCHRONIZED, TEAM_PEER_LOST, TEAM_PLANT_LOST = 0, 1, 2
# diagnostic_msgs/DiagnosticStatus levels; log levels of Outbox.logs
OK, WARN, ERROR = 0, 1, 2
INFO = OK


class PeerState:
    """The fields of spfp_msgs/PathState a controller sends and uses of its teammates' (SI units). Records
    built every step are plain classes, not NamedTuples: compiled, they cost a tenth to build."""

    __slots__ = ("distance", "eta1", "eta2", "mode", "path_length", "stamp_ns", "xi")

    def __init__(
        self, stamp_ns: int, eta1: float, eta2: float, path_length: float, xi: tuple[float, ...], distance: float,
        mode: int,
    ) -> None:  # fmt: skip
        self.stamp_ns, self.eta1, self.eta2, self.path_length = stamp_ns, eta1, eta2, path_length
        self.xi, self.distance, self.mode = xi, distance, mode

    def fields(self) -> tuple[int, float, float, float, tuple[float, ...], float, int]:
        return self.stamp_ns, self.eta1, self.eta2, self.path_length, self.xi, self.distance, self.mode

    def __eq__(self, other: object) -> bool:
        return isinstance(other, PeerState) and self.fields() == other.fields()

    def __repr__(self) -> str:
        return f"PeerState{self.fields()!r}"


class PathOut:
    """A path state to send, with the sender's latest synchronization config."""

    __slots__ = ("config", "state")

    def __init__(self, state: PeerState, config: SyncConfig) -> None:
        self.state, self.config = state, config


class StatusOut:
    """spfp_msgs/SyncStatus: the law's values (sync.tangential.SyncOutput's g, e1, e2, e_v, v_ref, grad_norm)."""

    __slots__ = ("constraint", "kind", "peer_age", "stamp_ns", "team", "values")

    def __init__(
        self, stamp_ns: int, constraint: str, kind: str, values: tuple[float, ...], team: int, peer_age: float
    ) -> None:
        self.stamp_ns, self.constraint, self.kind, self.values = stamp_ns, constraint, kind, values
        self.team, self.peer_age = team, peer_age


class Outbox:
    """What one input to a session produced: messages to send (None: nothing), the config this member
    adopted from a teammate (to show in its parameters), the observation of a new plant state, log lines
    (level, text)."""

    __slots__ = ("adopted", "command", "command_stamp", "logs", "observation", "path", "status")

    def __init__(self) -> None:
        self.path: PathOut | None = None
        self.command: Any = None
        self.command_stamp = -1
        self.status: StatusOut | None = None
        self.adopted: SyncConfig | None = None
        self.observation: Any = None
        self.logs: list[tuple[int, str]] = []
