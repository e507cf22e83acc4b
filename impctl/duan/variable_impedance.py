"""Variable impedance from the teacher's forces, and its stability check (Duan et al. 3.3, 4).

Force covariance in a sliding window of length w (s) over the force samples F_n (N, world):

    Σ_q = E²_q − E¹_q E¹_qᵀ,  E¹_q = (1/W_q) Σ F_n,  E²_q = (1/W_q) Σ F_n F_nᵀ      (13), (14)

updated incrementally when a chunk arrives and old samples leave the window:

    E¹_{q+1} = (W_q/W_{q+1}) E¹_q + (Σ_new F − Σ_old F)/W_{q+1}                       (17)
    E²_{q+1} = (W_q/W_{q+1}) E²_q + (Σ_new FFᵀ − Σ_old FFᵀ)/W_{q+1}                   (18), (19)

Stiffness on Σ's eigenvectors, Σ = P Λ Pᵀ:  K_q = P diag(g(λ_j)) Pᵀ with the clamped linear map

    g(λ) = k_min                                             λ ≤ λ_min
         = k_min + (k_max − k_min)(λ − λ_min)/(λ_max − λ_min)  λ_min < λ < λ_max        (15), (16)
         = k_max                                             λ ≥ λ_max

(λ in N², k in N/m), damping B_q = γ √K_q (matrix square root on the same eigenvectors, (20)).

Stability (section 4, eqs. (23)–(28)), with the desired inertia M (kg, constant SPD):
    (23a) −α²M + αB_q + K_q ⪰ 0,  (23b) αM − B_q ⪯ 0,  (23c)/(28) Γ_q = K̇_q − 2αK_q + αḂ_q ≺ 0,
    α chosen by (25): α = min_q λ_min(B_q) / λ_max(M)  (the least conservative choice; then
    (23a) and (23b) hold by construction), and in the scalar case the rate bound (27):
    k̇ ≤ 4αk^{3/2} / (2√k + αγ).
K̇ and Ḃ are forward differences over the profile's samples: Γ_q = (K_{q+1} − K_q)/Δt_q − 2αK_q
+ α(B_{q+1} − B_q)/Δt_q (the last sample holds: K̇ = 0).

The clamp (the issue's option, generalising (27) to 3×3 profiles): when Γ_q has a
non-negative eigenvalue, K_{q+1} is replaced by K_q + s(K_{q+1} − K_q) with the largest
s ∈ [0, 1] (bisection) that makes Γ_q ≺ 0; s = 0 always works (Γ_q = −2αK_q ≺ 0). For a
scalar profile this is the discrete form of (27) (tested). Stiffness bounds k_min, k_max,
λ_min, λ_max are scalars, the same for every eigen-direction (the experiments' values).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from ..exceptions import ImpctlError, InvalidGains

#: Duan section 5.2/5.3 values
PAPER_K_MIN_NPM = 150.0
PAPER_K_MAX_NPM = 800.0
PAPER_LAMBDA_MIN_N2 = 0.05
PAPER_LAMBDA_MAX_N2 = 3.0
PAPER_GAMMA = 2.0
PAPER_WINDOW_S = 1.0


class SlidingForceCovariance:
    """Sequential covariance of the forces in the window (t_q − w, t_q] (Duan eqs. (12)–(19)).

    ``push(t, F)`` adds one sample (or a chunk with ``push_chunk``) with non-decreasing time
    stamps and returns Σ_q (3, 3) in N². E¹ and E² are updated by (17)/(18), not recomputed.
    """

    def __init__(self, window_s: float = PAPER_WINDOW_S, dim: int = 3):
        if not window_s > 0:
            raise ImpctlError(f"force covariance window must be > 0 s, got {window_s}")
        self.window_s = float(window_s)
        self.dim = dim
        self.reset()

    def reset(self) -> None:
        self._samples: deque[tuple[float, np.ndarray]] = deque()
        self.E1 = np.zeros(self.dim)
        self.E2 = np.zeros((self.dim, self.dim))
        self.count = 0  # W_q
        self._t_last = -np.inf

    def push_chunk(self, t, F) -> np.ndarray:
        """Add a chunk (t (c,) s, F (c, 3) N); returns Σ at the chunk's last time stamp."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        F = np.atleast_2d(np.asarray(F, dtype=float))
        if F.shape != (len(t), self.dim):
            raise ImpctlError(f"force chunk: expected F of shape ({len(t)}, {self.dim}), got {F.shape}")
        if len(t) == 0:
            return self.covariance()
        if t[0] < self._t_last or np.any(np.diff(t) < 0):
            raise ImpctlError(f"force samples must arrive in chronological order; got t = {t[0]:.6g} s after "
                              f"{self._t_last:.6g} s (sort a recorded file first)")
        sum_new1 = F.sum(axis=0)
        sum_new2 = F.T @ F
        for tn, fn in zip(t, F):
            self._samples.append((float(tn), fn.copy()))
        t_now = float(t[-1])
        self._t_last = t_now
        sum_old1 = np.zeros(self.dim)
        sum_old2 = np.zeros((self.dim, self.dim))
        n_old = 0
        lower = t_now - self.window_s
        while self._samples and self._samples[0][0] <= lower:
            _, fo = self._samples.popleft()
            sum_old1 += fo
            sum_old2 += np.outer(fo, fo)
            n_old += 1
        w_prev = self.count
        w_new = w_prev + len(t) - n_old          # W_{q+1} = U_{q+1} − L_{q+1} + 1
        # eqs. (17), (18): E_{q+1} = (W_q / W_{q+1}) E_q + (Σ new − Σ old) / W_{q+1}
        self.E1 = (w_prev / w_new) * self.E1 + (sum_new1 - sum_old1) / w_new
        self.E2 = (w_prev / w_new) * self.E2 + (sum_new2 - sum_old2) / w_new
        self.count = w_new
        return self.covariance()

    def push(self, t: float, F) -> np.ndarray:
        return self.push_chunk([t], np.asarray(F, dtype=float)[None, :])

    def covariance(self) -> np.ndarray:
        """Σ_q = E² − E¹E¹ᵀ (eq. (13)/(19)), symmetrised; zeros before any sample."""
        if self.count == 0:
            return np.zeros((self.dim, self.dim))
        S = self.E2 - np.outer(self.E1, self.E1)
        return 0.5 * (S + S.T)


