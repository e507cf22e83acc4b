"""Excitation trajectories for identification and their diagnostics.

* Roveda eq. (27) with Table III (identification) or Table V (validation):
  :func:`roveda_excitation` (a :class:`impctl.references.SumOfCosinesReference`).
  Note on eq. (27): the phase of joint j is θ(t) = 2π f1 (1 + cos(2π f2 t)/20) t + φ, whose rate
  θ̇ = 2π f1 (1 + (cos ω2t − ω2 t sin ω2t)/20) GROWS with t (the t·sin term), so the peak joint
  speed grows with the duration: with Table III on the UR10 joint 6 (A = π, f1 = 0.12 Hz) peaks
  at 2.48 rad/s over 30 s, 2.97 rad/s over 60 s and 3.69 rad/s over 120 s (URDF limit 3.2 rad/s).
  :func:`check_excitation` reports this.
* A finite Fourier series (Swevers et al. 1997), :class:`FourierReference`, periodic with period
  T = 2π/ω_f:

      q_j(t) = q0_j + Σ_{l=1..L} a_jl/(ω_f l) sin(ω_f l t) − b_jl/(ω_f l) cos(ω_f l t)

  :func:`fourier_excitation` chooses the coefficients to minimise the condition number of the
  base regressor along the trajectory, with q(0) = q_start and q̇(0) = q̈(0) = 0 (so a robot can
  start it from rest), inside the joint position limits (minus a margin, and at most
  ``max_excursion_rad`` from q_start) and below a fraction of the velocity limits.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize

from ..exceptions import IdentificationError
from ..model import RobotModel
from ..references import Reference, SumOfCosinesReference
from .regressor import RegressorLayout, base_structure, build_regressor, check_robot

__all__ = [
    "FourierReference",
    "fourier_excitation",
    "roveda_excitation",
    "check_excitation",
    "regressor_condition_number",
]


class FourierReference(Reference):
    """Joint-space finite Fourier series (see the module docstring), analytic derivatives.

    Args:
        q0: offset (n,) rad; a, b: coefficients (n, L) in rad/s; period_s: T = 2π/ω_f (s).
    """

    def __init__(self, q0, a, b, period_s: float) -> None:
        self.q0 = np.array(q0, dtype=float)
        self.a = np.array(a, dtype=float)
        self.b = np.array(b, dtype=float)
        if self.q0.ndim != 1 or self.a.shape != self.b.shape or self.a.ndim != 2 or self.a.shape[0] != self.q0.size:
            raise IdentificationError(
                f"FourierReference: expected q0 (n,), a and b (n, L); got {self.q0.shape}, "
                f"{self.a.shape}, {self.b.shape}"
            )
        if not (np.isfinite(period_s) and period_s > 0):
            raise IdentificationError(f"FourierReference: period_s must be > 0 s, got {period_s}")
        self.period_s = float(period_s)
        self.dim = int(self.q0.size)
        self.space = "joint"
        self.n_harmonics = int(self.a.shape[1])
        self._w = 2.0 * math.pi / self.period_s * np.arange(1, self.n_harmonics + 1)  # (L,)

    @property
    def duration(self) -> float:
        return math.inf

    def sample_many(self, t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        wt = t[:, None] * self._w[None, :]  # (N, L)
        s, c = np.sin(wt), np.cos(wt)
        pos = self.q0 + (s / self._w) @ self.a.T - (c / self._w) @ self.b.T
        vel = c @ self.a.T + s @ self.b.T
        acc = (-s * self._w) @ self.a.T + (c * self._w) @ self.b.T
        return pos, vel, acc

    def sample(self, t: float):
        t = self._check_t(t)
        p, v, a = self.sample_many(np.array([t]))
        return p[0], v[0], a[0]

    def to_dict(self) -> dict:
        return {
            "kind": "fourier",
            "q0": self.q0.tolist(),
            "a": self.a.tolist(),
            "b": self.b.tolist(),
            "period_s": self.period_s,
        }


def roveda_excitation(table: str, q0, phase=0.0) -> SumOfCosinesReference:
    """Roveda eq. (27) with Table III (``"III"``) or Table V (``"V"``) around q0 (rad).

    Deviation: q(0) = q0 + A cos φ, so q0 is the centre of the motion, not its start as the
    paper's wording ("starting position") suggests.
    """
    return SumOfCosinesReference.roveda(table, q0, phase)


def regressor_condition_number(
    robot: RobotModel,
    reference: Reference,
    duration_s: float,
    sample_rate_hz: float,
    layout: RegressorLayout | None = None,
) -> dict:
    """2-norm condition number of the base regressor along ``reference`` (raw and column-scaled)."""
    n = check_robot(robot)
    layout = layout or RegressorLayout(n, friction="none")
    structure = base_structure(robot, layout)
    t = np.arange(0.0, duration_s, 1.0 / sample_rate_hz)
    q, v, a = reference.sample_many(t)
    Wb = build_regressor(robot, layout, q, v, a)[:, :, structure.independent].reshape(-1, structure.rank)
    sv = np.linalg.svd(Wb, compute_uv=False)
    norms = np.linalg.norm(Wb, axis=0)
    svs = np.linalg.svd(Wb / np.where(norms > 0, norms, 1.0), compute_uv=False)
    return {
        "condition_number": float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf,
        "condition_number_scaled": float(svs[0] / svs[-1]) if svs[-1] > 0 else math.inf,
        "n_base_parameters": int(structure.rank),
        "layout": layout.to_dict(),
    }


def check_excitation(
    robot: RobotModel,
    reference: Reference,
    duration_s: float,
    sample_rate_hz: float = 100.0,
    layout: RegressorLayout | None = None,
    velocity_fraction: float = 1.0,
) -> dict:
    """Joint ranges, peak speeds and accelerations of ``reference`` over [0, duration_s] against the
    robot's limits, plus the base regressor's condition number. ``violations`` lists every limit
    exceeded (velocity limits scaled by ``velocity_fraction``)."""
    n = check_robot(robot)
    t = np.arange(0.0, duration_s, 1.0 / sample_rate_hz)
    q, v, a = reference.sample_many(t)
    lo, hi = robot.position_limits
    vmax = robot.velocity_limit * velocity_fraction
    names = robot.joint_names
    violations = []
    joints = []
    for j in range(n):
        info = {
            "joint": names[j],
            "q_min_rad": float(q[:, j].min()),
            "q_max_rad": float(q[:, j].max()),
            "q_lower_limit_rad": float(lo[j]),
            "q_upper_limit_rad": float(hi[j]),
            "qd_max_radps": float(np.abs(v[:, j]).max()),
            "qd_limit_radps": float(robot.velocity_limit[j]),
            "qd_max_at_s": float(t[np.argmax(np.abs(v[:, j]))]),
            "qdd_max_radps2": float(np.abs(a[:, j]).max()),
        }
        joints.append(info)
        if info["q_min_rad"] < lo[j] or info["q_max_rad"] > hi[j]:
            violations.append(
                f"joint {j + 1} ({names[j]}): position range [{info['q_min_rad']:.3f}, "
                f"{info['q_max_rad']:.3f}] rad outside the limits [{lo[j]:.3f}, {hi[j]:.3f}] rad"
            )
        if info["qd_max_radps"] > vmax[j]:
            over = np.flatnonzero(np.abs(v[:, j]) > vmax[j])
            violations.append(
                f"joint {j + 1} ({names[j]}): peak speed {info['qd_max_radps']:.3f} rad/s exceeds "
                f"{vmax[j]:.3f} rad/s (first at t = {t[over[0]]:.2f} s)"
            )
    cond = regressor_condition_number(robot, reference, duration_s, sample_rate_hz, layout)
    return {
        "duration_s": float(duration_s),
        "sample_rate_hz": float(sample_rate_hz),
        "joints": joints,
        "violations": violations,
        **cond,
    }


def _rest_projection(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Project coefficients onto q̇(0) = 0 (Σ_l a_l = 0) and q̈(0) = 0 (Σ_l l b_l = 0)."""
    L = a.shape[1]
    ell = np.arange(1, L + 1, dtype=float)
    a = a - a.mean(axis=1, keepdims=True)
    b = b - (b @ ell)[:, None] * ell[None, :] / (ell @ ell)
    return a, b


