"""Duan et al.'s unified controller: learned motion + learned variable impedance (eqs. (4), (29)).

Everything is learned in the constructor, before execution, from demonstrations (one-shot
learning from demonstration, not a learner across trials):

1. demonstration: a simulated teacher (``kind: doll_box`` — section 5.3, ``kind: placement`` —
   section 5.1) or recorded files (``kind: file``), see :mod:`impctl.duan.demonstrations`;
2. motion: OS-ELM DS ẋ = f(x), chunk by chunk (eqs. (5)–(11)), plus the named stabilisation
   (:func:`impctl.duan.motion.learn_motion_model`; ``stabilization: none`` is the paper's plain DS);
3. impedance: sliding-window force covariance → K (eqs. (12)–(19)), B = γ√K (20), α by (25);
4. stability check (23)/(28) along the profile: a failing profile is refused with the check's
   message (``on_unstable: refuse``) or its stiffness rate is clamped (``clamp``, eq. (27));
5. desired path: x_dⁿ = f(x_dⁿ⁻¹)Δt + x_dⁿ⁻¹ from x_d⁰ = the tool position at q0 (section 2).

Per control step (eq. (4) executed through eq. (29)):

    F = M ẍ_d + B(t)(ẋ_d − ẋ) + K(t)(x_d − x),   ẋ_d = f(x_d), ẍ_d = ḟ(x_d)          (4)
    τ = g(q) + J(q)ᵀ F  [+ (I − Jᵀ J̄ᵀ)(−D_n q̇)],  J̄ = M⁻¹JᵀΛ, Λ = (J M⁻¹ Jᵀ)⁻¹        (29)

with x, ẋ = J q̇ from the measured joints and the granted model; J the 3×nv linear Jacobian,
M(q) the granted joint inertia and Λ(q) the task inertia it implies (logged as ``task_inertia``).

What the stability check certifies (and what it does not): the check of eqs. (23)/(28) is
run before execution on the TARGET model M ë + B(t) ė + K(t) e = 0 with the constant M =
``inertia_kg``. The executed loop is different: its inertia is the arm's Λ(q(t)) (the −Mẍ term
is not applied, see below), it has the arm's Coriolis terms, and the feed-forward M ẍ_d leaves
(Λ − M) ẍ_d. :func:`impctl.duan.variable_impedance.executed_loop_check` re-runs (23)/(28)
with Λ(q) of the executed trajectory in place of M, sample by sample (α from the largest
eigenvalue of Λ along the path, eq. (25)); it certifies the frozen-inertia loop
Λ(q_k) ë + B ė + K e = 0 at every sample, not the Λ̇/Coriolis cross terms nor the feed-forward
mismatch, which are bounded by the slow motion but not proven here.

Deviations from the paper, on purpose:
- Eq. (4)'s −M ẍ term needs the measured Cartesian acceleration, which the controller does not
  have (a finite difference of ẋ one step late makes an acceleration-feedback loop that is
  unstable when M exceeds the arm's task inertia); only the feed-forward M ẍ_d is applied
  (``inertia_term: feedforward``) or nothing (``none``). The closed loop's inertia is then the
  arm's own Λ(q); M enters the stability check, so the default M = 2.5 kg bounds the largest
  eigenvalue of the WAM's Λ(q) in the workspace used (≈ 2.3–2.6 kg, measured).
- The 4-DoF WAM is redundant for a 3-D position task; the self-motion that JᵀF does not see is
  damped by a null-space joint damping, not in the paper, projected dynamically consistently
  (Khatib 1987): τ_n = (I − Jᵀ J̄ᵀ)(−D_n q̇) produces no task-space acceleration (J M⁻¹ τ_n = 0),
  so it does not disturb the impedance. ``nullspace_projection: kinematic`` keeps the earlier
  (I − Jᵀ J⁺ᵀ) with J⁺ = Jᵀ(JJᵀ)⁻¹, which does (measured in tests/test_duan_controller.py).
- K(t), B(t) are indexed by time along the demonstration (the paper's K_{n,Δt}) and linearly
  interpolated between the 500 Hz samples; after the demonstration's end the last value is held.
- Demonstrations are simulated teachers unless a file is given (see demonstrations.py).
- ``seed`` (optional) overrides the scenario's generator ``context.rng`` for a fixed draw.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from ..duan import demonstrations as demo_mod
from ..duan.motion import STABILIZATIONS, learn_motion_model, rollout
from ..duan.variable_impedance import (
    ON_UNSTABLE,
    PAPER_GAMMA,
    PAPER_K_MAX_NPM,
    PAPER_K_MIN_NPM,
    PAPER_LAMBDA_MAX_N2,
    PAPER_LAMBDA_MIN_N2,
    PAPER_WINDOW_S,
    learn_impedance_profile,
)
from ..exceptions import InvalidGains, ScenarioError, SimulationDiverged
from ..logged import (
    DAMPING,
    DESIRED_TOOL_POSITION,
    GAMMA_EIGENVALUES,
    GAMMA_MAX_EIG,
    STIFFNESS,
    TASK_POSITION_ERROR,
    Logged,
)
from .base import Command, Controller, ControllerContext

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

_DEMO_KINDS: dict[str, Callable[..., Any]] = {
    "doll_box": demo_mod.doll_box_teacher,
    "placement": demo_mod.placement_teacher,
    "file": demo_mod.load_demonstrations,
}


def _path_divergence(xd, vd, demo_positions, start, dt) -> tuple[int | None, str]:
    """First sample where the learned desired path x_d leaves the region the DS was learned on, or
    None. Region (not in the paper; its DS has no guarantee away from the demonstrations, e.g.
    ``stabilization: none`` from an unseen start): the bounding box of the demonstrations and the
    start, widened on every side by its diagonal (at least 0.1 m). A non-finite x_d counts too."""
    pts = np.vstack([*demo_positions, np.atleast_2d(start)])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    margin = max(float(np.linalg.norm(hi - lo)), 0.1)
    lo, hi = lo - margin, hi + margin
    bad = ~np.all(np.isfinite(xd) & (xd >= lo) & (xd <= hi), axis=1) | ~np.all(np.isfinite(vd), axis=1)
    if not np.any(bad):
        return None, ""
    k = int(np.argmax(bad))
    where = xd[k].tolist() if np.all(np.isfinite(xd[k])) else "not finite"
    return k, (
        f"the learned motion diverged: the desired position x_d left the demonstrations' region "
        f"[{', '.join(f'{a:.3g}' for a in lo)}] .. [{', '.join(f'{b:.3g}' for b in hi)}] m at t = {k * dt:.3f} s "
        f"(x_d = {where}); the DS is not valid there (try stabilization: clf or constrained_clf)"
    )


def _kind_params(kind: str) -> list[str]:
    fn = _DEMO_KINDS[kind]
    params = [p for p in inspect.signature(fn).parameters if p not in ("rng", "path")]
    return (["path"] if kind == "file" else []) + params


def build_demonstrations(spec: dict | None, rng: np.random.Generator) -> list[demo_mod.Demonstration]:
    """Demonstrations from the controller's ``demonstration`` parameter (strict keys).

    ``{kind: doll_box, <doll_box_teacher kwargs>}``, ``{kind: placement, <placement_teacher kwargs>}``
    or ``{kind: file, path: str | [str, ...], filter_cutoff_hz: float | null}``.
    """
    kind, spec = check_demonstration_spec(spec)
    if kind == "file":
        paths = spec.pop("path")
        paths = [paths] if isinstance(paths, str) else list(paths)
        out = []
        for p in paths:
            out.extend(demo_mod.load_demonstrations(p, **spec))
        return out
    result = _DEMO_KINDS[kind](rng, **spec)
    return result if isinstance(result, list) else [result]


def check_demonstration_spec(spec: dict | None) -> tuple[str, dict]:
    """(kind, keyword arguments) of a ``demonstration`` parameter; ScenarioError on unknown keys."""
    spec = dict(spec or {"kind": "doll_box"})
    kind = spec.pop("kind", None)
    if kind not in _DEMO_KINDS:
        raise ScenarioError(f"expected kind one of {sorted(_DEMO_KINDS)}, got {kind!r}",
                            key_path="controller.params.demonstration.kind")
    valid = _kind_params(kind)
    unknown = sorted(set(spec) - set(valid))
    if unknown:
        raise ScenarioError(f"unknown key(s) {unknown} for kind {kind!r}; valid keys: {['kind', *valid]}",
                            key_path="controller.params.demonstration")
    if kind == "file" and "path" not in spec:
        raise ScenarioError("kind 'file' needs path: a .csv/.npz file or a list of them",
                            key_path="controller.params.demonstration.path")
    return kind, spec


def _check_options(context: ControllerContext, stabilization: str, on_unstable: str, inertia_term: str,
                   start: str, nullspace_damping_nms: float, nullspace_projection: str = "dynamic") -> None:
    """The options of :class:`DuanUnified` (cheap: no learning)."""
    if context.model is None:
        raise InvalidGains("duan_unified needs a granted model (gravity and the Jacobian of eq. (29))")
    if stabilization not in STABILIZATIONS:
        raise InvalidGains(f"controller.params.stabilization: expected one of {list(STABILIZATIONS)}, "
                           f"got {stabilization!r}")
    if on_unstable not in ON_UNSTABLE:
        raise InvalidGains(f"controller.params.on_unstable: expected one of {list(ON_UNSTABLE)}, "
                           f"got {on_unstable!r}")
    if inertia_term not in ("feedforward", "none"):
        raise InvalidGains(f"controller.params.inertia_term: expected 'feedforward' or 'none', "
                           f"got {inertia_term!r}")
    if start not in ("current", "demonstration"):
        raise InvalidGains(f"controller.params.start: expected 'current' or 'demonstration', got {start!r}")
    if nullspace_damping_nms < 0:
        raise InvalidGains(f"controller.params.nullspace_damping_nms must be >= 0, got {nullspace_damping_nms}")
    if nullspace_projection not in ("dynamic", "kinematic"):
        raise InvalidGains(f"controller.params.nullspace_projection: expected 'dynamic' or 'kinematic', "
                           f"got {nullspace_projection!r}")


def nullspace_torque(J: np.ndarray, tau0: np.ndarray, Minv_Jt: np.ndarray | None = None,
                     task_inertia: np.ndarray | None = None) -> np.ndarray:
    """Null-space projection of a joint torque τ0 (N·m) for the task Jacobian J (m × nv).

    With ``Minv_Jt`` = M⁻¹Jᵀ and ``task_inertia`` Λ = (J M⁻¹ Jᵀ)⁻¹: the dynamically consistent
    (I − Jᵀ J̄ᵀ) τ0, J̄ = M⁻¹JᵀΛ (Khatib 1987), for which J M⁻¹ τ = 0. Without them: the
    kinematic (I − Jᵀ J⁺ᵀ) τ0, J⁺ = Jᵀ(JJᵀ)⁻¹, for which J τ = 0 only (it accelerates the task).
    """
    if Minv_Jt is None:
        return tau0 - J.T @ np.linalg.solve(J @ J.T, J @ tau0)
    return tau0 - J.T @ (task_inertia @ (Minv_Jt.T @ tau0))


class DuanUnified(Controller):
    """Duan et al.'s unified controller (eq. (4) through eq. (29)); see the module docstring.

    Params (SI units): demonstration (dict, see :func:`build_demonstrations`); seed (ELM weights,
    teacher noise, constraint points; None = the scenario's generator ``context.rng``); hidden_nodes Ñ;
    chunk_size (samples per OS-ELM update);
    ridge λ; weight_scale (input weights/biases U(−a, a) on inputs normalised by input_scale_m);
    stabilization ("none" | "clf" | "constrained_clf"); window_s w; stiffness_min_npm / _max_npm;
    lambda_min_n2 / lambda_max_n2 (λ bounds of eq. (16), N²); gamma γ (N·s/m per √(N/m));
    inertia_kg M (scalar, 3 values or 3×3); alpha_per_s α (None: eq. (25)); on_unstable
    ("refuse" | "clamp" | "accept"); impedance_demo (index of the demonstration whose forces set
    K); inertia_term ("feedforward" | "none"); nullspace_damping_nms D_n (N·m·s/rad);
    nullspace_projection ("dynamic" (default) | "kinematic");
    start ("current": x_d⁰ = tool position at q0, the paper; "demonstration": the first
    demonstration's start).
    """

    reference_space = "cartesian"
    requires_model = True
    logged = (
        Logged("desired_position", (3,), "m", "x_d, the learned DS's own desired tool path (world)",
               role=DESIRED_TOOL_POSITION),
        Logged("desired_velocity", (3,), "m/s", "ẋ_d = f(x_d)"),
        Logged("position_error", (3,), "m", "x_d − x", role=TASK_POSITION_ERROR),
        Logged("force_command", (3,), "N", "F of eq. (4)"),
        Logged("stiffness", (3, 3), "N/m", "K(t) learned from the force covariance (eq. (16))", role=STIFFNESS),
        Logged("damping", (3, 3), "N·s/m", "B(t) = γ √K (eq. (20))", role=DAMPING),
        Logged("gamma_max_eig", (), "N/(m·s)", "largest eigenvalue of Γ (eq. (28))", role=GAMMA_MAX_EIG),
        Logged("gamma_eigenvalues", (3,), "N/(m·s)", "every eigenvalue of Γ (eq. (28)), ascending (Fig. 10)",
               role=GAMMA_EIGENVALUES),
        Logged("task_inertia", (3, 3), "kg", "the robot's task-space inertia Λ(q) = (J M⁻¹ Jᵀ)⁻¹"),
    )

    def __init__(self, context: ControllerContext, demonstration: dict | None = None, seed: int | None = None,
                 hidden_nodes: int = 150, chunk_size: int = 100, ridge: float = 1e-4, weight_scale: float = 2.0,
                 input_scale_m: float = 0.3, stabilization: str = "constrained_clf",
                 window_s: float = PAPER_WINDOW_S, stiffness_min_npm: float = PAPER_K_MIN_NPM,
                 stiffness_max_npm: float = PAPER_K_MAX_NPM, lambda_min_n2: float = PAPER_LAMBDA_MIN_N2,
                 lambda_max_n2: float = PAPER_LAMBDA_MAX_N2, gamma: float = PAPER_GAMMA,
                 inertia_kg: float | list = 2.5, alpha_per_s: float | None = None, on_unstable: str = "refuse",
                 impedance_demo: int = 0, inertia_term: str = "feedforward",
                 nullspace_damping_nms: float = 2.0, start: str = "current",
                 nullspace_projection: str = "dynamic"):
        super().__init__(context)
        _check_options(context, stabilization, on_unstable, inertia_term, start, nullspace_damping_nms,
                       nullspace_projection)
        # randomness: the explicit seed if given, else the scenario's seeded generator
        ctx_rng = context.rng
        if seed is None and ctx_rng is None:
            # an unseeded draw would make the teacher, the ELM weights and so the stability check
            # differ from run to run
            raise InvalidGains("duan_unified draws random numbers (teacher noise, ELM weights): give "
                               "controller.params.seed or a seeded ControllerContext.rng")
        rng = np.random.default_rng(seed) if seed is not None or ctx_rng is None else ctx_rng
        teacher_rng, motion_rng = rng.spawn(2)

        # 1. demonstrations
        self.demonstrations = build_demonstrations(demonstration, teacher_rng)
        if not 0 <= impedance_demo < len(self.demonstrations):
            raise InvalidGains(f"controller.params.impedance_demo: expected 0..{len(self.demonstrations) - 1}, "
                               f"got {impedance_demo}")
        # 2. impedance profile (eqs. (12)–(20), (25)) and its stability check (refuse / clamp before execution)
        d_imp = self.demonstrations[impedance_demo]
        self.profile = learn_impedance_profile(
            d_imp.t - d_imp.t[0], d_imp.force, window_s=window_s, k_min=stiffness_min_npm,
            k_max=stiffness_max_npm, lam_min=lambda_min_n2, lam_max=lambda_max_n2, gamma=gamma,
            inertia=inertia_kg, alpha=alpha_per_s, on_unstable=on_unstable)
        # 3. motion (OS-ELM, chunk by chunk, in demonstration order)
        self.motion = learn_motion_model(
            [(d.position, d.velocity) for d in self.demonstrations], motion_rng, n_hidden=hidden_nodes,
            chunk_size=chunk_size, ridge=ridge, weight_scale=weight_scale, input_scale=input_scale_m,
            stabilization=stabilization)
        self.M = self.profile.inertia
        self.inertia_term = inertia_term
        # 5. robot side
        granted = context.granted_model()
        self.model = granted.model
        self.data = granted.create_data()
        self.fid = granted.frame_id(context.tool_frame)
        self.nv = context.nv
        self.dn = float(nullspace_damping_nms)
        self.dynamic_null = nullspace_projection == "dynamic"
        pin.forwardKinematics(self.model, self.data, np.asarray(context.q0, dtype=float))
        x0 = pin.updateFramePlacement(self.model, self.data, self.fid).translation.copy()
        self.start_position = x0 if start == "current" else self.demonstrations[0].position[0].copy()
        self.dt = float(context.control_dt_s)
        n = int(context.n_steps)
        with np.errstate(over="ignore", invalid="ignore"):
            xd = rollout(self.motion.field, self.start_position, self.dt, n + 1)
            vd = self.motion.field(xd)
        self.diverged_at, self.divergence_message = _path_divergence(
            xd, vd, [d.position for d in self.demonstrations], self.start_position, self.dt
        )
        xd, vd = np.nan_to_num(xd), np.nan_to_num(vd)
        ad = np.zeros_like(vd)
        ad[:-1] = np.diff(vd, axis=0) / self.dt            # ẍ_d = ḟ(x_d) along the path
        self.desired_position, self.desired_velocity, self.desired_acceleration = xd, vd, ad
        self._info: dict = {}

    @classmethod
    def check_params(cls, context: ControllerContext, **params) -> None:
        """The options and the demonstration's keys, without generating demonstrations or learning
        (the stability check of the learned profile runs when the controller is built)."""
        bound = inspect.signature(cls.__init__).bind(None, context, **params)
        bound.apply_defaults()
        a = bound.arguments
        _check_options(context, a["stabilization"], a["on_unstable"], a["inertia_term"], a["start"],
                       a["nullspace_damping_nms"], a["nullspace_projection"])
        check_demonstration_spec(a["demonstration"])

    def _index(self, t: float) -> int:
        return min(max(int(round(t / self.dt)), 0), len(self.desired_position) - 1)

    def step(self, t, q, v, setpoint, wrench):
        model, data, fid = self.model, self.data, self.fid
        k = self._index(t)
        if self.diverged_at is not None and k >= self.diverged_at:
            raise SimulationDiverged(self.divergence_message, time=t)
        xd, vd, ad = self.desired_position[k], self.desired_velocity[k], self.desired_acceleration[k]
        K, B, gmax = self.profile.at(t)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        x = data.oMf[fid].translation
        J = pin.getFrameJacobian(model, data, fid, _LWA)[:3]
        xdot = J @ v
        F = B @ (vd - xdot) + K @ (xd - x)                 # Duan eq. (4) without the −Mẍ term
        if self.inertia_term == "feedforward":
            F += self.M @ ad
        tau = pin.computeGeneralizedGravity(model, data, q) + J.T @ F   # Duan eq. (29)
        Mq = pin.crba(model, data, q)                                    # upper triangle filled
        Mq = np.triu(Mq) + np.triu(Mq, 1).T
        Minv_Jt = np.linalg.solve(Mq, J.T)
        Lam = np.linalg.inv(J @ Minv_Jt)                                 # Λ(q) = (J M⁻¹ Jᵀ)⁻¹
        if self.dn > 0 and self.nv > 3:
            tau += nullspace_torque(J, -self.dn * v, Minv_Jt, Lam) if self.dynamic_null else \
                nullspace_torque(J, -self.dn * v)
        info = self._info
        info["desired_position"] = xd
        info["desired_velocity"] = vd
        info["position_error"] = xd - x
        info["force_command"] = F
        info["stiffness"] = K
        info["damping"] = B
        info["gamma_max_eig"] = gmax
        info["gamma_eigenvalues"] = self.profile.gamma_eigenvalues_at(t)
        info["task_inertia"] = Lam
        return Command(tau, info)

    def trial_parameters(self) -> dict:
        p, m = self.profile, self.motion
        k_eig = np.linalg.eigvalsh(p.stiffness)
        return {
            "alpha_per_s": p.alpha, "gamma_max_eig_max": float(p.report.gamma_max_eig.max()),
            "stable": p.report.passed, "n_clamped": p.n_clamped,
            "stiffness_min_npm": float(k_eig.min()), "stiffness_max_npm": float(k_eig.max()),
            "target_m": m.target.tolist(), "stabilization": m.stabilization,
            **{f"motion_{key}": val for key, val in m.stats.items()},
            "n_demonstrations": len(self.demonstrations),
        }


from ..registry import register  # noqa: E402

register("controller", "duan_unified")(DuanUnified)
