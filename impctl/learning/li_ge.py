"""Between-trial learners of the Li/Ge controllers (:mod:`impctl.controllers.li_ge`).

The learned quantities are profiles over the trial's time samples (Li/Ge: Θ̂ᵏ(t), B̂ᵏ(t)
are updated pointwise in t from trial k−1 to trial k; the resetting condition holds: every
trial starts from the same state). Two implementations of the learning law:

``law="current"`` — the paper, literally: eq. (23) uses z̄ᵏ(t) of the CURRENT trial, so it
    is applied inside the controller's step (Θ̂ᵏ(t) = Θ̂ᵏ⁻¹(t) + S⁻¹ξ z̄ᵏ(t) q̈_rᵀ(t), then
    τᵏ(t) uses Θ̂ᵏ(t)); the learner commits the updated profiles after the trial.

``law="previous"`` — discrete-time ILC practice (deviation, engineered): after trial k the
    update at sample i uses the error at sample i + ℓ (lead ℓ ≥ 1: τ(t_i) first shows in
    z̄(t_{i+1}); the continuous-time law never corrects the first samples since z̄(0) = 0):

        Θ̂ᵏ⁺¹(t_i) = Q[ Θ̂ᵏ(t_i) + ρ_i S⁻¹ ξᵏ(t_i) z̄ᵏ(t_{i+ℓ}) q̈_rᵏ(t_i)ᵀ ]     (likewise C, G, B̂)

    with Q an optional zero-phase Butterworth low-pass (``filtfilt``) of the profiles and
    ρ_i = min(1, γ_max/γ_i) a normalisation of the law's effective gain γ_i (torque change
    per unit z̄, :func:`~impctl.controllers.li_ge.li_ge_effective_gain`) to ``gain_bound``
    γ_max. Why a bound: with the feedback K z̄ the closed loop from a torque change to z̄ is
    ≈ −(M s + K)⁻¹ (first order), and the lead-1 P-type update then contracts at every
    frequency iff 0 < γ < 2K (DC factor |1 − γ/K|); section 4's S_G = 0.33 with Gaussians
    that are active (centres on the path) gives γ ≈ 3–6 > 2K = 2, i.e. divergence.

The per-trial metrics (``update``'s dict): max and RMS over the trial of ‖w‖ (eq. (8), N·m,
from the controller's ``impedance_error`` log), of the position error (m, task axes;
joint references: rad) and of z̄ (rad/s), the torque total variation (N·m), and the
size of the learned switching gains.
"""

from __future__ import annotations

import numpy as np

from .. import logged
from ..controllers.li_ge import (
    LiGeHighGainBaseline,
    LiGeNNImpedance,
    li_ge_effective_gain,
    li_ge_increments,
)
from ..exceptions import ImpctlError
from ..logged import IMPEDANCE_ERROR, SLIDING_VARIABLE, SWITCHING_TORQUE, TASK_POSITION_ERROR
from ..metrics import torque_total_variation
from ..registry import register
from .base import Learner, LearnerContext
from .qfilter import QFilter, shift_lead


