"""Least-squares identification: OLS, WLS, the exponential friction model by nonlinear least
squares, a physically consistent fit and Roveda's masses + centres-of-mass fit.

Model (see :mod:`impctl.identification.regressor`): τ = W(q, q̇, q̈) π = W_b(q, q̇, q̈) β.

Linear solutions (``method="ols"`` / ``"wls"``)
    β̂ = argmin Σ_j w_j ‖τ_j − W_b,j β‖², solved on the normal equations of the column-scaled
    base regressor (Cholesky, plus one step of iterative refinement on the full residual, which
    brings the accuracy to that of a QR solution while needing only the P×P Gram matrices of the
    data). OLS: w_j = 1. WLS (Gautier's two-step weighting): w_j = 1/σ̂_j², σ̂_j² the residual
    variance of joint j after OLS. Covariance: OLS σ̂² (W_bᵀW_b)⁻¹ with the pooled σ̂²;
    WLS (W_bᵀ Σ⁻¹ W_b)⁻¹. Standard errors are the square roots of the diagonal.

Exponential friction (``friction="exponential"``), Roveda eq. (25)
    h_f,j = η1 q̇ + sign(q̇)(η3 + (η2 − η3) e^{−η4 |q̇|}) (the Stribeck reading of
    :class:`impctl.friction.Exponential`) is not linear in η4; after a viscous + Coulomb linear fit
    for the start (η1 = viscous, η3 = Coulomb, η2 = 1.5 Coulomb, η4 from a log-spaced grid scan
    solved by linear least squares at each grid value), ``scipy.optimize.least_squares`` ('trf',
    analytic Jacobian, η ≥ 0) refines [β; η] on the full (weighted) residual.

Physically consistent fit (``method="physically_consistent"``)
    Every body's 10 parameters come from a log-Cholesky factor (Rucker & Wensing, 2022): the
    pseudo-inertia J = [[Σ, h], [hᵀ, m]] (Σ = ½tr(I)·1 − I about the joint-frame origin, h = m c)
    is J = U Uᵀ with U = e^α [[e^{d1}, s12, s13, t1], [0, e^{d2}, s23, t2], [0, 0, e^{d3}, t3],
    [0, 0, 0, 1]], so m > 0 and J ≻ 0 (which implies I ≻ 0 and the triangle inequalities) for any
    θ = (α, d1, d2, d3, s12, s23, s13, t1, t2, t3) ∈ R¹⁰. Armature and viscous/Coulomb ≥ 0 by
    bounds. Cost: the same weighted data misfit (evaluated on the r × r reduced system
    ‖L_sᵀ x_s − z_s‖², exactly equal to the full misfit up to a constant), plus a small Tikhonov
    term λ Σ_k c_k² (θ_k − θ_prior,k)² towards the prior (the nominal model, moved 1 % inside the
    consistent set) IN THE FIT'S OWN COORDINATES, so that the directions the data cannot see
    are fixed and no body drifts to the boundary of consistency (which is at infinite
    log-Cholesky distance); c_k = ‖∂(data residual)/∂θ_k‖ at the start, λ = ``regularization``.
    Start: the standard vector closest to the prior that reproduces the WLS base parameters,
    moved inside the consistent set body by body. ``least_squares`` ('trf', ftol 1e-4) stops after
    2000 evaluations at most; ``extra['optimizer']`` says whether it converged (a warning if not).

Masses + centres of mass (``method="roveda_mass_com"``), Roveda eq. (28)
    The paper's procedure: nonlinear least squares (lsqnonlin in the paper, ``least_squares`` here)
    on the link masses and centres of mass with the rotational inertias about the CoMs held at the
    CAD values (Table II), plus viscous + Coulomb friction: 4 × 6 + 2 × 6 = 36 unknowns on the UR10.
    π_b(m, c) = [m, m c, I_C + m (cᵀc·1 − c cᵀ)]. Same reduced cost and prior term as above.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np
import scipy.linalg as sla
from scipy.optimize import least_squares

from ..exceptions import IdentificationError
from ..friction import Exponential
from ..model import RobotModel
from .data import IdentificationData, concatenate
from .regressor import BaseStructure, RegressorLayout, base_structure, build_regressor, check_robot
from .result import IdentificationResult, linear_friction_values

__all__ = [
    "identify",
    "LinearProblem",
    "pseudo_inertia",
    "is_physically_consistent",
    "log_cholesky_to_parameters",
    "parameters_to_log_cholesky",
    "METHODS",
    "FRICTION_CHOICES",
]

METHODS = ("ols", "wls", "physically_consistent", "roveda_mass_com")
ILL_CONDITIONED_EIG_RATIO = 1e-12
"""Scaled Gram eigenvalue ratio (smallest / largest) below which the data are ill-conditioned
(condition number of the scaled regressor above 1e6) and the linear fit is regularised."""
RIDGE_EIG_RATIO = 1e-8
"""λ of the fallback ridge fit, relative to the largest scaled Gram eigenvalue (the regularised
system's condition number is at most 1e4 in the regressor's scale)."""
FRICTION_CHOICES = ("none", "viscous_coulomb", "exponential")


# --------------------------------------------------------------------------------------------------
# the linear problem


class LinearProblem:
    """Regressor, torques and per-joint Gram matrices of one data set on one base structure.

    W (N, n, P); y (N, n); G_j = W_jᵀ W_j (n, P, P); b_j = W_jᵀ y_j (n, P).
    """

    def __init__(self, robot: RobotModel, structure: BaseStructure, data: IdentificationData):
        n = check_robot(robot)
        if data.n_joints != n:
            raise IdentificationError(f"data have {data.n_joints} joints, robot {robot.name!r} has {n}")
        self.robot = robot
        self.structure = structure
        self.data = data
        self.W = build_regressor(robot, structure.layout, data.q, data.v, data.a)
        self.y = data.tau
        self.n = n
        self.N = data.n_samples
        P = self.W.shape[2]
        self.G = np.empty((n, P, P))
        self.b = np.empty((n, P))
        for j in range(n):
            Wj = self.W[:, j, :]
            self.G[j] = Wj.T @ Wj
            self.b[j] = Wj.T @ self.y[:, j]
        self.ind = structure.independent

    def full(self, beta: np.ndarray) -> np.ndarray:
        x = np.zeros(self.W.shape[2])
        x[self.ind] = beta
        return x

    def residuals(self, beta: np.ndarray) -> np.ndarray:
        """τ − W_b β, (N, n)."""
        return self.y - self.W @ self.full(beta)

    def weighted_gram(self, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ind = self.ind
        G = np.tensordot(weights, self.G, axes=1)[np.ix_(ind, ind)]
        b = (weights @ self.b)[ind]
        return G, b

    def solve(self, weights: np.ndarray, prior_beta: np.ndarray | None = None) -> tuple[np.ndarray, dict]:
        """Weighted LS solution β (r,) and diagnostics (scaled Cholesky factor, conditioning).

        Ill-conditioned data (an unexcited column, or scaled eigenvalues below
        :data:`ILL_CONDITIONED_EIG_RATIO` of the largest: too short or too poor an excitation) fall
        back to a ridge fit towards ``prior_beta`` (zero if None) on the column-scaled system,
        (G_s + λ1) x_s = D b + λ x_prior,s with λ = :data:`RIDGE_EIG_RATIO` × the largest
        eigenvalue; the directions the data cannot see keep their prior values. ``info`` then holds
        ``regularized: True``, ``ridge`` (λ) and ``unidentifiable`` (the base parameters that carry
        the unexcited directions).
        """
        G, b = self.weighted_gram(weights)
        d = np.sqrt(np.diag(G))
        excited = d > 0.0
        d_safe = np.where(excited, d, 1.0)  # an unexcited column: unit scale, held by the ridge
        D = 1.0 / d_safe
        Gs = G * D[:, None] * D[None, :]
        ev, evec = np.linalg.eigh(Gs)
        top = max(float(ev[-1]), 1e-300)
        ridge = 0.0
        unidentifiable: list[str] = []
        if not np.all(excited) or ev[0] <= ILL_CONDITIONED_EIG_RATIO * top:
            ridge = RIDGE_EIG_RATIO * top
            weak = np.flatnonzero(ev <= ILL_CONDITIONED_EIG_RATIO * top)
            involved = np.zeros(len(d), dtype=bool)
            for i in weak:
                v = np.abs(evec[:, i])
                involved |= v >= 0.3 * v.max()
            involved |= ~excited
            unidentifiable = [self.structure.names[i] for i in np.flatnonzero(involved)]
        A = Gs + ridge * np.eye(len(d))
        cho = sla.cho_factor(A, lower=True)
        xp = np.zeros(len(d)) if prior_beta is None else np.asarray(prior_beta, float) / D
        xs = sla.cho_solve(cho, D * b + ridge * xp)
        beta = D * xs
        # one step of iterative refinement on the full residual
        r = self.residuals(beta)
        g = np.zeros(self.W.shape[2])
        for j in range(self.n):
            g += weights[j] * (self.W[:, j, :].T @ r[:, j])
        if ridge > 0.0:
            g[self.ind] -= ridge * (beta / D - xp) / D  # the gradient of the ridge term too
        beta = beta + D * sla.cho_solve(cho, D * g[self.ind])
        evG = np.linalg.eigvalsh(G)
        info = {
            "cho": cho,
            "D": D,
            "Gs": Gs,
            "G": G,
            "b": b,
            "cond": float(np.sqrt(evG[-1] / evG[0])) if evG[0] > 0 else float("inf"),
            "cond_scaled": float(np.sqrt(ev[-1] / ev[0])) if ev[0] > 0 else float("inf"),
            "regularized": ridge > 0.0,
            "ridge": ridge,
            "unidentifiable": unidentifiable,
        }
        return beta, info

    def covariance(self, info: dict, scale: float = 1.0) -> np.ndarray:
        """scale × G_w⁻¹ from the scaled Cholesky factor."""
        D = info["D"]
        inv_s = sla.cho_solve(info["cho"], np.eye(D.size))
        return scale * inv_s * D[:, None] * D[None, :]

    def rms_per_joint(self, beta: np.ndarray, extra: np.ndarray | None = None) -> np.ndarray:
        r = self.residuals(beta)
        if extra is not None:
            r = r - extra
        return np.sqrt(np.mean(r**2, axis=0))


def _joint_sigma(rms: np.ndarray, y: np.ndarray, dof_per_joint: float, N: int) -> np.ndarray:
    """σ̂_j from residual RMS with a floor (noise-free data would give zero weights' inverse)."""
    var = rms**2 * N / max(N - dof_per_joint, 1.0)
    floor = (1e-12 * np.sqrt(np.mean(y**2, axis=0))) ** 2 + 1e-300
    return np.sqrt(np.maximum(var, floor))


def _linear(
    problem: LinearProblem, method: str, prior_beta: np.ndarray | None = None
) -> tuple[np.ndarray, dict, np.ndarray, np.ndarray | None]:
    n, N = problem.n, problem.N
    r = problem.structure.rank
    ones = np.ones(n)
    beta, info = problem.solve(ones, prior_beta)
    rms = problem.rms_per_joint(beta)
    if method == "wls":
        sigma = _joint_sigma(rms, problem.y, r / n, N)
        weights = 1.0 / sigma**2
        beta, info = problem.solve(weights, prior_beta)
        rms = problem.rms_per_joint(beta)
        cov = problem.covariance(info)
        return beta, info, cov, weights
    dof = max(N * n - r, 1)
    s2 = float(np.sum(rms**2) * N / dof)
    cov = problem.covariance(info, s2)
    return beta, info, cov, None


# --------------------------------------------------------------------------------------------------
# log-Cholesky parametrisation


def pseudo_inertia(pi10: np.ndarray) -> np.ndarray:
    """4×4 pseudo-inertia J = [[Σ, h], [hᵀ, m]] of one body's 10 parameters (Pinocchio order)."""
    m, hx, hy, hz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz = np.asarray(pi10, float)
    I = np.array([[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]])
    J = np.zeros((4, 4))
    J[:3, :3] = 0.5 * np.trace(I) * np.eye(3) - I
    J[:3, 3] = J[3, :3] = (hx, hy, hz)
    J[3, 3] = m
    return J


def _pi_from_J(J: np.ndarray) -> np.ndarray:
    S = J[:3, :3]
    I = np.trace(S) * np.eye(3) - S
    return np.array([J[3, 3], J[0, 3], J[1, 3], J[2, 3], I[0, 0], I[0, 1], I[1, 1], I[0, 2], I[1, 2], I[2, 2]])


def is_physically_consistent(pi10: np.ndarray, tol: float = 0.0) -> bool:
    """m > 0 and the pseudo-inertia positive definite (min eigenvalue > tol)."""
    J = pseudo_inertia(pi10)
    return bool(J[3, 3] > 0 and np.linalg.eigvalsh(J)[0] > tol)


_U_INDEX = ((0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3))  # s12, s23, s13, t1, t2, t3


def _U(theta: np.ndarray) -> np.ndarray:
    a, d1, d2, d3, s12, s23, s13, t1, t2, t3 = theta
    U = np.array(
        [
            [np.exp(d1), s12, s13, t1],
            [0.0, np.exp(d2), s23, t2],
            [0.0, 0.0, np.exp(d3), t3],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )
    return np.exp(a) * U


def log_cholesky_to_parameters(theta: np.ndarray, with_jacobian: bool = False):
    """π10 of θ (10,) (see the module docstring); optionally ∂π/∂θ (10, 10)."""
    theta = np.asarray(theta, float)
    U = _U(theta)
    J = U @ U.T
    pi = _pi_from_J(J)
    if not with_jacobian:
        return pi
    ea = np.exp(theta[0])
    jac = np.empty((10, 10))
    dUs = [U]
    for i in range(3):
        dU = np.zeros((4, 4))
        dU[i, i] = ea * np.exp(theta[1 + i])
        dUs.append(dU)
    for r, c in _U_INDEX:
        dU = np.zeros((4, 4))
        dU[r, c] = ea
        dUs.append(dU)
    for k, dU in enumerate(dUs):
        dJ = dU @ U.T
        jac[:, k] = _pi_from_J(dJ + dJ.T)
    return pi, jac


def parameters_to_log_cholesky(pi10: np.ndarray, margin: float = 1e-6) -> np.ndarray:
    """θ of a physically consistent π10; a body on or outside the boundary (J not ≻ 0) is first
    moved inside by adding (margin·s − λ_min)·1 to its pseudo-inertia, s = max(tr J, max |λ|)
    (the spectral scale: an inconsistent body can have tr J ≤ 0 with large eigenvalues, and a
    floor relative to tr J alone then leaves J numerically indefinite)."""
    J = pseudo_inertia(pi10)
    if not np.all(np.isfinite(J)):
        raise IdentificationError(f"non-finite inertial parameters {np.asarray(pi10).tolist()}")
    lam = np.linalg.eigvalsh(J)
    floor = margin * max(float(np.trace(J)), float(np.abs(lam).max()), 1e-12)
    if lam[0] < floor:
        J = J + (floor - lam[0]) * np.eye(4)
    E = np.eye(4)[::-1]
    L = np.linalg.cholesky(E @ J @ E)
    U = E @ L @ E  # upper triangular, U Uᵀ = J
    ea = U[3, 3]
    Un = U / ea
    theta = np.empty(10)
    theta[0] = np.log(ea)
    theta[1:4] = np.log(np.diag(Un)[:3])
    for k, (r, c) in enumerate(_U_INDEX):
        theta[4 + k] = Un[r, c]
    return theta


def _mass_com_to_parameters(x4: np.ndarray, Ic: np.ndarray, with_jacobian: bool = False):
    """π10 of a body with mass m, CoM c (x4 = [m, c]) and fixed rotational inertia I_C about the CoM."""
    m, c = x4[0], x4[1:4]
    S = (c @ c) * np.eye(3) - np.outer(c, c)
    I = Ic + m * S
    pi = np.array([m, m * c[0], m * c[1], m * c[2], I[0, 0], I[0, 1], I[1, 1], I[0, 2], I[1, 2], I[2, 2]])
    if not with_jacobian:
        return pi
    jac = np.zeros((10, 4))
    jac[:, 0] = [1.0, c[0], c[1], c[2], S[0, 0], S[0, 1], S[1, 1], S[0, 2], S[1, 2], S[2, 2]]
    for k in range(3):
        e = np.zeros(3)
        e[k] = 1.0
        dS = 2.0 * c[k] * np.eye(3) - (np.outer(e, c) + np.outer(c, e))
        dI = m * dS
        jac[:, 1 + k] = [
            0.0,
            m * e[0],
            m * e[1],
            m * e[2],
            dI[0, 0],
            dI[0, 1],
            dI[1, 1],
            dI[0, 2],
            dI[1, 2],
            dI[2, 2],
        ]
    return pi, jac


# --------------------------------------------------------------------------------------------------
# nonlinear fits on the reduced system


def _reduced(problem: LinearProblem, weights: np.ndarray):
    """(A, z, const): ‖A x − z‖² + const = Σ_j w_j ‖y_j − W_b,j x‖² (A = L_sᵀ diag(1/D))."""
    G, b = problem.weighted_gram(weights)
    d = np.sqrt(np.diag(G))
    d = np.where(d > 0.0, d, 1.0)
    D = 1.0 / d
    Gs = G * D[:, None] * D[None, :]
    # A_s = Λ^½ Vᵀ on the eigenvectors the data excite (G_s = V Λ Vᵀ): rank-deficient data (the
    # prior term of the fit then fixes the unseen directions) need no Cholesky factor
    ev, V = np.linalg.eigh(Gs)
    keep = ev > 1e-15 * max(float(ev[-1]), 1e-300)
    sq = np.sqrt(ev[keep])
    As = sq[:, None] * V[:, keep].T
    zs = (V[:, keep].T @ (D * b)) / sq
    A = As * d[None, :]
    return A, zs


def _prior_scale(problem: LinearProblem, weights: np.ndarray) -> np.ndarray:
    c = np.sqrt(np.maximum(np.diagonal(np.tensordot(weights, problem.G, axes=1)), 0.0))
    pos = c[c > 0]
    fill = float(np.median(pos)) if pos.size else 1.0
    return np.where(c > 0, c, fill)


def _log_cholesky_many(theta: np.ndarray, with_jacobian: bool):
    """Vectorised :func:`log_cholesky_to_parameters` for θ (n, 10): π (n, 10) [, ∂π/∂θ (n, 10, 10)]."""
    n = theta.shape[0]
    ea = np.exp(theta[:, 0])
    U = np.zeros((n, 4, 4))
    for i in range(3):
        U[:, i, i] = np.exp(theta[:, 1 + i])
    for k, (r, c) in enumerate(_U_INDEX):
        U[:, r, c] = theta[:, 4 + k]
    U[:, 3, 3] = 1.0
    U *= ea[:, None, None]
    J = U @ np.swapaxes(U, 1, 2)
    pi = _pi_from_J_many(J)
    if not with_jacobian:
        return pi, None
    dU = np.zeros((n, 10, 4, 4))
    dU[:, 0] = U
    for i in range(3):
        dU[:, 1 + i, i, i] = ea * np.exp(theta[:, 1 + i])
    for k, (r, c) in enumerate(_U_INDEX):
        dU[:, 4 + k, r, c] = ea
    dJ = dU @ np.swapaxes(U, 1, 2)[:, None]
    dJ = dJ + np.swapaxes(dJ, 2, 3)
    jac = np.swapaxes(_pi_from_J_many(dJ.reshape(n * 10, 4, 4)).reshape(n, 10, 10), 1, 2)
    return pi, jac


def _pi_from_J_many(J: np.ndarray) -> np.ndarray:
    tr = J[:, 0, 0] + J[:, 1, 1] + J[:, 2, 2]
    return np.stack(
        [
            J[:, 3, 3],
            J[:, 0, 3],
            J[:, 1, 3],
            J[:, 2, 3],
            tr - J[:, 0, 0],
            -J[:, 0, 1],
            tr - J[:, 1, 1],
            -J[:, 0, 2],
            -J[:, 1, 2],
            tr - J[:, 2, 2],
        ],
        axis=1,
    )


def _min_norm_start(K: np.ndarray, beta: np.ndarray, prior: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """π closest to the prior (in the metric diag(scale²)) with K π = β."""
    Ks = K / scale[None, :]
    delta, *_ = np.linalg.lstsq(Ks, beta - K @ prior, rcond=None)
    return prior + delta / scale


def _fit_structured(
    problem: LinearProblem,
    weights: np.ndarray,
    prior: np.ndarray,
    regularization: float,
    beta_start: np.ndarray,
    kind: str,
    Ic: np.ndarray | None = None,
    max_evaluations: int | None = None,
):
    """Physically consistent or masses+CoM fit. Returns (π (P,), β (r,), optimizer result)."""
    layout = problem.structure.layout
    K = problem.structure.K
    n = layout.n_joints
    P = layout.n_columns
    A, zs = _reduced(problem, weights)
    AK = A @ K  # (r, P): data residual = AK π − z
    cscale = _prior_scale(problem, weights)
    ni = layout.n_inertial
    per_body = 10 if kind == "physically_consistent" else 4
    nb = per_body * n

    # start: the standard vector closest to the prior that reproduces the linear solution
    # (then moved inside the feasible set body by body)
    start = _min_norm_start(K, beta_start, prior, cscale)
    x0_parts = []
    for j in range(n):
        pj = start[10 * j : 10 * j + 10]
        if kind == "physically_consistent":
            x0_parts.append(parameters_to_log_cholesky(pj))
        else:
            m = max(pj[0], 1e-3 * max(prior[10 * j], 1e-3))
            x0_parts.append(np.concatenate([[m], pj[1:4] / m]))
    x0 = np.concatenate(x0_parts + [start[ni:]])
    lo = np.full(x0.size, -np.inf)
    if kind == "roveda_mass_com":
        lo[0:nb:4] = 0.0
    sa, sf = layout.armature_slice, layout.friction_slice
    lo[nb + sa.start - ni : nb + sa.stop - ni] = 0.0  # armature >= 0
    if layout.n_friction:
        lo[nb + sf.start - ni : nb + sf.start - ni + 2 * n] = 0.0  # viscous, Coulomb >= 0 (offset free)
    x0 = np.where(x0 <= lo, lo + 1e-6, x0)

    def unpack(x, with_jac):
        pi = np.empty(P)
        J = np.zeros((P, x.size)) if with_jac else None
        xb = x[:nb].reshape(n, per_body)
        if kind == "physically_consistent":
            pib, jb = _log_cholesky_many(xb, with_jac)
            pi[:ni] = pib.ravel()
            if with_jac:
                for j in range(n):
                    J[10 * j : 10 * j + 10, 10 * j : 10 * j + 10] = jb[j]
        else:
            for j in range(n):
                out = _mass_com_to_parameters(xb[j], Ic[j], with_jac)
                if with_jac:
                    pi[10 * j : 10 * j + 10], J[10 * j : 10 * j + 10, 4 * j : 4 * j + 4] = out
                else:
                    pi[10 * j : 10 * j + 10] = out
        pi[ni:] = x[nb:]
        if with_jac:
            J[ni:, nb:] = np.eye(P - ni)
        return pi, J

    # prior in the fit's own coordinates (log-Cholesky / mass + CoM): the prior term
    # Σ_k c_k² (x_k − x_prior,k)² keeps every body away from the boundary of consistency (the
    # boundary is at infinite log-Cholesky distance), c_k = √λ · ‖∂(data residual)/∂x_k‖ at the start
    xp_parts = []
    for j in range(n):
        pj = prior[10 * j : 10 * j + 10]
        if kind == "physically_consistent":
            xp_parts.append(parameters_to_log_cholesky(pj, margin=1e-2))
        else:
            m = max(pj[0], 1e-3)
            xp_parts.append(np.concatenate([[m], pj[1:4] / m]))
    x_prior = np.concatenate(xp_parts + [prior[ni:]])
    _, J0 = unpack(x0, True)
    col = np.linalg.norm(AK @ J0, axis=0)
    pos = col[col > 0]
    c = np.sqrt(regularization) * np.where(col > 0, col, float(np.median(pos)) if pos.size else 1.0)

    def fun(x):
        with np.errstate(over="ignore", invalid="ignore"):  # trial steps may overflow exp: trf rejects them
            pi, _ = unpack(x, False)
            return np.concatenate([AK @ pi - zs, c * (x - x_prior)])

    def jac(x):
        with np.errstate(over="ignore", invalid="ignore"):
            _, J = unpack(x, True)
            return np.vstack([AK @ J, np.diag(c)])

    sol = least_squares(
        fun,
        x0,
        jac=jac,
        bounds=(lo, np.inf),
        method="trf",
        x_scale=1.0,
        xtol=1e-12,
        # the cost is in units of σ-weighted squared residuals (½χ², whose spread over N·n residuals
        # is ~√(2Nn) ≫ 1), less the part no parameter can explain: a relative change of 1e-4 is far
        # below what the data resolve. At ftol 1e-12 the bundled UR10 scenario crept along the
        # prior's flat valley to the 600-evaluation cap (validation RMS 0.17602 N·m on joint 1 vs
        # OLS 0.17589); at 1e-4 it converges in 123 evaluations (0.17588), measured
        ftol=1e-4,
        gtol=1e-10,
        max_nfev=max_evaluations or 2000,
    )
    pi, _ = unpack(sol.x, False)
    return pi, K @ pi, sol


def _exponential(
    problem_lin: LinearProblem,
    beta_vc: np.ndarray,
    vc_friction,
    weights: np.ndarray,
    smoothing_velocity: float,
    max_evaluations: int | None = None,
):
    """Fit [β_lin; η] for Roveda eq. (25) (Stribeck reading). Returns (β, Exponential, cov, sol).

    Variable projection: β is eliminated with a thin QR of the weighted base regressor, Q₁R₁, so
    ``least_squares`` works on η alone with the residual (1 − Q₁Q₁ᵀ)(y − h_f(q̇; η)) and its
    analytic Jacobian; β̂ = R₁⁻¹Q₁ᵀ(y − h_f(q̇; η̂)) afterwards. This is the same minimum as the
    joint fit over [β; η], found on a 4n-column instead of an (r + 4n)-column Jacobian.
    """
    n = problem_lin.n
    V = problem_lin.data.v
    sw = np.sqrt(weights)
    Wb = problem_lin.W[:, :, problem_lin.ind]  # (N, n, r)
    r = Wb.shape[2]
    Wb_w = (Wb * sw[None, :, None]).reshape(-1, r)
    yw = (problem_lin.y * sw).ravel()
    Q1, R1 = np.linalg.qr(Wb_w)

    def project(X):
        return X - Q1 @ (Q1.T @ X)

    yp = project(yw)
    s = np.tanh(V / smoothing_velocity)
    absv = V * s
    # start: η1 = viscous, η3 = Coulomb, η2 = 1.5 Coulomb; η4 per joint from a log-spaced grid scan
    grid = np.logspace(-1, 3, 17)
    best = np.full(n, np.inf)
    eta4 = np.full(n, grid[0])
    eye = np.eye(n)
    for g in grid:
        e = np.exp(-g * absv)
        basis = np.stack([V, s * e, s * (1.0 - e)], axis=2)  # (N, n, 3)
        F = (basis[:, :, :, None] * eye[None, :, None, :]).reshape(V.shape[0], n, 3 * n) * sw[None, :, None]
        Fp = project(F.reshape(-1, 3 * n))
        coef, *_ = np.linalg.lstsq(Fp, yp, rcond=None)
        err = np.sum((yp - Fp @ coef).reshape(-1, n) ** 2, axis=0)
        better = err < best
        best[better] = err[better]
        eta4[better] = g
    vis, cou = vc_friction.viscous, vc_friction.coulomb
    x0 = np.concatenate([np.maximum(vis, 1e-6), np.maximum(1.5 * cou, 1e-3), np.maximum(cou, 1e-3), eta4])
    template = Exponential.uniform(n, eta1=0.0, eta2=0.0, eta3=0.0, eta4=0.0, smoothing_velocity=smoothing_velocity)

    def h_w(x):
        return (template.with_params(x).torque_many(V) * sw).ravel()

    def jh_w(x):
        return (template.with_params(x).jacobian(V) * sw[None, :, None]).reshape(-1, 4 * n)

    def fun(x):
        return yp - project(h_w(x))

    def jac(x):
        return -project(jh_w(x))

    sol = least_squares(
        fun,
        x0,
        jac=jac,
        bounds=(0.0, np.inf),
        method="trf",
        x_scale="jac",
        xtol=1e-12,
        ftol=1e-12,
        gtol=1e-10,
        max_nfev=max_evaluations or 500,
    )
    fr = template.with_params(sol.x)
    beta = sla.solve_triangular(R1, Q1.T @ (yw - h_w(sol.x)))
    Jfull = np.hstack([Wb_w, jh_w(sol.x)])
    JtJ = Jfull.T @ Jfull
    JtJ_inv = np.linalg.pinv(JtJ)
    dof = max(Jfull.shape[0] - Jfull.shape[1], 1)
    # WLS weights are inverse variances (scale 1); OLS: pooled residual variance
    scale = 1.0 if not np.allclose(weights, 1.0) else float(np.sum(sol.fun**2) / dof)
    return beta, fr, scale * JtJ_inv, sol


def _optimizer_report(sol) -> dict:
    """Whether ``scipy.optimize.least_squares`` converged (status > 0) or stopped at its cap."""
    return {"converged": bool(sol.status > 0), "evaluations": int(sol.nfev), "message": str(sol.message)}


# --------------------------------------------------------------------------------------------------
# the entry point


def identify(
    data: IdentificationData | Sequence[IdentificationData],
    robot: RobotModel,
    *,
    friction: str = "viscous_coulomb",
    offset: bool = False,
    armature: bool = False,
    smoothing_velocity: float = 1e-2,
    method: str = "ols",
    prior: RobotModel | None = None,
    prior_friction=None,
    regularization: float = 1e-6,
    structure: BaseStructure | None = None,
    max_evaluations: int | None = None,
) -> IdentificationResult:
    """Identify base parameters (and friction) from measured torques.

    Args:
        data: one or several :class:`IdentificationData` (stacked).
        robot: the nominal model; its kinematics build the regressor, its inertias are the prior
            of the nonlinear fits (``prior`` overrides).
        friction: ``"none"``, ``"viscous_coulomb"`` (Roveda eq. (26), linear columns) or
            ``"exponential"`` (Roveda eq. (25), nonlinear least squares on top; only with
            ``method`` ols or wls).
        offset: a constant torque offset per joint (viscous_coulomb only).
        armature: identify a reflected rotor inertia per joint.
        smoothing_velocity: v_s [rad/s] of tanh(q̇/v_s) in the friction models.
        method: ``"ols"``, ``"wls"``, ``"physically_consistent"`` or ``"roveda_mass_com"`` (both
            nonlinear fits use the WLS weights).
        prior_friction: viscous_coulomb model whose values are the prior of the friction columns.
        regularization: λ of the prior term of the nonlinear inertial fits.
        structure: a precomputed :func:`base_structure` for the same layout (else computed).
        max_evaluations: cap on ``least_squares`` evaluations of the nonlinear fits (default 2000
            for the inertial fits, 500 for the exponential friction).
    """
    if method not in METHODS:
        raise IdentificationError(f"unknown identification method {method!r}; accepted: {', '.join(METHODS)}")
    if friction not in FRICTION_CHOICES:
        raise IdentificationError(f"unknown friction {friction!r}; accepted: {', '.join(FRICTION_CHOICES)}")
    if friction == "exponential" and method not in ("ols", "wls"):
        raise IdentificationError(f"friction 'exponential' works with method 'ols' or 'wls', not {method!r}")
    if friction == "exponential" and offset:
        raise IdentificationError("offset=True is only available with friction 'viscous_coulomb'")
    if not (regularization >= 0.0):
        raise IdentificationError(f"regularization must be >= 0, got {regularization}")
    data = concatenate([data] if isinstance(data, IdentificationData) else data)
    n = check_robot(robot)
    lin_friction = "viscous_coulomb" if friction in ("viscous_coulomb", "exponential") else "none"
    layout = RegressorLayout(
        n, armature=armature, friction=lin_friction, offset=offset, smoothing_velocity=smoothing_velocity
    )
    if structure is None or structure.layout != layout:
        structure = base_structure(robot, layout)
    problem = LinearProblem(robot, structure, data)
    linear_method = "wls" if method in ("wls", "physically_consistent", "roveda_mass_com") else "ols"
    prior_robot = prior if prior is not None else robot
    prior_lin_friction = prior_friction if friction != "exponential" else None
    prior_beta = structure.K @ layout.parameter_vector(prior_robot, prior_lin_friction)
    beta, info, cov, weights = _linear(problem, linear_method, prior_beta)
    notes: list[str] = []
    warnings: list[str] = []
    extra: dict = {"regularized": bool(info["regularized"]), "unidentifiable": list(info["unidentifiable"])}
    w = weights if weights is not None else np.ones(n)
    result_kwargs: dict = {"warnings": warnings, "extra": extra}
    if info["regularized"]:
        shown = info["unidentifiable"][:8]
        more = f" and {len(info['unidentifiable']) - len(shown)} more" if len(info["unidentifiable"]) > 8 else ""
        warnings.append(
            f"ill-conditioned data ({data.n_samples} samples; condition number of the column-scaled regressor "
            f"{info['cond_scaled']:.3g}, limit {ILL_CONDITIONED_EIG_RATIO ** -0.5:.0e}): not identifiable from "
            f"them: {shown}{more}. Fell back to a ridge fit (λ = {RIDGE_EIG_RATIO:g} × the largest scaled "
            f"eigenvalue) that keeps those directions at the {prior_robot.name} model's values; use a longer or "
            "richer excitation"
        )
    if friction == "exponential" and info["regularized"]:
        warnings.append(
            "exponential friction (Roveda eq. (25)) is not fitted on ill-conditioned data: the regularised "
            "viscous + Coulomb fit is returned instead"
        )
        friction = "viscous_coulomb"

    if friction == "exponential":
        lin_layout = dataclasses.replace(layout, friction="none", offset=False)
        lin_structure = base_structure(robot, lin_layout)
        if not np.array_equal(lin_structure.independent, structure.independent[: lin_structure.rank]):
            raise IdentificationError("internal: inertial base structure differs with and without friction columns")
        problem_lin = LinearProblem(robot, lin_structure, data)
        vc = layout.friction_model(linear_friction_values(structure, beta))
        beta_e, fr, cov_e, sol = _exponential(
            problem_lin, beta[: lin_structure.rank], vc, w, smoothing_velocity, max_evaluations
        )
        rl = lin_structure.rank
        res = problem_lin.residuals(beta_e) - fr.torque_many(data.v)
        rms = np.sqrt(np.mean(res**2, axis=0))
        _, info_l = problem_lin.solve(w)
        notes.append(
            "exponential friction (Roveda eq. (25), Stribeck reading) by scipy.optimize.least_squares; "
            f"{sol.nfev} evaluations: {sol.message}"
        )
        return IdentificationResult(
            robot=robot,
            structure=lin_structure,
            method="exponential_nls",
            base_params=beta_e,
            base_std_errors=np.sqrt(np.maximum(np.diag(cov_e)[:rl], 0.0)),
            rank=rl + 4 * n,
            condition_number=info_l["cond"],
            condition_number_scaled=info_l["cond_scaled"],
            residual_rms_per_joint=rms,
            n_samples=data.n_samples,
            covariance=cov_e,
            nonlinear_friction=fr,
            nonlinear_friction_std_errors=np.sqrt(np.maximum(np.diag(cov_e)[rl:], 0.0)),
            joint_weights=weights,
            notes=notes,
            warnings=warnings,
            extra={**extra, "optimizer": _optimizer_report(sol)},
        )

    if method in ("physically_consistent", "roveda_mass_com"):
        pi_prior = layout.parameter_vector(prior_robot, prior_friction)
        Ic = None
        if method == "roveda_mass_com":
            Ic = np.array([np.array(prior_robot.model.inertias[j + 1].inertia) for j in range(n)])
        pi, beta_nl, sol = _fit_structured(problem, w, pi_prior, regularization, beta, method, Ic, max_evaluations)
        rms = problem.rms_per_joint(beta_nl)
        result_kwargs["standard_params"] = pi
        notes.append(
            f"{method} fit by scipy.optimize.least_squares ({sol.nfev} evaluations: {sol.message}); "
            f"prior: {prior_robot.name} model, regularization {regularization:g}; standard errors are "
            "those of the weighted linear fit of the same data (a first-order approximation)"
        )
        if method == "roveda_mass_com":
            notes.append("rotational inertias about the CoMs held at the prior's (CAD) values, as in Roveda app. A")
        inconsistent = [j for j in range(n) if not is_physically_consistent(pi[10 * j : 10 * j + 10])]
        if inconsistent:
            notes.append(f"bodies {inconsistent} are on the boundary of physical consistency")
        extra["optimizer"] = _optimizer_report(sol)
        if not extra["optimizer"]["converged"]:
            warnings.append(
                f"the {method} fit did not converge ({sol.nfev} evaluations: {sol.message}); its parameters are "
                "those of the last iterate"
            )
        beta_out = beta_nl
        method_out = method
    else:
        rms = problem.rms_per_joint(beta)
        beta_out = beta
        method_out = linear_method
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    if layout.n_friction:
        fr_vals = linear_friction_values(structure, beta_out)
        neg = [structure.names_standard[layout.friction_slice.start + i] for i in np.flatnonzero(fr_vals[: 2 * n] < 0)]
        if neg:
            notes.append(f"negative friction coefficient(s) {neg}: clipped to 0 in friction_model()")
    return IdentificationResult(
        robot=robot,
        structure=structure,
        method=method_out,
        base_params=beta_out,
        base_std_errors=se,
        rank=structure.rank,
        condition_number=info["cond"],
        condition_number_scaled=info["cond_scaled"],
        residual_rms_per_joint=rms,
        n_samples=data.n_samples,
        covariance=cov,
        joint_weights=weights,
        notes=notes,
        **result_kwargs,
    )