def windowed_covariance_direct(t, F, window_s: float) -> np.ndarray:
    """Σ_q for every sample by eqs. (13)–(14) directly (reference for tests), (N, 3, 3)."""
    t = np.asarray(t, dtype=float)
    F = np.asarray(F, dtype=float)
    out = np.empty((len(t), F.shape[1], F.shape[1]))
    for q in range(len(t)):
        sel = (t > t[q] - window_s) & (t <= t[q])
        Fw = F[sel]
        E1 = Fw.mean(axis=0)
        out[q] = Fw.T @ Fw / len(Fw) - np.outer(E1, E1)
    return out


def _check_bounds(k_min, k_max, lam_min, lam_max):
    if not (0 < k_min <= k_max):
        raise InvalidGains(f"stiffness bounds: expected 0 < k_min <= k_max (N/m), got k_min={k_min}, k_max={k_max}")
    if not (0 <= lam_min < lam_max):
        raise InvalidGains(f"covariance bounds: expected 0 <= lambda_min < lambda_max (N²), got "
                           f"lambda_min={lam_min}, lambda_max={lam_max}")


def stiffness_map(lam, k_min: float = PAPER_K_MIN_NPM, k_max: float = PAPER_K_MAX_NPM,
                  lam_min: float = PAPER_LAMBDA_MIN_N2, lam_max: float = PAPER_LAMBDA_MAX_N2) -> np.ndarray:
    """g(λ) of Duan eq. (16): clamped linear map from covariance eigenvalues (N²) to stiffness (N/m)."""
    _check_bounds(k_min, k_max, lam_min, lam_max)
    lam = np.asarray(lam, dtype=float)
    s = np.clip((lam - lam_min) / (lam_max - lam_min), 0.0, 1.0)
    return k_min + (k_max - k_min) * s


