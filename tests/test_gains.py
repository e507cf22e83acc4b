"""Damping from a ratio by double diagonalisation: the closed loop's modal ratios are the request."""

from __future__ import annotations

import numpy as np
import pytest

from impctl.controllers.gains import damping_from_ratio, impedance_matrices, modal_damping_ratios
from impctl.exceptions import InvalidGains


def _spd(rng, n, lo, hi):
    Q = np.linalg.qr(rng.normal(size=(n, n)))[0]
    return Q @ np.diag(rng.uniform(lo, hi, n)) @ Q.T


def _pole_ratios(M, K, D):
    """ζ_i = −Re λ / |λ| of the poles of M ë + D ė + K e = 0 (one per under-damped pair)."""
    n = len(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
    lam = np.linalg.eigvals(A)
    up = lam[lam.imag > 0]
    return -up.real / np.abs(up)


@pytest.mark.parametrize("n, zeta", [(2, 0.3), (3, 0.7), (6, 0.5)])
def test_full_inertia_and_stiffness_get_the_requested_modal_ratio(n, zeta):
    rng = np.random.default_rng(n)
    M = _spd(rng, n, 0.5, 5.0)          # a full inertia (Λ(q)-like, kg)
    K = _spd(rng, n, 50.0, 3000.0)      # a full stiffness (N/m), not aligned with M
    D = damping_from_ratio(M, K, zeta)
    np.testing.assert_allclose(D, D.T, atol=1e-12)
    poles = _pole_ratios(M, K, D)
    assert len(poles) == n
    np.testing.assert_allclose(poles, zeta, atol=1e-9)
    np.testing.assert_allclose(modal_damping_ratios(M, K, D), zeta, atol=1e-9)


def test_critical_damping_of_a_full_stiffness_is_critical_in_every_mode():
    # the case: a full K with ζ = 1 came out as 3.16 and 0.73 along the principal directions
    rot = np.array([[np.cos(0.6), -np.sin(0.6)], [np.sin(0.6), np.cos(0.6)]])
    K = rot @ np.diag([1000.0, 100.0]) @ rot.T
    M = np.array([[2.0, 0.4], [0.4, 1.0]])
    D = damping_from_ratio(M, K, 1.0)
    np.testing.assert_allclose(modal_damping_ratios(M, K, D), 1.0, atol=1e-9)
    # critically damped: D² = 4 K in the mass-normalised coordinates, no oscillating pole
    Mh = np.linalg.cholesky(M)
    Dt = np.linalg.solve(Mh, np.linalg.solve(Mh, D).T)
    Kt = np.linalg.solve(Mh, np.linalg.solve(Mh, K).T)
    np.testing.assert_allclose(Dt @ Dt, 4.0 * Kt, rtol=1e-9, atol=1e-6)


def test_diagonal_matrices_keep_roveda_per_axis_rule():
    M, K = np.diag([5.0, 5.0, 1.0]), np.diag([5000.0, 2000.0, 250.0])
    D = damping_from_ratio(M, K, [0.7, 1.0, 0.5])
    np.testing.assert_allclose(np.diag(D), [2 * 0.7 * np.sqrt(25000.0), 2 * np.sqrt(10000.0), 2 * 0.5 * np.sqrt(250.0)])
    assert not np.any(D - np.diag(np.diag(D)))


def test_per_axis_ratio_with_coupled_matrices_is_refused():
    K = np.array([[1000.0, 300.0], [300.0, 200.0]])
    with pytest.raises(InvalidGains, match="one value per axis needs diagonal inertia and stiffness"):
        damping_from_ratio(np.eye(2), K, [0.7, 1.0])
    with pytest.raises(InvalidGains, match="damping_ratio: must be finite and >= 0"):
        damping_from_ratio(np.eye(2), K, -0.1)


def test_impedance_matrices_use_the_design_for_controller_params():
    K = [[1000.0, 300.0, 0.0], [300.0, 200.0, 50.0], [0.0, 50.0, 400.0]]
    M, K, D = impedance_matrices([[2.0, 0.3, 0.0], [0.3, 1.0, 0.0], [0.0, 0.0, 1.5]], K, None, 0.6, 3)
    np.testing.assert_allclose(_pole_ratios(M, K, D), 0.6, atol=1e-9)
    # PSD stiffness (a free axis): the free mode gets no damping, the others the request
    M, K, D = impedance_matrices(1.0, [[100.0, 100.0], [100.0, 100.0]], None, 0.7, 2, stiffness_may_be_zero=True)
    w, U = np.linalg.eigh(K)
    np.testing.assert_allclose(U[:, 0] @ D @ U[:, 0], 0.0, atol=1e-9)
    np.testing.assert_allclose(U[:, 1] @ D @ U[:, 1], 2 * 0.7 * np.sqrt(w[1]), rtol=1e-9)
