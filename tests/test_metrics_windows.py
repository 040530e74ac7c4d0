"""The acceptance figures' windows follow the run as recorded: its own end and its recorded switches,
and a check whose window the run does not reach says so instead of failing (metrics.compute_metrics)."""

from __future__ import annotations

from spfp_core.runs.embedded import EmbeddedRun
from spfp_core.runs.metrics import compute_metrics, recorded_switches, trace_from_log


def _metrics(paper, duration: float, schedule, settling_time: float = 0.0):  # noqa: ANN001
    sc = paper.with_options(duration=duration, schedule=schedule, settling_time=settling_time)
    log = EmbeddedRun(sc).run()
    trace = trace_from_log(log)
    return trace, compute_metrics(trace, sc, log.dist_a, log.dist_b)


def test_windows_follow_the_recorded_switch_and_end(paper):
    trace, m = _metrics(paper, 6.0, ((0.0, "line"), (3.0, "circle")))
    assert recorded_switches(trace) == [(3.0, "line", "circle")]
    assert m["switches"] == [{"time_s": 3.0, "from": "line", "to": "circle"}] and m["end_s"] == 6.0
    names = {c["name"]: c for c in m["checks"]}
    through = names["unicycle distance to path on [3, 8] [m]"]  # 5 s from the switch: past the end
    before = names["unicycle distance to path on [-7, 3) [m]"]  # 10 s before it: before the start
    for c in (through, before):
        assert c["pass"] is None and c["value"] is None and c["why"] == "outside the run [0, 6] s"
    sign = names["unicycle speed x4 changes sign after the switch"]
    assert sign["pass"] is not None  # a switch was recorded: this one applies
    late = [c for c in m["checks"] if c["name"].endswith("on [0, 6]") or c["name"].endswith("on [0, 6] [m/s]")]
    assert len(late) == 2  # the last 10 s, from the settling time (0 here) on: |G| and |e_v|
    assert all(c["pass"] is None for c in m["checks"] if c is not sign and c not in late)
    assert m["passed"] is all(c["pass"] for c in [sign, *late])


def test_the_windows_inside_the_run_apply(paper):
    trace, m = _metrics(paper, 14.0, ((0.0, "line"), (10.0, "circle")))
    applied = {c["name"]: c for c in m["checks"] if c["pass"] is not None}
    assert set(applied) == {
        "unicycle distance to path on [0, 10) [m]", "manipulator distance to path on [0, 10) [m]",
        "|G| of line on [0, 10)", "|G| of circle / r^2 on [4, 14]", "|e_v| on [0, 10) [m/s]", "|e_v| on [4, 14] [m/s]",
        "unicycle speed x4 changes sign after the switch",
    }  # fmt: skip
    assert all(isinstance(c["value"], (float, bool)) for c in applied.values())
    assert m["passed"] == all(c["pass"] for c in applied.values())


def test_without_a_recorded_switch_the_sign_change_does_not_apply(paper):
    trace, m = _metrics(paper, 4.0, ((0.0, "line"), (25.0, "circle")))  # the switch lies past the end
    assert recorded_switches(trace) == [] and m["switch_time_s"] is None
    sign = next(c for c in m["checks"] if "changes sign" in c["name"])
    assert sign["pass"] is None and sign["why"] == "no switch recorded"
    assert not any(c["name"].endswith("[35, 50] [m]") for c in m["checks"])  # not the paper's fixed windows


def test_no_window_starts_before_the_settling_time(paper):
    # a 20 s run without a switch: the steady stretch and the late window start at the settling time, not at
    # 10 s (which would put the start-up, 20 mm off the path, in them); the switch's windows say why not
    trace, m = _metrics(paper, 20.0, ((0.0, "line"), (25.0, "circle")), settling_time=15.0)
    names = {c["name"]: c for c in m["checks"]}
    assert names["unicycle distance to path on [15, 20) [m]"]["pass"] is True
    assert names["|G| of line on [15, 20)"]["pass"] is True and names["|G| of line on [15, 20]"]["pass"] is True
    for robot in ("unicycle", "manipulator"):
        for key in ("through", "after"):
            c = names[f"{robot} distance to path on [{key} the switch: none] [m]"]
            assert c["pass"] is None and c["why"] == "no switch recorded"
    assert m["passed"] is True


def test_a_window_around_an_early_switch_that_holds_the_start_up_is_n_a(paper):
    trace, m = _metrics(paper, 30.0, ((0.0, "line"), (12.0, "circle")), settling_time=15.0)
    before = next(c for c in m["checks"] if c["name"] == "|G| of line on [2, 12)")
    assert before["pass"] is None and before["why"] == "starts before the settling time 15 s (the start-up)"
    assert next(c for c in m["checks"] if c["name"] == "|G| of circle / r^2 on [20, 30]")["pass"] is True


def test_a_run_within_the_settling_time_has_no_check_and_says_so(paper):
    trace, m = _metrics(paper, 5.0, ((0.0, "line"), (25.0, "circle")), settling_time=15.0)
    assert m["passed"] is None
    late = next(c for c in m["checks"] if c["name"].startswith("|G| of line on"))
    assert late["why"] == "the run ends at 5 s, within the settling time 15 s"


def test_the_late_check_names_the_constraint_in_force(paper):
    trace, m = _metrics(paper, 30.0, ((0.0, "line"), (15.0, "periodic")), settling_time=15.0)
    late = [c["name"] for c in m["checks"] if c["name"].startswith("|G| of") and c["name"].endswith("[20, 30]")]
    assert late == ["|G| of periodic on [20, 30]"]  # not the circle's "/ r^2"