def stiffness_from_covariance(Sigma, k_min: float = PAPER_K_MIN_NPM, k_max: float = PAPER_K_MAX_NPM,
                              lam_min: float = PAPER_LAMBDA_MIN_N2, lam_max: float = PAPER_LAMBDA_MAX_N2,
                              gamma: float | None = None):
    """K = P diag(g(λ)) Pᵀ (eq. (15)) for Σ (3, 3) or (N, 3, 3); with ``gamma`` also B = γ√K (eq. (20)).

    Returns K, or (K, B) when gamma is given (same leading shape as Σ; N/m and N·s/m).
    """
    S = np.asarray(Sigma, dtype=float)
    lam, P = np.linalg.eigh(0.5 * (S + np.swapaxes(S, -1, -2)))
    k = stiffness_map(np.maximum(lam, 0.0), k_min, k_max, lam_min, lam_max)
    K = (P * k[..., None, :]) @ np.swapaxes(P, -1, -2)
    if gamma is None:
        return K
    if not gamma > 0:
        raise InvalidGains(f"damping factor gamma must be > 0, got {gamma}")
    B = (P * (gamma * np.sqrt(k))[..., None, :]) @ np.swapaxes(P, -1, -2)
    return K, B


def damping_from_stiffness(K, gamma: float = PAPER_GAMMA) -> np.ndarray:
    """B = γ √K (Duan eq. (20)), principal matrix square root; K (3, 3) or (N, 3, 3) SPD."""
    if not gamma > 0:
        raise InvalidGains(f"damping factor gamma must be > 0, got {gamma}")
    K = np.asarray(K, dtype=float)
    k, P = np.linalg.eigh(0.5 * (K + np.swapaxes(K, -1, -2)))
    if np.any(k <= 0):
        raise InvalidGains(f"stiffness must be positive definite for B = γ√K, smallest eigenvalue {k.min():.6g}")
    return (P * (gamma * np.sqrt(k))[..., None, :]) @ np.swapaxes(P, -1, -2)


def inertia_matrix(inertia) -> np.ndarray:
    """Desired inertia M (3, 3) (kg) from a scalar, 3 diagonal values or a 3×3 SPD matrix."""
    arr = np.asarray(inertia, dtype=float)
    M = float(arr) * np.eye(3) if arr.ndim == 0 else (np.diag(arr) if arr.shape == (3,) else arr)
    if M.shape != (3, 3) or not np.allclose(M, M.T) or np.linalg.eigvalsh(M).min() <= 0:
        raise InvalidGains(f"inertia: expected a positive scalar, 3 values or a 3x3 SPD matrix (kg), got {inertia!r}")
    return M


def alpha_from_damping(B_profile, M) -> float:
    """α = min_q inf_{‖v‖=1} vᵀB_q v / sup_{‖v‖=1} vᵀMv (Duan eq. (25)), in 1/s."""
    B = np.asarray(B_profile, dtype=float)
    return float(np.linalg.eigvalsh(B).min() / np.linalg.eigvalsh(inertia_matrix(M)).max())


def stiffness_rate_bound(k, alpha: float, gamma: float) -> np.ndarray:
    """Upper bound of k̇ (N/m/s) from Duan eq. (27): 4αk^{3/2} / (2√k + αγ)."""
    k = np.asarray(k, dtype=float)
    return 4.0 * alpha * k ** 1.5 / (2.0 * np.sqrt(k) + alpha * gamma)


def gamma_matrices(t, K, B, alpha: float) -> np.ndarray:
    """Γ_q = K̇_q − 2αK_q + αḂ_q (Duan eq. (28)) by forward differences, (N, 3, 3); last sample K̇ = Ḃ = 0."""
    t = np.asarray(t, dtype=float)
    K = np.asarray(K, dtype=float)
    B = np.asarray(B, dtype=float)
    G = -2.0 * alpha * K
    if len(t) > 1:
        dt = np.diff(t)[:, None, None]
        G[:-1] += (K[1:] - K[:-1]) / dt + alpha * (B[1:] - B[:-1]) / dt
    return G