def _row_gain_inverse(value, n: int, label: str) -> np.ndarray:
    """s⁻¹ per row from a scalar or n diagonal values of S (Li/Ge S_M, S_C, S_G > 0)."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    elif arr.shape == (n, n) and np.allclose(arr, np.diag(np.diag(arr))):
        arr = np.diag(arr).copy()
    if arr.shape != (n,) or not np.all(arr > 0) or not np.all(np.isfinite(arr)):
        raise ImpctlError(
            f"{label}: expected a positive scalar, {n} positive values or a diagonal {n}x{n}, got {value!r}"
        )
    return 1.0 / arr


def li_ge_trial_metrics(trajectory) -> dict:
    """Per-trial figures from a Li/Ge controller's log (see module docstring)."""
    out: dict = {}
    w, e = logged.find(trajectory, IMPEDANCE_ERROR), logged.find(trajectory, TASK_POSITION_ERROR)
    z, sw = logged.find(trajectory, SLIDING_VARIABLE), logged.find(trajectory, SWITCHING_TORQUE)
    if w is not None and len(trajectory):
        wn = np.linalg.norm(w, axis=1)
        out["impedance_error_max_nm"] = float(wn.max())
        out["impedance_error_rms_nm"] = float(np.sqrt(np.mean(wn**2)))
    if e is not None and len(trajectory):
        pn = np.linalg.norm(e, axis=1)
        unit = "m" if trajectory.reference_space == "cartesian" else "rad"
        out[f"task_position_error_max_{unit}"] = float(pn.max())
        out[f"task_position_error_rms_{unit}"] = float(np.sqrt(np.mean(pn**2)))
    if z is not None and len(trajectory):
        zn = np.linalg.norm(z, axis=1)
        out["z_bar_max_radps"] = float(zn.max())
        out["z_bar_rms_radps"] = float(np.sqrt(np.mean(zn**2)))
    if sw is not None and len(trajectory):
        out["switching_torque_max_nm"] = float(np.abs(sw).max())
    if len(trajectory) > 1:
        out["torque_total_variation_nm"] = torque_total_variation(trajectory.tau)
    return out


class _LiGeLearnerBase(Learner):
    controller_class: type = object
    metric_names = (
        "impedance_error_max_nm",
        "impedance_error_rms_nm",
        "task_position_error_max_m",
        "task_position_error_rms_m",
        "task_position_error_max_rad",
        "task_position_error_rms_rad",
        "z_bar_max_radps",
        "z_bar_rms_radps",
        "switching_torque_max_nm",
        "torque_total_variation_nm",
        "profile_change_max",
        "b_hat_max",
        "bounds_max",
    )
    name = ""

    def __init__(
        self,
        context: LearnerContext,
        law: str,
        lead_steps: int,
        q_filter_cutoff_hz: float | None,
        q_filter_order: int,
    ):
        super().__init__(context)
        if law not in ("current", "previous"):
            raise ImpctlError(
                f"learner.params.law: expected 'current' (the paper) or 'previous', got {law!r}"
            )
        if int(lead_steps) < 0 or int(lead_steps) != lead_steps:
            raise ImpctlError(f"learner.params.lead_steps must be an integer >= 0, got {lead_steps}")
        if law == "current" and lead_steps:
            raise ImpctlError(
                "learner.params.lead_steps needs law 'previous' (the current-trial law has no lead)"
            )
        self.law = law
        self.lead = int(lead_steps)
        self._q = QFilter(q_filter_cutoff_hz, q_filter_order, context.control_dt_s)
        self.profiles: dict[str, np.ndarray] | None = None
        self._controller = None
        self._history: list[dict] = []

    def _check_controller(self, controller):
        if not isinstance(controller, self.controller_class):
            raise ImpctlError(
                f"learner {self.name!r} needs a {self.controller_class.__name__} controller, got "
                f"{type(controller).__name__}"
            )

    def _q_filter(self, profile: np.ndarray) -> np.ndarray:
        return self._q(profile)

    def _configure(self, controller) -> None:
        raise NotImplementedError

    def _increments(self, controller) -> dict[str, np.ndarray]:
        raise NotImplementedError

    def prepare(self, controller, k: int) -> None:
        self._check_controller(controller)
        self._controller = controller
        if self.profiles is None:
            self.profiles = {key: np.zeros(shape) for key, shape in controller.profile_shapes().items()}
        self._configure(controller)
        controller.set_profiles(self.profiles)

    def update(self, k: int, trajectory) -> dict:
        controller = self._controller
        if controller is None:
            raise ImpctlError(f"learner {self.name!r}: update() before prepare()")
        metrics = li_ge_trial_metrics(trajectory)
        if trajectory.status != "ok":
            metrics.update({"stop": True, "stop_reason": f"trial {k} diverged: {trajectory.message}"})
            self._history.append(metrics)
            return metrics
        if self.law == "current":
            new = {key: val.copy() for key, val in controller.profiles().items()}
        else:
            inc = self._increments(controller)
            new = {key: self.profiles[key] + inc[key] for key in self.profiles}
        change = 0.0
        for key in new:
            new[key] = self._q_filter(new[key])
            change = max(change, float(np.abs(new[key] - self.profiles[key]).max()))
        self.profiles = new
        metrics["profile_change_max"] = change
        metrics.update(self._learned_sizes())
        self._history.append(metrics)
        return metrics

    def _learned_sizes(self) -> dict:
        return {}

    def result(self) -> dict:
        if not self._history:
            return {}
        key = "impedance_error_max_nm"
        values = [h.get(key, np.inf) for h in self._history]
        best = int(np.argmin(values))
        return {
            "best_trial": best + 1,
            "impedance_error_max_nm_best": float(values[best]),
            "impedance_error_max_nm_first": float(values[0]),
            "impedance_error_max_nm_last": float(values[-1]),
        }


