"""The motion model of Duan et al.: an autonomous dynamical system ẋ = f(x) learned by OS-ELM.

Duan eq. (2): ẋ = f(x); data D = {xⁿ, ẋⁿ} with ẋⁿ⁻¹ = (xⁿ − xⁿ⁻¹)/Δt; f is an ELM (eq. (5))
whose output weights are learned chunk by chunk while the teacher demonstrates (eqs. (10)–(11)).
Reproduction (section 2): x_dⁿ = f(x_dⁿ⁻¹) Δt + x_dⁿ⁻¹ from x_d⁰ = the current position.

Addition (not in the paper, named): a plain ELM DS is not globally stable — from a start
away from the demonstrations it may drift or stop short of the target. :class:`ClfStabilizedDS`
applies the online control-Lyapunov-function correction of Khansari-Zadeh & Billard (2014,
"CLF-DM") with the quadratic V(x) = (x − x*)ᵀ P (x − x*):

    f_s(x) = f(x) − max(0, ∇Vᵀf(x) + ρ V(x)) / ‖∇V‖² · ∇V,   ∇V = 2P(x − x*)

so that V̇ = ∇Vᵀ f_s ≤ −ρ(x) V < 0 for x ≠ x*: every start converges to x*, and f_s = f
wherever the learned field already decreases V fast enough (ρ(x) small far from x*, larger
within a few centimetres of it; see :class:`ClfStabilizedDS`).
P is the identity or fitted to the demonstrations by :func:`fit_lyapunov_matrix` (fewest
violations of ∇Vᵀẋ < 0 on the data, as LPV-DS estimates its P), so a motion that first moves
away from x* in Euclidean distance is not cut short. Duan's own earlier paper [8] constrains
the ELM weights instead; its conditions are not in the text.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..approximators.elm import OSELM
from ..exceptions import ImpctlError


def finite_difference_velocity(position: np.ndarray, dt_s: float) -> np.ndarray:
    """ẋⁿ = (xⁿ⁺¹ − xⁿ)/Δt (Duan section 2), last sample repeated; (N, d) in units/s."""
    position = np.asarray(position, dtype=float)
    vel = np.empty_like(position)
    vel[:-1] = np.diff(position, axis=0) / dt_s
    vel[-1] = vel[-2] if len(position) > 1 else 0.0
    return vel


class ELMDynamicalSystem:
    """ẋ = f(x) with f an OS-ELM (Duan eqs. (5)–(11)).

    Args:
        dim: state dimension d (3 for Cartesian positions).
        rng: draws the random input layer (scenario seed).
        n_hidden: Ñ (the paper uses 150 sigmoid nodes).
        input_offset, input_scale: normalisation of x before the random layer (m, or the data's units).
        weight_scale, bias_scale: W ~ U(−a, a), b ~ U(−c, c) on normalised inputs.
        ridge: λ of the regularised OS-ELM (0 = the paper's (HᵀH)⁻¹).
    """

    def __init__(self, dim: int, rng: np.random.Generator, *, n_hidden: int = 150, input_offset=None,
                 input_scale=1.0, weight_scale: float = 1.0, bias_scale: float = 1.0, ridge: float = 0.0):
        self.dim = int(dim)
        self.elm = OSELM(dim, dim, n_hidden, rng, weight_scale=weight_scale, bias_scale=bias_scale,
                         input_offset=input_offset, input_scale=input_scale, ridge=ridge)

    def learn_chunk(self, position, velocity) -> None:
        """One chunk of (xⁿ, ẋⁿ) pairs (eq. (10)); the first chunks initialise OS-ELM once N0 ≥ Ñ."""
        self.elm.partial_fit(position, velocity)

    @property
    def trained(self) -> bool:
        return self.elm.initialized

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """f(x): (d,) for x (d,), (N, d) for x (N, d)."""
        if not self.elm.initialized:
            raise ImpctlError(f"the DS has seen {self.elm.n_pending} samples; OS-ELM needs at least "
                              f"Ñ = {self.elm.n_hidden} before it can predict")
        return self.elm.predict(x)

    def jacobian(self, x) -> np.ndarray:
        """∂f/∂x (d, d) at x."""
        return self.elm.jacobian(x)


def constrain_output_weights(ds: ELMDynamicalSystem, target, points, *, rate_per_s=0.05) -> int:
    """Re-solve β after the demonstration so that (x_j − x*)ᵀ f(x_j) ≤ −ρ_j‖x_j − x*‖² at the points x_j.

    Addition (named), in the spirit of the constrained ELM DS learners (Lemme et al. 2014; Duan's
    [8], whose exact conditions are not in the text): the closest β to the OS-ELM solution in the
    metric of its information matrix φ = ΣHᵀH + λI (i.e. the constrained least-squares fit on all
    the data, without revisiting it), min (β − β̂)ᵀφ(β − β̂) s.t. the linear constraints. Solved as a
    least-distance program by NNLS (Lawson & Hanson, ch. 23). ``rate_per_s``: ρ_j (1/s), a scalar
    or one value per point. Returns the number of constraints that β̂ violated.
    """
    from scipy.linalg import cholesky, solve_triangular
    from scipy.optimize import nnls

    elm = ds.elm
    if elm.phi is None:
        raise ImpctlError("constrain_output_weights: the DS is not trained yet")
    X = np.atleast_2d(np.asarray(points, dtype=float))
    E = X - np.asarray(target, dtype=float)
    nE2 = np.einsum("ni,ni->n", E, E)
    keep = nE2 > 0
    rate = np.broadcast_to(np.asarray(rate_per_s, dtype=float), keep.shape)[keep]
    X, E, nE2 = X[keep], E[keep], nE2[keep]
    H = elm.hidden(X)                                   # (M, Ñ)
    bound = -rate * nE2                                 # eᵀ f(x) ≤ bound
    current = np.einsum("ni,ni->n", E, H @ elm.beta)
    n_violated = int(np.sum(current > bound + 1e-9 * (1.0 + np.abs(bound))))
    if n_violated == 0:
        return 0
    L = cholesky(elm.phi, lower=True)                   # φ = L Lᵀ
    Hs = solve_triangular(L, H.T, lower=True).T         # rows (L⁻¹ h_j)ᵀ
    d = elm.n_outputs
    # constraint j on y = [Lᵀ z_1; …; Lᵀ z_d]:  Σ_k e_jk (L⁻¹h_j)ᵀ y_k ≤ bound_j − current_j
    A = np.hstack([E[:, [k]] * Hs for k in range(d)])  # (M, Ñ d)
    r = bound - current
    # least-distance programming: min ‖y‖ s.t. G y ≥ h with G = −A, h = −r
    G, h = -A, -r
    Emat = np.vstack([G.T, h[None, :]])
    fvec = np.zeros(Emat.shape[0])
    fvec[-1] = 1.0
    u, _ = nnls(Emat, fvec, maxiter=50 * Emat.shape[1])
    res = Emat @ u - fvec
    if abs(res[-1]) < 1e-14:
        raise ImpctlError("constrain_output_weights: the constraints are infeasible")
    y = -res[:-1] / res[-1]
    n_h = elm.n_hidden
    for k in range(d):
        elm.beta[:, k] += solve_triangular(L.T, y[k * n_h:(k + 1) * n_h], lower=False)
    return n_violated


def fit_lyapunov_matrix(position: np.ndarray, velocity: np.ndarray, target: np.ndarray, *,
                        min_speed: float = 1e-9) -> np.ndarray:
    """SPD P (trace = d) minimising the violations of (x − x*)ᵀ P ẋ < 0 on the data.

    Objective: mean squared hinge max(0, cosₙ)² of cosₙ = (eₙᵀPẋₙ)/(‖eₙ‖ ‖ẋₙ‖ ‖P‖), P = LLᵀ + 10⁻³ I
    normalised to trace d; solved by BFGS from P = I. Used only by the CLF addition.
    """
    from scipy.optimize import minimize  # deferred: heavy SciPy import
    X = np.asarray(position, dtype=float)
    V = np.asarray(velocity, dtype=float)
    d = X.shape[1]
    E = X - np.asarray(target, dtype=float)
    ne = np.linalg.norm(E, axis=1)
    nv = np.linalg.norm(V, axis=1)
    keep = (ne > 1e-9 * max(1.0, ne.max())) & (nv > min_speed)
    E, V = E[keep] / ne[keep, None], V[keep] / nv[keep, None]
    if len(E) == 0:
        return np.eye(d)
    iu = np.tril_indices(d)

    def unpack(theta):
        L = np.zeros((d, d))
        L[iu] = theta
        P = L @ L.T + 1e-3 * np.eye(d)
        return P * (d / np.trace(P))

    def cost(theta):
        P = unpack(theta)
        c = np.einsum("ni,ij,nj->n", E, P, V) / np.linalg.norm(P, 2)
        return float(np.sum(np.maximum(c, 0.0) ** 2)) / len(E)

    theta0 = np.eye(d)[iu]
    res = minimize(cost, theta0, method="Nelder-Mead" if d > 3 else "BFGS",
                   options={"maxiter": 2000})
    best = res.x if res.fun < cost(theta0) else theta0
    return unpack(best)


class StabilizedDS:
    """The learned field made globally convergent to x* (additions to Duan, see module doc).

    Three steps, each optional, in this order:

    1. data gate: f_b(x) = w(x) f(x) + (1 − w(x)) (−k_f (x − x*)), w = exp(−d(x)²/(2σ²)) with d
       the distance to the nearest demonstration sample: the ELM is trusted near the data, a
       linear attractor replaces its extrapolation far from it (a sigmoid ELM fitted to a few
       demonstrations returns speeds of metres per second a few centimetres off the data);
    2. CLF projection: f_c = f_b − max(0, ∇Vᵀf_b + ρ(x)V)/‖∇V‖² ∇V, V = (x − x*)ᵀP(x − x*),
       ρ(x) = ρ_data w(x) + ρ_off (1 − w(x)) + (ρ_near − ρ_data) exp(−V/r²) (Khansari-Zadeh & Billard
       2014): V̇ ≤ −ρ_data V < 0 for x ≠ x*, i.e. global asymptotic stability of x*, while a field
       that already approaches x* along the demonstrations is left alone (ρ_data small), a start
       off the data converges at ρ_off and the last millimetres converge fast (ρ_near);
    3. speed cap: f_s = f_c · min(1, v_max/‖f_c‖) (a positive factor: the sign of V̇ is kept).

    Args:
        f: the learned field, callable on (d,) and (N, d).
        target: x* (the demonstrations' mean final point), (d,).
        data_points: (N, d) demonstration positions for the gate, or None (no gate).
        data_radius: σ (units of x). fallback_gain_per_s: k_f (1/s).
        P: SPD metric (d, d), default identity. rate_per_s: ρ_data; off_data_rate_per_s: ρ_off;
        attractor_rate_per_s: ρ_near (1/s);
        attractor_radius: r (units of x). max_speed: v_max (units/s) or None.
    """

    def __init__(self, f: Callable[[np.ndarray], np.ndarray], target, *, data_points=None, data_radius: float = 0.03,
                 fallback_gain_per_s: float = 1.0, P=None, clf: bool = True, rate_per_s: float = 0.01,
                 off_data_rate_per_s: float = 0.5, attractor_rate_per_s: float = 2.0, attractor_radius: float = 0.02,
                 max_speed: float | None = None):
        from scipy.spatial import cKDTree

        self.f = f
        self.target = np.asarray(target, dtype=float)
        d = self.target.shape[0]
        self.P = np.eye(d) if P is None else np.asarray(P, dtype=float)
        if self.P.shape != (d, d) or not np.allclose(self.P, self.P.T) or np.linalg.eigvalsh(self.P).min() <= 0:
            raise ImpctlError(f"CLF metric P must be a symmetric positive definite {d}x{d} matrix")
        if not (0 < rate_per_s <= attractor_rate_per_s and rate_per_s <= off_data_rate_per_s):
            raise ImpctlError(f"CLF rates: expected 0 < rate_per_s <= off_data_rate_per_s and attractor_rate_per_s "
                              f"(1/s), got {rate_per_s}, {off_data_rate_per_s}, {attractor_rate_per_s}")
        if not attractor_radius > 0 or not data_radius > 0 or not fallback_gain_per_s > 0:
            raise ImpctlError("StabilizedDS: attractor_radius, data_radius and fallback_gain_per_s must be > 0")
        if max_speed is not None and not max_speed > 0:
            raise ImpctlError(f"StabilizedDS: max_speed must be > 0 or None, got {max_speed}")
        self.tree = None if data_points is None else cKDTree(np.asarray(data_points, dtype=float))
        self.inv_2sigma2 = 0.5 / float(data_radius) ** 2
        self.gate_cutoff = 6.0 * float(data_radius)
        self.k_f = float(fallback_gain_per_s)
        self.clf = bool(clf)
        self.rate_far = float(rate_per_s)
        self.rate_off = float(off_data_rate_per_s)
        self.rate_near = float(attractor_rate_per_s)
        self.radius2 = float(attractor_radius) ** 2
        self.max_speed = None if max_speed is None else float(max_speed)

    def gate(self, X: np.ndarray) -> np.ndarray:
        """w(x) ∈ (0, 1] for X (N, d) (1 everywhere without data points)."""
        if self.tree is None:
            return np.ones(len(X))
        dist, _ = self.tree.query(X, distance_upper_bound=self.gate_cutoff)   # beyond: w < 1e-8, taken as 0
        w = np.zeros(len(X))
        near = np.isfinite(dist)
        w[near] = np.exp(-dist[near] ** 2 * self.inv_2sigma2)
        return w

    def _blended(self, X):
        F = np.array(self.f(X), dtype=float, copy=True).reshape(X.shape)
        w = self.gate(X)
        if self.tree is not None:
            F = w[:, None] * F - (1.0 - w[:, None]) * self.k_f * (X - self.target)
        return F, w

    def _excess(self, X, F, w):
        E = X - self.target
        PE = E @ self.P
        Vx = np.einsum("ni,ni->n", PE, E)
        rho = (self.rate_far * w + self.rate_off * (1.0 - w)
               + (self.rate_near - self.rate_far) * np.exp(-Vx / self.radius2))
        G = 2.0 * PE                                # ∇V (P symmetric)
        return np.einsum("ni,ni->n", G, F) + rho * Vx, G

    def __call__(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        single = x.ndim == 1
        X = x[None, :] if single else x
        F, w = self._blended(X)
        if self.clf:
            excess, G = self._excess(X, F, w)
            g2 = np.einsum("ni,ni->n", G, G)
            bad = (excess > 0.0) & (g2 > 0.0)
            if np.any(bad):
                F[bad] -= (excess[bad] / g2[bad])[:, None] * G[bad]
            F[g2 == 0.0] = 0.0
        if self.max_speed is not None:
            speed = np.linalg.norm(F, axis=1)
            fast = speed > self.max_speed
            if np.any(fast):
                F[fast] *= (self.max_speed / speed[fast])[:, None]
        return F[0] if single else F

    def corrected_fraction(self, X: np.ndarray) -> float:
        """Share of the points X (N, d) where the CLF projection is active."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        F, w = self._blended(X)
        excess, _ = self._excess(X, F, w)
        return float(np.mean(excess > 0.0))


def rollout(f: Callable[[np.ndarray], np.ndarray], x0, dt_s: float, n_steps: int) -> np.ndarray:
    """x_dⁿ = f(x_dⁿ⁻¹) Δt + x_dⁿ⁻¹ (Duan section 2) from x_d⁰ = x0.

    x0 (d,) → (n_steps + 1, d); x0 (m, d) (m starts at once) → (n_steps + 1, m, d).
    """
    x = np.array(x0, dtype=float)
    if not dt_s > 0 or n_steps < 0:
        raise ImpctlError(f"rollout needs dt > 0 s and n_steps >= 0, got {dt_s}, {n_steps}")
    out = np.empty((n_steps + 1, *x.shape))
    out[0] = x
    for n in range(1, n_steps + 1):
        x = x + dt_s * f(x)
        out[n] = x
    return out


def learn_ds(demos: Sequence[tuple[np.ndarray, np.ndarray]], rng: np.random.Generator, *, chunk_size: int = 100,
             **kwargs) -> ELMDynamicalSystem:
    """Learn f from demonstrations [(position (N, d), velocity (N, d)), ...] fed chunk by chunk in order."""
    if not demos:
        raise ImpctlError("learn_ds needs at least one demonstration")
    if chunk_size < 1:
        raise ImpctlError(f"chunk_size must be >= 1 sample, got {chunk_size}")
    dim = np.asarray(demos[0][0]).shape[1]
    ds = ELMDynamicalSystem(dim, rng, **kwargs)
    for pos, vel in demos:
        for k in range(0, len(pos), chunk_size):
            ds.learn_chunk(pos[k:k + chunk_size], vel[k:k + chunk_size])
    if not ds.trained:
        raise ImpctlError(f"learn_ds: {ds.elm.n_pending} samples in total, fewer than Ñ = {ds.elm.n_hidden} "
                          "hidden nodes; demonstrate longer or use fewer nodes")
    return ds


STABILIZATIONS = ("none", "clf", "constrained_clf")


@dataclass
class MotionModel:
    """A learned motion generator: ``field`` is what reproduction integrates (ẋ_d = field(x_d)).

    ds: the OS-ELM DS (after the constraint re-solve for "constrained_clf"); target: x* (mean
    final point of the demonstrations); stats: training RMSE (units/s), constraint and CLF figures.
    """

    ds: ELMDynamicalSystem
    field: Callable[[np.ndarray], np.ndarray]
    target: np.ndarray
    stabilization: str
    stats: dict


def learn_motion_model(demos: Sequence[tuple[np.ndarray, np.ndarray]], rng: np.random.Generator, *,
                       n_hidden: int = 150, chunk_size: int = 100, ridge: float = 1e-4, weight_scale: float = 2.0,
                       input_scale: float = 0.3, stabilization: str = "constrained_clf",
                       constraint_points: int = 1000, constraint_rate_per_s: float = 0.05,
                       constraint_margin: float | None = None, data_radius: float | None = None,
                       attractor_radius: float | None = None, max_speed_factor: float | None = 1.5) -> MotionModel:
    """Duan 3.2 (OS-ELM, chunk by chunk, input offset = the first sample) plus the named stabilisation.

    demos: [(position (N, d), velocity (N, d)), ...] in the order they were demonstrated.
    stabilization: "none" (the paper's plain DS), "clf" (:class:`StabilizedDS`: data gate, CLF,
    speed cap), "constrained_clf" (:func:`constrain_output_weights` at every 10th demonstration
    sample and ``constraint_points`` points drawn with ``rng`` in the data's bounding box grown by
    ``constraint_margin``, then :class:`StabilizedDS`). Lengths default to fractions of
    ``input_scale`` (the workspace size, units of x): margin and data radius 1/15, attractor radius 1/15.
    """
    if stabilization not in STABILIZATIONS:
        raise ImpctlError(f"stabilization: expected one of {list(STABILIZATIONS)}, got {stabilization!r}")
    if not input_scale > 0:
        raise ImpctlError(f"input_scale must be > 0, got {input_scale}")
    first = np.asarray(demos[0][0], dtype=float)[0]
    elm_rng, constraint_rng = rng.spawn(2)
    ds = learn_ds(demos, elm_rng, chunk_size=chunk_size, n_hidden=n_hidden, input_offset=first,
                  input_scale=input_scale, weight_scale=weight_scale, bias_scale=weight_scale, ridge=ridge)
    X = np.vstack([np.asarray(p, dtype=float) for p, _ in demos])
    V = np.vstack([np.asarray(v, dtype=float) for _, v in demos])
    target = np.mean([np.asarray(p, dtype=float)[-1] for p, _ in demos], axis=0)
    stats = {"train_rmse_raw": float(np.sqrt(np.mean(np.sum((ds(X) - V) ** 2, axis=1)))),
             "n_samples": int(len(X)), "n_chunks": int(ds.elm.n_chunks)}
    margin = input_scale / 15.0 if constraint_margin is None else constraint_margin
    radius = input_scale / 15.0 if data_radius is None else data_radius
    r_att = input_scale / 15.0 if attractor_radius is None else attractor_radius
    if stabilization == "none":
        return MotionModel(ds=ds, field=ds, target=target, stabilization=stabilization, stats=stats)
    if stabilization == "constrained_clf":
        from scipy.spatial import cKDTree

        lo, hi = X.min(axis=0) - margin, X.max(axis=0) + margin
        pts = np.vstack([X[::10], constraint_rng.uniform(lo, hi, (int(constraint_points), X.shape[1]))])
        # required rate at a point: ρ_c, but at most half the demonstration's own approach rate
        # −eₙᵀẋₙ/‖eₙ‖² at the nearest sample (a demonstration that leaves its start slowly is not
        # forced to head straight for x*)
        En = X - target
        demo_rate = np.maximum(0.0, -np.einsum("ni,ni->n", En, V)) / np.maximum(
            np.einsum("ni,ni->n", En, En), 1e-300)
        _, nearest = cKDTree(X).query(pts)
        rates = np.minimum(constraint_rate_per_s, 0.5 * demo_rate[nearest])
        stats["constraints"] = int(len(pts))
        stats["constraints_violated_before"] = constrain_output_weights(ds, target, pts, rate_per_s=rates)
        stats["train_rmse_constrained"] = float(np.sqrt(np.mean(np.sum((ds(X) - V) ** 2, axis=1))))
    vmax = float(np.linalg.norm(V, axis=1).max())
    field = StabilizedDS(ds, target, data_points=X[::5], data_radius=radius, attractor_radius=r_att,
                         max_speed=None if max_speed_factor is None else max_speed_factor * vmax)
    stats["clf_active_fraction_on_data"] = field.corrected_fraction(X)
    return MotionModel(ds=ds, field=field, target=target, stabilization=stabilization, stats=stats)