@dataclass
class StabilityReport:
    """Result of the Duan (23)/(28) check along a profile.

    gamma_max_eig (N,): largest eigenvalue of Γ_q (N/m/s); cond_a_min_eig: smallest eigenvalue of
    −α²M + αB_q + K_q (23a, N/m); cond_b_max_eig: largest of αM − B_q (23b, N·s/m);
    gamma_eigenvalues (N, 3): every eigenvalue of Γ_q, ascending (Duan Fig. 10 plots them all).
    """

    alpha: float
    gamma_max_eig: np.ndarray
    cond_a_min_eig: np.ndarray
    cond_b_max_eig: np.ndarray
    t: np.ndarray
    gamma_eigenvalues: np.ndarray | None = None

    @property
    def passed(self) -> bool:
        return bool(np.all(self.gamma_max_eig < 0) and np.all(self.cond_a_min_eig >= -1e-9)
                    and np.all(self.cond_b_max_eig <= 1e-9))

    @property
    def n_violations(self) -> int:
        return int(np.sum(self.gamma_max_eig >= 0))

    def message(self) -> str:
        if self.passed:
            return (f"stable: Γ's eigenvalues are negative at all {len(self.t)} samples "
                    f"(max {self.gamma_max_eig.max():.4g} N/m/s), α = {self.alpha:.4g} 1/s")
        parts = []
        if np.any(self.gamma_max_eig >= 0):
            k = int(np.argmax(self.gamma_max_eig))
            first = int(np.argmax(self.gamma_max_eig >= 0))
            parts.append(f"condition (23c)/(28) fails: Γ has a non-negative eigenvalue at {self.n_violations} of "
                         f"{len(self.t)} samples (first at t = {self.t[first]:.3f} s, "
                         f"largest {self.gamma_max_eig[k]:.4g} "
                         f"N/m/s at t = {self.t[k]:.3f} s): the stiffness rises faster than eq. (27) allows")
        if np.any(self.cond_a_min_eig < -1e-9):
            parts.append(f"condition (23a) fails (smallest eigenvalue {self.cond_a_min_eig.min():.4g} N/m)")
        if np.any(self.cond_b_max_eig > 1e-9):
            parts.append(f"condition (23b) fails (αM − B largest eigenvalue {self.cond_b_max_eig.max():.4g} N·s/m)")
        return "; ".join(parts) + f" (α = {self.alpha:.4g} 1/s)"


def stability_check(t, K, B, M, alpha: float) -> StabilityReport:
    """Evaluate (23a), (23b) and Γ of (28) at every sample of the profile (K, B (N, 3, 3))."""
    M = inertia_matrix(M)
    if not alpha > 0:
        raise InvalidGains(f"alpha must be > 0 1/s, got {alpha}")
    G = gamma_matrices(t, K, B, alpha)
    eig = np.linalg.eigvalsh(0.5 * (G + np.swapaxes(G, -1, -2)))
    return StabilityReport(
        alpha=float(alpha),
        gamma_max_eig=eig[:, -1],
        gamma_eigenvalues=eig,
        cond_a_min_eig=np.linalg.eigvalsh(-alpha**2 * M + alpha * np.asarray(B) + np.asarray(K))[:, 0],
        cond_b_max_eig=np.linalg.eigvalsh(alpha * M - np.asarray(B))[:, -1],
        t=np.asarray(t, dtype=float),
    )


def executed_loop_check(t, K, B, task_inertia) -> StabilityReport:
    """(23)/(28) for the EXECUTED loop: the arm's task inertia Λ(q(t)) (N, 3, 3) in place of M.

    α = min_q λ_min(B_q) / max_q λ_max(Λ_q) (eq. (25) with the largest task inertia met along the
    path), (23a) −α²Λ_q + αB_q + K_q ⪰ 0 and (23b) αΛ_q − B_q ⪯ 0 per sample, Γ_q of (28) with that
    α. What passes is the frozen-inertia loop Λ(q_k) ë + B ė + K e = 0 at each sample (Duan's
    Lyapunov argument with M → Λ(q_k)); the Λ̇/Coriolis cross terms and the feed-forward mismatch
    (Λ − M) ẍ_d of the controller are not covered (see controllers/duan_unified.py).
    """
    Lam = np.asarray(task_inertia, dtype=float)
    K = np.asarray(K, dtype=float)
    B = np.asarray(B, dtype=float)
    if Lam.ndim != 3 or Lam.shape != K.shape or Lam.shape != B.shape:
        raise ImpctlError(f"executed_loop_check: expected Λ, K and B of one shape (N, 3, 3), got "
                          f"{Lam.shape}, {K.shape}, {B.shape}")
    alpha = float(np.linalg.eigvalsh(B).min() / np.linalg.eigvalsh(Lam)[:, -1].max())
    G = gamma_matrices(t, K, B, alpha)
    eig = np.linalg.eigvalsh(0.5 * (G + np.swapaxes(G, -1, -2)))
    return StabilityReport(
        alpha=alpha,
        gamma_max_eig=eig[:, -1],
        gamma_eigenvalues=eig,
        cond_a_min_eig=np.linalg.eigvalsh(-alpha**2 * Lam + alpha * B + K)[:, 0],
        cond_b_max_eig=np.linalg.eigvalsh(alpha * Lam - B)[:, -1],
        t=np.asarray(t, dtype=float),
    )


