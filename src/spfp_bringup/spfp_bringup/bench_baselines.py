"""`./spfp bench --baselines`: the paper's controllers and the baselines (spfp_core.baselines.compare) on the
paper scenario (its uncertain plant, seed 1), each without and with the unicycle stalled for 1 s at t = 10 s."""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor

from spfp_core.baselines.compare import BASELINES, STALL_AT, STALL_S, run_baseline, table_row
from spfp_core.runs.scenario import default_scenario_path, load_scenario

LABELS = {
    "paper": "paper (path following)",
    "tracking": "time-parameterized tracking",
    "rpp_nav2_scaled": "regulated pure pursuit (Nav2 rules /10)",
    "rpp_tight": "regulated pure pursuit (tight lookahead)",
}


def _one(job: tuple[str, bool, float]) -> dict:

    baseline, stalled, duration = job
    sc = load_scenario(default_scenario_path()).with_options(duration=duration)
    m = run_baseline(sc, baseline, stalled)
    out = {"baseline": baseline, "stalled": stalled, **table_row(m)}
    if stalled:
        out.update({f"stall_{k}": v for k, v in m["stall"].items() if k != "window_s"})
    return out


def baseline_table(duration: float = 50.0) -> list[dict]:
    jobs = [(p, stalled, duration) for stalled in (False, True) for p in BASELINES]
    with ProcessPoolExecutor(max_workers=2) as ex:
        return list(ex.map(_one, jobs))


def print_baseline_table(rows: list[dict]) -> None:
    print("baselines on the paper scenario (uncertain plant, seed 1); distances in mm, e_v in mm/s:")
    print(
        f"  {'':42s} {'unicycle steady/switch':>22s} {'arm steady/switch':>18s}"
        f" {'|G2|':>9s} {'|G3|/r2':>9s} {'e_v':>7s}"
    )
    for r in (r for r in rows if not r["stalled"]):
        print(
            f"  {LABELS[r['baseline']]:42s} {r['unicycle_steady_m'] * 1e3:10.4f}/{r['unicycle_switch_m'] * 1e3:<11.4f}"
            f" {r['arm_steady_m'] * 1e3:8.4f}/{r['arm_switch_m'] * 1e3:<9.4f} {r['g_before']:9.2e}"
            f" {r['g_late_r2']:9.2e} {r['e_v_mps'] * 1e3:7.3f}"
        )
    print(f"  with the unicycle stalled on [{STALL_AT:g}, {STALL_AT + STALL_S:g}) s, max on [10, 15) s:")
    for r in (r for r in rows if r["stalled"]):
        print(
            f"  {LABELS[r['baseline']]:42s} unicycle {r['stall_unicycle_distance_max_m'] * 1e3:.4f} mm,"
            f" arm {r['stall_arm_distance_max_m'] * 1e3:.4f} mm, |G| {r['stall_g_max']:.3g}"
        )
