"""Cartesian impedance control with dynamics compensation (Roveda et al., appendix B).

Roveda eqs. (30)–(32), with the granted model (M̂, Ĉ, ĝ, friction estimate ĥ_f):

    τ = M̂(q) γ + Ĉ(q, q̇) q̇ + ĝ(q) + ĥ_f(q̇) − Jᵀ h            (30), one ``pin.rnea`` call
    γ = J⁺_λ (ẍ* − J̇ q̇)  [+ (I − J⁺_λ J) γ_null]                (31)
    ẍ* = ẍ_d + M⁻¹ (−D (ẋ − ẋ_d) − K Δx + h)                     (32)

with Δx = [p − p_d; e_R] and h the measured wrench (the environment's action on the
robot, world axes). With the exact model and h measured, the closed loop is the target
impedance M Δẍ + D Δẋ + K Δx = h (Roveda's stated result).

Deviations from the paper, on purpose:
- Orientation error e_R = R_d log₃(R_dᵀ R) ∈ ℝ³ (world axes), the rotation vector of the
  compliant frame relative to the desired frame (Roveda's R_c^d = R_dᵀR_c), instead of
  intrinsic Euler angles φ_cd with the transformation T(φ): the log map has no
  representation singularity for rotations below π, does not depend on an axis order,
  and makes the rotational stiffness K_r act about the same axes as the measured torque
  (no Tᵀ(φ) factor). For small errors both coincide.
- Eq. (30) as printed has no −Jᵀh term; without it the measured force enters (32) but the
  physical force also accelerates the arm, so the closed loop would not be (32). The
  force-compensating term is the one of the cited impedance design [27].
- Eq. (32) is printed with ṗ and without ẍ_d (set-point regulation); impctl tracks a moving
  reference, so ẋ − ẋ_d and ẍ_d appear (identical for constant references).
- J⁻¹ is a damped pseudo-inverse J⁺_λ = Jᵀ(JJᵀ + λ²I)⁻¹ (identical for λ = 0 and square
  J), and redundant arms (Panda) get a null-space posture term
  γ_null = K_n (q_posture − q) − D_n q̇ (acceleration level).
- ``task_axes`` selects rows of the 6-D task (e.g. x, y for the planar arm).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..dynamics import RobotDynamics
from ..exceptions import InvalidGains
from .base import Command, Controller, ControllerContext
from .gains import damping_from_ratio, gain_matrix

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
AXES = ("x", "y", "z", "rx", "ry", "rz")


class CartesianImpedance(Controller):
    """Cartesian impedance with dynamics compensation (Roveda eqs. (30)–(32)).

    Params (6×6 over [x, y, z, rx, ry, rz] before axis selection; scalars and diagonals ok):
        inertia: M (kg, kg·m²); stiffness: K (N/m, N·m/rad); damping: D (N·s/m, N·m·s/rad)
        or damping_ratio ξ (D_ii = 2ξ√(K_ii M_ii), Roveda V-A); orientation: desired rotation
        (3×3, world) or None for the initial tool orientation; damping_lambda: λ of the
        damped pseudo-inverse; nullspace_stiffness / nullspace_damping: K_n (1/s²), D_n (1/s);
        posture: q_posture (rad) or None for q0; task_axes: subset of AXES; force_feedback.
    """

    reference_space = "cartesian"
    requires_model = True

    def __init__(self, context: ControllerContext, inertia, stiffness, damping=None, damping_ratio=0.7,
                 orientation=None, damping_lambda: float = 1e-3, nullspace_stiffness: float = 10.0,
                 nullspace_damping: float | None = None, posture=None, task_axes=AXES,
                 force_feedback: bool = True):
        super().__init__(context)
        bad = [a for a in task_axes if a not in AXES]
        if bad or len(set(task_axes)) != len(task_axes) or not task_axes:
            raise InvalidGains(f"controller.params.task_axes: expected distinct names from {list(AXES)}, got {list(task_axes)}")
        self.rows = np.array([AXES.index(a) for a in task_axes])
        self.m = len(self.rows)
        m = self.m
        self.M = gain_matrix(inertia, m, "controller.params.inertia")
        self.K = gain_matrix(stiffness, m, "controller.params.stiffness", allow_zero=True)
        if damping is None:
            self.D = damping_from_ratio(self.M, self.K, damping_ratio)
        else:
            self.D = gain_matrix(damping, m, "controller.params.damping", allow_zero=True)
        self.Minv = np.linalg.inv(self.M)
        self.MinvD = self.Minv @ self.D
        self.MinvK = self.Minv @ self.K
        if damping_lambda < 0:
            raise InvalidGains(f"controller.params.damping_lambda must be >= 0, got {damping_lambda}")
        self.lam2 = float(damping_lambda) ** 2
        self.dyn = RobotDynamics(context.model)
        self.model, self.data = self.dyn.model, self.dyn.data
        self.fid = context.model.frame_id(context.tool_frame)
        self.nv = context.nv
        self.redundant = self.nv > m
        self.kn = float(nullspace_stiffness)
        self.dn = 2.0 * np.sqrt(self.kn) if nullspace_damping is None else float(nullspace_damping)
        self.posture = np.asarray(context.q0 if posture is None else posture, dtype=float)
        self.force_feedback = bool(force_feedback)
        self.friction = context.friction
        if orientation is None:
            self.R_d = self.dyn.frame_placement(context.q0, context.tool_frame).rotation
        else:
            R = np.asarray(orientation, dtype=float)
            if R.shape != (3, 3) or not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
                raise InvalidGains("controller.params.orientation: expected a 3x3 rotation matrix")
            self.R_d = R
        self._dx = np.zeros(6)
        self._dxd = np.zeros(6)
        self._zero_nv = np.zeros(self.nv)
        self._eye_m = np.eye(m)
        self._full = m == 6 and not self.redundant
        self._info = {}

    def step(self, t, q, v, setpoint, wrench):
        model, data, fid = self.model, self.data, self.fid
        pd, vd, ad = setpoint
        # kinematics with q̈ = 0: frame placement, velocity and classical acceleration (= J̇ q̇)
        pin.forwardKinematics(model, data, q, v, self._zero_nv)
        oMf = pin.updateFramePlacement(model, data, fid)
        twist = pin.getFrameVelocity(model, data, fid, _LWA).vector
        jdot_v = pin.getFrameClassicalAcceleration(model, data, fid, _LWA).vector
        pin.computeJointJacobians(model, data, q)
        J = pin.getFrameJacobian(model, data, fid, _LWA)
        dx = self._dx
        dx[:3] = oMf.translation - pd
        R_d = self.R_d
        dx[3:] = R_d @ pin.log3(R_d.T @ oMf.rotation)
        dxd = self._dxd
        dxd[:] = twist
        dxd[:3] -= vd[:3]
        rows = self.rows
        if self._full:
            h = wrench if self.force_feedback else 0.0
            xdd = -(self.MinvD @ dxd) - self.MinvK @ dx - jdot_v
            xdd[:3] += ad
            if self.force_feedback:
                xdd += self.Minv @ wrench
            Js = J
        else:
            h = wrench[rows] if self.force_feedback else 0.0
            xdd = -(self.MinvD @ dxd[rows]) - self.MinvK @ dx[rows] - jdot_v[rows]
            acc_d = np.zeros(6)
            acc_d[:3] = ad[:3]
            xdd += acc_d[rows]
            if self.force_feedback:
                xdd += self.Minv @ h
            Js = J[rows]
        JJt = Js @ Js.T
        if self.lam2:
            JJt += self.lam2 * self._eye_m
        y = np.linalg.solve(JJt, xdd)
        gamma = Js.T @ y
        if self.redundant:
            # null-space posture: (I − J⁺J) γ_null with J⁺ = Jᵀ(JJᵀ+λ²I)⁻¹
            g_null = self.kn * (self.posture - q) - self.dn * v
            gamma += g_null - Js.T @ np.linalg.solve(JJt, Js @ g_null)
        tau = pin.rnea(model, data, q, v, gamma).copy()
        if self.force_feedback:
            tau -= Js.T @ h
        if self.friction is not None:
            tau += self.friction.torque(v)
        info = self._info
        info["pose_error"] = dx.copy()
        return Command(tau, info)

    def trial_parameters(self):
        return {"stiffness_diag": np.diag(self.K).tolist(), "damping_diag": np.diag(self.D).tolist()}


from ..registry import register  # noqa: E402

register("controller", "cartesian_impedance")(CartesianImpedance)
