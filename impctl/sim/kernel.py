"""The optional compiled closed-loop kernel (issue #17), chosen by :meth:`Simulator.run`.

The package ``impctl-kernel`` (``kernel/`` in the repository, built by ``make`` with
scikit-build-core and nanobind against the installed ``pin`` wheel's own libpinocchio) provides
the module ``_impctl_kernel``: a whole trial of the rigid plant (semi-implicit Euler, Pinocchio's
articulated-body algorithm with the contact force at the tool), or RK4, a Kelvin–Voigt plane or free
space, the F/T sensor's noise and first-order low-pass, torque limits, the divergence bound and
the built-in Cartesian impedance controller, in C++. Nothing above ``sim/`` knows whether it is
there: :meth:`Simulator.run` asks :func:`plan` whether the trial is one the kernel covers and
otherwise runs its Python loop. A controller takes part only through its documented
:meth:`~impctl.controllers.base.Controller.compiled_form` (None for every Python-only
controller), never by the simulator reading its state.

Covered (everything else, and every trial when the module is missing or ``IMPCTL_KERNEL=0`` is
set, runs the pure-Python path, which is the reference): a rigid :class:`~impctl.sim.plant.Plant`
without friction or joint damping, ``semi_implicit_euler`` or ``rk4``, an ideal actuator, no sensing
delay, exact joint sensors, :class:`~impctl.sim.contact.FreeSpace` or
:class:`~impctl.sim.contact.SpringDamperPlane`, nq = nv = 6, and a controller whose
``compiled_form()`` is the Cartesian impedance law. The kernel agrees with the Python path to
≤ 1e-12 (tests/test_kernel.py): the Pinocchio calls are the same compiled instantiations, only the
rounding of the small dense products differs (Eigen against BLAS/LAPACK).
"""

from __future__ import annotations

import importlib.util
import os
from typing import Any

import numpy as np

ENV_VAR = "IMPCTL_KERNEL"  # "0" / "off": always the Python path
MODULE = "_impctl_kernel"

_module: Any = None
_import_error: str | None = None


def _load() -> Any:
    global _module, _import_error
    if _module is None and _import_error is None:
        try:
            import _impctl_kernel  # type: ignore[import-not-found]

            _module = _impctl_kernel
        except ImportError as exc:  # not built, or built against another libpinocchio
            _import_error = str(exc)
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
    return (f"installed ({label}): rigid plant + plane contact + F/T sensor + Cartesian impedance trials run "
            "compiled, everything else in Python")


def available() -> bool:
    """True when the compiled module imports (it is then loaded)."""
    return _load() is not None


def covers(sim, controller) -> bool:
    """Whether the kernel covers a trial of ``sim`` with ``controller`` (the rules of the module
    docstring; whether the module is installed is not asked)."""
    from .contact import FreeSpace, SpringDamperPlane
    from .plant import Plant

    plant, env = sim.plant, sim.environment
    if type(plant) is not Plant or plant.has_dissipation or plant.nq != 6 or plant.nv != 6:
        return False
    if sim.integrator not in ("semi_implicit_euler", "rk4") or not sim.actuator.ideal or sim._sense_line.delay:
        return False
    if not sim.joint_sensor.exact or type(env) not in (FreeSpace, SpringDamperPlane):
        return False
    form = controller.compiled_form() if hasattr(controller, "compiled_form") else None
    return form is not None and form.get("kind") == "cartesian_impedance"


def plan(sim, controller) -> dict | None:
    """The kernel's arguments for this trial (after ``sim``'s reset and the controller's), or None
    when the kernel is absent, switched off, or does not cover the trial (:func:`covers`)."""
    if not enabled() or _load() is None or not covers(sim, controller):
        return None
    sensor = sim.force_sensor
    return {"plant": sim.plant, "env": sim.environment, "form": controller.compiled_form(),
            "noise": sensor._noise, "alpha": float(sensor.filter.alpha)}


def run_trial(p: dict, sim, q0: np.ndarray, v0: np.ndarray, n_steps: int, pd, vd, ad, logs: dict) -> tuple[int, bool]:
    """Run the trial planned by :func:`plan` into the preallocated ``logs`` (q, v, tau, wm, wt, pos,
    rot, pose_error: (n_steps, …) C-contiguous float arrays). Returns (steps completed, ok)."""
    k = _module
    plant, env, form = p["plant"], p["env"], p["form"]
    plane = type(env).__name__ == "SpringDamperPlane"
    limits = plant.torque_limit if plant.torque_limit is not None else np.zeros(0)
    cplant = k.Plant(
        plant.model, plant.frame_id, np.ascontiguousarray(limits, dtype=float), 1 if plane else 0,
        np.ascontiguousarray(env.normal if plane else np.zeros(3), dtype=float),
        float(env._offset) if plane else 0.0, float(env.stiffness) if plane else 0.0,
        float(env.damping) if plane else 0.0,
    )
    none = k.Friction(0, 0.0, *([np.zeros(0)] * 4), False)
    cctrl = k.CartesianImpedance(
        form["model"], int(form["frame_id"]), np.ascontiguousarray(form["G"], dtype=float),
        np.ascontiguousarray(form["R_dT"], dtype=float), float(form["lam2"]), bool(form["force_feedback"]),
        np.arange(6, dtype=float), np.zeros(0), 0.0, 0.0, none,
    )
    noise = p["noise"]
    noise = np.zeros(0) if noise is None else np.ascontiguousarray(noise[:n_steps], dtype=float)
    filter_y = np.zeros(6)
    done, status = k.run_trial(
        cplant, cctrl, np.ascontiguousarray(q0, dtype=float), np.ascontiguousarray(v0, dtype=float), int(n_steps),
        int(sim.substeps), float(sim.physics_dt), sim.integrator == "rk4", noise, p["alpha"], pd, vd, ad,
        float(sim._bound2),
        logs["q"], logs["v"], logs["tau"], logs["wm"], logs["wt"], logs["pos"], logs["rot"], logs["pose_error"],
        filter_y,
    )
    q, v, pos, vel, rot, f = k.plant_state(cplant)
    sim._adopt_kernel_state(q, v, pos, vel, rot.reshape(3, 3), f, logs["tau"][done - 1].copy(), done, filter_y)
    return done, status == 0


