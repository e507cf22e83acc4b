r"""Huang & Chien: adaptive impedance control of rigid-link flexible-joint electrically driven (RLFJED) robots.

Plant (1a)–(1c), see :mod:`impctl.sim.flexible`. Notation (per joint diagonal matrices):
actuator J, B, K, H (link side), J_t = J K⁻¹, B_t = B K⁻¹, transmission torque τ_t = K(θ − q),
q̄ = J q̈ + B q̇, so that (1b) reads J_t τ̈_t + B_t τ̇_t + τ_t = H i − q̄   (3).
Cartesian robot (4): D_x ẍ + C_x ẋ + g_x = J_a⁻ᵀ τ_t − F_ext (5), F_ext the force the robot
exerts on the environment (impctl measures w = −F_ext, the environment's action on the robot).

Common to both designs
----------------------
- Target impedance (7) for the state x_i:  M_i(ẍ_i − ẍ_d) + B_i(ẋ_i − ẋ_d) + K_i(x_i − x_d) = −F_ext = w,
  integrated EXACTLY per control step (zero-order hold on w, matrix exponential) from
  x_i(0) = x(0), ẋ_i(0) = ẋ(0).
- e = x − x_i, s = ė + Λe, v = ẋ_i − Λe (so s + v = ẋ), v̇ = ẍ_i − Λė (no ẍ needed).
- Reference model (10)/(12) for τ_t: J_r τ̈_r + B_r τ̇_r + K_r τ_r = J_r τ̈_td + B_r τ̇_td + K_r τ_td,
  J_r = I, B_r = 2ζ_r ω_r, K_r = ω_r². Its solution from matched initial conditions is
  τ_r ≡ τ_td, and every other solution converges to it exponentially; impctl takes the
  matched one, x_m = [τ_td; τ̇_td] (no separate integration, no drift). τ̇_td and τ̈_td are
  estimated from the sampled τ_td by backward differences through a first-order low-pass
  (``derivative_cutoff_hz``): τ_td depends on ẍ through s, so it is not differentiable in
  closed form from the measurements.  A_m = [[0, I], [−K_r, −B_r]], B_m = [0; K_r],
  A_p = [[0, I], [−J_t⁻¹, −J_t⁻¹B_t]], B_p = [0; J_t⁻¹] (11); Θ = [I − J_t K_r, B_t − J_t B_r]
  and Φ = J_t K_r solve A_p + B_pΘ = A_m and B_pΦ = B_m. e_m = x_p − x_m, e_τ = τ_t − τ_td.

A. Known robot (:class:`HuangChienKnownModel`, needs the granted link model and actuators)
  τ_td = J_aᵀ(D_x v̇ + C_x v + g_x − K_d s + F_ext)                                       (9)
       = D q̈_r + C(q, q̇) q̇_r + g + J_aᵀ(F_ext − K_d s),  q̇_r = J_a⁻¹v, q̈_r = J_a⁻¹(v̇ − J̇_a q̇_r)
  (the same torque in joint coordinates: no D_x⁻¹ is formed). Closed loop D_x ṡ + C_x s + K_d s = 0.
  i_d = H⁻¹[Θ x_p + Φ τ_td + h],  h = Φ τ̄_td + q̄,  τ̄_td = K_r⁻¹(B_r τ̇_td + J_r τ̈_td)      (13)
  with q̈ from the granted model's forward dynamics at the measured τ_t and wrench.
  Then ė_m = A_m e_m (15). Current loop u = L i̇_d + R i + k_b θ̇ − K_c e_i, e_i = i − i_d     (17)
  (i̇_d by the same filtered differences). In torque-input mode (no motor) the rotor torque
  H i_d is the command.

B. Uncertain robot, FAT (:class:`HuangChienFAT`: kinematics, J, B, K, H only; no D, C, g, L, R, k_b)
  τ_td = J_aᵀ(D̂_x v̇ + Ĉ_x v + ĝ_x − K_d s + F_ext)                                      (18)
  i_d  = H⁻¹(Θ x_p + Φ τ_td + ĥ)                                                         (20)
  u    = −K_c e_i + f̂ − H B_pᵀ P e_m                                                    (24)+
  with D_x = W_DᵀZ_D + ε_D, C_x = W_CᵀZ_C + ε_C, g_x = W_gᵀZ_g + ε_g, h = W_hᵀZ_h + ε_h,
  f = L i̇_d + R(i, θ̇) = W_fᵀZ_f + ε_f (26): every entry is wᵀz(t) with z(t) the truncated
  Fourier series of :mod:`impctl.approximators.fourier` (β = 2N + 1 terms, period T of the
  task). Entry-wise: D̂_x[a, b] = Ŵ_D[a, b, :]·z, Ĉ_x[a, b] = Ŵ_C[a, b, :]·z, ĝ_x[a] = Ŵ_g[a, :]·z,
  ĥ[j] = Ŵ_h[j, :]·z, f̂[j] = Ŵ_f[j, :]·z (the block-diagonal Z of (26) written as a tensor).

  Error dynamics (19), (22), (25) with W̃ = W − Ŵ:
    D_x ṡ + C_x s + K_d s = J_a⁻ᵀ C_m e_m − W̃_DᵀZ_D v̇ − W̃_CᵀZ_C v − W̃_gᵀZ_g − ε₁
    ė_m = A_m e_m + B_p [H e_i − W̃_hᵀZ_h − ε_h]
    L ė_i = −K_c e_i − W̃_fᵀZ_f − ε_f − H B_pᵀ P e_m
  (ε₁ = ε_D v̇ + ε_C v + ε_g). DERIVATION of the update laws (the text stops before them):
    V = ½sᵀD_x s + ½e_mᵀP e_m + ½e_iᵀL e_i + ½Σ tr(W̃ᵀ Q W̃),  A_mᵀP + P A_m = −Q_m.
    V̇ = sᵀ(D_x ṡ + ½Ḋ_x s) + ½e_mᵀ(A_mᵀP + PA_m)e_m + e_mᵀPB_p(He_i − W̃_hᵀZ_h − ε_h)
        + e_iᵀ(−K_c e_i − W̃_fᵀZ_f − ε_f − HB_pᵀPe_m) − Σ tr(W̃ᵀQ Ŵ̇)      (W constant: W̃̇ = −Ŵ̇)
  With Ḋ_x − 2C_x skew-symmetric, sᵀ(D_x ṡ + ½Ḋ_x s) = sᵀ(D_x ṡ + C_x s). The terms in W̃:
    −sᵀW̃_DᵀZ_D v̇ = −Σ_ab s_a v̇_b W̃_D[a,b]·z,   −Σ_ab s_a v_b W̃_C[a,b]·z,   −Σ_a s_a W̃_g[a]·z,
    −Σ_j b_j W̃_h[j]·z with b = B_pᵀP e_m,        −Σ_j e_i,j W̃_f[j]·z,
  cancel with the Σ tr term when (Q = γ⁻¹ I per approximator)
    Ŵ̇_D[a,b] = −γ_D (s_a v̇_b z + σ Ŵ_D[a,b]),   Ŵ̇_C[a,b] = −γ_C (s_a v_b z + σ Ŵ_C[a,b]),
    Ŵ̇_g[a]   = −γ_g (s_a z + σ Ŵ_g[a]),
    Ŵ̇_h[j]   = −γ_h (b_j z + σ Ŵ_h[j]),           Ŵ̇_f[j]   = −γ_f (e_i,j z + σ Ŵ_f[j])
  (σ = 0 gives the paper-style laws; σ > 0 is the σ-MODIFICATION of Ioannou, the robustness
  term named in the issue). The cross term e_mᵀPB_pHe_i cancels against the added
  −HB_pᵀPe_m of u (a backstepping term the printed (24) lacks — named deviation). What remains,
    V̇ = −sᵀK_d s − ½e_mᵀQ_m e_m − e_iᵀK_c e_i + sᵀJ_a⁻ᵀC_m e_m − σΣtr(W̃ᵀŴ) + O(ε),
  is negative outside a ball when λ_min(K_d) λ_min(Q_m)/2 > ‖J_a⁻¹‖²/4 (Young on the cross term
  sᵀJ_a⁻ᵀC_m e_m, which cannot be cancelled: C_m(sI − A_m)⁻¹B_m has relative degree two, so
  the SPR condition PB_m = C_mᵀ the paper invokes has no solution P > 0; the update law
  therefore uses the full measured state error e_m, as τ_t and τ̇_t are both measured), and
  −σ tr(W̃ᵀŴ) ≤ −σ/2 ‖W̃‖² + σ/2 ‖W‖²: signals are uniformly ultimately bounded with a
  residual set that shrinks with ε and σ. Laws integrated by explicit Euler at the control rate.

Deviations, named: x_m is the matched solution of (10) (above); τ̇_td, τ̈_td, i̇_d are filtered
differences; u has the −HB_pᵀPe_m cancellation; σ-modification; orientation rows (UR10) use
e_R = log₃(R R_dᵀ) with ė ≈ ω (small-angle) and a fixed desired orientation.
Envelope (measured, benchmarks/huang_chien_reproduction.py, planar arm of
scenarios/huang_chien_free.yaml, 1 kHz control): both designs cancel the spring torque K(θ − q)
through the rotor and current loops, so they need a control period well below the rotor-on-spring
period 2π√(J/K). Known model: last-period ‖x − x_i‖ RMS 0.05, 0.14, 0.47, 1.45, 5.4 mm for
K = 100, 300, 1000, 3000, 10⁴ N·m/rad (1.0 mm at K = 10⁴ with 4 kHz control). FAT: converges for
K = 300 and 1000 (0.27, 0.29 mm), ends ``diverged`` (weight limit) at K = 100 and K ≥ 3000 at 1 kHz;
at K = 3000 with 4 kHz control it converges (4.5 → 1.3 mm in 6 periods). Stable adaptation_scale
range at K = 1000: 0.1–3 (10 and 30 diverge within 0.1 s). The rigid-model Cartesian impedance
baseline (same gains, ideal torque input, rotor inertia as armature) diverges for K ≤ 10⁵ and
reaches 0.32 mm at K = 10⁶.

Logged: impedance_state x_i, impedance_tracking_error x − x_i (m), torque_error e_τ (N·m),
current_error e_i (A), desired_current i_d (A), and for FAT weight_norms ‖Ŵ_D‖, ‖Ŵ_C‖,
‖Ŵ_g‖, ‖Ŵ_h‖, ‖Ŵ_f‖ (Frobenius).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
import pinocchio as pin
from scipy.linalg import expm, solve_continuous_lyapunov

from ..actuators import ActuatorMeasurement
from ..approximators.fourier import FourierBasis
from ..dynamics import RobotDynamics
from ..exceptions import InvalidGains, SimulationDiverged
from ..logged import DAMPING, STIFFNESS, Logged
from .base import Command, Controller, ControllerContext
from .cartesian import AXES
from .gains import gain_matrix

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _positive(value, name: str, n: int | None = None) -> np.ndarray | float:
    arr = np.asarray(value, dtype=float)
    if n is not None and arr.ndim == 0:
        arr = np.full(n, float(arr))
    if (n is not None and arr.shape != (n,)) or not np.all(np.isfinite(arr)) or not np.all(arr > 0):
        want = f"a number or {n} numbers" if n else "a number"
        raise InvalidGains(
            f"controller.params.{name}: expected {want}, finite and > 0, got {np.asarray(value).tolist()}"
        )
    return arr if n is not None else float(arr)


def _nonneg(value, name: str) -> float:
    x = float(value)
    if not (np.isfinite(x) and x >= 0):
        raise InvalidGains(f"controller.params.{name}: must be a finite number >= 0, got {value!r}")
    return x


class _FilteredDerivative:
    """ẏ of a sampled signal: backward difference through a first-order low-pass (cutoff f_c Hz, None: raw)."""

    def __init__(self, n: int, dt: float, cutoff_hz: float | None):
        self.dt = dt
        self.alpha = 1.0 if cutoff_hz is None else 1.0 - np.exp(-2.0 * np.pi * cutoff_hz * dt)
        self.prev = None
        self.value = np.zeros(n)

    def reset(self):
        self.prev = None
        self.value[:] = 0.0

    def __call__(self, y: np.ndarray) -> np.ndarray:
        if self.prev is not None:
            raw = (y - self.prev) / self.dt
            self.value = self.value + self.alpha * (raw - self.value)
        self.prev = y.copy()
        return self.value


_LOGGED = (
    Logged("impedance_state", ("task",), "m", "state x_i of the target impedance (7); rotation rows rad"),
    Logged("impedance_tracking_error", ("task",), "m", "e = x − x_i (Huang & Chien's sign); rotation rows rad"),
    Logged("torque_error", ("nv",), "N·m", "e_τ = τ_t − τ_td, the transmission-torque error"),
    Logged("current_error", ("nv",), "A", "e_i = i − i_d (zero in torque-input mode)"),
    Logged("desired_current", ("nv",), "A", "i_d, eq. (13) / (20)"),
    Logged("stiffness", ("xyz", "xyz"), "N/m", "K_i of the target impedance (7) over the translational task axes",
           role=STIFFNESS, constant=True),
    Logged("damping", ("xyz", "xyz"), "N·s/m", "B_i of the target impedance (7) over the translational task axes",
           role=DAMPING, constant=True),
)


class _HuangChienBase(Controller):
    """Target impedance (7), s and v, the τ_t reference model and the rotor/current stage (shared)."""

    reference_space = "cartesian"
    logged: ClassVar[tuple[Logged, ...]] = _LOGGED

    def __init__(
        self,
        context: ControllerContext,
        impedance_inertia,
        impedance_damping,
        impedance_stiffness,
        lambda_gain,
        kd,
        reference_model_hz: float,
        reference_model_damping: float,
        current_gain,
        derivative_cutoff_hz: float | None,
        task_axes,
        kinematic_model,
        datasheet_scale=None,
    ):
        super().__init__(context)
        act = context.actuators
        if act is None:
            raise InvalidGains(
                f"{type(self).__name__} drives elastic joints: the scenario needs plant.transmission "
                "(and plant.motor for voltage control)"
            )
        bad = [a for a in task_axes if a not in AXES]
        if bad or len(set(task_axes)) != len(task_axes) or len(task_axes) != context.nv:
            raise InvalidGains(
                f"controller.params.task_axes: expected {context.nv} distinct names from {list(AXES)} "
                f"(J_a must be square), got {list(task_axes)}"
            )
        self.rows = np.array([AXES.index(a) for a in task_axes])
        self.lin_rows = np.array([i for i, r in enumerate(self.rows) if r < 3], dtype=int)
        self.rot_rows = np.array([i for i, r in enumerate(self.rows) if r >= 3], dtype=int)
        self.lin_axes = self.rows[self.lin_rows]
        n = self.n = context.nv
        self.Mi = gain_matrix(impedance_inertia, n, "controller.params.impedance_inertia")
        self.Bi = gain_matrix(impedance_damping, n, "controller.params.impedance_damping", allow_zero=True)
        self.Ki = gain_matrix(impedance_stiffness, n, "controller.params.impedance_stiffness", allow_zero=True)
        self.Lam = gain_matrix(lambda_gain, n, "controller.params.lambda_gain")
        self.Kd = gain_matrix(kd, n, "controller.params.kd")
        wr = 2 * np.pi * np.asarray(_positive(reference_model_hz, "reference_model_hz", n))
        zr = np.asarray(_positive(reference_model_damping, "reference_model_damping", n))
        self.Kr, self.Br = wr**2, 2 * zr * wr  # J_r = I
        self.Kc = _positive(current_gain, "current_gain", n)
        dt = context.control_dt_s
        self.dt = dt
        cutoff = None
        if derivative_cutoff_hz is not None:
            cutoff = float(_positive(derivative_cutoff_hz, "derivative_cutoff_hz"))
        self._d_tau = _FilteredDerivative(n, dt, cutoff)
        self._dd_tau = _FilteredDerivative(n, dt, cutoff)
        self._d_id = _FilteredDerivative(n, dt, cutoff)
        # actuator datasheet values (granted), optionally with errors: {field: factor}
        if datasheet_scale:
            if not isinstance(datasheet_scale, dict):
                raise InvalidGains("controller.params.datasheet_scale: expected a mapping {field: factor}")
            try:
                act = act.scaled(**datasheet_scale)
            except Exception as exc:
                raise InvalidGains(f"controller.params.datasheet_scale: {exc}") from None
        self.act = act
        self.Ka, self.Ja, self.Ba, self.H = (
            act.stiffness_nm_per_rad,
            act.rotor_inertia_kgm2,
            act.rotor_damping_nms_per_rad,
            act.torque_constant_nm_per_a,
        )
        self.Jt, self.Bt = self.Ja / self.Ka, self.Ba / self.Ka
        # Θ = [I − J_t K_r, B_t − J_t B_r], Φ = J_t K_r (diagonal blocks, per joint)
        self.theta1 = 1.0 - self.Jt * self.Kr
        self.theta2 = self.Bt - self.Jt * self.Br
        self.Phi = self.Jt * self.Kr
        self.command_kind = "voltage" if act.electrical else "torque"
        # target impedance (7) about x_d: z = [δ; δ̇], ż = A z + G w, exact ZOH discretisation
        Minv = np.linalg.inv(self.Mi)
        A = np.zeros((3 * n, 3 * n))
        A[:n, n : 2 * n] = np.eye(n)
        A[n : 2 * n, :n] = -Minv @ self.Ki
        A[n : 2 * n, n : 2 * n] = -Minv @ self.Bi
        A[n : 2 * n, 2 * n :] = Minv
        E = expm(A * dt)
        self._imp_phi, self._imp_gam = E[: 2 * n, : 2 * n], E[: 2 * n, 2 * n :]
        self._Minv = Minv
        # kinematics (every design needs J_a and x)
        # a RobotModel (known-model design) or a KinematicsOnlyModel (FAT: no inertias, by construction)
        pmodel = getattr(kinematic_model, "kinematic_model", None)
        self.kmodel = pmodel if pmodel is not None else kinematic_model.model
        self.kdata = self.kmodel.createData()
        self.fid = kinematic_model.frame_id(context.tool_frame)
        pin.forwardKinematics(self.kmodel, self.kdata, np.asarray(context.q0, dtype=float))
        R0 = pin.updateFramePlacement(self.kmodel, self.kdata, self.fid).rotation
        self.R_dT = np.ascontiguousarray(R0.T)
        self._meas: ActuatorMeasurement | None = None
        self._info: dict = {}
        self.reset()

    # --- per-trial state ---------------------------------------------------------------
    def reset(self) -> None:
        self._z_imp = None
        self._meas = None
        for f in (self._d_tau, self._dd_tau, self._d_id):
            f.reset()

    def observe_actuators(self, measurement: ActuatorMeasurement) -> None:
        self._meas = measurement

    def constant_info(self) -> dict:
        """K_i and B_i of the target impedance (7), translational task rows (N/m, N·s/m): the
        viewer's stiffness ellipsoids (a planar x, y task gives 2×2 matrices)."""
        lin = self.lin_rows
        return {"stiffness": self.Ki[np.ix_(lin, lin)], "damping": self.Bi[np.ix_(lin, lin)]}

    # --- shared pieces -------------------------------------------------------------------
    def _kinematics(self, q, v):
        """(x, ẋ, J_a (n×n), J6 (6×nv)) with x = [p rows; e_R rows]."""
        model, data = self.kmodel, self.kdata
        pin.forwardKinematics(model, data, q, v)
        oMf = pin.updateFramePlacement(model, data, self.fid)
        pin.computeJointJacobians(model, data, q)
        J6 = pin.getFrameJacobian(model, data, self.fid, _LWA)
        Ja = J6[self.rows]
        x = np.empty(self.n)
        x[self.lin_rows] = oMf.translation[self.lin_axes]
        if len(self.rot_rows):
            x[self.rot_rows] = pin.log3(oMf.rotation.dot(self.R_dT))[self.rows[self.rot_rows] - 3]
        return x, Ja.dot(v), Ja, J6

    def _desired(self, setpoint):
        pd, vd, ad = setpoint
        n = self.n
        xd, vdd, add = np.zeros(n), np.zeros(n), np.zeros(n)
        xd[self.lin_rows], vdd[self.lin_rows], add[self.lin_rows] = (
            pd[self.lin_axes],
            vd[self.lin_axes],
            ad[self.lin_axes],
        )
        return xd, vdd, add

    def _impedance(self, x, xdot, setpoint, w):
        """x_i, ẋ_i, ẍ_i of the target impedance (7) at this step, then advance it by dt."""
        xd, vd, ad = self._desired(setpoint)
        n = self.n
        if self._z_imp is None:
            self._z_imp = np.concatenate([x - xd, xdot - vd])
        z = self._z_imp
        delta, ddelta = z[:n], z[n:]
        dd = self._Minv.dot(w - self.Bi.dot(ddelta) - self.Ki.dot(delta))
        xi, vi, ai = xd + delta, vd + ddelta, ad + dd
        self._z_imp = self._imp_phi.dot(z) + self._imp_gam.dot(w)
        return xi, vi, ai

    def _sliding(self, t, q, v, setpoint, wrench):
        x, xdot, Ja, J6 = self._kinematics(q, v)
        w = wrench[self.rows]  # −F_ext
        xi, vi, ai = self._impedance(x, xdot, setpoint, w)
        e, edot = x - xi, xdot - vi
        s = edot + self.Lam.dot(e)
        vv = vi - self.Lam.dot(e)
        vdot = ai - self.Lam.dot(edot)
        return x, xi, e, s, vv, vdot, w, Ja, J6

    def _measured(self):
        if self._meas is None:
            raise InvalidGains(
                f"{type(self).__name__} needs motor-side measurements: run it on the flexible-joint plant "
                "(plant.transmission in the scenario)"
            )
        return self._meas

    def _rotor_stage(self, tau_td, h, meas):
        """i_d (13)/(20) from x_p = [τ_t; τ̇_t], τ_td and h (or ĥ); returns (i_d, e_m)."""
        tau_t, dtau_t = meas.transmission_torque_nm, meas.transmission_torque_rate_nmps
        d_td = self._d_tau(tau_td)
        e_m = np.concatenate([tau_t - tau_td, dtau_t - d_td])
        i_d = (self.theta1 * tau_t + self.theta2 * dtau_t + self.Phi * tau_td + h) / self.H
        return i_d, e_m, d_td

    def _log(self, xi, e, e_m, e_i, i_d):
        info = self._info
        info["impedance_state"] = xi
        info["impedance_tracking_error"] = e
        info["torque_error"] = e_m[: self.n]
        info["current_error"] = e_i
        info["desired_current"] = i_d


