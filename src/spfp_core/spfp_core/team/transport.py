"""An in-memory transport between the plant and the team's members, with seeded models of what a network
does to messages: a fixed and a random delay, random loss and loss in bursts, reordering.

Endpoints are "plant" and the members' indices; a link is (sender, receiver). Every message's fate is drawn
from one generator seeded by `seed`, in the order the messages are sent, so a run is repeatable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError

Endpoint = str | int


@dataclass(frozen=True)
class LinkModel:
    """delay [s]: every message; jitter [s]: plus a uniform draw in [0, jitter]; loss: probability a message
    is lost; burst_enter / burst_exit: per message, the probability of entering / leaving a burst in which
    every message is lost (Gilbert's two-state channel); reorder: probability a message is held back by
    reorder_lag [s], so that later ones overtake it."""

    delay: float = 0.0
    jitter: float = 0.0
    loss: float = 0.0
    burst_enter: float = 0.0
    burst_exit: float = 1.0
    reorder: float = 0.0
    reorder_lag: float = 0.0

    def __post_init__(self) -> None:
        for name in ("delay", "jitter", "reorder_lag"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ConfigError(f"link.{name}", f"must be a finite number >= 0 s, got {v!r}")
        for name in ("loss", "burst_enter", "burst_exit", "reorder"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ConfigError(f"link.{name}", f"must be a probability in [0, 1], got {v!r}")

    @property
    def ideal(self) -> bool:
        return self == IDEAL


IDEAL = LinkModel()


@dataclass
class Transport:
    """The links' models: `links[(sender, receiver)]`, else `default`."""

    default: LinkModel = IDEAL
    links: dict[tuple[Endpoint, Endpoint], LinkModel] = field(default_factory=dict)
    seed: int = 0

    def __post_init__(self) -> None:
        self._rng = np.random.default_rng(self.seed)
        self._in_burst: dict[tuple[Endpoint, Endpoint], bool] = {}
        self.sent = self.lost = 0
        self.ideal = self.default.ideal and all(m.ideal for m in self.links.values())

    def arrival(self, sender: Endpoint, receiver: Endpoint, now: float) -> float | None:
        """When a message sent at `now` [s] arrives; None if it is lost."""
        self.sent += 1
        if self.ideal:
            return now
        link = (sender, receiver)
        m = self.links.get(link, self.default)
        if m.ideal:
            return now
        rng = self._rng
        if m.burst_enter > 0.0:
            burst = self._in_burst.get(link, False)
            burst = rng.random() >= m.burst_exit if burst else rng.random() < m.burst_enter
            self._in_burst[link] = burst
            if burst:
                self.lost += 1
                return None
        if m.loss > 0.0 and rng.random() < m.loss:
            self.lost += 1
            return None
        t = now + m.delay
        if m.jitter > 0.0:
            t += m.jitter * rng.random()
        if m.reorder > 0.0 and rng.random() < m.reorder:
            t += m.reorder_lag
        return t
