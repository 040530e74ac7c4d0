"""The plant following an external /clock (plant_sim's follow_clock:=true, as `./spfp launch --replay` runs it):
the run ends once the clock has passed its last step, also when the plant was re-anchored onto that step."""

from __future__ import annotations

from spfp_core.team.plant import PlantSession


def test_a_plant_reanchored_onto_its_last_step_ends_the_run(paper):
    plant = PlantSession(paper.with_options(duration=0.05), "realtime", (False, True), follow_clock=True)
    assert plant.start(0.0) is None and not plant.started  # no clock yet: nothing to start from
    plant.on_clock(2_000_000_000)
    first = plant.start(0.0)
    assert first is not None and first.stamp_ns == 2_000_000_000 and plant.steps == 50 and not plant.finished
    plant.on_clock(2_020_000_000)  # within the run, no commands yet: re-anchored, still running
    (states,) = plant.follow(0.0)
    assert plant.k == plant.k_start + 20 and states.stamp_ns == 2_020_000_000 and not plant.finished
    plant.on_clock(3_000_000_000)  # far past the end (a player that jumped): re-anchored onto the last step, ended
    plant.follow(0.0)
    assert plant.k == plant.k_end and plant.finished
    plant.on_clock(1_000_000_000)  # a clock that went back is ignored, and said so
    assert plant.clock_ns == 3_000_000_000 and "backwards" in plant.logs[-1][1]
