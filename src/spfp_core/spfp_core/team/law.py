"""The tangential law a session evaluates, and the configs it accepts: (19)-(27) for the paper's pair."""

from __future__ import annotations

from typing import Any

from ..errors import ConfigError
from ..subclassable import mypyc_attr
from ..sync.config import SyncConfig, build_constraint, build_profile
from ..sync.constraints import Constraint
from ..sync.tangential import SyncGains, SyncOutput, VelocityProfile, tangential_commands


@mypyc_attr(allow_interpreted_subclasses=True)
class Law:
    """What a session needs of a team's law: the team it accepts, the configs it accepts (ConfigError naming
    the field otherwise), the objects it evaluates for a config, and the evaluation; `max_accel` [m/s^2]
    bounds a teammate's estimated acceleration. A base class, not a Protocol: compiled, the session calls a
    subclass's methods directly."""

    max_accel: float = 0.0
    # a law that goes on with the teammates left when some are lost (team_of); the others degrade instead
    partial: bool = False

    def check_team(self, index: int, teammates: dict[int, float]) -> None:
        raise NotImplementedError

    def check(self, cfg: SyncConfig) -> None:
        raise NotImplementedError

    def build(self, cfg: SyncConfig) -> Any:
        raise NotImplementedError

    def check_at(self, cfg: SyncConfig, eta1: tuple[float, ...] | None) -> None:
        """`check`, for a config asked now with the team at `eta1` [m] (member order; None: not known): a
        law may also check what it would find from there."""
        self.check(cfg)

    def evaluate(
        self, built: Any, index: int, own: tuple[float, float], teammates: dict[int, tuple[float, float]],
        t: float, given: tuple[int, ...], accel: float,
    ) -> Any:  # fmt: skip
        """The law's output at time t [s] from the own (eta1, eta2) and the teammates'; `given`: the members
        whose tangential motion it does not command (starting up, or played), `accel` [m/s^2] their
        estimated acceleration along their paths (follow_peer)."""
        raise NotImplementedError

    def predict(
        self, built: Any, index: int, own: tuple[float, float], teammates: dict[int, tuple[float, float]],
        t: float, given: tuple[int, ...], accel: float,
    ) -> Any:  # fmt: skip
        """The law at a predicted state (docs/sampled-data.md): `evaluate`, leaving what the law keeps from
        step to step as the last step left it."""
        return self.evaluate(built, index, own, teammates, t, given, accel)

    def starting(self, given: tuple[int, ...]) -> bool:
        """Whether the law is not the synchronized one this step (no prediction ahead, no teammate
        accelerations kept): while any member's motion is given."""
        return bool(given)

    def component(self, so: Any, index: int) -> float:
        """Member `index`'s tangential command [m/s^2] in the law's output; a law that does not say gives 0:
        its teammates' states are then carried and predicted at their speed alone."""
        return 0.0

    def status(self, so: Any) -> tuple[float, ...]:
        """The six values of the member's status (spfp_msgs/SyncStatus): G, e1, e2, e_v, v(t), |dG|."""
        return so.g, so.e1, so.e2, so.e_v, so.v_ref, so.grad_norm

    def team_of(self, index: int, alive: list[int]) -> tuple[int, ...]:
        """The members member `index` synchronizes with when only `alive` are there (partial laws)."""
        return tuple(sorted(alive))

    def reset(self) -> None:
        """The timeline starts again (a restarted plant): whatever the law kept from step to step is
        forgotten."""


class PairLaw(Law):
    """(19)+(26) for position constraints, (27) for velocity ones (sync.tangential.tangential_commands), between
    member 0 (robot a, path length la) and member 1 (robot b, lb). `kinds`: constraint name -> kind of the
    scenario's constraints, the only ones a config may name."""

    def __init__(self, gains: SyncGains, la: float, lb: float, kinds: dict[str, str]) -> None:
        self.gains, self.la, self.lb, self.kinds = gains, la, lb, dict(kinds)
        self.max_accel = gains.max_accel

    def check_team(self, index: int, teammates: dict[int, float]) -> None:
        if index not in (0, 1) or sorted(teammates) != [1 - index]:
            raise ConfigError("team", f"the pair law (19) has members 0 and 1, got {index} with {sorted(teammates)}")

    def check(self, cfg: SyncConfig) -> None:
        """ConfigError naming the field unless `cfg` is a constraint of the scenario both robots can build."""
        if self.kinds.get(cfg.name) != cfg.kind:
            raise ConfigError("constraint", f"no constraint {cfg.name!r} of kind {cfg.kind!r}")
        build_constraint(cfg, self.la, self.lb)
        build_profile(cfg)

    def build(self, cfg: SyncConfig) -> tuple[Constraint, VelocityProfile]:
        return build_constraint(cfg, self.la, self.lb), build_profile(cfg)

    def evaluate(
        self,
        built: Any,
        index: int,
        own: tuple[float, float],
        teammates: dict[int, tuple[float, float]],
        t: float,
        given: tuple[int, ...],
        accel: float,
    ) -> SyncOutput:
        """The law's output at time t [s] from the own (eta1, eta2) and the teammate's: follower_sync while
        the unicycle's motion is given (its start-up law, or played), else (19)/(26) or (27)."""
        other = teammates[1 - index]
        eta_a, eta_b = (own, other) if index == 0 else (other, own)
        return tangential_commands(built[0], eta_a, eta_b, t, built[1], self.gains, 0 in given, accel)

    def starting(self, given: tuple[int, ...]) -> bool:
        return 0 in given

    def component(self, so: Any, index: int) -> float:
        return so.va if index == 0 else so.vb
