"""Duan et al. on the 4-DoF WAM: the acceptance figures of issue #7.

1. OS-ELM fed chunk by chunk vs batch ELM least squares (relative difference of β).
2. Placement (5.1): 4 demonstrations, 12 unseen starts; mean distance of the final points to
   the target, for the DS alone (plain OS-ELM and with the named stabilisation) and executed on
   the WAM plant through τ = g + JᵀF.
3. Doll into the box (5.3): stiffness bounds and peaks per phase, α, Γ's largest eigenvalue;
   a steeper teacher refused and clamped; reproduction on the WAM with pushes along z in a
   compliant and in a stiff phase (deflection against f/k).

    .venv/bin/python benchmarks/duan_reproduction.py [--seed 0] [--quick]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from impctl.approximators import ELM, OSELM
from impctl.controllers.base import ControllerContext
from impctl.controllers.duan_unified import DuanUnified
from impctl.duan.demonstrations import (
    DOLL_BOX_WAYPOINTS_M,
    doll_box_teacher,
    placement_teacher,
    placement_unseen_starts,
    position_ik,
)
from impctl.duan.motion import learn_motion_model, rollout
from impctl.duan.variable_impedance import executed_loop_check, learn_impedance_profile
from impctl.exceptions import InvalidGains
from impctl.model import load_robot
from impctl.references import ConstantReference
from impctl.sim.contact import ForcePulses
from impctl.sim.plant import Plant
from impctl.sim.sensors import JointStateSensor
from impctl.sim.simulator import Simulator

Q_SEED = np.array([0.0, 1.0, 0.0, 1.6])
# the bundled scenarios' realistic plant: model mismatch (the controller keeps the URDF) and noisy joints
MISMATCH = {"mass_scale": 1.05, "com_offset_m": 0.005, "inertia_scale": 1.1}
NOISE = (1e-4, 0.01)            # σ_q rad, σ_v rad/s


def plants(robot):
    """(label, plant, joint sensor factory) for the exact plant and the bundled scenarios' realistic one."""
    return [("exact model, exact sensors", Plant(robot), lambda: None),
            ("mismatch + noise (scenarios)", Plant(robot.perturbed(**MISMATCH)),
             lambda: JointStateSensor(robot.nq, robot.nv, *NOISE))]


def context(robot, q0, duration, dt=1e-3):
    ref = ConstantReference([0.0, 0.0, 0.0], space="cartesian")
    return ControllerContext(model=robot, friction=None, control_dt_s=dt, tool_frame="tool", reference=ref,
                             duration_s=duration, n_steps=int(round(duration / dt)), nq=robot.nq, nv=robot.nv,
                             q0=q0, kinematics=robot), ref


def oselm_vs_batch():
    print("## 1. OS-ELM chunk by chunk vs batch least squares (2000 samples, chunks of 37/1/80/5)")
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, (2000, 3))
    O = np.c_[np.sin(2 * X[:, 0]) * X[:, 1], np.cos(X[:, 2]), X[:, 0] * X[:, 2]]
    cases = [(50, 4.0, 0.0, "covariance"), (150, 4.0, 0.0, "covariance"), (150, 4.0, 1e-6, "covariance"),
             (150, 4.0, 1e-3, "covariance"), (150, 4.0, 0.0, "qr")]
    for n_hidden, scale, ridge, recursion in cases:
        os_elm = OSELM(3, 3, n_hidden, np.random.default_rng(1), weight_scale=scale, bias_scale=scale, ridge=ridge,
                       recursion=recursion)
        k, i, sizes = 0, 0, [37, 1, 80, 5]
        while k < len(X):
            os_elm.partial_fit(X[k:k + sizes[i % 4]], O[k:k + sizes[i % 4]])
            k += sizes[i % 4]
            i += 1
        batch = ELM(3, 3, n_hidden, np.random.default_rng(1), weight_scale=scale, bias_scale=scale).fit(X, O, ridge)
        H = batch.hidden(X)
        rel = np.linalg.norm(os_elm.beta - batch.beta) / np.linalg.norm(batch.beta)
        rel_out = np.linalg.norm(H @ (os_elm.beta - batch.beta)) / np.linalg.norm(H @ batch.beta)
        print(f"  Ñ={n_hidden:3d} λ={ridge:g} recursion={recursion:10s}: cond(H) = {np.linalg.cond(H):.3g}, "
              f"|Δβ|/|β| = {rel:.2e}, |HΔβ|/|Hβ| = {rel_out:.2e}")


