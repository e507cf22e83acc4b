"""The closed-loop simulator: a step API (``reset``/``step``), rates, and the divergence policy.

The core is the step API that a caller outside impctl uses (an external policy, an RL
library, a hardware-in-the-loop bridge)::

    sim = Simulator(plant, environment, physics_dt_s=1e-3, control_dt_s=1e-3)
    obs = sim.reset(q0, seed=0)                # Observation at t = 0
    while obs.status == "ok" and obs.t < 1.0:
        tau = my_policy(obs.q, obs.v, obs.wrench)
        obs = sim.step(tau)                    # one control period later

:meth:`Simulator.run` is a loop over the same two calls with a :class:`Controller` and a
reference, recording a :class:`Trajectory`.

``control_dt`` must be an integer multiple of ``physics_dt``: the controller's torque is
held (zero-order hold) over ``control_dt / physics_dt`` physics steps. The simulator
never sleeps. A non-finite or exploding state ends the trial with status ``"diverged"``
and keeps the samples recorded until then (raise instead with ``divergence="raise"``).
"""

from __future__ import annotations

from typing import Any, NamedTuple, cast

import numpy as np
import pinocchio as pin

from ..actuators import ActuatorMeasurement
from ..controllers.base import Controller
from ..exceptions import ImpctlError, SimulationDiverged
from ..logged import SENSOR_LOGGED, declarations
from ..trajectory import Trajectory
from . import kernel
from .actuators import Actuator, DelayLine
from .contact import ContactModel, FreeSpace
from .flexible import FlexibleJointPlant
from .integrators import INTEGRATORS, rk4
from .plant import Plant
from .sensors import ForceTorqueSensor, JointStateSensor

_integrate, _new_tuple, _asarray = pin.integrate, tuple.__new__, np.asarray


def check_timesteps(physics_dt: float, control_dt: float) -> int:
    """Number of physics steps per control step; ImpctlError naming both values otherwise."""
    if not physics_dt > 0 or not control_dt > 0:
        raise ImpctlError(f"time steps must be > 0 s, got physics_dt={physics_dt}, control_dt={control_dt}")
    ratio = control_dt / physics_dt
    n = int(round(ratio))
    if n < 1 or abs(ratio - n) > 1e-9 * max(1.0, ratio):
        raise ImpctlError(
            f"control_dt ({control_dt} s) must be an integer multiple of physics_dt ({physics_dt} s); "
            f"their ratio is {ratio:.6g}"
        )
    return n


class Observation(NamedTuple):
    """What the step API returns: the MEASURED state at one control instant.

    Fields: ``t`` time (s); ``q`` measured joint positions (rad), (nq,); ``v`` measured joint
    velocities (rad/s), (nv,); ``wrench`` measured tool wrench, world axes [f N; μ N·m], (6,);
    ``in_contact`` whether the environment touches the tool; ``status`` ``"ok"`` or
    ``"diverged"``; ``message`` the reason when not ok; ``actuators`` the motor-side sensors
    (:class:`~impctl.actuators.ActuatorMeasurement`) of a flexible-joint plant, else None.
    The arrays are the caller's to keep: later steps never change them, and editing them
    does not touch the simulation.
    """

    t: float
    q: np.ndarray
    v: np.ndarray
    wrench: np.ndarray
    in_contact: bool
    status: str
    message: str
    actuators: ActuatorMeasurement | None = None


class TrueState(NamedTuple):
    """The simulator's TRUE state at the current instant (for logging and evaluation, never
    for a controller): time (s), q (rad), v (rad/s), contact wrench [f N; μ N·m] (world axes),
    tool position (m) and rotation (tool → world), the environment's internal state, and the
    torque applied to the plant over the last control period (N·m, after limits, delay and lag,
    averaged over the physics sub-steps; zeros before any step)."""

    t: float
    q: np.ndarray
    v: np.ndarray
    wrench: np.ndarray
    tool_position_m: np.ndarray
    tool_rotation: np.ndarray
    env_state: np.ndarray
    applied_torque_nm: np.ndarray


