"""The command line behind ./spfp (run `./spfp --help`). Exit codes: 0 done, 1 failed run or failed
checks with --strict, 2 bad input (the message names what was wrong; nothing was written)."""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

from . import cli_graph
from .transport import DEFAULT_TRANSPORT, TRANSPORTS
from .usage import UsageError

# spfp_core (and numpy with it) is imported by the commands that need it, not by the parser: `param set`
# and the other commands that do not use it start without it (0.5 s less here)


def default_scenario() -> Path:
    from spfp_core.runs.scenario import default_scenario_path

    return default_scenario_path()


def _fresh_dir(path: Path) -> Path:
    if path.exists() and (not path.is_dir() or any(path.iterdir())):
        raise UsageError(f"output folder {path} exists and is not empty; it is never overwritten")
    if path.is_dir():
        path.rmdir()
    path.parent.mkdir(parents=True, exist_ok=True)  # a new nested folder, as `ros2 bag record -o a/b/c` makes
    return path


REALTIME_RATE = 200.0  # [Hz] the control rate of realtime mode unless --control-rate says otherwise
# --observer without a value: spfp_core's DEFAULT_BANDWIDTH; this very object (argparse passes a non-string const
# as it is, and a value typed by the user is a float of its own), told apart by identity
OBSERVER_DEFAULT = float("nan")


def _load(args: argparse.Namespace):  # noqa: ANN202
    from spfp_core.robots.arm.disturbance_observer import DEFAULT_BANDWIDTH
    from spfp_core.runs.scenario import Uncertainty, load_scenario

    path = Path(args.scenario) if args.scenario else default_scenario()
    if getattr(args, "mode", None) == "realtime" and getattr(args, "control_rate", None) is None:
        args.control_rate = REALTIME_RATE
    view = getattr(args, "view", None)
    if view is not None and not 1 <= view <= 65535:
        raise UsageError(f"--view must be a port in 1..65535, got {view}")
    sc = load_scenario(path)
    if getattr(args, "nominal", False):
        sc = sc.with_options(uncertainty=Uncertainty())
    elif getattr(args, "seed", None) is not None:
        u = sc.uncertainty
        sc = sc.with_options(uncertainty=_option("--seed", Uncertainty, u.armature, u.damping, u.mass, args.seed))
    if getattr(args, "duration", None) is not None:
        if not args.duration > 0:
            raise UsageError(f"--duration must be > 0, got {args.duration}")
        sc = sc.with_options(duration=args.duration)
    if getattr(args, "control_rate", None) is not None:
        if not args.control_rate > 0:
            raise UsageError(f"--control-rate must be > 0, got {args.control_rate}")
        sc = sc.with_options(control_rate=args.control_rate, record_rate=min(sc.record_rate, args.control_rate))
    if getattr(args, "discretization", None) is not None:
        sc = sc.with_options(discretization=args.discretization)
    if getattr(args, "observer", None) is OBSERVER_DEFAULT:
        args.observer = DEFAULT_BANDWIDTH
    if getattr(args, "observer", None) is not None:
        if not (args.observer > 0 and args.observer * sc.dt <= 1.0):  # math.isfinite implied by the second
            raise UsageError(f"--observer must be in (0, {sc.control_rate:g}] rad/s, got {args.observer}")
        sc = sc.with_options(arm_gains=replace(sc.arm_gains, observer_bandwidth=args.observer))
    elif sc.arm_gains.observer_bandwidth * sc.dt > 1.0:  # the scenario's, against an overridden control rate
        raise UsageError(
            f"the scenario's observer_bandwidth {sc.arm_gains.observer_bandwidth:g} rad/s is above the control "
            f"rate {sc.control_rate:g} Hz"
        )
    raw = path.read_text()
    _check_as_run(sc, raw)
    return sc, raw


# the command-line option behind a scenario field that an override sets
OPTION_OF_FIELD = {
    "duration": "--duration",
    "control_rate": "--control-rate",
    "record_rate": "--control-rate",
    "discretization": "--discretization",
    "uncertainty.seed": "--seed",
    "manipulator.gains.observer_bandwidth": "--observer",
}


def _option(option: str, build, *values):  # noqa: ANN001, ANN202
    """`build(*values)`, its ConfigError said as a usage error of `option`."""
    from spfp_core.errors import ConfigError

    try:
        return build(*values)
    except ConfigError as err:
        raise UsageError(f"{option}: {err.message}") from None


def _check_as_run(sc, raw: str) -> None:  # noqa: ANN001
    """The scenario the run will use (the file with the command line's overrides, as the nodes and the bag get
    it) passes every check of a scenario file, before anything is created or started."""
    import yaml

    from spfp_core.errors import ConfigError
    from spfp_core.runs.scenario import parse_scenario, scenario_text

    try:
        parse_scenario(yaml.safe_load(scenario_text(sc, raw)), source=str(sc.source))
    except ConfigError as err:
        option = OPTION_OF_FIELD.get(err.field)
        raise UsageError(f"{option}: {err.message}" if option else f"{sc.source}: {err}") from None