def clamp_stiffness_rate(t, K, alpha: float, gamma: float, *, margin: float = 0.0,
                         iterations: int = 40) -> tuple[np.ndarray, np.ndarray, int]:
    """Limit K̇ so that Γ_q ≺ −margin·I at every step (generalised eq. (27), see module doc).

    Returns (K_clamped, B_clamped, number of clamped steps).
    """
    t = np.asarray(t, dtype=float)
    K = np.asarray(K, dtype=float)
    Kc = K.copy()
    Bc = np.empty_like(K)
    Bc[0] = damping_from_stiffness(K[0], gamma)
    n_clamped = 0

    def gmax(Kq, Bq, Kn, dt):
        Bn = damping_from_stiffness(Kn, gamma)
        G = (Kn - Kq) / dt - 2.0 * alpha * Kq + alpha * (Bn - Bq) / dt
        return np.linalg.eigvalsh(0.5 * (G + G.T))[-1], Bn

    for q in range(len(t) - 1):
        dt = t[q + 1] - t[q]
        target = K[q + 1]
        g, Bn = gmax(Kc[q], Bc[q], target, dt)
        if g < -margin:
            Kc[q + 1], Bc[q + 1] = target, Bn
            continue
        n_clamped += 1
        lo, hi = 0.0, 1.0
        best_B = Bc[q]
        for _ in range(iterations):
            mid = 0.5 * (lo + hi)
            g, Bm = gmax(Kc[q], Bc[q], Kc[q] + mid * (target - Kc[q]), dt)
            if g < -margin:
                lo, best_B = mid, Bm
            else:
                hi = mid
        Kc[q + 1] = Kc[q] + lo * (target - Kc[q])
        Bc[q + 1] = best_B if lo > 0 else Bc[q]
    return Kc, Bc, n_clamped


@dataclass
class ImpedanceProfile:
    """Learned variable impedance along the demonstration time (Duan section 3.3).

    t (N,) s; covariance (N, 3, 3) N²; stiffness K (N, 3, 3) N/m; damping B (N, 3, 3) N·s/m;
    inertia M (3, 3) kg; alpha (1/s); report (the (23)/(28) check); n_clamped: steps limited
    by the rate clamp (0 unless on_unstable="clamp").
    """

    t: np.ndarray
    covariance: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    inertia: np.ndarray
    alpha: float
    report: StabilityReport
    n_clamped: int = 0
    settings: dict = field(default_factory=dict)

    def at(self, time_s: float) -> tuple[np.ndarray, np.ndarray, float]:
        """(K, B, max eig Γ) at ``time_s`` by linear interpolation between samples (held outside)."""
        t = self.t
        if time_s <= t[0]:
            return self.stiffness[0], self.damping[0], float(self.report.gamma_max_eig[0])
        if time_s >= t[-1]:
            return self.stiffness[-1], self.damping[-1], float(self.report.gamma_max_eig[-1])
        i = int(np.searchsorted(t, time_s, side="right")) - 1
        w = (time_s - t[i]) / (t[i + 1] - t[i])
        K = (1 - w) * self.stiffness[i] + w * self.stiffness[i + 1]
        B = (1 - w) * self.damping[i] + w * self.damping[i + 1]
        return K, B, float(self.report.gamma_max_eig[i])

    def gamma_eigenvalues_at(self, time_s: float) -> np.ndarray:
        """Every eigenvalue of Γ (eq. (28), N/(m·s), ascending) at the sample :meth:`at` uses for
        its max eigenvalue (NaN when the report carries none)."""
        eig = self.report.gamma_eigenvalues
        if eig is None:
            return np.full(3, np.nan)
        t = self.t
        i = 0 if time_s <= t[0] else len(t) - 1 if time_s >= t[-1] else int(np.searchsorted(t, time_s, "right")) - 1
        return np.asarray(eig[i], dtype=float)