@register("learner", "li_ge_nn")
class LiGeNNLearner(_LiGeLearnerBase):
    """Li/Ge learning law (23) for Θ̂_M, Θ̂_C, Θ̂_G and B̂ (derived signs, see the controller module).

    Params:
        s_m, s_c, s_g: S_M, S_C, S_G (section 4: 0.33, 0.25, 0.33; scalar or per row);
        s_b: S_B (section 4: 0.67; S_B = s_B I₃), or None to keep B̂ at 0 (no switching term);
        law: "current" (the paper) or "previous" (lead, Q-filter, gain bound; module docstring);
        lead_steps: ℓ (samples, law "previous"); q_filter_cutoff_hz / q_filter_order: the
        zero-phase Q-filter of the profiles (None: none); gain_bound: γ_max of the normalised
        law, scalar or per joint row (N·m·s/rad; ≤ 2K for contraction, ≈ K fastest at low
        frequency; None: the raw law). The B̂ update is normalised with the smallest bound.
    """

    controller_class = LiGeNNImpedance
    requires = (LiGeNNImpedance,)
    needs_logged = (IMPEDANCE_ERROR,)
    name = "li_ge_nn"

    def __init__(
        self,
        context: LearnerContext,
        s_m=0.33,
        s_c=0.25,
        s_g=0.33,
        s_b: float | None = 0.67,
        law: str = "current",
        lead_steps: int = 0,
        q_filter_cutoff_hz: float | None = None,
        q_filter_order: int = 2,
        gain_bound: float | list[float] | None = None,
    ):
        super().__init__(context, law, lead_steps, q_filter_cutoff_hz, q_filter_order)
        n = context.nv
        self.s_m_inv = _row_gain_inverse(s_m, n, "learner.params.s_m")
        self.s_c_inv = _row_gain_inverse(s_c, n, "learner.params.s_c")
        self.s_g_inv = _row_gain_inverse(s_g, n, "learner.params.s_g")
        if s_b is None:
            self.s_b_inv = 0.0
        else:
            if not float(s_b) > 0:
                raise ImpctlError(f"learner.params.s_b must be > 0 or null, got {s_b}")
            self.s_b_inv = 1.0 / float(s_b)
        self.gain_bound = None
        if gain_bound is not None:
            if law == "current":
                raise ImpctlError("learner.params.gain_bound needs law 'previous'")
            bound = np.asarray(gain_bound, dtype=float)
            bound = np.full(n, float(bound)) if bound.ndim == 0 else bound
            if bound.shape != (n,) or not np.all(bound > 0) or not np.all(np.isfinite(bound)):
                raise ImpctlError(
                    f"learner.params.gain_bound: expected a positive scalar or {n} positive values "
                    f"(N·m·s/rad) or null, got {gain_bound!r}"
                )
            self.gain_bound = bound

    def _configure(self, controller) -> None:
        if self.law == "current":
            controller.set_learning("current", self.s_m_inv, self.s_c_inv, self.s_g_inv, self.s_b_inv)
        else:
            controller.set_learning("none")

    def _increments(self, controller) -> dict[str, np.ndarray]:
        r = controller.records
        zbar = shift_lead(r["zbar"], self.lead)
        sw = shift_lead(r["switch"], self.lead)
        scale = None
        b_scale = 1.0
        if self.gain_bound is not None:
            gamma = li_ge_effective_gain(
                r["xi_m"],
                r["xi_c"],
                r["xi_g"],
                r["qdd_r"],
                r["qd_r"],
                self.s_m_inv,
                self.s_c_inv,
                self.s_g_inv,
            )
            scale = np.minimum(1.0, self.gain_bound / np.maximum(gamma, 1e-300))
            if self.s_b_inv:
                phi2 = 1.0 + np.sum(r["qdd_r"] ** 2, axis=1) + np.sum(r["qd_r"] ** 2, axis=1)
                b_scale = np.minimum(1.0, self.gain_bound.min() / (self.s_b_inv * phi2))[:, None]
        d_m, d_c, d_g, d_b = li_ge_increments(
            r["xi_m"],
            r["xi_c"],
            r["xi_g"],
            zbar,
            r["qdd_r"],
            r["qd_r"],
            sw,
            self.s_m_inv,
            self.s_c_inv,
            self.s_g_inv,
            self.s_b_inv,
            scale,
        )
        return {"theta_m": d_m, "theta_c": d_c, "theta_g": d_g, "b_hat": d_b * b_scale}

    def _learned_sizes(self) -> dict:
        assert self.profiles is not None  # prepared before any update
        b = self.profiles["b_hat"]
        return {"b_hat_max": [float(x) for x in b.max(axis=0)]}


