"""The optional compiled closed-loop kernel (issue #17), chosen by :meth:`Simulator.run`.

The package ``impctl-kernel`` (``kernel/`` in the repository, built by ``make`` with
scikit-build-core and nanobind against the installed ``pin`` wheel's own libpinocchio) provides
the module ``_impctl_kernel``: whole trials of :meth:`Simulator.run` in C++ (kernel/src/: plant,
controllers, the trial loop, each its own translation unit). Nothing above ``sim/`` knows whether it
is there: :meth:`Simulator.run` asks :func:`plan` whether the trial is one the kernel covers and
otherwise runs its Python loop. A controller takes part only through its documented
:meth:`~impctl.controllers.base.Controller.compiled_form` (None for every Python-only controller),
never by the simulator reading its state.

Covered (:func:`uncovered` names the first rule a trial breaks; everything else, and every trial
when the module is missing or ``IMPCTL_KERNEL=0`` is set, runs the pure-Python path, which is the
reference):

- the plant: a rigid :class:`~impctl.sim.plant.Plant` of any size (nq, nv), with Pinocchio's
  articulated-body forward dynamics and the contact force at the tool frame; joint friction
  :class:`~impctl.friction.ViscousCoulomb` or :class:`~impctl.friction.Exponential` (its own
  ``smoothing_velocity``, offset, ``literal_eq25``) or none, URDF joint damping, both
  ``friction_integration`` variants (implicit: the model copy whose armature carries h·D, as
  :meth:`~impctl.sim.plant.Plant.velocity_update`), torque limits;
- ``semi_implicit_euler`` or ``rk4`` (friction explicit in the stages), physics sub-steps;
- the actuation path: an actuation delay and the first-order actuator lag
  (:class:`~impctl.sim.actuators.Actuator`, ``tau_applied`` logged);
- :class:`~impctl.sim.contact.FreeSpace` or :class:`~impctl.sim.contact.SpringDamperPlane`;
- the F/T sensor's noise (drawn in numpy from the trial's generator, so the random stream is
  unchanged) and low-pass; exact joint sensors, no sensing delay;
- the controllers whose ``compiled_form()`` is one of :data:`KINDS`: the Cartesian impedance law
  (any task axes, the null-space posture term of a redundant arm, the friction estimate), the joint
  impedance and the gravity-compensated PD (the friction estimate, the learned feed-forward torque).

The kernel agrees with the Python path to ≤ 1e-12 (tests/test_kernel.py): the Pinocchio calls are the
same compiled functions of libpinocchio, the friction uses numpy's own float64 tanh/exp loops (bit for
bit, ``_numpy_math``), and only the rounding of the small dense products differs (Eigen against
BLAS/LAPACK). One difference on purpose: where J Jᵀ + λ²I is not positive definite in floating point
(λ = 0 at a singular pose), Python's least squares and the kernel's LDLᵀ solve differ.
"""

from __future__ import annotations

import importlib.util
import os
from typing import Any

import numpy as np

ENV_VAR = "IMPCTL_KERNEL"  # "0" / "off": always the Python path
MODULE = "_impctl_kernel"
#: the ``compiled_form()["kind"]`` values the kernel runs
KINDS = ("cartesian_impedance", "joint_impedance", "pd_gravity")

_module: Any = None
_import_error: str | None = None
_numpy_math = False  # numpy's float64 tanh/exp loops installed in the kernel (friction)


def _load() -> Any:
    global _module, _import_error, _numpy_math
    if _module is None and _import_error is None:
        try:
            import _impctl_kernel  # type: ignore[import-not-found]

            _numpy_math = bool(_impctl_kernel.install_numpy_math(np.tanh, np.exp))
            _module = _impctl_kernel
        except (ImportError, AttributeError) as exc:  # not built, built against another libpinocchio, or older
            _module, _import_error = None, str(exc)
    return _module


def enabled() -> bool:
    """False when the environment variable ``IMPCTL_KERNEL`` is 0/off/false/no."""
    return os.environ.get(ENV_VAR, "1").strip().lower() not in ("0", "off", "false", "no")


