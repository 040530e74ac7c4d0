"""`./spfp demo --embedded` of a team scenario (a file with `members:`): the team run in one process
(spfp_core.runs.team_run), its checks printed and written to metrics.json with its figures; the same report
of a team's bag for `./spfp plot`."""

from __future__ import annotations

import argparse
import json
import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import yaml

from .usage import UsageError


def is_team_file(path: Path) -> bool:
    """The scenario file is a team's (team_scenario.is_team_file); False for the pair's, or one that does
    not read (load_scenario then says why)."""
    from spfp_core.runs.team_scenario import is_team_file as is_team_data

    try:
        return is_team_data(yaml.safe_load(path.read_text()))
    except (OSError, yaml.YAMLError):
        return False


def team_as_run(args: argparse.Namespace, path: Path, launch: bool = False):  # noqa: ANN201
    """The team of `path` with the command line's overrides, each checked before anything runs; `launch`:
    for `./spfp launch` (the nodes), else for `demo` (the embedded run)."""
    from spfp_core.errors import ConfigError
    from spfp_core.runs.scenario import Uncertainty
    from spfp_core.runs.team_scenario import ArmMember, load_team, with_seed

    refused = ("view", "replay") if launch else ("view", "composed", "observer", "transport")
    for option in refused:
        if getattr(args, option, None) not in (None, False):
            raise UsageError(f"--{option} is not available for a team scenario yet")
    if not launch and not args.embedded:
        raise UsageError("a team scenario's demo runs with --embedded only, for now (`./spfp launch` runs its nodes)")
    team = load_team(path)
    if getattr(args, "duration", None) is not None:
        if not (args.duration > 0 and math.isfinite(args.duration)):
            raise UsageError(f"--duration must be > 0, got {args.duration}")
        team = replace(team, duration=args.duration)
    if getattr(args, "control_rate", None) is not None:
        if not (args.control_rate > 0 and math.isfinite(args.control_rate)):
            raise UsageError(f"--control-rate must be > 0, got {args.control_rate}")
        team = replace(team, control_rate=args.control_rate, record_rate=min(team.record_rate, args.control_rate))
        for m in team.members:
            if isinstance(m, ArmMember) and m.gains.observer_bandwidth * team.dt > 1.0:
                raise UsageError(
                    f"members.{m.name}: its observer_bandwidth {m.gains.observer_bandwidth:g} rad/s is above the "
                    f"control rate {team.control_rate:g} Hz"
                )
    if getattr(args, "discretization", None) is not None:
        team = replace(team, discretization=args.discretization)
    seed = getattr(args, "seed", None)
    if seed is not None:
        try:
            Uncertainty(seed=seed)
        except ConfigError as err:
            raise UsageError(f"--seed: {err.message}") from None
    if seed is not None and not getattr(args, "nominal", False):
        try:
            team = with_seed(team, seed)  # each arm its own draw: seed + its ordinal, as in the file
        except ConfigError as err:
            raise UsageError(f"--seed: {err.message}") from None
    return team


def demo_team(args: argparse.Namespace, team, path: Path, out: Path) -> int:  # noqa: ANN001
    """Run `team` (team_as_run's, of the file `path`), print its checks, write out/metrics.json; the exit
    code of the demo."""
    from spfp_core.runs.team_run import run_team

    arms = [m for m in team.members if m.kind == "manipulator"]
    uncertain = not args.nominal and any(not m.uncertainty.nominal for m in arms)
    kind = (
        "uncertain plants, seeds " + ", ".join(str(m.uncertainty.seed) for m in arms) if uncertain else "nominal plants"
    )
    print(
        f"spfp demo (embedded team of {len(team.members)}: {', '.join(team.names)}): {path}, {team.duration:g} s at "
        f"{team.control_rate:g} Hz ({team.discretization}), {kind}"
    )
    t0 = time.perf_counter()
    log = run_team(team, uncertain=uncertain)
    wall = time.perf_counter() - t0
    print(f"simulated {team.duration:g} s in {wall:.2f} s ({team.duration / wall:.2f}x real time)")
    plant = "uncertain" if uncertain else "nominal"
    ok = report_team(log, team, plant, out, {"sim_seconds": wall}, figures=not getattr(args, "no_figures", False))
    return 1 if (args.strict and ok is not True) else 0


def team_plant(team) -> str:  # noqa: ANN001
    """The limits a team's run is checked against: "uncertain" if an arm's plant carries errors."""
    arms = [m for m in team.members if m.kind == "manipulator"]
    return "uncertain" if any(not m.uncertainty.nominal for m in arms) else "nominal"


def report_team(  # noqa: ANN201
    log,
    team,
    plant: str,
    out: Path,
    extra: dict | None = None,
    figures: bool = True,  # noqa: ANN001
):
    """Print the checks of a team's run (`log`) against the `plant`'s limits, write out/metrics.json and
    (`figures`) its figures into out/figures; the verdict (None: no check applies)."""
    from spfp_viz.team_figures import draw_team_figures

    from spfp_core.runs.metrics import verdict as passed
    from spfp_core.runs.team_metrics import arm_report, team_checks

    checks = team_checks(log, team, plant)
    ok = passed(checks)
    for c in checks:
        if c["pass"] is None:
            print(f"  n/a   {c['name']}: {c['why']}")
        else:
            print(f"  {'PASS' if c['pass'] else 'FAIL'}  {c['name']}: {c['value']:.4g} (limit {c['limit']:.4g})")
    arms = arm_report(log, team)
    for name, a in arms.items():
        gaps = [np.inf if g is None else g for g in a["closest_to_limit_rad"]]
        j = int(np.argmin(gaps))
        line = f"  {name}: closest to a joint limit {gaps[j]:.3f} rad ({a['joints'][j]})"
        if a["effort_peak_fraction"] is not None:
            fracs = [-1.0 if f is None else f for f in a["effort_peak_fraction"]]
            e = int(np.argmax(fracs))
            line += f", peak effort {100 * fracs[e]:.0f} % of its limit ({a['joints'][e]})"
        print(line + f", {a['clipped_steps']} steps clipped")
    out.mkdir(parents=True, exist_ok=True)
    metrics = {"members": list(team.names), "edges": [e.name for e in team.edges], "end_s": float(log.t[-1]),
               "plant": plant, "checks": checks, "passed": ok, "arms": arms, **(extra or {})}  # fmt: skip
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2))
    if figures:
        draw_team_figures(log, team, out / "figures")
    print(f"wrote {out}/metrics.json" + (f", {out}/figures/" if figures else ""))
    if ok is None:
        print(f"no acceptance check applies to this run ({float(log.t[-1]):g} s)")
    else:
        print("all checks passed" if ok else "SOME CHECKS FAILED")
    return ok