def fourier_excitation(
    robot: RobotModel,
    rng: np.random.Generator,
    *,
    n_harmonics: int = 5,
    period_s: float = 10.0,
    q_start=None,
    position_margin_rad: float = 0.1,
    max_excursion_rad: float = math.pi / 2,
    velocity_fraction: float = 0.8,
    layout: RegressorLayout | None = None,
    n_candidates: int = 20,
    optimize: bool = True,
    max_iterations: int = 30,
    design_rate_hz: float = 10.0,
) -> tuple[FourierReference, dict]:
    """A Fourier excitation (see the module docstring) and a report (condition numbers, limits).

    Random candidates (coefficients ~ N(0, 1) rad/s, projected on the rest constraints and scaled
    joint by joint into the position and velocity bounds); the best by condition number of the
    base regressor (sampled at ``design_rate_hz``) is refined by L-BFGS-B on log cond (the
    scaling into the bounds is applied inside the objective, so every iterate is feasible).
    """
    n = check_robot(robot)
    L = int(n_harmonics)
    if L < 1:
        raise IdentificationError(f"n_harmonics must be >= 1, got {n_harmonics}")
    layout = layout or RegressorLayout(n, friction="none")
    structure = base_structure(robot, layout)
    q_start = np.array(robot.q_home if q_start is None else q_start, dtype=float)
    lo, hi = robot.position_limits
    up = np.minimum(hi - position_margin_rad - q_start, max_excursion_rad)
    down = np.minimum(q_start - (lo + position_margin_rad), max_excursion_rad)
    if np.any(up <= 0) or np.any(down <= 0):
        raise IdentificationError(f"q_start {q_start.tolist()} is within {position_margin_rad} rad of a joint limit")
    vmax = robot.velocity_limit * velocity_fraction
    t_design = np.arange(0.0, period_s, 1.0 / design_rate_hz)
    w = 2.0 * math.pi / period_s * np.arange(1, L + 1)
    st, ct = np.sin(t_design[:, None] * w), np.cos(t_design[:, None] * w)

    def feasible(x):
        a, b = _rest_projection(x[: n * L].reshape(n, L), x[n * L :].reshape(n, L))
        q_rel = (st / w) @ a.T - ((ct - 1.0) / w) @ b.T  # q − q_start (q(0) = q_start)
        vel = ct @ a.T + st @ b.T
        scale = np.ones(n)
        with np.errstate(divide="ignore"):
            scale = np.minimum(scale, up / np.maximum(q_rel.max(axis=0), 1e-12))
            scale = np.minimum(scale, down / np.maximum(-q_rel.min(axis=0), 1e-12))
            scale = np.minimum(scale, vmax / np.maximum(np.abs(vel).max(axis=0), 1e-12))
        return a * scale[:, None], b * scale[:, None]

    def make(a, b):
        q0 = q_start + (b / w).sum(axis=1)
        return FourierReference(q0, a, b, period_s)

    def log_cond(x, t=t_design):
        ref = make(*feasible(x))
        q, v, acc = ref.sample_many(t)
        Wb = build_regressor(robot, layout, q, v, acc)[:, :, structure.independent].reshape(-1, structure.rank)
        sv = np.linalg.svd(Wb, compute_uv=False)
        return float(np.log(sv[0] / max(sv[-1], 1e-300)))

    candidates = [rng.standard_normal(2 * n * L) for _ in range(max(1, int(n_candidates)))]
    scores = [log_cond(x) for x in candidates]
    best = int(np.argmin(scores))
    x = candidates[best]
    history = {
        "random_candidates": len(candidates),
        "best_random_condition_number": float(np.exp(scores[best])),
    }
    if optimize:
        res = minimize(log_cond, x, method="L-BFGS-B", options={"maxiter": int(max_iterations)})
        if res.fun < scores[best]:
            x = res.x
        history.update(
            optimizer_iterations=int(res.nit),
            optimizer_evaluations=int(res.nfev),
            optimized_condition_number_design=float(np.exp(res.fun)),
        )
    ref = make(*feasible(x))
    report = check_excitation(robot, ref, period_s, sample_rate_hz=100.0, layout=layout)
    report.update(history)
    report["n_harmonics"] = L
    report["period_s"] = float(period_s)
    return ref, report
