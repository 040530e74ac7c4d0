"""Arc-length map s(lam) of a periodic parameterization, as an exact Fourier series.

The speed g(lam) = |c'(lam)| of a smooth closed curve is smooth and periodic, so its Fourier coefficients
decay geometrically; integrating the truncated series term by term gives s(lam) to machine precision.
The paper needs unit-speed curves (eta1 is arc length, Section VI) but does not give this map.
Evaluated every control period, the series is tabulated once on a fine grid with its exact derivative g
and read back by cubic Hermite interpolation (error below 1e-13 m, checked in the tests).

A curve that is only finitely smooth (a spline: its speed's series decays algebraically, not geometrically)
is tabulated instead by 8-point Gauss-Legendre quadrature on each interval of the grid; read back the same
way.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..errors import ConfigError


class ArcLengthMap:
    """s(lam) = a0 lam + sum_k (a_k sin(k lam) + b_k (1 - cos(k lam))) / k, with L = 2 pi a0."""

    def __init__(
        self, speed: Callable[[float], float], samples: int = 512, tol: float = 1e-15, table: int = 4096
    ) -> None:
        lam = 2.0 * math.pi * np.arange(samples) / samples
        g = np.array([speed(x) for x in lam])
        if not np.all(np.isfinite(g)) or np.min(g) <= 0.0:
            raise ConfigError("curve", "the parameterization is not regular (|c'(lam)| must stay > 0)")
        coef = np.fft.rfft(g) / samples
        a0 = float(coef[0].real)
        a = 2.0 * coef[1:].real
        b = -2.0 * coef[1:].imag
        mag = np.hypot(a, b)
        keep = int(np.max(np.nonzero(mag > tol * a0)[0], initial=-1)) + 1
        self.series = keep < samples // 2 - 1  # else: only finitely smooth, quadrature below
        keep = min(keep, samples // 2 - 1)
        k = np.arange(1, keep + 1, dtype=float)
        self._a0 = a0
        self._k = 1j * k
        # a_k sin(k lam) - b_k cos(k lam) = Im((a_k - i b_k) e^{i k lam})
        self._c = (a[:keep] - 1j * b[:keep]) / k
        self._bsum = float(np.sum(b[:keep] / k))
        self._speed = speed
        self._h = 2.0 * math.pi / table
        nodes = self._h * np.arange(table + 1)
        if self.series:
            self.length = 2.0 * math.pi * a0
            self._s = [self.exact(float(x)) for x in nodes]
        else:
            self._s = _quadrature_table(speed, self._h, table)
            self.length = self._s[-1]
        self._m = [speed(float(x)) * self._h for x in nodes]
        self._n = table

    def exact(self, lam: float) -> float:
        """Arc length from lam = 0 to lam (not wrapped) [m], from the series (or by quadrature from the
        table's node below lam, for a finitely smooth curve)."""
        if self.series:
            return self._a0 * lam + (self._c @ np.exp(lam * self._k)).imag + self._bsum
        turns = math.floor(lam / (2.0 * math.pi))
        x = lam - turns * 2.0 * math.pi
        i = min(int(x / self._h), self._n - 1)
        return self._s[i] + _gauss(self._speed, i * self._h, x) + turns * self.length

    def __call__(self, lam: float) -> float:
        """Arc length from lam = 0 to lam (not wrapped) [m], from the table."""
        turns = math.floor(lam / (2.0 * math.pi))
        x = (lam - turns * 2.0 * math.pi) / self._h
        i = min(int(x), self._n - 1)
        t = x - i
        s0, s1, m0, m1 = self._s[i], self._s[i + 1], self._m[i], self._m[i + 1]
        ds = s1 - s0
        return s0 + t * (m0 + t * (3.0 * ds - 2.0 * m0 - m1 + t * (m0 + m1 - 2.0 * ds))) + turns * self.length

    def inverse(self, s: float, tol: float = 1e-14, max_iter: int = 50) -> float:
        """The parameter lam in [0, 2 pi) with s(lam) = s mod L (Newton on the monotone map)."""
        s = s % self.length
        lam = 2.0 * math.pi * s / self.length
        for _ in range(max_iter):
            step = (self(lam) - s) / self._speed(lam)
            lam -= step
            if abs(step) < tol:
                return lam % (2.0 * math.pi)
        raise ArithmeticError(f"arc-length inversion did not converge for s = {s}")


_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)


def _gauss(speed: Callable[[float], float], a: float, b: float) -> float:
    """int_a^b speed by 8-point Gauss-Legendre."""
    half, mid = 0.5 * (b - a), 0.5 * (b + a)
    return half * sum(w * speed(mid + half * x) for x, w in zip(_GL_X.tolist(), _GL_W.tolist(), strict=True))


def _quadrature_table(speed: Callable[[float], float], h: float, n: int) -> list[float]:
    out = [0.0]
    for i in range(n):
        out.append(out[-1] + _gauss(speed, i * h, (i + 1) * h))
    return out