class Simulator:
    """Steps the plant and an environment under commanded joint torques (or motor voltages).

    Args:
        plant: the true robot (:class:`Plant`), or a plant that integrates its own actuator
            state (:class:`~impctl.sim.flexible.FlexibleJointPlant`: ``advance`` replaces the
            integrator below, its command is the rotor torque or, with motors, the voltage).
        environment: a :class:`ContactModel` (default free space).
        physics_dt_s, control_dt_s: integration and control periods (s).
        integrator: ``"semi_implicit_euler"`` or ``"rk4"``.
        joint_sensor, force_sensor: measurement models (default: exact).
        velocity_bound_radps: ‖q̇‖ beyond this (or a non-finite state) counts as divergence (rad/s).
        divergence: ``"status"`` (end the trial, keep the data) or ``"raise"``.
        actuator: the actuation path (:class:`Actuator`: delay in control periods, first-order
            lag); default ideal (the command acts over the very control period it was computed in).
        sensing_delay_steps: measurements reach the caller this many control periods late
            (joint state, wrench and contact flag together; default 0).

    Step API: :meth:`reset` → :class:`Observation`, then :meth:`step` (one control period,
    torque held over the physics sub-steps) → :class:`Observation`. :meth:`true_state` gives
    the truth for logging. :meth:`run` records a whole trial with a :class:`Controller`.
    """

    def __init__(
        self,
        plant: Plant | FlexibleJointPlant,
        environment: ContactModel | None = None,
        *,
        physics_dt_s: float = 1e-3,
        control_dt_s: float = 1e-3,
        integrator: str = "semi_implicit_euler",
        joint_sensor: JointStateSensor | None = None,
        force_sensor: ForceTorqueSensor | None = None,
        velocity_bound_radps: float = 100.0,
        divergence: str = "status",
        actuator: Actuator | None = None,
        sensing_delay_steps: int = 0,
    ):
        if integrator not in INTEGRATORS:
            raise ImpctlError(f"unknown integrator {integrator!r}; accepted: {', '.join(INTEGRATORS)}")
        if divergence not in ("status", "raise"):
            raise ImpctlError(f"divergence policy must be 'status' or 'raise', got {divergence!r}")
        self.substeps = check_timesteps(physics_dt_s, control_dt_s)
        self.plant = plant
        self.environment = environment or FreeSpace()
        self.physics_dt = float(physics_dt_s)
        self.control_dt = float(control_dt_s)
        self.integrator = integrator
        self.joint_sensor = joint_sensor or JointStateSensor(plant.nq, plant.nv)
        self.force_sensor = force_sensor or ForceTorqueSensor(dt_s=control_dt_s)
        self.velocity_bound = float(velocity_bound_radps)
        self.divergence = divergence
        self.actuator = actuator or Actuator(plant.nv)
        if self.actuator.nv != plant.nv:
            raise ImpctlError(f"actuator for {self.actuator.nv} joints, plant has {plant.nv}")
        self._sense_line = DelayLine(sensing_delay_steps, "sensing delay (plant.sensing_delay_steps)")
        self._ready = False
        self._status, self._message = "ok", ""

    # --- the step API ----------------------------------------------------------------------------
    def reset(
        self,
        q0=None,
        v0=None,
        *,
        seed: int | None = None,
        rng: np.random.Generator | None = None,
        env_stiffness_scale: float = 1.0,
        horizon_steps: int | None = None,
    ) -> Observation:
        """Start a trial at (q0 rad, v0 rad/s) (default: the robot's home configuration, at rest).

        Sensor noise is drawn from ``rng``, or from ``np.random.default_rng(seed)`` (seed 0 when
        neither is given: every run is reproducible). ``horizon_steps`` is how many control
        samples to draw noise for at once (a trial's length; more are drawn when a trial runs
        past it). Returns the :class:`Observation` at t = 0.
        """
        self._start(q0, v0, seed, rng, env_stiffness_scale, horizon_steps)
        return self._observe()

    def _start(self, q0, v0, seed, rng, env_stiffness_scale, horizon_steps) -> None:
        """:meth:`reset` without the first measurement."""
        plant, env = self.plant, self.environment
        nq, nv = plant.nq, plant.nv
        q = np.array(plant.robot.q_home if q0 is None else q0, dtype=float)
        v = np.zeros(nv) if v0 is None else np.array(v0, dtype=float)
        if q.shape != (nq,) or v.shape != (nv,):
            raise ImpctlError(f"initial state: expected q ({nq},) and v ({nv},), got {q.shape} and {v.shape}")
        if rng is None:
            rng = np.random.default_rng(0 if seed is None else seed)
        elif seed is not None:
            raise ImpctlError("reset: give a seed or a generator (rng), not both")
        n_noise = 1024 if horizon_steps is None else int(horizon_steps)
        if n_noise < 1:
            raise ImpctlError(f"horizon_steps must be >= 1, got {horizon_steps}")
        env.reset(env_stiffness_scale)
        # a plant that integrates its own actuator state (the flexible-joint plant) advances itself
        self._flexible = hasattr(plant, "advance")
        if self._flexible:
            cast(FlexibleJointPlant, plant).reset(q, v)
        self.actuator.reset(self.physics_dt)
        self._sense_line.reset()
        self.joint_sensor.reset(rng, n_noise)
        self.force_sensor.reset(rng, n_noise)
        self._q, self._v = q, v
        self._k = 0
        self._tau = np.zeros(nv)
        self._tau_applied = self._tau
        self._applied_sum = np.zeros(nv)
        self._wrench_true = np.zeros(6)
        self._force_true = self._wrench_true[:3]
        self._status, self._message = "ok", ""
        self._ready = True
        # bound once per trial: the step is the hot loop
        self._free = env.is_free_space
        self._joints_exact = self.joint_sensor.exact
        self._wrench_exact = self.force_sensor.exact
        self._bound2 = self.velocity_bound**2
        self._zero6 = np.zeros(6)
        self._sense_delay = self._sense_line.delay
        self._command_shape = (nv,)
        self._apply_bound = (plant.saturate, self._command_shape, self._bound2, self._flexible)
        self._pos, self._vel, self._rot = plant.contact_point_state(q, v)
        if not self._free:
            self._force_true[:] = env.force(self._pos, self._vel)
        # the per-period advance: a rigid plant under semi-implicit Euler with an ideal actuator (the
        # common case) gets a path with its bindings made here; anything else the general one
        if not self._flexible and self.integrator == "semi_implicit_euler" and self.actuator.ideal:
            static_env = type(env).advance is ContactModel.advance  # no dynamics of its own
            self._rigid = (
                cast(Plant, plant).euler_step, env.force, None if static_env else env.advance, self._force_true,
                self._free, self.physics_dt, self.substeps,
            )
            self._advance = self._advance_rigid_euler
        else:
            self._advance = self._advance_general
        # the compiled plant when it covers this one (impctl.sim.kernel.plant_stepper, issue #17): the same
        # period's advance in C++ on the simulator's own state arrays; sensors, limits and bound stay here
        compiled = kernel.plant_stepper(self)
        if compiled is not None:
            self._advance = compiled

    def step(self, command: Any) -> Observation:
        """Apply joint torques (N·m, shape (nv,), or a :class:`Command`) for one control period.

        The torque passes the actuator limits and is held over the physics sub-steps. Returns
        the :class:`Observation` one control period later; its status is ``"diverged"`` when the
        state left the velocity bound (or became non-finite), after which :meth:`reset` is needed.
        """
        if not self._ready:
            raise ImpctlError(
                "step() needs a running trial: call reset() first"
                if self._status == "ok"
                else f"the trial has ended ({self._status}: {self._message}); call reset()"
            )
        self._apply(command.tau if isinstance(command, tuple) else command)  # type: ignore[attr-defined]
        return self._observe()

    def _apply(self, command: Any) -> bool:
        """The torque ``command`` (checked, limited) over one control period; False once diverged
        (status and message set, ``SimulationDiverged`` raised under ``divergence="raise"``)."""
        tau_cmd = np.asarray(command, dtype=float)
        # the per-trial constants bound in reset(): one attribute load (the hot loop)
        saturate, shape, bound2, flexible = self._apply_bound
        if tau_cmd.shape != shape:
            plant = self.plant
            voltage = getattr(plant, "input_kind", "torque") == "voltage"
            what = "motor voltages (V)" if voltage else "joint torques (N·m)"
            raise ImpctlError(f"step: expected {plant.nv} {what}, got shape {tau_cmd.shape}")
        self._tau = tau = saturate(tau_cmd)
        self._advance(tau)
        self._k += 1
        v = self._v
        if v.dot(v) < bound2 and not (flexible and not cast(FlexibleJointPlant, self.plant).state_is_finite()):
            return True
        self._diverge()
        return False

    def _diverge(self) -> None:
        """End the trial as diverged at the current sample (raise under ``divergence="raise"``)."""
        t = self._k * self.control_dt
        v = self._v
        self._status = "diverged"
        self._message = (
            f"state diverged at t = {t:.4f} s: ‖q̇‖ = {float(np.sqrt(np.dot(v, v))):.3g} rad/s "
            f"exceeds {self.velocity_bound:g} rad/s or is not finite"
        )
        self._ready = False
        if self.divergence == "raise":
            raise SimulationDiverged(self._message, time=t)

    def _adopt_kernel_state(self, q, v, pos, vel, rot, force, tau, steps: int, filter_y) -> None:
        """The state after a compiled trial (:mod:`impctl.sim.kernel`) of ``steps`` control steps: the
        plant's, and the F/T sensor's as its Python path would have left it before the next sample."""
        self._q, self._v, self._pos, self._vel, self._rot = q, v, pos, vel, rot
        self._force_true[:] = force
        self._tau = self._tau_applied = tau
        self._k = steps
        sensor = self.force_sensor
        if not sensor.exact:
            sensor._k = steps  # noise rows 0 … steps−1 consumed
            if sensor.filter.alpha < 1.0:
                sensor.filter.y[:] = filter_y
                sensor.filter._primed = True

    def _advance_general(self, tau: np.ndarray) -> None:
        """One control period of any plant, integrator and actuator (``tau`` after the limits)."""
        act = self.actuator
        if not act.ideal:
            tau = act.command(tau)  # the (delayed) command acting over this period
        lag = act.has_lag
        applied_sum = self._applied_sum
        if lag:
            applied_sum[:] = 0.0
        q, v = self._q, self._v
        pos, vel, rot = self._pos, self._vel, self._rot
        plant = self.plant
        model = plant.model
        env = self.environment
        accel = plant.acceleration
        # the rigid plant's semi-implicit Euler velocity update (a flexible plant advances itself)
        velocity_update: Any = getattr(plant, "velocity_update", None)
        contact_state = plant.contact_point_state
        env_force = env.force
        force_true = self._force_true
        free = self._free
        h = self.physics_dt
        integrate = pin.integrate
        use_rk4 = self.integrator == "rk4"
        flexible = self._flexible
        if flexible and not free:

            def external(qq, vv):
                p2, v2, r2 = contact_state(qq, vv)
                f2 = env_force(p2, v2)  # pure: the stages may come in any order
                return (f2 if (f2[0] or f2[1] or f2[2]) else None), r2

        tau_cmd = tau
        for _ in range(self.substeps):
            if lag:
                tau = act.applied(tau_cmd)
                applied_sum += tau
            if flexible:
                # Strang splitting of links + rotors (RK4) and the motor current (exact), see sim/flexible.py
                q, v = cast(FlexibleJointPlant, plant).advance(q, v, tau, h, None if free else external)
                if not free:
                    env.advance(h, force_true)  # from the force at the start of the step
            elif free:
                if use_rk4:
                    q, v = rk4(model, q, v, lambda qq, vv, tau=tau: accel(qq, vv, tau), h)  # type: ignore[misc]
                else:
                    v = velocity_update(q, v, tau, h)
                    q = integrate(model, q, v * h)
            else:
                if use_rk4:

                    def contact_accel(qq, vv, tau=tau):
                        p2, v2, r2 = contact_state(qq, vv)
                        f2 = env_force(p2, v2)      # pure: the stages may come in any order
                        return accel(qq, vv, tau, f2 if (f2[0] or f2[1] or f2[2]) else None, r2)

                    q, v = rk4(model, q, v, contact_accel, h)
                else:
                    touching = force_true[0] or force_true[1] or force_true[2]
                    v = velocity_update(q, v, tau, h, force_true if touching else None, rot)
                    q = integrate(model, q, v * h)
                # the environment's own (first-order) step from the force at the start of the step
                env.advance(h, force_true)
            pos, vel, rot = contact_state(q, v)
            if not free:
                force_true[:] = env_force(pos, vel)
        self._q, self._v = q, v
        self._pos, self._vel, self._rot = pos, vel, rot
        self._tau_applied = applied_sum / self.substeps if lag else tau_cmd

    def _advance_rigid_euler(self, tau: np.ndarray) -> None:
        """One control period of the rigid plant with semi-implicit Euler and an ideal actuator: the
        same arithmetic as :meth:`_advance_general`, with the per-trial bindings made in reset()."""
        euler_step, env_force, env_advance, force_true, free, h, substeps = self._rigid
        q, v, rot = self._q, self._v, self._rot
        if substeps == 1 and env_advance is None:
            # one physics step per control step against a static environment (the quickstart)
            if free:
                self._q, self._v, self._pos, self._vel, self._rot = euler_step(q, v, tau, h)
            else:
                touching = force_true[0] or force_true[1] or force_true[2]
                self._q, self._v, pos, vel, self._rot = euler_step(q, v, tau, h, force_true if touching else None, rot)
                self._pos, self._vel = pos, vel
                force_true[:] = env_force(pos, vel)
            self._tau_applied = tau
            return
        if free:
            for _ in range(substeps):
                q, v, pos, vel, rot = euler_step(q, v, tau, h)
        else:
            for _ in range(substeps):
                touching = force_true[0] or force_true[1] or force_true[2]
                q, v, pos, vel, rot = euler_step(q, v, tau, h, force_true if touching else None, rot)
                if env_advance is not None:
                    # the environment's own (first-order) step from the force at the start of the step
                    env_advance(h, force_true)
                force_true[:] = env_force(pos, vel)
        self._q, self._v = q, v
        self._pos, self._vel, self._rot = pos, vel, rot
        self._tau_applied = tau

    def _measure(self) -> tuple:
        """What the sensors report now: (q rad, v rad/s, wrench [N; N·m], in_contact, actuators), after
        the sensing delay; new arrays, the caller's to keep."""
        q, v = self._q, self._v
        # copies: a caller that edits its observation in place must not move the robot
        # (read-only views would be cheaper here but make every Pinocchio call copy its input)
        q, v = (q.copy(), v.copy()) if self._joints_exact else self.joint_sensor.measure(q, v)
        if self._wrench_exact:
            # the true wrench buffer is updated in place: a copy (a shared zero in free space)
            wrench = self._zero6.copy() if self._free else self._wrench_true.copy()
        else:
            wrench = self.force_sensor.measure(self._wrench_true).copy()
        actuators = cast(FlexibleJointPlant, self.plant).measurement(self._q, self._v) if self._flexible else None
        f = self._force_true
        in_contact = bool(f[0] or f[1] or f[2])
        if self._sense_delay:
            return self._sense_line((q, v, wrench, in_contact, actuators))
        return q, v, wrench, in_contact, actuators

    def _observe(self) -> Observation:
        q, v, wrench, in_contact, actuators = self._measure()
        # tuple.__new__: the NamedTuple without its Python-level __new__ (the step is the hot loop)
        return _new_tuple(
            Observation, (self._k * self.control_dt, q, v, wrench, in_contact, self._status, self._message, actuators)
        )

    @property
    def time(self) -> float:
        """Simulated time of the current sample (s)."""
        return self._k * self.control_dt if hasattr(self, "_k") else 0.0

    def true_state(self) -> TrueState:
        """The truth at the current instant (copies); see :class:`TrueState`."""
        if not hasattr(self, "_q"):
            raise ImpctlError("true_state() needs a trial: call reset() first")
        return TrueState(
            self._k * self.control_dt,
            self._q.copy(),
            self._v.copy(),
            self._wrench_true.copy(),
            np.array(self._pos),
            np.array(self._rot),
            np.array(self.environment.state()),
            np.array(self._tau_applied),
        )

    # --- a whole trial with a controller -------------------------------------------------------
    def run(
        self,
        controller: Controller,
        reference,
        q0,
        v0=None,
        *,
        duration_s: float,
        rng: np.random.Generator,
        env_stiffness_scale: float = 1.0,
        metadata: dict | None = None,
        should_stop=None,
    ) -> Trajectory:
        """Simulate one trial of ``duration_s`` from (q0, v0); returns the recorded :class:`Trajectory`.

        ``should_stop()`` (optional) is polled before every control step; when it returns True the
        trial ends there with status ``"stopped"`` and keeps the samples recorded so far (a signal
        handler sets it). A controller that fails numerically (``LinAlgError``) or declares its own
        divergence (raises :class:`SimulationDiverged`) ends the trial ``"diverged"`` like an
        exploding state, keeping the samples before the failing step.

        A loop over :meth:`reset` and :meth:`step`: the controller sees each
        :class:`Observation` (measured joints and wrench) and the reference's setpoint. Unlike the
        step API's observations, the arrays handed to ``controller.step`` are the sensors' own, not
        copies: a controller reads them during the call and copies what it keeps (see
        :meth:`Controller.step <impctl.controllers.base.Controller.step>`).
        """
        plant, env = self.plant, self.environment
        nq, nv = plant.nq, plant.nv
        n_steps = int(round(duration_s / self.control_dt))
        if n_steps < 1:
            raise ImpctlError(
                f"duration ({duration_s} s) is shorter than one control step ({self.control_dt} s)"
            )
        command_kind = getattr(controller, "command_kind", "torque")
        plant_input = getattr(plant, "input_kind", "torque")
        if command_kind != plant_input:
            raise ImpctlError(
                f"controller {type(controller).__name__} commands {command_kind} but the plant takes {plant_input} "
                "(voltage needs a plant.motor section; torque needs no motor section)"
            )
        # reset() and step() without their Observation records: the same calls, in the same order
        self._start(q0, v0, None, rng, env_stiffness_scale, n_steps)
        qm, vm, wm, _, actuators = self._measure()
        controller.reset()
        flexible = self._flexible
        constant_info = {key: np.array(value, dtype=float) for key, value in controller.constant_info().items()}

        log_t = np.arange(n_steps) * self.control_dt
        times = log_t.tolist()  # the same values as Python floats (cheaper to index than the array)
        # the reference is sampled for the whole trial at once (it is a function of time only)
        log_pd, log_vd, log_ad = (np.ascontiguousarray(x) for x in reference.sample_many(log_t))
        log_q = np.empty((n_steps, nq))
        log_v = np.empty((n_steps, nv))
        log_tau = np.empty((n_steps, nv))
        log_wm = np.zeros((n_steps, 6))
        log_wt = np.zeros((n_steps, 6))
        log_pos = np.empty((n_steps, 3))
        log_rot = np.empty((n_steps, 3, 3))
        n_env = len(env.state())
        log_env = np.zeros((n_steps, n_env))
        info_logs: dict[str, np.ndarray] = {}
        joints_exact = self._joints_exact
        if not joints_exact:
            # what the sensors reported (learners must learn from these, not from the truth)
            info_logs["q_measured"] = log_qm = np.empty((n_steps, nq))
            info_logs["v_measured"] = log_vm = np.empty((n_steps, nv))
        ideal_actuator = self.actuator.ideal
        if not ideal_actuator:
            # ``tau`` logs the command after the limits; what reached the joints (delayed, lagged)
            info_logs["tau_applied"] = log_ta = np.empty((n_steps, nv))
        log_wrench = not (self._free and self._wrench_exact)
        ctrl_step = controller.step
        apply, measure = self._apply, self._measure
        # the readings run() hands the controller are the sensors' own arrays, without the copies the step
        # API makes (Controller.step: read-only, valid for that call; a controller that keeps one copies
        # it): the joint state is a new array every step, the wrench the F/T filter's (or the true wrench's)
        # buffer, rewritten in place by the next sample
        direct = not flexible and not self._sense_delay
        joint_measure = None if joints_exact else self.joint_sensor.measure
        wrench_measure = None if self._wrench_exact else self.force_sensor.measure
        wrench_true = self._wrench_true
        wrench_exact = self._zero6 if self._free else wrench_true
        saturate, command_shape, bound2, _ = self._apply_bound
        advance = self._advance

        # the compiled kernel when it covers this trial (impctl.sim.kernel), else the loop below
        plan = None if (should_stop is not None and should_stop()) else kernel.plan(self, controller)
        if plan is not None:
            logs: dict = {"q": log_q, "v": log_v, "tau": log_tau, "wm": log_wm, "wt": log_wt, "pos": log_pos,
                          "rot": log_rot}
            n, ok = kernel.run_trial(plan, self, self._q, self._v, n_steps, log_pd, log_vd, log_ad, logs)
            info_logs.update(logs["info"])  # the controller's per-step info (pose_error, joint_error)
            if ok:
                measure()  # the sample after the last step, as the loop below takes it
            else:
                self._diverge()
        k = 0
        for k in range(n_steps if plan is None else 0):  # the Python loop (none when the kernel ran)
            if should_stop is not None and should_stop():
                self._status, self._message = "stopped", f"stopped by request at t = {log_t[k]:.4f} s (signal)"
                k -= 1
                break
            log_q[k] = self._q
            log_v[k] = self._v
            log_pos[k] = self._pos
            log_rot[k] = self._rot
            if n_env:
                log_env[k] = env.state()
            if not joints_exact:
                log_qm[k] = qm
                log_vm[k] = vm
            if log_wrench:
                log_wm[k] = wm
                log_wt[k] = self._wrench_true
            if flexible:
                if actuators is not None:
                    controller.observe_actuators(actuators)
                for key, value in cast(FlexibleJointPlant, plant).log_state(self._q).items():
                    if k == 0:
                        info_logs[key] = np.zeros((n_steps, *np.shape(value)))
                    info_logs[key][k] = value
            try:
                tau_cmd, info = ctrl_step(times[k], qm, vm, (log_pd[k], log_vd[k], log_ad[k]), wm)
            except SimulationDiverged as exc:
                # the controller's own state diverged (e.g. a learning network): end the trial and
                # keep the samples before this step (their info rows are complete)
                if self.divergence == "raise":
                    raise
                self._status = "diverged"
                self._message = f"controller diverged at t = {log_t[k]:.4f} s: {exc}"
                k -= 1
                break
            except (np.linalg.LinAlgError, FloatingPointError, ZeroDivisionError) as exc:
                # a controller's numerics failing (a singular matrix at a singular pose, after the
                # state ran away) is the closed loop diverging, not a program error
                self._status = "diverged"
                self._message = f"controller failed at t = {log_t[k]:.4f} s: {type(exc).__name__}: {exc}"
                if self.divergence == "raise":
                    raise SimulationDiverged(self._message, time=float(log_t[k])) from exc
                k -= 1
                break
            if info:
                if k == 0:
                    for key, value in info.items():
                        if key in info_logs:
                            raise ImpctlError(f"controller info key {key!r} is reserved by the simulator")
                        info_logs[key] = np.zeros((n_steps, *np.shape(value)))
                for key, value in info.items():
                    info_logs[key][k] = value
            if flexible:
                ok = apply(tau_cmd)
                log_tau[k] = self._tau
                for key, value in cast(FlexibleJointPlant, plant).log_command().items():
                    if k == 0:
                        info_logs[key] = np.zeros((n_steps, *np.shape(value)))
                    info_logs[key][k] = value
            else:
                # _apply written out (the hot loop): the same check, limits, advance and bound; the
                # sample counter is set once after the loop (and before a divergence's message)
                tau = _asarray(tau_cmd, dtype=float)
                if tau.shape != command_shape:
                    apply(tau)  # raises _apply's error
                log_tau[k] = self._tau = tau = saturate(tau)
                advance(tau)
                v = self._v
                ok = v.dot(v) < bound2
                if not ok:
                    self._k = k + 1
                    self._diverge()
            if not ideal_actuator:
                log_ta[k] = self._tau_applied
            if not ok:
                break
            if direct:
                qm, vm = (self._q, self._v) if joint_measure is None else joint_measure(self._q, self._v)
                wm = wrench_exact if wrench_measure is None else wrench_measure(wrench_true)
            else:
                qm, vm, wm, _, actuators = measure()
        if plan is None:
            n = k + 1
            self._k = n  # the samples simulated (the kernel's run_trial sets it itself)
        return Trajectory(
            t=log_t[:n],
            q=log_q[:n],
            v=log_v[:n],
            tau=log_tau[:n],
            desired_position=log_pd[:n],
            desired_velocity=log_vd[:n],
            desired_acceleration=log_ad[:n],
            wrench_measured=log_wm[:n],
            wrench_true=log_wt[:n],
            tool_position=log_pos[:n],
            tool_rotation=log_rot[:n],
            env_state=log_env[:n],
            info={
                **{key: np.repeat(val[None], n, axis=0) for key, val in constant_info.items()},
                **{key: val[:n] for key, val in info_logs.items()},
            },
            status=self._status,
            message=self._message,
            metadata={
                "reference_space": reference.space,
                "control_dt_s": self.control_dt,
                "physics_dt_s": self.physics_dt,
                "integrator": self.integrator,
                "friction_integration": getattr(plant, "friction_integration", "explicit"),
                "actuation_delay_steps": self.actuator.delay_steps,
                "actuator_bandwidth_hz": self.actuator.bandwidth_hz,
                "sensing_delay_steps": self._sense_line.delay,
                "tool_frame": plant.contact_frame,
                # the controller's declared logged quantities (name, shape, unit, role): what the
                # metrics, plots, viewer and learners look quantities up by (impctl.logged)
                "logged": declarations(
                    (*(controller.logged if isinstance(controller, Controller) else ()),
                     *(entry for entry in SENSOR_LOGGED if entry.name in info_logs),
                     *getattr(plant, "logged", ()))
                ),
                **(metadata or {}),
            },
        )
