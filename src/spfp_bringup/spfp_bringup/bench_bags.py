"""`./spfp bench --bag S`: the recorder and the player measured on a live lockstep run at 1 kHz.

1. S simulated seconds of the paper scenario in lockstep, recorded by `launch --record` (the recorder's
   CPU use and counts from its own summary) and, beside it, by a user's `bag record` (wall-clock times);
2. every control step checked for a message on every contract topic (loss);
3. the user's bag played at rate 1 while `bag record` records it again: payloads compared and the
   timing difference of every message (its time in the second bag against the first, both relative
   to their first message, less the median offset)."""

from __future__ import annotations

import json
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from spfp_bags.bag_compare import compare, messages, missing_steps

from spfp_core.runs.scenario import default_scenario_path


def _cli(*args: str, stderr: int = subprocess.DEVNULL) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "spfp_bringup.cli", *args], stderr=stderr, text=True)


def _wait_until_recording(rec: subprocess.Popen, timeout: float = 60.0) -> None:
    """Until the recorder says it records (its subscriptions exist), at most `timeout` seconds."""
    import select

    assert rec.stderr is not None
    end = time.monotonic() + timeout
    while time.monotonic() < end and rec.poll() is None:
        if select.select([rec.stderr], [], [], 0.5)[0] and "recording to" in rec.stderr.readline():
            return
    raise RuntimeError("the recorder did not start recording")


def _stop(proc: subprocess.Popen) -> None:
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=60)


def bag_bench(seconds: float) -> dict:
    from spfp_core.runs.scenario import load_scenario

    sc = load_scenario(default_scenario_path()).with_options(duration=seconds)
    with tempfile.TemporaryDirectory() as tmp:
        t = Path(tmp)
        user = _cli("bag", "record", "-o", str(t / "wall"))
        try:
            time.sleep(3.0)
            code = _lockstep_recorded(t, seconds, sc)
        finally:
            _stop(user)
        if code != 0:
            raise RuntimeError("the lockstep run failed")
        plant, rec = json.loads((t / "plant.json").read_text()), json.loads((t / "recorder.json").read_text())
        lost = missing_steps(t / "live", plant["steps"], int(round(1e9 / sc.control_rate)), last_answered=True)
        again = _cli("bag", "record", "-o", str(t / "again"), stderr=subprocess.PIPE)
        try:
            _wait_until_recording(again)
            played = subprocess.run(
                # the second recorder on the graph and subscribed first: discovery of a new participant takes
                # up to Fast DDS's 3 s announcement period, whose messages would be lost
                [sys.executable, "-m", "spfp_bringup.cli", "bag", "play", str(t / "wall"), "--wait-for-node",
                 "spfp_recorder"],
                check=True, capture_output=True, text=True,
            )  # fmt: skip
            time.sleep(0.5)
        finally:
            _stop(again)
        differ, dt = compare(messages(t / "wall"), messages(t / "again"))
        if len(dt) == 0:
            raise RuntimeError("the recording of the played bag holds no message")
        realtime = _realtime_recording(sc, t, seconds)
        loop = _recorder_cost(t, seconds, sc)
    late = np.abs(dt - np.median(dt)) if len(dt) else np.zeros(1)
    m = re.search(r"at most ([\d.]+) ms late \(p99 ([\d.]+) ms\); CPU ([\d.]+) s", played.stderr)
    n = re.search(r"messages in ([\d.]+) s", played.stderr)
    if m is None or n is None:
        raise RuntimeError(f"bag play printed no timing summary: {played.stderr[-300:]}")
    return {
        "date": time.strftime("%Y-%m-%d %H:%M %Z"),
        "player": {
            "late_max_ms": float(m.group(1)),
            "late_p99_ms": float(m.group(2)),
            "cpu_percent_of_one_core": 100.0 * float(m.group(3)) / float(n.group(1)),
        },
        "recorder_loop_cost": loop,
        "realtime_1khz": realtime,
        "simulated_seconds": plant["sim_s"],
        "steps": plant["steps"],
        "lockstep_wall_seconds_with_recorder": plant["wall_s"],
        "recorder": {
            "messages": sum(rec["messages"].values()),
            "cpu_seconds": rec["cpu_s"],
            "wall_seconds": rec["wall_s"],
            "cpu_percent_of_one_core": 100.0 * rec["cpu_s"] / rec["wall_s"],
            "messages_per_second": sum(rec["messages"].values()) / plant["wall_s"],
        },
        "steps_missing_per_topic": lost,
        "replay": {
            "messages": int(len(dt)),
            "topics_differing": differ,
            "timing_ms": {
                "p50": float(np.percentile(late, 50) * 1e3),
                "p99": float(np.percentile(late, 99) * 1e3),
                "p999": float(np.percentile(late, 99.9) * 1e3),
                "max": float(late.max() * 1e3),
                "within_5ms_percent": float(100.0 * np.mean(late <= 0.005)),
            },
        },
    }


