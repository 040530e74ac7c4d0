"""Arithmetic on short vectors held as lists of floats.

The controllers run every millisecond on 2- and 3-vectors, where numpy's per-call overhead (about 1 us,
15 us for np.cross) is many times the arithmetic itself. These helpers keep that glue cheap.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from operator import mul

Vec = list[float]


def dot(a: Sequence[float], b: Sequence[float]) -> float:
    """<a, b> (correctly rounded sum)."""
    return math.fsum(map(mul, a, b))


def axpy(s: float, x: Sequence[float], y: Sequence[float]) -> Vec:
    """s * x + y."""
    return [s * u + v for u, v in zip(x, y)]


def scale(s: float, x: Sequence[float]) -> Vec:
    """s * x."""
    return [s * u for u in x]


def sub(x: Sequence[float], y: Sequence[float]) -> Vec:
    """x - y."""
    return [u - v for u, v in zip(x, y)]


def lincomb(terms: Sequence[tuple[float, Sequence[float]]]) -> Vec:
    """sum of s_k * x_k over (s_k, x_k) pairs."""
    out = [0.0] * len(terms[0][1])
    for s, x in terms:
        out = [o + s * u for o, u in zip(out, x)]
    return out


def cross(a: Sequence[float], b: Sequence[float]) -> Vec:
    """a x b for 3-vectors."""
    a0, a1, a2 = a
    b0, b1, b2 = b
    return [a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0]


def norm(a: Sequence[float]) -> float:
    """Euclidean norm |a|."""
    return math.sqrt(dot(a, a))
