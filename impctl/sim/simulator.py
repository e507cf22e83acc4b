"""The closed-loop simulator: rates, the loop, and the divergence policy.

``control_dt`` must be an integer multiple of ``physics_dt``: the controller's torque is
held (zero-order hold) over ``control_dt / physics_dt`` physics steps. The simulator
never sleeps. A non-finite or exploding state ends the trial with status ``"diverged"``
and keeps the samples recorded until then (raise instead with ``divergence="raise"``).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..controllers.base import Controller
from ..exceptions import ImpctlError, SimulationDiverged
from ..trajectory import Trajectory
from .contact import ContactModel, FreeSpace
from .integrators import INTEGRATORS, rk4
from .plant import Plant
from .sensors import ForceTorqueSensor, JointStateSensor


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


class Simulator:
    """Runs a controller against the plant and an environment for one trial.

    Args:
        plant: the true robot (:class:`Plant`).
        environment: a :class:`ContactModel` (default free space).
        physics_dt_s, control_dt_s: integration and control periods (s).
        integrator: ``"semi_implicit_euler"`` or ``"rk4"``.
        joint_sensor, force_sensor: measurement models (default: exact).
        velocity_bound_radps: ‖q̇‖ beyond this (or a non-finite state) counts as divergence (rad/s).
        divergence: ``"status"`` (end the trial, keep the data) or ``"raise"``.
    """

    def __init__(
        self,
        plant: Plant,
        environment: ContactModel | None = None,
        *,
        physics_dt_s: float = 1e-3,
        control_dt_s: float = 1e-3,
        integrator: str = "semi_implicit_euler",
        joint_sensor: JointStateSensor | None = None,
        force_sensor: ForceTorqueSensor | None = None,
        velocity_bound_radps: float = 100.0,
        divergence: str = "status",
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
    ) -> Trajectory:
        """Simulate one trial of ``duration_s`` from (q0, v0); returns the recorded :class:`Trajectory`."""
        plant, env = self.plant, self.environment
        model = plant.model
        nq, nv = plant.nq, plant.nv
        n_steps = int(round(duration_s / self.control_dt))
        if n_steps < 1:
            raise ImpctlError(
                f"duration ({duration_s} s) is shorter than one control step ({self.control_dt} s)"
            )
        q = np.array(q0, dtype=float)
        v = np.zeros(nv) if v0 is None else np.array(v0, dtype=float)
        if q.shape != (nq,) or v.shape != (nv,):
            raise ImpctlError(f"initial state: expected q ({nq},) and v ({nv},), got {q.shape} and {v.shape}")
        env.reset(env_stiffness_scale)
        self.joint_sensor.reset(rng, n_steps)
        self.force_sensor.reset(rng, n_steps)
        controller.reset()
        constant_info = {key: np.array(value, dtype=float) for key, value in controller.constant_info().items()}

        log_t = np.arange(n_steps) * self.control_dt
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
        if not self.joint_sensor.exact:
            # what the sensors reported (learners must learn from these, not from the truth)
            info_logs["q_measured"] = log_qm = np.empty((n_steps, nq))
            info_logs["v_measured"] = log_vm = np.empty((n_steps, nv))

        h = self.physics_dt
        free = env.is_free_space
        wrench_true = np.zeros(6)
        force_true = wrench_true[:3]
        substeps = self.substeps
        bound2 = self.velocity_bound**2
        status, message = "ok", ""
        accel = plant.acceleration
        saturate = plant.saturate
        contact_state = plant.contact_point_state
        env_force = env.force
        env_advance = env.advance
        step = controller.step
        joints_exact = self.joint_sensor.exact
        wrench_exact = self.force_sensor.exact
        sense_joints = self.joint_sensor.measure
        sense_wrench = self.force_sensor.measure
        use_rk4 = self.integrator == "rk4"
        integrate = pin.integrate
        dot = np.dot

        pos, vel, rot = contact_state(q, v)
        if not free:
            force_true[:] = env_force(pos, vel)

        k = 0
        for k in range(n_steps):
            t = log_t[k]
            log_q[k] = q
            log_v[k] = v
            log_pos[k] = pos
            log_rot[k] = rot
            if n_env:
                log_env[k] = env.state()
            if joints_exact:
                qm, vm = q, v
            else:
                qm, vm = sense_joints(q, v)
                log_qm[k] = qm
                log_vm[k] = vm
            wm = wrench_true if wrench_exact else sense_wrench(wrench_true)
            if not (free and wrench_exact):
                log_wm[k] = wm
                log_wt[k] = wrench_true
            tau_cmd, info = step(t, qm, vm, (log_pd[k], log_vd[k], log_ad[k]), wm)
            tau = saturate(tau_cmd)
            log_tau[k] = tau
            if info:
                if k == 0:
                    for key, value in info.items():
                        if key in info_logs:
                            raise ImpctlError(f"controller info key {key!r} is reserved by the simulator")
                        info_logs[key] = np.zeros((n_steps, *np.shape(value)))
                for key, value in info.items():
                    info_logs[key][k] = value
            for _ in range(substeps):
                if free:
                    if use_rk4:
                        q, v = rk4(model, q, v, lambda qq, vv, tau=tau: accel(qq, vv, tau), h)
                    else:
                        v = v + accel(q, v, tau) * h
                        q = integrate(model, q, v * h)
                else:
                    if use_rk4:

                        def contact_accel(qq, vv, tau=tau):
                            p2, v2, r2 = contact_state(qq, vv)
                            f2 = env_force(p2, v2)
                            return accel(qq, vv, tau, f2 if env.in_contact else None, r2)

                        q, v = rk4(model, q, v, contact_accel, h)
                        # the stages moved the environment's last force; its own (first-order)
                        # step uses the force at the start of the step, as the Euler branch does
                        env_force(pos, vel)
                    else:
                        v = v + accel(q, v, tau, force_true if env.in_contact else None, rot) * h
                        q = integrate(model, q, v * h)
                    env_advance(h)
                pos, vel, rot = contact_state(q, v)
                if not free:
                    force_true[:] = env_force(pos, vel)
            if not dot(v, v) < bound2:
                status = "diverged"
                vnorm = float(np.sqrt(dot(v, v)))
                message = (
                    f"state diverged at t = {t + self.control_dt:.4f} s: "
                    f"‖q̇‖ = {vnorm:.3g} rad/s exceeds {self.velocity_bound:g} rad/s or is not finite"
                )
                if self.divergence == "raise":
                    raise SimulationDiverged(message, time=t + self.control_dt)
                break
        n = k + 1
        traj = Trajectory(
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
            status=status,
            message=message,
            metadata={
                "reference_space": reference.space,
                "control_dt_s": self.control_dt,
                "physics_dt_s": self.physics_dt,
                "integrator": self.integrator,
                "tool_frame": plant.contact_frame,
                **(metadata or {}),
            },
        )
        return traj
