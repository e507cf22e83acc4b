"""The simulated plant: the TRUE robot (possibly perturbed from the nominal model),
its joint friction and torque limits. Controllers never see this object.

Forward dynamics (Pinocchio's articulated-body algorithm with external forces):

    M(q) q̈ + C(q, q̇) q̇ + g(q) = sat(τ) − h_f(q̇) + J_cᵀ f_c

f_c is the contact force (N, world axes) applied at the tool frame's origin.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..exceptions import ImpctlError
from ..model import RobotModel

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class Plant:
    """True dynamics of the simulated robot.

    Args:
        robot: the true model (a perturbed copy of the nominal one, typically).
        friction: object with ``torque(v) -> (nv,)`` (see :mod:`impctl.friction`) or None.
        torque_limit_nm: symmetric limits |τ_j| ≤ limit_j (N·m), shape (nv,), or None.
        contact_frame: frame where contact forces act and the F/T sensor sits.
    """

    def __init__(
        self, robot: RobotModel, friction=None, torque_limit_nm=None, contact_frame: str | None = None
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
        self.contact_frame = contact_frame or robot.tool_frame
        self.frame_id = robot.frame_id(self.contact_frame)
        frame = self.model.frames[self.frame_id]
        self._joint_id = frame.parentJoint
        self._frame_in_joint = frame.placement
        self._fext = pin.StdVec_Force()
        for _ in range(self.model.njoints):
            self._fext.append(pin.Force.Zero())
        self._local_force = pin.Force.Zero()

    def saturate(self, tau: np.ndarray) -> np.ndarray:
        """Torque after the actuator limits (a new array)."""
        if self.torque_limit is None:
            return tau.copy()
        out = np.minimum(tau, self.torque_limit)
        np.maximum(out, self._neg_limit, out=out)
        return out

    def contact_point_state(self, q: np.ndarray, v: np.ndarray):
        """(position m, linear velocity m/s, rotation) of the contact frame, world axes."""
        pin.forwardKinematics(self.model, self.data, q, v)
        oMf = pin.updateFramePlacement(self.model, self.data, self.frame_id)
        vel = pin.getFrameVelocity(self.model, self.data, self.frame_id, _LWA)
        return oMf.translation, vel.linear, oMf.rotation

    def acceleration(
        self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, force_world=None, rotation=None
    ) -> np.ndarray:
        """q̈ (nv,) for applied torque ``tau`` (already saturated) and contact force (N, world).

        ``force_world`` None means no contact (the cheaper articulated-body pass without
        external forces); ``rotation`` is the contact frame's orientation (frame → world).
        """
        if self.friction is not None:
            tau = tau - self.friction.torque(v)
        if force_world is None:
            return pin.aba(self.model, self.data, q, v, tau)
        # contact force at the frame origin → the frame's local axes → the parent joint frame
        local = self._local_force
        local.linear = rotation.T.dot(force_world)
        self._fext[self._joint_id] = self._frame_in_joint.act(local)
        return pin.aba(self.model, self.data, q, v, tau, self._fext)