@register("learner", "li_ge_high_gain")
class LiGeHighGainLearner(_LiGeLearnerBase):
    """Learning of the dynamics' bounds of the baseline "[16]" (reconstruction; see the controller).

    k̂ᵏ_i(t) = k̂ᵏ⁻¹_i(t) + L_ii |z̄ᵏ_i(t)| ψ(t),  L = ``rate`` (section 4: 0.04 I; scalar or per joint).
    ``law``, ``lead_steps``, ``q_filter_*`` as for :class:`LiGeNNLearner`.
    """

    controller_class = LiGeHighGainBaseline
    requires = (LiGeHighGainBaseline,)
    needs_logged = (IMPEDANCE_ERROR,)
    name = "li_ge_high_gain"

    def __init__(
        self,
        context: LearnerContext,
        rate=0.04,
        law: str = "current",
        lead_steps: int = 0,
        q_filter_cutoff_hz: float | None = None,
        q_filter_order: int = 2,
    ):
        super().__init__(context, law, lead_steps, q_filter_cutoff_hz, q_filter_order)
        n = context.nv
        arr = np.asarray(rate, dtype=float)
        arr = np.full(n, float(arr)) if arr.ndim == 0 else arr
        if arr.shape == (n, n) and np.allclose(arr, np.diag(np.diag(arr))):
            arr = np.diag(arr).copy()
        if arr.shape != (n,) or not np.all(arr > 0):
            raise ImpctlError(
                f"learner.params.rate: expected a positive scalar or {n} positive values, got {rate!r}"
            )
        self.rate = arr

    def _configure(self, controller) -> None:
        if self.law == "current":
            controller.set_learning("current", self.rate)
        else:
            controller.set_learning("none")

    def _increments(self, controller) -> dict[str, np.ndarray]:
        r = controller.records
        zbar = shift_lead(r["zbar"], self.lead)
        return {"bounds": (self.rate * np.abs(zbar))[:, :, None] * r["psi"][:, None, :]}

    def _learned_sizes(self) -> dict:
        assert self.profiles is not None  # prepared before any update
        k = self.profiles["bounds"]
        return {"bounds_max": [[float(x) for x in row] for row in k.max(axis=0)]}
