"""The manipulator (2)-(3) through Pinocchio: M(q) qddot + C(q, qdot) qdot + G(q) = tau - D qdot, y_b = h_b(q).

The URDF gives links, joints and viscous damping D (<dynamics damping>). Each joint's actuator is a geared
motor described in a <transmission> element: gear ratio n (<mechanicalReduction>) and rotor inertia J_m
(<rotorInertia>, kg m^2); the reflected inertia n^2 J_m is Pinocchio's armature, which crba, rnea and aba
include. B(q) = I: the input is the joint torque. One model is built per user; each user owns its Data.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ...errors import ConfigError

OUTPUT_FRAME = "wrist"


@dataclass(frozen=True)
class Actuator:
    """A geared motor: gear ratio [-] and rotor inertia [kg m^2] (motor side)."""

    gear_ratio: float
    rotor_inertia: float

    @property
    def reflected_inertia(self) -> float:
        """n^2 J_m [kg m^2], the armature seen at the joint."""
        return self.gear_ratio**2 * self.rotor_inertia


def read_actuators(urdf_text: str) -> dict[str, Actuator]:
    """Actuators by joint name, from the URDF's <transmission> elements."""
    root = ET.fromstring(urdf_text)
    out: dict[str, Actuator] = {}
    for tr in root.iter("transmission"):
        joint = tr.find("joint")
        act = tr.find("actuator")
        if joint is None or act is None:
            continue
        red = act.findtext("mechanicalReduction", default="1")
        rot = act.findtext("rotorInertia", default="0")
        out[joint.get("name", "")] = Actuator(float(red), float(rot))
    return out


@dataclass
class ArmModel:
    """A Pinocchio model of the arm with its damping; `with_uncertainty` draws a perturbed copy."""

    model: pin.Model
    damping: np.ndarray
    joint_names: list[str]
    effort_limit: np.ndarray
    frame_id: int
    urdf_text: str = field(repr=False)

    @classmethod
    def from_urdf(cls, path: str | Path) -> ArmModel:
        path = Path(path)
        if not path.is_file():
            raise ConfigError("manipulator.urdf", f"no such file: {path}")
        text = path.read_text()
        model = pin.buildModelFromXML(text)
        if model.nq != 4 or model.nv != 4:
            raise ConfigError("manipulator.urdf", f"need 4 revolute joints, the model has nq = {model.nq}")
        if not model.existFrame(OUTPUT_FRAME):
            raise ConfigError("manipulator.urdf", f"no frame named {OUTPUT_FRAME!r} (the output point y_b)")
        names = [str(n) for n in model.names[1:]]
        acts = read_actuators(text)
        missing = [n for n in names if n not in acts]
        if missing:
            raise ConfigError("manipulator.urdf", f"joints without a <transmission> actuator: {missing}")
        model.armature = np.array([acts[n].reflected_inertia for n in names])
        damping = np.array(model.damping, dtype=float).copy()
        model.damping[:] = 0.0  # damping is applied explicitly (Pinocchio's algorithms ignore it)
        return cls(
            model, damping, names, np.array(model.effortLimit, dtype=float), model.getFrameId(OUTPUT_FRAME), text
        )

    def with_uncertainty(self, rng: np.random.Generator, armature: float, damping: float, mass: float) -> ArmModel:
        """A copy with each armature and damping scaled by 1 + U(-armature, armature) (resp. damping) and
        each link's mass (with its rotational inertia, a uniform density change) by 1 + U(-mass, mass)."""
        return self.perturbed(
            1.0 + rng.uniform(-armature, armature, 4),
            1.0 + rng.uniform(-damping, damping, 4),
            1.0 + rng.uniform(-mass, mass, 4),
        )

    def perturbed(self, armature: np.ndarray, damping: np.ndarray, mass: np.ndarray) -> ArmModel:
        """A copy with per-joint armature and damping factors and per-link mass factors (4 each)."""
        model = self.model.copy()
        model.armature = self.model.armature * np.asarray(armature)
        for i in range(1, model.njoints):
            inertia = model.inertias[i]
            k = float(mass[i - 1])
            model.inertias[i] = pin.Inertia(inertia.mass * k, inertia.lever.copy(), inertia.inertia * k)
        return ArmModel(
            model, self.damping * np.asarray(damping), list(self.joint_names), self.effort_limit.copy(),
            self.frame_id, self.urdf_text,
        )  # fmt: skip


