"""Figures 3-7 and sweep.png drawn from short embedded runs (4 s, switched line -> circle -> periodic ->
circle, and periodic -> line -> circle) and from a sweep's summary: every text drawn lies inside the canvas,
each constraint has one legend entry and the colour of its name in both runs, each switch line names the
constraint switched to, Fig. 5's legend lies off the data, Fig. 7 names what leaves its scale, sweep.png
draws a value under its floor apart and the runs without and with the observer in their own style."""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
from dataclasses import asdict, replace
from unittest.mock import patch

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.colors import to_rgba
from matplotlib.text import Text
from spfp_viz.figures import (
    CONSTRAINT_COLORS,
    EV_SCALE_MM_S,
    FALLBACK_COLORS,
    constraint_color,
    draw_figures,
    figures,
)

from spfp_bringup.sweep import corner_cases, draw, summarize, sweep_figure
from spfp_core.runs.embedded import EmbeddedRun
from spfp_core.runs.metrics import recorded_switches, trace_from_log

SCHEDULE_A = ((0.0, "line"), (1.0, "circle"), (2.0, "periodic"), (3.0, "circle"))
SCHEDULE_B = ((0.0, "periodic"), (1.0, "line"), (2.0, "circle"))
NAMES = ("fig3_outputs.png", "fig4_distance.png", "fig5_phase.png", "fig6_G.png", "fig7_ev.png")


def _run(paper, schedule):  # noqa: ANN001, ANN202
    sc = paper.with_options(duration=4.0, schedule=schedule)
    log = EmbeddedRun(sc).run()
    trace = trace_from_log(log)
    trace.extra["eta"] = (log.t, log.eta_a[:, 0], log.eta_b[:, 0])  # what bag_read.read_trace adds
    return trace, sc, log.dist_a, log.dist_b


@pytest.fixture(scope="module")
def run_a(paper):  # noqa: ANN001, ANN201
    return _run(paper, SCHEDULE_A)


@pytest.fixture(scope="module")
def run_b(paper):  # noqa: ANN001, ANN201
    return _run(paper, SCHEDULE_B)


def _drawn(run):  # noqa: ANN001, ANN202
    """The run's figures, closed once the module is done with them."""
    figs = dict(figures(*run))
    yield figs
    for fig in figs.values():
        plt.close(fig)


@pytest.fixture(scope="module")
def figs_a(run_a):  # noqa: ANN001, ANN201
    yield from _drawn(run_a)


@pytest.fixture(scope="module")
def figs_b(run_b):  # noqa: ANN001, ANN201
    yield from _drawn(run_b)


def _drawn_texts(fig) -> list:  # noqa: ANN001
    """Draws `fig` as savefig does; the (text, window extent) of every non-empty text drawn."""
    drawn = []
    original = Text.draw

    def draw_text(self, renderer):  # noqa: ANN001, ANN202
        original(self, renderer)
        if self.get_visible() and self.get_text().strip():
            drawn.append((self.get_text(), self.get_window_extent(renderer)))

    with patch.object(Text, "draw", draw_text):
        fig.canvas.draw()
    return drawn


def _outside(fig) -> list:  # noqa: ANN001
    texts = _drawn_texts(fig)
    assert len(texts) > 10  # tick labels, axis labels, title, legend at least
    w, h = fig.bbox.width, fig.bbox.height
    return [(s, b.bounds) for s, b in texts if b.x0 < -0.5 or b.y0 < -0.5 or b.x1 > w + 0.5 or b.y1 > h + 0.5]


def _entries(fig) -> list[tuple[str, object]]:  # noqa: ANN001
    """(label, handle) of each legend entry of the figure's axes."""
    out = []
    for ax in fig.axes:
        leg = ax.get_legend()
        if leg is not None:
            out += [(t.get_text(), h) for t, h in zip(leg.get_texts(), leg.legend_handles, strict=True)]
    return out


def _naming(entries, name: str) -> list:  # noqa: ANN001
    return [(label, h) for label, h in entries if re.search(rf"\b{name}\b", label)]


def test_every_text_lies_inside_the_canvas(figs_a, figs_b):
    for figs in (figs_a, figs_b):
        assert list(figs) == list(NAMES)
        for name, fig in figs.items():
            assert _outside(fig) == [], name


