"""`spfp sweep`: one scenario over many draws of its plant uncertainty (seeds), or over the corners of
the uncertainty box with and without the disturbance observer, in parallel processes and without bags.
Per run the acceptance figures of metrics.py (distances as the controllers computed them, which equal
the ones recomputed from a bag to 1e-16); at the end a table, a figure and sweep.json.

A corner puts every joint's armature, damping and link mass at one bound of its interval: signs
(armature, damping, mass) in {-1, +1}^3, 8 corners (not the 2^12 of each joint on its own)."""

from __future__ import annotations

import itertools
import math
import multiprocessing
import statistics
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import yaml

from .progress import Progress


@dataclass(frozen=True)
class Case:
    """One run: a seed of the draw or a corner of the box, and the observer's bandwidth (0: off)."""

    seed: int | None
    corner: tuple[int, int, int] | None
    observer: float

    @property
    def label(self) -> str:
        obs = f", observer {self.observer:g} rad/s" if self.observer else ""
        if self.corner is not None:
            signs = " ".join(f"{'+' if s > 0 else '-'}{k}" for s, k in zip(self.corner, "adm", strict=True))
            return f"corner {signs}{obs}"
        return f"seed {self.seed}{obs}"


def seed_cases(first: int, n: int, observer: float) -> list[Case]:
    return [Case(first + k, None, observer) for k in range(n)]


def corner_cases(observer: float) -> list[Case]:
    """The 8 corners, each without and with the observer."""
    corners = list(itertools.product((-1, 1), repeat=3))
    return [Case(None, c, obs) for obs in (0.0, observer) for c in corners]


def run_case(text: str, source: str, case: Case) -> dict[str, Any]:
    """The scenario (as scenario_text or team_text wrote it) for one case; an error is returned, not raised."""
    from spfp_core.runs.embedded import EmbeddedRun
    from spfp_core.runs.metrics import compute_metrics, trace_from_log
    from spfp_core.runs.scenario import parse_scenario
    from spfp_core.runs.team_scenario import is_team_file

    out: dict[str, Any] = {"case": asdict(case), "label": case.label}
    data = yaml.safe_load(text)
    if is_team_file(data):
        return _run_team_case(data, source, case, out)
    try:
        sc = parse_scenario(data, source=source)
        u = sc.uncertainty
        u = replace(u, corner=case.corner) if case.corner is not None else replace(u, seed=case.seed)
        sc = sc.with_options(uncertainty=u, arm_gains=replace(sc.arm_gains, observer_bandwidth=case.observer))
        t0 = time.perf_counter()
        log = EmbeddedRun(sc).run()
        out["sim_s"] = time.perf_counter() - t0
        out["metrics"] = compute_metrics(trace_from_log(log), sc, log.dist_a, log.dist_b)
    except Exception as err:
        out["error"] = f"{type(err).__name__}: {err}"
    return out


def case_team(team: Any, case: Case) -> Any:  # noqa: ANN401
    """The team of one case: every arm at the case's corner, or drawing seed + its ordinal, with the case's
    observer."""
    from spfp_core.runs.team_scenario import ArmMember

    members, arm = [], 0
    for m in team.members:
        if isinstance(m, ArmMember):
            u = m.uncertainty
            u = replace(u, corner=case.corner) if case.corner is not None else replace(u, seed=case.seed + arm)
            m = replace(m, uncertainty=u, gains=replace(m.gains, observer_bandwidth=case.observer))
            arm += 1
        members.append(m)
    return replace(team, members=tuple(members))


def _run_team_case(data: dict, source: str, case: Case, out: dict[str, Any]) -> dict[str, Any]:
    """A team's case: its embedded run (team_run) and team_metrics' checks against the uncertain limits."""
    from spfp_core.runs.metrics import verdict
    from spfp_core.runs.team_metrics import team_checks
    from spfp_core.runs.team_run import run_team
    from spfp_core.runs.team_scenario import parse_team

    try:
        team = case_team(parse_team(data, source=source), case)
        t0 = time.perf_counter()
        log = run_team(team, uncertain=True)
        out["sim_s"] = time.perf_counter() - t0
        checks = team_checks(log, team, "uncertain")
        kinds = [mm.kind for mm in team.members]
        out["metrics"] = {"team": list(team.names), "kinds": kinds, "checks": checks, "passed": verdict(checks)}
    except Exception as err:
        out["error"] = f"{type(err).__name__}: {err}"
    return out