def describe() -> str:
    """One line for ``impctl list``: whether the compiled kernel is installed and used (without
    importing it: ``impctl list`` stays fast)."""
    if importlib.util.find_spec(MODULE) is None:
        return "not installed: pure-Python loop (make builds it: pip install --no-build-isolation ./kernel)"
    try:
        from importlib.metadata import version

        label = f"impctl-kernel {version('impctl-kernel')}"
    except Exception:  # a build tree on the path rather than an installed distribution
        label = MODULE
    if not enabled():
        return f"installed ({label}), switched off by {ENV_VAR}: pure-Python loop"
    return (f"installed ({label}): rigid-plant trials (friction, joint damping, actuator delay/lag, free space or "
            "a Kelvin-Voigt plane, F/T sensor) with the Cartesian/joint impedance or PD controller run compiled, "
            "everything else in Python")


def available() -> bool:
    """True when the compiled module imports (it is then loaded)."""
    return _load() is not None


def _friction_args(model) -> tuple | None:
    """The kernel's (kind, 1/v_s, four parameter arrays, flag) of a friction model it evaluates exactly as
    impctl.friction does (None: not one of them). No friction and :class:`~impctl.friction.NoFriction`
    are kind 0; the derived constants are computed as the models' ``__post_init__`` computes them."""
    from ..friction import Exponential, NoFriction, ViscousCoulomb

    empty = np.zeros(0)
    if model is None or type(model) is NoFriction:
        return (0, 0.0, empty, empty, empty, empty, False)
    c = np.ascontiguousarray
    if type(model) is ViscousCoulomb:
        has_offset = model.offset is not None and bool(np.any(model.offset != 0.0))
        return (1, 1.0 / model.smoothing_velocity, c(model.viscous, dtype=float), c(model.coulomb, dtype=float),
                c(model.offset, dtype=float) if has_offset else empty, empty, False)
    if type(model) is Exponential:
        return (2, 1.0 / model.smoothing_velocity, c(model.eta1, dtype=float), c(model.eta3, dtype=float),
                c(model.eta2 - model.eta3, dtype=float), c(-model.eta4, dtype=float), bool(model.literal_eq25))
    return None


def _plant_uncovered(sim) -> str | None:
    """Why the compiled plant cannot stand in for ``sim``'s plant and integrator (the rules the whole
    trial and the per-period stepper share), or None."""
    from .plant import Plant

    plant = sim.plant
    if type(plant) is not Plant:
        return f"the plant is a {type(plant).__name__} (the kernel has the rigid Plant only)"
    if _friction_args(plant.friction) is None:
        return f"the plant's friction model {type(plant.friction).__name__} has no compiled form"
    if sim.integrator not in ("semi_implicit_euler", "rk4"):
        return f"integrator {sim.integrator!r}"
    return None


def _environment_covered(env) -> bool:
    """Free space or a Kelvin–Voigt plane: the environments the compiled plant has."""
    from .contact import FreeSpace, SpringDamperPlane

    return type(env) in (FreeSpace, SpringDamperPlane)


def uncovered(sim, controller) -> str | None:
    """Why the kernel does not cover a trial of ``sim`` with ``controller`` (the rules of the module
    docstring), or None when it does; whether the module is installed is not asked."""
    plant, env = sim.plant, sim.environment
    reason = _plant_uncovered(sim)
    if reason is not None:
        return reason
    if sim._sense_line.delay:
        return "a sensing delay"
    if not sim.joint_sensor.exact:
        return "noisy or filtered joint sensors"
    if not _environment_covered(env):
        return f"the environment is a {type(env).__name__} (the kernel has free space and SpringDamperPlane)"
    form = controller.compiled_form() if hasattr(controller, "compiled_form") else None
    if form is None or form.get("kind") not in KINDS:
        return f"the controller {type(controller).__name__} has no compiled_form"
    if _friction_args(form.get("friction")) is None:
        return f"the controller's friction estimate {type(form['friction']).__name__} has no compiled form"
    if form["kind"] != "cartesian_impedance" and plant.nq != plant.nv:
        return "a joint-space controller needs nq = nv"
    if form["kind"] == "cartesian_impedance" and len(form["rows"]) < plant.nv and plant.nq != plant.nv:
        return "the null-space posture term needs nq = nv"
    return None


def covers(sim, controller) -> bool:
    """Whether the kernel covers a trial of ``sim`` with ``controller`` (:func:`uncovered` is None)."""
    return uncovered(sim, controller) is None


