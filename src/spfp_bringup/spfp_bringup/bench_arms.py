"""`./spfp bench --arms`: the arm controller's and the arm plant's time per control step for the paper's
4-joint arm and for each shipped real arm (ur5.yaml, panda.yaml, so101.yaml: 6, 7 and 5 joints), against
issue 31's targets: the 7-joint Panda's steps at most 2x the 4-joint arm's (docs/arms.md)."""

from __future__ import annotations

import time

import numpy as np

from spfp_core.robots.arm.control import ArmController
from spfp_core.robots.arm.model import ArmKinematics, ArmModel, inverse_kinematics
from spfp_core.robots.arm.plant import ArmPlant
from spfp_core.runs.scenario import SCENARIOS, default_scenario_path, load_scenario
from spfp_core.runs.team_scenario import load_team

ARMS = ("ur5", "panda", "so101")
TARGET_OVER_PAPER = 2.0  # the Panda's controller and plant steps / the paper's arm's (issue 31)
SPEED_GAIN = 5.0  # [1/s] v_par = -k (eta2 - v_ref): each arm brought to the profile's mean speed


def _steps(arm: ArmModel, ctrl: ArmController, q0: np.ndarray, dt: float, substeps: int, steps: int, v: float):
    """Per-step wall times [s] of the controller (observe and command) and of the plant, in closed loop."""
    plant = ArmPlant(arm, q0, np.zeros(arm.n))
    tc, tp = np.empty(steps), np.empty(steps)
    pc = time.perf_counter
    for k in range(steps):
        t0 = pc()
        p = ctrl.observe(plant.q, plant.v)
        tau = ctrl.command(p, plant.q, plant.v, -SPEED_GAIN * (p.eta2 - v))
        t1 = pc()
        plant.step(tau, dt, substeps)
        tc[k], tp[k] = t1 - t0, pc() - t1
    return tc, tp


def arm_bench(seconds: float = 3.0) -> dict:
    """{arm: {"joints", "controller_us", "plant_us"} (medians over the run after its first 0.5 s), ...}."""
    out = {}
    sc = load_scenario(default_scenario_path())
    arm = ArmModel.from_urdf(sc.urdf)
    q0 = inverse_kinematics(ArmKinematics(arm), np.asarray(sc.arm_wrist_initial), np.asarray(sc.arm_q_guess))
    cases = [("paper", arm, ArmController(arm, sc.curves()[1], sc.arm_gains, sc.dt), q0, sc)]
    for name in ARMS:
        team = load_team(SCENARIOS / f"{name}.yaml")
        m = team.members[1]
        model = m.model()  # type: ignore[union-attr]
        q = inverse_kinematics(ArmKinematics(model), np.asarray(m.wrist_in_base()), np.asarray(m.q_guess))  # type: ignore[union-attr]
        cases.append((name, model, ArmController(model, m.path(), m.gains, team.dt, m.outputs()), q, team))  # type: ignore[union-attr]
    for name, model, ctrl, q, run in cases:
        steps = int(round(seconds * run.control_rate))
        tc, tp = _steps(model, ctrl, q, run.dt, run.plant_substeps, steps, run.profile.mean)
        skip = int(round(0.5 * run.control_rate))
        out[name] = {
            "joints": model.n,
            "controller_us": float(np.median(tc[skip:]) * 1e6),
            "plant_us": float(np.median(tp[skip:]) * 1e6),
        }
    return out


def print_arm_bench(res: dict) -> None:
    paper = res["paper"]
    print("arms of n joints, closed loop at 1 kHz on the nominal plant (median per step):")
    for name, r in res.items():
        c, p = r["controller_us"] / paper["controller_us"], r["plant_us"] / paper["plant_us"]
        tail = f"   [target <= {TARGET_OVER_PAPER:g}x for the Panda]" if name == "panda" else ""
        print(
            f"  {name:6s} {r['joints']} joints: controller {r['controller_us']:.1f} us ({c:.2f}x the paper's arm),"
            f" plant {r['plant_us']:.1f} us ({p:.2f}x){tail}"
        )
