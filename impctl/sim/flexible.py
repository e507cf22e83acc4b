"""Flexible-joint, electrically driven plant (rigid links, elastic transmissions, DC motors).

Huang & Chien eqs. (1a)–(1c), link-side quantities (see :mod:`impctl.actuators`):

    D(q) q̈ + C(q, q̇) q̇ + g(q) = τ_t − h_f(q̇) + J_cᵀ f_c,   τ_t = K (θ − q)     (1a)
    J θ̈ + B θ̇ + τ_t = τ_m,    τ_m = H i  (voltage input) or the command (torque input)  (1b)
    L i̇ + R i + k_b θ̇ = u                                                        (1c)

(1a) is Pinocchio's articulated-body algorithm on the true link model with the
transmission torque as joint torque (the paper writes the contact term −J_aᵀF_ext with
F_ext the force the robot exerts; impctl's f_c is the environment's action on the robot,
f_c = −F_ext). Link-side joint friction h_f is the plant's ``friction`` (or none).

State: (q, q̇) held by the simulator as for the rigid :class:`~impctl.sim.plant.Plant`,
and (θ, θ̇, i) held here (``reset`` puts them in the static equilibrium of q0).

Integration, one physics step h (Strang splitting, second order):
1. electrical half step h/2 with θ̇ frozen, EXACT: i ← i e^{−Rh/2L} + (u − k_b θ̇)(1 − e^{−Rh/2L})/R
   (→ (u − k_b θ̇) h/2L for R = 0). The electrical time constant L/R (0.3 ms for a
   Maxon RE40) never limits the step.
2. mechanical RK4 of (q, q̇, θ, θ̇) over h with τ_m held.
3. electrical half step with the new θ̇.
The current limit clips i after each electrical half step (an ideal drive limiter); the
supply limit clips u in :meth:`saturate`. Both are logged per joint (``voltage_saturated``,
``current_limited``, 1 = limited during that control step).

Step needed: RK4 is stable for ω h < 2.78 and accurate (≲ 1e-3 relative phase error per
period) for ω h ≲ 0.5, with ω the highest linearised frequency: the rotor/link spring mode
ω² = eig(M_lin⁻¹ K_lin), M_lin = diag(D(q), J), K_lin = [[K, −K], [−K, K]], and with
electrics the electromechanical mode ω_e² = H k_b / (L J) that the splitting resolves.
:meth:`max_stable_step_s` returns 2.5/ω; :meth:`recommended_step_s` 0.5/ω (for the
planar arm of scenarios/huang_chien_free.yaml at K = 1000 N·m/rad: ω ≈ 905 rad/s, 0.55 ms).
"""

from __future__ import annotations

from typing import cast

import numpy as np
import pinocchio as pin

from ..actuators import ActuatorMeasurement, ActuatorParameters
from ..exceptions import ImpctlError
from ..logged import Logged
from ..model import RobotModel
from .plant import Plant

LOGGED = (
    Logged("rotor_angle_rad", ("nv",), "rad", "rotor angle θ (link side) at the start of each control period"),
    Logged("rotor_velocity_radps", ("nv",), "rad/s", "rotor velocity θ̇ (link side)"),
    Logged("motor_current_a", ("nv",), "A", "armature current i"),
    Logged("transmission_torque_nm", ("nv",), "N·m", "τ_t = K (θ − q)"),
    Logged("motor_voltage_v", ("nv",), "V", "applied voltage after the supply limit (zeros in torque mode)"),
    Logged("motor_torque_nm", ("nv",), "N·m", "rotor torque H i at the end of the period (torque mode: command)"),
    Logged("voltage_saturated", ("nv",), "1", "1 where the supply (torque mode: torque) limit clipped"),
    Logged("current_limited", ("nv",), "1", "1 where the drive's current limit clipped during the period"),
)
"""What the flexible-joint plant records in ``info`` beside the controller's quantities."""