def placement(seed, robot, quick):
    print("## 2. Placement (Duan 5.1): 4 demonstrations, 12 unseen starts")
    rng = np.random.default_rng(seed)
    teacher_rng, motion_rng = rng.spawn(2)
    demos = placement_teacher(teacher_rng)
    target = np.mean([d.position[-1] for d in demos], axis=0)
    starts = placement_unseen_starts(np.random.default_rng(seed + 1))
    for stab in ("none", "clf", "constrained_clf"):
        t0 = time.perf_counter()
        model = learn_motion_model([(d.position, d.velocity) for d in demos], np.random.default_rng(seed + 7),
                                   stabilization=stab)
        tl = time.perf_counter() - t0
        with np.errstate(all="ignore"):
            path = rollout(model.field, starts, 0.002, 5000)
            final = np.linalg.norm(path[-1] - target, axis=1)
        ok = np.isfinite(final) & (final < 0.05)
        print(f"  DS only, stabilization={stab:16s}: learn {tl:.2f} s, train RMSE "
              f"{1e3 * model.stats['train_rmse_raw']:.1f} mm/s; final distance mean "
              f"{1e3 * np.mean(final):.4g} mm (max {1e3 * np.max(final):.4g}), within 5 cm: {ok.sum()}/12")
    n = 3 if quick else 12
    ctrls = []
    for s in starts[:n]:
        q0 = position_ik(robot, s, Q_SEED)
        ctx, ref = context(robot, q0, 10.0)
        ctrls.append((q0, ref, DuanUnified(ctx, demonstration={"kind": "placement"}, seed=seed)))
    for label, plant, sensor in plants(robot):
        finals = []
        t0 = time.perf_counter()
        for q0, ref, ctrl in ctrls:
            tr = Simulator(plant, joint_sensor=sensor()).run(ctrl, ref, q0, duration_s=10.0,
                                                             rng=np.random.default_rng(0))
            finals.append((np.linalg.norm(tr.info["desired_position"][-1] - ctrl.motion.target),
                           np.linalg.norm(tr.tool_position[-1] - ctrl.motion.target)))
        finals = np.array(finals)
        print(f"  on the WAM plant, {label} ({n} starts, 10 s each, {time.perf_counter() - t0:.0f} s): final x_d "
              f"{1e3 * finals[:, 0].mean():.4g} mm, final tool position {1e3 * finals[:, 1].mean():.4g} mm "
              f"(max {1e3 * finals[:, 1].max():.4g}) from the target; paper: 1.8565 mm")