def _print_checks(metrics: dict) -> None:
    rec = metrics.get("recording")
    if rec is not None:  # what the live recorder got; an incomplete bag is drawn from what is there
        from spfp_bags.bag_read import completeness_line

        warn = "WARNING the bag is incomplete: " if rec.get("complete") is False else ""
        print(f"  bag: {warn}{completeness_line(rec)}")
    for c in metrics["checks"]:
        mark = "PASS" if c["pass"] else "FAIL"
        if c["pass"] is None:  # the run does not reach the check's window
            print(f"  n/a   {c['name']}: {c['why']}")
        elif "limit" in c:
            print(f"  {mark}  {c['name']}: {c['value']:.4g} (limit {c['limit']:.4g})")
        else:
            print(f"  {mark}  {c['name']}")
    pk = metrics["peak_inputs"]
    print(
        f"  peak inputs: |u1| {pk['u1_mps2']:.3g} m/s^2, |u2| {pk['u2_radps']:.3g} rad/s, "
        f"|tau| {[round(x, 3) for x in pk['tau_Nm']]} N m"
    )


def _verdict_line(metrics: dict) -> str:
    if metrics["passed"] is None:
        return (
            f"no acceptance check applies to this run ({metrics['end_s']:g} s; no window starts before the settling "
            f"time {metrics['settling_time_s']:g} s)"
        )
    return "all checks passed" if metrics["passed"] else "SOME CHECKS FAILED"


def _launch_options(args: argparse.Namespace, sc, raw: str, record: Path | None):  # noqa: ANN001, ANN202
    from spfp_core.runs.scenario import scenario_text

    from .launch import LaunchOptions

    return LaunchOptions(
        scenario_path=Path(args.scenario) if args.scenario else default_scenario(),
        mode=getattr(args, "mode", "lockstep"),
        duration=sc.duration,
        control_rate=args.control_rate,
        discretization=getattr(args, "discretization", None),
        nominal=bool(getattr(args, "nominal", False)),
        seed=getattr(args, "seed", None),
        observer=sc.arm_gains.observer_bandwidth,
        record=record,
        scenario_text=scenario_text(sc, raw),
        quiet=not getattr(args, "verbose", False),
        view_port=getattr(args, "view", None),
        composed=bool(getattr(args, "composed", False)),
        transport=getattr(args, "transport", None) or DEFAULT_TRANSPORT,
    )


def _check_transport(args: argparse.Namespace) -> None:
    """The --transport asked for can be set up here: checked before any folder or process is made."""
    from .transport import transport_env

    if getattr(args, "embedded", False) and args.transport is not None:
        raise UsageError("--transport is the nodes' DDS transport: the --embedded run uses no DDS")
    try:
        transport_env(args.transport or DEFAULT_TRANSPORT, dict(os.environ))
    except ValueError as err:
        raise UsageError(str(err)) from None


def cmd_demo(args: argparse.Namespace) -> int:
    from .run_embedded import analyse, run_embedded
    from .run_team import demo_team, is_team_file, team_as_run

    path = Path(args.scenario) if args.scenario else default_scenario()
    if is_team_file(path):  # a team: in one process for now
        team = team_as_run(args, path)  # (checked before the output folder is touched)
        out = _fresh_dir(Path(args.out) if args.out else Path("runs") / time.strftime("demo-%Y%m%d-%H%M%S"))
        return demo_team(args, team, path, out)
    sc, raw = _load(args)
    if args.embedded and args.view is not None:
        raise UsageError("--view shows the nodes' topics: the --embedded run publishes none (use ./spfp view --bag)")
    if args.embedded and args.composed:
        raise UsageError("--composed runs the three nodes over DDS in one process: --embedded runs none")
    _check_transport(args)
    out = _fresh_dir(Path(args.out) if args.out else Path("runs") / time.strftime("demo-%Y%m%d-%H%M%S"))
    kind = "nominal plant" if sc.uncertainty.nominal else f"uncertain plant, seed {sc.uncertainty.seed}"
    how = "embedded" if args.embedded else f"3 nodes over DDS, {args.mode}"
    print(f"spfp demo ({how}): {sc.source}, {sc.duration:g} s at {sc.control_rate:g} Hz ({sc.discretization}), {kind}")
    if args.embedded:
        res = run_embedded(sc, raw, out, figures=not args.no_figures)
    else:
        from .launch import run_launch

        out.mkdir(parents=True)
        t0 = time.perf_counter()
        stopped: list[int] = []
        code = run_launch(_launch_options(args, sc, raw, out / "bag"), sc, stopped=stopped)
        wall = time.perf_counter() - t0
        if code != 0:
            print("spfp demo: the distributed run failed", file=sys.stderr)
            return 1
        if stopped:  # Ctrl-C or SIGTERM: the bag holds the run so far; no metrics from a cut run
            print(f"spfp demo: interrupted; {out}/bag holds the run so far (./spfp plot it)", file=sys.stderr)
            return 128 + stopped[0]
        res = analyse(out / "bag", out, figures=not args.no_figures, sim_seconds=wall)
    m = res.metrics
    print(f"simulated {sc.duration:g} s in {res.sim_seconds:.2f} s ({m['sim_real_time_factor']:.1f}x real time)")
    _print_checks(m)
    print(f"wrote {out}/bag, {out}/metrics.json" + ("" if args.no_figures else f", {out}/figures/"))
    print(_verdict_line(m))
    return 1 if (args.strict and m["passed"] is not True) else 0


