"""Figures 3-7 of the paper redrawn from a recorded run (a Trace read from a bag). PNG, SI units
(lengths shown in mm where the paper uses mm). A constraint has one colour, by its name, in every figure and
every run (`constraint_color`), and one legend entry in a figure however often the run switched to it."""

from __future__ import annotations

import zlib
from collections.abc import Iterator
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from spfp_core.robots.arm.model import ArmKinematics, ArmModel  # noqa: E402
from spfp_core.runs.metrics import Trace  # noqa: E402
from spfp_core.runs.scenario import Scenario  # noqa: E402

# the paper's constraints' colours; any other name takes one of FALLBACK_COLORS by a checksum of the name
CONSTRAINT_COLORS = {"line": "tab:blue", "circle": "tab:red", "periodic": "tab:green", "velocity": "tab:purple"}
FALLBACK_COLORS = ("tab:orange", "tab:brown", "tab:pink", "tab:olive", "tab:cyan", "tab:gray")
EV_SCALE_MM_S = 5.0  # Fig. 7's y range is +-this, the paper's
DPI = 110  # drawn and saved at this resolution, so that measured text extents are the saved ones


def constraint_color(name: str) -> str:
    """The colour of the constraint `name`: fixed for the paper's, otherwise a function of the name alone."""
    fixed = CONSTRAINT_COLORS.get(name)
    return fixed if fixed else FALLBACK_COLORS[zlib.crc32(name.encode()) % len(FALLBACK_COLORS)]


def _segments(trace: Trace) -> list[tuple[float, float, str]]:
    """(from [s], to [s], constraint) of each stretch of one active constraint, as recorded on /sync/status."""
    t, names = trace.status_t, trace.status_constraint
    if len(t) == 0:
        return []
    out, start = [], 0
    for k in range(1, len(names) + 1):
        if k == len(names) or names[k] != names[start]:
            out.append((float(t[start]), float(t[k]) if k < len(names) else np.inf, names[start]))
            start = k
    return out


def _mark_switches(ax: plt.Axes, segments: list[tuple[float, float, str]], legend: bool = True) -> None:
    """A dotted line at each switch in the colour of the constraint switched to, labelled `switch to <name>`
    (a leading `_` keeps it out of the legend when `legend` is false)."""
    for t0, _, name in segments[1:]:
        ax.axvline(
            t0, color=constraint_color(name), ls=":", lw=1.2, label=("" if legend else "_") + f"switch to {name}"
        )


def legend_once(ax: plt.Axes, **kwargs: object) -> None:
    """The axes' legend with each label once (the first artist that carries it)."""
    unique: dict[str, object] = {}
    for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
        unique.setdefault(label, handle)
    ax.legend(list(unique.values()), list(unique), **kwargs)


def keep_inside(fig: plt.Figure, ax: plt.Axes, pad: float = 3.0) -> None:
    """Moves the edges of `ax` inward by what its tick labels, axis labels, title, texts and legend stick out
    of the canvas (to `pad` px from its border); a figure whose fixed margins hold everything is not changed.
    A few text measurements, no layout engine."""
    renderer = fig.canvas.get_renderer()
    width, height = fig.bbox.width, fig.bbox.height
    for _ in range(3):  # a moved edge moves the ticks a little: measure again
        extra = [*ax.texts, *([ax.get_legend()] if ax.get_legend() else [])]
        bb = ax.get_tightbbox(renderer, bbox_extra_artists=extra)
        left, right = max(0.0, pad - bb.x0), max(0.0, bb.x1 - width + pad)
        bottom, top = max(0.0, pad - bb.y0), max(0.0, bb.y1 - height + pad)
        if not (left or right or bottom or top):
            return
        p = ax.get_position()
        ax.set_position(
            [p.x0 + left / width, p.y0 + bottom / height, p.width - (left + right) / width,
             p.height - (bottom + top) / height]
        )  # fmt: skip


# fixed margins (fitted to the usual labels once; keep_inside moves them only for wider labels)
_MARGINS = {"left": 0.08, "right": 0.98, "bottom": 0.12, "top": 0.91}