def doll_box(seed, robot, quick):
    print("## 3. Doll into the box (Duan 5.3)")
    d = doll_box_teacher(np.random.default_rng(seed))
    prof = learn_impedance_profile(d.t, d.force, inertia=2.5)
    k = np.linalg.eigvalsh(prof.stiffness)
    print(f"  α (eq. 25) = {prof.alpha:.4g} 1/s; K eigenvalues in [{k.min():.2f}, {k.max():.2f}] N/m; "
          f"max eig Γ over {len(d.t)} samples = {prof.report.gamma_max_eig.max():.4g} N/m/s "
          f"(negative at every step: {bool(np.all(prof.report.gamma_max_eig < 0))})")
    diag = prof.stiffness[:, [0, 1, 2], [0, 1, 2]]
    for name, (a, b) in d.phases.items():
        sel = (d.t >= a) & (d.t < b)
        print(f"  {name:14s} {a:5.1f}-{b:5.1f} s: max K_xx, K_yy, K_zz = {np.round(diag[sel].max(axis=0), 0)} N/m")
    steep = doll_box_teacher(np.random.default_rng(seed), ramp_s=0.2)
    try:
        learn_impedance_profile(steep.t, steep.force, inertia=2.5)
        print("  steep teacher (0.2 s ramps): accepted (unexpected)")
    except InvalidGains as exc:
        print(f"  steep teacher (0.2 s ramps) refused: {exc}")
    cl = learn_impedance_profile(steep.t, steep.force, inertia=2.5, on_unstable="clamp")
    print(f"  with on_unstable=clamp: {cl.n_clamped} steps clamped, max eig Γ = {cl.report.gamma_max_eig.max():.4g}, "
          f"passed = {cl.report.passed}")
    for ramp in (1.0, 1.5):
        ok = sum(learn_impedance_profile(*(lambda x: (x.t, x.force))(doll_box_teacher(np.random.default_rng(s),
                 ramp_s=ramp)), inertia=2.5, on_unstable="accept").report.passed for s in range(20))
        print(f"  teacher ramp {ramp} s: stability check passed for {ok}/20 seeds")

    q0 = position_ik(robot, DOLL_BOX_WAYPOINTS_M["start"], Q_SEED)
    duration = 12.0 if quick else 27.2
    ctx, ref = context(robot, q0, duration)
    t0 = time.perf_counter()
    ctrl = DuanUnified(ctx, demonstration={"kind": "doll_box"}, seed=seed)
    t_learn = time.perf_counter() - t0
    pulses = [(1.5, 2.5, [0, 0, -8.0]), (6.0, 7.0, [0, 0, -8.0])]
    if not quick:
        pulses += [(12.0, 13.0, [8.0, 0, 0]), (22.0, 23.0, [8.0, 0, 0])]
    for label, plant, sensor in plants(robot):
        t0 = time.perf_counter()
        tr = Simulator(plant, ForcePulses(pulses), joint_sensor=sensor()).run(ctrl, ref, q0, duration_s=duration,
                                                                             rng=np.random.default_rng(0))
        t_sim = time.perf_counter() - t0
        e = tr.info["desired_position"] - tr.tool_position
        print(f"  reproduction on the WAM, {label} ({duration} s; learning {t_learn:.1f} s, simulation "
              f"{t_sim:.1f} s, status {tr.status}); final distance to the box target "
              f"{1e3 * np.linalg.norm(tr.tool_position[-1] - ctrl.motion.target):.3f} mm")
        for a, b, f in pulses:
            sel = (tr.t >= a) & (tr.t < b)
            axis = int(np.argmax(np.abs(f)))
            dev = np.abs(e[sel, axis]).max()
            kk = tr.info["stiffness"][sel][:, axis, axis].mean()
            print(f"    push {np.abs(f).max():.0f} N along {'xyz'[axis]} at {a:.1f}-{b:.1f} s: "
                  f"K_{'xyz'[axis] * 2} ≈ {kk:.0f} N/m, max deflection {1e3 * dev:.1f} mm "
                  f"(f/k = {1e3 * np.abs(f).max() / kk:.1f} mm)")
        quiet = np.ones(len(tr.t), bool)
        for a, b, _ in pulses:
            quiet &= ~((tr.t >= a - 0.1) & (tr.t < b + 1.5))
        print(f"    tracking |x_d − x| outside the pushes: max {1e3 * np.linalg.norm(e[quiet], axis=1).max():.2f} mm, "
              f"rms {1e3 * np.sqrt(np.mean(np.sum(e[quiet] ** 2, axis=1))):.2f} mm")
        lam = np.linalg.eigvalsh(tr.info["task_inertia"])
        rep = executed_loop_check(tr.t, tr.info["stiffness"], tr.info["damping"], tr.info["task_inertia"])
        print(f"    executed loop: Λ(q) eigenvalues {lam.min():.2f}-{lam.max():.2f} kg along the path (check's M = "
              f"{ctrl.M[0, 0]:g} kg); (23)/(28) with Λ(q): α = {rep.alpha:.3g} 1/s (target model's "
              f"{ctrl.profile.alpha:.3g}), max eig Γ = {rep.gamma_max_eig.max():.4g}, passed = {rep.passed}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--quick", action="store_true", help="3 placement starts, 12 s doll-box reproduction")
    args = ap.parse_args()
    robot = load_robot("wam_4dof")
    oselm_vs_batch()
    placement(args.seed, robot, args.quick)
    doll_box(args.seed, robot, args.quick)


if __name__ == "__main__":
    main()
