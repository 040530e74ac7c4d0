"""The C fast path of the arm (_serial_aba.c): its parameters read off a Pinocchio model.

`serial_chain(arm)` gives a `SerialChain` evaluating the plant's dynamics (2) as pin.aba does, the inverse
dynamics as pin.rnea does and the output point y_b = h_b(q) of (3) with its Jacobian and dJ/dt qdot as
Pinocchio's frame algorithms do (the arm plant and the arm's controller use it), or None
when the extension is not built (SPFP_COMPILE unset: a plain ROS 2 workspace) or the model is not a serial
chain of at most MAX_JOINTS 1-DoF revolute joints under a purely linear gravity; ArmPlant then integrates
with Pinocchio itself. The chain is a snapshot of the model and damping at its construction (nothing
changes them afterwards: a perturbed arm is a new ArmModel, ArmModel.perturbed). SPFP_PLANT=pinocchio in
the environment forces Pinocchio for all of it (tests compare the two)."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from .model import ArmModel

_AXES = {"JointModelRX": (1.0, 0.0, 0.0), "JointModelRY": (0.0, 1.0, 0.0), "JointModelRZ": (0.0, 0.0, 1.0)}


def chain_params(arm: ArmModel) -> list[float] | None:
    """Per joint: placement rotation (row-major) and translation, axis, mass, centre of mass, rotational
    inertia about it (row-major), armature; None if the model is not a serial revolute chain."""
    model = arm.model
    if model.nq != model.nv or model.nv != model.njoints - 1:
        return None
    if np.any(np.asarray(model.gravity.angular) != 0.0):
        return None
    out: list[float] = []
    for i in range(1, model.njoints):
        joint = model.joints[i]
        name = joint.shortname()
        if model.parents[i] != i - 1 or joint.idx_v != i - 1 or joint.idx_q != i - 1:
            return None
        if name in _AXES:
            axis = _AXES[name]
        elif name == "JointModelRevoluteUnaligned":
            axis = tuple(float(a) for a in joint.extract().axis)
        else:
            return None
        placement, inertia = model.jointPlacements[i], model.inertias[i]
        out += np.asarray(placement.rotation, dtype=float).ravel().tolist()
        out += np.asarray(placement.translation, dtype=float).tolist()
        out += list(axis)
        out.append(float(inertia.mass))
        out += np.asarray(inertia.lever, dtype=float).tolist()
        out += np.asarray(inertia.inertia, dtype=float).ravel().tolist()
        out.append(float(model.armature[i - 1]))
    return out


def serial_chain(arm: ArmModel) -> Any:
    """The plant's C dynamics for `arm` (with its damping), or None (see the module's docstring)."""
    if os.environ.get("SPFP_PLANT", "") == "pinocchio":
        return None
    try:
        from ._serial_aba import MAX_JOINTS, SerialChain  # type: ignore[import-not-found]
    except ImportError:
        return None
    params = chain_params(arm)
    if params is None or arm.model.nv > MAX_JOINTS:
        return None
    frame = arm.model.frames[arm.frame_id]
    joint = int(frame.parentJoint) - 1  # -1: a point on the base, which the chain does not evaluate
    point = {"point_joint": joint, "point": np.asarray(frame.placement.translation, dtype=float).tolist()}
    return SerialChain(
        params, np.asarray(arm.model.gravity.linear, dtype=float).tolist(), arm.damping.tolist(),
        **(point if joint >= 0 else {}),
    )  # fmt: skip
