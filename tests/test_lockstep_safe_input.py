"""The plant session in lockstep (what plant_sim runs), driven by hand: a robot whose command timed out gets
its safe input and is not waited for; as soon as its controller answers the step it missed (or a later one)
the plant waits for it again, so a late controller catches up with the plant instead of chasing it
(docs/faults.md). `now` is passed in: the command timeout is 6 s of it."""

from __future__ import annotations

import numpy as np
import pytest

from spfp_core.team.plant import PlantSession


class Plant:
    """The session with a clock of its own: `wait(s)` lets `s` seconds of `now` pass and polls."""

    def __init__(self, sc) -> None:  # noqa: ANN001
        self.s = PlantSession(sc.with_options(duration=1.0), "lockstep")
        self.now = 0.0
        self.s.start(self.now)

    def __getattr__(self, name: str):  # noqa: ANN204
        return getattr(self.s, name)

    def wait(self, seconds: float) -> None:
        self.now += seconds
        self.s.poll(self.now)


@pytest.fixture
def plant(paper):  # noqa: ANN001
    return Plant(paper)


def _answer(plant: Plant, robot: int, k: int) -> None:
    ns = k * plant.dt_ns
    if robot == 0:
        plant.s.on_unicycle_command(ns, 0.0, 0.0, plant.now)
    else:
        plant.s.on_arm_command(ns, np.zeros(4), plant.now)


def test_a_late_controller_is_waited_for_again_once_it_answers(plant):
    _answer(plant, 0, 0)
    _answer(plant, 1, 0)
    assert plant.k == 1  # both answered step 0: stepped
    _answer(plant, 0, 1)
    assert plant.k == 1  # the arm's command of step 1 is awaited
    plant.wait(6.1)  # ... in vain: the arm gets its safe input, the plant steps without it
    assert plant.safe == [False, True] and plant.k == 2
    for k in (2, 3):  # not waited for while it is silent
        _answer(plant, 0, k)
    assert plant.k == 4 and plant.safe_steps[1] == 3
    _answer(plant, 1, 1)  # the late answer to the step it missed: its controller is alive
    assert plant.safe == [False, False]
    _answer(plant, 0, 4)
    assert plant.k == 4, "the plant ran on without the arm's command of the current step"
    for k in (2, 3):  # its backlog: stale answers, nothing steps
        _answer(plant, 1, k)
    assert plant.k == 4
    _answer(plant, 1, 4)  # caught up: lockstep again
    assert plant.k == 5 and plant.safe_steps[1] == 3


def test_an_answer_older_than_the_missed_step_does_not_end_the_safe_input(plant):
    _answer(plant, 0, 0)
    _answer(plant, 1, 0)
    _answer(plant, 0, 1)
    plant.wait(6.1)
    assert plant.safe[1] and plant.k == 2
    _answer(plant, 1, 0)  # a duplicate of an answer from before the timeout
    assert plant.safe[1]
