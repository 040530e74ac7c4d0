"""This checkout's `./spfp bench` against another checkout's, alternately on the same host (its speed drifts
from minute to minute, so one round of each at a time), and the ratios of the figures both print:

    python3 tools/bench_against.py ../other-checkout [--rounds 2] [--duration 10] [--lockstep 10]

Each round runs `./spfp bench --runs 3 --duration D --lockstep S --json ...` in both checkouts (each with its
own build and its own launch defaults, transport included). Per figure it takes the best round of each
(the least disturbed) and prints this checkout's value, the other's and their ratio, with whether it is
within 10 % ("no slower": a higher real-time factor, a lower step time). Exit 0; 2 on bad arguments.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent
MARGIN = 1.10

# (label, path into bench.json, higher is better; None: shown, not judged)
FIGURES: list[tuple[str, tuple[str, ...], bool | None]] = [
    ("embedded real-time factor (median of 3)", ("real_time_factor", "median"), True),
    ("unicycle controller step, median [us]", ("step_time_us", "unicycle", "median"), False),
    ("manipulator controller step, median [us]", ("step_time_us", "manipulator", "median"), False),
    ("manipulator step with the observer, median [us]", ("step_time_us", "manipulator_with_observer", "median"), False),
    ("lockstep step, 3 processes, /clock every 10 steps [us]", ("lockstep_clock_every_10", "per_step_us"), False),
    ("lockstep step, composed, /clock every 10 steps [us]", ("lockstep_clock_every_10_composed", "per_step_us"), False),
    (
        "the same per raw round trip (the host's speed divided out)",
        ("lockstep_clock_every_10", "per_step_over_round_trip"),
        False,
    ),
    (
        "raw rclpy round trip in that run, median [us]",
        ("lockstep_clock_every_10", "raw_round_trip_us", "median_us"),
        None,
    ),
]


def _bench(checkout: Path, out: Path, duration: float, lockstep: float) -> dict:
    cmd = [str(checkout / "spfp"), "bench", "--runs", "3", "--duration", str(duration), "--json", str(out)]
    if lockstep > 0:
        cmd += ["--lockstep", str(lockstep)]
    print(f"$ {' '.join(cmd)}", flush=True)
    res = subprocess.run(cmd, cwd=checkout, capture_output=True, text=True)
    if res.returncode != 0:
        raise SystemExit(f"bench failed in {checkout}:\n{res.stderr[-3000:]}")
    return json.loads(out.read_text())


def _value(res: dict, path: tuple[str, ...]) -> float | None:
    for key in path:
        if not isinstance(res, dict) or key not in res:
            return None
        res = res[key]
    return float(res)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("other", type=Path, help="the other checkout (built by its own ./spfp on first use)")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--duration", type=float, default=10.0, help="embedded simulated seconds per run")
    ap.add_argument("--lockstep", type=float, default=10.0, help="lockstep simulated seconds (0: none)")
    args = ap.parse_args(argv)
    if not (args.other / "spfp").is_file():
        print(f"bench_against: {args.other} is not a checkout of spfp (no ./spfp)", file=sys.stderr)
        return 2
    if args.rounds < 1 or args.duration <= 0 or args.lockstep < 0:
        print("bench_against: --rounds >= 1, --duration > 0 and --lockstep >= 0", file=sys.stderr)
        return 2
    runs: dict[str, list[dict]] = {"this": [], "other": []}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.rounds):
            for name, checkout in (("this", HERE), ("other", args.other.resolve())):
                runs[name].append(_bench(checkout, Path(tmp) / f"{name}{r}.json", args.duration, args.lockstep))
    rev = {
        name: subprocess.run(["git", "-C", str(c), "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
        .stdout.strip()
        for name, c in (("this", HERE), ("other", args.other))
    }  # fmt: skip
    print(f"\nthis checkout {rev['this']} against {rev['other']}, best of {args.rounds} rounds each:")
    for label, path, higher in FIGURES:
        vals = {n: [v for v in (_value(x, path) for x in rs) if v is not None] for n, rs in runs.items()}
        if not vals["this"] or not vals["other"]:
            print(f"  {label}: not in both benches")
            continue
        pick = max if higher else min
        a, b = pick(vals["this"]), pick(vals["other"])
        verdict = (
            ""
            if higher is None
            else "; within 10 %: " + ("yes" if (a >= b / MARGIN if higher else a <= b * MARGIN) else "NO")
        )
        print(f"  {label}: {a:.2f} against {b:.2f} (ratio {a / b:.3f}{verdict})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