class _TeamSubject:
    """A team scenario as the sweep reads a scenario: its first arm's uncertainty and gains stand for every
    arm's (each arm draws seed + its ordinal, or takes the case's corner and observer: sweep.case_team)."""

    def __init__(self, team, source: Path) -> None:  # noqa: ANN001
        arms = [m for m in team.members if m.kind == "manipulator"]
        if not arms:
            raise UsageError(f"{source}: the team has no arm, no plant uncertainty to sweep")
        self.team, self.source = team, source
        self.uncertainty, self.arm_gains = arms[0].uncertainty, arms[0].gains
        self.duration, self.control_rate = team.duration, team.control_rate
        self.discretization, self.settling_time = team.discretization, team.settling_time

    def text(self, raw: str) -> str:
        from spfp_core.runs.team_scenario import team_text

        return team_text(self.team, raw)


def _sweep_subject(args: argparse.Namespace):  # noqa: ANN202
    """(the pair's Scenario or a _TeamSubject, the file's text) with the command line's overrides."""
    from dataclasses import replace

    from spfp_core.robots.arm.disturbance_observer import DEFAULT_BANDWIDTH

    from .run_team import is_team_file, team_as_run

    path = Path(args.scenario) if args.scenario else default_scenario()
    if not is_team_file(path):
        return _load(args)
    team = team_as_run(args, path, launch=True)
    observer = DEFAULT_BANDWIDTH if args.observer is OBSERVER_DEFAULT else args.observer
    if observer is not None:
        if not (observer > 0 and observer * team.dt <= 1.0):
            raise UsageError(f"--observer must be in (0, {team.control_rate:g}] rad/s, got {observer}")
        members = tuple(
            replace(m, gains=replace(m.gains, observer_bandwidth=observer)) if m.kind == "manipulator" else m
            for m in team.members
        )
        team = replace(team, members=members)
    return _TeamSubject(team, path), path.read_text()


def cmd_sweep(args: argparse.Namespace) -> int:
    import json

    from spfp_core.robots.arm.disturbance_observer import DEFAULT_BANDWIDTH
    from spfp_core.runs.scenario import scenario_text

    from .sweep import RUN_HEADER, corner_cases, draw, run_line, run_sweep, seed_cases, summarize, table

    if args.seeds is not None and args.seeds < 1:
        raise UsageError(f"--seeds must be at least 1, got {args.seeds}")
    if args.jobs < 1:
        raise UsageError(f"--jobs must be at least 1, got {args.jobs}")
    from spfp_core.runs.scenario import Uncertainty

    _option("--first-seed", lambda seed: Uncertainty(seed=seed), args.first_seed)
    sc, raw = _sweep_subject(args)
    if sc.uncertainty.nominal:
        raise UsageError(f"{sc.source}: the plant has no uncertainty (uncertainty: all 0), nothing to sweep")
    out = _fresh_dir(Path(args.out) if args.out else Path("runs") / time.strftime("sweep-%Y%m%d-%H%M%S"))
    observer = sc.arm_gains.observer_bandwidth
    if args.corners:
        cases = corner_cases(observer or DEFAULT_BANDWIDTH)
        what = f"the 8 corners of the uncertainty box, without and with the observer ({cases[-1].observer:g} rad/s)"
    else:
        cases = seed_cases(args.first_seed, args.seeds, observer)
        what = f"seeds {cases[0].seed}..{cases[-1].seed} of the uncertainty draw"
    u = sc.uncertainty
    print(
        f"spfp sweep: {sc.source}, {sc.duration:g} s at {sc.control_rate:g} Hz ({sc.discretization}), half-widths "
        f"armature {u.armature:g}, damping {u.damping:g}, mass {u.mass:g}: {what}; {len(cases)} runs, {args.jobs} jobs"
    )
    t0 = time.perf_counter()
    results = run_sweep(sc.text(raw) if isinstance(sc, _TeamSubject) else scenario_text(sc, raw), str(sc.source),
                        cases, args.jobs)  # fmt: skip
    wall = time.perf_counter() - t0
    print(RUN_HEADER)
    for r in results:
        print(run_line(r))
    rows = summarize(results)
    print(table(rows))
    out.mkdir(parents=True)
    summary = [{k: v for k, v in r.items() if k not in ("values", "labels", "observers")} for r in rows]
    doc = {"scenario": str(sc.source), "duration_s": sc.duration, "control_rate_hz": sc.control_rate,
           "jobs": args.jobs, "wall_s": wall, "runs": results, "summary": summary}  # fmt: skip
    (out / "sweep.json").write_text(json.dumps(doc, indent=2) + "\n")
    if rows:
        draw(rows, f"{Path(str(sc.source)).name}: {len(results)} runs ({what})", out / "sweep.png")
    errors = [r for r in results if "error" in r]
    sims = [r["sim_s"] for r in results if "sim_s" in r]
    per = f", {statistics.mean(sims):.2f} s a simulation" if sims else ""
    print(f"{len(results)} runs in {wall:.1f} s with {args.jobs} jobs{per}; wrote {out}/sweep.json, {out}/sweep.png")
    if errors:
        print(f"spfp sweep: {len(errors)} of {len(results)} runs failed with an error", file=sys.stderr)
        return 1
    passed = all(r["metrics"]["passed"] is not False for r in results)
    if all(r["metrics"]["passed"] is None for r in results):
        print(f"no acceptance check applies to these runs ({sc.duration:g} s; settling time {sc.settling_time:g} s)")
    else:
        print("all checks passed in every run" if passed else "SOME CHECKS FAILED")
    return 1 if (args.strict and not passed) else 0


