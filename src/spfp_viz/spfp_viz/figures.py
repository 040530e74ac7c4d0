"""Figures 3-7 of the paper redrawn from a recorded run (a Trace read from a bag). PNG, SI units
(lengths shown in mm where the paper uses mm)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from spfp_core.arm_model import ArmKinematics, ArmModel  # noqa: E402
from spfp_core.metrics import Trace  # noqa: E402
from spfp_core.scenario import Scenario  # noqa: E402

COLORS = ["tab:blue", "tab:red", "tab:green", "tab:purple"]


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


def _mark_switches(ax: plt.Axes, segments: list[tuple[float, float, str]], label: bool = True) -> None:
    for i, (t0, _, name) in enumerate(segments[1:]):
        ax.axvline(t0, color="k", ls=":", lw=1, label=f"switch to {name}" if label and i == 0 else None)


# fixed margins (fitted to the labels once): a layout engine would measure every text again, per figure
_MARGINS = {"left": 0.08, "right": 0.98, "bottom": 0.12, "top": 0.91}


def draw_figures(trace: Trace, sc: Scenario, da: np.ndarray, db: np.ndarray, out: Path) -> list[Path]:
    """Write fig3 ... fig7 PNGs into `out`; returns their paths."""
    out.mkdir(parents=True, exist_ok=True)
    ca, cb = sc.curves()
    kin = ArmKinematics(ArmModel.from_urdf(sc.urdf))
    wrist = np.array([kin.position(q) for q in trace.joint_q[:: max(1, len(trace.joint_q) // 5000)]])
    segments = _segments(trace)
    paths = []

    # Fig. 3: output trajectories
    fig = plt.figure(figsize=(11, 4.8))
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
    paths.append(_save(fig, out / "fig3_outputs.png"))

    # Fig. 4: distance to the paths (attractivity, no jump at the switch)
    fig, ax = plt.subplots(figsize=(9, 4.2))
    fig.subplots_adjust(**_MARGINS)
    ax.semilogy(trace.odom_t, np.maximum(da, 1e-12) * 1e3, "b", lw=1, label="unicycle")
    ax.semilogy(trace.joint_t, np.maximum(db, 1e-12) * 1e3, "r", lw=1, label="manipulator")
    _mark_switches(ax, segments)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("distance to path [mm]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Fig. 4: attractivity and invariance of the paths")
    paths.append(_save(fig, out / "fig4_distance.png"))

    # Fig. 5: eta1_a vs eta1_b with the constraints' zero sets
    fig, ax = plt.subplots(figsize=(6, 6))
    fig.subplots_adjust(left=0.13, right=0.96, bottom=0.09, top=0.93)
    gs = np.linspace(0.0, ca.length, 150), np.linspace(0.0, cb.length, 150)
    A, B = np.meshgrid(*gs)
    used = list(dict.fromkeys(name for *_, name in segments)) or [sc.schedule[0][1]]
    for i, name in enumerate(used):
        c = sc.constraints[name].build(ca.length, cb.length)
        if c.domain != "position":
            continue
        G = np.vectorize(lambda a, b, c=c: c.evaluate(a, b).g)(A, B)
        ax.contour(A, B, G, levels=[0.0], colors=COLORS[i % 4], linewidths=1.0, linestyles="--")
        ax.plot([], [], ls="--", color=COLORS[i % 4], label=f"$G^{{-1}}(0)$: {name}")
    eta = trace.extra.get("eta")
    if eta is not None:
        t_eta, ea, eb = eta
        for t0, t1, name in segments:
            on = (t_eta >= t0) & (t_eta < t1)
            color = COLORS[used.index(name) % 4]
            ax.plot(ea[on], eb[on], ".", ms=1, color=color, label=f"$\\eta_1$ under {name} from {t0:g} s")
    ax.set_xlim(0, ca.length)
    ax.set_ylim(0, cb.length)
    ax.set_xlabel(r"$\eta_1^a$ [m]")
    ax.set_ylabel(r"$\eta_1^b$ [m]")
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title(r"Fig. 5: $\eta_1^a$ vs $\eta_1^b$")
    paths.append(_save(fig, out / "fig5_phase.png"))

    # Fig. 6: G vs time
    fig, ax = plt.subplots(figsize=(9, 4.2))
    fig.subplots_adjust(**_MARGINS)
    t = trace.status_t
    for t0, t1, name in segments:
        on = (t >= t0) & (t <= t1)  # the switch step in both: the line has no gap
        ax.plot(t[on], trace.status_g[on], color=COLORS[used.index(name) % 4], lw=1, label=f"G of {name}")
    _mark_switches(ax, segments, label=False)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$G(\eta_1^a, \eta_1^b)$")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Fig. 6: synchronization function")
    paths.append(_save(fig, out / "fig6_G.png"))

    # Fig. 7: velocity tracking error (24)
    fig, ax = plt.subplots(figsize=(9, 4.2))
    fig.subplots_adjust(**_MARGINS)
    ax.plot(t, trace.status_ev * 1e3, "b", lw=1)
    _mark_switches(ax, segments, label=False)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$e_v$ [mm/s]")
    ax.set_ylim(-5, 5)
    ax.grid(True, alpha=0.3)
    ax.set_title("Fig. 7: velocity tracking error (24)")
    paths.append(_save(fig, out / "fig7_ev.png"))
    return paths


def _save(fig: plt.Figure, path: Path) -> Path:
    fig.savefig(path, dpi=110, pil_kwargs={"compress_level": 1})  # fast to write, about 20 % larger
    plt.close(fig)
    return path
