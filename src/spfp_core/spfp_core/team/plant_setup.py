"""What a plant simulator runs, from a scenario file of either format and the plant node's overrides: the
pair's scenario or a team's, and every member's robot at its initial state (team.bodies)."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import yaml

from ..errors import ConfigError
from ..runs.scenario import Scenario, Uncertainty, load_scenario
from ..runs.team_scenario import TeamScenario, is_team_file, load_team, with_seed
from .bodies import Body
from .plant import build_plants, pair_bodies, team_bodies


@dataclass(frozen=True)
class PlantRun:
    scenario: Scenario | TeamScenario
    bodies: list[Body]


def plant_run(path: str | Path, duration: float = 0.0, control_rate: float = 0.0, nominal: bool = False,
              seed: int = -1) -> PlantRun:  # fmt: skip
    """The run of the scenario file `path`: `duration` [s] and `control_rate` [Hz] its own where 0; `nominal`:
    the plants are the controllers' models; `seed` >= 0: the plant errors' draw (a team's arms seed + their
    ordinal), -1 the file's. ConfigError naming the field of the file or the override."""
    if seed < -1:
        raise ConfigError("seed", f"must be an integer >= 0, or -1 for the file's; got {seed}")
    try:
        team_file = is_team_file(yaml.safe_load(Path(path).read_text()))
    except (OSError, yaml.YAMLError):
        team_file = False  # (load_scenario says why)
    if not team_file:
        sc = load_scenario(path)
        if duration > 0:
            sc = sc.with_options(duration=duration)
        if control_rate > 0:
            sc = sc.with_options(control_rate=control_rate)
        u = sc.uncertainty
        if nominal:
            sc = sc.with_options(uncertainty=Uncertainty())
        elif seed >= 0:
            sc = sc.with_options(uncertainty=Uncertainty(u.armature, u.damping, u.mass, seed))
        return PlantRun(sc, pair_bodies(build_plants(sc)))
    team = load_team(path)
    if duration > 0:
        team = replace(team, duration=duration)
    if control_rate > 0:
        team = replace(team, control_rate=control_rate, record_rate=min(team.record_rate, control_rate))
    if not nominal and seed >= 0:
        team = with_seed(team, seed)
    return PlantRun(team, team_bodies(team, uncertain=not nominal))