def cmd_plot(args: argparse.Namespace) -> int:
    from spfp_bags.bag_read import BagError, bag_folder

    from .run_embedded import analyse

    try:
        bag = bag_folder(Path(args.bag))
    except BagError as err:
        raise UsageError(str(err)) from None
    if not (bag / "metadata.yaml").is_file():
        raise UsageError(f"{bag} is not a rosbag2 folder (no metadata.yaml)")
    from spfp_bags.team_bag import is_team_bag

    if is_team_bag(bag):
        return _plot_team(args, bag)
    out = _fresh_dir(Path(args.out))
    sc = None
    if args.scenario:
        sc, _ = _load(args)
    try:
        res = analyse(bag, out, scenario=sc)
    except BagError as err:
        raise UsageError(str(err)) from None
    _print_checks(res.metrics)
    print(f"wrote {out}/metrics.json, {out}/figures/")
    print(_verdict_line(res.metrics))
    return 0


def _plot_team(args: argparse.Namespace, bag: Path) -> int:
    """`plot` of a team's bag: its checks, metrics.json and the team's figures (run_team.report_team)."""
    from spfp_bags.bag_read import BagError
    from spfp_bags.team_bag import bag_team, read_team_log

    from spfp_core.errors import ConfigError
    from spfp_core.runs.team_scenario import load_team

    from .run_team import report_team, team_plant

    try:
        team = load_team(Path(args.scenario)) if args.scenario else bag_team(bag)
        log = read_team_log(bag, team)
    except (BagError, ConfigError) as err:
        raise UsageError(str(err)) from None
    out = _fresh_dir(Path(args.out))
    print(f"spfp plot: a team's bag ({len(team.members)} members: {', '.join(team.names)}), {float(log.t[-1]):g} s")
    report_team(log, team, team_plant(team), out)
    return 0


def cmd_launch(args: argparse.Namespace) -> int:
    import tempfile

    from .launch import run_launch

    tmp = None
    if args.replay:
        from spfp_bags.bag_play import Plan, PlayOptions
        from spfp_bags.bag_read import bag_scenario_text

        if args.mode == "lockstep":
            raise UsageError("--replay runs in realtime: the recorded robot does not wait for the live one")
        if args.composed:
            raise UsageError("--replay runs the arm's nodes only: --composed is for the team of three")
        plan = Plan(Path(args.replay), PlayOptions(topics=["/unicycle/path_state"], clock_hz=1000.0, by_stamp=True))
        try:
            plan.check_simulated_timeline("/unicycle/path_state")  # before anything starts
        finally:
            plan.reader.close()
        args.mode = "realtime"
        if not args.scenario:
            text = bag_scenario_text(Path(args.replay))
            if text is None:
                raise UsageError(f"{args.replay} stores no scenario: give --scenario")
            fd, tmp = tempfile.mkstemp(prefix="spfp-replay-", suffix=".yaml")
            os.write(fd, text.encode())
            os.close(fd)
            args.scenario = tmp
    args.mode = args.mode or "lockstep"
    if not args.replay:
        from .run_team import is_team_file

        path = Path(args.scenario) if args.scenario else default_scenario()
        if is_team_file(path):
            return _launch_team(args, path)
    if args.hosts:
        raise UsageError("--hosts runs a team scenario's nodes (the pair's on test hosts: tests/test_lossy_network.py)")
    try:
        _check_transport(args)
        sc, raw = _load(args)
        record = None
        if args.record:
            record = _fresh_dir(Path(args.record))
        what = f"replaying {args.replay} into the arm, " if args.replay else ""
        rate = f"{sc.control_rate:g} Hz ({sc.discretization})"
        print(f"spfp launch: {what}{args.mode}, {sc.duration:g} s at {rate}; Ctrl-C stops")
        opts = _launch_options(args, sc, raw, record)
        opts.replay = Path(args.replay) if args.replay else None
        code = run_launch(opts, sc)
    finally:
        if tmp is not None:
            os.unlink(tmp)
    if record is not None and code == 0:
        print(f"recorded {record}")
    return code


