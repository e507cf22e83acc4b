"""Typed wrappers over Pinocchio's rigid-body algorithms, bound to one ``pin.Data``.

Joint-space equation of motion (all impctl modules use this form):

    M(q) q̈ + C(q, q̇) q̇ + g(q) = τ + Jᵀ(q) h_ext

with M (nv, nv) in kg·m² (or kg for prismatic joints), C in the Christoffel form so that
Ṁ − 2C is skew-symmetric, g (nv,) in N·m. Spatial quantities are 6-vectors [linear; angular]
(Pinocchio's order). Every Jacobian names its reference frame:

- ``"local_world_aligned"`` (default): origin at the frame, axes of the world;
  J q̇ = [ṗ_world; ω_world].
- ``"world"``: Pinocchio's WORLD convention (spatial velocity at the world origin).
- ``"local"``: origin and axes of the frame.

A :class:`RobotDynamics` owns its ``pin.Data``: build one per consumer (controller,
plant, identification) from the same immutable :class:`~impctl.model.RobotModel`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .exceptions import ModelError
from .model import RobotModel

REFERENCE_FRAMES = {
    "local_world_aligned": pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
    "world": pin.ReferenceFrame.WORLD,
    "local": pin.ReferenceFrame.LOCAL,
}


def reference_frame(name: str) -> pin.ReferenceFrame:
    try:
        return REFERENCE_FRAMES[name]
    except KeyError:
        raise ModelError(
            f"unknown reference frame {name!r}; accepted: {', '.join(REFERENCE_FRAMES)}"
        ) from None


@dataclass(frozen=True)
class FramePose:
    """A frame's placement in the world: translation_m (3,), rotation (3, 3) (frame → world)."""

    translation_m: np.ndarray
    rotation: np.ndarray

    def as_homogeneous(self) -> np.ndarray:
        out = np.eye(4)
        out[:3, :3] = self.rotation
        out[:3, 3] = self.translation_m
        return out


class RobotDynamics:
    """M, C, g, bias, kinematics and task-space quantities of one robot model.

    Shapes: q (nq,) rad, v (nv,) rad/s, a (nv,) rad/s². Methods copy their results out of
    ``pin.Data`` so that later calls do not alias them.
    """

    def __init__(self, robot: RobotModel):
        self.robot = robot
        self.model = robot.model
        self.data = robot.create_data()
        self.nq = robot.nq
        self.nv = robot.nv

    # --- checks ------------------------------------------------------------------------------
    def _q(self, q) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != (self.nq,):
            raise ModelError(f"{self.robot.name}: expected q of shape ({self.nq},), got {q.shape}")
        return q

    def _v(self, v, label="v") -> np.ndarray:
        v = np.asarray(v, dtype=float)
        if v.shape != (self.nv,):
            raise ModelError(f"{self.robot.name}: expected {label} of shape ({self.nv},), got {v.shape}")
        return v

    # --- joint space -------------------------------------------------------------------------
    def mass_matrix(self, q) -> np.ndarray:
        """M(q) (nv, nv), symmetric positive definite (both triangles filled)."""
        M = pin.crba(self.model, self.data, self._q(q))
        M = np.triu(M) + np.triu(M, 1).T
        return M

    def coriolis(self, q, v) -> np.ndarray:
        """C(q, q̇) (nv, nv) in Christoffel form: C q̇ are the Coriolis/centrifugal torques (N·m)."""
        return pin.computeCoriolisMatrix(self.model, self.data, self._q(q), self._v(v)).copy()

    def gravity(self, q) -> np.ndarray:
        """g(q) (nv,): joint torques that hold the robot still against gravity (N·m)."""
        return pin.computeGeneralizedGravity(self.model, self.data, self._q(q)).copy()

    def bias(self, q, v) -> np.ndarray:
        """C(q, q̇) q̇ + g(q) (nv,) in N·m."""
        return pin.nonLinearEffects(self.model, self.data, self._q(q), self._v(v)).copy()

    def inverse_dynamics(self, q, v, a) -> np.ndarray:
        """τ = M a + C v + g (nv,) in N·m (recursive Newton–Euler)."""
        return pin.rnea(self.model, self.data, self._q(q), self._v(v), self._v(a, "a")).copy()

    def forward_dynamics(self, q, v, tau) -> np.ndarray:
        """q̈ = M⁻¹(τ − C v − g) (nv,) in rad/s² (articulated-body algorithm)."""
        return pin.aba(self.model, self.data, self._q(q), self._v(v), self._v(tau, "tau")).copy()

    def torque_regressor(self, q, v, a) -> np.ndarray:
        """Y(q, v, a) (nv, 10·nv) with τ = Y π for π = robot.inertial_parameters()."""
        return pin.computeJointTorqueRegressor(
            self.model, self.data, self._q(q), self._v(v), self._v(a, "a")
        ).copy()

    def kinetic_energy(self, q, v) -> float:
        return float(pin.computeKineticEnergy(self.model, self.data, self._q(q), self._v(v)))

    def potential_energy(self, q) -> float:
        return float(pin.computePotentialEnergy(self.model, self.data, self._q(q)))

    # --- frames ------------------------------------------------------------------------------
    def frame_placement(self, q, frame: str) -> FramePose:
        """Placement of ``frame`` in the world frame (translation m, rotation frame → world)."""
        fid = self.robot.frame_id(frame)
        pin.forwardKinematics(self.model, self.data, self._q(q))
        oMf = pin.updateFramePlacement(self.model, self.data, fid)
        return FramePose(oMf.translation.copy(), oMf.rotation.copy())

    def frame_jacobian(self, q, frame: str, reference: str = "local_world_aligned") -> np.ndarray:
        """J (6, nv) of ``frame`` in the named reference frame (see module docstring)."""
        fid = self.robot.frame_id(frame)
        return pin.computeFrameJacobian(
            self.model, self.data, self._q(q), fid, reference_frame(reference)
        ).copy()

    def frame_velocity(self, q, v, frame: str, reference: str = "local_world_aligned") -> np.ndarray:
        """Spatial velocity [v (m/s); ω (rad/s)] (6,) of ``frame`` in the named reference frame."""
        fid = self.robot.frame_id(frame)
        pin.forwardKinematics(self.model, self.data, self._q(q), self._v(v))
        return pin.getFrameVelocity(self.model, self.data, fid, reference_frame(reference)).vector.copy()

    def jdot_v(self, q, v, frame: str, reference: str = "local_world_aligned") -> np.ndarray:
        """J̇(q, q̇) q̇ (6,) of ``frame``: the classical acceleration of the frame at q̈ = 0.

        Linear part in m/s², angular in rad/s². This is the quantity the Cartesian
        impedance law subtracts (Roveda eq. (31)).
        """
        fid = self.robot.frame_id(frame)
        pin.forwardKinematics(self.model, self.data, self._q(q), self._v(v), np.zeros(self.nv))
        return pin.getFrameClassicalAcceleration(
            self.model, self.data, fid, reference_frame(reference)
        ).vector.copy()

    def task_space_inertia(self, q, frame: str, damping: float = 0.0) -> np.ndarray:
        """Λ(q) = (J M⁻¹ Jᵀ + damping·I)⁻¹ (6, 6), J in the local-world-aligned frame.

        Units kg (translational block) and kg·m² (rotational block). ``damping`` > 0
        regularises near singularities and for arms with fewer than 6 joints.
        """
        J = self.frame_jacobian(q, frame)
        M = self.mass_matrix(q)
        Minv_JT = np.linalg.solve(M, J.T)
        A = J @ Minv_JT + damping * np.eye(6)
        return np.linalg.inv(A)
