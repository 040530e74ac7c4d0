"""The smooth bump function (12) used by the singularity law (13)-(14).

bump_(K, A, c)(theta) = K (h(theta + A) h(A - theta) / h(A)^2 + c), with
h(theta) = int_{-inf}^{theta} f(tau + 1) f(1 - tau) dtau and f(tau) = exp(-1/tau) for tau > 0, else 0.
h is a smooth step, 0 for theta <= -1 and h(inf) for theta >= 1, so for A = pi/2 the bump equals K (1 + c)
on |theta| < A - 1 and K c on |theta| > A + 1.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(96)


def _f(tau: np.ndarray) -> np.ndarray:
    out = np.zeros_like(tau)
    pos = tau > 0.0
    out[pos] = np.exp(-1.0 / tau[pos])
    return out


def _integral_from_minus_one(b: float) -> float:
    """int_{-1}^{b} f(tau + 1) f(1 - tau) dtau for b in [-1, 0], Gauss-Legendre (integrand C-infinity)."""
    tau = 0.5 * (b + 1.0) * _NODES + 0.5 * (b - 1.0)
    return float(0.5 * (b + 1.0) * np.sum(_WEIGHTS * _f(tau + 1.0) * _f(1.0 - tau)))


_H_HALF = _integral_from_minus_one(0.0)


def h(theta: float) -> float:
    """h(theta) of (12). The integrand is even, so h(theta) = 2 h(0) - h(-theta): only integrals over
    [-1, b <= 0] are computed, where the quadrature keeps its relative accuracy."""
    if theta <= -1.0:
        return 0.0
    if theta >= 1.0:
        return 2.0 * _H_HALF
    if theta <= 0.0:
        return _integral_from_minus_one(theta)
    return 2.0 * _H_HALF - _integral_from_minus_one(-theta)


@lru_cache(maxsize=16)
def _h_of(a: float) -> float:
    return h(a)


def bump(theta: float, k: float, a: float, c: float) -> float:
    """bump_(K, A, c)(theta) of (12)."""
    lo, hi = theta + a, a - theta
    if lo >= 1.0 and hi >= 1.0:
        core = 1.0
    elif lo <= -1.0 or hi <= -1.0:
        core = 0.0
    else:
        core = h(lo) * h(hi) / _h_of(a) ** 2
    return k * (core + c)


def sinc(x: float) -> float:
    """sin(x) / x, with sinc(0) = 1 (unnormalized)."""
    return 1.0 - x * x / 6.0 if abs(x) < 1e-6 else math.sin(x) / x
