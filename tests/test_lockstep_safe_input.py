"""plant_sim in lockstep, driven by hand: a robot whose command timed out gets its safe input and is not
waited for; as soon as its controller answers the step it missed (or a later one) the plant waits for it
again, so a late controller catches up with the plant instead of chasing it (README, "Faults")."""

from __future__ import annotations

import pytest
import rclpy
from rclpy.parameter import Parameter
from spfp_sim.plant_sim_node import PlantSimNode

from spfp_ros import cdr_write


@pytest.fixture
def plant():
    rclpy.init()
    node = PlantSimNode(
        parameter_overrides=[Parameter("mode", value="lockstep"), Parameter("duration", value=1.0)]
    )  # fmt: skip
    node.started = True
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


def _answer(plant: PlantSimNode, robot: int, k: int) -> None:
    ns = k * plant.dt_ns
    if robot == 0:
        plant._on_cmd_a(cdr_write.unicycle_command(ns, "unicycle/base_link", 0.0, 0.0))
    else:
        plant._on_cmd_b(cdr_write.joint_state(ns, "", plant.names, effort=[0.0] * len(plant.names)))


def test_a_late_controller_is_waited_for_again_once_it_answers(plant):
    _answer(plant, 0, 0)
    _answer(plant, 1, 0)
    assert plant.k == 1  # both answered step 0: stepped
    _answer(plant, 0, 1)
    assert plant.k == 1  # the arm's command of step 1 is awaited
    plant._command_timed_out()  # ... in vain: the arm gets its safe input, the plant steps without it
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
    plant._command_timed_out()
    assert plant.safe[1] and plant.k == 2
    _answer(plant, 1, 0)  # a duplicate of an answer from before the timeout
    assert plant.safe[1]
