"""Jung & Hsia: NN-compensated robust impedance control with force tracking under an unknown
environment stiffness ("On neural network application to robust impedance control of robot
manipulators"; text in shared/papers/jung-hsia-nn-robust-impedance.txt).

Robot model in Cartesian space (eqs. (1)–(2)), x the tool position (m, world):

    D*(q) ẍ + h*(q, q̇) + f* = F − F_e,   D* = J⁻ᵀ M(q) J⁻¹,  h* = J⁻ᵀ(C q̇ + g) − D* J̇ q̇

with F_e the force the robot EXERTS on the environment (N) — the negative of impctl's
measured wrench w (the environment's action on the robot): F_e = −w. Only estimates D̂*, ĥ*
from the GRANTED model are used (Pinocchio on ``context.model``: mass/inertia scale, payload and
friction as the scenario sets; the plant keeps the truth, joint friction included). F is
realised as τ = Jᵀ F, i.e. τ = M̂ J⁻¹ (a − J̇ q̇) + Ĉ q̇ + ĝ (+ ĥ_f) + Jᵀ F_e (one rnea call):

    F = D̂* u + ĥ* + F_e                                                    (3)
    u = ẍ_r + M⁻¹[B(ẋ_r − ẋ) + K(x_r − x) − F_e]                            (4)
    F = D̂* (u + Φ) + ĥ* + F_e                                              (7)
    v = ë + M⁻¹[B ė + K e − F_e],   e = x_r − x                             (9)

Φ is the output of the two-layer network of section 5 (:class:`~impctl.approximators.mlp.TwoLayerMLP`,
9 inputs X = [x_r(t), x_r(t − 1), x_r(t − 2)], sigmoid hidden layer, 3 linear outputs, biases),
trained every control step by back-propagation with momentum on J = ½ vᵀv, eqs. (13)–(15).
From (8), v = D̂*⁻¹(ΔD* ẍ + Δh* + f*) − Φ, so ∂v/∂Φ = −I and the descent direction is
+(∂Φ/∂w)ᵀ v (the sign of (14)–(15), checked against the closed loop).

Force tracking (section 6), along the pushing direction p̂ (unit, world; the tool presses the
environment along +p̂), with f = −w·p̂ ≥ 0 the measured pressing force and x_n = x·p̂:

    k = k_e K/(k_e + K)                     (23)   combined stiffness (K = p̂ᵀKp̂)
    x_r,n = x_e + f_d / k                    (22)  ``force_tracking: fixed`` (k_e from a guess)
    k̂_e = f / (x − x_e)                     (25)  on-line estimate
    x_r,n = x_e + f_d [(x − x_e)/f + 1/K]    (27)  ``force_tracking: estimated``, f ≠ 0
    x_r,n = x_d,n                            (29)  f = 0 (the free-space desired path, approaching)

Tangential components of x_r are x_d's; ẋ_r = ẋ_d and ẍ_r = ẍ_d (as the paper's simulations
do: x_r's modification is not differentiated).

Deviations from the paper and choices (the paper's simulation section is missing):

1. ë is not measured: ẍ is the backward difference of the MEASURED tool velocity ẋ = J q̇,
   and the whole raw training signal v is passed through a second-order low-pass (two cascaded
   first-order sections at ``acceleration_filter_hz``). Filtering all of v (not only ẍ)
   keeps its terms in phase; the network therefore learns from v delayed by ≈ 1/(π f_c) s.
   The plant's acceleration is never read.
2. Network inputs are normalised, x̄ = (x_r − c)/s per axis, with c and s the centre and
   half-range (≥ 1 cm) of the desired path x_d over the trial (known in advance). The
   delayed inputs x_r(t − 1), x_r(t − 2) are taken ``input_spacing_steps`` control steps
   apart (1 = the paper's literal choice; at 1 kHz consecutive samples differ by ~0.1 mm,
   so the net sees essentially one position; a spacing of tens of ms lets it see velocity).
   The output layer starts at zero (Φ = 0: the run begins as the plain impedance law (3)–(4)).
3. (27) is evaluated in the algebraically identical form x_r,n = x_n + (f_d − f)/k̂_e + f_d/K
   (substitute k̂_e = f/(x − x_e)), with k̂_e a FILTERED and CLIPPED estimate:
   - f → 0: k̂_e is only updated on samples with f above ``contact_threshold_n`` and a positive
     penetration x_n − x_e; otherwise it holds its last value (initially ``stiffness_guess_npm``).
     Contact (the switch between (27) and (29)) turns on when the low-passed force exceeds the
     threshold and off below half of it (hysteresis: sensor noise cannot chatter the switch).
     (29) (x_r = x_d) applies only before the first contact; a contact lost afterwards (a
     bounce, a softer patch) keeps (27) at f = 0, x_r,n = x_n + f_d/k̂_e + f_d/K, never deeper
     than x_d (the literal (29) would throw x_r back to the deep desired path and slam the tool).
   - sensor noise: k̂_e = LP(f δ)/LP(δ²), δ = x_n − x_e, an exponentially weighted least-squares
     fit of (24) with a first-order low-pass at ``estimate_filter_hz``: samples with a small
     δ (where f/δ divides noise by a small difference) carry weight δ², instead of dominating;
     clipped to ``stiffness_bounds_npm``.
   - wrong x_e: in this form x_e enters only through k̂_e, which now acts as a GAIN; at
     steady state K(x_r − x) = f gives (f_d − f)(1 + K/k̂_e) = 0, so f = f_d for any k̂_e > 0.
     A wrong x_e (from ``surface_offset_m``) biases k̂_e and changes the transient only.
     (The literal (27) with the raw estimate is the same loop but divides 0/0 at contact.)
   The measured force enters the x_r formula unfiltered (a filter inside this algebraic
   loop would destabilise it on stiff surfaces).
4. ``force_tracking: fixed`` ramps x_r,n from the initial tool position to (22) over
   ``approach_s`` (quintic), so the baseline does not start with a step.
5. Baseline compensators in the same law (``compensator``): ``none`` (Φ = 0, the plain
   impedance law (3)–(4)), ``integral`` (Φ̇ = γ_I v: a bias-only compensator, the test of
   whether the network does more than integrate), ``nn``; ``freeze_after_s`` stops the
   network's learning at that time (the frozen-weights baseline).
6. 6-DOF arms (UR10): the paper's law acts on the translation; the orientation is held at
   its initial value by an impedance (K_r, D_r, M_r = ``rotational_*``) on the rotation
   vector error, realised through the same rnea call with the full 6×6 Jacobian.
7. Timing of (15): at step t the weights are first updated with v(t) at the inputs of step
   t − 1 (v(t) measures the effect of Φ(t − 1)), then Φ(t) is computed; the network inputs are
   the x_r actually used (its normal component modified by (27) in contact).
8. Signs: impctl's measured wrench is the environment's action on the robot, so the paper's
   F_e (exerted on the environment) is −w; with e = x_r − x, (4) and (9) as printed give the
   closed loop (8) and ∂v/∂Φ = −I, so no sign in (3)–(15) was changed. A granted friction
   estimate (``controller.friction``) is added to ĥ*; the bundled scenarios grant none.
9. The simulation section of the paper is lost: gains (M, B, K), network size, η, α, the
   circle task and f_d are this implementation's (scenarios/jung_hsia_*.yaml).
10. A network whose weight norm exceeds ``max_weight_norm`` or turns non-finite raises
   :class:`SimulationDiverged`: the simulator ends the trial with status ``diverged`` and keeps
   the samples recorded before.

Logged (``info``): ``reference_position`` x_r (m), ``position_error`` x_d − x (m),
``training_signal`` v of (9) (m/s², filtered), ``nn_output`` Φ (m/s²), ``contact_force`` f (N),
``stiffness_estimate`` k̂_e (N/m; NaN without estimation), ``in_contact`` (0/1),
``weight_norm`` ‖w‖.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dposv as _dposv

from ..approximators.mlp import TwoLayerMLP
from ..dynamics import RobotDynamics
from ..exceptions import ImpctlError, InvalidGains, SimulationDiverged
from ..logged import (
    CONTACT_FORCE,
    DAMPING,
    ENVIRONMENT_STIFFNESS_ESTIMATE,
    IN_CONTACT,
    NN_OUTPUT,
    STIFFNESS,
    TASK_POSITION_ERROR,
    TRAINING_SIGNAL,
    Logged,
)
from .base import Command, Controller, ControllerContext
from .gains import impedance_matrices

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
COMPENSATORS = ("nn", "none", "integral")
FORCE_TRACKING = ("off", "fixed", "estimated")


def _alpha(cutoff_hz: float, dt: float) -> float:
    return 1.0 - float(np.exp(-2.0 * np.pi * cutoff_hz * dt))


def _positive(value, name: str, *, allow_none=False, nonneg=False):
    if value is None and allow_none:
        return None
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InvalidGains(f"controller.params.{name}: expected a number, got {value!r}") from None
    if not np.isfinite(x) or (x < 0 if nonneg else x <= 0):
        raise InvalidGains(f"controller.params.{name}: must be a finite number {'>= 0' if nonneg else '> 0'}, "
                           f"got {value!r}")
    return x


class JungHsiaImpedance(Controller):
    """NN-compensated robust impedance control with force tracking (Jung & Hsia (3)–(29)).

    Params (units in the names; see the module docstring for the equations):
        inertia M (kg), stiffness K (N/m), damping B (N·s/m) or damping_ratio: target impedance
            on x, y, z (scalars, 3 diagonal values or 3×3).
        compensator: "nn", "none" or "integral"; freeze_after_s: stop learning at this time (s).
        n_hidden, learning_rate η, momentum α, weight_scale, input_spacing_steps: the network.
        integral_gain γ_I (1/s): the integral compensator.
        acceleration_filter_hz: cut-off of the filter on v (ë from measured velocity).
        max_weight_norm: ‖w‖ beyond this ends the run as diverged.
        force_tracking: "off", "fixed" (22)–(23) or "estimated" (25)–(29); target_force_n f_d (N);
            push_direction p̂ (3, world); surface_offset_m: the controller's x_e, along p̂ from the
            initial tool position (m); stiffness_guess_npm: k_e guess (N/m); stiffness_bounds_npm
            [lo, hi]; estimate_filter_hz; contact_threshold_n (N); approach_s (s, fixed mode).
        rotational_inertia (kg·m²), rotational_stiffness (N·m/rad), rotational_damping_ratio:
            orientation hold of 6-DOF arms.
        damping_lambda: λ of the damped inverse J⁺ = Jᵀ(JJᵀ + λ²I)⁻¹.
    """

    reference_space = "cartesian"
    requires_model = True
    logged = (
        Logged("reference_position", (3,), "m", "x_r, the position reference after force tracking (eq. (23))"),
        Logged("position_error", (3,), "m", "x_d − x", role=TASK_POSITION_ERROR),
        Logged("training_signal", (3,), "m/s²", "v of eq. (9), the network's training signal", role=TRAINING_SIGNAL),
        Logged("nn_output", (3,), "m/s²", "the compensator's output Φ", role=NN_OUTPUT),
        Logged("contact_force", (), "N", "measured pressing force along p̂", role=CONTACT_FORCE),
        Logged("stiffness_estimate", (), "N/m", "k̂_e (eq. (25))", role=ENVIRONMENT_STIFFNESS_ESTIMATE),
        Logged("in_contact", (), "1", "1 after the first touch, else 0", role=IN_CONTACT),
        Logged("weight_norm", (), "1", "‖w‖ of the network weights"),
        Logged("stiffness", (3, 3), "N/m", "target stiffness K", role=STIFFNESS, constant=True),
        Logged("damping", (3, 3), "N·s/m", "target damping B", role=DAMPING, constant=True),
    )

    def __init__(self, context: ControllerContext, inertia=1.0, stiffness=2000.0, damping=None,
                 damping_ratio=1.0, compensator: str = "nn", freeze_after_s: float | None = None,
                 n_hidden: int = 10, learning_rate: float = 0.01, momentum: float = 0.5,
                 weight_scale: float = 1.0, input_spacing_steps: int = 1, integral_gain: float = 10.0,
                 acceleration_filter_hz: float = 30.0, max_weight_norm: float = 1e4,
                 force_tracking: str = "off", target_force_n: float | None = None,
                 push_direction=None, surface_offset_m: float = 0.0,
                 stiffness_guess_npm: float | None = None,
                 stiffness_bounds_npm=(100.0, 1e7), estimate_filter_hz: float = 20.0,
                 contact_threshold_n: float = 1.0, approach_s: float = 1.0,
                 rotational_inertia=0.5, rotational_stiffness=200.0, rotational_damping_ratio=1.0,
                 damping_lambda: float = 1e-4):
        super().__init__(context)
        self.M, self.K, self.B = impedance_matrices(inertia, stiffness, damping, damping_ratio, 3)
        self.Minv = np.linalg.inv(self.M)
        self.dyn = RobotDynamics(context.granted_model())
        self.model, self.data = self.dyn.model, self.dyn.data
        self.fid = context.granted_model().frame_id(context.tool_frame)
        self.nv = context.nv
        if self.nv not in (3, 6):
            raise InvalidGains(f"controller.params: jung_hsia_impedance drives 3-DOF arms (translation) and "
                               f"6-DOF arms (translation + orientation hold); this robot has {self.nv} joints")
        self.full_pose = self.nv == 6
        self.dt = float(context.control_dt_s)
        self.lam2 = _positive(damping_lambda, "damping_lambda", nonneg=True) ** 2
        self.friction = context.friction
        if self.full_pose:
            Mr, Kr, Dr = impedance_matrices(rotational_inertia, rotational_stiffness, None,
                                            rotational_damping_ratio, 3)
            self.MrinvKr, self.MrinvDr = np.linalg.solve(Mr, Kr), np.linalg.solve(Mr, Dr)
        self.R_d = self.dyn.frame_placement(context.q0, context.tool_frame).rotation
        self.x0 = np.array(self.dyn.frame_placement(context.q0, context.tool_frame).translation_m, dtype=float)

        # --- compensator -------------------------------------------------------------------
        if compensator not in COMPENSATORS:
            raise InvalidGains(f"controller.params.compensator: got {compensator!r}; accepted: "
                               f"{', '.join(COMPENSATORS)}")
        self.compensator = compensator
        self.freeze_after_s = _positive(freeze_after_s, "freeze_after_s", allow_none=True, nonneg=True)
        if self.freeze_after_s is not None and compensator != "nn":
            raise InvalidGains("controller.params.freeze_after_s: only for compensator 'nn'")
        self.integral_gain = _positive(integral_gain, "integral_gain")
        if isinstance(input_spacing_steps, bool) or not isinstance(input_spacing_steps, int) \
                or input_spacing_steps < 1:
            raise InvalidGains(f"controller.params.input_spacing_steps: expected an integer >= 1, "
                               f"got {input_spacing_steps!r}")
        self.spacing = input_spacing_steps
        self.max_weight_norm = _positive(max_weight_norm, "max_weight_norm")
        self.a_v = _alpha(_positive(acceleration_filter_hz, "acceleration_filter_hz"), self.dt)
        # normalisation of the network inputs from the desired path (known in advance)
        t = np.arange(max(context.n_steps, 1)) * self.dt
        xd = context.reference.sample_many(t)[0]
        centre = 0.5 * (xd.max(axis=0) + xd.min(axis=0))
        half = np.maximum(0.5 * (xd.max(axis=0) - xd.min(axis=0)), 0.01)
        self.net = None
        if compensator == "nn":
            rng = context.rng if context.rng is not None else np.random.default_rng(0)
            try:
                self.net = TwoLayerMLP(9, n_hidden, 3, rng, learning_rate=learning_rate, momentum=momentum,
                                       input_offset=np.tile(centre, 3), input_scale=np.tile(half, 3),
                                       weight_scale=weight_scale)
            except ImpctlError as exc:
                raise InvalidGains(f"controller.params: {exc}") from None
            self._net_initial = self.net.state()

        # --- force tracking ----------------------------------------------------------------
        if force_tracking not in FORCE_TRACKING:
            raise InvalidGains(f"controller.params.force_tracking: got {force_tracking!r}; accepted: "
                               f"{', '.join(FORCE_TRACKING)}")
        self.force_tracking = force_tracking
        self.k_lo, self.k_hi = 0.0, np.inf
        if force_tracking != "off":
            self.f_d = _positive(target_force_n, "target_force_n")
            if push_direction is None:
                raise InvalidGains("controller.params.push_direction: required with force tracking "
                                   "(3 numbers, world, the direction the tool presses along)")
            p = np.asarray(push_direction, dtype=float)
            if p.shape != (3,) or not np.all(np.isfinite(p)) or not np.linalg.norm(p) > 0:
                raise InvalidGains(f"controller.params.push_direction: expected a non-zero 3-vector, "
                                   f"got {push_direction!r}")
            self.p = p / np.linalg.norm(p)
            Kp = self.K @ self.p
            self.k_n = float(self.p @ Kp)
            if np.linalg.norm(Kp - self.k_n * self.p) > 1e-9 * max(1.0, self.k_n):
                raise InvalidGains("controller.params.stiffness: push_direction must be an eigen-direction of K "
                                   "(e.g. isotropic K or an axis-aligned push)")
            self.x_e_guess = float(self.x0 @ self.p) + float(surface_offset_m)
            self.k_guess = _positive(stiffness_guess_npm, "stiffness_guess_npm")
            lo, hi = (float(b) for b in stiffness_bounds_npm)
            if not (0 < lo < hi):
                raise InvalidGains(f"controller.params.stiffness_bounds_npm: expected [lo, hi] with 0 < lo < hi, "
                                   f"got {list(stiffness_bounds_npm)}")
            self.k_lo, self.k_hi = lo, hi
            self.a_k = _alpha(_positive(estimate_filter_hz, "estimate_filter_hz"), self.dt)
            self.f_threshold = _positive(contact_threshold_n, "contact_threshold_n")
            self.approach_s = _positive(approach_s, "approach_s")
        self._info: dict = {}
        self.reset()

    # ----------------------------------------------------------------------------------------
    def reset(self) -> None:
        self.k = 0
        self.phi = np.zeros(3)
        self.v1 = np.zeros(3)          # first filter section
        self.v = np.zeros(3)           # filtered training signal
        self.xdot_prev = None
        self.history = None            # ring of x_r samples for the network inputs
        self.in_contact = False
        self.touched = False
        self.f_f = 0.0
        self.fd_f = 0.0
        self.dd_f = 0.0
        self.k_hat = self.k_guess if self.force_tracking != "off" else np.nan
        if self.net is not None:
            self.net.load_state(self._net_initial)
            self.net.unfreeze()

    def _reference_normal(self, t: float, x: np.ndarray, x_d: np.ndarray, f: float) -> float:
        """x_r along p̂ (m) by (22)/(23) (fixed) or (25)–(29) (estimated); updates k̂_e."""
        p = self.p
        if self.force_tracking == "fixed":
            k_comb = self.k_guess * self.k_n / (self.k_guess + self.k_n)            # Jung & Hsia eq. (23)
            goal = self.x_e_guess + self.f_d / k_comb                              # eq. (22)
            start = float(self.x0 @ p)
            s = min(max(t / self.approach_s, 0.0), 1.0)
            return start + (goal - start) * s * s * s * (10.0 + s * (6.0 * s - 15.0))
        x_n = float(x @ p)
        delta = x_n - self.x_e_guess
        # low-passed force for the contact switch; k̂_e (25) as an exponentially weighted least-squares
        # fit of f = k_e δ over the samples in contact: k̂_e = LP(f δ) / LP(δ²)
        self.f_f += self.a_k * (f - self.f_f)
        if f > self.f_threshold and delta > 0.0:
            self.fd_f += self.a_k * (f * delta - self.fd_f)
            self.dd_f += self.a_k * (delta * delta - self.dd_f)
            if self.dd_f > 1e-10:                                                    # (10 µm)²
                self.k_hat = min(max(self.fd_f / self.dd_f, self.k_lo), self.k_hi)  # eq. (25), filtered
        if self.in_contact:
            self.in_contact = self.f_f > 0.5 * self.f_threshold
        else:
            self.in_contact = self.f_f > self.f_threshold
        self.touched = self.touched or self.in_contact
        if self.in_contact:
            return x_n + (self.f_d - f) / self.k_hat + self.f_d / self.k_n          # eq. (27), form B
        if not self.touched:
            return float(x_d @ p)                                                   # eq. (29), f = 0
        # contact lost after a first touch (a bounce, a softer patch): (27) at f = 0, never
        # deeper than the desired path
        return min(x_n + self.f_d / self.k_hat + self.f_d / self.k_n, float(x_d @ p))

    def step(self, t, q, v, setpoint, wrench):
        model, data, fid = self.model, self.data, self.fid
        x_d, xd_dot, xd_ddot = setpoint
        pin.forwardKinematics(model, data, q, v, np.zeros(self.nv))
        oMf = pin.updateFramePlacement(model, data, fid)
        pin.computeJointJacobians(model, data)
        J6 = pin.getFrameJacobian(model, data, fid, _LWA)
        jdot_v = pin.getFrameClassicalAcceleration(model, data, fid, _LWA).vector
        x = oMf.translation
        J = J6[:3]
        x_dot = J @ v
        F_e = -wrench[:3]                                  # force exerted ON the environment (N)

        # reference x_r (section 6)
        x_r = np.array(x_d, dtype=float)
        f = np.nan
        if self.force_tracking != "off":
            f = float(F_e @ self.p)
            xr_n = self._reference_normal(t, x, x_r, f)
            x_r += (xr_n - float(x_r @ self.p)) * self.p
        xr_dot, xr_ddot = xd_dot, xd_ddot                  # as the paper's simulations (section 6)

        # impedance law (4) and training signal (9)
        e = x_r - x
        e_dot = xr_dot - x_dot
        imp = self.Minv @ (self.B @ e_dot + self.K @ e - F_e)
        u = xr_ddot + imp                                                           # Jung & Hsia eq. (4)
        if self.xdot_prev is None:
            xddot = np.asarray(xd_ddot, dtype=float)
        else:
            xddot = (x_dot - self.xdot_prev) / self.dt     # backward difference of measured ẋ
        self.xdot_prev = x_dot
        v_raw = (xr_ddot - xddot) + imp                                             # eq. (9), ë + M⁻¹(...)
        self.v1 += self.a_v * (v_raw - self.v1)
        self.v += self.a_v * (self.v1 - self.v)

        # compensator Φ
        if self.compensator == "nn":
            net = self.net
            if self.history is None:
                self.history = np.tile(x_r, (2 * self.spacing + 1, 1))
            h = self.history
            h[1:] = h[:-1]
            h[0] = x_r
            X = np.concatenate((h[0], h[self.spacing], h[2 * self.spacing]))
            if self.freeze_after_s is not None and t >= self.freeze_after_s and not net.frozen:
                net.freeze()
            net.update(self.v)                             # eq. (15) at the last input (previous step)
            self.phi = net.forward(X)                                                # eq. (12)
            norm = net.weight_norm()
            if not (np.isfinite(norm) and norm <= self.max_weight_norm) or not np.all(np.isfinite(self.phi)):
                raise SimulationDiverged(f"Jung & Hsia network diverged: weight norm {norm:.3g} "
                                         f"(limit {self.max_weight_norm:g})", time=t)
        elif self.compensator == "integral":
            self.phi = self.phi + self.integral_gain * self.dt * self.v
            norm = float(np.linalg.norm(self.phi))
        else:
            norm = 0.0

        # law (7): F = D̂*(u + Φ) + ĥ* + F_e, as τ = M̂ J⁻¹(u + Φ − J̇q̇) + Ĉq̇ + ĝ + Jᵀ F_e
        if self.full_pose:
            e_R = pin.log3(oMf.rotation @ self.R_d.T)
            omega = J6[3:] @ v
            a = np.concatenate((u + self.phi, -self.MrinvDr @ omega - self.MrinvKr @ e_R)) - jdot_v
            Js, F = J6, -np.asarray(wrench, dtype=float)
        else:
            a = u + self.phi - jdot_v[:3]
            Js, F = J, F_e
        A = Js.dot(Js.T)
        if self.lam2:
            A += self.lam2 * np.eye(len(A))
        _, y, fail = _dposv(A, a)                          # (J Jᵀ + λ² I) y = a, Cholesky
        if fail:
            y = np.linalg.lstsq(A, a, rcond=None)[0]
        gamma = Js.T.dot(y)
        tau = pin.rnea(model, data, q, v, gamma) + Js.T @ F                       # eq. (7)
        if self.friction is not None:
            tau += self.friction.torque(v)
        self.k += 1
        info = self._info
        info["reference_position"] = x_r
        info["position_error"] = np.asarray(x_d) - x
        info["training_signal"] = self.v.copy()
        info["nn_output"] = np.array(self.phi)
        info["contact_force"] = f
        info["stiffness_estimate"] = self.k_hat
        info["in_contact"] = 1.0 if self.in_contact else 0.0
        info["weight_norm"] = norm
        return Command(tau, info)

    def constant_info(self) -> dict:
        return {"stiffness": self.K, "damping": self.B}

    def trial_parameters(self) -> dict:
        out = {"compensator": self.compensator, "force_tracking": self.force_tracking,
               "stiffness_diag": np.diag(self.K).tolist(), "damping_diag": np.diag(self.B).tolist()}
        if self.net is not None:
            out["weight_norm_final"] = self.net.weight_norm()
            out["frozen"] = self.net.frozen
        if self.force_tracking == "estimated":
            out["stiffness_estimate_final_npm"] = float(self.k_hat)
        return out


from ..registry import register  # noqa: E402

register("controller", "jung_hsia_impedance")(JungHsiaImpedance)