from ..registry import register  # noqa: E402


@register("controller", "huang_chien_known")
class HuangChienKnownModel(_HuangChienBase):
    """Huang & Chien section II-A: known robot and actuators (eqs. (7), (9), (10)–(13), (17)).

    Params: impedance_inertia M_i (kg), impedance_damping B_i (N·s/m), impedance_stiffness
    K_i (N/m) over ``task_axes`` (as many as joints); lambda_gain Λ (1/s); kd K_d (N·s/m);
    reference_model_hz ω_r/2π and reference_model_damping ζ_r of (10); current_gain K_c (V/A);
    derivative_cutoff_hz of the τ̇_td, τ̈_td, i̇_d estimates (None: raw differences);
    datasheet_scale {field: factor} multiplies granted actuator values (datasheet errors,
    e.g. {stiffness_nm_per_rad: 1.2}).
    """

    requires_model = True

    def __init__(
        self,
        context: ControllerContext,
        impedance_inertia=1.0,
        impedance_damping=40.0,
        impedance_stiffness=400.0,
        lambda_gain=20.0,
        kd=50.0,
        reference_model_hz=20.0,
        reference_model_damping=1.0,
        current_gain=1.0,
        derivative_cutoff_hz: float | None = 100.0,
        task_axes=("x", "y"),
        datasheet_scale=None,
    ):
        super().__init__(
            context,
            impedance_inertia,
            impedance_damping,
            impedance_stiffness,
            lambda_gain,
            kd,
            reference_model_hz,
            reference_model_damping,
            current_gain,
            derivative_cutoff_hz,
            task_axes,
            context.model,
            datasheet_scale,
        )
        if context.model is None:
            raise InvalidGains("huang_chien_known needs the granted link model (controller.model: nominal)")
        self.dyn = RobotDynamics(context.model)
        self.model, self.data = self.dyn.model, self.dyn.data
        self.friction = context.friction

    def step(self, t, q, v, setpoint, wrench):
        meas = self._measured()
        x, xi, e, s, vv, vdot, w, Ja, J6 = self._sliding(t, q, v, setpoint, wrench)
        model, data = self.model, self.data
        # (9) in joint coordinates: D q̈_r + C q̇_r + g + J_aᵀ(F_ext − K_d s), F_ext = −w
        qd_r = np.linalg.solve(Ja, vv)
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        Jdot = pin.getFrameJacobianTimeVariation(model, data, self.fid, _LWA)[self.rows]
        qdd_r = np.linalg.solve(Ja, vdot - Jdot.dot(qd_r))
        D = pin.crba(model, data, q)
        D = np.triu(D) + np.triu(D, 1).T
        C = pin.computeCoriolisMatrix(model, data, q, v)
        g = pin.computeGeneralizedGravity(model, data, q)
        tau_td = D.dot(qdd_r) + C.dot(qd_r) + g - Ja.T.dot(w + self.Kd.dot(s))
        if self.friction is not None:
            tau_td = tau_td + self.friction.torque(v)
        # h = Φ τ̄_td + q̄ (13): τ̄_td from filtered derivatives, q̈ from the model at the measured τ_t, w
        tau_ext = meas.transmission_torque_nm + J6.T.dot(wrench)
        if self.friction is not None:
            tau_ext = tau_ext - self.friction.torque(v)
        qdd = pin.aba(model, data, q, v, tau_ext)
        i_d, e_m, d_td = self._rotor_stage(tau_td, 0.0, meas)
        dd_td = self._dd_tau(d_td)
        tau_bar = (self.Br * d_td + dd_td) / self.Kr
        h = self.Phi * tau_bar + self.Ja * qdd + self.Ba * v
        i_d = i_d + h / self.H
        if self.act.electrical:
            # (17): u = L i̇_d + R i + k_b θ̇ − K_c e_i
            e_i = meas.current_a - i_d
            a = self.act
            u = (
                a.inductance_h * self._d_id(i_d)
                + a.resistance_ohm * meas.current_a
                + a.back_emf_vs_per_rad * meas.rotor_velocity_radps
                - self.Kc * e_i
            )
        else:
            e_i = np.zeros(self.n)
            u = self.H * i_d  # torque input: the rotor torque of the perfect current
        self._log(xi, e, e_m, e_i, i_d)
        return Command(u, self._info)


