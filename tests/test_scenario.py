"""Scenario files: the paper's loads; bad files give a clear error naming the field."""

from __future__ import annotations

import copy
import math

import pytest
import yaml
from conftest import paper_scenario_path

from spfp_core.errors import ConfigError
from spfp_core.runs.scenario import active_constraint, parse_scenario


@pytest.fixture(scope="module")
def raw():
    return yaml.safe_load(paper_scenario_path().read_text())


def test_paper_scenario_is_section_VII_in_si_units(paper):
    assert paper.duration == 50.0 and paper.control_rate == 1000.0
    assert paper.schedule == ((0.0, "line"), (25.0, "circle"))
    assert paper.constraints["circle"].params == {"center": (0.2, 0.4), "radius": 0.1}
    assert paper.unicycle_gains.k1 == 1e6 and paper.unicycle_gains.k2 == pytest.approx(1000 * math.sqrt(2))
    assert paper.unicycle_gains.delta == 3e-4
    assert paper.profile.value(0.0) == pytest.approx((0.075, 0.0))
    assert not paper.uncertainty.nominal
    assert active_constraint(paper.schedule, 24.999) == "line" and active_constraint(paper.schedule, 25.0) == "circle"


def _bad(raw, edit, field):
    data = copy.deepcopy(raw)
    edit(data)
    with pytest.raises(ConfigError) as err:
        parse_scenario(data)
    assert err.value.field == field, str(err.value)
    return str(err.value)


def test_unknown_key_is_named(raw):
    _bad(raw, lambda d: d["unicycle"]["gains"].update(k3=1.0), "unicycle.gains.k3")
    _bad(raw, lambda d: d.update(durtion=3), "durtion")


def test_non_finite_and_wrong_types_are_named(raw):
    _bad(raw, lambda d: d.update(duration=float("nan")), "duration")
    _bad(raw, lambda d: d["unicycle"]["initial"].update(x1=float("inf")), "unicycle.initial.x1")
    _bad(raw, lambda d: d["velocity_profile"].update(mean="fast"), "velocity_profile.mean")
    msg = _bad(raw, lambda d: d["unicycle"]["gains"].update(k1="1.0e6"), "unicycle.gains.k1")
    assert "1.0e+6" in msg


def test_circle_outside_the_square_is_named(raw):
    msg = _bad(raw, lambda d: d["constraints"]["circle"].update(center=[0.35, 0.4]), "constraints.circle.center")
    assert "L_a" in msg
    _bad(raw, lambda d: d["constraints"]["circle"].update(radius=-0.1), "constraints.circle.radius")


def test_a_degenerate_line_is_refused_at_load_not_mid_run(raw):
    """One registry of constraint kinds (constraint_kinds.py) checks a constraint wherever it is built: the
    scenario's, a node's parameter, a teammate's config."""
    msg = _bad(raw, lambda d: d["constraints"]["line"].update(c1=0.0, c2=0.0), "constraints.line.c1")
    assert "c1 = c2 = 0" in msg
    _bad(raw, lambda d: d["constraints"]["line"].update(type="square"), "constraints.line.type")


def test_path_out_of_the_arms_reach_is_named(raw):
    def far(d):
        d["manipulator"]["curve"]["b6"] = 1.2
        d["manipulator"]["initial"]["wrist"][1] += 0.7

    assert "out of the arm's reach" in _bad(raw, far, "manipulator.curve")


def test_start_outside_the_tube_is_named(raw):
    _bad(raw, lambda d: d["unicycle"]["initial"].update(x1=0.2), "unicycle.initial")
    _bad(raw, lambda d: d["manipulator"]["initial"].update(wrist=[0.1, 0.5, 0.1]), "manipulator.initial.wrist")


def test_schedule_must_name_defined_constraints_in_increasing_time(raw):
    _bad(raw, lambda d: d["schedule"].append({"time": 30.0, "constraint": "square"}), "schedule[2].constraint")
    _bad(raw, lambda d: d["schedule"].append({"time": 20.0, "constraint": "line"}), "schedule[2].time")


def test_a_file_error_names_the_file_the_line_and_the_nearest_key(tmp_path):
    from spfp_core.runs.scenario import load_scenario

    text = paper_scenario_path().read_text()
    cases = [
        ("control_rate:", "control_rat:", "control_rat", "unknown key (did you mean 'control_rate'?)"),
        ("radius: 0.1", "radius: 100", "constraints.circle.radius", "does not fit"),
        ("{time: 25.0, constraint: circle}", "{time: 25.0, constraint: circel}", "schedule[1].constraint", "circel"),
    ]
    for old, new, field, message in cases:
        assert old in text
        bad = tmp_path / "bad.yaml"
        bad.write_text(text.replace(old, new, 1))
        line = next(i for i, ln in enumerate(bad.read_text().splitlines(), start=1) if new in ln)
        with pytest.raises(ConfigError) as err:
            load_scenario(bad)
        assert err.value.field == f"{bad}, line {line}: {field}", str(err.value)
        assert message in err.value.message
    weird = tmp_path / "weird.yaml"
    weird.write_text(text.replace("control_rate:", "zzzz:", 1))
    with pytest.raises(ConfigError, match=r"zzzz: unknown key \(valid here: .*control_rate"):
        load_scenario(weird)
