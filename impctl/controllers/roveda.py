"""Roveda et al. controllers: friction-compensated Cartesian impedance and force-tracking impedance.

Both are the Cartesian impedance with dynamics compensation of Roveda appendix B
(:class:`~impctl.controllers.cartesian.CartesianImpedance`, eqs. (30)–(32)), extended with
what the two learning procedures of sections III and IV need.

:class:`RovedaFrictionImpedance` ("roveda_friction_impedance", section III)
    A friction estimate ĥ_f(q̇) the learner replaces between trials (:meth:`set_friction`),
    added to the command as in eq. (30), and the on-line loop of Fig. 2: every control step
    it logs the error function

        Δx = x − x^d                         (3)   (pose error; rotation as a rotation vector)
        h_f,c = −K Δx                        (4)   (equivalent Cartesian friction wrench)
        E(:, t) = Jᵀ(q) h_f,c                (5)   (N·m, one column per sample)

    as ``info["friction_error_torque"]`` (nv,), with J the tool Jacobian of the granted
    model (LOCAL_WORLD_ALIGNED, the axes of Δx). Sign, from the physics: the plant applies
    τ − h_f(q̇); the paper treats the residual joint torque −(h_f − ĥ_f) like an external
    wrench w with Jᵀw = −(h_f − ĥ_f), at which the impedance settles (quasi-statically) at
    K Δx = w, so E = −Jᵀ K Δx ≈ h_f(q̇) − ĥ_f(q̇), the uncompensated friction torque with the
    sign convention of :mod:`impctl.friction` (the sign of q̇). That holds only when the target
    inertia M equals the arm's task-space inertia: an UNMEASURED torque is rescaled by the
    inertia shaping (class docstring), so the controller also logs the same samples mapped
    back, r = M̂ J⁻¹ M⁻¹ J⁻ᵀ E, which does estimate h_f − ĥ_f.

:class:`RovedaForceTrackingImpedance` ("roveda_force_tracking_impedance", section IV)
    Two phases along one task axis ``force_axis`` (the paper's x), pushing along
    ``push_sign``: (1) follow the reference until the pressing force f exceeds
    ``contact_threshold_n`` (V-B: "detecting f_x > 5 N"); (2) the set-point law

        x^d = x_e^0 + G_p K⁻¹ f^d − G_d K⁻¹ ẋ          (15)
        G_d = 2 ξ M √(K/M)                              (20)

    written in the push coordinate u = push_sign · x, with f = −push_sign · (measured force
    along the axis) ≥ 0 the pressing force (the measured wrench is the environment's action on
    the robot). Gp and ξ are set by the learner (:meth:`set_force_tracking_gains`).

Choices and deviations (named here and in the report):
- x_e^0 (the environment's equilibrium position, unknown to the controller) is estimated as
  the tool position along the axis at the contact-detection instant of each trial; the paper
  does not say how it is obtained. Any bias of this estimate is what the learned Gp absorbs.
- In phase 2 the only damping along the force axis is the G_d term of (15) (the impedance's
  own damping D_axis, which the parent controller applies to ẋ − ẋ_d, is subtracted from
  the G_d of the set-point, so the sum is G_d): with ξ(1) = 1 the robot alone is critically
  damped, which is how V-B reads ("ξ_x(1) = 1 (the robot behavior is imposed to be critically
  damped)"). The paper gives no D for V-B: the other axes, and the approach of phase 1, use
  ``damping_ratio`` (default 1). The reference velocity and acceleration along the axis are
  0 in phase 2 (x^d of (15) is not differentiated).
- The contact phase latches: once detected, the trial stays in phase 2.

Also here: :func:`roveda_table_ii_model` (the CAD nominal model of Roveda Table II) and
:func:`with_armature` (reflected rotor inertia), both plain helpers for building models.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin

from ..exceptions import ImpctlError, InvalidGains, ModelError
from ..logged import (
    CONTACT_FORCE,
    FRICTION_ERROR_TORQUE,
    FRICTION_RESIDUAL_TORQUE,
    IN_CONTACT,
    Logged,
)
from ..model import RobotModel
from .base import ControllerContext
from .cartesian import AXES, CartesianImpedance

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_V_A_STIFFNESS = (5000.0, 5000.0, 5000.0, 250.0, 250.0, 250.0)   # Roveda V-A: N/m ×3, N·m/rad ×3
_V_B_STIFFNESS = (100.0, 100.0, 100.0, 10.0, 10.0, 10.0)         # Roveda V-B

# Roveda Table II (UR10 CAD): link masses (kg) and principal inertias x, y, z (kg·m²), links 1..6.
ROVEDA_TABLE_II_MASS_KG = (7.78, 10.0, 2.2, 1.96, 1.96, 0.2)
ROVEDA_TABLE_II_INERTIA_KGM2 = (
    (0.006, 0.005, 0.006),
    (0.2, 0.2, 0.02),
    (0.09, 0.09, 0.004),
    (0.001, 0.0009, 0.0007),
    (0.001, 0.0007, 0.0009),
    (0.0001, 0.0002, 0.0001),
)


def with_armature(robot: RobotModel, armature_kgm2, name: str | None = None) -> RobotModel:
    """A copy of ``robot`` with reflected rotor inertia (``pin.Model.armature``, kg·m² per joint).

    Pinocchio's rnea, crba and aba include it (M(q) + diag(armature)). A scalar gives every
    joint the same value. Used for the UR10 experiments: without rotor inertia the wrist of the
    example-robot-data UR10 (M₆₆ ≈ 5.7e-4 kg·m²) cannot carry Table I's friction in a
    fixed-step simulation (see the module docstring of :mod:`impctl.learning.roveda`).
    """
    return robot.with_armature(armature_kgm2, name=name)


def roveda_table_ii_model(robot: RobotModel, name: str | None = None) -> RobotModel:
    """The UR10 CAD model of Roveda Table II built on ``robot`` (a loaded UR10).

    Masses and principal inertias (taken about each link's centre of mass, along the link
    frame axes of the URDF, which is how the example-robot-data UR10 writes its diagonal
    inertias) from Table II; centres of mass from ``robot`` (Table II gives none). The armature
    of ``robot`` is kept.
    """
    if robot.nv != 6 or robot.model.njoints != 7:
        raise ModelError(f"Roveda Table II holds the 6 links of a UR10; robot {robot.name!r} "
                         f"has {robot.nv} joints")
    model = pin.Model(robot.model)
    for i in range(6):
        old = model.inertias[i + 1]
        model.inertias[i + 1] = pin.Inertia(
            ROVEDA_TABLE_II_MASS_KG[i], np.array(old.lever), np.diag(ROVEDA_TABLE_II_INERTIA_KGM2[i])
        )
    return dataclasses.replace(robot, model=model, name=name or f"{robot.name} (Roveda Table II CAD)")


class RovedaFrictionImpedance(CartesianImpedance):
    """Cartesian impedance (Roveda eqs. (30)–(32)) with a learnable friction estimate and the
    error function E of eqs. (3)–(5) logged every step (see the module docstring).

    Params: those of ``cartesian_impedance`` (Roveda V-A: inertia 5, stiffness
    [5000, 5000, 5000, 250, 250, 250], damping_ratio 0.7). The initial friction estimate is
    the context's (``controller.friction`` of a scenario), or None.
    Logged: ``pose_error`` (6,), ``friction_error_torque`` E (nv,) N·m, ``friction_residual_torque``
    r (nv,) N·m (below), ``friction_torque`` ĥ_f(q̇) (nv,) N·m.

    Why r: an UNMEASURED joint torque d = −(h_f − ĥ_f) does not act on this closed loop like a
    measured external wrench. With the exact model, M̂(q̈ − γ) = d, so J(q̈ − γ) = J M̂⁻¹ d and
    M Δẍ + D Δẋ + K Δx = M J M̂⁻¹ d = M Λ⁻¹ (J⁻ᵀ d): the disturbance is scaled by the ratio of
    the target inertia M to the arm's task-space inertia Λ. Quasi-statically the paper's E is
    therefore E = −Jᵀ K Δx ≈ (Jᵀ M J) M̂⁻¹ (h_f − ĥ_f), not h_f − ĥ_f (with M = 5 kg·m² against
    wrist inertias of ~0.1 kg·m² the wrist rows are amplified tens of times, and the rows mix).
    The same samples mapped back, r = M̂ J⁻¹ M⁻¹ J⁻ᵀ E = M̂ J⁺ M⁻¹ (−K Δx), estimate
    h_f − ĥ_f (measured on the UR10 run of V-A with a 2 % mass error: rms error of r against
    the true friction 0.005–0.8 N·m per joint, against 2–19 N·m for E).
    """

    logged = (
        *CartesianImpedance.logged,
        Logged("friction_error_torque", ("nv",), "N·m", "Roveda's error function E = −Jᵀ K Δx (eqs. (3)–(5))",
               role=FRICTION_ERROR_TORQUE),
        Logged("friction_residual_torque", ("nv",), "N·m", "E mapped back through the inertia shaping, r",
               role=FRICTION_RESIDUAL_TORQUE),
        Logged("friction_torque", ("nv",), "N·m", "the compensated friction estimate ĥ_f(q̇)"),
    )

    def __init__(self, context: ControllerContext, inertia: float | list[float] = 5.0,
                 stiffness: float | list[float] | tuple[float, ...] = _V_A_STIFFNESS,
                 damping: float | list[float] | None = None, damping_ratio: float | list[float] = 0.7,
                 orientation: list[list[float]] | None = None, damping_lambda: float = 1e-3,
                 nullspace_stiffness: float = 10.0, nullspace_damping: float | None = None,
                 posture: list[float] | None = None, task_axes: tuple[str, ...] | list[str] = AXES,
                 force_feedback: bool = True):
        super().__init__(context, inertia, stiffness, damping=damping, damping_ratio=damping_ratio,
                         orientation=orientation, damping_lambda=damping_lambda,
                         nullspace_stiffness=nullspace_stiffness, nullspace_damping=nullspace_damping,
                         posture=posture, task_axes=task_axes, force_feedback=force_feedback)
        self._check_friction(self.friction)
        self._E = np.zeros(self.nv)
        self._r = np.zeros(self.nv)
        self._zero_tau = np.zeros(self.nv)
        self._all_axes = self.m == 6
        self._lam2_eye_m = self.lam2 * np.eye(self.m)

    def _check_friction(self, friction) -> None:
        if friction is None:
            return
        if not callable(getattr(friction, "torque", None)):
            raise ImpctlError(f"friction estimate: expected an object with torque(v) (impctl.friction), "
                              f"got {type(friction).__name__}")
        n = getattr(friction, "n_joints", self.nv)
        if n != self.nv:
            raise ImpctlError(f"friction estimate: expected a model of {self.nv} joints, got {n}")

    def set_friction(self, friction) -> None:
        """Replace the friction estimate ĥ_f (an :mod:`impctl.friction` model, or None for none)."""
        self._check_friction(friction)
        self.friction = friction

    @property
    def friction_estimate(self):
        return self.friction

    def step(self, t, q, v, setpoint, wrench):
        cmd = super().step(t, q, v, setpoint, wrench)
        info = cmd.info
        dx = info["pose_error"]
        # Roveda eqs. (3)–(5): E = Jᵀ h_f,c, h_f,c = −K Δx (J at the measured q, granted model)
        J = pin.computeFrameJacobian(self.model, self.data, q, self.fid, _LWA)
        Js = J if self._all_axes else J[self.rows]
        hfc = -(self.K @ (dx if self._all_axes else dx[self.rows]))   # Roveda eq. (4)
        np.matmul(Js.T, hfc, out=self._E)                               # Roveda eq. (5)
        info["friction_error_torque"] = self._E
        # E mapped back to joint torques through the impedance's response to an unmeasured joint
        # torque (see the class docstring): r = M̂(q) J⁺ M⁻¹ (−K Δx) = M̂ J⁻¹ M⁻¹ J⁻ᵀ E
        Mq = pin.crba(self.model, self.data, q)
        Mq = np.triu(Mq) + np.triu(Mq, 1).T
        JJt = Js @ Js.T + self._lam2_eye_m
        self._r[:] = Mq @ (Js.T @ np.linalg.solve(JJt, self.Minv @ hfc))
        info["friction_residual_torque"] = self._r
        info["friction_torque"] = self.friction.torque(v) if self.friction is not None else self._zero_tau
        return cmd

    def trial_parameters(self):
        out = super().trial_parameters()
        f = self.friction
        has_params = f is not None and hasattr(f, "params_vector")
        out["friction_params"] = f.params_vector().tolist() if has_params else None
        return out


class RovedaForceTrackingImpedance(CartesianImpedance):
    """Force-tracking Cartesian impedance of Roveda section IV (set-point law (15), G_d by (20)).

    Params: inertia M (V-B: 10), stiffness K (V-B: [100, 100, 100, 10, 10, 10]), damping_ratio
    (other axes and the approach, default 1), force_axis ("x", "y" or "z", world), push_sign
    (+1: the tool pushes along +axis), target_force_n f^d (N, > 0), contact_threshold_n (N,
    V-B: 5), force_gain G_p and additional_damping_ratio ξ (initial values; the learner sets
    them before each trial), plus the ``cartesian_impedance`` options.
    Logged: ``pose_error``, ``contact_force`` f (N, pressing force ≥ 0 when pushing),
    ``in_contact`` (0/1), ``setpoint_axis`` x^d along the axis (m, world), ``xe0`` the
    estimate of x_e^0 (m, world; NaN before contact).
    """

    logged = (
        *CartesianImpedance.logged,
        Logged("contact_force", (), "N", "measured contact force along the force axis (push sign applied)",
               role=CONTACT_FORCE),
        Logged("in_contact", (), "1", "1 when the controller detects contact, else 0", role=IN_CONTACT),
        Logged("setpoint_axis", (), "m", "the position set-point along the force axis"),
        Logged("xe0", (), "m", "the estimated environment position along the force axis"),
    )

    def __init__(self, context: ControllerContext, inertia: float | list[float] = 10.0,
                 stiffness: float | list[float] | tuple[float, ...] = _V_B_STIFFNESS,
                 damping: float | list[float] | None = None, damping_ratio: float | list[float] = 1.0,
                 force_axis: str = "x", push_sign: float = 1.0, target_force_n: float = 10.0,
                 contact_threshold_n: float = 5.0, force_gain: float = 1.0,
                 additional_damping_ratio: float = 1.0, orientation: list[list[float]] | None = None,
                 damping_lambda: float = 1e-3, nullspace_stiffness: float = 10.0,
                 nullspace_damping: float | None = None, posture: list[float] | None = None,
                 force_feedback: bool = True):
        super().__init__(context, inertia, stiffness, damping=damping, damping_ratio=damping_ratio,
                         orientation=orientation, damping_lambda=damping_lambda,
                         nullspace_stiffness=nullspace_stiffness, nullspace_damping=nullspace_damping,
                         posture=posture, task_axes=AXES, force_feedback=force_feedback)
        if force_axis not in ("x", "y", "z"):
            raise InvalidGains(f"controller.params.force_axis: expected 'x', 'y' or 'z', got {force_axis!r}")
        if push_sign not in (1, -1, 1.0, -1.0):
            raise InvalidGains(f"controller.params.push_sign: expected +1 or -1, got {push_sign!r}")
        if not target_force_n > 0:
            raise InvalidGains(f"controller.params.target_force_n: expected > 0 N, got {target_force_n}")
        if not contact_threshold_n > 0:
            raise InvalidGains(
                f"controller.params.contact_threshold_n: expected > 0 N, got {contact_threshold_n}")
        self.axis = "xyz".index(force_axis)
        self.push_sign = float(push_sign)
        self.target_force = float(target_force_n)
        self.contact_threshold = float(contact_threshold_n)
        self._axis_gains()
        self.set_force_tracking_gains(force_gain, additional_damping_ratio)
        self.reset()

    def _axis_gains(self) -> None:
        """K, M, D along the force axis (the set-point law (15) and G_d of (20) use them)."""
        force_axis = "xyz"[self.axis]
        self.k_axis = float(self.K[self.axis, self.axis])
        self.m_axis = float(self.M[self.axis, self.axis])
        if not self.k_axis > 0:
            raise InvalidGains(f"controller.params.stiffness: the force axis {force_axis!r} needs K > 0")
        off = np.abs(self.K[self.axis]).sum() - self.k_axis + np.abs(self.M[self.axis]).sum() - self.m_axis
        if off > 0:
            raise InvalidGains("controller.params: the force-tracking axis must be decoupled "
                               "(diagonal inertia and stiffness on that row)")
        off_d = np.abs(self.D[self.axis]).sum() - abs(self.D[self.axis, self.axis])
        if off_d > 0:
            raise InvalidGains("controller.params.damping: the force-tracking axis must be decoupled")
        self.d_axis = float(self.D[self.axis, self.axis])

    def set_impedance(self, stiffness, damping_ratio) -> None:
        """As :meth:`CartesianImpedance.set_impedance`; the force axis's K, M, D and G_d (eq. (20))
        follow (the stiffness along the force axis must stay > 0)."""
        super().set_impedance(stiffness, damping_ratio)
        self._axis_gains()
        self.set_force_tracking_gains(self.force_gain, self.xi)

    def target_force_n(self) -> float:
        """The force set-point f^d (N) (:class:`~impctl.controllers.base.TracksForce`)."""
        return self.target_force

    def force_axis_impedance(self) -> tuple[float, float]:
        """The target inertia M (kg) and stiffness K (N/m) along the force axis (G_d of eq. (20) and
        the learner's bound on ξ follow from them)."""
        return self.m_axis, self.k_axis

    def set_force_tracking_gains(self, force_gain: float, additional_damping_ratio: float) -> None:
        """G_p (dimensionless) and ξ (dimensionless, ≥ 0) for the next trial; G_d by Roveda eq. (20)."""
        gp, xi = float(force_gain), float(additional_damping_ratio)
        if not np.isfinite(gp):
            raise InvalidGains(f"force-tracking gain G_p must be finite, got {force_gain}")
        if not (np.isfinite(xi) and xi >= 0):
            raise InvalidGains(
                f"additional damping ratio ξ must be finite and >= 0, got {additional_damping_ratio}")
        self.force_gain = gp
        self.xi = xi
        self.g_d = 2.0 * xi * self.m_axis * np.sqrt(self.k_axis / self.m_axis)  # Roveda eq. (20), N·s/m

    def reset(self) -> None:
        self.in_contact = False
        self.xe0 = np.nan

    def step(self, t, q, v, setpoint, wrench):
        a, s = self.axis, self.push_sign
        f = -s * float(wrench[a])  # pressing force (N): the measured force is the environment's action
        if not self.in_contact and f > self.contact_threshold:
            pin.forwardKinematics(self.model, self.data, q)
            self.xe0 = float(pin.updateFramePlacement(self.model, self.data, self.fid).translation[a])
            self.in_contact = True
        pd, vd, ad = setpoint
        if self.in_contact:
            pin.forwardKinematics(self.model, self.data, q, v)
            pin.updateFramePlacement(self.model, self.data, self.fid)
            x_dot = float(pin.getFrameVelocity(self.model, self.data, self.fid, _LWA).linear[a])
            u_e0, u_dot = s * self.xe0, s * x_dot
            # Roveda eq. (15) in the push coordinate u = s·x. The impedance's own damping D_axis
            # still acts on u̇ (ẋ_d = 0 along the axis), so (15)'s term uses G_d − D_axis: the
            # total damping along the axis is exactly G_d (impedance damping 0 + G_d, see above).
            push = self.force_gain * self.target_force - (self.g_d - self.d_axis) * u_dot
            u_d = u_e0 + push / self.k_axis
            pd = np.array(pd, dtype=float)
            vd = np.array(vd, dtype=float)
            ad = np.array(ad, dtype=float)
            pd[a] = s * u_d
            vd[a] = 0.0
            ad[a] = 0.0
        cmd = super().step(t, q, v, (pd, vd, ad), wrench)
        info = cmd.info
        info["contact_force"] = f
        info["in_contact"] = 1.0 if self.in_contact else 0.0
        info["setpoint_axis"] = float(pd[a])
        info["xe0"] = self.xe0
        return cmd

    def trial_parameters(self):
        out = super().trial_parameters()
        out.update({"Gp": self.force_gain, "xi": self.xi, "G_d_nspm": self.g_d})
        return out


from ..registry import register  # noqa: E402

register("controller", "roveda_friction_impedance")(RovedaFrictionImpedance)
register("controller", "roveda_force_tracking_impedance")(RovedaForceTrackingImpedance)
