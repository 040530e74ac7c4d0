"""A team's run drawn from its log (spfp_core.runs.team_run.TeamLog, read from a bag or the embedded run):
per member its distance from its path and its speed along it, per edge its |G|, and e_v of the team law.
PNG, SI units (lengths in mm); a dotted line at each scheduled switch."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from spfp_core.runs.team_run import TeamLog  # noqa: E402
from spfp_core.runs.team_scenario import TeamScenario  # noqa: E402

from .figures import _MARGINS, DPI, _save, keep_inside, legend_once  # noqa: E402

FLOOR = 1e-12  # log axes: values below are drawn at this height


def _finish(fig: plt.Figure, ax: plt.Axes, path: Path) -> Path:
    legend_once(ax, fontsize=8)
    fig.subplots_adjust(**_MARGINS)
    keep_inside(fig, ax)
    return _save(fig, path)


def _switches(ax: plt.Axes, team: TeamScenario, end: float) -> None:
    for t, edge, name in team.schedule:
        if 0.0 < t <= end:
            ax.axvline(t, color="0.4", ls=":", lw=1.0, label=f"switch: {edge} to {name}")


def draw_team_figures(log: TeamLog, team: TeamScenario, out: Path) -> list[Path]:
    """members_distance.png, members_speed.png, edges_g.png, e_v.png in `out` (made if missing)."""
    out.mkdir(parents=True, exist_ok=True)
    end = float(log.t[-1])
    paths = []

    fig, ax = plt.subplots(figsize=(8, 4), dpi=DPI)
    for i, name in enumerate(team.names):
        ax.semilogy(log.t, np.maximum(np.abs(log.distance[:, i]) * 1e3, FLOOR), lw=0.8, label=name)
    _switches(ax, team, end)
    ax.set(xlabel="t [s]", ylabel="distance from its path [mm]", title="Each member's distance from its path")
    paths.append(_finish(fig, ax, out / "members_distance.png"))

    fig, ax = plt.subplots(figsize=(8, 4), dpi=DPI)
    for i, name in enumerate(team.names):
        ax.plot(log.t, log.eta2[:, i] * 1e3, lw=0.8, label=name)
    _switches(ax, team, end)
    ax.set(xlabel="t [s]", ylabel="eta2 [mm/s]", title="Each member's speed along its path")
    paths.append(_finish(fig, ax, out / "members_speed.png"))

    fig, ax = plt.subplots(figsize=(8, 4), dpi=DPI)
    for j, e in enumerate(team.edges):
        ax.semilogy(log.t, np.maximum(np.abs(log.g[:, j]), FLOOR), lw=0.8, label=f"{e.name} ({e.a}, {e.b})")
    _switches(ax, team, end)
    ax.set(xlabel="t [s]", ylabel="|G|", title="Each edge's constraint |G|")
    paths.append(_finish(fig, ax, out / "edges_g.png"))

    fig, ax = plt.subplots(figsize=(8, 4), dpi=DPI)
    ax.plot(log.t, log.e_v * 1e3, lw=0.8, color="tab:purple", label="e_v")
    _switches(ax, team, end)
    ax.set(xlabel="t [s]", ylabel="e_v [mm/s]", title="The team's speed error e_v (24)")
    paths.append(_finish(fig, ax, out / "e_v.png"))
    return paths
