"""Li/Ge neural-network learning impedance control, and the high-gain learning baseline "[16]".

Both controllers are model-free: they are granted NO dynamic model (``requires_model =
False``); they use the robot's KINEMATICS only (forward kinematics and the tool Jacobian),
which the issue treats as known. The learned quantities are profiles over the trial's time
samples (Li/Ge: Θ̂ᵏ(t), B̂ᵏ(t) are functions of t updated pointwise across trials); the
controllers hold them, and the learners of :mod:`impctl.learning.li_ge` commit/update them
between trials.

Common machinery (Li/Ge section 3), in JOINT space as the paper's eq. (7):

    e = q_d − q,  target impedance  M_d ë + C_d ė + G_d e = f                            (7)
    impedance error  w = M_d ë + C_d ė + G_d e − f                                       (8)
    K_d = M_d⁻¹C_d, K_p = M_d⁻¹G_d, K_f = M_d⁻¹;  Λ + Γ = K_d,  ΓΛ = K_p                (10), (11)
    d/dt f̂_l + Γ f̂_l = K_f f̂                                                            (13)
    q̇_r = q̇_d + Λe − f̂_l,   q̈_r = q̈_d + Λė − d/dt f̂_l                                  (19)
    z̄ = ė + Λe − f̂_l = q̇_r − q̇                                                          (20)

M_d, C_d, G_d are diagonal (Remark 2), so Λ, Γ are diagonal and per joint the roots of
s² − K_d s + K_p = 0 (section 4: 1.013 and 78.99 1/s). The paper does not say which root is
Λ. ``lambda_root="small"`` (default) takes the smaller. Why: before the networks have
learned M, the loop from a torque change δτ to z̄ is z̄ = −(s + Λ)/(M s² + K s + KΛ) δτ, and
Re of its inverse is K − MΛω²/(Λ² + ω²) → K − MΛ at high frequency. An update δτ = γ z̄
(the form of every law here) contracts at frequency ω only where that real part is
positive, so K > MΛ is needed; with K = I and Λ = 79 it fails for any inertia above
0.013 kg·m² (the planar arm has 0.02–0.06), and the learning diverges (measured, see the
benchmark). ``"large"`` is available for comparison.

f is the interaction force in joint space with the paper's sign, the force the ROBOT exerts
on the environment (eq. (1): M q̈ + C q̇ + G = τ − f). The simulator's measured wrench h is
the environment's action on the robot (world axes, at the tool frame), so
f̂ = −J(q)ᵀ h (J the 6×n tool Jacobian, world-aligned). Li/Ge's contact law
f_x = K_e(x − x0) is that force along +x; the wall SpringDamperPlane(point x0, normal −x)
pushes the robot with h_x = −K_e(x − x0), and f̂_x = −h_x = K_e(x − x0). ✓

Cartesian references (Li/Ge eq. (43), the tip's x_d(t)) are converted once, at construction,
to q_d(t), q̇_d = J⁻¹ẋ_d, q̈_d = J⁻¹(ẍ_d − J̇q̇_d) on the control grid by Newton IK from q0
on the ``task_axes`` rows of J (square: as many task axes as joints). Joint references are
used directly (the UR10 joint-space case).

Logged per step (``info``): ``impedance_error`` w (eq. (8), N·m, shape (n,)), with ë from
the backward difference of the measured q̇ and f the measured f̂ (the controller never sees
the true force); ``position_error`` = desired − actual in the task space (m, task axes) for
Cartesian references, q_d − q (rad) for joint ones; ``z_bar`` (rad/s); ``tau_switching``
(the sign-function torque, N·m).

**Signs (derived, not copied).** With e = q_d − q and z̄ = q̇_r − q̇ the closed loop of (17) is

    M ˙z̄ + C z̄ = (M − M̂) q̈_r + (C − Ĉ) q̇_r + (G − Ĝ) − τ_fb − τ_com − f̃,   f̃ = f̂ − f

so U = ½ z̄ᵀM z̄ decreases only with τ_fb = +K z̄ and τ_com = +L B̂ (the printed (21), (22)
have minus signs, consistent with e = q − q_d, not with the paper's own (7)); and
V = ½∫ tr(Θ̃ᵀSΘ̃) with Θ̃ = Θ̂ − Θ cancels the cross terms only if the estimates GROW along
+z̄ q̈_rᵀ, +z̄ q̇_rᵀ, +z̄ (the printed (23) has −). This module implements the derived signs:

    τ = M̂ q̈_r + Ĉ q̇_r + Ĝ + K z̄ + L B̂ + f̂                                           (17)–(22)
    Θ̂ᵏ_M,ij = Θ̂ᵏ⁻¹_M,ij + s_M,i⁻¹ ξ_M z̄_i q̈_r,j   (likewise C with q̇_r, G without)       (23)
    B̂ᵏ = B̂ᵏ⁻¹ + s_B⁻¹ Lᵀ z̄,   L = [σ(z̄), σ(z̄)‖q̈_r‖, σ(z̄)‖q̇_r‖]                       (21), (23)

with σ = sgn (the paper) or a saturation sat(z̄/φ) (Remark 4's "smooth threshold function").
Interpretation of the gain matrices: S_M, S_C, S_G scale row i of each GL matrix by s_i⁻¹
(the proof's tr(Θ̃ᵀSΘ̃) needs nothing else; with S = sI all readings coincide); S_B is
printed 2×2 but B̂ ∈ ℝ³, so S_B = s_B I₃.

The learning law (23) uses z̄ of the CURRENT trial k at time t: it is applied inside the
step when the learner selects ``law="current"`` (the literal paper); with ``law="previous"``
the learner applies it between trials with a lead (see :mod:`impctl.learning.li_ge`).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..approximators.rbf import GaussianRBF
from ..exceptions import ImpctlError, InvalidGains
from ..kinematics import KinematicsOnlyModel
from ..logged import (
    IMPEDANCE_ERROR,
    JOINT_STIFFNESS,
    SLIDING_VARIABLE,
    SWITCHING_TORQUE,
    TASK_POSITION_ERROR,
    Logged,
)
from .base import Command, Controller, ControllerContext
from .gains import gain_matrix

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
AXES = ("x", "y", "z", "rx", "ry", "rz")


def _diag_gain(value, n: int, label: str) -> np.ndarray:
    """Diagonal entries (n,) of a positive diagonal gain (Li/Ge Remark 2: diagonal M_d, C_d, G_d)."""
    mat = gain_matrix(value, n, label)
    if not np.allclose(mat, np.diag(np.diag(mat))):
        raise InvalidGains(f"{label}: Li/Ge Remark 2 needs a diagonal matrix, got {mat.tolist()}")
    return np.diag(mat).copy()


def impedance_factors(md, cd, gd, root: str = "small") -> tuple[np.ndarray, np.ndarray]:
    """Diagonal Λ, Γ of Li/Ge eq. (11): Λ + Γ = M_d⁻¹C_d, ΓΛ = M_d⁻¹G_d (Λ̇ = 0, Remark 2).

    Per joint Λ, Γ are the two roots of s² − K_d s + K_p = 0 (both positive when real);
    ``root`` = "small" gives Λ the smaller one, "large" the larger. Raises InvalidGains when the
    roots are complex (C_d² < 4 M_d G_d: no real positive-definite factorisation exists). Units: 1/s.
    """
    md, cd, gd = (np.asarray(a, dtype=float) for a in (md, cd, gd))
    kd = cd / md
    kp = gd / md
    disc = kd * kd - 4.0 * kp
    if np.any(disc < 0):
        raise InvalidGains(
            "Li/Ge eq. (11) needs real Λ, Γ: C_d² >= 4 M_d G_d per joint; got "
            f"K_d = {kd.tolist()}, K_p = {kp.tolist()} (1/s, 1/s²)"
        )
    if root not in ("large", "small"):
        raise InvalidGains(f"controller.params.lambda_root: expected 'large' or 'small', got {root!r}")
    big = 0.5 * (kd + np.sqrt(disc))
    small = kp / big  # the other root, computed without cancellation
    lam = big if root == "large" else small
    gam = small if root == "large" else big
    return lam, gam


def _kinematics(context: ControllerContext) -> KinematicsOnlyModel:
    """The robot's KINEMATICS, granted to every controller (``ControllerContext.kinematics``).

    Only forward kinematics and Jacobians are ever evaluated on it; its inertias are never
    read: the Li/Ge controllers are granted no dynamic model.
    """
    if context.kinematics is None:
        raise ImpctlError("Li/Ge controllers need the robot's kinematics (ControllerContext.kinematics)")
    return context.kinematics


class _LiGeBase(Controller):
    """Shared part of both Li/Ge controllers: desired joint motion, f̂, f̂_l, q̇_r, q̈_r, z̄, w."""

    reference_space = "cartesian"
    requires_model = False
    logged = (
        Logged("impedance_error", ("nv",), "N·m", "w of eq. (8), joint space", role=IMPEDANCE_ERROR),
        Logged("position_error", ("task",), "m or rad", "x_d − x (Cartesian reference) or q_d − q (joint)",
               role=TASK_POSITION_ERROR),
        Logged("z_bar", ("nv",), "rad/s", "the sliding variable z̄ of eq. (20)", role=SLIDING_VARIABLE),
        Logged("tau_switching", ("nv",), "N·m", "the switching (robust) torque term", role=SWITCHING_TORQUE),
        Logged("target_joint_stiffness", ("nv", "nv"), "N·m/rad", "G_d of the target impedance (7), diagonal",
               role=JOINT_STIFFNESS, constant=True),
    )

    def __init__(
        self,
        context: ControllerContext,
        md,
        cd,
        gd,
        feedback_gain,
        lambda_root: str,
        task_axes,
        switching: str,
        boundary_layer_radps: float,
    ):
        super().__init__(context)
        n = context.nv
        self.n = n
        self.dt = float(context.control_dt_s)
        self.n_steps = int(context.n_steps)
        self.md = _diag_gain(md, n, "controller.params.md")
        self.cd = _diag_gain(cd, n, "controller.params.cd")
        self.gd = _diag_gain(gd, n, "controller.params.gd")
        self.lam, self.gam = impedance_factors(self.md, self.cd, self.gd, lambda_root)
        self.kf = 1.0 / self.md
        self.K = gain_matrix(feedback_gain, n, "controller.params.feedback_gain")
        if switching not in ("sign", "saturation"):
            raise InvalidGains(
                f"controller.params.switching: expected 'sign' or 'saturation', got {switching!r}"
            )
        if not boundary_layer_radps > 0:
            raise InvalidGains(
                f"controller.params.boundary_layer_radps must be > 0 rad/s, got {boundary_layer_radps}"
            )
        self.switching = switching
        self.phi = float(boundary_layer_radps)
        # exact discretisation of (13) per joint over one control period
        self._fl_a = np.exp(-self.gam * self.dt)
        self._fl_b = (1.0 - self._fl_a) / self.gam * self.kf

        robot = _kinematics(context)
        if robot.nv != n:
            raise ImpctlError(f"kinematics model has nv = {robot.nv}, the context says {n}")
        self.kin_model = robot.kinematic_model
        self.kin_data = robot.create_data()
        self.fid = robot.frame_id(context.tool_frame)

        ref = context.reference
        self.space = ref.space
        self.rows: np.ndarray | None
        self.x_d: np.ndarray | None
        t_grid = np.arange(self.n_steps) * self.dt
        if ref.space == "cartesian":
            bad = [a for a in task_axes if a not in AXES]
            if bad or len(set(task_axes)) != len(task_axes) or not task_axes:
                raise InvalidGains(
                    f"controller.params.task_axes: expected distinct names from {list(AXES)}, got "
                    f"{list(task_axes)}"
                )
            if len(task_axes) != n:
                raise ImpctlError(
                    "Li/Ge's impedance is in joint space: a Cartesian reference needs as many task axes "
                    f"as joints ({n}) to define q_d; got {list(task_axes)} (use a joint reference here)"
                )
            self.rows = np.array([AXES.index(a) for a in task_axes])
            if np.any(self.rows >= 3):
                raise ImpctlError(
                    "Cartesian references are positions: task_axes must be among x, y, z, "
                    f"got {list(task_axes)}"
                )
            pos, vel, acc = ref.sample_many(t_grid)
            self.x_d = pos[:, self.rows]
            self.q_d, self.qd_d, self.qdd_d = self._inverse_kinematics(
                pos, vel, acc, np.asarray(context.q0, float)
            )
        elif ref.space == "joint":
            if ref.dim != n:
                raise ImpctlError(f"joint reference has {ref.dim} components, the robot {n} joints")
            self.rows = None
            self.q_d, self.qd_d, self.qdd_d = (np.asarray(a, dtype=float) for a in ref.sample_many(t_grid))
            self.x_d = None
        else:
            raise ImpctlError(f"unknown reference space {ref.space!r}")
        self._v_prev = np.zeros(n)
        self._fl = np.zeros(n)
        self._first = True
        self._info: dict = {}

    def constant_info(self) -> dict:
        """G_d of the target impedance (7) as a diagonal matrix (N·m/rad), declared with the role
        ``joint_stiffness``: the viewer draws it as the stiffness seen at the tool."""
        return {"target_joint_stiffness": np.diag(self.gd)}

    # --- desired joint motion --------------------------------------------------------------------
    def _task_jacobian(self, q: np.ndarray) -> np.ndarray:
        pin.computeJointJacobians(self.kin_model, self.kin_data, q)
        pin.updateFramePlacements(self.kin_model, self.kin_data)
        return pin.getFrameJacobian(self.kin_model, self.kin_data, self.fid, _LWA)[self.rows]

    def _inverse_kinematics(self, pos, vel, acc, q0, tol: float = 1e-12, max_iter: int = 50):
        """q_d, q̇_d, q̈_d (N, n) for task positions/velocities/accelerations (N, 3), warm-started from q0."""
        model, data, fid, rows = self.kin_model, self.kin_data, self.fid, self.rows
        N, n = len(pos), self.n
        q_d, qd_d, qdd_d = np.zeros((N, n)), np.zeros((N, n)), np.zeros((N, n))
        q = q0.copy()
        for i in range(N):
            target = pos[i, rows]
            for _ in range(max_iter):
                J = self._task_jacobian(q)
                err = target - self.kin_data.oMf[fid].translation[rows]
                if np.linalg.norm(err) < tol:
                    break
                q = pin.integrate(model, q, np.linalg.solve(J, err))
            else:
                raise ImpctlError(
                    f"inverse kinematics of the Cartesian reference failed at t = {i * self.dt:.4f} s "
                    f"(residual {np.linalg.norm(err):.3g} m): the target may be out of reach or singular"
                )
            J = self._task_jacobian(q)
            qd = np.linalg.solve(J, vel[i, rows])
            pin.forwardKinematics(model, data, q, qd, np.zeros(n))
            jdot_qd = pin.getFrameClassicalAcceleration(model, data, fid, _LWA).linear[rows]
            q_d[i], qd_d[i], qdd_d[i] = q, qd, np.linalg.solve(J, acc[i, rows] - jdot_qd)
        return q_d, qd_d, qdd_d

    def desired_joint_motion(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q_d, q̇_d, q̈_d) on the control grid, each (n_steps, n) (rad, rad/s, rad/s²)."""
        return self.q_d, self.qd_d, self.qdd_d

    # --- per step -----------------------------------------------------------------------------
    def reset(self) -> None:
        self._fl[:] = 0.0  # resetting condition: f̂_l(0) = 0 (Li/Ge, proof of Theorem 1)
        self._first = True

    def _index(self, t: float) -> int:
        i = int(t / self.dt + 0.5)
        return i if i < self.n_steps else self.n_steps - 1

    def _common(self, t, q, v, setpoint, wrench):
        """Everything before the torque law: returns (i, e, ė, z̄, q̇_r, q̈_r, f̂) and logs w."""
        i = self._index(t)
        if self.space == "joint":
            q_d, qd_d, qdd_d = setpoint
        else:
            q_d, qd_d, qdd_d = self.q_d[i], self.qd_d[i], self.qdd_d[i]
        model, data, fid = self.kin_model, self.kin_data, self.fid
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacement(model, data, fid)
        J = pin.getFrameJacobian(model, data, fid, _LWA)
        f_hat = -(J.T @ wrench)  # force the robot exerts, joint space (Li/Ge eq. (1) sign)
        e = q_d - q
        e_dot = qd_d - v
        fl = self._fl
        fl_dot = self.kf * f_hat - self.gam * fl  # (13)
        lam = self.lam
        qd_r = qd_d + lam * e - fl  # (19)
        qdd_r = qdd_d + lam * e_dot - fl_dot  # (19)
        zbar = e_dot + lam * e - fl  # (20)
        # impedance error (8) with ë from the backward difference of the measured q̇
        if self._first:
            qdd_meas = np.zeros(self.n)
            self._first = False
        else:
            qdd_meas = (v - self._v_prev) / self.dt
        self._v_prev = v.copy()
        w = self.md * (qdd_d - qdd_meas) + self.cd * e_dot + self.gd * e - f_hat
        self._fl = self._fl_a * fl + self._fl_b * f_hat  # (13), next sample
        info = self._info
        info["impedance_error"] = w
        if self.space == "cartesian":
            info["position_error"] = self.x_d[i] - data.oMf[fid].translation[self.rows]
        else:
            info["position_error"] = e
        info["z_bar"] = zbar
        return i, e, e_dot, zbar, qd_r, qdd_r, f_hat

    def _switch(self, zbar: np.ndarray) -> np.ndarray:
        """sgn(z̄) (the paper) or sat(z̄/φ) (Remark 4's smooth threshold), per joint."""
        if self.switching == "sign":
            return np.sign(zbar)
        return np.clip(zbar / self.phi, -1.0, 1.0)

    def _check_profile(self, name: str, value, shape) -> np.ndarray:
        arr = np.array(value, dtype=float)
        if arr.shape != shape:
            raise ImpctlError(f"profile {name!r}: expected shape {shape}, got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ImpctlError(f"profile {name!r} has non-finite values")
        return arr


# ================================================================================================
# Li/Ge: RBF networks for M, C, G
# ================================================================================================


def li_ge_increments(xi_m, xi_c, xi_g, zbar, qdd_r, qd_r, sw, s_m_inv, s_c_inv, s_g_inv, s_b_inv, scale=None):
    """Increments of Li/Ge's learning law (23), derived signs, vectorised over samples.

    Shapes: xi_m, xi_c, xi_g (N, p) shared activations; zbar, qdd_r, qd_r, sw (N, n) with
    sw = σ(z̄) the switching function; s_*_inv (n,) row gains (s_b_inv a scalar); scale
    (N, n) optional per-row factors (the normalised law of the learner), else 1.

    Returns dΘ_M (N, n, n, p), dΘ_C (N, n, n, p), dΘ_G (N, n, p), dB (N, 3):

        dθ_M,ij = s_M,i⁻¹ ξ_M z̄_i q̈_r,j,  dθ_C,ij = s_C,i⁻¹ ξ_C z̄_i q̇_r,j,  dθ_G,i = s_G,i⁻¹ ξ_G z̄_i
        dB = s_B⁻¹ Lᵀz̄ = s_B⁻¹ (σᵀz̄) [1, ‖q̈_r‖, ‖q̇_r‖]
    """
    zs = zbar if scale is None else zbar * scale
    row_m = (s_m_inv * zs)[:, :, None] * qdd_r[:, None, :]  # (N, n, n)
    row_c = (s_c_inv * zs)[:, :, None] * qd_r[:, None, :]
    d_m = row_m[..., None] * xi_m[:, None, None, :]
    d_c = row_c[..., None] * xi_c[:, None, None, :]
    d_g = (s_g_inv * zs)[:, :, None] * xi_g[:, None, :]
    lz = np.sum(sw * zbar, axis=1)
    phi = np.stack([np.ones(len(zbar)), np.linalg.norm(qdd_r, axis=1), np.linalg.norm(qd_r, axis=1)], axis=1)
    d_b = s_b_inv * lz[:, None] * phi
    return d_m, d_c, d_g, d_b


def li_ge_effective_gain(xi_m, xi_c, xi_g, qdd_r, qd_r, s_m_inv, s_c_inv, s_g_inv):
    """Torque change per unit z̄ that one application of (23) produces, per row: (N, n), N·m·s/rad.

    γ_i = s_M,i⁻¹‖ξ_M‖²‖q̈_r‖² + s_C,i⁻¹‖ξ_C‖²‖q̇_r‖² + s_G,i⁻¹‖ξ_G‖²   (Δτ_i = γ_i z̄_i)
    """
    a = np.sum(xi_m**2, axis=1) * np.sum(qdd_r**2, axis=1)
    b = np.sum(xi_c**2, axis=1) * np.sum(qd_r**2, axis=1)
    c = np.sum(xi_g**2, axis=1)
    return a[:, None] * s_m_inv + b[:, None] * s_c_inv + c[:, None] * s_g_inv


class LiGeNNImpedance(_LiGeBase):
    """Li/Ge NN learning impedance control, eqs. (17)–(23) (derived signs; module docstring).

    τ = M̂(q) q̈_r + Ĉ(q, q̇) q̇_r + Ĝ(q) + K z̄ + L B̂ + f̂ with M̂ = {Θ̂_M}ᵀ•{Ξ_M(q)},
    Ĉ = {Θ̂_C}ᵀ•{Ξ_C(η)}, η = [q; q̇], Ĝ = {Θ̂_G}ᵀ•{Ξ_G(q)} (eq. (16)); Θ̂, B̂ are profiles
    over the control grid (index i = t/dt), set by the learner (:meth:`set_profiles`).

    Params:
        md, cd, gd: target impedance (7) (kg·m², N·m·s/rad, N·m/rad), diagonal (Remark 2).
        feedback_gain: K of (22) (N·m·s/rad).
        n_nodes: p, nodes per network (section 4: 10).
        centres: "paper" — every centre at ``centre_value`` in every coordinate with
            σ² = ``sigma2`` (section 4: μ = 0.1, σ² = 1); "trajectory" — centres spread along
            the desired joint path (q_d for M, G; [q_d; q̇_d] for C), σ² from their spacing
            × ``centre_width`` (deviation: the engineered parameterisation).
        switching: "sign" (eq. (21)) or "saturation" (boundary layer ``boundary_layer_radps``).
        lambda_root: which root of (11) is Λ ("large" | "small").
        task_axes: Cartesian rows defining q_d from a Cartesian reference.

    Learning (set by the learner in ``prepare``): ``law`` "current" applies (23) inside
    the step with the current z̄ (the paper), "none" keeps the profiles fixed during the
    trial; the per-sample regressors are recorded for a between-trial update either way.
    """

    def __init__(
        self,
        context: ControllerContext,
        md=0.1,
        cd=8.0,
        gd=8.0,
        feedback_gain=1.0,
        n_nodes: int = 10,
        centres: str = "paper",
        centre_value: float = 0.1,
        sigma2: float = 1.0,
        centre_width: float = 1.0,
        switching: str = "sign",
        boundary_layer_radps: float = 0.5,
        lambda_root: str = "small",
        task_axes=("x", "y"),
    ):
        super().__init__(
            context,
            md,
            cd,
            gd,
            feedback_gain,
            lambda_root,
            task_axes,
            switching,
            boundary_layer_radps,
        )
        n = self.n
        if int(n_nodes) < 1:
            raise InvalidGains(f"controller.params.n_nodes must be >= 1, got {n_nodes}")
        p = int(n_nodes)
        self.p = p
        if centres == "paper":
            if not sigma2 > 0:
                raise InvalidGains(f"controller.params.sigma2 must be > 0, got {sigma2}")
            self.basis_m = GaussianRBF.constant(p, n, centre_value, sigma2)
            self.basis_c = GaussianRBF.constant(p, 2 * n, centre_value, sigma2)
            self.basis_g = GaussianRBF.constant(p, n, centre_value, sigma2)
        elif centres == "trajectory":
            # deviation (engineered): centres where the arm moves, not all at 0.1
            self.basis_m = GaussianRBF.along_path(self.q_d, p, centre_width)
            self.basis_c = GaussianRBF.along_path(np.hstack([self.q_d, self.qd_d]), p, centre_width)
            self.basis_g = self.basis_m
        else:
            raise InvalidGains(
                f"controller.params.centres: expected 'paper' or 'trajectory', got {centres!r}"
            )
        N = self.n_steps
        self.theta_m = np.zeros((N, n, n, p))
        self.theta_c = np.zeros((N, n, n, p))
        self.theta_g = np.zeros((N, n, p))
        self.b_hat = np.zeros((N, 3))
        self.law = "none"
        self._gains: tuple | None = None
        self.records = {
            "xi_m": np.zeros((N, p)),
            "xi_c": np.zeros((N, p)),
            "xi_g": np.zeros((N, p)),
            "zbar": np.zeros((N, n)),
            "qdd_r": np.zeros((N, n)),
            "qd_r": np.zeros((N, n)),
            "switch": np.zeros((N, n)),
        }
        self._eta = np.zeros(2 * n)

    # --- learner hooks -----------------------------------------------------------------------
    def set_learning(self, law: str, s_m_inv=None, s_c_inv=None, s_g_inv=None, s_b_inv=None) -> None:
        """``law`` "current" (apply (23) in the step with row gains s_*⁻¹) or "none"."""
        if law not in ("current", "none"):
            raise ImpctlError(f"learning law inside the trial must be 'current' or 'none', got {law!r}")
        self.law = law
        if law == "current":
            self._gains = tuple(np.asarray(g, dtype=float) for g in (s_m_inv, s_c_inv, s_g_inv)) + (
                float(s_b_inv),
            )

    def profile_shapes(self) -> dict[str, tuple[int, ...]]:
        N, n, p = self.n_steps, self.n, self.p
        return {"theta_m": (N, n, n, p), "theta_c": (N, n, n, p), "theta_g": (N, n, p), "b_hat": (N, 3)}

    def set_profiles(self, profiles: dict) -> None:
        """Load Θ̂_M, Θ̂_C, Θ̂_G, B̂ profiles (copies; the step may update them in place)."""
        shapes = self.profile_shapes()
        if set(profiles) != set(shapes):
            raise ImpctlError(f"profiles: expected keys {sorted(shapes)}, got {sorted(profiles)}")
        for key, shape in shapes.items():
            setattr(self, key, self._check_profile(key, profiles[key], shape))

    def profiles(self) -> dict[str, np.ndarray]:
        """The profiles as the step used (and, with law "current", updated) them."""
        return {
            "theta_m": self.theta_m,
            "theta_c": self.theta_c,
            "theta_g": self.theta_g,
            "b_hat": self.b_hat,
        }

    # --- control ---------------------------------------------------------------------------------
    def step(self, t, q, v, setpoint, wrench):
        i, e, e_dot, zbar, qd_r, qdd_r, f_hat = self._common(t, q, v, setpoint, wrench)
        eta = self._eta
        eta[: self.n] = q
        eta[self.n :] = v
        xi_m = self.basis_m(q)
        xi_c = self.basis_c(eta)
        xi_g = xi_m if self.basis_g is self.basis_m else self.basis_g(q)
        sw = self._switch(zbar)
        nq_r, nqd_r = float(np.linalg.norm(qdd_r)), float(np.linalg.norm(qd_r))
        rec = self.records
        rec["xi_m"][i] = xi_m
        rec["xi_c"][i] = xi_c
        rec["xi_g"][i] = xi_g
        rec["zbar"][i] = zbar
        rec["qdd_r"][i] = qdd_r
        rec["qd_r"][i] = qd_r
        rec["switch"][i] = sw
        th_m, th_c, th_g, b = self.theta_m[i], self.theta_c[i], self.theta_g[i], self.b_hat[i]
        if self.law == "current":
            # Li/Ge eq. (23) at time t of trial k, from the value of trial k−1 (derived signs)
            sm, sc, sg, sb = self._gains
            th_m += ((sm * zbar)[:, None] * qdd_r[None, :])[..., None] * xi_m
            th_c += ((sc * zbar)[:, None] * qd_r[None, :])[..., None] * xi_c
            th_g += (sg * zbar)[:, None] * xi_g
            lz = float(sw @ zbar)
            b[0] += sb * lz
            b[1] += sb * lz * nq_r
            b[2] += sb * lz * nqd_r
        m_hat = th_m @ xi_m  # (16)
        c_hat = th_c @ xi_c
        g_hat = th_g @ xi_g
        tau_ct = m_hat @ qdd_r + c_hat @ qd_r + g_hat  # (18)
        tau_com = sw * (b[0] + b[1] * nq_r + b[2] * nqd_r)  # (21), +L B̂ (derived sign)
        tau = tau_ct + self.K @ zbar + tau_com + f_hat  # (17), (22) +K z̄
        self._info["tau_switching"] = tau_com
        return Command(tau, self._info)

    def trial_parameters(self) -> dict:
        return {
            "b_hat_max": self.b_hat.max(axis=0).tolist(),
            "lambda": self.lam.tolist(),
            "gamma": self.gam.tolist(),
        }


class LiGeNNImpedanceJoint(LiGeNNImpedance):
    """:class:`LiGeNNImpedance` registered for JOINT references (the UR10 joint-space case)."""

    reference_space = "joint"


# ================================================================================================
# The baseline "[16]": learning impedance control from bounds of the dynamics
# ================================================================================================


class LiGeHighGainBaseline(_LiGeBase):
    """Li/Ge's comparison method "[16]": learning impedance control using BOUNDS of the dynamics.

    RECONSTRUCTED — Li/Ge describe [16] only in words (Introduction, Remark 4, section 4):
    the same framework (z̄, q̇_r, q̈_r, f̂_l of (10)–(20)), no model, the boundedness property
    of the robot dynamics, the unknown bounds k_M, k_C, k_G "learned", a sign function and
    high-gain feedback "in the computed-torque component", chattering when the impedance
    error is small, learning rate L = 0.04 I₂, all other parameters as for the NN method.
    What this class implements, and why:

    * Boundedness property (standard for rigid arms): ‖M(q)‖ ≤ k_M, ‖C(q, q̇)‖ ≤ k_C‖q̇‖,
      ‖G(q)‖ ≤ k_G, hence per joint |(M q̈_r + C q̇_r + G)_i| ≤ k_iᵀψ with
      ψ = [‖q̈_r‖, ‖q̇‖‖q̇_r‖, 1]. The computed-torque component M̂q̈_r + Ĉq̇_r + Ĝ of (18)
      is replaced by the bound-dominating switching term

          τ = K z̄ + sgn(z̄) ⊙ (k̂ ψ) + f̂,        k̂ ∈ ℝ^{n×3} (row i: joint i's bounds)

      — a term as large as the whole dynamics' bound, switched by the sign of z̄: the
      "high-gain feedback" with sign function of Remark 4 (with known bounds and no
      learning it is the high-gain scheme of [17]).
    * The bounds are learned pointwise in time across trials (current-trial law, as (23)):
      k̂ᵏ_i(t) = k̂ᵏ⁻¹_i(t) + L_ii |z̄ᵏ_i(t)| ψᵏ(t), with L = 0.04 I (n×n, the paper's "L = 0.04I₂").
      With the robust term it makes W = ½∫Σ k̃_iᵀk̃_i/L_ii decrease exactly as Li/Ge's B̂ law.
    * K, M_d, C_d, G_d, Λ, Γ, the force filter and f̂ are the NN method's ("other parameters
      are the same").

    ``switching="saturation"`` replaces sgn by sat(z̄/φ) (Remark 4's smooth threshold; the
    high gain k̂ψ/φ remains). ``initial_bounds`` (n×3 or 3) seeds k̂⁰ (default 0, learned
    from nothing as [16]); the learner sets ``law`` and L.
    """

    def __init__(
        self,
        context: ControllerContext,
        md=0.1,
        cd=8.0,
        gd=8.0,
        feedback_gain=1.0,
        switching: str = "sign",
        boundary_layer_radps: float = 0.5,
        initial_bounds=0.0,
        lambda_root: str = "small",
        task_axes=("x", "y"),
    ):
        super().__init__(
            context,
            md,
            cd,
            gd,
            feedback_gain,
            lambda_root,
            task_axes,
            switching,
            boundary_layer_radps,
        )
        n, N = self.n, self.n_steps
        k0 = (
            np.broadcast_to(np.asarray(initial_bounds, dtype=float), (n, 3))
            if np.ndim(initial_bounds) < 2
            else np.asarray(initial_bounds, dtype=float)
        )
        if k0.shape != (n, 3) or np.any(k0 < 0):
            raise InvalidGains(
                "controller.params.initial_bounds: expected a non-negative scalar, 3 values or "
                f"({n}, 3), got {k0.tolist()}"
            )
        self.bounds = np.broadcast_to(k0, (N, n, 3)).copy()
        self.law = "none"
        self._rate = np.zeros(n)
        self.records = {"zbar": np.zeros((N, n)), "psi": np.zeros((N, 3)), "switch": np.zeros((N, n))}

    def set_learning(self, law: str, rate=None) -> None:
        """``law`` "current" (k̂ updated in the step with rate L, (n,) diagonal) or "none"."""
        if law not in ("current", "none"):
            raise ImpctlError(f"learning law inside the trial must be 'current' or 'none', got {law!r}")
        self.law = law
        if law == "current":
            self._rate = np.asarray(rate, dtype=float)

    def profile_shapes(self) -> dict[str, tuple[int, ...]]:
        return {"bounds": (self.n_steps, self.n, 3)}

    def set_profiles(self, profiles: dict) -> None:
        shapes = self.profile_shapes()
        if set(profiles) != set(shapes):
            raise ImpctlError(f"profiles: expected keys {sorted(shapes)}, got {sorted(profiles)}")
        self.bounds = self._check_profile("bounds", profiles["bounds"], shapes["bounds"])

    def profiles(self) -> dict[str, np.ndarray]:
        return {"bounds": self.bounds}

    def step(self, t, q, v, setpoint, wrench):
        i, e, e_dot, zbar, qd_r, qdd_r, f_hat = self._common(t, q, v, setpoint, wrench)
        psi = np.array([np.linalg.norm(qdd_r), np.linalg.norm(v) * np.linalg.norm(qd_r), 1.0])
        sw = self._switch(zbar)
        rec = self.records
        rec["zbar"][i] = zbar
        rec["psi"][i] = psi
        rec["switch"][i] = sw
        k_hat = self.bounds[i]
        if self.law == "current":
            k_hat += (self._rate * np.abs(zbar))[:, None] * psi[None, :]
        tau_sw = sw * (k_hat @ psi)
        tau = self.K @ zbar + tau_sw + f_hat
        self._info["tau_switching"] = tau_sw
        return Command(tau, self._info)

    def trial_parameters(self) -> dict:
        return {"bounds_max": self.bounds.max(axis=0).tolist()}


class LiGeHighGainBaselineJoint(LiGeHighGainBaseline):
    """:class:`LiGeHighGainBaseline` registered for JOINT references."""

    reference_space = "joint"


from ..registry import register  # noqa: E402

register("controller", "li_ge_nn")(LiGeNNImpedance)
register("controller", "li_ge_nn_joint")(LiGeNNImpedanceJoint)
register("controller", "li_ge_high_gain")(LiGeHighGainBaseline)
register("controller", "li_ge_high_gain_joint")(LiGeHighGainBaselineJoint)
