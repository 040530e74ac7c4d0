"""`./spfp demo --embedded` of a team scenario (a file with `members:`): the team run in one process
(spfp_core.team.team_run), its checks printed and written to metrics.json. The bag and the figures of a
team, and a team's run over DDS, are not built yet: the demo says so."""

from __future__ import annotations

import argparse
import json
import math
import time
from dataclasses import replace
from pathlib import Path

import yaml

from .usage import UsageError


def is_team_file(path: Path) -> bool:
    """The scenario file is a team's (team_scenario.is_team_file); False for the pair's, or one that does
    not read (load_scenario then says why)."""
    from spfp_core.team_scenario import is_team_file as is_team_data

    try:
        return is_team_data(yaml.safe_load(path.read_text()))
    except (OSError, yaml.YAMLError):
        return False


def team_as_run(args: argparse.Namespace, path: Path):  # noqa: ANN201
    """The team of `path` with the command line's overrides, each checked before anything runs."""
    from spfp_core.errors import ConfigError
    from spfp_core.scenario import Uncertainty
    from spfp_core.team_scenario import ArmMember, load_team

    for option in ("view", "composed", "observer", "transport"):
        if getattr(args, option, None) not in (None, False):
            raise UsageError(f"--{option} is not available for a team scenario yet")
    if not args.embedded:
        raise UsageError("a team scenario runs with --embedded only, for now (its nodes are not built yet)")
    team = load_team(path)
    if args.duration is not None:
        if not (args.duration > 0 and math.isfinite(args.duration)):
            raise UsageError(f"--duration must be > 0, got {args.duration}")
        team = replace(team, duration=args.duration)
    if args.control_rate is not None:
        if not (args.control_rate > 0 and math.isfinite(args.control_rate)):
            raise UsageError(f"--control-rate must be > 0, got {args.control_rate}")
        team = replace(team, control_rate=args.control_rate, record_rate=min(team.record_rate, args.control_rate))
        for m in team.members:
            if isinstance(m, ArmMember) and m.gains.observer_bandwidth * team.dt > 1.0:
                raise UsageError(
                    f"members.{m.name}: its observer_bandwidth {m.gains.observer_bandwidth:g} rad/s is above the "
                    f"control rate {team.control_rate:g} Hz"
                )
    if args.discretization is not None:
        team = replace(team, discretization=args.discretization)
    if args.seed is not None:
        try:
            Uncertainty(seed=args.seed)
        except ConfigError as err:
            raise UsageError(f"--seed: {err.message}") from None
    if args.seed is not None and not args.nominal:
        members, arm = [], 0
        for m in team.members:
            if isinstance(m, ArmMember):  # each arm its own draw: seed + its ordinal, as in the file
                u = m.uncertainty
                try:
                    m = replace(m, uncertainty=Uncertainty(u.armature, u.damping, u.mass, args.seed + arm))
                except ConfigError as err:
                    raise UsageError(f"--seed: {err.message}") from None
                arm += 1
            members.append(m)
        team = replace(team, members=tuple(members))
    return team


def demo_team(args: argparse.Namespace, team, path: Path, out: Path) -> int:  # noqa: ANN001
    """Run `team` (team_as_run's, of the file `path`), print its checks, write out/metrics.json; the exit
    code of the demo."""
    from spfp_core.metrics import verdict as passed
    from spfp_core.team.team_run import run_team
    from spfp_core.team_metrics import team_checks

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
    checks = team_checks(log, team, "uncertain" if uncertain else "nominal")
    ok = passed(checks)
    print(f"simulated {team.duration:g} s in {wall:.2f} s ({team.duration / wall:.2f}x real time)")
    for c in checks:
        if c["pass"] is None:
            print(f"  n/a   {c['name']}: {c['why']}")
        else:
            print(f"  {'PASS' if c['pass'] else 'FAIL'}  {c['name']}: {c['value']:.4g} (limit {c['limit']:.4g})")
    out.mkdir(parents=True)
    metrics = {"members": list(team.names), "edges": [e.name for e in team.edges], "end_s": float(log.t[-1]),
               "plant": "uncertain" if uncertain else "nominal", "checks": checks, "passed": ok,
               "sim_seconds": wall}  # fmt: skip
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2))
    print(f"wrote {out}/metrics.json (a team's bag and figures are not built yet)")
    if ok is None:
        print(f"no acceptance check applies to this run ({team.duration:g} s)")
    else:
        print("all checks passed" if ok else "SOME CHECKS FAILED")
    return 1 if (args.strict and ok is not True) else 0
