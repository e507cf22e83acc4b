"""Gain matrices from user input: scalars, diagonals or full symmetric positive-definite matrices."""

from __future__ import annotations

import numpy as np

from ..exceptions import InvalidGains


def gain_matrix(value, n: int, label: str, *, allow_zero: bool = False) -> np.ndarray:
    """(n, n) matrix from a scalar, n diagonal values, or an (n, n) matrix.

    Must be symmetric positive definite (positive semi-definite with ``allow_zero``);
    raises :class:`InvalidGains` naming ``label``, the expected forms and what was got.
    """
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        mat = float(arr) * np.eye(n)
    elif arr.shape == (n,):
        mat = np.diag(arr)
    elif arr.shape == (n, n):
        mat = arr.copy()
    else:
        raise InvalidGains(
            f"{label}: expected a scalar, {n} diagonal values or a {n}x{n} matrix, got shape {arr.shape}"
        )
    if not np.all(np.isfinite(mat)):
        raise InvalidGains(f"{label}: values must be finite, got {arr.tolist()}")
    if not np.allclose(mat, mat.T, rtol=1e-9, atol=1e-12):
        raise InvalidGains(f"{label}: matrix must be symmetric, got {mat.tolist()}")
    eig = np.linalg.eigvalsh(mat)
    if allow_zero:
        if eig.min() < -1e-12 * max(1.0, abs(eig).max()):
            raise InvalidGains(
                f"{label}: must be positive semi-definite, smallest eigenvalue {eig.min():.6g}"
            )
    elif not eig.min() > 0:
        raise InvalidGains(
            f"{label}: must be symmetric positive definite, smallest eigenvalue {eig.min():.6g}"
        )
    return mat


def damping_from_ratio(inertia: np.ndarray, stiffness: np.ndarray, ratio) -> np.ndarray:
    """D_ii = 2 ξ_i √(K_ii M_ii) (Roveda section V-A), for diagonal M and K; N·s/m or N·m·s/rad."""
    ratio = np.broadcast_to(np.asarray(ratio, dtype=float), (len(inertia),))
    if not np.all(np.isfinite(ratio)) or np.any(ratio < 0):
        raise InvalidGains(f"controller.params.damping_ratio: must be finite and >= 0, got {ratio.tolist()}")
    return np.diag(2.0 * ratio * np.sqrt(np.diag(stiffness) * np.diag(inertia)))


def impedance_matrices(inertia, stiffness, damping, damping_ratio, n: int, *, stiffness_may_be_zero: bool = False):
    """(M, K, D), each (n, n), from controller params: D given, or from the ratio (Roveda V-A).

    M must be SPD; K SPD (or PSD with ``stiffness_may_be_zero``); D PSD.
    """
    M = gain_matrix(inertia, n, "controller.params.inertia")
    K = gain_matrix(stiffness, n, "controller.params.stiffness", allow_zero=stiffness_may_be_zero)
    if damping is None:
        D = damping_from_ratio(M, K, damping_ratio)
    else:
        D = gain_matrix(damping, n, "controller.params.damping", allow_zero=True)
    return M, K, D