@register("controller", "huang_chien_fat")
class HuangChienFAT(_HuangChienBase):
    """Huang & Chien section II-B: FAT adaptive impedance control (eqs. (18), (20), (24), (26)).

    Knows the kinematics and the actuator's J, B, K, H (the paper's assumption), not D_x,
    C_x, g_x, L, R or k_b. Params as :class:`HuangChienKnownModel` plus: period_s T and
    n_harmonics N of the Fourier basis (β = 2N + 1); adaptation gains gamma_d, gamma_c,
    gamma_g, gamma_h, gamma_f (1/(Q) of V); sigma (σ-modification, 1/s·… ≥ 0);
    lyapunov_q (Q_m = diag(q_τ, q_τ̇) per joint, positive); adaptation_scale multiplies every γ;
    cancellation_gain scales the −HB_pᵀPe_m term (1 = the derivation); weight_limit: a weight
    norm beyond it ends the trial as ``diverged`` (the voltage-limited plant itself cannot run away,
    so the weights are where an unstable adaptation shows).
    """

    requires_model = False
    logged: ClassVar[tuple[Logged, ...]] = (
        *_LOGGED,
        Logged("weight_norms", (5,), "1", "Frobenius norms of Ŵ_D, Ŵ_C, Ŵ_g, Ŵ_h, Ŵ_f (their entries' own units)"),
    )

    def __init__(
        self,
        context: ControllerContext,
        impedance_inertia=1.0,
        impedance_damping=40.0,
        impedance_stiffness=400.0,
        lambda_gain=20.0,
        kd=50.0,
        reference_model_hz=20.0,
        reference_model_damping=1.0,
        current_gain=0.5,
        derivative_cutoff_hz: float | None = 100.0,
        task_axes=("x", "y"),
        period_s: float = 2.0,
        n_harmonics: int = 5,
        gamma_d: float = 20.0,
        gamma_c: float = 20.0,
        gamma_g: float = 150.0,
        gamma_h: float = 2.0,
        gamma_f: float = 50.0,
        sigma: float = 1e-4,
        lyapunov_q=(1.0, 1e-4),
        adaptation_scale: float = 1.0,
        cancellation_gain: float = 1.0,
        datasheet_scale=None,
        weight_limit: float = 1e4,
    ):
        kin = context.kinematics if context.kinematics is not None else context.model
        if kin is None:
            raise InvalidGains("huang_chien_fat needs the robot's kinematics (link lengths and joint axes)")
        super().__init__(
            context,
            impedance_inertia,
            impedance_damping,
            impedance_stiffness,
            lambda_gain,
            kd,
            reference_model_hz,
            reference_model_damping,
            current_gain,
            derivative_cutoff_hz,
            task_axes,
            kin,
            datasheet_scale,
        )
        try:
            self.basis = FourierBasis(period_s, n_harmonics)
        except Exception as exc:  # ImpctlError with the basis' own message
            raise InvalidGains(f"controller.params.period_s/n_harmonics: {exc}") from None
        scale = _nonneg(adaptation_scale, "adaptation_scale")
        self.gamma = {
            k: scale * _nonneg(val, f"gamma_{k}")
            for k, val in (("d", gamma_d), ("c", gamma_c), ("g", gamma_g), ("h", gamma_h), ("f", gamma_f))
        }
        self.sigma = _nonneg(sigma, "sigma")
        self.cancel = _nonneg(cancellation_gain, "cancellation_gain")
        self.weight_limit = _positive(weight_limit, "weight_limit")
        qm = np.asarray(lyapunov_q, dtype=float)
        if qm.shape != (2,) or not np.all(qm > 0):
            raise InvalidGains(f"controller.params.lyapunov_q: expected two numbers > 0, got {qm.tolist()}")
        # P per joint: A_mᵀ P + P A_m = −diag(q_τ, q_τ̇)
        self.P = np.empty((self.n, 2, 2))
        for j in range(self.n):
            Am = np.array([[0.0, 1.0], [-self.Kr[j], -self.Br[j]]])
            self.P[j] = solve_continuous_lyapunov(Am.T, -np.diag(qm))
        self._bp = self.Ka / self.Ja  # B_p's lower block J_t⁻¹
        self.reset()

    def reset(self) -> None:
        super().reset()
        n, b = self.n, getattr(self, "basis", None)
        if b is None:
            return
        self.W_D = np.zeros((n, n, b.size))
        self.W_C = np.zeros((n, n, b.size))
        self.W_g = np.zeros((n, b.size))
        self.W_h = np.zeros((n, b.size))
        self.W_f = np.zeros((n, b.size))

    def step(self, t, q, v, setpoint, wrench):
        meas = self._measured()
        x, xi, e, s, vv, vdot, w, Ja, J6 = self._sliding(t, q, v, setpoint, wrench)
        z = self.basis(t)
        D_hat = self.W_D.dot(z)
        C_hat = self.W_C.dot(z)
        g_hat = self.W_g.dot(z)
        h_hat = self.W_h.dot(z)
        f_hat = self.W_f.dot(z)
        # (18): τ_td = J_aᵀ(D̂_x v̇ + Ĉ_x v + ĝ_x − K_d s + F_ext), F_ext = −w
        tau_td = Ja.T.dot(D_hat.dot(vdot) + C_hat.dot(vv) + g_hat - self.Kd.dot(s) - w)
        # (20)
        i_d, e_m, _ = self._rotor_stage(tau_td, h_hat, meas)
        n = self.n
        # b = B_pᵀ P e_m, per joint (e_m = [e_τ; ė_τ])
        b = self._bp * (self.P[:, 1, 0] * e_m[:n] + self.P[:, 1, 1] * e_m[n:])
        if self.act.electrical:
            e_i = meas.current_a - i_d
            u = -self.Kc * e_i + f_hat - self.cancel * self.H * b  # (24) + the backstepping cancellation term
        else:
            e_i = np.zeros(n)
            u = self.H * i_d
        # update laws (derived in the module docstring), explicit Euler, σ-modification
        dt, gm, sg = self.dt, self.gamma, self.sigma
        self.W_D -= dt * gm["d"] * (np.multiply.outer(np.outer(s, vdot), z) + sg * self.W_D)
        self.W_C -= dt * gm["c"] * (np.multiply.outer(np.outer(s, vv), z) + sg * self.W_C)
        self.W_g -= dt * gm["g"] * (np.outer(s, z) + sg * self.W_g)
        self.W_h -= dt * gm["h"] * (np.outer(b, z) + sg * self.W_h)
        if self.act.electrical:
            self.W_f -= dt * gm["f"] * (np.outer(e_i, z) + sg * self.W_f)
        self._log(xi, e, e_m, e_i, i_d)
        norms = np.array([np.linalg.norm(W) for W in (self.W_D, self.W_C, self.W_g, self.W_h, self.W_f)])
        self._info["weight_norms"] = norms
        if not np.all(norms < self.weight_limit):  # also catches NaN
            names = ("W_D", "W_C", "W_g", "W_h", "W_f")
            j = int(np.argmax(np.where(np.isfinite(norms), norms, np.inf)))
            raise SimulationDiverged(
                f"FAT weight norm ‖{names[j]}‖ = {norms[j]:.3g} exceeds weight_limit {self.weight_limit:g} "
                "(adaptation gains too large for this plant?)"
            )
        return Command(u, self._info)

    def trial_parameters(self) -> dict:
        return {"weight_norms": [float(np.linalg.norm(W)) for W in (self.W_D, self.W_C, self.W_g, self.W_h, self.W_f)]}


def fat_only_parameters() -> tuple[str, ...]:
    """The parameter names :class:`HuangChienFAT` accepts and :class:`HuangChienKnownModel` does not
    (the adaptation's own: Fourier basis, gains, σ, Q_m, weight limit), in the FAT constructor's
    order, read from the two constructors' signatures. Turning a FAT scenario into its known-model
    baseline drops exactly these."""
    import inspect

    known = set(inspect.signature(HuangChienKnownModel.__init__).parameters)
    return tuple(n for n in inspect.signature(HuangChienFAT.__init__).parameters if n not in known)
