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


def _sym_sqrt(A: np.ndarray) -> np.ndarray:
    """Symmetric square root of a symmetric positive semi-definite matrix (eigenvalues clipped at 0)."""
    w, U = np.linalg.eigh(0.5 * (A + A.T))
    return (U * np.sqrt(np.clip(w, 0.0, None))) @ U.T


def damping_from_ratio(inertia: np.ndarray, stiffness: np.ndarray, ratio) -> np.ndarray:
    """Damping D (N·s/m or N·m·s/rad) that gives every mode of M ë + D ė + K e = 0 the ratio ζ.

    Double diagonalisation (Albu-Schäffer, Ott, Frese, Hirzinger, "Cartesian impedance control of
    redundant robots: recent results with the DLR-light-weight-arms", ICRA 2003, damping design):

        D = 2 ζ M^½ (M^-½ K M^-½)^½ M^½        (symmetric square roots)

    i.e. with the generalised eigenvectors K φ_i = ω_i² M φ_i, Φᵀ M Φ = I, the modal damping
    Φᵀ D Φ = diag(2 ζ ω_i). M is the inertia of the closed loop the damping acts in: the target
    inertia where inverse dynamics shapes it (joint/Cartesian impedance here), the arm's own
    Λ(q) or M(q) where it does not. For diagonal M and K it is D_ii = 2 ζ_i √(K_ii M_ii)
    (Roveda V-A); the earlier diagonal-only formula gave, for a full K, modal ratios far from the
    request (benchmarks/damping_design.py). ``ratio`` is a scalar, or one value per axis when M
    and K are both diagonal (then axes are modes); a per-axis ratio with coupled M or K is
    refused, because the modes are not the axes.
    """
    M = np.asarray(inertia, dtype=float)
    K = np.asarray(stiffness, dtype=float)
    n = len(M)
    ratio = np.broadcast_to(np.asarray(ratio, dtype=float), (n,))
    if not np.all(np.isfinite(ratio)) or np.any(ratio < 0):
        raise InvalidGains(f"controller.params.damping_ratio: must be finite and >= 0, got {ratio.tolist()}")
    diagonal = not (np.any(M - np.diag(np.diag(M))) or np.any(K - np.diag(np.diag(K))))
    if diagonal:
        return np.diag(2.0 * ratio * np.sqrt(np.clip(np.diag(K), 0.0, None) * np.diag(M)))
    if np.ptp(ratio) > 0:
        raise InvalidGains(
            "controller.params.damping_ratio: one value per axis needs diagonal inertia and stiffness "
            f"(the modes of a coupled M, K are not the axes); give one ratio, got {ratio.tolist()}"
        )
    M_half = _sym_sqrt(M)
    M_half_inv = np.linalg.inv(M_half)
    D = 2.0 * ratio[0] * M_half @ _sym_sqrt(M_half_inv @ K @ M_half_inv) @ M_half
    return 0.5 * (D + D.T)


def modal_damping_ratios(inertia: np.ndarray, stiffness: np.ndarray, damping: np.ndarray) -> np.ndarray:
    """ζ_i of M ë + D ė + K e = 0 along the generalised eigenvectors of (K, M): (Φᵀ D Φ)_ii / (2 ω_i).

    Sorted by ω_i ascending. Meaningful as "the" modal ratios when Φᵀ D Φ is diagonal
    (proportional damping, as :func:`damping_from_ratio` designs it).
    """
    from scipy.linalg import eigh

    w2, Phi = eigh(np.asarray(stiffness, dtype=float), np.asarray(inertia, dtype=float))
    Dm = Phi.T @ np.asarray(damping, dtype=float) @ Phi
    return np.diag(Dm) / (2.0 * np.sqrt(np.clip(w2, 1e-300, None)))


def impedance_matrices(inertia, stiffness, damping, damping_ratio, n: int, *, stiffness_may_be_zero: bool = False):
    """(M, K, D), each (n, n), from controller params: D given, or from the ratio (double diagonalisation).

    M must be SPD; K SPD (or PSD with ``stiffness_may_be_zero``); D PSD.
    """
    M = gain_matrix(inertia, n, "controller.params.inertia")
    K = gain_matrix(stiffness, n, "controller.params.stiffness", allow_zero=stiffness_may_be_zero)
    if damping is None:
        D = damping_from_ratio(M, K, damping_ratio)
    else:
        D = gain_matrix(damping, n, "controller.params.damping", allow_zero=True)
    return M, K, D
