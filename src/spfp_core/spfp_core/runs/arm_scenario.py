"""A team scenario for an arm given only by its URDF and tool frame (`./spfp scenario new`, docs/arms.md):
the paper's unicycle and the arm, the paper's profile, constraints and schedule, and a closed path for the
arm fitted inside its reachable, limit-respecting, well-conditioned workspace.

The fit: configurations drawn inside the joint limits (seeded) are ranked by the smallest singular value of
the tool point's Jacobian; through the tool point of each in turn, the paper's limacon at the largest of
SCALES that passes every check the scenario's loading makes (reach, singularities, joint limits with the
computed outputs held, the decoupling margin: team_scenario.validate_team) is the path. The first that
loads is the scenario; nothing in it is tuned to one arm."""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError, ProjectionError
from ..robots.arm.model import ArmKinematics, ArmModel
from ..robots.arm.urdf_paths import resolve_urdf
from .team_scenario import parse_team

SCALES = (1.0, 0.7, 0.5, 0.35, 0.25, 0.18)  # of the paper's limacon (0.3 m across)
LIMACON = (0.10, 0.05, 0.07, 0.10)  # the paper's b1..b4 [m]
CANDIDATES = 400  # configurations drawn
TRIED = 12  # the best-conditioned of them tried as the path's start
MARGIN = 0.15  # of each joint's range kept clear at the start
BASE = (1.0, 0.0, 0.0)  # [m] the arm's base, beside the unicycle's ellipse
START_OFFSET = (-0.004, 0.004, -0.006)  # [m] the tool's start off its path, as the paper's arm's


def _team(urdf: str, tool: str, locked: dict[str, float], q: list[float], y: np.ndarray, s: float) -> dict:
    """The scenario's mapping: the limacon scaled by `s` through the tool point y (base frame) at q."""
    b1, b2, b3, b4 = (s * b for b in LIMACON)
    centre = [float(y[0]) - b1 - b2 + BASE[0], float(y[1]) + BASE[1], float(y[2]) - b3 - b4 + BASE[2]]
    arm: dict[str, Any] = {"name": "arm", "kind": "manipulator", "urdf": urdf, "tool": tool}
    if locked:
        arm["locked"] = dict(locked)
    arm.update(
        redundancy="computed",
        base={"xyz": list(BASE), "rpy": [0.0, 0.0, 0.0]},
        curve={"type": "limacon", "b1": b1, "b2": b2, "b3": b3, "b4": b4,
               "b5": centre[0], "b6": centre[1], "b7": centre[2]},
        initial={"wrist": [round(float(y[i]) + BASE[i] + START_OFFSET[i], 6) for i in range(3)],
                 "q_guess": [round(x, 6) for x in q]},
    )  # fmt: skip
    return {
        "duration": 50.0,
        "control_rate": 1000.0,
        "plant_substeps": 2,
        "uncertainty": {"armature": 0.01, "damping": 0.01, "mass": 0.005, "seed": 1},
        "velocity_profile": {"mean": 0.05, "amplitude": 0.025, "period": 10.0},
        "sync_gains": {"ke": [-10.0, -6.0], "kv": -7.0, "max_accel": 1.0},
        "members": [
            {"name": "base", "kind": "unicycle",
             "curve": {"type": "ellipse", "a1": 0.08, "a2": 0.0, "a3": 0.05, "a4": 0.5},
             "initial": {"x1": 0.10, "x2": 0.50, "x3": 1.7708, "x4": 0.0}},
            arm,
        ],
        "edges": [{"name": "sync", "between": ["base", "arm"], "constraints": {
            "line": {"type": "line", "c1": 1.0, "c2": 1.0},
            # the paper's circle, its arm coordinate scaled with the path
            "circle": {"type": "circle", "center": [0.2, round(0.4 * s, 6)], "radius": round(0.1 * s, 6)},
        }}],
        "schedule": [{"time": 0.0, "constraint": "line"}, {"time": 25.0, "constraint": "circle"}],
    }  # fmt: skip


def _starts(arm: ArmModel, seed: int) -> list[tuple[float, np.ndarray, np.ndarray]]:
    """(sigma_min of J, q, tool point) of configurations inside the limits, the tool above its base's
    plane, best-conditioned first."""
    rng = np.random.default_rng(seed)
    lo = np.maximum(arm.lower_limit, -math.pi)
    hi = np.minimum(arm.upper_limit, math.pi)
    span = hi - lo
    kin = ArmKinematics(arm)
    out = []
    for _ in range(CANDIDATES):
        q = lo + MARGIN * span + rng.uniform(0.0, 1.0, arm.n) * (1.0 - 2.0 * MARGIN) * span
        y, jac, _ = kin.output(q, np.zeros(arm.n))
        if y[2] > 0.02:
            out.append((float(np.linalg.svd(jac, compute_uv=False)[-1]), q, y))
    out.sort(key=lambda c: -c[0])
    return out[:TRIED]


def new_arm_scenario(urdf: str, tool: str, locked: dict[str, float] | None = None, seed: int = 0) -> dict:
    """The scenario mapping of the module's docstring; ConfigError naming the arm's field if the URDF is not
    an arm (ArmModel.from_urdf), or if no start and scale gave a path that loads."""
    locked = dict(locked or {})
    arm = ArmModel.from_urdf(resolve_urdf(urdf, "urdf"), tool, locked, where="arm")
    starts = _starts(arm, seed)
    if not starts:
        raise ConfigError("arm", "no configuration inside the joint limits puts the tool above its base (z > 0.02 m)")
    last = ""
    for _, q, y in starts:
        for s in SCALES:
            data = _team(urdf, tool, locked, [float(x) for x in q], y, s)
            for _ in range(2):
                try:
                    parse_team(data)
                except ConfigError as err:
                    need = re.search(r"it needs at least (\d+)", err.message)
                    if err.field == "plant_substeps" and need:  # a stiff arm: the plant's step made finer
                        data["plant_substeps"] = int(need.group(1))
                        continue
                    last = str(err)
                except ProjectionError as err:
                    last = str(err)
                else:
                    return data
                break
    raise ConfigError("arm", f"no closed path fits in the arm's workspace (the last attempt: {last})")


def write_scenario(data: dict, out: Path, title: str) -> None:
    """`data` as a YAML scenario file, headed by `title` and how it was made."""
    import yaml

    head = (
        f"# {title}\n# Made by `./spfp scenario new` (docs/arms.md): the paper's unicycle, profile, constraints and\n"
        "# schedule; the arm's path the paper's limacon, scaled and placed inside its workspace. SI units.\n"
    )
    out.write_text(head + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=110))