@pytest.mark.parametrize("scale", [0.3, 3e-4])
def test_wide_tick_labels_stay_inside_the_canvas(run_b, scale):
    """G's tick labels as wide as -0.075 or -0.00010: the margin makes room for them and the axis label."""
    trace, sc, da, db = run_b
    figs = dict(figures(replace(trace, status_g=trace.status_g * scale), sc, da, db))
    assert _outside(figs["fig6_G.png"]) == []
    for fig in figs.values():
        plt.close(fig)


def test_draw_figures_writes_the_five_figures(run_a, tmp_path):
    paths = draw_figures(*run_a, tmp_path)
    assert [p.name for p in paths] == list(NAMES)
    assert all(p.stat().st_size > 10_000 for p in paths)


def test_one_legend_entry_per_constraint_in_its_fixed_colour(figs_a, figs_b):
    colours = {}
    for figs, schedule in ((figs_a, SCHEDULE_A), (figs_b, SCHEDULE_B)):
        used = {name for _, name in schedule}
        targets = {name for _, name in schedule[1:]}
        for fig_name, names in (("fig4_distance.png", targets), ("fig5_phase.png", used), ("fig6_G.png", used)):
            entries = _entries(figs[fig_name])
            for name in ("line", "circle", "periodic"):
                mine = _naming(entries, name)
                assert len(mine) == (name in names), (fig_name, name, [label for label, _ in entries])
                for _, handle in mine:
                    colours.setdefault(name, set()).add(to_rgba(handle.get_color()))
        # the data carry the colour of their constraint too: G of each stretch
        ax = figs["fig6_G.png"].axes[0]
        for line in ax.get_lines():
            if line.get_label().startswith("G of "):
                assert to_rgba(line.get_color()) == to_rgba(constraint_color(line.get_label()[5:]))
    # the same colour in both runs, whatever the order of the constraints, and the paper's mapping
    assert colours == {name: {to_rgba(CONSTRAINT_COLORS[name])} for name in ("line", "circle", "periodic")}


def test_a_constraint_of_another_name_has_a_colour_of_its_name_alone():
    """The same colour in a process with another seed of str hashing (not hash(), not the order of use)."""
    code = "from spfp_viz.figures import constraint_color; print(constraint_color('my_loop'))"
    env = {**os.environ, "PYTHONHASHSEED": "12345"}
    there = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
    here = constraint_color("my_loop")
    assert there.stdout.strip() == here and here in FALLBACK_COLORS
    assert here not in CONSTRAINT_COLORS.values()


def test_each_switch_line_names_the_constraint_switched_to(run_a, figs_a):
    switches = recorded_switches(run_a[0])
    assert [to for _, _, to in switches] == ["circle", "periodic", "circle"]
    figs = figs_a
    for fig_name in ("fig4_distance.png", "fig6_G.png", "fig7_ev.png"):
        lines = [ln for ln in figs[fig_name].axes[0].get_lines() if "switch to" in ln.get_label()]
        assert [(ln.get_xdata()[0], ln.get_label().lstrip("_")) for ln in lines] == [
            (t, f"switch to {to}") for t, _, to in switches
        ], fig_name
        assert [to_rgba(ln.get_color()) for ln in lines] == [to_rgba(constraint_color(to)) for *_, to in switches]
    legend = [label for label, _ in _entries(figs["fig4_distance.png"])]
    assert legend == ["unicycle", "manipulator", "switch to circle", "switch to periodic"]


def test_fig5_legend_lies_off_the_data_with_visible_markers(figs_a):
    fig = figs_a["fig5_phase.png"]
    fig.canvas.draw()
    ax = fig.axes[0]
    renderer = fig.canvas.get_renderer()
    legend, axes = ax.get_legend().get_window_extent(renderer), ax.get_window_extent(renderer)
    assert legend.x0 >= axes.x1  # right of the axes: it covers no curve
    for label, handle in _entries(fig):
        assert handle.get_marker() == "o" and handle.get_markersize() >= 4, label


