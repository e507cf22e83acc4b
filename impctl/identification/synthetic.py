"""Measurements of a simulated robot OUTSIDE the identification model's class.

The identification regressor assumes a rigid body with tanh-smoothed viscous + Coulomb (or
Roveda eq. (25) exponential) friction. Data generated with exactly that model can only
confirm it. This module makes logs of a plant that differs from it in the ways a real arm
does, each optional:

* friction of another family: any static :class:`~impctl.friction.FrictionModel` (e.g. a
  Stribeck curve with its own smoothing) or the dynamic :class:`LuGre` model (bristle state,
  pre-sliding hysteresis), integrated along the motion;
* joint elasticity: the encoder sits on the motor side, the link is behind a spring of
  stiffness k_j, so the measured position is q_m = q_l + τ_s/k (Spong's flexible-joint model
  with the rotor inertia on the motor side, the link torque τ_s = rnea(q_l, q̇_l, q̈_l) through
  the spring, and the motor torque τ_m = J_a q̈_m + τ_s + h_f(q̇_m));
* torque ripple: τ_r = A_j sin(p_j q_m,j + φ_j), periodic in the motor-side position (cogging,
  the harmonic drive's kinematic error), A_j in N·m, p_j in cycles·2π per rad;
* current noise k_t i_noise (Roveda eq. (28)).

The link follows the reference exactly (the excitation is a link trajectory); everything is
computed at ``oversample`` × the log rate and then sampled, like a controller that logs at
125 Hz. The log carries q_m and τ_m only: velocities and accelerations are estimated from it as
for a real log (:func:`to_identification_data`), and the unfiltered torque is kept beside the
filtered one so that validation can be reported against raw torques (Roveda Table VI).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..exceptions import IdentificationError
from ..model import RobotModel
from .data import IdentificationData, add_torque_noise, estimate_derivatives

__all__ = ["LuGre", "TorqueRipple", "MeasuredLog", "simulate_measurements", "to_identification_data"]


@dataclass(frozen=True)
class LuGre:
    """LuGre dynamic friction per joint (Canudas de Wit, Olsson, Åström, Lischinsky 1995):

        ż = q̇ − σ0 |q̇| z / g(q̇),   g(q̇) = F_c + (F_s − F_c) exp(−(q̇/v_s)²)
        h_f = σ0 z + σ1 ż + σ2 q̇                                              (N·m)

    z (rad) is the mean bristle deflection. Units: σ0 N·m/rad, σ1 N·m·s/rad, σ2 (viscous)
    N·m·s/rad, F_c (Coulomb) and F_s (static) N·m, v_s (Stribeck velocity) rad/s; arrays (n,).
    In steady sliding h_f = g(q̇) sign(q̇) + σ2 q̇ (a Stribeck curve); at velocity reversals the
    friction lags (pre-sliding), which no static model in the regressor can represent.
    """

    sigma0: np.ndarray
    sigma1: np.ndarray
    sigma2: np.ndarray
    coulomb: np.ndarray
    static: np.ndarray
    stribeck_velocity: np.ndarray

    def __post_init__(self):
        n = None
        for f in dataclasses.fields(self):
            arr = np.array(getattr(self, f.name), dtype=float).reshape(-1)
            if n is None:
                n = arr.size
            if arr.size != n or not np.all(np.isfinite(arr)) or np.any(arr < 0):
                raise IdentificationError(f"LuGre.{f.name}: expected {n} finite values >= 0, got {arr.tolist()}")
            object.__setattr__(self, f.name, arr)
        if np.any(self.sigma0 <= 0) or np.any(self.stribeck_velocity <= 0) or np.any(self.coulomb <= 0):
            raise IdentificationError("LuGre: sigma0, coulomb and stribeck_velocity must be > 0")

    @property
    def n_joints(self) -> int:
        return int(self.sigma0.size)

    def _g(self, v):
        return self.coulomb + (self.static - self.coulomb) * np.exp(-((v / self.stribeck_velocity) ** 2))

    def steady_state(self, V) -> np.ndarray:
        """h_f in steady sliding at constant velocity, (N, n) for V (N, n)."""
        V = np.asarray(V, dtype=float)
        return self._g(V) * np.sign(V) + self.sigma2 * V

    def simulate(self, t, V, z0=None) -> np.ndarray:
        """h_f (N, n) along the velocity samples V (N, n) at times t (N,), from z(t0) = z0 (default 0).

        Between samples q̇ is held and ż = q̇ − a z (a = σ0|q̇|/g ≥ 0) is integrated exactly:
        z⁺ = z_ss + (z − z_ss) e^{−a h}, z_ss = q̇/a, so the stiff bristle dynamics need no tiny step.
        """
        t = np.asarray(t, dtype=float)
        V = np.asarray(V, dtype=float)
        z = np.zeros(self.n_joints) if z0 is None else np.array(z0, dtype=float)
        out = np.empty_like(V)
        for k in range(len(t)):
            v = V[k]
            a = self.sigma0 * np.abs(v) / self._g(v)
            zdot = v - a * z
            out[k] = self.sigma0 * z + self.sigma1 * zdot + self.sigma2 * v
            if k + 1 < len(t):
                h = t[k + 1] - t[k]
                moving = a > 1e-12
                z_ss = np.where(moving, v / np.where(moving, a, 1.0), 0.0)
                decay = np.exp(-a * h)
                z = np.where(moving, z_ss + (z - z_ss) * decay, z + v * h)
        return out


@dataclass(frozen=True)
class TorqueRipple:
    """τ_r,j = amplitude_j sin(frequency_j q_m,j + phase_j): N·m, rad⁻¹, rad; arrays (n,)."""

    amplitude_nm: np.ndarray
    frequency_per_rad: np.ndarray
    phase_rad: np.ndarray

    def torque(self, Q) -> np.ndarray:
        return self.amplitude_nm * np.sin(self.frequency_per_rad * np.asarray(Q, dtype=float) + self.phase_rad)


@dataclass
class MeasuredLog:
    """What the simulated controller logged: t (N,) s, q (N, n) motor-side rad, tau (N, n) N·m
    (noisy motor torque), plus the link-side truth for diagnostics (never for identification)."""

    t: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    q_link: np.ndarray
    tau_noise_free: np.ndarray
    notes: dict


def simulate_measurements(
    robot_true: RobotModel,
    reference,
    duration_s: float,
    sample_rate_hz: float,
    *,
    friction=None,
    joint_stiffness_nmprad=None,
    ripple: TorqueRipple | None = None,
    rng: np.random.Generator | None = None,
    current_noise_a=0.0,
    k_t_nmpa=None,
    oversample: int = 8,
) -> MeasuredLog:
    """Log (q_m, τ_m) of the true robot following ``reference`` (a joint reference with
    ``sample_many``); see the module docstring. ``friction``: a static model with
    ``torque_many`` or a :class:`LuGre`; ``joint_stiffness_nmprad``: None (rigid) or k (n,)."""
    if not duration_s > 0 or not sample_rate_hz > 0 or oversample < 1:
        raise IdentificationError("simulate_measurements: duration, sample rate and oversample must be > 0")
    model = robot_true.model
    n = robot_true.nv
    fine_dt = 1.0 / (sample_rate_hz * oversample)
    t = np.arange(0.0, duration_s, fine_dt)
    Q, V, A = (np.asarray(x, dtype=float) for x in reference.sample_many(t))
    armature = np.array(model.armature, dtype=float)
    elastic = joint_stiffness_nmprad is not None
    link_model = model
    if elastic:
        k = np.broadcast_to(np.asarray(joint_stiffness_nmprad, dtype=float), (n,))
        if not np.all(k > 0):
            raise IdentificationError(f"joint_stiffness_nmprad: expected {n} values > 0 N·m/rad, got {k.tolist()}")
        link_model = pin.Model(model)
        link_model.armature = np.zeros(n)          # the rotor is on the motor side of the spring
    data = link_model.createData()
    tau_link = np.array([pin.rnea(link_model, data, Q[i], V[i], A[i]) for i in range(len(t))])
    if elastic:
        Qm = Q + tau_link / k
        Vm = np.gradient(Qm, t, axis=0)
        Am = np.gradient(Vm, t, axis=0)
        tau = tau_link + armature * Am
    else:
        Qm, Vm = Q, V
        tau = tau_link
    if isinstance(friction, LuGre):
        tau = tau + friction.simulate(t, Vm)
    elif friction is not None:
        tau = tau + friction.torque_many(Vm)
    if ripple is not None:
        tau = tau + ripple.torque(Qm)
    step = int(oversample)
    sl = slice(0, None, step)
    t_log, q_log, tau_clean, q_link = t[sl], Qm[sl], tau[sl], Q[sl]
    tau_meas = add_torque_noise(tau_clean, rng, current_noise_a=current_noise_a, k_t_nmpa=k_t_nmpa)
    notes = {
        "friction": type(friction).__name__ if friction is not None else "none",
        "joint_stiffness_nmprad": None if not elastic else k.tolist(),
        "ripple_nm": None if ripple is None else np.asarray(ripple.amplitude_nm).tolist(),
        "current_noise_a": np.asarray(current_noise_a, float).tolist(),
        "k_t_nmpa": k_t_nmpa,
        "sample_rate_hz": float(sample_rate_hz),
    }
    return MeasuredLog(t_log, q_log, tau_meas, q_link, tau_clean, notes)


def to_identification_data(log: MeasuredLog, *, cutoff_hz: float = 10.0, order: int = 4,
                           source: str = "synthetic log") -> tuple[IdentificationData, np.ndarray]:
    """(filtered data for identification, the RAW measured torques of the same samples (N, n)).

    Positions and torques pass the same zero-phase low-pass (as the pipeline's ``derivatives:
    filter``), velocities and accelerations are differences of the filtered positions; the raw
    torques are trimmed to the same samples, unfiltered (what Roveda Table VI compares against).
    """
    t, q, v, a, tau_f, info = estimate_derivatives(log.t, log.q, tau=log.tau, cutoff_hz=cutoff_hz, order=order)
    k = info["trimmed_samples_each_end"]
    raw = log.tau[k : len(log.t) - k]
    data = IdentificationData(t, q, v, a, tau_f, source, None, {**log.notes, **info}, raw)
    return data, raw
