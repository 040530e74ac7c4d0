"""What the members of a team and their plant exchange, decoded, and what a session hands back."""

from __future__ import annotations

from typing import Any, NamedTuple

from ..sync_config import SyncConfig

# spfp_msgs/SyncStatus.team
TEAM_SYNCHRONIZED, TEAM_PEER_LOST, TEAM_PLANT_LOST = 0, 1, 2
# diagnostic_msgs/DiagnosticStatus levels; log levels of Outbox.logs
OK, WARN, ERROR = 0, 1, 2
INFO = OK


class PeerState(NamedTuple):
    """The fields of spfp_msgs/PathState a controller sends and uses of its teammates' (SI units)."""

    stamp_ns: int
    eta1: float
    eta2: float
    path_length: float
    xi: tuple[float, ...]
    distance: float
    mode: int


class PathOut(NamedTuple):
    """A path state to send, with the sender's latest synchronization config."""

    state: PeerState
    config: SyncConfig


class StatusOut(NamedTuple):
    """spfp_msgs/SyncStatus: the law's values (sync_control.SyncOutput's g, e1, e2, e_v, v_ref, grad_norm)."""

    stamp_ns: int
    constraint: str
    kind: str
    values: tuple[float, ...]
    team: int
    peer_age: float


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
