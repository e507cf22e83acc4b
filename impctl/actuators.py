"""Elastic transmissions and DC motors per joint: parameters, validation, measurements.

One record, :class:`ActuatorParameters`, is shared by the flexible-joint plant
(:mod:`impctl.sim.flexible`, the truth) and by controllers that are GRANTED the
actuator's datasheet values (Huang & Chien assume J, B, K, H known).  Huang & Chien
eqs. (1b), (1c), per joint j, every quantity reflected to the LINK side of the gear:

    J θ̈ + B θ̇ + K (θ − q) = H i                 (1b)  rotor + gear, N·m
    L i̇ + R i + k_b θ̇ = u                        (1c)  armature circuit, V

With a gear ratio N (motor turns per link turn) and motor-side datasheet values
(J_m kg·m², B_m N·m·s/rad, k_t N·m/A, k_e V·s/rad):
J = N² J_m, B = N² B_m, H = N k_t, k_b = N k_e (θ is the rotor angle divided by N).
K (N·m/rad) is the link-side torsional stiffness of the transmission (e.g. a harmonic
drive's flexspline).  Without a ``motor`` section the rotor is driven by a commanded
torque directly (torque-input mode, electrics off).

Limits: |u| ≤ voltage_limit_v (the supply) and |i| ≤ current_limit_a (the drive).
Defaults for the motor class impctl targets (small and collaborative arms on a 48 V DC
bus, e.g. Maxon RE-class motors, UR joints): 48 V, and the current the supply can push
through the winding at stall, V/R, when no drive limit is given.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .exceptions import ImpctlError

TRANSMISSION_KEYS = ("stiffness_nm_per_rad", "rotor_inertia_kgm2", "rotor_damping_nms_per_rad", "gear_ratio")
MOTOR_KEYS = (
    "inductance_h",
    "resistance_ohm",
    "torque_constant_nm_per_a",
    "back_emf_vs_per_rad",
    "voltage_limit_v",
    "current_limit_a",
)
DEFAULT_VOLTAGE_LIMIT_V = 48.0


class ActuatorMeasurement(NamedTuple):
    """What motor-side sensors report each control step (link-side units, per joint).

    rotor_angle_rad θ, rotor_velocity_radps θ̇ (motor encoder / N), current_a i (current
    sensor), transmission_torque_nm τ_t = K (θ − q) and its rate K (θ̇ − q̇) (N·m/s).
    """

    rotor_angle_rad: np.ndarray
    rotor_velocity_radps: np.ndarray
    current_a: np.ndarray
    transmission_torque_nm: np.ndarray
    transmission_torque_rate_nmps: np.ndarray


@dataclass(frozen=True)
class ActuatorParameters:
    """Per-joint link-side actuator parameters, arrays of shape (n,).

    ``electrical`` False means torque-input mode: inductance, resistance, back-emf and the
    limits are not used (and are NaN), the rotor torque is the command.
    """

    stiffness_nm_per_rad: np.ndarray  # K
    rotor_inertia_kgm2: np.ndarray  # J
    rotor_damping_nms_per_rad: np.ndarray  # B
    torque_constant_nm_per_a: np.ndarray  # H
    inductance_h: np.ndarray  # L
    resistance_ohm: np.ndarray  # R
    back_emf_vs_per_rad: np.ndarray  # k_b
    voltage_limit_v: np.ndarray
    current_limit_a: np.ndarray
    electrical: bool

    @property
    def n(self) -> int:
        return len(self.stiffness_nm_per_rad)

    def with_stiffness(self, stiffness_nm_per_rad) -> ActuatorParameters:
        """A copy with another transmission stiffness (for sweeps over K)."""
        k = _per_joint(stiffness_nm_per_rad, self.n, "stiffness_nm_per_rad", "transmission", positive=True)
        return ActuatorParameters(**{**self.__dict__, "stiffness_nm_per_rad": k})

    def scaled(self, **factors: float) -> ActuatorParameters:
        """A copy with fields multiplied by factors (a nominal model with datasheet errors)."""
        out = dict(self.__dict__)
        for name, factor in factors.items():
            if name not in out or name == "electrical":
                raise ImpctlError(f"ActuatorParameters.scaled: unknown field {name!r}")
            out[name] = out[name] * float(factor)
        return ActuatorParameters(**out)


def _per_joint(value, n: int, key: str, section: str, *, positive=False, nonneg=False) -> np.ndarray:
    path = f"plant.{section}.{key}"
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ImpctlError(f"{path}: expected a number or {n} numbers, got {value!r}") from None
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ImpctlError(f"{path}: expected a number or {n} numbers (one per joint), got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise ImpctlError(f"{path}: values must be finite, got {arr.tolist()}")
    if positive and not np.all(arr > 0):
        raise ImpctlError(f"{path}: must be > 0 (a physical {key}), got {arr.tolist()}")
    if nonneg and not np.all(arr >= 0):
        raise ImpctlError(f"{path}: must be >= 0 (a physical {key}), got {arr.tolist()}")
    return arr


def actuators_from_config(transmission: dict, motor: dict | None, n: int) -> ActuatorParameters:
    """Validated :class:`ActuatorParameters` from the scenario sections ``plant.transmission`` and
    ``plant.motor`` (None: torque-input mode).  Errors name the key: ``plant.motor.inductance_h: must be > 0``.

    Required: transmission.stiffness_nm_per_rad (K > 0), rotor_inertia_kgm2 (J_m > 0);
    optional: rotor_damping_nms_per_rad (B_m ≥ 0, default 0), gear_ratio (N > 0, default 1).
    Motor, required: inductance_h (L > 0), resistance_ohm (R ≥ 0), torque_constant_nm_per_a
    (k_t > 0); optional: back_emf_vs_per_rad (k_e ≥ 0, default k_t: SI motors have k_e = k_t),
    voltage_limit_v (> 0, default 48), current_limit_a (> 0, default V/R).
    """
    if not isinstance(transmission, dict):
        raise ImpctlError(f"plant.transmission: expected a mapping with keys {list(TRANSMISSION_KEYS)}")
    unknown = sorted(set(transmission) - set(TRANSMISSION_KEYS))
    if unknown:
        raise ImpctlError(f"plant.transmission.{unknown[0]}: unknown key; accepted: {', '.join(TRANSMISSION_KEYS)}")
    for key in ("stiffness_nm_per_rad", "rotor_inertia_kgm2"):
        if key not in transmission:
            raise ImpctlError(f"plant.transmission.{key}: required key is missing")
    K = _per_joint(transmission["stiffness_nm_per_rad"], n, "stiffness_nm_per_rad", "transmission", positive=True)
    Jm = _per_joint(transmission["rotor_inertia_kgm2"], n, "rotor_inertia_kgm2", "transmission", positive=True)
    Bm = _per_joint(
        transmission.get("rotor_damping_nms_per_rad", 0.0), n, "rotor_damping_nms_per_rad", "transmission", nonneg=True
    )
    N = _per_joint(transmission.get("gear_ratio", 1.0), n, "gear_ratio", "transmission", positive=True)
    nan = np.full(n, math.nan)
    if motor is None:
        return ActuatorParameters(K, N**2 * Jm, N**2 * Bm, np.ones(n), nan, nan, nan, nan, nan, False)
    if not isinstance(motor, dict):
        raise ImpctlError(f"plant.motor: expected a mapping with keys {list(MOTOR_KEYS)} or null (torque input)")
    unknown = sorted(set(motor) - set(MOTOR_KEYS))
    if unknown:
        raise ImpctlError(f"plant.motor.{unknown[0]}: unknown key; accepted: {', '.join(MOTOR_KEYS)}")
    for key in ("inductance_h", "resistance_ohm", "torque_constant_nm_per_a"):
        if key not in motor:
            raise ImpctlError(f"plant.motor.{key}: required key is missing")
    L = _per_joint(motor["inductance_h"], n, "inductance_h", "motor", positive=True)
    R = _per_joint(motor["resistance_ohm"], n, "resistance_ohm", "motor", nonneg=True)
    kt = _per_joint(motor["torque_constant_nm_per_a"], n, "torque_constant_nm_per_a", "motor", positive=True)
    ke = _per_joint(motor.get("back_emf_vs_per_rad", kt), n, "back_emf_vs_per_rad", "motor", nonneg=True)
    u_max = _per_joint(
        motor.get("voltage_limit_v", DEFAULT_VOLTAGE_LIMIT_V), n, "voltage_limit_v", "motor", positive=True
    )
    if motor.get("current_limit_a") is None:
        with np.errstate(divide="ignore"):
            i_max = np.where(R > 0, u_max / np.where(R > 0, R, 1.0), math.inf)
    else:
        i_max = _per_joint(motor["current_limit_a"], n, "current_limit_a", "motor", positive=True)
    return ActuatorParameters(K, N**2 * Jm, N**2 * Bm, N * kt, L, R, N * ke, u_max, i_max, True)