def run_sweep(text: str, source: str, cases: list[Case], jobs: int) -> list[dict[str, Any]]:
    """Every case in `jobs` processes (fresh interpreters: nothing inherited); results in the cases' order."""
    results: list[dict[str, Any] | None] = [None] * len(cases)
    bar = Progress("sweep")
    bar(0.0)
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=min(jobs, len(cases)), mp_context=ctx) as pool:
        futures = {pool.submit(run_case, text, source, c): i for i, c in enumerate(cases)}
        for done, fut in enumerate(as_completed(futures), start=1):
            results[futures[fut]] = fut.result()
            bar(done / len(cases))
    bar.done()
    return [r for r in results if r is not None]


def summarize(results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per acceptance check over the runs that finished: limit, min / median / max, the worst run, passes."""
    ok = [r for r in results if "metrics" in r]
    if not ok:
        return []
    rows = []
    for i, check in enumerate(ok[0]["metrics"]["checks"]):
        entries = [(r["metrics"]["checks"][i], r["label"]) for r in ok]
        applies = [c for c, _ in entries if c["pass"] is not None]  # a check may not apply (metrics.py)
        row: dict[str, Any] = {
            "name": check["name"],
            "runs": len(applies),
            "passed": sum(bool(c["pass"]) for c in applies),
        }
        if not applies:  # the runs do not reach its window: no figures, the reason
            row["why"] = next(c.get("why", "") for c, _ in entries)
        if "limit" in check:
            vals = [(math.nan if c["value"] is None else float(c["value"]), label) for c, label in entries]
            finite = [v for v, _ in vals if math.isfinite(v)]
            worst = max(((v, label) for v, label in vals if math.isfinite(v)), default=(math.nan, "none"))
            row.update(
                limit=check["limit"],
                min=min(finite) if finite else math.nan,
                median=statistics.median(finite) if finite else math.nan,
                max=max(finite) if finite else math.nan,
                worst=worst[1],
                values=[v for v, _ in vals],
                labels=[label for _, label in vals],
                observers=[float(r["case"]["observer"]) for r in ok],
            )
        rows.append(row)
    return rows


def _finite_max(values: Any) -> float:
    vals = [float(v) for v in values if math.isfinite(float(v))]
    return max(vals) if vals else math.nan


def _team_figures(m: dict[str, Any]) -> tuple[float, ...]:
    """A team's run_line figures from its checks (team_metrics' names): the unicycles' and the arms' largest
    distance [mm], the largest |G| before the switch, |G| / r^2 late, |e_v| [mm/s]."""
    kinds = dict(zip(m["team"], m["kinds"], strict=True))

    def largest(pick: Any) -> float:
        return _finite_max(c["value"] for c in m["checks"] if c["value"] is not None and pick(c["name"]))

    def distance(kind: str) -> float:
        return largest(lambda n: " distance on " in n and kinds.get(n.split(" ", 1)[0]) == kind)

    return (
        distance("unicycle") * 1e3,
        distance("manipulator") * 1e3,
        largest(lambda n: n.startswith("|G| of") and "/ r^2" not in n and n.endswith(")")),  # the window before
        largest(lambda n: "/ r^2" in n),
        largest(lambda n: n.startswith("|e_v|")) * 1e3,
    )


def run_line(r: dict[str, Any]) -> str:
    """A run's verdict and its figures, each the largest over the windows (units as in metrics.json)."""
    if "error" in r:
        return f"  ERROR {r['label']}: {r['error']}"
    m = r["metrics"]
    if "team" in m:  # a team's: the largest of its members' and edges' checks of each kind
        figs = _team_figures(m)
    else:
        d = m["distance_to_path_max_m"]
        figs = (
            _finite_max(d["unicycle"].values()) * 1e3,
            _finite_max(d["manipulator"].values()) * 1e3,
            _finite_max(list(m["g_max"].values())[:1]),
            float(m["g_late_over_r2"]),
            _finite_max(m["e_v_max_mps"].values()) * 1e3,
        )
    failed = sum(c["pass"] is False for c in m["checks"])
    verdict = f"FAIL ({failed} checks)" if failed else "PASS" if m["passed"] else "n/a (no check applies)"
    return (
        "  "
        + " ".join(f"{v:10.3g}" if math.isfinite(v) else f"{'n/a':>10}" for v in figs)
        + f"  {verdict:<16} {r['label']}"
    )


RUN_HEADER = (
    "  unicycle d     arm d  |G| before |G|/r2 late   max |e_v|  verdict          run\n"
    "       [mm]      [mm]         [-]        [-]      [mm/s]"
)


