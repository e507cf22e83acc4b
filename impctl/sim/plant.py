"""The simulated plant: the TRUE robot (possibly perturbed from the nominal model),
its joint friction, joint damping and torque limits. Controllers never see this object.

Forward dynamics (Pinocchio's articulated-body algorithm with external forces):

    M(q) q̈ + C(q, q̇) q̇ + g(q) = sat(τ) − h_f(q̇) − B q̇ + J_cᵀ f_c

f_c is the contact force (N, world axes) applied at the tool frame's origin; B = diag(URDF
``<dynamics damping>``) when ``joint_damping`` is on (N·m·s/rad).

The plant interface the simulator uses (a second plant kind, e.g. flexible joints, provides
the same): :meth:`Plant.saturate`, :meth:`Plant.contact_point_state`, the derivative
:meth:`Plant.acceleration` (for RK4) and :meth:`Plant.velocity_update` (the velocity half of a
semi-implicit Euler step), and :meth:`Plant.euler_step` (a whole semi-implicit Euler step with the
contact frame's new state, one call in the simulator's hot loop). The simulator never reads
anything else of the plant.

Implicit friction (``friction_integration="implicit"``, the scenario default; semi-implicit Euler
only — RK4 evaluates friction explicitly in its stages).
Friction and damping act joint by joint, so their velocity Jacobian is diagonal,
D(q̇) = diag(∂h_f,j/∂q̇_j) + B. Linearising them about the current velocity in the velocity
update (as MuJoCo's ``implicitfast`` does for joint damping) gives

    (M(q) + h D) (q̇⁺ − q̇) = h (τ − C q̇ − g − h_f(q̇) − B q̇ + J_cᵀ f_c)

which is the articulated-body algorithm run with the armature raised by h·D: one ``aba`` call,
no extra factorisation. Stiff friction (the smoothed Coulomb slope h_c/v_s, or a large viscous
coefficient on a light wrist) then stays stable at a step where the explicit update
(q̇⁺ = q̇ + h M⁻¹(…)) needs h < 2 m_jj/D_jj. Negative slopes (the falling branch of a Stribeck
curve) are clipped at 0: only the dissipative part is implicit, so M + hD stays positive
definite. ``"explicit"`` keeps the plain update (bit-identical to impctl before this option).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..exceptions import ImpctlError
from ..model import RobotModel

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
# bound once: module globals are cheaper to reach than pin.<name> in the per-step methods
_aba, _integrate, _forward_kinematics, _update_frame_placement, _frame_velocity = (
    pin.aba, pin.integrate, pin.forwardKinematics, pin.updateFramePlacement, pin.getFrameVelocity
)
FRICTION_INTEGRATION = ("implicit", "explicit")


class Plant:
    """True dynamics of the simulated robot.

    Args:
        robot: the true model (a perturbed copy of the nominal one, typically).
        friction: object with ``torque(v) -> (nv,)`` (see :mod:`impctl.friction`) or None;
            implicit integration also uses its ``velocity_slope(v)``.
        torque_limit_nm: symmetric limits |τ_j| ≤ limit_j (N·m), shape (nv,), or None.
        contact_frame: frame where contact forces act and the F/T sensor sits.
        joint_damping: apply the URDF's joint damping B (``model.damping``, N·m·s/rad).
        friction_integration: ``"implicit"`` or ``"explicit"`` (the default here, the update impctl
            always had; scenarios default to ``"implicit"``, ``simulation.friction_integration``),
            see the module docstring.
    """

    def __init__(
        self,
        robot: RobotModel,
        friction=None,
        torque_limit_nm=None,
        contact_frame: str | None = None,
        *,
        joint_damping: bool = True,
        friction_integration: str = "explicit",
    ):
        self.robot = robot
        self.model = robot.model
        self.data = robot.create_data()
        self.nq, self.nv = robot.nq, robot.nv
        self.friction = friction
        self.torque_limit: np.ndarray | None
        if torque_limit_nm is not None:
            lim = np.asarray(torque_limit_nm, dtype=float)
            if lim.shape != (self.nv,) or not np.all(lim > 0):
                raise ImpctlError(f"torque limits: expected {self.nv} positive values (N·m), got {lim}")
            self.torque_limit = lim
            self._neg_limit = -lim
        else:
            self.torque_limit = None
        if friction_integration not in FRICTION_INTEGRATION:
            raise ImpctlError(
                f"friction integration must be one of {', '.join(FRICTION_INTEGRATION)}, got {friction_integration!r}"
            )
        self.friction_integration = friction_integration
        damping = np.array(self.model.damping, dtype=float)
        self.joint_damping = np.asarray(damping if joint_damping else np.zeros(self.nv))
        self._has_damping = bool(np.any(self.joint_damping != 0.0))
        self._plain = friction is None and not self._has_damping
        self.contact_frame = contact_frame or robot.tool_frame
        self.frame_id = robot.frame_id(self.contact_frame)
        frame = self.model.frames[self.frame_id]
        self._joint_id = frame.parentJoint
        self._frame_in_joint = frame.placement
        self._fext = pin.StdVec_Force()
        for _ in range(self.model.njoints):
            self._fext.append(pin.Force.Zero())
        self._local_force = pin.Force.Zero()
        # euler_step's per-step constants in one tuple (one attribute load), None when friction, damping or
        # implicit integration take the general path; the last two are the step h (s) and h in every
        # joint's slot (a * h_vec is a * h bit for bit, without numpy's per-call scalar conversion)
        self._hot: tuple | None = None
        # implicit friction / damping: a private copy of the model whose armature carries h·D
        self._implicit = friction_integration == "implicit" and (friction is not None or self._has_damping)
        if self._implicit:
            self._model_implicit = pin.Model(self.model)
            self._data_implicit = self._model_implicit.createData()
            self._armature = np.array(self.model.armature, dtype=float)
        elif self._plain:
            self._hot = (self.model, self.data, self.frame_id, self._local_force, self._fext, self._joint_id,
                         self._frame_in_joint, np.nan, np.full(self.nv, np.nan))

    @property
    def has_dissipation(self) -> bool:
        """True when the plant has joint friction or (enabled) joint damping."""
        return self.friction is not None or self._has_damping

    def saturate(self, tau: np.ndarray) -> np.ndarray:
        """Torque after the actuator limits (a new array)."""
        if self.torque_limit is None:
            return tau.copy()
        out = np.minimum(tau, self.torque_limit)
        np.maximum(out, self._neg_limit, out=out)
        return out

    def euler_step(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, h: float, force_world=None, rotation=None):
        """One whole semi-implicit Euler step of ``h`` s: q̇⁺ = :meth:`velocity_update`, q⁺ = q ⊕ q̇⁺ h,
        then the contact frame's state at (q⁺, q̇⁺). Returns (q⁺, q̇⁺, position m, linear velocity
        m/s, rotation), the same values as those three calls made one after the other."""
        hot = self._hot
        if hot is None:
            v = self.velocity_update(q, v, tau, h, force_world, rotation)
            q = _integrate(self.model, q, v * h)
            pos, vel, rot = self.contact_point_state(q, v)
            return q, v, pos, vel, rot
        # no friction, no damping: the articulated-body pass alone, everything in one frame (the
        # hot path of the quickstart)
        model, data, fid, local, fext, joint_id, frame_in_joint, h_last, h_vec = hot
        if h != h_last:
            h_vec = np.full(self.nv, h)
            self._hot = (*hot[:7], h, h_vec)
        if force_world is None:
            v = v + _aba(model, data, q, v, tau) * h_vec
        else:
            local.linear = rotation.T.dot(force_world)
            fext[joint_id] = frame_in_joint.act(local)
            v = v + _aba(model, data, q, v, tau, fext) * h_vec
        q = _integrate(model, q, v * h_vec)
        _forward_kinematics(model, data, q, v)
        oMf = _update_frame_placement(model, data, fid)
        return q, v, oMf.translation, _frame_velocity(model, data, fid, _LWA).linear, oMf.rotation

    def contact_point_state(self, q: np.ndarray, v: np.ndarray):
        """(position m, linear velocity m/s, rotation) of the contact frame, world axes."""
        model, data, fid = self.model, self.data, self.frame_id
        _forward_kinematics(model, data, q, v)
        oMf = _update_frame_placement(model, data, fid)
        return oMf.translation, _frame_velocity(model, data, fid, _LWA).linear, oMf.rotation

    def _external(self, force_world, rotation):
        # contact force at the frame origin → the frame's local axes → the parent joint frame
        local = self._local_force
        local.linear = rotation.T.dot(force_world)
        self._fext[self._joint_id] = self._frame_in_joint.act(local)
        return self._fext

    def acceleration(
        self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, force_world=None, rotation=None
    ) -> np.ndarray:
        """q̈ (nv,) for applied torque ``tau`` (already saturated) and contact force (N, world).

        ``force_world`` None means no contact (the cheaper articulated-body pass without
        external forces); ``rotation`` is the contact frame's orientation (frame → world).
        Friction and damping are evaluated at ``v`` (explicitly).
        """
        if self.friction is not None:
            tau = tau - self.friction.torque(v)
        if self._has_damping:
            tau = tau - self.joint_damping * v
        if force_world is None:
            return pin.aba(self.model, self.data, q, v, tau)
        return pin.aba(self.model, self.data, q, v, tau, self._external(force_world, rotation))

    def velocity_update(
        self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, h: float, force_world=None, rotation=None
    ) -> np.ndarray:
        """q̇⁺ of one semi-implicit Euler step of ``h`` s (friction and damping implicit when
        enabled, see the module docstring); the caller then sets q⁺ = q ⊕ q̇⁺ h."""
        if not self._implicit:
            if self._plain:
                # no friction, no damping: the articulated-body pass alone (the hot path of the
                # quickstart; the same arithmetic as acceleration() below, without its calls)
                if force_world is None:
                    return v + _aba(self.model, self.data, q, v, tau) * h
                local = self._local_force
                local.linear = rotation.T.dot(force_world)
                fext = self._fext
                fext[self._joint_id] = self._frame_in_joint.act(local)
                return v + _aba(self.model, self.data, q, v, tau, fext) * h
            return v + self.acceleration(q, v, tau, force_world, rotation) * h
        slope = self.joint_damping.copy()
        if self.friction is not None:
            tau = tau - self.friction.torque(v)
            slope += np.maximum(self.friction.velocity_slope(v), 0.0)
        if self._has_damping:
            tau = tau - self.joint_damping * v
        model = self._model_implicit
        model.armature = self._armature + h * slope
        if force_world is None:
            a = pin.aba(model, self._data_implicit, q, v, tau)
        else:
            a = pin.aba(model, self._data_implicit, q, v, tau, self._external(force_world, rotation))
        return v + a * h
