"""The computed default of an arm's artificial outputs (control.Redundancy) and the configurations the arm
takes along its path with them (docs/arms.md).

On the path the tool point is given, so the arm moves only in ker J (dimension n - 3). Linear outputs
phi = S q complete the decoupling matrix A = [C J; S] to an invertible one exactly where S restricted to
ker J is, and A is best conditioned where S's rows span ker J. `null_space_weights` takes for S the n - 3
directions best aligned on average with ker J at the given configurations (the leading eigenvectors of
the mean projector onto ker J); `path_configurations` follows the path with phi held at its reference
(the zero dynamics of (7) with zeta = 0), and `decoupling_margin` is the smallest singular value of
[J; S] along them (C is orthonormal on the path, so A has the same)."""

from __future__ import annotations

import numpy as np

from ...errors import ConfigError
from ...geometry.curve import ClosedCurve
from .model import ArmKinematics


def null_space_weights(kin: ArmKinematics, qs: list[np.ndarray]) -> tuple[tuple[float, ...], ...]:
    """S (n - 3 rows of n) spanning the subspace closest on average to ker J(q) over `qs`."""
    n = kin.arm.n
    mean = np.zeros((n, n))
    for q in qs:
        jac = kin.output(q, np.zeros(n))[1]
        _, _, vt = np.linalg.svd(jac)
        null = vt[3:].T
        mean += null @ null.T
    vals, vecs = np.linalg.eigh(mean / max(len(qs), 1))
    rows = vecs[:, ::-1][:, : n - 3].T
    # a sign per row that makes its largest weight positive: the same S for the same arm and path
    rows = rows * np.where(rows[np.arange(n - 3), np.argmax(np.abs(rows), axis=1)] < 0, -1.0, 1.0)[:, None]
    return tuple(tuple(float(w) for w in row) for row in rows)


def path_configurations(
    kin: ArmKinematics,
    curve: ClosedCurve,
    weights: tuple[tuple[float, ...], ...] | None,
    reference: tuple[float, ...] | None,
    q0: np.ndarray,
    samples: int = 200,
    where: str = "manipulator",
) -> list[np.ndarray]:
    """q at `samples` points of the path from the one nearest the tool at q0, each continued from the last:
    h_b(q) on the path and S q = reference by Newton's method on [J; S] (weights None: the least-norm
    step in ker J's complement, which keeps no output)."""
    n = kin.arm.n
    s0 = curve.project_global(kin.position(q0).tolist()).s
    q = np.array(q0, dtype=float)
    w = None if weights is None else np.array(weights, dtype=float).reshape(n - 3, n)
    ref = None if reference is None else np.array(reference, dtype=float)
    out = []
    for k in range(samples):
        target = np.array(curve.point(s0 + curve.length * k / samples))
        for _ in range(50):
            y, jac, _ = kin.output(q, np.zeros(n))
            err = target - y
            rest = np.zeros(0) if w is None or ref is None else ref - w @ q
            if float(np.linalg.norm(err)) < 1e-12 and float(np.linalg.norm(rest)) < 1e-12:
                break
            if w is None or ref is None:
                q = q + np.linalg.lstsq(jac, err, rcond=None)[0]
            else:
                q = q + np.linalg.lstsq(np.vstack([jac, w]), np.concatenate([err, rest]), rcond=None)[0]
        else:
            raise ConfigError(
                f"{where}.curve",
                f"the tool cannot reach the path at arc length {s0 + curve.length * k / samples:.4f} m",
            )
        out.append(q.copy())
    return out


def decoupling_margin(kin: ArmKinematics, weights: tuple[tuple[float, ...], ...], qs: list[np.ndarray]) -> float:
    """The smallest singular value of [J; S] over `qs`."""
    n = kin.arm.n
    w = np.array(weights, dtype=float).reshape(n - 3, n)
    return min(float(np.linalg.svd(np.vstack([kin.output(q, np.zeros(n))[1], w]), compute_uv=False)[-1]) for q in qs)
