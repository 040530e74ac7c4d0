"""A lockstep run waits for its recorder instead of losing messages (PlantSession's recorder_window, fed
by hand in simulated time), and a recorder counts the steps each stream misses (StepGaps, from raw CDR)."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from spfp_bags.bag_read import completeness_line
from spfp_bags.step_gaps import StepGaps, header_stamp_ns

from spfp_core.errors import ConfigError
from spfp_core.team.plant import PlantSession

WINDOW = 5


class Plant:
    def __init__(self, sc, window: int = WINDOW, duration: float = 0.02) -> None:  # noqa: ANN001
        self.s = PlantSession(sc.with_options(duration=duration), "lockstep", recorder_window=window)
        self.now = 0.0
        self.s.start(self.now)

    def answer(self) -> bool:
        """Both commands of the current step; whether the plant began the next step (or ended)."""
        k, ns = self.s.k, self.s.k * self.s.dt_ns
        self.s.on_unicycle_command(ns, 0.0, 0.0, self.now)
        self.s.on_arm_command(ns, np.zeros(4), self.now)
        return self.s.k == k + 1 or self.s.finished

    def recorded(self, k: int) -> None:
        self.s.on_recorder_progress(k * self.s.dt_ns, self.now)


@pytest.fixture
def plant(paper):  # noqa: ANN001
    return Plant(paper)


def test_no_step_begins_more_than_the_window_ahead_of_the_recorder(plant):
    for _ in range(WINDOW - 1):  # steps 1..4: within the window of a recorder that holds nothing yet
        assert plant.answer()
    assert plant.s.k == WINDOW - 1
    assert not plant.answer()  # step 5 would put the recorder (at nothing) 5 steps behind
    assert plant.s.recorder_held and plant.s.k == WINDOW - 1
    plant.now += 1.0
    again = plant.s.poll(plant.now)  # the states again meanwhile (the controllers' watchdogs), no step
    assert again is not None and again.republished and again.stamp_ns == (WINDOW - 1) * plant.s.dt_ns
    plant.recorded(0)  # the recorder holds step 0 of every stream: step 5 may begin
    assert plant.s.k == WINDOW and not plant.s.recorder_held
    assert plant.s.recorder_waits == 1


def test_the_run_ends_only_once_the_recorder_holds_its_last_step(plant):
    k_end = plant.s.k_end
    for k in range(k_end):
        plant.recorded(k)
        assert plant.answer()
    assert plant.s.k == k_end and not plant.s.finished
    plant.answer()  # the last step answered
    assert not plant.s.finished and plant.s.recorder_held
    plant.recorded(k_end - 1)
    assert not plant.s.finished
    plant.recorded(k_end)
    assert plant.s.finished


def test_a_silent_recorder_is_given_up_after_the_command_timeout_with_a_warning(plant):
    for _ in range(WINDOW):
        plant.answer()
    assert plant.s.recorder_held
    plant.now += plant.s.command_timeout * 0.9
    plant.s.poll(plant.now)
    assert plant.s.recorder_held
    plant.now += plant.s.command_timeout * 0.2
    plant.s.poll(plant.now)  # silent for longer than the timeout: the step begins, the recorder is let go
    assert not plant.s.recorder_held and plant.s.recorder_window == 0 and plant.s.k == WINDOW
    assert any("no progress from the recorder" in text for _, text in plant.s.logs)
    assert plant.answer()  # and is no longer waited for


def test_without_a_window_nothing_waits(paper):
    p = Plant(paper, window=0)
    assert all(p.answer() for _ in range(3 * WINDOW))


def test_a_window_needs_lockstep(paper):
    with pytest.raises(ConfigError, match="recorder_window"):
        PlantSession(paper.with_options(duration=0.02), "realtime", recorder_window=5)


def _stamped(ns: int, little: bool = True) -> bytes:
    head = b"\x00\x01\x00\x00" if little else b"\x00\x00\x00\x00"
    sec, nsec = divmod(ns, 1_000_000_000)
    return head + struct.pack("<iI" if little else ">iI", sec, nsec) + b"frame\x00"


def test_a_header_stamp_is_read_from_raw_cdr_in_either_byte_order():
    assert header_stamp_ns(_stamped(3_250_000_000)) == 3_250_000_000
    assert header_stamp_ns(_stamped(7_000_001, little=False)) == 7_000_001


def test_gaps_count_the_missing_steps_not_repeats_or_older_stamps():
    gaps = StepGaps(period_ns=1_000_000)
    seen = gaps.tracker("/a")
    for k in (0, 1, 2, 2, 1, 5, 6, 10):  # 3, 4 and 7, 8, 9 missing; 2 repeated, 1 late: no gap
        seen(_stamped(k * 1_000_000))
    seen(b"\x00\x01")  # too short for a stamp: counts nothing, raises nothing
    gaps.tracker("/b")(_stamped(0))
    assert gaps.losses() == {"/a": 5}
    assert gaps.progress_ns(("/a", "/b")) == 0 and gaps.progress_ns(("/a",)) == 10_000_000
    assert gaps.progress_ns(("/a", "/never")) == -1


def test_the_line_calls_lost_what_was_sent_and_says_when_a_step_may_never_have_been_sent():
    missing = {"/manipulator/cmd": 3, "/unicycle/odom": 2}
    realtime = completeness_line({"complete": False, "missing_steps": missing, "period_s": 1e-3, "lockstep": False})
    assert realtime.startswith("LOST 2 messages (steps missing per topic: /unicycle/odom 2); ")
    assert "controllers' streams: /manipulator/cmd 3 (lost, or never sent" in realtime
    lockstep = completeness_line({"complete": False, "missing_steps": missing, "period_s": 1e-3, "lockstep": True})
    assert lockstep == "LOST 5 messages (steps missing per topic: /manipulator/cmd 3, /unicycle/odom 2)"
    answers_only = completeness_line({"complete": False, "missing_steps": {"/sync/status": 1}, "period_s": 1e-3})
    assert "LOST" not in answers_only and answers_only.startswith("steps missing from the controllers' streams")
    assert completeness_line({"complete": True, "missing_steps": {}, "period_s": 1e-3}).startswith("every step")


def test_in_lockstep_the_steps_before_the_first_and_after_the_newest_are_missing_too():
    gaps = StepGaps(period_ns=1_000_000, lockstep=True)  # every stream from step 0 to the newest (9) but one
    seen = gaps.tracker("/a")
    for k in (2, 3, 5, 7):
        seen(_stamped(k * 1_000_000))
    gaps.tracker("/none")
    full = gaps.tracker("/full")
    for k in range(10):
        full(_stamped(k * 1_000_000))
    assert gaps.losses() == {"/a": 2 + 2 + 1, "/none": 9}  # 0, 1; 4, 6; 8 (9: the last state's answer)


def test_a_stopped_lockstep_run_that_lacks_the_answers_to_its_last_state_misses_nothing():
    gaps = StepGaps(period_ns=1_000_000, lockstep=True)
    state, answer = gaps.tracker("/state"), gaps.tracker("/answer")
    for k in range(6):
        state(_stamped(k * 1_000_000))
        if k < 5:
            answer(_stamped(k * 1_000_000))
    assert gaps.losses() == {}


def test_without_a_period_no_gap_is_counted_until_one_is_known():
    gaps = StepGaps()
    seen = gaps.tracker("/a")
    seen(_stamped(0))
    seen(_stamped(5_000_000))
    assert gaps.losses() == {}
    gaps.period_ns = 1_000_000
    seen(_stamped(8_000_000))
    assert gaps.losses() == {"/a": 2}