def plan(sim, controller) -> dict | None:
    """The kernel's arguments for this trial (after ``sim``'s reset and the controller's), or None
    when the kernel is absent, switched off, or does not cover the trial (:func:`covers`)."""
    if not enabled() or _load() is None or not covers(sim, controller):
        return None
    form = controller.compiled_form()
    if (sim.plant.friction is not None or form.get("friction") is not None) and not _numpy_math:
        return None  # numpy's tanh/exp loops were not found: the friction would not be bit-identical
    sensor = sim.force_sensor
    return {"plant": sim.plant, "env": sim.environment, "form": form,
            "noise": sensor._noise, "alpha": float(sensor.filter.alpha)}


def _compiled_friction(k: Any, model) -> Any:
    args = _friction_args(model)
    if args is None:
        raise ValueError(f"friction model {type(model).__name__} has no compiled form")
    return k.Friction(*args)


def _controller(k: Any, form: dict, nq: int, nv: int) -> Any:
    c = np.ascontiguousarray
    kind = form["kind"]
    friction = _compiled_friction(k, form.get("friction"))
    if kind == "cartesian_impedance":
        return k.CartesianImpedance(
            form["model"], int(form["frame_id"]), c(form["G"], dtype=float), c(form["R_dT"], dtype=float),
            float(form["lam2"]), bool(form["force_feedback"]), c(form["rows"], dtype=float),
            c(form["posture"], dtype=float), float(form["kn"]), float(form["dn"]), friction,
        )
    if kind == "joint_impedance":
        return k.JointImpedance(
            form["model"], int(form["frame_id"]), c(form["Md_inv"], dtype=float), c(form["Md_inv_Dd"], dtype=float),
            c(form["Md_inv_Kd"], dtype=float), bool(form["force_feedback"]), friction,
        )
    return k.GravityPD(form["model"], nq, nv, c(form["kp"], dtype=float), c(form["kd"], dtype=float))


def run_trial(p: dict, sim, q0: np.ndarray, v0: np.ndarray, n_steps: int, pd, vd, ad, logs: dict) -> tuple[int, bool]:
    """Run the trial planned by :func:`plan` into the preallocated ``logs`` (q, v, tau, wm, wt, pos,
    rot: (n_steps, …) C-contiguous float arrays); adds ``logs["info"]``, the per-step info arrays by
    name (the controller's ``pose_error`` (n_steps, 6) or ``joint_error`` (n_steps, nv), and
    ``tau_applied`` with a non-ideal actuator). Returns (steps completed, ok)."""
    k = _module
    plant, form = p["plant"], p["form"]
    c = np.ascontiguousarray
    cplant = _compiled_plant(sim)
    cctrl = _controller(k, form, plant.nq, plant.nv)
    joint = form["kind"] != "cartesian_impedance"
    info = np.empty((n_steps, plant.nv if joint else 6))
    # the learned feed-forward torque the controller adds at each step's time (its own function of t)
    ff = form.get("feedforward")
    times = (np.arange(n_steps) * sim.control_dt).tolist()  # the simulator's sample times
    feedforward = np.zeros(0) if ff is None else c(np.array([ff(t) for t in times], dtype=float))
    act = sim.actuator
    decay = float(act._decay) if act.has_lag else 1.0
    tau_applied = np.empty((n_steps, plant.nv)) if not act.ideal else np.zeros(0)
    noise = p["noise"]
    noise = np.zeros(0) if noise is None else c(noise[:n_steps], dtype=float)
    filter_y = np.zeros(6)
    done, status = k.run_trial(
        cplant, cctrl, c(q0, dtype=float), c(v0, dtype=float), int(n_steps), int(sim.substeps),
        float(sim.physics_dt), sim.integrator == "rk4", noise, p["alpha"], int(act.delay_steps), act.has_lag, decay,
        feedforward, pd, vd, ad, float(sim._bound2),
        logs["q"], logs["v"], logs["tau"], logs["wm"], logs["wt"], logs["pos"], logs["rot"], info, tau_applied,
        filter_y,
    )
    logs["info"] = {"joint_error" if joint else "pose_error": info}
    if not act.ideal:
        logs["info"]["tau_applied"] = tau_applied
    q, v, pos, vel, rot, f = k.plant_state(cplant)
    sim._adopt_kernel_state(q, v, pos, vel, rot.reshape(3, 3), f, logs["tau"][done - 1].copy(), done, filter_y)
    if not act.ideal:
        # what reached the joints over the last period (the actuator's delay line and lag state are not
        # handed back: run() ends the trial, the next one resets them)
        sim._tau_applied = tau_applied[done - 1].copy()
    return done, status == 0


