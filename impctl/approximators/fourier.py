"""Truncated Fourier series in time: the basis of function approximation (FAT) designs.

A time-varying unknown w(t) (a scalar entry of D_x, C_x, g_x, h or f in Huang & Chien
eq. (26)) is written w(t) = Wᵀ z(t) + ε(t) with

    z(t) = [1, cos ω₀t, sin ω₀t, cos 2ω₀t, sin 2ω₀t, …, cos Nω₀t, sin Nω₀t]ᵀ ∈ ℝ^β,  β = 2N + 1,

ω₀ = 2π / T. On a periodic task of period T every signal of the converged closed loop is
T-periodic, so its Fourier series in t converges to it and ε → 0 as N grows (for a smooth
signal, faster than any power of 1/N); for aperiodic tasks T is a window longer than
the task and ε stays finite (the robust update laws keep the weights bounded then).
"""

from __future__ import annotations

import math

import numpy as np

from ..exceptions import ImpctlError


class FourierBasis:
    """z(t) ∈ ℝ^β, β = 2N + 1 (see the module docstring).

    Args:
        period_s: T (s), > 0.
        n_harmonics: N ≥ 0.
    """

    def __init__(self, period_s: float, n_harmonics: int):
        if not (isinstance(period_s, (int, float)) and math.isfinite(period_s) and period_s > 0):
            raise ImpctlError(f"FourierBasis: period_s must be a finite number > 0 s, got {period_s!r}")
        if isinstance(n_harmonics, bool) or not isinstance(n_harmonics, int) or n_harmonics < 0:
            raise ImpctlError(f"FourierBasis: n_harmonics must be an integer >= 0, got {n_harmonics!r}")
        self.period_s = float(period_s)
        self.n_harmonics = n_harmonics
        self.size = 2 * n_harmonics + 1
        self._w = 2.0 * math.pi / self.period_s * np.arange(1, n_harmonics + 1)
        self._z = np.empty(self.size)
        self._z[0] = 1.0

    def __call__(self, t: float) -> np.ndarray:
        """z(t), shape (β,). The returned array is reused by the next call: copy it to keep it."""
        wt = self._w * t
        z = self._z
        z[1::2] = np.cos(wt)
        z[2::2] = np.sin(wt)
        return z

    def many(self, t: np.ndarray) -> np.ndarray:
        """z at each time of ``t`` (N,), shape (N, β)."""
        t = np.asarray(t, dtype=float)
        out = np.empty((t.size, self.size))
        out[:, 0] = 1.0
        wt = np.outer(t, self._w)
        out[:, 1::2] = np.cos(wt)
        out[:, 2::2] = np.sin(wt)
        return out

    def fit(self, t: np.ndarray, values: np.ndarray) -> np.ndarray:
        """Least-squares weights W (β, ...) of samples ``values`` (N, ...) at times t (N,)."""
        Z = self.many(t)
        vals = np.asarray(values, dtype=float)
        W, *_ = np.linalg.lstsq(Z, vals.reshape(len(Z), -1), rcond=None)
        return W.reshape((self.size, *vals.shape[1:]))