ON_UNSTABLE = ("refuse", "clamp", "accept")


def learn_impedance_profile(t, force, *, window_s: float = PAPER_WINDOW_S, k_min: float = PAPER_K_MIN_NPM,
                            k_max: float = PAPER_K_MAX_NPM, lam_min: float = PAPER_LAMBDA_MIN_N2,
                            lam_max: float = PAPER_LAMBDA_MAX_N2, gamma: float = PAPER_GAMMA, inertia=1.0,
                            alpha: float | None = None, on_unstable: str = "refuse",
                            chunk_size: int = 1) -> ImpedanceProfile:
    """Sequential covariance → K, B (eqs. (12)–(20)), α (25), check (23)/(28); refuse, clamp or accept.

    t (N,) s and force (N, 3) N (already filtered). ``on_unstable``: "refuse" raises
    :class:`InvalidGains` with the check's message; "clamp" limits K̇ (generalised eq. (27)) and
    re-checks; "accept" returns the failing profile with its report (for plotting Fig. 10).
    """
    if on_unstable not in ON_UNSTABLE:
        raise InvalidGains(f"on_unstable: expected one of {list(ON_UNSTABLE)}, got {on_unstable!r}")
    _check_bounds(k_min, k_max, lam_min, lam_max)
    if not gamma > 0:
        raise InvalidGains(f"damping factor gamma must be > 0, got {gamma}")
    t = np.asarray(t, dtype=float)
    force = np.asarray(force, dtype=float)
    if t.ndim != 1 or force.shape != (len(t), 3) or len(t) < 2:
        raise ImpctlError(f"impedance learning: expected t (N,) and force (N, 3) with N >= 2, got "
                          f"{t.shape} and {force.shape}")
    if chunk_size < 1:
        raise ImpctlError(f"chunk_size must be >= 1, got {chunk_size}")
    M = inertia_matrix(inertia)
    cov = SlidingForceCovariance(window_s)
    Sigma = np.empty((len(t), 3, 3))
    if chunk_size == 1:
        for q in range(len(t)):
            Sigma[q] = cov.push_chunk(t[q:q + 1], force[q:q + 1])
    else:
        # one Σ per chunk, held over the chunk's samples (the stiffness sent at the chunk's arrival)
        for s in range(0, len(t), chunk_size):
            Sigma[s:s + chunk_size] = cov.push_chunk(t[s:s + chunk_size], force[s:s + chunk_size])
    K, B = stiffness_from_covariance(Sigma, k_min, k_max, lam_min, lam_max, gamma=gamma)
    a = alpha_from_damping(B, M) if alpha is None else float(alpha)
    if alpha is not None and a > alpha_from_damping(B, M) * (1 + 1e-12):
        raise InvalidGains(f"alpha = {a:.4g} 1/s exceeds the eq. (25) bound {alpha_from_damping(B, M):.4g} 1/s")
    report = stability_check(t, K, B, M, a)
    n_clamped = 0
    if not report.passed:
        if on_unstable == "refuse":
            raise InvalidGains(
                "the learned impedance profile fails Duan's stability check and is refused before execution: "
                + report.message() + "; set on_unstable: clamp to limit the stiffness rate by eq. (27)")
        if on_unstable == "clamp":
            for _ in range(5):
                K, B, n_clamped = clamp_stiffness_rate(t, stiffness_from_covariance(Sigma, k_min, k_max, lam_min,
                                                                                    lam_max), a, gamma)
                a_new = alpha_from_damping(B, M) if alpha is None else a
                if a_new >= a * (1 - 1e-12):
                    break
                a = a_new
            report = stability_check(t, K, B, M, a)
            if not report.passed:
                raise InvalidGains("the stiffness-rate clamp did not make the profile stable: " + report.message())
    return ImpedanceProfile(t=t, covariance=Sigma, stiffness=K, damping=B, inertia=M, alpha=a, report=report,
                            n_clamped=n_clamped,
                            settings={"window_s": window_s, "k_min": k_min, "k_max": k_max, "lambda_min": lam_min,
                                      "lambda_max": lam_max, "gamma": gamma, "on_unstable": on_unstable})