# --- the stateful stepper: one control period per call (the step API and the Gymnasium environment) ---
# The module's Stepper (kernel/src/stepper.cpp) advances the compiled plant by one control period,
# reading and writing the simulator's own state arrays in place. Simulator.reset installs it as the
# per-period advance when :func:`covers_plant` admits the plant (Python controllers then run on the
# compiled plant through the unchanged step API and Simulator.run); ImpedanceEnv runs its whole step
# through it (:func:`env_stepper`) when the scenario's controller has a compiled form.


def covers_plant(sim) -> bool:
    """Whether the compiled plant covers ``sim``'s per-period advance: a rigid :class:`~impctl.sim.plant.Plant`
    (joint friction the kernel evaluates (:func:`uncovered`'s rule), URDF joint damping, either
    ``friction_integration``), nq = nv, ``semi_implicit_euler`` or ``rk4``, an ideal actuator and
    :class:`~impctl.sim.contact.FreeSpace` or :class:`~impctl.sim.contact.SpringDamperPlane` (the sensors,
    sensing delay, limits and divergence bound stay in Python; whether the module is installed is not asked)."""
    if _plant_uncovered(sim) is not None or sim.plant.nq != sim.plant.nv:
        return False
    return sim.actuator.ideal and _environment_covered(sim.environment)


def _compiled_plant(sim) -> Any:
    """The module's Plant for ``sim``'s plant and environment (after the environment's reset: its stiffness
    scale is in force), with the plant's friction and joint damping."""
    plant, env = sim.plant, sim.environment
    c = np.ascontiguousarray
    plane = type(env).__name__ == "SpringDamperPlane"
    limits = plant.torque_limit if plant.torque_limit is not None else np.zeros(0)
    cplant = _module.Plant(
        plant.model, plant.frame_id, c(limits, dtype=float), 1 if plane else 0,
        c(env.normal if plane else np.zeros(3), dtype=float),
        float(env._offset) if plane else 0.0, float(env.stiffness) if plane else 0.0,
        float(env.damping) if plane else 0.0,
    )
    cplant.set_dissipation(_compiled_friction(_module, plant.friction), c(plant.joint_damping, dtype=float),
                           plant.friction_integration == "implicit")
    return cplant


def plant_stepper(sim):
    """The per-period advance on the compiled plant for the trial ``sim`` has just started (from
    ``Simulator._start``), or None (module absent, switched off, or :func:`covers_plant` says no).

    The stepper reads and writes state arrays of its own (``sim._compiled_state``: q, v, tool position,
    velocity, rotation, the applied torque) and the simulator's contact-force buffer in place; after
    each period the simulator gets NEW q and v arrays, as from the Python plant (``Simulator.run`` lends
    them to the controller: one that keeps them keeps that step's values). Tool position, velocity and
    rotation, which nothing outside the simulator sees, are the stepper's arrays themselves."""
    sim._compiled_stepper = sim._compiled_state = None
    if not enabled() or not covers_plant(sim) or _load() is None:
        return None
    if sim.plant.friction is not None and not _numpy_math:
        return None  # numpy's tanh/exp loops were not found: the friction would not be bit-identical
    stepper = _module.Stepper(_compiled_plant(sim), int(sim.substeps), float(sim.physics_dt),
                              sim.integrator == "rk4", float(sim._bound2))
    q, v = np.array(sim._q, dtype=float), np.array(sim._v, dtype=float)
    pos, vel = np.array(sim._pos, dtype=float), np.array(sim._vel, dtype=float)
    rot = np.array(sim._rot, dtype=float, order="C")
    tau = np.zeros(sim.plant.nv)
    stepper.bind(q, v, pos, vel, rot, sim._force_true, tau)  # the contact force: the simulator's own buffer
    sim._pos, sim._vel, sim._rot = pos, vel, rot
    sim._compiled_stepper, sim._compiled_state = stepper, (q, v, tau)
    step_torque = stepper.step_torque
    given = [sim._q, sim._v]  # the arrays the simulator holds now (the stepper's state is a copy of them)

    def advance(tau_limited: np.ndarray) -> None:
        if sim._q is not given[0] or sim._v is not given[1]:
            # the state was replaced (a compiled whole trial adopted its end state, or the environment's
            # compiled step ran): the stepper continues from the simulator's
            q[:], v[:] = sim._q, sim._v
            pos[:], vel[:], rot[:] = sim._pos, sim._vel, sim._rot
            sim._pos, sim._vel, sim._rot = pos, vel, rot
        step_torque(tau_limited)
        given[0] = sim._q = q.copy()
        given[1] = sim._v = v.copy()
        sim._tau_applied = tau_limited

    return advance