def _launch_team(args: argparse.Namespace, path: Path) -> int:
    """`launch` of a team scenario: the plant and a controller process per member (team_launch.py)."""
    from spfp_core.robots.arm.disturbance_observer import DEFAULT_BANDWIDTH
    from spfp_core.runs.team_scenario import nominal_team, team_text

    from .launch import LaunchOptions
    from .run_team import team_as_run
    from .team_launch import run_team_launch

    if args.hosts:
        from .hosts import unavailable

        if args.composed:
            raise UsageError("--composed puts the team in one process: --hosts puts each member on a host of its own")
        if args.transport is not None:
            raise UsageError("--hosts sets the transport: UDP between the hosts (give no --transport)")
        why = unavailable()
        if why is not None:
            raise UsageError(f"--hosts: {why}")
    else:
        _check_transport(args)
    if args.mode == "realtime" and args.control_rate is None:
        args.control_rate = REALTIME_RATE
    team = team_as_run(args, path, launch=True)
    if args.nominal:
        team = nominal_team(team)  # (the plant is told too; the stored scenario says so)
    observer = getattr(args, "observer", None)
    if observer is OBSERVER_DEFAULT:
        observer = DEFAULT_BANDWIDTH
    if observer is not None and not (observer > 0 and observer * team.dt <= 1.0):
        raise UsageError(f"--observer must be in (0, {team.control_rate:g}] rad/s, got {observer}")
    record = _fresh_dir(Path(args.record)) if args.record else None
    print(
        f"spfp launch: a team of {len(team.members)} ({', '.join(team.names)}), {args.mode}, {team.duration:g} s "
        f"at {team.control_rate:g} Hz ({team.discretization}); Ctrl-C stops"
    )
    opts = LaunchOptions(
        scenario_path=path, mode=args.mode, duration=team.duration, control_rate=args.control_rate,
        discretization=args.discretization, nominal=bool(args.nominal), seed=args.seed, observer=observer or 0.0,
        record=record, scenario_text=team_text(team, path.read_text()), quiet=not getattr(args, "verbose", False),
        transport="shm" if args.hosts else (getattr(args, "transport", None) or DEFAULT_TRANSPORT),  # hosts: UDP
        hosts=bool(args.hosts), composed=bool(args.composed),
    )  # fmt: skip
    code = run_team_launch(opts, team)
    if record is not None and code == 0:
        print(f"recorded {record}")
    return code


def cmd_bag_info(args: argparse.Namespace) -> int:
    from spfp_bags.bag_info import bag_info
    from spfp_bags.bag_read import BagError, bag_folder

    try:
        print(bag_info(bag_folder(Path(args.bag))))
    except BagError as err:
        raise UsageError(str(err)) from None
    return 0


def cmd_bag_record(args: argparse.Namespace) -> int:
    from rclpy.validate_full_topic_name import validate_full_topic_name
    from spfp_bags.bag_record import DEFAULT_TOPICS, default_output, record

    if args.all and args.topics:
        raise UsageError("give either --topics or -a, not both")
    if args.exclude and not args.all:
        raise UsageError("--exclude goes with -a")
    topics = None if args.all else [t if t.startswith("/") else "/" + t for t in (args.topics or DEFAULT_TOPICS)]
    for t in topics or []:
        try:
            validate_full_topic_name(t)
        except Exception as err:  # rclpy's InvalidTopicNameException
            raise UsageError(f"invalid topic name {t!r}: {err}") from None
    if args.exclude:
        import re

        try:
            re.compile(args.exclude)
        except re.error as err:
            raise UsageError(f"--exclude {args.exclude!r}: {err}") from None
    out = _fresh_dir(Path(args.output) if args.output else default_output())
    return record(out, topics, args.storage, args.use_sim_time, exclude=args.exclude)


def cmd_bag_play(args: argparse.Namespace) -> int:
    from spfp_bags.bag_play import PlayOptions, parse_remaps, play
    from spfp_bags.bag_read import BagError, bag_folder

    opts = PlayOptions(
        rate=args.rate,
        loop=args.loop,
        clock_hz=args.clock,
        topics=args.topics,
        start_offset=args.start_offset,
        remaps=parse_remaps(args.remap),
        start_paused=args.start_paused,
        wait_for_node=args.wait_for_node,
        by_stamp=args.by_stamp,
    )
    try:
        bag = bag_folder(Path(args.bag))
    except BagError as err:
        raise UsageError(str(err)) from None
    return play(bag, opts)


def cmd_bag_reindex(args: argparse.Namespace) -> int:
    from spfp_bags.bag_reindex import reindex

    print(reindex(Path(args.bag)))
    return 0


def cmd_view(args: argparse.Namespace) -> int:
    from spfp_viz.view import main

    return main(["--port", str(args.port), *(["--bag", args.bag] if args.bag else [])])


