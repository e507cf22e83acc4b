"""Damping from a ratio for full stiffness and inertia matrices: achieved vs requested modal ζ.

Compares the diagonal-only rule D_ii = 2ζ√(K_ii M_ii) (impctl before issue #16) with the double
diagonalisation D = 2ζ M^½(M^-½ K M^-½)^½ M^½ (Albu-Schäffer et al. 2003) now used by
``controllers.gains.damping_from_ratio``. The achieved ratios are read off the closed-loop poles of
M ë + D ė + K e = 0 (ζ_i = −Re λ_i / |λ_i| for the under-damped pairs) and, for every case, from the
modal matrix Φᵀ D Φ (generalised eigenvectors of (K, M)); the largest off-diagonal |Φᵀ D Φ|_ij
relative to its diagonal says whether the damping is proportional (modes stay uncoupled).

    .venv/bin/python benchmarks/damping_design.py
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import eigh

from impctl.controllers.gains import damping_from_ratio, modal_damping_ratios
from impctl.dynamics import RobotDynamics
from impctl.model import load_robot


def diagonal_only(M, K, zeta):
    return np.diag(2.0 * zeta * np.sqrt(np.diag(K) * np.diag(M)))


def pole_ratios(M, K, D):
    n = len(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
    lam = np.linalg.eigvals(A)
    under = lam[lam.imag > 1e-9]
    return np.sort(-under.real / np.abs(under))


def coupling(M, K, D):
    _, Phi = eigh(K, M)
    Dm = Phi.T @ D @ Phi
    off = Dm - np.diag(np.diag(Dm))
    return float(np.abs(off).max() / np.abs(np.diag(Dm)).max())


def row(label, M, K, zeta):
    print(f"\n{label}: requested ζ = {zeta}")
    print(f"  {'rule':28s} {'modal ζ (Φᵀ D Φ)':34s} {'pole ζ (under-damped)':30s} coupling")
    for name, D in (("diagonal-only (before)", diagonal_only(M, K, zeta)),
                    ("double diagonalisation (now)", damping_from_ratio(M, K, zeta))):
        zm = modal_damping_ratios(M, K, D)
        zp = pole_ratios(M, K, D)
        print(f"  {name:28s} {np.array2string(zm, precision=3):34s} "
              f"{np.array2string(zp, precision=3) if zp.size else '(none: all real)':30s} {coupling(M, K, D):.2e}")


def main():
    rot = np.array([[np.cos(0.6), -np.sin(0.6)], [np.sin(0.6), np.cos(0.6)]])
    K2 = rot @ np.diag([1000.0, 100.0]) @ rot.T
    row("2-D, M = I kg, K = R(0.6 rad) diag(1000, 100) Rᵀ N/m", np.eye(2), K2, 1.0)
    row("2-D, same K", np.eye(2), K2, 0.7)
    # UR10 task inertia at home (the closed-loop inertia when the controller does not shape it)
    ur10 = load_robot("ur10")
    dyn = RobotDynamics(ur10)
    q = ur10.q_home + np.array([0.0, -0.3, 0.5, 0.0, 0.4, 0.0])
    M = dyn.mass_matrix(q)
    J = dyn.frame_jacobian(q, "tool0")[:3]
    Lam = np.linalg.inv(J @ np.linalg.solve(M, J.T))
    R3 = np.linalg.qr(np.random.default_rng(0).normal(size=(3, 3)))[0]
    K3 = R3 @ np.diag([3000.0, 800.0, 200.0]) @ R3.T
    row("UR10 translational Λ(q) (kg), K full 3x3 (3000, 800, 200 N/m, rotated)", Lam, K3, 1.0)
    row("UR10 joint M(q) (kg·m²), K = 200 N·m/rad·I + a rank-one coupling", M,
        200.0 * np.eye(6) + 150.0 * np.outer(np.ones(6), np.ones(6)) / 6, 0.7)


if __name__ == "__main__":
    main()
