"""Arithmetic on short vectors (2-D and 3-D) held as lists of floats.

The controllers run every millisecond on 2- and 3-vectors, where numpy's per-call overhead (about 1 us,
15 us for np.cross) is many times the arithmetic itself. These helpers keep that glue cheap; each is
written out for 3 and for 2 components.
"""

from __future__ import annotations

from collections.abc import Sequence

Vec = list[float]


def dot(a: Sequence[float], b: Sequence[float]) -> float:
    """<a, b>."""
    if len(a) == 3:
        return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    return a[0] * b[0] + a[1] * b[1]


def axpy(s: float, x: Sequence[float], y: Sequence[float]) -> Vec:
    """s * x + y."""
    if len(x) == 3:
        return [s * x[0] + y[0], s * x[1] + y[1], s * x[2] + y[2]]
    return [s * x[0] + y[0], s * x[1] + y[1]]


def scale(s: float, x: Sequence[float]) -> Vec:
    """s * x."""
    if len(x) == 3:
        return [s * x[0], s * x[1], s * x[2]]
    return [s * x[0], s * x[1]]


def sub(x: Sequence[float], y: Sequence[float]) -> Vec:
    """x - y."""
    if len(x) == 3:
        return [x[0] - y[0], x[1] - y[1], x[2] - y[2]]
    return [x[0] - y[0], x[1] - y[1]]


def comb2(s: float, x: Sequence[float], r: float, y: Sequence[float]) -> Vec:
    """s * x + r * y."""
    if len(x) == 3:
        return [s * x[0] + r * y[0], s * x[1] + r * y[1], s * x[2] + r * y[2]]
    return [s * x[0] + r * y[0], s * x[1] + r * y[1]]


def comb3(s: float, x: Sequence[float], r: float, y: Sequence[float], p: float, z: Sequence[float]) -> Vec:
    """s * x + r * y + p * z."""
    if len(x) == 3:
        return [s * x[0] + r * y[0] + p * z[0], s * x[1] + r * y[1] + p * z[1], s * x[2] + r * y[2] + p * z[2]]
    return [s * x[0] + r * y[0] + p * z[0], s * x[1] + r * y[1] + p * z[1]]


def cross(a: Sequence[float], b: Sequence[float]) -> Vec:
    """a x b for 3-vectors."""
    a0, a1, a2 = a
    b0, b1, b2 = b
    return [a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0]