# --- the stateful stepper: one control period per call (the step API and the Gymnasium environment) ---
# The module's Stepper (kernel/src/stepper.cpp) advances the compiled plant by one control period,
# reading and writing the simulator's own state arrays in place. Simulator.reset installs it as the
# per-period advance when :func:`covers_plant` admits the plant (Python controllers then run on the
# compiled plant through the unchanged step API and Simulator.run); ImpedanceEnv runs its whole step
# through it (:func:`env_stepper`) when the scenario's controller has a compiled form.


def covers_plant(sim) -> bool:
    """Whether the compiled plant covers ``sim``'s per-period advance: a rigid :class:`~impctl.sim.plant.Plant`
    without friction or joint damping, nq = nv, ``semi_implicit_euler`` or ``rk4``, an ideal actuator and
    :class:`~impctl.sim.contact.FreeSpace` or :class:`~impctl.sim.contact.SpringDamperPlane` (the sensors,
    sensing delay, limits and divergence bound stay in Python; whether the module is installed is not asked)."""
    from .contact import FreeSpace, SpringDamperPlane
    from .plant import Plant

    plant = sim.plant
    if type(plant) is not Plant or plant.has_dissipation or plant.nq != plant.nv:
        return False
    return (sim.integrator in ("semi_implicit_euler", "rk4") and sim.actuator.ideal
            and type(sim.environment) in (FreeSpace, SpringDamperPlane))


def _compiled_plant(sim) -> Any:
    """The module's Plant for ``sim``'s plant and environment (after the environment's reset: its stiffness
    scale is in force)."""
    plant, env = sim.plant, sim.environment
    plane = type(env).__name__ == "SpringDamperPlane"
    limits = plant.torque_limit if plant.torque_limit is not None else np.zeros(0)
    return _module.Plant(
        plant.model, plant.frame_id, np.ascontiguousarray(limits, dtype=float), 1 if plane else 0,
        np.ascontiguousarray(env.normal if plane else np.zeros(3), dtype=float),
        float(env._offset) if plane else 0.0, float(env.stiffness) if plane else 0.0,
        float(env.damping) if plane else 0.0,
    )


def _bind_state(sim, stepper) -> np.ndarray:
    """Give ``sim`` state arrays of its own that ``stepper`` writes in place (the current values); returns q."""
    q, v = np.array(sim._q, dtype=float), np.array(sim._v, dtype=float)
    pos, vel = np.array(sim._pos, dtype=float), np.array(sim._vel, dtype=float)
    rot = np.array(sim._rot, dtype=float, order="C")
    tau = np.zeros(sim.plant.nv)
    stepper.bind(q, v, pos, vel, rot, sim._force_true, tau)  # the contact force: the simulator's own buffer
    sim._q, sim._v, sim._pos, sim._vel, sim._rot = q, v, pos, vel, rot
    sim._stepper_tau = tau
    return q


def plant_stepper(sim):
    """The per-period advance on the compiled plant for the trial ``sim`` has just started (from
    ``Simulator._start``), or None (module absent, switched off, or :func:`covers_plant` says no).
    The simulator's state arrays become the stepper's (``sim._compiled_stepper``)."""
    sim._compiled_stepper = None
    if not enabled() or not covers_plant(sim) or _load() is None:
        return None
    stepper = _module.Stepper(_compiled_plant(sim), int(sim.substeps), float(sim.physics_dt),
                              sim.integrator == "rk4", float(sim._bound2))
    state = [_bind_state(sim, stepper)]
    step_torque = stepper.step_torque

    def advance(tau: np.ndarray) -> None:
        if sim._q is not state[0]:  # the state was replaced (a compiled whole trial adopted its end state)
            state[0] = _bind_state(sim, stepper)
        step_torque(tau)
        sim._tau_applied = tau

    sim._compiled_stepper = stepper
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
    gains = spec.get("_gains")
    if gains is None or spec.get("_controller") is not controller:
        none = _module.Friction(0, 0.0, *([np.zeros(0)] * 4), False)
        cctrl = _module.CartesianImpedance(
            form["model"], int(form["frame_id"]), np.ascontiguousarray(form["G"], dtype=float),
            np.ascontiguousarray(form["R_dT"], dtype=float), float(form["lam2"]), bool(form["force_feedback"]),
            np.arange(6, dtype=float), np.zeros(0), 0.0, 0.0, none,
        )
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
    sim._tau = sim._tau_applied = sim._stepper_tau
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
