"""The manipulator (2)-(3) through Pinocchio: M(q) qddot + C(q, qdot) qdot + G(q) = tau - D qdot, y_b = h_b(q).

Any serial arm of n >= 3 revolute joints from its URDF: the output point y_b is a frame of the URDF (the tool,
"wrist" for the paper's arm), joints may be locked at given values (a gripper's fingers, a torso: Pinocchio's
reduced model), and what is left must be one serial chain of revolute (or continuous) joints with at least
three of them between the root and the tool. Joints beyond the tool's (the paper's q4) move mass, not y_b.
The URDF gives links, joints, viscous damping D (<dynamics damping>), effort and position limits. A joint's
actuator may be a geared motor in a <transmission> element: gear ratio n (<mechanicalReduction>) and rotor
inertia J_m (<rotorInertia>, kg m^2); the reflected inertia n^2 J_m is Pinocchio's armature, which crba, rnea
and aba include (0 where the URDF gives none). B(q) = I: the input is the joint torque. One model is built
per user; each user owns its Data.
"""

from __future__ import annotations

import difflib
import math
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


REVOLUTE = ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned")
_KINDS = {
    "PX": "prismatic", "PY": "prismatic", "PZ": "prismatic", "PrismaticUnaligned": "prismatic",
    "FreeFlyer": "floating", "Planar": "planar", "Spherical": "spherical", "SphericalZYX": "spherical",
}  # fmt: skip


