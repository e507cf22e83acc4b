"""A frozen copy of ``Simulator.run`` as it was before the step API (main at 73f71d5).

The test in ``test_step_api.py`` runs every bundled scenario through the current ``run()``
(a loop over ``reset``/``step``) and through this copy, and asserts bit-identical
trajectories. It reads the simulator's plant, environment and sensors only through the
methods the old loop used. Do not "fix" this file: it is the reference.

One translation (issue #16, pure contact models): the environment no longer keeps an
``in_contact`` flag nor the force of its last ``force()`` call; the old loop's reads of
``env.in_contact`` are "the force just computed is non-zero" and ``env_advance(h)`` (which
used the force of the last call, i.e. at the start of the step) is ``env_advance(h, force_true)``.
The arithmetic is unchanged.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from impctl.exceptions import ImpctlError, SimulationDiverged
from impctl.sim.integrators import rk4
from impctl.trajectory import Trajectory


def frozen_run(
    self,
    controller,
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
                        return accel(qq, vv, tau, f2 if f2.any() else None, r2)

                    q, v = rk4(model, q, v, contact_accel, h)
                    # the stages moved the environment's last force; its own (first-order)
                    # step uses the force at the start of the step, as the Euler branch does
                    env_force(pos, vel)
                else:
                    v = v + accel(q, v, tau, force_true if force_true.any() else None, rot) * h
                    q = integrate(model, q, v * h)
                env_advance(h, force_true)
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