def table(rows: list[dict[str, Any]]) -> str:
    width = max((len(r["name"]) for r in rows), default=10)
    lines = [f"{'check':<{width}}  {'min':>10} {'median':>10} {'max':>10} {'limit':>10}  passed  worst run"]
    for r in rows:
        if "why" in r:
            lines.append(f"{r['name']:<{width}}  n/a: {r['why']}")
        elif "limit" in r:
            nums = " ".join(f"{r[k]:10.4g}" for k in ("min", "median", "max", "limit"))
            lines.append(f"{r['name']:<{width}}  {nums}  {r['passed']:>3}/{r['runs']:<3} {r['worst']}")
        else:
            lines.append(f"{r['name']:<{width}}  {'':43}  {r['passed']:>3}/{r['runs']:<3}")
    return "\n".join(lines)


FLOOR = 1e-12  # sweep.png's lowest value / limit; 0 and smaller values are drawn at the axis' floor


def sweep_figure(rows: list[dict[str, Any]], title: str) -> Any:
    """Each check's values over the runs divided by its limit (log scale), against the limit at 1; the runs
    without and with the observer side by side in their own marker and colour, each group's median a bar.
    The axis reaches down to the decade of the smallest positive value (not below FLOOR); a value under
    it (0 above all) is a black triangle on the floor, named in the legend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from spfp_viz.figures import DPI, keep_inside, legend_once

    checks = [r for r in rows if "limit" in r]
    ratios = [np.array(r["values"], dtype=float) / r["limit"] for r in checks]
    positive = np.concatenate([v[np.isfinite(v) & (v > 0)] for v in ratios] or [np.zeros(0)])
    floor = max(FLOOR, 10.0 ** math.floor(math.log10(positive.min()))) if len(positive) else 1e-6
    groups = sorted({float(b) for r in checks for b in r.get("observers", [0.0] * len(r["values"]))})
    fig, ax = plt.subplots(figsize=(10, 5.5), dpi=DPI)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.42, top=0.92)
    rng = np.random.default_rng(0)  # the dots' horizontal jitter only
    half = 0.3 / len(groups) if groups else 0.3  # each group's share of a check's column, either side
    below_any = False
    for i, (r, v) in enumerate(zip(checks, ratios, strict=True)):
        obs = np.array(r.get("observers", [0.0] * len(v)), dtype=float)
        if not np.isfinite(v).any():  # a window no run reaches has no value
            ax.text(i, floor, "n/a", ha="center", va="bottom", fontsize=7, color="0.4")
        for k, b in enumerate(groups):
            x0 = i + (2 * k + 1 - len(groups)) * half
            g = v[(obs == b) & np.isfinite(v)]
            marker, color = ("o", "tab:blue") if b == 0 else ("s", "tab:orange")
            label = "without the observer" if b == 0 else f"with the observer ({b:g} rad/s)"
            on = g >= floor
            ax.plot(x0 + rng.uniform(-0.6, 0.6, on.sum()) * half, g[on], marker, color=color, ms=4, ls="none",
                    label=label)  # fmt: skip
            if (~on).any():
                below_any = True
                ax.plot(x0 + rng.uniform(-0.6, 0.6, (~on).sum()) * half, np.full((~on).sum(), floor), "v",
                        color="k", ms=5, ls="none")  # fmt: skip
            if len(g):
                ax.plot([x0 - 0.8 * half, x0 + 0.8 * half], [max(float(np.median(g)), floor)] * 2, color="k", lw=1)
    ax.axhline(1.0, color="tab:red", lw=1, label="limit")
    if below_any:
        ax.plot([], [], "v", color="k", ms=5, ls="none", label=f"0 or below {floor:.0e}: drawn at {floor:.0e}")
    ax.set_yscale("log")
    ax.set_ylim(bottom=floor / 3)
    ax.set_xticks(range(len(checks)), [r["name"] for r in checks], rotation=40, ha="right", fontsize=8)
    ax.set_ylabel("value / limit")
    ax.grid(True, which="both", axis="y", alpha=0.3)
    legend_once(ax, fontsize=8)  # one entry per group
    ax.set_title(title)
    keep_inside(fig, ax)
    return fig


def draw(rows: list[dict[str, Any]], title: str, path: Path) -> None:
    """sweep_figure written as a PNG."""
    import matplotlib.pyplot as plt

    fig = sweep_figure(rows, title)
    fig.savefig(path, dpi=fig.dpi, pil_kwargs={"compress_level": 1})
    plt.close(fig)