def _revolute_text(text: str, where: str) -> tuple[str, set[str], set[str]]:
    """The URDF with each continuous joint made revolute without position limits (one coordinate per joint,
    as a revolute joint has; Pinocchio's continuous joint has two), the names of those joints, and of those
    among them without an effort limit."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as err:
        raise ConfigError(where, f"not a URDF: {err}") from None
    continuous, unlimited = set(), set()
    for joint in root.iter("joint"):
        if joint.get("type") == "continuous":
            continuous.add(joint.get("name", ""))
            joint.set("type", "revolute")
            limit = joint.find("limit")
            if limit is None:
                unlimited.add(joint.get("name", ""))
                limit = ET.SubElement(joint, "limit", {"effort": "1", "velocity": "1"})
            limit.set("lower", "-1e9")
            limit.set("upper", "1e9")
    return (ET.tostring(root, encoding="unicode") if continuous else text), continuous, unlimited


def _nearest(name: str, names: list[str]) -> str:
    close = difflib.get_close_matches(name, names, n=1)
    return f" (did you mean {close[0]!r}?)" if close else f" (it has {', '.join(names)})"


def _lock(model: pin.Model, locked: dict[str, float], where: str) -> pin.Model:
    """The model with each joint of `locked` held at its value [rad or m] (Pinocchio's reduced model)."""
    names = [str(n) for n in model.names[1:]]
    q_ref = pin.neutral(model)
    ids = []
    for name, value in locked.items():
        if name not in names:
            raise ConfigError(f"{where}.locked.{name}", "no joint of that name in the URDF" + _nearest(name, names))
        if not math.isfinite(value):
            raise ConfigError(f"{where}.locked.{name}", f"must be a finite number, got {value!r}")
        jid = model.getJointId(name)
        if model.joints[jid].nq != 1:
            raise ConfigError(f"{where}.locked.{name}", "only a joint of one coordinate can be locked")
        q_ref[model.joints[jid].idx_q] = value
        ids.append(jid)
    return pin.buildReducedModel(model, sorted(ids), q_ref) if ids else model


def frame_id(model: pin.Model, name: str) -> int:
    """The frame named `name`: its body's where a link and a joint share the name, else the first."""
    found = [i for i, f in enumerate(model.frames) if f.name == name]
    bodies = [i for i in found if model.frames[i].type == pin.FrameType.BODY]
    return (bodies or found)[0]


def _check_chain(model: pin.Model, tool: str, where: str) -> None:
    """One serial chain of revolute joints with at least 3 of them from the root to the tool frame."""
    names = [str(n) for n in model.names[1:]]
    for i in range(1, model.njoints):
        name, kind = names[i - 1], model.joints[i].shortname()
        if kind not in REVOLUTE:
            what = _KINDS.get(kind.replace("JointModel", ""), kind.replace("JointModel", "").lower())
            raise ConfigError(
                f"{where}.urdf", f"joint {name!r} is {what}: only revolute joints are driven; lock it ({where}.locked)"
            )
        if model.parents[i] != i - 1:
            parent = names[model.parents[i] - 1] if model.parents[i] else "the root"
            raise ConfigError(
                f"{where}.urdf",
                f"joint {name!r} branches off the chain at {parent!r}: an arm is one serial chain; lock the "
                f"joints of one branch ({where}.locked)",
            )
    on_chain = int(model.frames[frame_id(model, tool)].parentJoint)
    if on_chain < 3:
        raise ConfigError(
            f"{where}.tool",
            f"the chain from the root to frame {tool!r} has {on_chain} revolute joint(s) "
            f"({', '.join(names[:on_chain]) or 'none'}); it needs at least 3",
        )


@dataclass
class ArmModel:
    """A Pinocchio model of the arm with its damping; `with_uncertainty` draws a perturbed copy. Position
    limits [rad] are -inf/inf for a continuous joint."""

    model: pin.Model
    damping: np.ndarray
    joint_names: list[str]
    effort_limit: np.ndarray
    frame_id: int
    urdf_text: str = field(repr=False)
    lower_limit: np.ndarray = field(default_factory=lambda: np.zeros(0))
    upper_limit: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def n(self) -> int:
        """The number of joints driven."""
        return int(self.model.nv)

    @property
    def tool(self) -> str:
        """The name of the output point's frame."""
        return str(self.model.frames[self.frame_id].name)

    @classmethod
    def from_urdf(
        cls, path: str | Path, tool: str = OUTPUT_FRAME, locked: dict[str, float] | None = None,
        where: str = "manipulator",
    ) -> ArmModel:  # fmt: skip
        """The arm of the URDF at `path`, its output point the frame `tool`, the joints of `locked` held at
        their values; refused (ConfigError naming the field, joint or frame) if it is not such an arm."""
        path = Path(path)
        if not path.is_file():
            raise ConfigError(f"{where}.urdf", f"no such file: {path}")
        text = path.read_text()
        built, continuous, unlimited = _revolute_text(text, f"{where}.urdf")
        try:
            model = pin.buildModelFromXML(built)
        except (RuntimeError, ValueError) as err:
            raise ConfigError(f"{where}.urdf", f"Pinocchio cannot build it: {err}") from None
        frames = [str(f.name) for f in model.frames]
        if tool not in frames:
            raise ConfigError(
                f"{where}.tool", f"no frame named {tool!r} in the URDF (the output point y_b)" + _nearest(tool, frames)
            )
        model = _lock(model, dict(locked or {}), where)
        _check_chain(model, tool, where)
        names = [str(n) for n in model.names[1:]]
        acts = read_actuators(text)
        model.armature = np.array([acts[n].reflected_inertia if n in acts else 0.0 for n in names])
        damping = np.array(model.damping, dtype=float).copy()
        model.damping[:] = 0.0  # damping is applied explicitly (Pinocchio's algorithms ignore it)
        free = np.array([n in continuous for n in names])
        lower = np.where(free, -np.inf, np.array(model.lowerPositionLimit, dtype=float))
        upper = np.where(free, np.inf, np.array(model.upperPositionLimit, dtype=float))
        effort = np.where([n in unlimited for n in names], np.inf, np.array(model.effortLimit, dtype=float))
        for name, e in zip(names, effort.tolist()):
            if not e > 0.0:
                raise ConfigError(
                    f"{where}.urdf", f"joint {name!r} has effort limit {e:g}: a driven joint needs one > 0"
                )
        return cls(model, damping, names, effort, frame_id(model, tool), text, lower, upper)

    def with_uncertainty(self, rng: np.random.Generator, armature: float, damping: float, mass: float) -> ArmModel:
        """A copy with each armature and damping scaled by 1 + U(-armature, armature) (resp. damping) and
        each link's mass (with its rotational inertia, a uniform density change) by 1 + U(-mass, mass)."""
        n = self.n
        return self.perturbed(
            1.0 + rng.uniform(-armature, armature, n),
            1.0 + rng.uniform(-damping, damping, n),
            1.0 + rng.uniform(-mass, mass, n),
        )

    def perturbed(self, armature: np.ndarray, damping: np.ndarray, mass: np.ndarray) -> ArmModel:
        """A copy with per-joint armature and damping factors and per-link mass factors (n each)."""
        model = self.model.copy()
        model.armature = self.model.armature * np.asarray(armature)
        for i in range(1, model.njoints):
            inertia = model.inertias[i]
            k = float(mass[i - 1])
            model.inertias[i] = pin.Inertia(inertia.mass * k, inertia.lever.copy(), inertia.inertia * k)
        return ArmModel(
            model, self.damping * np.asarray(damping), list(self.joint_names), self.effort_limit.copy(),
            self.frame_id, self.urdf_text, self.lower_limit.copy(), self.upper_limit.copy(),
        )  # fmt: skip


class ArmKinematics:
    """Wrist point y_b = h_b(q) of (3), its Jacobian and dJ/dt qdot, by the C chain of serial_chain.py where
    it covers the model, else by Pinocchio on a Data of its own (both give the same to rounding)."""

    def __init__(self, arm: ArmModel) -> None:
        from .serial_chain import serial_chain

        self.arm = arm
        self.data = arm.model.createData()
        self._zero = np.zeros(arm.n)
        chain = serial_chain(arm)
        self.chain = chain if chain is not None and arm.model.frames[arm.frame_id].parentJoint > 0 else None

    def output(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(y [m], J (3, n), dJ/dt v [m/s^2]), all in the base frame."""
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
    """q with h_b(q) = target by Gauss-Newton from q0, on the joints between the root and the tool (the
    others kept from q0: the paper's q4)."""
    q = np.array(q0, dtype=float)
    moving = int(kin.arm.model.frames[kin.arm.frame_id].parentJoint)
    for _ in range(max_iter):
        y, jac, _ = kin.output(q, np.zeros(len(q)))
        err = target - y
        if float(np.linalg.norm(err)) < tol:
            return q
        q[:moving] += np.linalg.lstsq(jac[:, :moving], err, rcond=None)[0]
    raise ConfigError(
        "manipulator", f"point {np.asarray(target).tolist()} is out of the arm's reach from q0 = {list(q0)}"
    )
