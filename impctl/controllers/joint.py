"""Joint-space controllers: gravity-compensated PD and joint impedance with inverse dynamics.

Both accept a learned feed-forward torque profile (``set_feedforward``), the hook the
P-type ILC baseline (:mod:`impctl.learning.ilc`) uses.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..dynamics import RobotDynamics
from ..exceptions import InvalidGains
from ..logged import TASK_POSITION_ERROR, Logged
from .base import Command, Controller, ControllerContext
from .gains import damping_from_ratio, gain_matrix, impedance_matrices

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class _FeedforwardMixin:
    """A time-indexed feed-forward torque τ_ff[k] (n_steps, nv), N·m, added to the command."""

    feedforward: np.ndarray | None = None
    context: ControllerContext

    def set_feedforward(self, tau_ff: np.ndarray | None) -> None:
        if tau_ff is not None:
            tau_ff = np.asarray(tau_ff, dtype=float)
            shape = (self.context.n_steps, self.context.nv)
            if tau_ff.shape != shape:
                raise InvalidGains(f"feed-forward torque: expected shape {shape}, got {tau_ff.shape}")
        self.feedforward = tau_ff

    def _ff(self, t: float):
        if self.feedforward is None:
            return 0.0
        k = min(int(t / self.context.control_dt_s + 0.5), self.context.n_steps - 1)
        return self.feedforward[k]


class GravityCompensatedPD(_FeedforwardMixin, Controller):
    """τ = K_p (q_d − q) + K_d (q̇_d − q̇) + ĝ(q) [+ τ_ff(t)].

    ĝ comes from the granted model (none granted: no gravity compensation). K_p in N·m/rad,
    K_d in N·m·s/rad (scalars, diagonals, or SPD matrices).
    """

    reference_space = "joint"
    requires_model = False
    logged = (Logged("joint_error", ("nv",), "rad", "q_d − q (measured)", role=TASK_POSITION_ERROR),)

    def __init__(self, context: ControllerContext, kp, kd):
        super().__init__(context)
        n = context.nv
        self.kp = gain_matrix(kp, n, "controller.params.kp")
        self.kd = gain_matrix(kd, n, "controller.params.kd", allow_zero=True)
        self.dyn = RobotDynamics(context.model) if context.model is not None else None
        self.feedforward = None

    def step(self, t, q, v, setpoint, wrench):
        qd, vd, _ = setpoint
        e = qd - q
        tau = self.kp @ e + self.kd @ (vd - v)
        if self.dyn is not None:
            tau += pin.computeGeneralizedGravity(self.dyn.model, self.dyn.data, q)
        tau = tau + self._ff(t)
        return Command(tau, {"joint_error": e})

    def compiled_form(self) -> dict | None:
        """The kernel's form of :meth:`step` (this class's own step): the granted model (None: no gravity
        compensation), K_p, K_d and the learned feed-forward (a function of t giving τ_ff, or None)."""
        if type(self).step is not GravityCompensatedPD.step or type(self)._ff is not _FeedforwardMixin._ff:
            return None
        return {"kind": "pd_gravity", "model": None if self.dyn is None else self.dyn.model,
                "kp": self.kp, "kd": self.kd, "feedforward": None if self.feedforward is None else self._ff}


class JointImpedance(_FeedforwardMixin, Controller):
    """Joint impedance by inverse dynamics with the granted model:

        a_ref = q̈_d + M_d⁻¹ (D_d (q̇_d − q̇) + K_d (q_d − q) + τ_ext)
        τ     = M̂(q) a_ref + Ĉ(q, q̇) q̇ + ĝ(q) − τ_ext  [+ τ_ff]    (one rnea call)

    With the exact model the closed loop is M_d ë + D_d ė + K_d e = −τ_ext (e = q_d − q), i.e. the
    target impedance against the external joint torque τ_ext = Jᵀ f (measured wrench at
    the tool, used when ``force_feedback``). Units: M_d kg·m², D_d N·m·s/rad, K_d N·m/rad.
    """

    reference_space = "joint"
    requires_model = True
    logged = (Logged("joint_error", ("nv",), "rad", "q_d − q (measured)", role=TASK_POSITION_ERROR),)

    def __init__(
        self,
        context: ControllerContext,
        inertia,
        stiffness,
        damping=None,
        damping_ratio=1.0,
        force_feedback: bool = True,
    ):
        super().__init__(context)
        n = context.nv
        self.Md, self.Kd, self.Dd = impedance_matrices(inertia, stiffness, damping, damping_ratio, n)
        # the ratio the damping was designed with (per joint); None when D_d was given
        self._damping_ratio: np.ndarray | None = (
            np.broadcast_to(np.asarray(damping_ratio, dtype=float), (n,)).copy() if damping is None else None
        )
        self.Md_inv = np.linalg.inv(self.Md)
        self.Md_inv_Dd = self.Md_inv @ self.Dd
        self.Md_inv_Kd = self.Md_inv @ self.Kd
        self.dyn = RobotDynamics(context.granted_model())
        self.frame_id = context.granted_model().frame_id(context.tool_frame)
        self.force_feedback = force_feedback
        self.feedforward = None

    def step(self, t, q, v, setpoint, wrench):
        model, data = self.dyn.model, self.dyn.data
        qd, vd, ad = setpoint
        e = qd - q
        a_ref = ad + self.Md_inv_Dd @ (vd - v) + self.Md_inv_Kd @ e
        tau_ext = None
        if self.force_feedback and wrench.any():
            J = pin.computeFrameJacobian(model, data, q, self.frame_id, _LWA)
            tau_ext = J.T @ wrench
            a_ref = a_ref + self.Md_inv @ tau_ext
        tau = pin.rnea(model, data, q, v, a_ref).copy()
        if tau_ext is not None:
            tau -= tau_ext
        if self.context.friction is not None:
            tau += self.context.friction.torque(v)
        tau = tau + self._ff(t)
        return Command(tau, {"joint_error": e})

    def compiled_form(self) -> dict | None:
        """The kernel's form of :meth:`step` (this class's own step, no feed-forward profile): the granted
        model, tool frame, M_d⁻¹, M_d⁻¹D_d, M_d⁻¹K_d, force feedback and the friction estimate."""
        if type(self).step is not JointImpedance.step or type(self)._ff is not _FeedforwardMixin._ff:
            return None
        return {"kind": "joint_impedance", "model": self.dyn.model, "frame_id": self.frame_id,
                "Md_inv": self.Md_inv, "Md_inv_Dd": self.Md_inv_Dd, "Md_inv_Kd": self.Md_inv_Kd,
                "force_feedback": self.force_feedback, "friction": self.context.friction,
                "feedforward": None if self.feedforward is None else self._ff}

    # --- variable impedance (impctl.controllers.base.VariableImpedance) ---------------------------
    def impedance_axes(self) -> tuple[str, ...]:
        """The joints' names (the granted model's)."""
        return tuple(self.dyn.model.names[1:])

    def impedance(self) -> tuple[np.ndarray, np.ndarray]:
        """(diag K_d (nv,) N·m/rad, damping ratio (nv,)); InvalidGains for a coupled K_d."""
        k = np.diag(self.Kd).copy()
        if np.any(self.Kd - np.diag(k)):
            raise InvalidGains("controller.params.stiffness: a variable impedance is diagonal (one stiffness "
                               "per joint); this stiffness matrix is coupled")
        if self._damping_ratio is not None:
            return k, self._damping_ratio.copy()
        return k, np.diag(self.Dd) / (2.0 * np.sqrt(k * np.diag(self.Md)))

    def set_impedance(self, stiffness, damping_ratio) -> None:
        """K_d = diag(stiffness) (> 0, N·m/rad) and D_d from the ratio (>= 0) and M_d, from the next step on."""
        n = self.context.nv
        k = np.asarray(stiffness, dtype=float)
        ratio = np.asarray(damping_ratio, dtype=float)
        if k.shape != (n,) or ratio.shape != (n,):
            raise InvalidGains(f"set_impedance: expected {n} stiffness values and {n} damping ratios, "
                               f"got shapes {k.shape} and {ratio.shape}")
        if not (np.all(np.isfinite(k)) and np.all(k > 0)):
            raise InvalidGains(f"set_impedance: joint stiffness must be finite and > 0, got {k.tolist()}")
        self.Kd = np.diag(k)
        self.Dd = damping_from_ratio(self.Md, self.Kd, ratio)
        self._damping_ratio = np.array(ratio)
        self.Md_inv_Dd = self.Md_inv @ self.Dd
        self.Md_inv_Kd = self.Md_inv @ self.Kd


from ..registry import register  # noqa: E402

register("controller", "pd_gravity")(GravityCompensatedPD)
register("controller", "joint_impedance")(JointImpedance)