class FlexibleJointPlant:
    """Rigid links on elastic transmissions driven by DC motors (or by torque).

    Same interface as :class:`~impctl.sim.plant.Plant` towards the simulator (``model``,
    ``nq``, ``nv``, ``contact_frame``, ``saturate``, ``contact_point_state``) plus the
    actuator state: ``reset(q, v)``, ``advance(q, v, command, h, external)``,
    ``measurement()`` (what the motor-side sensors report), ``log_state()`` and ``log_command()``.

    Args:
        robot: the true link model. Revolute/prismatic joints only (nq == nv).
        actuators: per-joint parameters (:class:`~impctl.actuators.ActuatorParameters`).
        friction: link-side joint friction (``torque(v)``) or None.
        torque_limit_nm: torque-input mode only, |τ_m| ≤ limit (N·m), or None.
        contact_frame: frame where contact forces act (default the tool frame).
    """

    def __init__(
        self,
        robot: RobotModel,
        actuators: ActuatorParameters,
        friction=None,
        torque_limit_nm=None,
        contact_frame: str | None = None,
    ):
        if robot.nq != robot.nv:
            raise ImpctlError(
                f"flexible-joint plant: {robot.name} has nq = {robot.nq} != nv = {robot.nv}; "
                "only revolute and prismatic joints can carry a transmission"
            )
        if actuators.n != robot.nv:
            raise ImpctlError(f"flexible-joint plant: {actuators.n} actuators for {robot.nv} joints")
        # the link dynamics are the rigid plant's, driven by the transmission torque (never limited)
        self.links = Plant(robot, friction=friction, torque_limit_nm=None, contact_frame=contact_frame)
        self.robot = robot
        self.model = robot.model
        self.data = self.links.data
        self.nq = self.nv = robot.nv
        self.friction = friction
        self.contact_frame = self.links.contact_frame
        self.frame_id = self.links.frame_id
        self.actuators = a = actuators
        self.input_kind = "voltage" if a.electrical else "torque"
        self.logged = LOGGED
        self.K, self.J, self.B, self.H = (
            a.stiffness_nm_per_rad,
            a.rotor_inertia_kgm2,
            a.rotor_damping_nms_per_rad,
            a.torque_constant_nm_per_a,
        )
        self.Jinv = 1.0 / self.J
        self.limit: np.ndarray | None
        self.i_max: np.ndarray | None
        if a.electrical:
            self.limit = a.voltage_limit_v
            self.i_max = a.current_limit_a
            self._i_max_min = float(np.min(self.i_max))
        else:
            self.limit = None if torque_limit_nm is None else np.asarray(torque_limit_nm, dtype=float)
            if self.limit is not None and (self.limit.shape != (self.nv,) or not np.all(self.limit > 0)):
                raise ImpctlError(f"torque limits: expected {self.nv} positive values (N·m), got {self.limit}")
            self.i_max = None
        self.torque_limit = self.limit if not a.electrical else None
        self._half_h: float | None = None
        self.theta = np.zeros(self.nv)
        self.omega = np.zeros(self.nv)
        self.current = np.zeros(self.nv)
        self._command = np.zeros(self.nv)
        self._u_sat = np.zeros(self.nv)
        self._i_lim = np.zeros(self.nv)

    # --- simulator interface ------------------------------------------------------------
    def reset(self, q: np.ndarray, v: np.ndarray) -> None:
        """Actuator state in the static equilibrium of (q, q̇ = v): τ_t = g(q), θ̇ = q̇, H i = g(q) + B q̇."""
        g = pin.computeGeneralizedGravity(self.model, self.data, q)
        self.theta = q + g / self.K
        self.omega = np.array(v, dtype=float)
        if self.actuators.electrical:
            self.current = (g + self.B * self.omega) / self.H
            if np.any(np.abs(self.current) > self.i_max):
                raise ImpctlError(
                    f"flexible-joint plant: holding q0 against gravity needs {np.abs(self.current).max():.3g} A, "
                    f"above the current limit {np.asarray(self.i_max).tolist()} A (plant.motor.current_limit_a)"
                )
        else:
            self.current = np.zeros(self.nv)
        self._command = self.current * self.H if not self.actuators.electrical else np.zeros(self.nv)
        self._u_sat[:] = 0.0
        self._i_lim[:] = 0.0

    def saturate(self, command: np.ndarray) -> np.ndarray:
        """The command after the supply limit (V) or the torque limit (N·m); flags are logged."""
        cmd = np.asarray(command, dtype=float)
        if cmd.shape != (self.nv,):
            raise ImpctlError(f"flexible-joint plant: expected a command of shape ({self.nv},), got {cmd.shape}")
        if self.limit is None:
            out = cmd.copy()
            self._u_sat[:] = 0.0
        else:
            out = np.clip(cmd, -self.limit, self.limit)
            self._u_sat[:] = out != cmd
        self._i_lim[:] = 0.0
        self._command = out
        return out

    def contact_point_state(self, q, v):
        return self.links.contact_point_state(q, v)

    def acceleration(self, q, v, tau_t, force_world=None, rotation=None):
        """Link acceleration q̈ (nv,) for a transmission torque τ_t (N·m), eq. (1a)."""
        return self.links.acceleration(q, v, tau_t, force_world, rotation)

    def _electrical(self, dt: float, u: np.ndarray, omega: np.ndarray) -> None:
        """Exact solution of (1c) over dt with θ̇ and u held."""
        a = self.actuators
        if self._half_h != dt:  # e^{−R dt/L} and (1 − e^{−R dt/L})/(R/L), cached per step length
            rate = a.resistance_ohm / a.inductance_h
            self._decay = np.exp(-rate * dt)
            with np.errstate(divide="ignore", invalid="ignore"):
                phi = np.where(rate > 0, -np.expm1(-rate * dt) / np.where(rate > 0, rate, 1.0), dt)
            self._gain = phi / a.inductance_h
            self._half_h = dt
        i = self.current * self._decay + (u - a.back_emf_vs_per_rad * omega) * self._gain
        i_max = cast(np.ndarray, self.i_max)  # electrical: always set
        if np.abs(i).max() > self._i_max_min:
            limited = np.abs(i) > i_max
            if np.any(limited):
                i = np.clip(i, -i_max, i_max)
                self._i_lim[limited] = 1.0
        self.current = i

    def advance(self, q: np.ndarray, v: np.ndarray, command: np.ndarray, h: float, external=None):
        """One physics step h (s) with the (saturated) command held; returns (q⁺, q̇⁺).

        ``external(q, v) -> (force_world or None, rotation)`` gives the contact force at a
        stage (None in free space).
        """
        electrical = self.actuators.electrical
        if electrical:
            self._electrical(0.5 * h, command, self.omega)
            tau_m = self.H * self.current
        else:
            tau_m = command
        K, B, Jinv = self.K, self.B, self.Jinv
        links = self.links

        def deriv(qq, vv, th, om):
            tau_t = K * (th - qq)
            if external is None:
                a = links.acceleration(qq, vv, tau_t)
            else:
                f, rot = external(qq, vv)
                a = links.acceleration(qq, vv, tau_t, f, rot)
            return a, (tau_m - B * om - tau_t) * Jinv

        th, om = self.theta, self.omega
        a1, b1 = deriv(q, v, th, om)
        hh = 0.5 * h
        q2, v2, t2, o2 = q + hh * v, v + hh * a1, th + hh * om, om + hh * b1
        a2, b2 = deriv(q2, v2, t2, o2)
        q3, v3, t3, o3 = q + hh * v2, v + hh * a2, th + hh * o2, om + hh * b2
        a3, b3 = deriv(q3, v3, t3, o3)
        q4, v4, t4, o4 = q + h * v3, v + h * a3, th + h * o3, om + h * b3
        a4, b4 = deriv(q4, v4, t4, o4)
        s = h / 6.0
        q_next = q + s * (v + 2.0 * v2 + 2.0 * v3 + v4)
        v_next = v + s * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        self.theta = th + s * (om + 2.0 * o2 + 2.0 * o3 + o4)
        self.omega = om + s * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
        if electrical:
            self._electrical(0.5 * h, command, self.omega)
        return q_next, v_next

    @property
    def current_limited(self) -> np.ndarray:
        """1 per joint whose current hit the limit during the last control step."""
        return self._i_lim

    def state_is_finite(self) -> bool:
        return bool(
            np.all(np.isfinite(self.theta)) and np.all(np.isfinite(self.omega)) and np.all(np.isfinite(self.current))
        )

    def measurement(self, q: np.ndarray, v: np.ndarray) -> ActuatorMeasurement:
        """Motor-side sensors (exact): θ, θ̇, i and τ_t = K(θ − q), τ̇_t = K(θ̇ − q̇)."""
        return ActuatorMeasurement(
            self.theta.copy(),
            self.omega.copy(),
            self.current.copy(),
            self.K * (self.theta - q),
            self.K * (self.omega - v),
        )

    def log_state(self, q: np.ndarray) -> dict:
        """Actuator state at the start of a control period (logged, SI units in the names)."""
        return {
            "rotor_angle_rad": self.theta,
            "rotor_velocity_radps": self.omega,
            "motor_current_a": self.current,
            "transmission_torque_nm": self.K * (self.theta - q),
        }

    def log_command(self) -> dict:
        """What was applied over the last control period: the voltage (V, zeros in torque mode),
        the rotor torque at its end (N·m; torque input: the command), and 1 per joint where the
        supply voltage (torque input: the torque limit) or the current limit clipped."""
        electrical = self.actuators.electrical
        return {
            "motor_voltage_v": self._command if electrical else np.zeros(self.nv),
            "motor_torque_nm": self.H * self.current if electrical else self._command,
            "voltage_saturated": self._u_sat,
            "current_limited": self._i_lim,
        }

    # --- energy and step size -----------------------------------------------------------
    def energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Stored energy (J): link kinetic + gravity potential + rotor kinetic + spring + magnetic ½Li²."""
        model, data = self.model, self.data
        ke = 0.5 * v.dot(pin.crba(model, data, q).dot(v))
        pe = pin.computePotentialEnergy(model, data, q)
        e = ke + pe + 0.5 * np.sum(self.J * self.omega**2) + 0.5 * np.sum(self.K * (self.theta - q) ** 2)
        if self.actuators.electrical:
            e += 0.5 * np.sum(self.actuators.inductance_h * self.current**2)
        return float(e)

    def highest_frequency_radps(self, q: np.ndarray) -> float:
        """Highest linearised frequency (rad/s): spring modes and the electromechanical mode."""
        n = self.nv
        D = pin.crba(self.model, self.data, q)
        D = np.triu(D) + np.triu(D, 1).T
        M = np.zeros((2 * n, 2 * n))
        M[:n, :n] = D
        M[n:, n:] = np.diag(self.J)
        Kl = np.block([[np.diag(self.K), -np.diag(self.K)], [-np.diag(self.K), np.diag(self.K)]])
        w2 = float(np.max(np.real(np.linalg.eigvals(np.linalg.solve(M, Kl)))))
        if self.actuators.electrical:
            a = self.actuators
            w2 = max(w2, float(np.max(self.H * a.back_emf_vs_per_rad / (a.inductance_h * self.J))))
        return float(np.sqrt(max(w2, 0.0)))

    def max_stable_step_s(self, q: np.ndarray) -> float:
        """RK4's stability bound 2.5/ω (s) at configuration q."""
        return 2.5 / self.highest_frequency_radps(q)

    def recommended_step_s(self, q: np.ndarray) -> float:
        """0.5/ω (s): the step for an accurate integration at configuration q."""
        return 0.5 / self.highest_frequency_radps(q)
