"""Cartesian impedance control with dynamics compensation (Roveda et al., appendix B).

Roveda eqs. (30)–(32), with the granted model (M̂, Ĉ, ĝ, friction estimate ĥ_f):

    τ = M̂(q) γ + Ĉ(q, q̇) q̇ + ĝ(q) + ĥ_f(q̇) − Jᵀ h            (30), one ``pin.rnea`` call
    γ = J⁺_λ (ẍ* − J̇ q̇)  [+ (I − J⁺_λ J) γ_null]                (31)
    ẍ* = ẍ_d + M⁻¹ (−D (ẋ − ẋ_d) − K Δx + h)                     (32)

with Δx = [p − p_d; e_R] and h the measured wrench (the environment's action on the
robot, world axes). With the exact model and h measured, the closed loop is the target
impedance M Δẍ + D Δẋ + K Δx = h (Roveda's stated result).

Deviations from the paper, on purpose:
- Orientation error e_R = R_d log₃(R_dᵀ R) = log₃(R R_dᵀ) ∈ ℝ³ (world axes), the rotation vector of the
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
- ``force_feedback=False`` (no F/T sensor) drops h from (30) and (32): the arm's own inertia
  then enters the interaction, and the static stiffness seen by the environment is no longer K.

Logged ``pose_error`` is Δx = [p − p_d; e_R] (Roveda's sign), not the e = x_d − x of Li/Ge.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dposv as _dposv

from ..dynamics import RobotDynamics
from ..exceptions import InvalidGains
from ..logged import DAMPING, STIFFNESS, Logged
from .base import Command, Controller, ControllerContext
from .gains import damping_from_ratio, impedance_matrices

_dot, _subtract = np.dot, np.subtract
# bound once: module globals are cheaper to reach than pin.<name> in step()
_forward_kinematics, _update_frame_placement, _joint_jacobians = (
    pin.forwardKinematics, pin.updateFramePlacement, pin.computeJointJacobians
)
_frame_jacobian, _frame_classical_acceleration, _log3, _rnea = (
    pin.getFrameJacobian, pin.getFrameClassicalAcceleration, pin.log3, pin.rnea
)
_new_command = tuple.__new__  # Command(tau, info) without the NamedTuple's Python-level __new__


def _nonneg(value, name: str) -> float:
    x = float(value)
    if not (np.isfinite(x) and x >= 0.0):
        raise InvalidGains(f"controller.params.{name}: must be a finite number >= 0, got {value!r}")
    return x


_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
AXES = ("x", "y", "z", "rx", "ry", "rz")


class CartesianImpedance(Controller):
    """Cartesian impedance with dynamics compensation (Roveda eqs. (30)–(32)).

    Params (6×6 over [x, y, z, rx, ry, rz] before axis selection; scalars and diagonals ok):
        inertia: M (kg, kg·m²); stiffness: K (N/m, N·m/rad); damping: D (N·s/m, N·m·s/rad)
        or damping_ratio ξ (every mode of M, K gets ξ: D = 2ξ M^½(M^-½KM^-½)^½M^½, which is
        Roveda V-A's D_ii = 2ξ√(K_ii M_ii) for diagonal M, K; see gains.damping_from_ratio);
        orientation: desired rotation (3×3, world) or None for the initial tool orientation; damping_lambda: λ of the
        damped pseudo-inverse; nullspace_stiffness / nullspace_damping: K_n (1/s²), D_n (1/s);
        posture: q_posture (rad) or None for q0; task_axes: subset of AXES; force_feedback.
    """

    reference_space = "cartesian"
    requires_model = True
    logged: ClassVar[tuple[Logged, ...]] = (
        Logged("stiffness", ("xyz", "xyz"), "N/m", "translational stiffness K over the selected x/y/z axes",
               role=STIFFNESS, constant=True),
        Logged("damping", ("xyz", "xyz"), "N·s/m", "translational damping D over the selected x/y/z axes",
               role=DAMPING, constant=True),
        Logged("pose_error", (6,), "m, rad", "[position; orientation] error, desired − actual (world axes)"),
    )

    def __init__(
        self,
        context: ControllerContext,
        inertia,
        stiffness,
        damping=None,
        damping_ratio=0.7,
        orientation=None,
        damping_lambda: float = 1e-3,
        nullspace_stiffness: float = 10.0,
        nullspace_damping: float | None = None,
        posture=None,
        task_axes=AXES,
        force_feedback: bool = True,
    ):
        super().__init__(context)
        bad = [a for a in task_axes if a not in AXES]
        if bad or len(set(task_axes)) != len(task_axes) or not task_axes:
            raise InvalidGains(
                f"controller.params.task_axes: expected distinct names from {list(AXES)}, got {list(task_axes)}"
            )
        self.rows = np.array([AXES.index(a) for a in task_axes])
        self.m = len(self.rows)
        m = self.m
        self.M, self.K, self.D = impedance_matrices(
            inertia, stiffness, damping, damping_ratio, m, stiffness_may_be_zero=True
        )
        # the ratio the damping was designed with (per axis); None when D was given
        self._damping_ratio: np.ndarray | None = (
            np.broadcast_to(np.asarray(damping_ratio, dtype=float), (m,)).copy() if damping is None else None
        )
        self.Minv = np.linalg.inv(self.M)
        self.lam2 = _nonneg(damping_lambda, "damping_lambda") ** 2
        self.dyn = RobotDynamics(context.granted_model())
        self.model, self.data = self.dyn.model, self.dyn.data
        self.fid = context.granted_model().frame_id(context.tool_frame)
        self.nv = context.nv
        self.redundant = self.nv > m
        self.kn = _nonneg(nullspace_stiffness, "nullspace_stiffness")
        self.dn = (
            2.0 * np.sqrt(self.kn) if nullspace_damping is None else _nonneg(nullspace_damping, "nullspace_damping")
        )
        self.posture = np.asarray(context.q0 if posture is None else posture, dtype=float)
        if self.posture.shape != (context.nq,) or not np.all(np.isfinite(self.posture)):
            raise InvalidGains(
                f"controller.params.posture: expected {context.nq} finite joint positions (rad), "
                f"got {np.asarray(posture).tolist()}"
            )
        self.force_feedback = bool(force_feedback)
        self.friction = context.friction
        if orientation is None:
            self.R_d = self.dyn.frame_placement(context.q0, context.tool_frame).rotation
        else:
            R = np.asarray(orientation, dtype=float)
            if R.shape != (3, 3) or not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
                raise InvalidGains("controller.params.orientation: expected a 3x3 rotation matrix")
            self.R_d = R
        self.R_dT = np.ascontiguousarray(self.R_d.T)
        # G maps z = [ẋ − ẋ_d; Δx; h; ẍ_d] (21) to the target acceleration ẍ* (6) of eq. (32);
        # the impedance matrices act on the selected axes only (other rows are zero).
        self._ix = np.ix_(self.rows, self.rows)
        lin = [i for i, r in enumerate(self.rows) if r < 3]
        self._lin_ix = np.ix_(lin, lin)
        self._G = np.zeros((6, 21))
        self._G[:, 12:18][self._ix] = self.Minv
        self._G[0:3, 18:21] = np.eye(3)
        # the target inertia's diagonal when M is diagonal (set_impedance's closed form), else None
        m_diag = np.diag(self.M).copy()
        self._m_diag = None if np.any(self.M - np.diag(m_diag)) else m_diag
        self._apply_gains(self.K, self.D)
        self._z = np.zeros(21)
        z = self._z
        # contiguous views into z: twist (6), its linear part (3), Δp (3), e_R (3), h (6), ẍ_d (3)
        # and Δx = [Δp; e_R] (6), the logged pose error
        self._z_views = (z[0:6], z[0:3], z[6:9], z[9:12], z[12:18], z[18:21], z[6:12])
        self._zero_nv = np.zeros(self.nv)
        self._lam2_eye = self.lam2 * np.eye(m)
        self._full = m == 6
        self._info: dict[str, Any] = {}
        # the per-step constants of step() in one tuple (G is updated in place by _apply_gains)
        self._hot = (self.model, self.data, self.fid, self._zero_nv, self._z, self._z_views, self.R_dT, self._G,
                     self._lam2_eye, self._full, self.force_feedback, self._info, self.redundant)

    def _apply_gains(self, K: np.ndarray, D: np.ndarray) -> None:
        """Install stiffness K and damping D ((m, m)) in the law of eq. (32)."""
        self.K, self.D = K, D
        self.MinvD = self.Minv @ D
        self.MinvK = self.Minv @ K
        # the −M⁻¹D and −M⁻¹K blocks of G (eq. (32)), in place: a step reads G
        self._G[:, 0:6][self._ix] = -self.MinvD
        self._G[:, 6:12][self._ix] = -self.MinvK
        # translational blocks over the selected x/y/z axes (logged for the viewer's ellipsoids)
        self._K_xyz = K[self._lin_ix]
        self._D_xyz = D[self._lin_ix]

    # --- variable impedance (impctl.controllers.base.VariableImpedance) ---------------------------
    def impedance_axes(self) -> tuple[str, ...]:
        """The selected task axes (names from :data:`AXES`)."""
        return tuple(AXES[r] for r in self.rows)

    def impedance(self) -> tuple[np.ndarray, np.ndarray]:
        """(diag K (m,) N/m or N·m/rad, damping ratio (m,)). InvalidGains for a coupled K (not diagonal).

        The ratio is the one D was designed with, or, for a given D, D_ii / (2 √(K_ii M_ii)) (0 where K_ii = 0).
        """
        k = np.diag(self.K).copy()
        if np.any(self.K - np.diag(k)):
            raise InvalidGains("controller.params.stiffness: a variable impedance is diagonal (one stiffness "
                               "per axis); this stiffness matrix is coupled")
        if self._damping_ratio is not None:
            return k, self._damping_ratio.copy()
        denom = 2.0 * np.sqrt(k * np.diag(self.M))
        ratio = np.divide(np.diag(self.D), denom, out=np.zeros(self.m), where=denom > 0)
        return k, ratio

    def set_impedance(self, stiffness, damping_ratio) -> None:
        """Stiffness (m,) (>= 0, N/m and N·m/rad) and damping ratio (m,) (>= 0) from the next step on;
        D = damping_from_ratio(M, diag K, ratio) (Roveda V-A's D_ii = 2 ξ_i √(K_ii M_ii) for diagonal M)."""
        k = np.asarray(stiffness, dtype=float)
        ratio = np.asarray(damping_ratio, dtype=float)
        if k.shape != (self.m,) or ratio.shape != (self.m,):
            raise InvalidGains(f"set_impedance: expected {self.m} stiffness values and {self.m} damping ratios "
                               f"(axes {list(self.impedance_axes())}), got shapes {k.shape} and {ratio.shape}")
        if not (np.isfinite(k).all() and (k >= 0).all()):
            raise InvalidGains(f"set_impedance: stiffness must be finite and >= 0, got {k.tolist()}")
        K = np.diag(k)
        if self._m_diag is not None:
            # damping_from_ratio's diagonal case, D_ii = 2 ξ_i √(K_ii M_ii), without its checks of M, K
            if not (np.isfinite(ratio).all() and (ratio >= 0).all()):
                raise InvalidGains(f"set_impedance: damping ratio must be finite and >= 0, got {ratio.tolist()}")
            D = np.diag(2.0 * ratio * np.sqrt(k * self._m_diag))
        else:
            D = damping_from_ratio(self.M, K, ratio)
        self._damping_ratio = np.array(ratio)
        self._apply_gains(K, D)

    def step(self, t, q, v, setpoint, wrench):
        # the per-step constants in one tuple, bound at construction: one attribute load
        model, data, fid, zero_nv, z, zv, R_dT, G, lam2_eye, full, force_feedback, info, redundant = self._hot
        pd, vd, ad = setpoint
        # One forward pass with q̈ = 0 gives the placement, and the frame's classical
        # acceleration is then exactly J̇ q̇ (no finite differences, no extra pass).
        _forward_kinematics(model, data, q, v, zero_nv)
        oMf = _update_frame_placement(model, data, fid)
        _joint_jacobians(model, data)
        J = _frame_jacobian(model, data, fid, _LWA)
        jdot_v = _frame_classical_acceleration(model, data, fid, _LWA).vector
        # z = [ẋ − ẋ_d (6); Δx (6); h (6); ẍ_d (3)] so that ẍ* − J̇q̇ = G z − J̇q̇ is one product
        J.dot(v, out=zv[0])
        _subtract(zv[1], vd, out=zv[1])
        _subtract(oMf.translation, pd, out=zv[2])
        # e_R = R_d log₃(R_dᵀ R) = log₃(R R_dᵀ) (adjoint identity): one product fewer
        zv[3][:] = _log3(oMf.rotation.dot(R_dT))
        if force_feedback:
            zv[4][:] = wrench
        zv[5][:] = ad
        xdd = G.dot(z)  # Roveda eq. (32), all rows
        xdd -= jdot_v
        if full:
            Js, xs, hs = J, xdd, zv[4]
        else:
            rows = self.rows
            Js, xs, hs = J[rows], xdd[rows], zv[4][rows]
        # Roveda eq. (31) with the damped pseudo-inverse J⁺ = Jᵀ (J Jᵀ + λ² I)⁻¹
        JsT = Js.T
        # J Jᵀ as a plain product with a contiguous copy of Jᵀ: numpy's A·Aᵀ special case (syrk, then a
        # triangle copy) gives the same matrix, bit for bit, more slowly
        A = Js.dot(JsT.copy())
        A += lam2_eye
        if redundant:
            _, y, fail = _dposv(A, xs)
        else:
            # A is symmetric (J Jᵀ is, bit for bit), so its transpose is the Fortran-ordered matrix LAPACK
            # reads; positional flags let dposv factor A and solve in place: the same arithmetic as the
            # keyword call without its copies (≈ 0.5 µs of the step)
            _, y, fail = _dposv(A.T, xs, 0, 1, 1)
            if fail:  # A and xs were overwritten: the same values again for the least squares below
                A = Js.dot(JsT) + lam2_eye
                xs = G.dot(z) - jdot_v
                xs = xs if full else xs[self.rows]
        if fail:  # J Jᵀ singular (only possible with λ = 0): least squares instead of Cholesky
            y = np.linalg.lstsq(A, xs, rcond=None)[0]
        gamma = JsT.dot(y)
        if redundant:
            # null-space posture (I − J⁺J) γ_null
            g_null = self.kn * (self.posture - q) - self.dn * v
            gamma += g_null - JsT.dot(_dposv(A, Js.dot(g_null))[1])
        # Roveda eq. (30): τ = M̂ γ + Ĉ q̇ + ĝ (+ ĥ_f) − Jᵀ h, the first three in one rnea call
        tau = _rnea(model, data, q, v, gamma) - JsT.dot(hs)
        friction = self.friction
        if friction is not None:
            tau += friction.torque(v)
        info["pose_error"] = zv[6]
        return _new_command(Command, (tau, info))

    def compiled_form(self) -> dict | None:
        """The kernel's form of :meth:`step` (this class's own step): the granted model, tool frame, G of
        eq. (32), R_dᵀ, λ², the task rows, the null-space posture terms, the friction estimate and M's
        diagonal (None for a coupled M)."""
        if type(self).step is not CartesianImpedance.step:
            return None
        return {"kind": "cartesian_impedance", "model": self.model, "frame_id": self.fid, "G": self._G.copy(),
                "R_dT": self.R_dT, "lam2": self.lam2, "force_feedback": self.force_feedback,
                "rows": self.rows.copy(), "posture": self.posture, "kn": self.kn, "dn": self.dn,
                "friction": self.friction,
                # M's diagonal when M is diagonal (set_impedance's closed form, the compiled stepper's), else None
                "inertia_diag": None if self._m_diag is None else self._m_diag.copy()}

    def constant_info(self) -> dict:
        return {"stiffness": self._K_xyz, "damping": self._D_xyz}

    def trial_parameters(self):
        return {"stiffness_diag": np.diag(self.K).tolist(), "damping_diag": np.diag(self.D).tolist()}


from ..registry import register  # noqa: E402

register("controller", "cartesian_impedance")(CartesianImpedance)
