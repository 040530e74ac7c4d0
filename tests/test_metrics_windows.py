"""The acceptance figures' windows follow the run as recorded: its own end and its recorded switches,
and a check whose window the run does not reach says so instead of failing (metrics.compute_metrics)."""

from __future__ import annotations

from spfp_core.embedded import EmbeddedRun
from spfp_core.metrics import compute_metrics, recorded_switches, trace_from_log


def _metrics(paper, duration: float, schedule):  # noqa: ANN001
    sc = paper.with_options(duration=duration, schedule=schedule)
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
    assert all(c["pass"] is None for c in m["checks"] if c is not sign)
    assert m["passed"] is sign["pass"]


def test_the_windows_inside_the_run_apply(paper):
    trace, m = _metrics(paper, 14.0, ((0.0, "line"), (10.0, "circle")))
    applied = {c["name"]: c for c in m["checks"] if c["pass"] is not None}
    assert set(applied) == {
        "unicycle distance to path on [0, 10) [m]", "manipulator distance to path on [0, 10) [m]",
        "|G| on [0, 10)", "|G| / r^2 on [4, 14]", "|e_v| on [0, 10) [m/s]", "|e_v| on [4, 14] [m/s]",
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
