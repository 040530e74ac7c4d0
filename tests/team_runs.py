"""In-process runs of the pair through team.TeamSimulator, recorded for the fault tests (simulated time)."""

from __future__ import annotations

from collections import defaultdict
from typing import Any

import numpy as np
import yaml
from conftest import paper_scenario_path

from spfp_core.robots.arm.model import ArmKinematics, ArmModel
from spfp_core.runs.scenario import Scenario, Uncertainty, parse_scenario
from spfp_core.team.pair import pair_simulator
from spfp_core.team.plant import PlantStates
from spfp_core.team.simulator import Listener


def scenario(duration: float, rate: float = 200.0) -> Scenario:
    """The paper's scenario, nominal plant, at `rate` Hz for `duration` s."""
    data = yaml.safe_load(paper_scenario_path().read_text())
    data.update(duration=duration, control_rate=rate, record_rate=rate)
    return parse_scenario(data, str(paper_scenario_path())).with_options(uncertainty=Uncertainty())


class Recorder(Listener):
    """Everything a run sent: the plant's states (first sending only), each member's commands, statuses
    and path states, and every log line, with the simulator's `now` [s]."""

    def __init__(self) -> None:
        self.states: list[tuple[float, PlantStates]] = []
        self.commands: dict[int, list[tuple[float, int]]] = defaultdict(list)  # member -> (now, stamp)
        self.status: dict[int, list[tuple[float, Any]]] = defaultdict(list)
        self.paths: dict[int, list[tuple[float, Any]]] = defaultdict(list)
        self.logs: list[tuple[float, Any, int, str]] = []

    def on_states(self, now: float, states: PlantStates) -> None:
        self.states.append((now, states))

    def on_output(self, now: float, member: int, out: Any) -> None:
        if out.command is not None:
            self.commands[member].append((now, out.command_stamp))
        if out.status is not None:
            self.status[member].append((now, out.status))
        if out.path is not None:
            self.paths[member].append((now, out.path.state))

    def on_log(self, now: float, who: Any, level: int, text: str) -> None:
        self.logs.append((now, who, level, text))

    # --- figures --------------------------------------------------------------------------------------
    def t(self) -> np.ndarray:
        return np.array([s.stamp_ns * 1e-9 for _, s in self.states])

    def now(self) -> np.ndarray:
        return np.array([n for n, _ in self.states])

    def unicycle(self) -> np.ndarray:
        return np.array([list(s.unicycle) for _, s in self.states])

    def joints(self) -> np.ndarray:
        return np.array([s.q for _, s in self.states])

    def distances(self, sc: Scenario) -> tuple[np.ndarray, np.ndarray]:
        """Distance of each plant state's unicycle and wrist to its path [m]."""
        ca, cb = sc.curves()
        kin = ArmKinematics(ArmModel.from_urdf(sc.urdf))
        da = [ca.project_global([float(s.unicycle[0]), float(s.unicycle[1])]).distance for _, s in self.states]
        db = [cb.project_global(kin.position(s.q).tolist()).distance for _, s in self.states]
        return np.array(da), np.array(db)

    def status_array(self, member: int) -> np.ndarray:
        """(now, stamp [s], team, g, e_v) per status of `member`."""
        return np.array([(n, s.stamp_ns * 1e-9, s.team, s.values[0], s.values[3]) for n, s in self.status[member]])

    def lines(self, who: Any, text: str) -> list[float]:
        """The `now` of every log line of `who` containing `text`."""
        return [n for n, w, _, line in self.logs if w == who and text in line]


def run(sc: Scenario, mode: str = "realtime", **kw: Any) -> Recorder:
    rec = Recorder()
    pair_simulator(sc, mode, listener=rec, **kw).run()
    return rec