def env_stepper(sim, controller, spec: dict, wrench0: np.ndarray):
    """The Gymnasium environment's compiled step for the episode ``sim`` has just started (after
    ``sim.reset`` and ``controller.reset``), or None: ``step(action, out) → (code, reward, ‖e‖ m, f N,
    f − f_d N)`` (see kernel/src/stepper.cpp; code 0 ok, bit 1 clipped, bit 2 diverged, −1 a refused
    action, −4 the F/T sensor needs its next noise block (:func:`env_next_noise_block`), −5 the episode
    has ended). ``spec`` is the environment's layout (ImpedanceEnv builds it); the compiled controller
    and its variable gains are kept in it across episodes, as the Python controller keeps its gains."""
    stepper = getattr(sim, "_compiled_stepper", None)
    if stepper is None or not covers(sim, controller):
        return None
    form = controller.compiled_form()
    if form.get("inertia_diag") is None:  # set_impedance's closed form needs a diagonal target inertia
        return None
    if form["kind"] != "cartesian_impedance" or len(form["rows"]) != 6:
        return None  # the environment's compiled step: the Cartesian impedance over all six task axes
    if form.get("friction") is not None and not _numpy_math:
        return None
    gains = spec.get("_gains")
    if gains is None or spec.get("_controller") is not controller:
        # K1's compiled controller (any arm, the null-space posture term, the friction estimate)
        cctrl = _controller(_module, form, sim.plant.nq, sim.plant.nv)
        gains = _module.VariableGains(cctrl, np.ascontiguousarray(form["inertia_diag"], dtype=float),
                                      np.ascontiguousarray(spec["k0"], dtype=float),
                                      np.ascontiguousarray(spec["xi0"], dtype=float))
        spec["_gains"], spec["_controller"] = gains, controller
    else:
        gains.hold(spec["k0"], spec["xi0"])  # the scenario's impedance again (as ImpedanceEnv.reset does)
    stepper.configure_env(
        gains, spec["kin_model"], int(spec["kin_frame"]), spec["pd"], spec["vd"], spec["ad"], spec["low"],
        spec["high"], np.ascontiguousarray(spec["xi0"], dtype=float), bool(spec["variable_damping"]),
        bool(spec["refuse"]), np.asarray(spec["offset_coords"], dtype=float),
        np.asarray(spec["obs_layout"], dtype=float),
        bool(spec["reward_force"]), bool(spec["has_force"]), float(spec["scale"]),
        np.ascontiguousarray(spec["axis"], dtype=float), float(spec["target"]), float(spec["divergence_reward"]),
        float(sim.control_dt), int(spec["horizon"]), bool(sim._free),
    )
    sensor = sim.force_sensor
    exact = bool(sim._wrench_exact)
    if not exact and sensor.filter.alpha < 1.0 and not sensor.filter._primed:
        return None  # the reset's measurement primes the low-pass; anything else is not this path's
    noise = sensor._noise if (not exact and sensor._noise is not None) else np.zeros((0, 6))
    stepper.begin_episode(np.ascontiguousarray(wrench0, dtype=float), exact, noise, int(sensor._n_block),
                          int(sensor._k), sensor.filter.y, float(sensor.filter.alpha), sim, sensor)
    q, v, tau = sim._compiled_state
    q[:], v[:] = sim._q, sim._v
    # the environment's step writes the state in place (its observation is a new array of its own)
    sim._q, sim._v, sim._tau = q, v, tau
    sim._tau_applied = tau
    return stepper.step_controller


def env_next_noise_block(sim) -> None:
    """The F/T sensor's next noise block, drawn by the sensor from its generator as its own measure()
    would (return code −4 of the environment's compiled step), handed to the stepper."""
    sensor = sim.force_sensor
    sensor._draw()
    sensor._k = 0
    sim._compiled_stepper.set_noise_block(sensor._noise if sensor._noise is not None else np.zeros((0, 6)), 0)


def env_diverged(sim) -> tuple[str, str]:
    """End the trial after a diverged compiled step as Simulator.step does (raises under
    ``divergence="raise"``); returns (status, message)."""
    sim._diverge()
    return sim._status, sim._message
