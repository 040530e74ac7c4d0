"""plant_sim following an external /clock (follow_clock:=true, as `./spfp launch --replay` runs it): the run
ends once the clock has passed its last step, also when the plant was re-anchored onto that step."""

from __future__ import annotations

import pytest
import rclpy
from builtin_interfaces.msg import Time
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from spfp_sim.plant_sim_node import PlantSimNode


@pytest.fixture
def plant():
    rclpy.init()
    node = PlantSimNode(
        parameter_overrides=[
            Parameter("mode", value="realtime"), Parameter("follow_clock", value=True),
            Parameter("robots", value="manipulator"), Parameter("duration", value=0.05),
        ]
    )  # fmt: skip
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


def _clock(plant: PlantSimNode, seconds: float) -> None:
    ns = int(round(seconds * 1e9))
    plant._on_clock(Clock(clock=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)))


def test_a_plant_reanchored_onto_its_last_step_ends_the_run(plant):
    _clock(plant, 2.0)
    plant.started = True
    plant.k = plant.k_start = plant._clock_ns // plant.dt_ns
    plant.k_end = plant.k + plant.steps
    assert plant.steps == 50 and not plant.finished
    _clock(plant, 2.02)  # within the run, no commands yet: re-anchored, still running
    plant._follow_clock()
    assert plant.k == plant.k_start + 20 and not plant.finished
    _clock(plant, 3.0)  # far past the end (a player that jumped): re-anchored onto the last step, ended
    plant._follow_clock()
    assert plant.k == plant.k_end and plant.finished