class ArmKinematics:
    """Wrist point y_b = h_b(q) of (3), its Jacobian and dJ/dt qdot, by the C chain of serial_chain.py where
    it covers the model, else by Pinocchio on a Data of its own (both give the same to rounding)."""

    def __init__(self, arm: ArmModel) -> None:
        from .serial_chain import serial_chain

        self.arm = arm
        self.data = arm.model.createData()
        self._zero = np.zeros(4)
        chain = serial_chain(arm)
        self.chain = chain if chain is not None and arm.model.frames[arm.frame_id].parentJoint > 0 else None

    def output(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(y [m], J (3, 4), dJ/dt v [m/s^2]), all in the base frame."""
        if self.chain is not None:
            y, jac, acc = self.chain.point(q.tolist(), v.tolist())
            return np.array(y), np.array(jac).reshape(3, -1), np.array(acc)
        m, d, fid = self.arm.model, self.data, self.arm.frame_id
        pin.forwardKinematics(m, d, q, v, self._zero)
        acc = pin.getFrameClassicalAcceleration(m, d, fid, pin.LOCAL_WORLD_ALIGNED).linear
        jac = pin.computeFrameJacobian(m, d, q, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
        return d.oMf[fid].translation.copy(), jac, acc.copy()

    def output_lists(self, q: list[float], v: list[float]) -> tuple[list[float], list[list[float]], list[float]]:
        """output's values as lists (y, the rows of J, dJ/dt v): the per-step path of the controller."""
        if self.chain is not None:
            y, jac, acc = self.chain.point(q, v)
            n = len(v)
            return list(y), [list(jac[0:n]), list(jac[n : 2 * n]), list(jac[2 * n : 3 * n])], list(acc)
        ya, ja, aa = self.output(np.array(q), np.array(v))
        return ya.tolist(), ja.tolist(), aa.tolist()

    def position(self, q: np.ndarray) -> np.ndarray:
        """y_b = h_b(q) [m]."""
        pin.framesForwardKinematics(self.arm.model, self.data, q)
        return self.data.oMf[self.arm.frame_id].translation.copy()


class ArmDynamics:
    """Inverse and forward dynamics of (2) with damping, on a Data of its own; the inverse by the C chain of
    serial_chain.py where it covers the model."""

    def __init__(self, arm: ArmModel) -> None:
        from .serial_chain import serial_chain

        self.arm = arm
        self.data = arm.model.createData()
        self.chain = serial_chain(arm)

    def inverse(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """tau = M(q) a + C(q, v) v + G(q) + D v [N m]."""
        if self.chain is not None:
            return np.array(self.chain.rnea(q.tolist(), v.tolist(), a.tolist()))
        return pin.rnea(self.arm.model, self.data, q, v, a) + self.arm.damping * v

    def forward(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """qddot = M^-1 (tau - C v - G - D v) [rad/s^2] (articulated-body algorithm)."""
        return pin.aba(self.arm.model, self.data, q, v, tau - self.arm.damping * v).copy()


def inverse_kinematics(
    kin: ArmKinematics, target: np.ndarray, q0: np.ndarray, tol: float = 1e-12, max_iter: int = 100
) -> np.ndarray:
    """q with h_b(q) = target (q4 kept from q0), by Gauss-Newton on (q1, q2, q3) from q0."""
    q = np.array(q0, dtype=float)
    for _ in range(max_iter):
        y, jac, _ = kin.output(q, np.zeros(4))
        err = target - y
        if float(np.linalg.norm(err)) < tol:
            return q
        q[:3] += np.linalg.lstsq(jac[:, :3], err, rcond=None)[0]
    raise ConfigError(
        "manipulator", f"point {np.asarray(target).tolist()} is out of the arm's reach from q0 = {list(q0)}"
    )
