"""Roveda et al.: iterative learning with reinforcement of joint friction and of force tracking.

Three learners, all driven by :func:`impctl.learning.runner.run_trials`:

``roveda_friction`` — :class:`RovedaFrictionLearner`, section III, eqs. (3)–(10)
    Needs :class:`~impctl.controllers.roveda.RovedaFrictionImpedance`, which logs the error
    function E(:, t) = Jᵀ(q) h_f,c, h_f,c = −K Δx, Δx = x − x^d (eqs. (3)–(5)); E ≈ h_f − ĥ_f
    is the uncompensated friction torque (sign derivation in that module). After trial k:

        R(i, k) = rms_t E(i, t)                          (6)   N·m, per joint
        S       = sign(R(:, k) − R(:, k−1))              (7)
        L       = diag(R(:, k)) diag(S) G                (8)   [l, m]
        F_p     ← F_p − L                                (9)
        P(k)    = (1/l) Σ_i R(i, k)                      (10)

    Iteration numbering follows the paper: runner trial 1 is the paper's k = 0, run with
    F_p^0 = 0 (no compensation); its R(:, 0) gives the learning gain of section V-A,

        G = diag(R(:, 0))⁻¹ F̄_p κ_f,

    and iteration k = 1 runs with ``initial_params`` (V-A: "First iteration ... imposing F_p on
    the basis of results in Table IV"). The friction model is the exponential model of eq. (25)
    (m = 4 parameters per joint, :class:`impctl.friction.Exponential`; the Stribeck reading by
    default, see that class). Table IV's viscous/Coulomb pair maps to it as η1 = ᾱ1,
    η2 = η3 = ᾱ2 (so the exponential term starts at 0), η4 = ``eta4_s_per_rad``; the prior F̄_p
    defaults to the same values. With one learning direction S per joint, every parameter of a
    joint moves by the same fraction κ_f R(i,k)/R(i,0) of its prior: the rule tunes one scale per
    joint along F̄_p (η2 − η3 stays 0 when it starts at 0).

    Exit strategies (section III-A): P(k) < ρ (success), n iterations, σ consecutive iterations
    without improving the minimum P. Divergence (instability or over-compensated friction):
    the simulator reports a diverged trial, or P(k) > ``divergence_ratio`` × min P so far (the
    paper gives no number; this is our criterion). Then G ← λG and the next iteration uses
    λ F_p(k−1) (F_p of the iteration before the diverged one, as the paper words it). The best
    iteration's parameters (minimum P, diverged trials excluded) are the result.

    Deviations: the updated parameters are projected onto F_p ≥ 0 (the exponential model needs
    non-negative parameters to stay passive; the paper does not say); S = 0 when R did not
    change (numpy's sign).

``friction_least_squares`` — :class:`FrictionLeastSquaresLearner` (beyond the paper)
    Same data, same model: after each trial, the samples e(:, t) + ĥ_f,k(q̇(t)) ≈ h_f(q̇(t))
    (the friction the trial saw) are fitted by bounded nonlinear least squares
    (``scipy.optimize.least_squares``, analytic Jacobian of :class:`Exponential`) to the same
    exponential model, with a small ridge term toward the current estimate for parameters the
    trial does not excite. The fitted parameters are used in the next trial (relaxation 1 by
    default). Same first trial (no compensation), same stop rules and divergence handling
    (revert to the best parameters and scale the relaxation by λ). The samples e are, by
    default (``signal="mapped"``), the paper's E mapped back to joint torques,
    r = M̂ J⁻¹ M⁻¹ J⁻ᵀ E (same Δx and J, plus the granted model; derivation in
    :class:`~impctl.controllers.roveda.RovedaFrictionImpedance`): E itself is not h_f − ĥ_f on a
    closed loop whose target inertia M differs from the arm's, and a fit to E
    (``signal="E"``) over-compensates the wrist and diverges (measured: see the benchmark).
    The paper's rule takes ``signal="mapped"`` too (our variant; default "E").

    Joint-sensor noise (issue #14, benchmarks/learner_noise.py): the fit regresses on the
    MEASURED q̇, so velocity noise biases it (errors in the variables: the viscous slope is
    attenuated, the Coulomb step smeared) and the pose noise in E adds to the residual. Option
    ``signal_filter_cutoff_hz`` (Hz; default null: the raw samples) low-passes V and the samples
    without phase lag before the fit (Butterworth, ``filtfilt``; the V-A motion is a cycloid of
    8 s, its velocity lies below 1 Hz), both with the same filter so the pairs (V, Y) stay aligned.
    It removes the bias of the fit itself (tested), but on ur10_friction_learning it does not
    change the closed-loop result (measured: 0.67 vs 0.77 mm at σ_q = 1e-4 rad, 2.08 vs 2.24 mm
    at 1e-3, one seed): there the floor is the impedance loop's own response to the noise (with
    the TRUE friction model compensated: 1.29 and 5.64 mm), so it is off by default.

``roveda_force_tracking`` — :class:`RovedaForceTrackingLearner`, section IV, eqs. (14)–(24)
    Needs :class:`~impctl.controllers.roveda.RovedaForceTrackingImpedance` (set-point law (15),
    G_d by (20)). After each trial, from the logged pressing force f(t):

        f_s  = mean of f over the last ``steady_window_s``        steady-state force (N)
        R_Gp = f^d / f_s − 1                                     (17)
        G_p  ← G_p + G_Gp R_Gp                                   (18)
        ξ_c  = δ / √(δ² + 4π²),  δ = ln(a_1 / a_2)              (21)
        R_ξ  = 1 − ξ_c                                           (22)
        ξ    ← ξ + G_ξ R_ξ                                       (23)
        P_Gp = (f^d − f_s) / f^d                                 (19)
        P_ξ  = (f^d − f_max) / f^d                               (24)

    with a_1, a_2 the first two force peaks after contact, measured from the steady state
    (a_i = f_p^i − f_s; the logarithmic decrement is defined on amplitudes about the
    equilibrium — the paper's "f_p^1 / f_p^2" read with raw forces would give ξ_c ≈ 0.02 for
    any visible ringing around 10 N). Peaks smaller than ``peak_min_amplitude_n`` are ignored.
    With fewer than two peaks (our extension, the paper does not say): one peak → ξ_c from the
    overshoot of the step from the force at contact detection to f_s,
    ξ_c = −ln(OS)/√(π² + ln² OS); none → ξ_c = 1 (no overshoot: critically damped or more,
    R_ξ = 0). Exit (Remark 3): |P_Gp| ≤ ``tolerance_gp`` (0.1) and |P_ξ| ≤ ``tolerance_xi``
    (0.05). The absolute value on P_ξ is our reading: P_ξ < 0 is an overshoot, and Remark 3
    calls 0.05 "the admissible difference between maximum force and target force"; a one-sided
    "P_ξ ≤ 0.05" would accept any overshoot. On exit the gains are not updated: the learned
    result is the exit trial's G_p and ξ.

    Robustness to F/T-sensor noise (our deviations, issue #14; ``force_filter_cutoff_hz: null``
    restores the literal estimates, ``damping_ratio_max: null`` the unbounded (23)). With 0.2 N of
    white noise on a 125 Hz force the literal estimates fail: noise wiggles are taken as the force
    peaks (a_2 > a_1 gives ξ_c < 0, R_ξ > 1 and ξ grows ≈ 10 per trial), and f_max carries the
    noise's own maximum (≈ +4σ, so |P_ξ| ≤ 0.05 is out of reach).

    Why ξ ran to ≈ 42 on the bare UR10 even with filtered estimates (measured, issue #14): the
    noise the learner sees is not only the sensor's. The impedance of appendix B feeds the measured
    wrench back to shape the arm's inertia to M (eq. (30)'s −Jᵀh and (32)'s M⁻¹h); a sensor error n
    then drives the tool with (M Λ⁻¹ − I) n. Along the contact normal of the bare UR10 at q0 the
    granted model gives (Λ⁻¹)_xx = 1/0.62 kg, so M (Λ⁻¹)_xx − 1 ≈ 15 for M = 10 kg: 0.2 N of sensor
    noise makes the TRUE force fluctuate 0.55–0.75 N rms, mostly below 3 Hz (with 0.1 kg·m² of
    armature per joint the factor is ≈ 1). That fluctuation is real, passes any low-pass that keeps
    the 1–6 Hz contact mode, and ξ hardly changes it (force rms 0.70 N at ξ = 1, 0.54 N at ξ = 15–25,
    0.61 N at 40). The old threshold (4σ of the force ABOVE the 10 Hz cut-off) did not cover it, so
    its slow peaks were read as ringing, ξ grew by ≈ 10 per trial, and exit came only once ξ had
    driven the sampled loop into a 12–25 Hz oscillation whose power inflated that same threshold.
    The estimates are now:
    - f is low-passed without phase lag (Butterworth, ``filtfilt``, ``force_filter_cutoff_hz``,
      default 10 Hz: the contact modes are ≈ 1–6 Hz for plate stiffness 1e3–2e4 N/m; equal
      attenuation of both peaks leaves their ratio, hence eq. (21), unchanged);
    - the sensor's noise σ̂ from the samples BEFORE contact was detected (free space: the measured
      force is the noise), 1.4826 MAD of the first differences / √2 (robust to light touches during
      the approach); it cannot be inflated by what the contact loop does;
    - the loop's own force fluctuation σ_fl: robust σ (1.4826 MAD about a straight line) of the
      filtered force over the second half of the contact phase;
    - the resolution r = max(``peak_min_amplitude_n``, ``peak_noise_sigmas`` · max(g σ̂, σ_fl)), g the
      filter's white-noise gain: an overshoot or peak must exceed r to count;
    - f_s (17), (19): the mean of the filtered force over the settled half of the contact phase
      (at least ``steady_window_s``; the last 0.5 s alone sits on a slow fluctuation, ±0.5 N);
    - the peaks of (21) and f_max of (24) are taken from the step response's successive LOBES
      (:func:`response_lobes`: excursions above f_s, one ending when the force falls below
      f_s − max(g σ̂, σ_fl)), not from the whole trial: a_1 = the first lobe (the step's overshoot),
      a_2 = the next; f_max = f_s + a_1 if a_1 > r, else f_s. Deviation from (24), which takes the
      trial's maximum: under noise that is the fluctuation's extreme (it grows with the trial's
      length), which ξ does not govern; (16) is about the transient;
    - (23) is projected onto [0, ξ_max], ξ_max = √(M/K) / (2T) (``damping_ratio_max: auto``; M, K
      the controller's target inertia and stiffness along the force axis, T the control period).
      Derivation: in contact the command holds the acceleration −(G_d/M) ẋ for one period, so the
      velocity changes per period by 1 − G_d T / M; the damping acts as damping (ẋ decays without
      reversing its sign every period) only while G_d T / M ≤ 1, with (20) G_d = 2ξ√(KM). For V-B's
      M = 10 kg, K = 100 N/m at 125 Hz: ξ_max = 19.8 (by the same argument the sampled loop is unstable
      beyond 39.5, where the unbounded rule took ξ). The critical value of (16) for the coupled system (14),
      ξ_crit = √(1 + K_e/K) for D_e = 0 (√(1 + K_e/K)·√(1 + m_e/M) if a part of mass m_e moves with
      the tool), is 3.3–14 for K_e = 1e3–2e4 N/m (8.5 with the scenario's 5 kg plate at 5e3 N/m,
      where the armature robot settles at 9.2–10.6): inside [0, ξ_max];
    - the correction of G_p per trial is bounded: f^d / f_s is clipped to
      [1 / ``force_ratio_max``, ``force_ratio_max``] in (17) (a trial that lost contact,
      f_s ≈ 0, otherwise multiplies G_p by hundreds and the next trial diverges).
    What this cannot do: on the bare UR10 the resolution r is 2–3.5 N at 0.2 N of noise (20–35 % of
    f_d): Remark 3's 5 % bar on the peak is then judged at r, and the exit message says so. The true
    force keeps fluctuating by the loop's (M Λ⁻¹ − I) n whatever G_p and ξ; only the controller's
    target inertia (or the arm's own, e.g. rotor inertia) changes that.

Simulation notes (UR10 with Table I friction, measured; see benchmarks/roveda_reproduction.py):
Table I's friction on the example-robot-data UR10 is stiff compared with the link inertias
(M₆₆ ≈ 5.7e-4 kg·m² carries η1 = 3.49 N·m·s/rad and, with the tanh smoothing v_s = 0.01 rad/s,
a Coulomb slope η3/v_s = 100 N·m·s/rad). An EXPLICIT fixed-step friction update needs
h < 2/(M⁻¹₆₆ c): at physics_dt = 1 ms the state diverges within 16 ms; at 0.1 ms joint 6 sits in
a numerical limit cycle at ±0.142 rad/s. Until issue #12 the scenarios therefore added 0.1 kg·m²
of rotor inertia per joint and ran physics at 0.25 ms. The simulator now integrates friction
implicitly (linearised in the velocity update, :mod:`impctl.sim.plant`), and the UR10 scenarios
run the robot as loaded at control_dt = 8 ms (the paper's 125 Hz) and physics_dt = 1 ms.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from .. import logged
from ..controllers.base import AcceptsFriction, TracksForce
from ..exceptions import ImpctlError
from ..friction import Exponential, ViscousCoulomb
from ..logged import CONTACT_FORCE, FRICTION_ERROR_TORQUE, FRICTION_RESIDUAL_TORQUE, IN_CONTACT
from ..metrics import find_peaks_above, logarithmic_decrement_damping
from ..registry import register
from .base import Learner, LearnerContext

_PARAMS = ("eta1", "eta2", "eta3", "eta4")


# --------------------------------------------------------------------------------------------------
# friction parameters: [l, m] arrays of the exponential model (η1..η4 per joint)
# --------------------------------------------------------------------------------------------------


def table_iv_exponential_params(eta4_s_per_rad: float = 100.0) -> np.ndarray:
    """Roveda Table IV (viscous ᾱ1 N·m·s/rad, Coulomb ᾱ2 N·m) as exponential-model parameters,
    shape (6, 4): η1 = ᾱ1, η2 = η3 = ᾱ2, η4 = ``eta4_s_per_rad`` (irrelevant while η2 = η3)."""
    vc = ViscousCoulomb.roveda_table_iv()
    n = vc.n_joints
    return np.column_stack([vc.viscous, vc.coulomb, vc.coulomb, np.full(n, float(eta4_s_per_rad))])


def _params_matrix(value, n: int, label: str, eta4: float) -> np.ndarray:
    """(n, 4) parameters from "roveda_table_iv", "zeros", a mapping {eta1..eta4: list | number},
    or an (n, 4) nested list."""
    if isinstance(value, str):
        if value == "roveda_table_iv":
            if n != 6:
                raise ImpctlError(f"{label}: 'roveda_table_iv' holds the 6 joints of a UR10, "
                                  f"the robot has {n}")
            return table_iv_exponential_params(eta4)
        if value == "zeros":
            return np.zeros((n, 4))
        raise ImpctlError(f"{label}: expected 'roveda_table_iv', 'zeros', a mapping eta1..eta4 or an "
                          f"({n}, 4) list, got {value!r}")
    if isinstance(value, Mapping):
        unknown = sorted(set(value) - set(_PARAMS))
        missing = [p for p in _PARAMS if p not in value]
        if unknown or missing:
            raise ImpctlError(f"{label}: expected the keys {', '.join(_PARAMS)}; "
                              f"unknown: {unknown or 'none'}, missing: {missing or 'none'}")
        cols = []
        for p in _PARAMS:
            col = np.broadcast_to(np.asarray(value[p], dtype=float), (n,)) if np.ndim(value[p]) == 0 \
                else np.asarray(value[p], dtype=float)
            if col.shape != (n,):
                raise ImpctlError(f"{label}.{p}: expected one number or {n} values, got shape {col.shape}")
            cols.append(col)
        arr = np.column_stack(cols)
    else:
        arr = np.asarray(value, dtype=float)
        if arr.shape != (n, 4):
            raise ImpctlError(f"{label}: expected shape ({n}, 4) (eta1..eta4 per joint), got {arr.shape}")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise ImpctlError(f"{label}: parameters must be finite and >= 0, got {arr.tolist()}")
    return arr.copy()


def exponential_from_matrix(F: np.ndarray, smoothing_velocity: float = 1e-2,
                            literal_eq25: bool = False) -> Exponential:
    """The :class:`Exponential` model of an (l, 4) parameter matrix [η1, η2, η3, η4] per joint."""
    F = np.asarray(F, dtype=float)
    return Exponential(eta1=F[:, 0], eta2=F[:, 1], eta3=F[:, 2], eta4=F[:, 3],
                       smoothing_velocity=smoothing_velocity, literal_eq25=literal_eq25)


_SIGNALS = {"E": FRICTION_ERROR_TORQUE, "mapped": FRICTION_RESIDUAL_TORQUE}
"""The learning signals by name → the logged role (:mod:`impctl.logged`) that carries them."""


def _error_function(trajectory, nv: int, who: str, signal: str = "E") -> np.ndarray:
    role = _SIGNALS[signal]
    E = logged.find(trajectory, role)
    if E is None:
        declared = (getattr(trajectory, "metadata", None) or {}).get("logged", [])
        raise ImpctlError(f"learner {who!r} needs the error function logged by its controller "
                          f"(role {role!r}, e.g. 'roveda_friction_impedance'); the trajectory's controller "
                          f"declared: {', '.join(e['name'] for e in declared) or 'none'}")
    E = np.asarray(E, dtype=float)
    if E.ndim != 2 or E.shape[1] != nv or E.shape[0] == 0:
        raise ImpctlError(f"learner {who!r}: expected E of shape (N, {nv}), got {E.shape}")
    return E


def _optional_count(label: str, value) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or int(value) != value or value < 1:
        raise ImpctlError(f"learner.params.{label}: expected an integer >= 1 or null, got {value!r}")
    return int(value)


def _check_positive(label: str, value, *, allow_zero=False, upper=None) -> float:
    try:
        v = float(value) if not isinstance(value, bool) else math.nan
    except (TypeError, ValueError):
        v = math.nan
    ok = math.isfinite(v) and (v >= 0 if allow_zero else v > 0) and (upper is None or v <= upper)
    if not ok:
        rng = f"{'>= 0' if allow_zero else '> 0'}" + (f" and <= {upper}" if upper is not None else "")
        raise ImpctlError(f"learner.params.{label}: expected a finite number {rng}, got {value!r}")
    return v


class _FrictionLearnerBase(Learner):
    """Shared bookkeeping: reward history, best iteration, exit strategies, divergence test."""

    requires = (AcceptsFriction,)
    needs_logged = (FRICTION_ERROR_TORQUE,)

    def __init__(self, context: LearnerContext, tolerance_rho_nm: float, patience_sigma: int | None,
                 max_iterations_n: int | None, divergence_ratio: float, reduction_lambda: float,
                 smoothing_velocity_radps: float, literal_eq25: bool, signal: str):
        super().__init__(context)
        self.nv = context.nv
        if signal not in _SIGNALS:
            raise ImpctlError(f"learner.params.signal: expected one of {', '.join(_SIGNALS)}, got {signal!r}")
        self.signal = signal
        self.rho = _check_positive("tolerance_rho_nm", tolerance_rho_nm, allow_zero=True)
        self.sigma = _optional_count("patience_sigma", patience_sigma)
        self.n_max = _optional_count("max_iterations_n", max_iterations_n)
        self.divergence_ratio = _check_positive("divergence_ratio", divergence_ratio)
        if self.divergence_ratio <= 1.0:
            raise ImpctlError(f"learner.params.divergence_ratio: expected a number > 1, "
                              f"got {divergence_ratio!r}")
        self.lam = _check_positive("reduction_lambda", reduction_lambda, upper=1.0)
        self.vs = _check_positive("smoothing_velocity_radps", smoothing_velocity_radps)
        self.literal = bool(literal_eq25)
        self.used: dict[int, np.ndarray] = {}     # trial k -> F_p used (l, 4)
        self.P_both: dict[int, dict] = {}
        self.R: dict[int, np.ndarray] = {}
        self.P: dict[int, float] = {}
        self.next_F = np.zeros((self.nv, 4))       # F_p^0 = 0
        self.best_k: int | None = None
        self.since_best = 0

    # -- helpers
    def model_of(self, F: np.ndarray) -> Exponential:
        return exponential_from_matrix(F, self.vs, self.literal)

    def prepare(self, controller, k: int) -> None:
        if not isinstance(controller, AcceptsFriction):
            raise ImpctlError(f"learner {self.registered_name!r} needs a controller with set_friction "
                              f"(e.g. 'roveda_friction_impedance'); got {type(controller).__name__}")
        F = self.next_F.copy()
        self.used[k] = F
        controller.set_friction(None if not np.any(F) else self.model_of(F))

    def _rewards(self, k: int, trajectory):
        """R (6) and P (10) of the learning signal; also P of both signals for comparison."""
        E = _error_function(trajectory, self.nv, self.registered_name, self.signal)
        R = np.sqrt(np.mean(E**2, axis=0))          # Roveda eq. (6)
        P = float(np.mean(R))                        # Roveda eq. (10)
        self.R[k], self.P[k] = R, P
        both = {}
        for name, key in (("P_E", "E"), ("P_mapped", "mapped")):
            X = E if key == self.signal else logged.find(trajectory, _SIGNALS[key])
            both[name] = None if X is None else float(np.mean(np.sqrt(np.mean(np.asarray(X) ** 2, axis=0))))
        self.P_both[k] = both
        return E, R, P

    def _is_diverged(self, k: int, trajectory, P: float) -> bool:
        if trajectory.status != "ok" or not math.isfinite(P):
            return True
        return self.best_k is not None and P > self.divergence_ratio * self.P[self.best_k]

    def _divergence_reason(self, k: int, trajectory, P: float) -> str:
        if trajectory.status != "ok":
            return f"the simulation diverged ({trajectory.message})"
        if not math.isfinite(P):
            return "the reward P is not finite"
        assert self.best_k is not None  # the divergence rule compares with the best trial
        return (f"learner divergence rule: P = {P:.4g} N·m > divergence_ratio {self.divergence_ratio:g} × "
                f"min P {self.P[self.best_k]:.4g} N·m (trial {self.best_k})")

    def _track_best(self, k: int, diverged: bool, P: float) -> None:
        if not diverged and (self.best_k is None or P < self.P[self.best_k]):
            self.best_k, self.since_best = k, 0
        else:
            self.since_best += 1

    def _stop(self, k: int, diverged: bool, P: float) -> dict:
        it = k - 1
        if not diverged and P < self.rho:
            return {"stop": True, "stop_reason": f"P = {P:.6g} N·m < rho = {self.rho:g} at iteration {it}"}
        if self.n_max is not None and it >= self.n_max:
            return {"stop": True, "stop_reason": f"reached n = {self.n_max} iterations"}
        if self.sigma is not None and self.since_best >= self.sigma and self.best_k is not None:
            return {"stop": True, "stop_reason": (f"{self.sigma} iterations without improving min P "
                                                  f"(best iteration {self.best_k - 1})")}
        return {}

    def best_parameters(self) -> np.ndarray:
        """(l, 4) parameters of the best iteration (minimum P), or F_p^0 before any trial."""
        if self.best_k is None:
            return np.zeros((self.nv, 4))
        return self.used[self.best_k].copy()

    def best_friction(self) -> Exponential:
        return self.model_of(self.best_parameters())

    def result(self) -> dict:
        if self.best_k is None:
            return {}
        return {
            "best_iteration": self.best_k - 1,
            "best_trial": self.best_k,
            "P_best_nm": self.P[self.best_k],
            "P_no_compensation_nm": self.P.get(1),
            "P_ratio_best_to_no_compensation": (self.P[self.best_k] / self.P[1]) if self.P.get(1) else None,
            "F_p_best": self.best_parameters().tolist(),
            "F_p_columns": list(_PARAMS),
            "smoothing_velocity_radps": self.vs,
        }


@register("learner", "roveda_friction")
class RovedaFrictionLearner(_FrictionLearnerBase):
    """Roveda section III friction learning (eqs. (6)–(10)); see the module docstring.

    Params: initial_params F_p for iteration 1 ("roveda_table_iv", "zeros", a mapping
    eta1..eta4 or an (l, 4) list); prior_params F̄_p of G ("initial" or the same forms);
    eta4_s_per_rad (η4 of the Table IV mapping, s/rad); kappa_f κ_f (V-A: 0.01–0.1);
    reduction_lambda λ (V-A: 0.5); tolerance_rho_nm ρ (N·m); patience_sigma σ (iterations);
    max_iterations_n n; divergence_ratio (P > ratio × min P counts as divergence);
    smoothing_velocity_radps v_s and literal_eq25 of the estimate's model; signal ("E", the
    paper's, or "mapped").
    Metrics per trial: iteration, P (N·m), R (l values, N·m), F_p (l × 4, the parameters
    USED in the trial), S, diverged, G_scale (product of the λ reductions), P_E and P_mapped
    (P of both signals, for comparisons across signals).
    """
    metric_names = ("iteration", "P", "R", "F_p", "S", "diverged", "divergence_reason", "G_scale", "P_E", "P_mapped")

    def __init__(self, context: LearnerContext, initial_params: str | dict | list = "roveda_table_iv",
                 prior_params: str | dict | list = "initial", eta4_s_per_rad: float = 100.0,
                 kappa_f: float = 0.1, reduction_lambda: float = 0.5, tolerance_rho_nm: float = 0.0,
                 patience_sigma: int | None = 5, max_iterations_n: int | None = None,
                 divergence_ratio: float = 2.0, smoothing_velocity_radps: float = 0.01,
                 literal_eq25: bool = False, signal: str = "E"):
        super().__init__(context, tolerance_rho_nm, patience_sigma, max_iterations_n, divergence_ratio,
                         reduction_lambda, smoothing_velocity_radps, literal_eq25, signal)
        eta4 = _check_positive("eta4_s_per_rad", eta4_s_per_rad, allow_zero=True)
        self.F_init = _params_matrix(initial_params, self.nv, "learner.params.initial_params", eta4)
        if isinstance(prior_params, str) and prior_params == "initial":
            self.F_prior = self.F_init.copy()
        else:
            self.F_prior = _params_matrix(prior_params, self.nv, "learner.params.prior_params", eta4)
        self.kappa = _check_positive("kappa_f", kappa_f)
        self.G: np.ndarray | None = None
        self.G_scale = 1.0

    def update(self, k: int, trajectory) -> dict:
        E, R, P = self._rewards(k, trajectory)
        S = np.zeros(self.nv)
        if k == 1:
            diverged = trajectory.status != "ok" or not math.isfinite(P)
            if diverged:
                raise ImpctlError(f"learner 'roveda_friction': the first trial (no friction compensation, "
                                  f"F_p^0 = 0) diverged ({trajectory.message}); G cannot be set from R(:, 0)")
            # Roveda V-A: G = diag(R(:, 0))⁻¹ F̄_p κ_f (a joint with R = 0 is not excited: G = 0)
            inv = np.divide(1.0, R, out=np.zeros_like(R), where=R > 0)
            self.G = inv[:, None] * self.F_prior * self.kappa
            self.next_F = self.F_init.copy()
        else:
            diverged = self._is_diverged(k, trajectory, P)
            if diverged:
                assert self.G is not None  # set after the first trial
                self.G = self.lam * self.G
                self.G_scale *= self.lam
                self.next_F = self.lam * self.used[k - 1]
            else:
                S = np.sign(R - self.R[k - 1])                 # Roveda eq. (7)
                L = (R * S)[:, None] * self.G                   # Roveda eq. (8)
                self.next_F = np.maximum(self.used[k] - L, 0.0)  # Roveda eq. (9), projected on F_p >= 0
        self._track_best(k, diverged, P)
        out = {"iteration": k - 1, "P": P, "R": R.tolist(), "F_p": self.used[k].tolist(), "S": S.tolist(),
               "diverged": bool(diverged), "G_scale": self.G_scale, **self.P_both[k]}
        if diverged:
            out["divergence_reason"] = self._divergence_reason(k, trajectory, P)
        out.update(self._stop(k, diverged, P))
        return out


@register("learner", "friction_least_squares")
class FrictionLeastSquaresLearner(_FrictionLearnerBase):
    """Least-squares fit of the exponential friction model to each trial's E samples (beyond
    the paper; see the module docstring).

    Params: eta4_init_s_per_rad (η4 of the first fit's starting point, s/rad); ridge
    (weight of ‖(θ − θ_k)/scale‖², relative to the number of samples); relaxation (fraction of the
    fitted change applied, (0, 1]); reduction_lambda, tolerance_rho_nm, patience_sigma,
    max_iterations_n, divergence_ratio, smoothing_velocity_radps, literal_eq25 as in
    ``roveda_friction``; signal ("mapped" default, or "E"); signal_filter_cutoff_hz (Hz or null:
    the zero-phase low-pass of the fit's samples, see the module docstring). Metrics: iteration, P, R, F_p
    (used), diverged, fit_cost_nm2 (sum over joints of the mean squared fit residual, ridge
    included), P_E and P_mapped.
    """
    metric_names = ("iteration", "P", "R", "F_p", "diverged", "divergence_reason", "fit_cost_nm2", "P_E", "P_mapped")

    # scale of each parameter column for the ridge term: N·m·s/rad, N·m, N·m, s/rad
    _SCALE = np.array([1.0, 1.0, 1.0, 100.0])

    def __init__(self, context: LearnerContext, eta4_init_s_per_rad: float = 100.0, ridge: float = 1e-3,
                 relaxation: float = 1.0, reduction_lambda: float = 0.5, tolerance_rho_nm: float = 0.0,
                 patience_sigma: int | None = 5, max_iterations_n: int | None = None,
                 divergence_ratio: float = 2.0, smoothing_velocity_radps: float = 0.01,
                 literal_eq25: bool = False, signal: str = "mapped",
                 signal_filter_cutoff_hz: float | None = None):
        super().__init__(context, tolerance_rho_nm, patience_sigma, max_iterations_n, divergence_ratio,
                         reduction_lambda, smoothing_velocity_radps, literal_eq25, signal)
        from .qfilter import QFilter

        if signal_filter_cutoff_hz is not None:
            _check_positive("signal_filter_cutoff_hz", signal_filter_cutoff_hz)
        self.sample_filter = QFilter(signal_filter_cutoff_hz, 2, context.control_dt_s,
                                     key="signal_filter_cutoff_hz")
        self.eta4_init = _check_positive("eta4_init_s_per_rad", eta4_init_s_per_rad, allow_zero=True)
        self.ridge = _check_positive("ridge", ridge, allow_zero=True)
        self.relax = _check_positive("relaxation", relaxation, upper=1.0)

    def fit(self, V: np.ndarray, Y: np.ndarray, start: np.ndarray) -> tuple[np.ndarray, float]:
        """Bounded least squares of h_f(V; θ) to Y (both (N, l)); θ as (l, 4), from ``start``."""
        from scipy.optimize import least_squares  # deferred: heavy SciPy import

        n = self.nv
        N = V.shape[0]
        theta0 = np.asarray(start, dtype=float).copy()
        theta0[:, 3] = np.where(theta0[:, 3] > 0, theta0[:, 3], self.eta4_init)
        x0 = theta0.T.reshape(-1)                      # parameter-major, as Exponential.params_vector
        scale = np.repeat(self._SCALE, n)
        w = math.sqrt(self.ridge * N)
        base = self.model_of(theta0)

        def residual(x):
            m = base.with_params(np.maximum(x, 0.0))
            r = (m.torque_many(V) - Y).reshape(-1)
            return np.concatenate([r, w * (x - x0) / scale])

        def jac(x):
            m = base.with_params(np.maximum(x, 0.0))
            Jm = m.jacobian(V).reshape(N * n, 4 * n)
            return np.vstack([Jm, np.diag(np.full(4 * n, w) / scale)])

        sol = least_squares(residual, x0, jac=jac, bounds=(0.0, np.inf), method="trf", x_scale="jac",
                            max_nfev=200)
        theta = sol.x.reshape(4, n).T
        return theta, float(2.0 * sol.cost / max(N, 1))

    def update(self, k: int, trajectory) -> dict:
        E, R, P = self._rewards(k, trajectory)
        diverged = self._is_diverged(k, trajectory, P) if k > 1 else (trajectory.status != "ok")
        cost = None
        if k == 1 and diverged:
            raise ImpctlError(f"learner 'friction_least_squares': the first trial (no compensation) diverged "
                              f"({trajectory.message})")
        if diverged:
            self.relax *= self.lam
            self.next_F = self.best_parameters()
        else:
            V = np.asarray(trajectory.v_measured, dtype=float)[: E.shape[0]]
            F = self.used[k]
            h_hat = self.model_of(F).torque_many(V) if np.any(F) else np.zeros_like(E)
            Y = E + h_hat                                # ≈ h_f(q̇(t)): the friction this trial saw
            # optional zero-phase low-pass of both (joint-sensor noise; our addition, module docstring)
            theta, cost = self.fit(self.sample_filter(V), self.sample_filter(Y), F)
            self.next_F = np.maximum(F + self.relax * (theta - F), 0.0)
        self._track_best(k, diverged, P)
        out = {"iteration": k - 1, "P": P, "R": R.tolist(), "F_p": self.used[k].tolist(),
               "diverged": bool(diverged), "fit_cost_nm2": cost, **self.P_both[k]}
        if diverged:
            out["divergence_reason"] = self._divergence_reason(k, trajectory, P)
        out.update(self._stop(k, diverged, P))
        return out


# --------------------------------------------------------------------------------------------------
# force tracking (section IV)
# --------------------------------------------------------------------------------------------------


def coupled_damping_ratio(t: np.ndarray, force: np.ndarray, f_s: float, f_start: float,
                          min_amplitude: float, prominence: float | None = None) -> tuple[float, int]:
    """ξ_c of the force response and the number of peaks used (see the module docstring).

    Peaks of ``force`` above the steady state ``f_s`` with amplitude a = peak − f_s above
    ``min_amplitude`` (N) (and, when given, a prominence of at least ``prominence`` N: noise
    wiggles on a peak's flank are not peaks). a_1 is the first peak that counts, a_2 the peak right
    after it if it counts too (successive peaks, one period apart). Two: Roveda eq. (21) on a_1,
    a_2. One: from the overshoot a_1 / (f_s − f_start). None: 1.0.
    """
    if prominence is None:
        _, values = find_peaks_above(t, force, f_s)
    else:
        from scipy.signal import find_peaks  # deferred: heavy SciPy import

        y = np.asarray(force, dtype=float)
        idx, _ = find_peaks(y, height=f_s, prominence=prominence)
        values = y[idx]
    amps = values - f_s
    big = np.flatnonzero(amps > min_amplitude)
    if big.size:
        # the first peak that counts and, if it counts too, the one right after it (eq. (21) takes
        # successive peaks, one period apart — not the next large one further down the trial)
        j = int(big[0])
        amps = amps[j:j + 2] if j + 1 < amps.size and amps[j + 1] > min_amplitude else amps[j:j + 1]
    else:
        amps = amps[:0]
    if amps.size >= 2:
        return float(logarithmic_decrement_damping(amps[:2])), 2   # Roveda eq. (21)
    if amps.size == 1:
        rise = f_s - f_start
        if rise <= min_amplitude:
            return 0.0, 1
        ln_os = math.log(amps[0] / rise)
        return float(-ln_os / math.sqrt(math.pi**2 + ln_os**2)), 1
    return 1.0, 0


def response_lobes(force: np.ndarray, f_s: float, hysteresis: float) -> np.ndarray:
    """Amplitudes (N) of the successive excursions of a step response above its steady state f_s.

    An excursion (lobe) starts when ``force`` reaches f_s and ends when it falls below
    f_s − ``hysteresis`` (N): wiggles within the noise band do not split one lobe into several, and
    a response that stays within the band after its rise is one lobe. Its amplitude is its maximum
    minus f_s. The first lobe is the step's overshoot, the second the next period's peak (eq. (21)
    takes a_1, a_2 of successive periods)."""
    g = np.asarray(force, dtype=float) - f_s
    out = []
    i, n = 0, g.size
    while i < n:
        above = np.flatnonzero(g[i:] >= 0.0)
        if not above.size:
            break
        start = i + int(above[0])
        below = np.flatnonzero(g[start:] < -hysteresis)
        end = start + int(below[0]) if below.size else n
        out.append(float(np.max(g[start:end])))
        i = end
    return np.asarray(out)


def damping_from_lobes(amps: np.ndarray, rise: float, threshold: float) -> tuple[float, int]:
    """ξ_c and the number of peaks used, from :func:`response_lobes` amplitudes: a lobe counts when
    its amplitude exceeds ``threshold`` (N). Two successive lobes that count: Roveda eq. (21) on
    a_1, a_2. Only the first: the overshoot of the step of height ``rise`` (N),
    ξ_c = −ln(OS)/√(π² + ln² OS), OS = a_1/rise. None: 1.0 (no overshoot out of the noise)."""
    if amps.size == 0 or amps[0] <= threshold:
        return 1.0, 0
    if amps.size >= 2 and amps[1] > threshold:
        return float(logarithmic_decrement_damping(amps[:2])), 2   # Roveda eq. (21)
    if rise <= threshold:
        return 0.0, 1
    ln_os = math.log(amps[0] / rise)
    return float(-ln_os / math.sqrt(math.pi**2 + ln_os**2)), 1


@register("learner", "roveda_force_tracking")
class RovedaForceTrackingLearner(Learner):
    """Roveda section IV: learns G_p (eqs. (17)–(19)) and ξ (eqs. (21)–(24)); module docstring.

    Params: target_force_n f^d (N; must equal the controller's); force_gain_init G_p(1)
    (V-B: 1); damping_ratio_init ξ(1) (V-B: 1); gain_rate_gp G_Gp (V-B: 1); gain_rate_xi G_ξ
    (V-B: 10); tolerance_gp |P_Gp| target (Remark 3: 0.1); tolerance_xi |P_ξ| target
    (Remark 3: 0.05); steady_window_s (s) for f_s; peak_min_amplitude_n (N);
    force_filter_cutoff_hz (Hz, zero-phase low-pass of the measured force; null: the literal raw
    estimates); peak_noise_sigmas (peaks and overshoot must exceed this many σ of the filtered
    noise); force_ratio_max (bound on f^d / f_s in (17), ≥ 1; null: unbounded);
    damping_ratio_max (upper bound of ξ in (23): "auto" = √(M/K) / (2T) from the controller's
    force-axis impedance, a number, or null: unbounded).
    Metrics per trial: Gp, xi (the values USED), xi_c, n_peaks, f_s, f_max (N), P_Gp, P_xi,
    R_Gp, R_xi, contact_time_s, force_noise_n (σ̂ of the sensor's noise, before contact, N),
    force_fluctuation_n (σ_fl of the contact loop's force, N), overshoot_resolution_n (r, N),
    xi_max (the bound used, or None).
    """
    metric_names = ("Gp", "xi", "xi_c", "n_peaks", "f_s", "f_max", "P_Gp", "P_xi", "R_Gp", "R_xi", "contact_time_s")

    requires = (TracksForce,)
    needs_logged = (CONTACT_FORCE, IN_CONTACT)

    def __init__(self, context: LearnerContext, target_force_n: float = 10.0, force_gain_init: float = 1.0,
                 damping_ratio_init: float = 1.0, gain_rate_gp: float = 1.0, gain_rate_xi: float = 10.0,
                 tolerance_gp: float = 0.1, tolerance_xi: float = 0.05, steady_window_s: float = 0.5,
                 peak_min_amplitude_n: float = 0.05, force_filter_cutoff_hz: float | None = 10.0,
                 peak_noise_sigmas: float = 4.0, force_ratio_max: float | None = 2.0,
                 damping_ratio_max: float | str | None = "auto"):
        super().__init__(context)
        self.f_d = _check_positive("target_force_n", target_force_n)
        self.gp = float(force_gain_init)
        if not math.isfinite(self.gp):
            raise ImpctlError(f"learner.params.force_gain_init: expected a finite number, "
                              f"got {force_gain_init!r}")
        self.xi = _check_positive("damping_ratio_init", damping_ratio_init, allow_zero=True)
        self.g_gp = _check_positive("gain_rate_gp", gain_rate_gp, allow_zero=True)
        self.g_xi = _check_positive("gain_rate_xi", gain_rate_xi, allow_zero=True)
        self.tol_gp = _check_positive("tolerance_gp", tolerance_gp)
        self.tol_xi = _check_positive("tolerance_xi", tolerance_xi)
        self.window = _check_positive("steady_window_s", steady_window_s)
        self.min_amp = _check_positive("peak_min_amplitude_n", peak_min_amplitude_n, allow_zero=True)
        nyquist = 0.5 / context.control_dt_s
        self.filter = None
        self.noise_gain = 1.0
        if force_filter_cutoff_hz is not None:
            from scipy.signal import butter, filtfilt  # deferred: heavy SciPy import

            fc = _check_positive("force_filter_cutoff_hz", force_filter_cutoff_hz, upper=nyquist)
            if fc >= nyquist:
                raise ImpctlError(f"learner.params.force_filter_cutoff_hz: expected < {nyquist:g} Hz (the "
                                  f"Nyquist frequency of the {1 / context.control_dt_s:g} Hz loop), got {fc}")
            self.filter = butter(2, fc / nyquist)
            # white-noise gain of filtfilt: the rms of the zero-phase impulse response's samples
            impulse = np.zeros(1001)
            impulse[500] = 1.0
            self.noise_gain = float(np.sqrt(np.sum(filtfilt(*self.filter, impulse) ** 2)))
        self.noise_sigmas = _check_positive("peak_noise_sigmas", peak_noise_sigmas, allow_zero=True)
        self.ratio_max = None
        if force_ratio_max is not None:
            self.ratio_max = _check_positive("force_ratio_max", force_ratio_max)
            if self.ratio_max < 1:
                raise ImpctlError(f"learner.params.force_ratio_max: expected >= 1 or null, got {force_ratio_max!r}")
        # "auto": derived in prepare() from the controller's force-axis impedance; None: unbounded (23)
        if isinstance(damping_ratio_max, str) and damping_ratio_max != "auto":
            raise ImpctlError(f"learner.params.damping_ratio_max: expected 'auto', a number > 0 or null, "
                              f"got {damping_ratio_max!r}")
        self.xi_max_auto = damping_ratio_max == "auto"
        self.xi_max: float | None = (None if damping_ratio_max is None or self.xi_max_auto
                                     else _check_positive("damping_ratio_max", damping_ratio_max))
        self.history: list[dict] = []
        self.exit_trial: int | None = None

    @staticmethod
    def sampled_damping_bound(inertia_kg: float, stiffness_npm: float, control_dt_s: float) -> float:
        """ξ_max = √(M/K) / (2T): the largest additional damping ratio of (20) that the sampled loop
        still realises as damping (dimensionless; module docstring, "Robustness")."""
        return math.sqrt(inertia_kg / stiffness_npm) / (2.0 * control_dt_s)

    def _sensor_noise(self, f_raw: np.ndarray, f_filtered: np.ndarray, i0: int) -> float:
        """σ̂ of the F/T sensor's noise (N): from the samples before contact was detected (the tool in
        free space: the measured force is the noise, apart from grazing touches) as 1.4826 MAD of the
        first differences / √2 (white noise: var Δf = 2σ², a touch's smooth force barely moves the
        median); with fewer than 16 such samples, from the part of the contact phase above the cut-off."""
        pre = f_raw[:i0]
        if pre.size >= 16:
            d = np.diff(pre)
            return 1.4826 * float(np.median(np.abs(d - np.median(d)))) / math.sqrt(2.0)
        resid = (f_raw - f_filtered)[i0:]
        if not resid.size:
            return 0.0
        # the residual holds the noise above the cut-off only: variance σ²(1 − g²)
        mad = 1.4826 * float(np.median(np.abs(resid - np.median(resid))))
        return mad / math.sqrt(max(1.0 - self.noise_gain**2, 1e-6))

    @staticmethod
    def _settled_fluctuation(f_contact: np.ndarray) -> float:
        """Robust σ (N) of the filtered force over the second half of the contact phase, about a
        straight line (a slow creep is not fluctuation): the closed loop's own stochastic force
        fluctuation, which ξ does not remove and which peak-picking must not read as ringing."""
        half = f_contact[f_contact.size // 2:]
        if half.size < 8:
            return 0.0
        x = np.arange(half.size, dtype=float)
        r = half - np.polyval(np.polyfit(x, half, 1), x)
        return 1.4826 * float(np.median(np.abs(r - np.median(r))))

    def prepare(self, controller, k: int) -> None:
        if not isinstance(controller, TracksForce):
            raise ImpctlError("learner 'roveda_force_tracking' needs the controller "
                              f"'roveda_force_tracking_impedance'; got {type(controller).__name__}")
        ctrl_fd = controller.target_force_n()
        if abs(ctrl_fd - self.f_d) > 1e-12 * self.f_d:
            raise ImpctlError(f"learner.params.target_force_n ({self.f_d} N) differs from the controller's "
                              f"target_force_n ({ctrl_fd} N)")
        if self.xi_max_auto and self.xi_max is None:
            axis = getattr(controller, "force_axis_impedance", None)
            if axis is not None:
                m_axis, k_axis = axis()
                self.xi_max = self.sampled_damping_bound(m_axis, k_axis, self.context.control_dt_s)
                self.xi = min(self.xi, self.xi_max)
        controller.set_force_tracking_gains(self.gp, self.xi)

    def update(self, k: int, trajectory) -> dict:
        force, touching = logged.find(trajectory, CONTACT_FORCE), logged.find(trajectory, IN_CONTACT)
        if force is None or touching is None:
            raise ImpctlError("learner 'roveda_force_tracking' needs the force logged by its controller "
                              f"(roles {CONTACT_FORCE!r}, {IN_CONTACT!r}; e.g. 'roveda_force_tracking_impedance')")
        t = np.asarray(trajectory.t, dtype=float)
        f = np.asarray(force, dtype=float).reshape(-1)
        contact = np.flatnonzero(np.asarray(touching).reshape(-1) > 0.5)
        used = {"Gp": self.gp, "xi": self.xi}
        if trajectory.status != "ok" or contact.size == 0:
            why = "the trial diverged" if trajectory.status != "ok" else "no contact was detected"
            rec = {**used, "xi_c": None, "n_peaks": 0, "f_s": None,
                   "f_max": float(f.max()) if f.size else None, "P_Gp": None, "P_xi": None, "R_Gp": None,
                   "R_xi": None, "contact_time_s": None,
                   "stop": True, "stop_reason": f"trial {k}: {why}; the force-tracking learner cannot update"}
            self.history.append(rec)
            return rec
        i0 = int(contact[0])
        dt = trajectory.metadata.get("control_dt_s", self.context.control_dt_s)
        n_win = max(1, int(round(self.window / dt)))
        f_raw = f
        noise, fluct = 0.0, 0.0
        threshold, prominence = self.min_amp, None
        if self.filter is not None and f.size > 3 * len(self.filter[0]) + 1:
            from scipy.signal import filtfilt  # deferred: heavy SciPy import

            # zero-phase low-pass, the sensor's noise floor and the contact loop's own stochastic
            # fluctuation (module docstring, "Robustness")
            f = filtfilt(*self.filter, f_raw)
            noise = self._sensor_noise(f_raw, f, i0)
            fluct = self._settled_fluctuation(f[i0:])
            threshold = max(self.min_amp, self.noise_sigmas * self.noise_gain * noise, self.noise_sigmas * fluct)
            prominence = threshold
        if prominence is None:
            # the paper's estimates: f_s over the last steady_window_s, f_max over the whole trial (24)
            tail = f[max(i0, f.size - n_win):]
            f_s = float(np.mean(tail))
            f_max = float(np.max(f[i0:]))
            xi_c, n_peaks = coupled_damping_ratio(t[i0:], f[i0:], f_s, float(f[i0]), threshold)
        else:
            # robust: f_s over the settled half of the contact phase (at least steady_window_s), the
            # peaks of (21) and f_max of (24) from the step response's successive lobes
            fc = f[i0:]
            tail = fc[min(fc.size // 2, max(0, fc.size - n_win)):]
            f_s = float(np.mean(tail))
            amps = response_lobes(fc, f_s, max(self.min_amp, fluct, self.noise_gain * noise))
            xi_c, n_peaks = damping_from_lobes(amps, f_s - float(fc[0]), threshold)
            f_max = f_s + float(amps[0]) if amps.size and amps[0] > threshold else f_s
        ratio = self.f_d / f_s if f_s > 0 else math.inf
        if self.ratio_max is not None:
            ratio = min(max(ratio, 1.0 / self.ratio_max), self.ratio_max)   # deviation: bounded step
        R_gp = ratio - 1.0                                         # Roveda eq. (17)
        R_xi = 1.0 - xi_c                                          # Roveda eq. (22)
        P_gp = (self.f_d - f_s) / self.f_d                        # Roveda eq. (19)
        P_xi = (self.f_d - f_max) / self.f_d                      # Roveda eq. (24)
        done = abs(P_gp) <= self.tol_gp and abs(P_xi) <= self.tol_xi   # Remark 3
        rec = {**used, "xi_c": xi_c, "n_peaks": n_peaks, "f_s": f_s, "f_max": f_max, "P_Gp": P_gp,
               "P_xi": P_xi, "R_Gp": R_gp if math.isfinite(R_gp) else None, "R_xi": R_xi,
               "contact_time_s": float(t[i0]), "force_noise_n": noise, "force_fluctuation_n": fluct,
               "overshoot_resolution_n": threshold, "xi_max": self.xi_max}
        if done:
            self.exit_trial = k
            reason = (f"exit conditions met at trial {k}: |P_Gp| = {abs(P_gp):.4f} <= {self.tol_gp:g}, "
                      f"|P_xi| = {abs(P_xi):.4f} <= {self.tol_xi:g}")
            if threshold > self.tol_xi * self.f_d:
                reason += (f" (overshoot resolution {threshold:.2g} N under the measured noise: the sensor's "
                           f"{noise:.2g} N, the contact loop's force fluctuation {fluct:.2g} N rms)")
            rec.update(stop=True, stop_reason=reason)
        else:
            if math.isfinite(R_gp):
                self.gp = self.gp + self.g_gp * R_gp                # Roveda eq. (18)
            xi = self.xi + self.g_xi * R_xi                         # Roveda eq. (23)
            # deviation: (23) projected onto [0, ξ_max] (ξ_max: the sampled loop's bound, prepare())
            self.xi = min(max(0.0, xi), self.xi_max) if self.xi_max is not None else max(0.0, xi)
        self.history.append(rec)
        return rec

    def result(self) -> dict:
        # converged: Remark 3's exit conditions were met (the run's status says so when not)
        out: dict[str, Any] = {"Gp": self.gp, "xi": self.xi, "exit_trial": self.exit_trial,
               "trials_run": len(self.history), "converged": self.exit_trial is not None}
        if self.exit_trial is None and self.history:
            last = self.history[-1]
            out["convergence_reason"] = (
                f"Remark 3's exit conditions (|P_Gp| <= {self.tol_gp:g}, |P_xi| <= {self.tol_xi:g}) not met in "
                f"{len(self.history)} trials" + (f" ({last['stop_reason']})" if last.get("stop_reason") else ""))
        return out