def _lockstep_recorded(t: Path, seconds: float, sc) -> int:  # noqa: ANN001
    from .launch import LaunchOptions, run_launch

    opts = LaunchOptions(
        default_scenario_path(),
        duration=seconds,
        nominal=True,
        record=t / "live",
        summary_file=t / "plant.json",
        record_summary=t / "recorder.json",
    )
    return run_launch(opts, sc)


def _recorder_cost(t: Path, seconds: float, sc) -> dict:  # noqa: ANN001
    """The lockstep loop's wall time without and with the launch's live recorder (the main job, `demo`,
    records live), two runs of each, alternated; the cost is the ratio of the medians less 1."""
    from .launch import LaunchOptions, run_launch

    walls: dict[str, list[float]] = {"without": [], "with": []}
    for k in range(4):
        how = ("without", "with")[k % 2]
        summary = t / f"cost-{k}.json"
        opts = LaunchOptions(
            default_scenario_path(), duration=seconds, nominal=True, summary_file=summary,
            record=t / f"cost-{k}" if how == "with" else None,
        )  # fmt: skip
        if run_launch(opts, sc) != 0:
            raise RuntimeError("a lockstep run failed")
        walls[how].append(json.loads(summary.read_text())["wall_s"])
    without, with_ = statistics.median(walls["without"]), statistics.median(walls["with"])
    return {"wall_s": walls, "cost_percent": 100.0 * (with_ / without - 1.0), "target_percent": 20.0}


def _realtime_recording(sc, t: Path, seconds: float) -> dict:  # noqa: ANN001
    """The recorder at 1 kHz of wall time: realtime mode at a 1 kHz control rate (every contract topic at
    1 kHz, /clock at 100 Hz); states the plant published that the bag lacks."""
    from .launch import LaunchOptions, run_launch

    opts = LaunchOptions(
        sc.source,
        mode="realtime",
        duration=seconds,
        control_rate=1000.0,
        nominal=True,
        record=t / "rt",
        summary_file=t / "rt-plant.json",
        record_summary=t / "rt-recorder.json",
    )
    if run_launch(opts, sc) != 0:
        raise RuntimeError("the realtime run failed")
    plant, rec = json.loads((t / "rt-plant.json").read_text()), json.loads((t / "rt-recorder.json").read_text())
    lost = missing_steps(t / "rt", plant["steps"], 1_000_000)
    return {
        "steps": plant["steps"],
        "wall_seconds": plant["wall_s"],
        "messages": sum(rec["messages"].values()),
        "messages_per_second": sum(rec["messages"].values()) / plant["wall_s"],
        "cpu_percent_of_one_core": 100.0 * rec["cpu_s"] / rec["wall_s"],
        "states_missing": lost["/unicycle/odom"] + lost["/manipulator/joint_states"],
        "steps_missing_per_topic": lost,
    }


def print_bag_bench(res: dict) -> None:
    pl, lc = res["player"], res["recorder_loop_cost"]
    print(
        f"player at rate 1 (its own timing against the bag's): p99 {pl['late_p99_ms']:.2f} ms late, max "
        f"{pl['late_max_ms']:.1f} ms, CPU {pl['cpu_percent_of_one_core']:.0f} % of one core   [target p99 <= 2 ms]"
    )
    w = lc["wall_s"]
    print(
        f"lockstep {res['simulated_seconds']:g} s: {statistics.median(w['without']):.1f} s without the live recorder, "
        f"{statistics.median(w['with']):.1f} s with it: +{lc['cost_percent']:.0f} %"
        f"   [target <= {lc['target_percent']:g} %]"
    )
    rt = res["realtime_1khz"]
    print(
        f"recorder, realtime at 1 kHz for {rt['steps']} steps ({rt['wall_seconds']:.1f} s): {rt['messages']} messages "
        f"({rt['messages_per_second']:.0f}/s), CPU {rt['cpu_percent_of_one_core']:.0f} % of one core; "
        f"plant states missing in the bag: {rt['states_missing']}"
    )
    r, p = res["recorder"], res["replay"]
    print(
        f"recorder, lockstep {res['simulated_seconds']:g} s at 1 kHz ({res['steps']} steps, "
        f"{res['lockstep_wall_seconds_with_recorder']:.1f} s wall):"
    )
    missing = sum(res["steps_missing_per_topic"].values())
    print(
        f"  {r['messages']} messages ({r['messages_per_second']:.0f}/s), CPU {r['cpu_seconds']:.1f} s = "
        f"{r['cpu_percent_of_one_core']:.0f} % of one core; steps missing: {missing}"
    )
    tm = p["timing_ms"]
    print(f"record -> play (rate 1) -> record: {p['messages']} messages, differing topics {p['topics_differing']}")
    print(
        f"  timing difference p50 {tm['p50']:.2f} ms, p99 {tm['p99']:.2f} ms, p99.9 {tm['p999']:.2f} ms, "
        f"max {tm['max']:.1f} ms; {tm['within_5ms_percent']:.2f} % within 5 ms"
    )