def cmd_scenario_new(args: argparse.Namespace) -> int:
    from spfp_core.runs.arm_scenario import new_arm_scenario, write_scenario

    out = Path(args.out)
    if out.exists():
        raise UsageError(f"--out {out} exists (a new file is written, nothing overwritten)")
    locked = {}
    for item in args.lock:
        name, sep, value = item.partition("=")
        try:
            locked[name] = float(value)
        except ValueError:
            sep = ""
        if not sep or not name:
            raise UsageError(f"--lock wants JOINT=VALUE (rad or m), got {item!r}")
    data = new_arm_scenario(args.urdf, args.tool, locked, args.seed)
    write_scenario(data, out, f"The arm of {args.urdf} (tool {args.tool}) beside the paper's unicycle.")
    arm = data["members"][1]
    print(f"spfp scenario new: wrote {out}: the path the paper's limacon at {arm['curve']['b1'] / 0.1:.2g}x, "
          f"from q = {arm['initial']['q_guess']}; run it: ./spfp demo --embedded --scenario {out}")  # fmt: skip
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    from .bench import run_bench

    if not (args.duration > 0 and math.isfinite(args.duration)):
        raise UsageError(f"--duration must be > 0 s, got {args.duration}")
    if args.runs < 1:
        raise UsageError(f"--runs must be >= 1, got {args.runs}")
    for name in ("lockstep", "bag", "realtime", "team"):
        value = getattr(args, name)
        if not (value >= 0 and math.isfinite(value)):
            raise UsageError(f"--{name} must be >= 0 s (0: not measured), got {value}")
    return run_bench(args)


def _run_extras(p: argparse.ArgumentParser) -> None:
    """Options of demo and launch beyond the paper's run: the observer (issue 6) and the web view (issue 7)."""
    p.add_argument(
        "--observer",
        type=float,
        nargs="?",
        const=OBSERVER_DEFAULT,
        metavar="RAD_S",
        help="the arm's disturbance observer (beyond the paper) at this bandwidth [rad/s]; 100 if none given",
    )
    p.add_argument(
        "--view", type=int, nargs="?", const=8765, metavar="PORT", help="serve the live web view (default port 8765)"
    )
    p.add_argument(
        "--composed",
        action="store_true",
        help="the nodes in one process (one executor, the same topics; a team's controllers and its plant): the "
        "pair's lockstep step about 3x faster",
    )
    p.add_argument(
        "--transport",
        choices=TRANSPORTS,
        default=None,
        help="DDS transports of the nodes: udp (the default: UDP on 127.0.0.1 only, so a stopped or killed node "
        "cannot block the others), or shm (Fast DDS's shared memory and UDP: a few percent faster, but a dead "
        "node can block its peers for seconds)",
    )


