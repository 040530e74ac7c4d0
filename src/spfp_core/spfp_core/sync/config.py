"""Agreeing on the active synchronization constraint between two controllers (our design; the paper
assumes F is "known to all", Assumption 2).

A `SyncConfig` is everything both controllers must share to evaluate the same tangential law: the active
constraint (name, kind, coefficients) and the velocity profile, with a version number and the time from
which it applies. Each controller sends its latest config with every path state. At a control step, each
controller looks at the two configs of that step (its own and its peer's): the newest one whose effective
time has come, if newer than the active one, becomes active. Both controllers see the same two messages
in lockstep, so they switch at the same step. A change made on either node gets version
max(own, peer) + 1; ties between simultaneous changes on both nodes go to the higher `origin`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from ..errors import ConfigError
from .constraint_kinds import kind
from .constraints import Constraint
from .tangential import VelocityProfile


class SyncConfig(NamedTuple):
    """The shared configuration. params: line/periodic (c1, c2); circle (c1, c2, r) [m];
    velocity (g_a, g_b). profile: (mean [m/s], amplitude [m/s], period [s]). effective_ns: simulated time
    [ns] from which it applies. origin: 0 unicycle controller, 1 manipulator controller."""

    name: str
    kind: str
    params: tuple[float, ...]
    profile: tuple[float, float, float]
    version: int = 0
    effective_ns: int = 0
    origin: int = 0

    def key(self) -> tuple[int, int]:
        return self.version, self.origin


def build_constraint(cfg: SyncConfig, la: float, lb: float) -> Constraint:
    """The constraint object of a config (constraint_kinds.KINDS); ConfigError naming the field
    ("constraints.<name>...") if invalid."""
    return kind(cfg.kind).build(cfg.name, la, lb, cfg.params)


def build_profile(cfg: SyncConfig) -> VelocityProfile:
    mean, amp, period = cfg.profile
    if not all(math.isfinite(x) for x in cfg.profile):
        raise ConfigError("velocity_profile", f"must be finite, got {cfg.profile}")
    if not period > 0.0:
        raise ConfigError("velocity_profile.period", f"must be > 0, got {period}")
    return VelocityProfile(mean, amp, period)


def select_active(active: SyncConfig, own: SyncConfig, peer: SyncConfig | None, stamp_ns: int) -> SyncConfig:
    """The config to use at the step stamped `stamp_ns`, from this step's two messages."""
    best = active
    if own.effective_ns <= stamp_ns and _newer(own, best):
        best = own
    if peer is not None and peer.effective_ns <= stamp_ns and _newer(peer, best):
        best = peer
    return best


def _newer(a: SyncConfig, b: SyncConfig) -> bool:
    """a.key() > b.key(), without building the keys (every control step asks)."""
    return a.version > b.version or (a.version == b.version and a.origin > b.origin)


def newest(a: SyncConfig, b: SyncConfig | None) -> SyncConfig:
    """The newer of two configs (by version, then origin)."""
    return a if b is None or a.key() >= b.key() else b