def test_fig7_names_what_lies_off_its_scale(run_a, figs_a):
    trace, sc, da, db = run_a
    ev = np.abs(trace.status_ev) * 1e3
    assert ev.max() > EV_SCALE_MM_S  # the start-up from 20 mm off the path
    ax = figs_a["fig7_ev.png"].axes[0]
    assert ax.get_ylim() == (-EV_SCALE_MM_S, EV_SCALE_MM_S)
    notes = [t.get_text() for t in ax.texts]
    assert len(notes) == 1 and "off the" in notes[0], notes
    k = int(np.argmax(ev))
    assert f"max |$e_v$| = {ev[k]:.3g} mm/s at t = {trace.status_t[k]:.2f} s" in notes[0]
    assert notes[0].startswith(f"off the ±{EV_SCALE_MM_S:g} mm/s scale on [{trace.status_t[0]:.2f}, ")
    # scaled into the range: no note
    small = replace(trace, status_ev=trace.status_ev * (0.9 * EV_SCALE_MM_S / ev.max()))
    figs = dict(figures(small, sc, da, db))
    assert len(figs["fig7_ev.png"].axes[0].texts) == 0
    for fig in figs.values():
        plt.close(fig)


def _sweep_rows() -> list[dict]:
    """A sweep's summary of two corners without and two with the observer: a check with a value of 0 and
    one far below 1e-6 of its limit, one no run reaches, one without a limit."""
    cases = [c for k, c in enumerate(corner_cases(100.0)) if k in (0, 1, 8, 9)]
    per_case = [
        (2e-2, 3e-2, 3e-13, 0.0),  # unicycle distance [m]: the observer's runs at 3e-10 of the limit and 0
        (1e-4, 2e-4, 1e-7, 2e-7),  # arm distance [m]
        (None, None, None, None),  # a window past the end
    ]
    names = ["unicycle distance to path on [0, 10) [m]", "manipulator distance to path on [10, 15] [m]",
             "|e_v| on [20, 20] [m/s]"]  # fmt: skip
    results = []
    for k, case in enumerate(cases):
        checks = [
            {"name": n, "value": v[k], "limit": 1e-3, "pass": None if v[k] is None else v[k] <= 1e-3}
            for n, v in zip(names, per_case, strict=True)
        ]
        checks.append({"name": "unicycle speed x4 changes sign after the switch", "value": True, "pass": True})
        results.append({"case": asdict(case), "label": case.label, "metrics": {"checks": checks}})
    return summarize(results)


def test_sweep_png_texts_inside_and_a_value_under_the_floor_apart(tmp_path):
    rows = _sweep_rows()
    assert rows[0]["observers"] == [0.0, 0.0, 100.0, 100.0]
    fig = sweep_figure(rows, "short.yaml: 4 runs (corners)")
    assert _outside(fig) == []
    ax = fig.axes[0]
    floor = 1e-10  # the decade of the smallest positive value / limit, 3e-10
    assert ax.get_ylim()[0] < floor
    points = [ln for ln in ax.get_lines() if ln.get_marker() not in ("None", "", None) and len(ln.get_ydata())]
    drawn = {(ln.get_marker(), to_rgba(ln.get_color())): set() for ln in points}
    for ln in points:
        drawn[(ln.get_marker(), to_rgba(ln.get_color()))] |= {float(f"{y:.6g}") for y in ln.get_ydata()}
    without, with_obs = ("o", to_rgba("tab:blue")), ("s", to_rgba("tab:orange"))
    below = ("v", to_rgba("k"))
    assert drawn == {without: {20.0, 30.0, 0.1, 0.2}, with_obs: {3e-10, 1e-4, 2e-4}, below: {floor}}
    legend = {label: (h.get_marker(), to_rgba(h.get_color())) for label, h in _entries(fig)}
    assert legend["without the observer"] == without and legend["with the observer (100 rad/s)"] == with_obs
    assert legend[f"0 or below {floor:.0e}: drawn at {floor:.0e}"] == below
    assert "n/a" in [t.get_text() for t in ax.texts]  # the check no run reaches
    plt.close(fig)
    draw(rows, "short.yaml: 4 runs (corners)", tmp_path / "sweep.png")
    assert (tmp_path / "sweep.png").stat().st_size > 10_000


def test_sweep_png_a_value_under_the_lowest_floor_is_drawn_at_it():
    rows = _sweep_rows()
    rows[0]["values"] = [math.nan, 1e-3, 1e-20, 0.0]  # 1e-17 of the limit: under FLOOR
    fig = sweep_figure(rows, "t")
    at_floor = [ln for ln in fig.axes[0].get_lines() if ln.get_marker() == "v" and len(ln.get_ydata())]
    assert sorted(y for ln in at_floor for y in ln.get_ydata()) == [1e-12, 1e-12]
    plt.close(fig)