def _discretization(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--discretization", choices=("hold", "midpoint", "extrapolate"),
        help="how the controllers make a command: hold (the paper's law at the sampled state), midpoint (at the "
        "state predicted half a period ahead) or extrapolate (the last two samples' commands extrapolated half a "
        "period ahead); both residuals O(h^2), docs/sampled-data.md; default: the scenario's",
    )  # fmt: skip


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="spfp", description="Synchronized closed path following (ROS 2 Jazzy).")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    d = sub.add_parser("demo", help="run the paper scenario; writes a bag, metrics.json and figures")
    d.add_argument("--out", metavar="DIR", help="output folder (new; default runs/demo-<time>)")
    d.add_argument(
        "--scenario", metavar="FILE", help="scenario YAML (default: the paper's, share/spfp_core/scenarios/paper.yaml)"
    )
    g = d.add_mutually_exclusive_group()
    g.add_argument("--nominal", action="store_true", help="plant = the controllers' model (no uncertainty)")
    g.add_argument("--seed", type=int, metavar="N", help="seed of the uncertainty draw")
    _run_extras(d)
    d.add_argument("--duration", type=float, metavar="S", help="override the duration [s]")
    d.add_argument("--control-rate", type=float, metavar="HZ", help="override the control rate [Hz]")
    _discretization(d)
    d.add_argument("--embedded", action="store_true", help="run in one process without DDS")
    d.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep", help="distributed mode")
    d.add_argument("--verbose", action="store_true", help="nodes log at info level")
    d.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    d.add_argument("--strict", action="store_true", help="exit 1 if an acceptance check fails")
    d.set_defaults(func=cmd_demo)

    sw = sub.add_parser("sweep", help="the scenario over many uncertainty draws or the box's corners (no bags)")
    sw.add_argument("--scenario", metavar="FILE", help="scenario YAML (default: the paper's)")
    g = sw.add_mutually_exclusive_group()
    g.add_argument("--seeds", type=int, default=20, metavar="N", help="this many seeds of the draw (default 20)")
    g.add_argument("--corners", action="store_true", help="the 8 corners of the box, without and with the observer")
    sw.add_argument("--first-seed", type=int, default=1, metavar="S", help="the first seed (default 1)")
    sw.add_argument(
        "--jobs", type=int, default=os.cpu_count() or 1, metavar="J", help="parallel processes (default: CPUs)"
    )
    sw.add_argument("--out", metavar="DIR", help="output folder (new; default runs/sweep-<time>)")
    sw.add_argument("--duration", type=float, metavar="S", help="override the duration [s]")
    sw.add_argument("--control-rate", type=float, metavar="HZ", help="override the control rate [Hz]")
    _discretization(sw)
    sw.add_argument(
        "--observer", type=float, nargs="?", const=OBSERVER_DEFAULT, metavar="RAD_S",
        help="the seeds' runs with the disturbance observer at this bandwidth [rad/s] (100 if none given); with "
        "--corners the bandwidth of the runs with it",
    )  # fmt: skip
    sw.add_argument("--strict", action="store_true", help="exit 1 if a check fails in any run")
    sw.set_defaults(func=cmd_sweep)

    pl = sub.add_parser("plot", help="Figures 3-7 and metrics.json from a bag with the spfp topics")
    pl.add_argument("bag", help="rosbag2 folder")
    pl.add_argument("--out", required=True, metavar="DIR", help="output folder (new)")
    pl.add_argument("--scenario", metavar="FILE", help="scenario YAML (default: the one stored in the bag)")
    pl.set_defaults(func=cmd_plot)

    la = sub.add_parser("launch", help="start the three nodes (and a recorder); apply the schedule")
    la.add_argument("--scenario", metavar="FILE", help="scenario YAML (default: the paper's)")
    la.add_argument("--mode", choices=("lockstep", "realtime"), help="default lockstep (realtime with --replay)")
    la.add_argument(
        "--replay",
        metavar="BAG",
        help="no unicycle: play BAG's /unicycle/path_state (and its clock) into a live arm controller and plant",
    )
    la.add_argument("--record", metavar="DIR", help="record the contract topics into this new bag folder")
    _run_extras(la)
    la.add_argument("--duration", type=float, metavar="S", help="override the duration [s]")
    la.add_argument("--control-rate", type=float, metavar="HZ", help="override the control rate [Hz]")
    _discretization(la)
    g = la.add_mutually_exclusive_group()
    g.add_argument("--nominal", action="store_true", help="plant = the controllers' model")
    g.add_argument("--seed", type=int, metavar="N", help="seed of the uncertainty draw")
    la.add_argument("--verbose", action="store_true", help="nodes log at info level")
    la.add_argument(
        "--hosts", action="store_true",
        help="a team scenario: the plant and every member's controller each on a host of its own (network "
        "namespaces this launch makes on this machine, DDS over UDP between them; root)",
    )  # fmt: skip
    la.set_defaults(func=cmd_launch)

    cli_graph.add_parsers(sub)

    bg = sub.add_parser("bag", help="rosbag2 tools without ros2cli: record, play, info, reindex (like `ros2 bag`)")
    bsub = bg.add_subparsers(dest="verb", required=True)
    bi = bsub.add_parser("info", help="what `ros2 bag info` prints")
    bi.add_argument("bag", help="rosbag2 folder")
    bi.set_defaults(func=cmd_bag_info)
    br = bsub.add_parser("record", help="record live topics into a new bag folder (Ctrl-C or SIGTERM stops)")
    br.add_argument(
        "-o", "--output", metavar="DIR", help="new bag folder (default rosbag2_<date>-<time>); never overwritten"
    )
    br.add_argument("--topics", nargs="+", metavar="T", help="topics to record (default: the spfp contract topics)")
    br.add_argument("-a", "--all", action="store_true", help="every topic on the graph, also those appearing later")
    br.add_argument("--exclude", metavar="REGEX", help="with -a: topics not to record")
    br.add_argument("--storage", choices=("mcap", "sqlite3"), default="mcap", help="storage plugin (default mcap)")
    br.add_argument("--use-sim-time", action="store_true", help="stamp received messages with /clock, not wall time")
    br.set_defaults(func=cmd_bag_record)
    bp = bsub.add_parser("play", help="publish a bag with its recorded timing and QoS")
    bp.add_argument("bag", help="rosbag2 folder")
    bp.add_argument("-r", "--rate", type=float, default=1.0, help="timing scale (default 1; > 0)")
    bp.add_argument("-l", "--loop", action="store_true", help="play again from the start at the end, until Ctrl-C")
    bp.add_argument(
        "--clock", type=float, nargs="?", const=40.0, metavar="HZ", help="publish /clock at HZ (default 40)"
    )
    bp.add_argument("--topics", nargs="+", metavar="T", help="play only these topics")
    bp.add_argument("--start-offset", type=float, default=0.0, metavar="S", help="start S seconds into the bag")
    bp.add_argument("--remap", nargs="+", default=[], metavar="FROM:=TO", help="publish FROM's messages on TO")
    bp.add_argument("--start-paused", action="store_true", help="wait for /spfp_player/resume (std_srvs/Trigger)")
    bp.add_argument(
        "--wait-for-node",
        metavar="NAME",
        help="before playing, wait (at most 30 s) for this node, e.g. a recorder, to subscribe to a played topic",
    )
    bp.add_argument("--by-stamp", action="store_true", help="time each message by its header stamp, not its log time")
    bp.set_defaults(func=cmd_bag_play)
    bx = bsub.add_parser("reindex", help="make a bag readable after its recorder was killed (SIGKILL)")
    bx.add_argument("bag", help="rosbag2 folder without metadata.yaml")
    bx.set_defaults(func=cmd_bag_reindex)

    vw = sub.add_parser("view", help="live web view of the topics on http://127.0.0.1:PORT/ (live or a bag played)")
    vw.add_argument(
        "--port", type=int, default=8765, metavar="PORT", help="port on 127.0.0.1 (0: any free one; default 8765)"
    )
    vw.add_argument("--bag", help="take the curves from this bag's stored scenario (to watch it played)")
    vw.set_defaults(func=cmd_view)

    sc = sub.add_parser("scenario", help="make a scenario file (docs/arms.md)")
    scsub = sc.add_subparsers(dest="scenario_command", required=True, metavar="COMMAND")
    sn = scsub.add_parser("new", help="a team scenario for an arm from its URDF: a closed path fitted in its workspace")
    sn.add_argument("--urdf", required=True, help="the arm's URDF: a path or package://<package>/<path>")
    sn.add_argument("--tool", required=True, metavar="FRAME", help="the URDF frame that follows the path")
    sn.add_argument(
        "--lock", action="append", default=[], metavar="JOINT=VALUE", help="hold a joint at a value (repeatable)"
    )
    sn.add_argument("--seed", type=int, default=0, help="the draw of start configurations (default 0)")
    sn.add_argument("--out", required=True, metavar="FILE", help="the scenario file to write (new)")
    sn.set_defaults(func=cmd_scenario_new)

    b = sub.add_parser("bench", help="speeds and latencies against their targets (docs/performance.md)")
    b.add_argument("--duration", type=float, default=50.0, metavar="S", help="simulated seconds (default 50)")
    b.add_argument("--runs", type=int, default=3, metavar="N", help="how many times to run the scenario (default 3)")
    b.add_argument(
        "--lockstep", type=float, default=0.0, metavar="S", help="also time S simulated seconds of lockstep over DDS"
    )
    b.add_argument(
        "--bag", type=float, default=0.0, metavar="S", help="also measure recorder and player on S s of lockstep"
    )
    b.add_argument(
        "--realtime", type=float, default=0.0, metavar="S", help="also measure realtime latency at 200 and 500 Hz"
    )
    b.add_argument(
        "--baselines", action="store_true", help="also compare the baseline controllers (tracking, pure pursuit)"
    )
    b.add_argument(
        "--arms", action="store_true", help="also time the controller and plant of the UR5, the Panda and the SO-101"
    )
    b.add_argument(
        "--team", type=float, default=0.0, metavar="S",
        help="also time S simulated seconds of the embedded team of 2, 4, 8 and 16 members, and of 2, 4 and 8 "
        "over DDS in lockstep (a process per member)",
    )  # fmt: skip
    b.add_argument(
        "--commands",
        action="store_true",
        help="also time the whole `demo --embedded` and `plot` against the simulation",
    )
    b.add_argument(
        "--params", action="store_true", help="also time the parameter commands on a running launch (target 1.5 s)"
    )
    b.add_argument("--json", metavar="FILE", help="also write the results to this JSON file")
    b.set_defaults(func=cmd_bench, scenario=None)
    for name, text in WRAPPER_COMMANDS.items():  # listed here, run by ./spfp itself
        w = sub.add_parser(name, help=text, add_help=False)
        w.set_defaults(func=cmd_wrapper)
    return p