def draw_figures(trace: Trace, sc: Scenario, da: np.ndarray, db: np.ndarray, out: Path) -> list[Path]:
    """Write fig3 ... fig7 PNGs into `out`; returns their paths."""
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, fig in figures(trace, sc, da, db):
        paths.append(_save(fig, out / name))
    return paths


def figures(trace: Trace, sc: Scenario, da: np.ndarray, db: np.ndarray) -> Iterator[tuple[str, plt.Figure]]:
    """(file name, figure) of Figures 3-7, one at a time (the caller saves and closes each)."""
    ca, cb = sc.curves()
    segments = _segments(trace)

    # Fig. 3: output trajectories
    kin = ArmKinematics(ArmModel.from_urdf(sc.urdf))
    wrist = np.array([kin.position(q) for q in trace.joint_q[:: max(1, len(trace.joint_q) // 5000)]])
    fig = plt.figure(figsize=(11, 4.8), dpi=DPI)
    fig.subplots_adjust(left=0.07, right=0.97, bottom=0.11, top=0.86, wspace=0.25)
    ax = fig.add_subplot(1, 2, 1)
    pa = ca.sample(400)
    ax.plot(pa[:, 0], pa[:, 1], "k--", lw=1, label="$C_a$")
    ax.plot(trace.odom[:, 0], trace.odom[:, 1], "b", lw=1, label="$y_a(t)$")
    ax.plot(trace.odom[0, 0], trace.odom[0, 1], "bo", ms=4, label="start")
    ax.set_xlabel("$y_{a,1}$ [m]")
    ax.set_ylabel("$y_{a,2}$ [m]")
    ax.set_aspect("equal")
    ax.xaxis.set_major_locator(MaxNLocator(6))  # tick labels apart
    ax.legend(loc="best", fontsize=8)
    ax.set_title("unicycle")
    ax3 = fig.add_subplot(1, 2, 2, projection="3d")
    pb = cb.sample(400)
    ax3.plot(pb[:, 0], pb[:, 1], pb[:, 2], "k--", lw=1, label="$C_b$")
    ax3.plot(wrist[:, 0], wrist[:, 1], wrist[:, 2], "r", lw=1, label="$y_b(t)$")
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    ax3.legend(loc="best", fontsize=8)
    ax3.set_title("manipulator wrist")
    fig.suptitle("Fig. 3: output trajectories")
    yield "fig3_outputs.png", fig

    # Fig. 4: distance to the paths (attractivity, no jump at the switch)
    fig, ax = plt.subplots(figsize=(9, 4.2), dpi=DPI)
    fig.subplots_adjust(**_MARGINS)
    ax.semilogy(trace.odom_t, np.maximum(da, 1e-12) * 1e3, "b", lw=1, label="unicycle")
    ax.semilogy(trace.joint_t, np.maximum(db, 1e-12) * 1e3, "r", lw=1, label="manipulator")
    _mark_switches(ax, segments)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("distance to path [mm]")
    ax.grid(True, which="both", alpha=0.3)
    legend_once(ax, fontsize=8)
    ax.set_title("Fig. 4: attractivity and invariance of the paths")
    keep_inside(fig, ax)
    yield "fig4_distance.png", fig

    # Fig. 5: eta1_a vs eta1_b with the constraints' zero sets; the legend right of the axes, off the data
    fig, ax = plt.subplots(figsize=(8.6, 6), dpi=DPI)
    fig.subplots_adjust(left=0.1, right=0.66, bottom=0.09, top=0.93)
    gs = np.linspace(0.0, ca.length, 150), np.linspace(0.0, cb.length, 150)
    A, B = np.meshgrid(*gs)
    used = list(dict.fromkeys(name for *_, name in segments)) or [sc.schedule[0][1]]
    eta = trace.extra.get("eta")
    for name in used:
        color = constraint_color(name)
        c = sc.constraints[name].build(ca.length, cb.length)
        zero_set = c.domain == "position"
        if zero_set:
            G = np.vectorize(lambda a, b, c=c: c.evaluate(a, b).g)(A, B)
            ax.contour(A, B, G, levels=[0.0], colors=color, linewidths=1.0, linestyles="--")
        parts = ["$G^{-1}(0)$"] if zero_set else []
        if eta is not None:
            t_eta, ea, eb = eta
            starts = []
            for t0, t1, seg in segments:
                if seg == name:
                    on = (t_eta >= t0) & (t_eta < t1)
                    ax.plot(ea[on], eb[on], ".", ms=1.5, color=color)
                    starts.append(f"{t0:g} s")
            parts.append(f"$\\eta_1$ from {', '.join(starts)}")
        if not parts:
            continue
        # one entry per constraint: its zero set's dashes and its eta1 points' marker, full size
        ax.plot([], [], ls="--" if zero_set else "none", marker="o" if eta is not None else "none", ms=5,
                color=color, label=f"{name}: {' and '.join(parts)}")  # fmt: skip
    ax.set_xlim(0, ca.length)
    ax.set_ylim(0, cb.length)
    ax.set_xlabel(r"$\eta_1^a$ [m]")
    ax.set_ylabel(r"$\eta_1^b$ [m]")
    legend_once(ax, fontsize=8, loc="upper left", bbox_to_anchor=(1.03, 1.0), borderaxespad=0.0, title="constraint")
    ax.set_title(r"Fig. 5: $\eta_1^a$ vs $\eta_1^b$")
    keep_inside(fig, ax)
    yield "fig5_phase.png", fig

    # Fig. 6: G vs time
    fig, ax = plt.subplots(figsize=(9, 4.2), dpi=DPI)
    fig.subplots_adjust(**_MARGINS)
    t = trace.status_t
    for t0, t1, name in segments:
        on = (t >= t0) & (t <= t1)  # the switch step in both: the line has no gap
        ax.plot(t[on], trace.status_g[on], color=constraint_color(name), lw=1, label=f"G of {name}")
    _mark_switches(ax, segments, legend=False)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$G(\eta_1^a, \eta_1^b)$")
    ax.grid(True, alpha=0.3)
    legend_once(ax, fontsize=8)
    ax.set_title("Fig. 6: synchronization function")
    keep_inside(fig, ax)
    yield "fig6_G.png", fig

    # Fig. 7: velocity tracking error (24), on the paper's scale; what lies beyond it is named on the figure
    fig, ax = plt.subplots(figsize=(9, 4.2), dpi=DPI)
    fig.subplots_adjust(**_MARGINS)
    ev = trace.status_ev * 1e3
    ax.plot(t, ev, "b", lw=1)
    _mark_switches(ax, segments, legend=False)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$e_v$ [mm/s]")
    ax.set_ylim(-EV_SCALE_MM_S, EV_SCALE_MM_S)
    ax.grid(True, alpha=0.3)
    ax.set_title("Fig. 7: velocity tracking error (24)")
    off = off_scale_note(t, ev)
    if off:
        ax.text(0.99, 0.97, off, transform=ax.transAxes, ha="right", va="top", ma="left", fontsize=8,
                bbox={"boxstyle": "round", "fc": "white", "ec": "0.6", "alpha": 0.9})  # fmt: skip
    keep_inside(fig, ax)
    yield "fig7_ev.png", fig


def off_scale_note(t: np.ndarray, ev_mm_s: np.ndarray) -> str:
    """Fig. 7's note when |e_v| leaves the +-EV_SCALE_MM_S range: the stretches of time off the scale (the
    first three) and the largest |e_v| with its time; '' when all lies on the scale."""
    mag = np.abs(np.where(np.isfinite(ev_mm_s), ev_mm_s, 0.0))
    off = mag > EV_SCALE_MM_S
    if not off.any():
        return ""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], off.astype(np.int8), [0]])))
    stretches = [f"[{t[a]:.2f}, {t[b - 1]:.2f}] s" for a, b in zip(edges[::2], edges[1::2], strict=True)]
    more = f" and {len(stretches) - 3} more" if len(stretches) > 3 else ""
    k = int(np.argmax(mag))
    return (
        f"off the ±{EV_SCALE_MM_S:g} mm/s scale on {', '.join(stretches[:3])}{more}\n"
        f"max |$e_v$| = {mag[k]:.3g} mm/s at t = {t[k]:.2f} s"
    )


def _save(fig: plt.Figure, path: Path) -> Path:
    fig.savefig(path, dpi=DPI, pil_kwargs={"compress_level": 1})  # fast to write, about 20 % larger
    plt.close(fig)
    return path
