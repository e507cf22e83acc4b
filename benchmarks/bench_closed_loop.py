"""Closed-loop throughput and controller latency of the quickstart scenario (UR10, 1 kHz).

Prints, in one process so the ratios compare like with like:
- the floor: a bare loop of ``pin.aba`` + semi-implicit Euler (``pin.integrate``), µs/step;
- the quickstart closed loop (Cartesian impedance with dynamics compensation, wall contact,
  force-sensor noise and filter, logging): µs/step (median of repeats), steps/s, real-time
  factor, and its ratio to the floor;
- one Cartesian-impedance controller step on the UR10: median and p99 latency (µs) over
  states recorded along the quickstart run;
- the step API: the same trial driven from outside by ``Simulator.reset``/``step`` (a plain
  Python loop calling the controller, no logging), µs/step and its ratio to ``run()``
  (target ≤ 1.10: the step API costs at most 10 % more per step than ``run()``), and
  ``run()`` against the loop it replaced (``tests/frozen_run.py``, the pre-step-API run).
- the quickstart through the compiled kernel (``impctl.sim.kernel``, when built): µs/step against the
  ≤ 8 µs target, its ratio to the Python loop and its deviation from the hand loop's trajectory;
- the same quickstart as a hand-tuned plain Python loop (:func:`hand_loop`: one function, locals
  only, preallocated logs, the same Pinocchio calls), checked against impctl's trajectory to
  1e-12, and impctl's ratio to it (issue #17 target: ≤ 1.0).
Medians and minima are printed: on a shared machine the minimum is the steadier figure. Times are
CPU time of this process (``time.process_time``), which other processes' load disturbs less than
wall time; the controller latency is wall time.

Run: ``.venv/bin/python benchmarks/bench_closed_loop.py [--repeats N]``. The quickstart runs with
semi-implicit Euler (as issue #17 measured it and the scenario file states).
Targets (issue #2): closed loop ≥ 40× real time (≤ 25 µs/step), controller p99 ≤ 50 µs,
closed loop within 3× of the floor; (issue #17) impctl ≤ 1.0× the hand-tuned loop.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy: single-threaded small-matrix BLAS

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dposv

from impctl.scenario import build, load_scenario
from impctl.sim import kernel


def hand_loop(plant_model, ctrl_model, tool_frame, q0, n_steps, dt, *, wall_stiffness_npm, wall_damping_nspm,
              wall_point_m, wall_normal, force_noise_n, force_cutoff_hz, torque_limit_nm, inertia, stiffness,
              damping_ratio, damping_lambda, offset_m, move_duration_s, seed, velocity_bound_radps=100.0):
    """The quickstart closed loop written by hand: one function, locals only, preallocated logs.

    The same work and the same Pinocchio calls as impctl's quickstart (Roveda eqs. (30)–(32) with
    the damped pseudo-inverse, Kelvin–Voigt wall at the tool origin, Gaussian F/T noise through a
    first-order low-pass, torque limits, semi-implicit Euler at ``dt``), with the plumbing a
    hand-tuned script would have: no objects, no dispatch, no divergence statuses beyond a break.
    Returns a dict of the logged arrays (the fields a Trajectory records for the quickstart).
    """
    fk, ufp, cjj, gfj = pin.forwardKinematics, pin.updateFramePlacement, pin.computeJointJacobians, pin.getFrameJacobian
    gfca, gfv, log3, rnea, aba, integrate = (pin.getFrameClassicalAcceleration, pin.getFrameVelocity, pin.log3,
                                             pin.rnea, pin.aba, pin.integrate)
    subtract, minimum, maximum = np.subtract, np.minimum, np.maximum
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    pm, cm = plant_model, ctrl_model
    pdata, cdata = pm.createData(), cm.createData()
    pfid, cfid = pm.getFrameId(tool_frame), cm.getFrameId(tool_frame)
    frame = pm.frames[pfid]
    jid, frame_in_joint = frame.parentJoint, frame.placement
    fext = pin.StdVec_Force()
    for _ in range(pm.njoints):
        fext.append(pin.Force.Zero())
    local = pin.Force.Zero()
    nv = pm.nv
    zero_nv = np.zeros(nv)
    lim = np.asarray(torque_limit_nm, dtype=float)
    neg_lim = -lim
    # gains: diagonal M, K and D_ii = 2 ξ √(K_ii M_ii) (Roveda V-A); G maps z = [ẋ − ẋ_d; Δx; h; ẍ_d] to ẍ*
    m_d, k_d = np.asarray(inertia, dtype=float), np.asarray(stiffness, dtype=float)
    d_d = 2.0 * damping_ratio * np.sqrt(k_d * m_d)
    m_inv = np.linalg.inv(np.diag(m_d))
    G = np.zeros((6, 21))
    G[:, 0:6] = -(m_inv @ np.diag(d_d))
    G[:, 6:12] = -(m_inv @ np.diag(k_d))
    G[:, 12:18] = m_inv
    G[0:3, 18:21] = np.eye(3)
    lam2_eye = damping_lambda**2 * np.eye(6)
    z = np.zeros(21)
    z_tw, z_lin, z_dp, z_er, z_h, z_ad = z[0:6], z[0:3], z[6:9], z[9:12], z[12:18], z[18:21]
    # the initial tool pose: the reference start and the desired orientation
    fk(cm, cdata, q0)
    oMf0 = ufp(cm, cdata, cfid)
    RdT = np.ascontiguousarray(oMf0.rotation.T)
    # quintic reference (Li/Ge eq. (43)) from the initial tool position, sampled on the control grid
    t = np.arange(n_steps) * dt
    p0 = oMf0.translation.copy()
    goal = p0 + np.asarray(offset_m, dtype=float)
    hvec, inv_t = goal - p0, 1.0 / move_duration_s
    s = np.clip(t * inv_t, 0.0, 1.0)
    inside = ((t > 0.0) & (t < move_duration_s))[:, None]
    s2, one_m = s * s, 1.0 - s
    log_pd = np.where(t[:, None] >= move_duration_s, goal,
                      np.where(inside, p0 + (s2 * s * (10.0 + s * (6.0 * s - 15.0)))[:, None] * hvec, p0))
    log_vd = np.where(inside, (30.0 * s2 * one_m * one_m * inv_t)[:, None] * hvec, 0.0)
    log_ad = np.where(inside, (60.0 * s * one_m * (1.0 - 2.0 * s) * (inv_t * inv_t))[:, None] * hvec, 0.0)
    # F/T noise of the whole trial, one draw (force components σ, torques 0.1 σ); low-pass factor
    rng = np.random.default_rng(seed)
    noise = rng.normal(0.0, force_noise_n, (n_steps, 6)) * np.array([1.0, 1.0, 1.0, 0.1, 0.1, 0.1])
    alpha = 1.0 - float(np.exp(-2.0 * np.pi * force_cutoff_hz * dt))
    normal = np.asarray(wall_normal, dtype=float)
    offset = float(np.asarray(wall_point_m, dtype=float) @ normal)
    kw, dw = float(wall_stiffness_npm), float(wall_damping_nspm)
    bound2 = velocity_bound_radps**2
    log_q, log_v, log_tau = np.empty((n_steps, nv)), np.empty((n_steps, nv)), np.empty((n_steps, nv))
    log_wm, log_wt = np.zeros((n_steps, 6)), np.zeros((n_steps, 6))
    log_pos, log_rot, log_err = np.empty((n_steps, 3)), np.empty((n_steps, 3, 3)), np.empty((n_steps, 6))

    q, v = np.array(q0, dtype=float), np.zeros(nv)
    fk(pm, pdata, q, v)
    oMf = ufp(pm, pdata, pfid)
    pos, rot, vel = oMf.translation, oMf.rotation, gfv(pm, pdata, pfid, lwa).linear
    wt = np.zeros(6)
    f = wt[:3]  # the wall starts out of contact
    y = wt + noise[0]  # the filter starts at its first input
    wm = y  # the controller reads wm before the filter updates y in place
    n = 0
    for k in range(n_steps):
        log_q[k] = q
        log_v[k] = v
        log_pos[k] = pos
        log_rot[k] = rot
        log_wm[k] = wm
        log_wt[k] = wt
        # controller: Roveda eqs. (30)–(32) on the nominal model, measured wrench wm
        fk(cm, cdata, q, v, zero_nv)
        oMc = ufp(cm, cdata, cfid)
        cjj(cm, cdata)
        J = gfj(cm, cdata, cfid, lwa)
        jdot_v = gfca(cm, cdata, cfid, lwa).vector
        J.dot(v, out=z_tw)
        subtract(z_lin, log_vd[k], out=z_lin)
        subtract(oMc.translation, log_pd[k], out=z_dp)
        z_er[:] = log3(oMc.rotation.dot(RdT))
        z_h[:] = wm
        z_ad[:] = log_ad[k]
        xdd = G.dot(z)
        xdd -= jdot_v
        A = J.dot(J.T)
        A += lam2_eye
        JT = J.T
        gamma = JT.dot(dposv(A, xdd)[1])
        tau = rnea(cm, cdata, q, v, gamma) - JT.dot(wm)
        log_err[k] = z[6:12]
        # plant: torque limits, forward dynamics with the wall force at the tool, semi-implicit Euler
        tau = minimum(tau, lim)
        maximum(tau, neg_lim, out=tau)
        log_tau[k] = tau
        if f[0] or f[1] or f[2]:
            local.linear = rot.T.dot(f)
            fext[jid] = frame_in_joint.act(local)
            a = aba(pm, pdata, q, v, tau, fext)
        else:
            a = aba(pm, pdata, q, v, tau)
        v = v + a * dt
        q = integrate(pm, q, v * dt)
        fk(pm, pdata, q, v)
        oMf = ufp(pm, pdata, pfid)
        pos, rot, vel = oMf.translation, oMf.rotation, gfv(pm, pdata, pfid, lwa).linear
        # Kelvin–Voigt wall: f = (K δ + D δ̇) n for δ > 0, pushing only
        pen = offset - normal.dot(pos)
        fn = kw * pen + dw * -normal.dot(vel) if pen > 0.0 else 0.0
        f[:] = normal * fn if fn > 0.0 else 0.0
        n = k + 1
        if not v.dot(v) < bound2:
            break
        # F/T sensor: noise, then the first-order low-pass
        if n < n_steps:
            y += alpha * (wt + noise[n] - y)
    return {"q": log_q[:n], "v": log_v[:n], "tau": log_tau[:n], "wrench_measured": log_wm[:n],
            "wrench_true": log_wt[:n], "tool_position": log_pos[:n], "tool_rotation": log_rot[:n],
            "pose_error": log_err[:n]}


def quickstart_hand_loop_args(scenario, exp) -> dict:
    """The hand loop's arguments, read from the resolved quickstart scenario and its built models
    (the models are set-up, not loop: the loop itself is written out in :func:`hand_loop`)."""
    r = scenario.resolved
    env, sens, ctrl, ref = r["environment"], r["plant"]["sensors"], r["controller"]["params"], r["reference"]
    dt = r["simulation"]["control_dt_s"]
    assert r["simulation"]["physics_dt_s"] == dt and r["simulation"]["integrator"] == "semi_implicit_euler"
    return dict(
        plant_model=exp.plant_robot.model,
        ctrl_model=exp.controller_model.model,
        tool_frame=r["robot"]["tool_frame"],
        q0=exp.q0,
        n_steps=int(round(r["simulation"]["duration_s"] / dt)),
        dt=dt,
        wall_stiffness_npm=env["stiffness_npm"],
        wall_damping_nspm=env["damping_nspm"],
        wall_point_m=exp.tool_position0_m + np.asarray(env["point_offset_m"]),
        wall_normal=env["normal"],
        force_noise_n=sens["force_noise_n"],
        force_cutoff_hz=sens["force_cutoff_hz"],
        torque_limit_nm=exp.robot.effort_limit,
        inertia=ctrl["inertia"],
        stiffness=ctrl["stiffness"],
        damping_ratio=ctrl["damping_ratio"],
        damping_lambda=1e-3,  # CartesianImpedance's default λ
        offset_m=ref["offset"],
        move_duration_s=ref["duration"],
        seed=scenario.seed,
    )


# the quickstart as issue #17 measured it: semi-implicit Euler at 1 ms (the bundled file states it
# too); pinned here because the hand loop is written for this integrator
EULER = ["simulation.integrator=semi_implicit_euler"]

HAND_FIELDS = ("q", "v", "tau", "wrench_measured", "wrench_true", "tool_position", "tool_rotation")


def hand_loop_deviation(traj, logs: dict) -> float:
    """Largest absolute difference between impctl's trajectory and the hand loop's logs."""
    if len(traj) != len(logs["q"]):
        return float("inf")
    dev = [np.max(np.abs(getattr(traj, f) - logs[f])) for f in HAND_FIELDS]
    dev.append(np.max(np.abs(traj.info["pose_error"] - logs["pose_error"])))
    return float(max(dev))


def bare_floor(robot, q0, n_steps: int, dt: float) -> float:
    model = robot.model
    data = model.createData()
    q, v, tau = q0.copy(), np.zeros(model.nv), np.zeros(model.nv)
    t0 = time.perf_counter()
    for _ in range(n_steps):
        a = pin.aba(model, data, q, v, tau)
        v = v + a * dt
        q = pin.integrate(model, q, v * dt)
    return (time.perf_counter() - t0) / n_steps


def step_api_loop(sim, ctrl, ref, q0, n_steps: int, dt: float, seed: int) -> float:
    """The quickstart trial driven by an external loop over reset/step; seconds per step."""
    t = np.arange(n_steps) * dt
    pd, vd, ad = ref.sample_many(t)
    t0 = time.perf_counter()
    ctrl.reset()
    obs = sim.reset(q0, seed=seed, horizon_steps=n_steps)
    step, ctrl_step = sim.step, ctrl.step
    for k in range(n_steps):
        tau, _ = ctrl_step(obs.t, obs.q, obs.v, (pd[k], vd[k], ad[k]), obs.wrench)
        obs = step(tau)
    elapsed = time.perf_counter() - t0
    assert obs.status == "ok", obs.message
    return elapsed / n_steps


def _timed(fn, *args, **kwargs):
    """(result, CPU seconds of this process): steadier than wall time on a shared machine, and the
    same on an idle one (everything here is single-threaded)."""
    t0 = _clock()
    out = fn(*args, **kwargs)
    return out, _clock() - t0


_clock = time.process_time


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=9)
    args = parser.parse_args()
    scenario = load_scenario("quickstart", EULER)
    exp = build(scenario)
    sim, ctrl, ref = exp.simulator, exp.controller, exp.reference
    duration = scenario.resolved["simulation"]["duration_s"]
    dt = scenario.resolved["simulation"]["control_dt_s"]
    n = int(round(duration / dt))
    hand_args = quickstart_hand_loop_args(scenario, exp)

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
    from frozen_run import frozen_run  # the pre-step-API loop, kept as the reference

    def run_with(compiled: bool):
        os.environ[kernel.ENV_VAR] = "1" if compiled else "0"
        try:
            return sim.run(ctrl, ref, exp.q0, duration_s=duration, rng=np.random.default_rng(scenario.seed))
        finally:
            os.environ[kernel.ENV_VAR] = "0"

    def run_once():  # impctl's Python loop (the kernel switched off)
        return run_with(False)

    has_kernel = kernel.available() and kernel.covers(sim, ctrl)

    # the hand loop must compute the very trajectory impctl computes
    traj, logs = run_once(), hand_loop(**hand_args)
    deviation = hand_loop_deviation(traj, logs)
    assert traj.status == "ok"

    kernel_dev = hand_loop_deviation(run_with(True), logs) if has_kernel else float("nan")
    floors, loops, steps, frozen, hands, compiled = [], [], [], [], [], []
    print(f"quickstart ({sim.integrator}): {n} control steps of {dt * 1e3:g} ms, physics {sim.physics_dt * 1e3:g} ms, "
          f"{args.repeats} interleaved repeats (CPU time of this process)", flush=True)
    for r in range(args.repeats):
        floors.append(_timed(bare_floor, exp.robot, exp.q0, n, dt)[1] / n)
        loops.append(_timed(run_once)[1] / n)
        if has_kernel:
            compiled.append(_timed(run_with, True)[1] / n)
        hands.append(_timed(hand_loop, **hand_args)[1] / n)
        steps.append(_timed(step_api_loop, sim, ctrl, ref, exp.q0, n, dt, scenario.seed)[1] / n)
        frozen.append(
            _timed(frozen_run, sim, ctrl, ref, exp.q0, duration_s=duration, rng=np.random.default_rng(scenario.seed))[1]
            / n
        )
        print(f"  repeat {r + 1}/{args.repeats}: impctl {loops[-1] * 1e6:.1f} us/step, hand loop {hands[-1] * 1e6:.1f}",
              flush=True)
    floor, loop, step_api = float(np.median(floors)), float(np.median(loops)), float(np.median(steps))
    hand = float(np.median(hands))

    # controller latency over recorded states (measured wrench as the controller saw it)
    lat = []
    for k in range(0, len(traj), 2):
        sp = (traj.desired_position[k], traj.desired_velocity[k], traj.desired_acceleration[k])
        q, v, w = traj.q[k], traj.v[k], traj.wrench_measured[k]
        t0 = time.perf_counter_ns()
        ctrl.step(traj.t[k], q, v, sp, w)
        lat.append(time.perf_counter_ns() - t0)
    lat_us = np.array(lat) / 1e3

    print(f"bare aba + Euler floor     : {floor * 1e6:7.2f} us/step")
    print(
        f"impctl closed loop, Python : {loop * 1e6:7.2f} us/step median, {min(loops) * 1e6:.2f} min  "
        f"= {1 / loop:7.0f} steps/s = {dt / loop:5.1f}x real time"
    )
    print(f"hand-tuned Python loop     : {hand * 1e6:7.2f} us/step median, {min(hands) * 1e6:.2f} min  "
          f"(same Pinocchio calls; trajectory deviation from impctl's {deviation:.1e}, required <= 1e-12)")
    ratio_med, ratio_min = loop / hand, min(loops) / min(hands)
    met = "met" if max(ratio_med, ratio_min) <= 1.0 else "NOT met"
    print(f"impctl / hand loop         : {ratio_med:7.3f}x median, {ratio_min:.3f}x min   (target <= 1.0: {met})")
    if has_kernel:
        ck = float(np.median(compiled))
        met_k = "met" if ck <= 8e-6 else "NOT met"
        print(f"impctl closed loop, kernel : {ck * 1e6:7.2f} us/step median, {min(compiled) * 1e6:.2f} min  "
              f"= {1 / ck:7.0f} steps/s = {dt / ck:5.0f}x real time   (target <= 8 us: {met_k})")
        print(f"Python loop / kernel       : {loop / ck:7.2f}x median; kernel / floor {ck / floor:.2f}x; kernel "
              f"trajectory deviation from the hand loop's {kernel_dev:.1e} (required <= 1e-12)")
    else:
        print(f"impctl closed loop, kernel : not measured ({kernel.describe()})")
    print(f"closed loop / floor        : {loop / floor:7.2f}x")
    print(
        f"controller step latency    : median {np.median(lat_us):6.2f} us, p99 {np.percentile(lat_us, 99):6.2f} us"
        " (wall clock)"
    )
    print(f"step API loop (median)     : {step_api * 1e6:7.2f} us/step  (reset/step driven from outside, no logging)")
    print(
        f"step API / run()           : {step_api / loop:7.3f}x median, {min(steps) / min(loops):.3f}x min"
        "   (target <= 1.10)"
    )
    print(
        f"run() / pre-step-API run() : {loop / float(np.median(frozen)):7.3f}x median, "
        f"{min(loops) / min(frozen):.3f}x min"
    )
    print(f"all impctl repeats us      : {', '.join(f'{x * 1e6:.1f}' for x in loops)}")
    print(f"all hand-loop repeats us   : {', '.join(f'{x * 1e6:.1f}' for x in hands)}")
    if has_kernel:
        print(f"all kernel repeats us      : {', '.join(f'{x * 1e6:.2f}' for x in compiled)}")
    print(f"all step-API repeats us    : {', '.join(f'{x * 1e6:.1f}' for x in steps)}")
    print(f"all pre-step-API run() us  : {', '.join(f'{x * 1e6:.1f}' for x in frozen)}")
    if has_kernel and not kernel_dev <= 1e-12:
        raise SystemExit(f"the kernel's trajectory deviates from the hand loop's by {kernel_dev:.3g} (> 1e-12)")
    if not deviation <= 1e-12:
        raise SystemExit(f"the hand loop's trajectory deviates from impctl's by {deviation:.3g} (> 1e-12)")


if __name__ == "__main__":
    main()