WRAPPER_COMMANDS = {
    "test": "ruff and every test (./spfp test [--fast] [pytest args]; --fast: the ROS-free tier)",
    "build": "set up (the venv, the wheels' fix-ups) and build only",
    "fmt": "ruff format and ruff check --fix",
}


def cmd_wrapper(args: argparse.Namespace) -> int:
    raise UsageError(f"run it as ./spfp {args.command}: the ./spfp script itself does this one")


def _subparser(parser: argparse.ArgumentParser, args: argparse.Namespace) -> argparse.ArgumentParser:
    """The (sub)command's own parser, whose errors say `spfp demo: error: ...`."""
    for action in parser._actions:  # argparse keeps its subparsers there only
        if isinstance(action, argparse._SubParsersAction):
            name = getattr(args, action.dest, None)
            if name in action.choices:
                return _subparser(action.choices[name], args)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:  # named by the command they were given to (argparse would name only `spfp`)
        _subparser(parser, args).error(f"unrecognized arguments: {' '.join(extra)}")
    try:
        return int(args.func(args))
    except UsageError as err:
        print(f"spfp {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"spfp {args.command}: interrupted", file=sys.stderr)
        return 130
    except Exception as err:
        from spfp_core.errors import SpfpError

        if isinstance(err, SpfpError):
            print(f"spfp {args.command}: error: {err}", file=sys.stderr)
            return 2
        raise


if __name__ == "__main__":
    sys.exit(main())
