"""Huang & Chien (FAT adaptive impedance control of RLFJED robots): acceptance figures.

Runs the bundled scenarios (scenarios/huang_chien_*.yaml) through the Simulator with
overrides, and prints:

0. why N = 5 harmonics: the residual of D_x and g_x along the circle for N = 1, 2, 3, 5;
1. known-model controller (section II-A), free space: RMS of the impedance error ‖x − x_i‖
   over the last period (steady state);
2. FAT controller (section II-B), free space and in contact, 60 s = 30 periods: RMS per
   period, the ratio last/first and the first period at which it is <= 10 %, peaks of |u|,
   |i|, τ_t and of the weight norms, the fraction of samples at the voltage/current limit;
3. the adaptation-gain range (adaptation_scale multiplies every γ) that stays stable;
4. error vs transmission stiffness K for the known-model, FAT and the rigid-model Cartesian
   impedance controller (the same impedance gains; torque input: the rigid baseline is even
   given ideal torque actuation, and its rigid model the reflected rotor inertias as armature);
5. the UR10 with elastic harmonic-drive joints (scenarios/huang_chien_ur10*.yaml): known-model
   vs rigid-model controller;
6. a deliberately unstable run (too large adaptation gains) and its status.

The impedance error of EVERY run is measured the same way: x_i integrated offline from the
target impedance (7) with the logged desired trajectory and measured wrench, x_i(0) = x(0).

Usage: OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/huang_chien_reproduction.py [--quick]
(--quick: shorter runs, for a smoke check; the acceptance figures need the full runs, ~15 min).
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import sys
import time

import numpy as np
import yaml
from scipy.linalg import expm

from impctl.build import build
from impctl.controllers.cartesian import CartesianImpedance
from impctl.controllers.huang_chien import fat_only_parameters
from impctl.resources import bundled_scenarios
from impctl.schema import Scenario
from impctl.schema.errors import validate_document

PERIOD_S = 2.0
FAT_ONLY = fat_only_parameters()


def raw_scenario(name: str) -> dict:
    return yaml.safe_load(bundled_scenarios()[name].read_text())


def as_controller(raw: dict, kind: str) -> dict:
    """The same scenario with the known-model, FAT or rigid-model Cartesian impedance controller."""
    raw = copy.deepcopy(raw)
    p = raw["controller"]["params"]
    if kind == "fat":
        raw["controller"]["type"], raw["controller"]["model"] = "huang_chien_fat", "none"
    elif kind == "known":
        raw["controller"] = {
            "type": "huang_chien_known",
            "model": "nominal",
            "params": {k: v for k, v in p.items() if k not in FAT_ONLY},
        }
    elif kind == "rigid":
        raw["controller"] = {
            "type": "cartesian_impedance",
            "model": "nominal",
            "params": {
                "inertia": p["impedance_inertia"],
                "damping": p["impedance_damping"],
                "stiffness": p["impedance_stiffness"],
                "task_axes": p["task_axes"],
            },
        }
        raw["plant"]["motor"] = None  # ideal torque actuation of the rotor
    return raw


def set_key(raw: dict, dotted: str, value) -> None:
    node = raw
    *head, last = dotted.split(".")
    for part in head:
        node = node.setdefault(part, {})
    node[last] = value


def run(raw: dict, **overrides):
    raw = copy.deepcopy(raw)
    for key, value in overrides.items():
        set_key(raw, key.replace("__", "."), value)
    scenario = validate_document(Scenario, raw, "<benchmark>")
    exp = build(scenario)
    controller = exp.controller
    if raw["controller"]["type"] == "cartesian_impedance":
        # the rigid model is given the reflected rotor inertias as armature (what a practitioner
        # with a rigid model would add): the baseline is as good as a rigid model can be
        ctx = controller.context
        ctx = dataclasses.replace(ctx, model=ctx.model.with_armature(exp.simulator.plant.J))
        controller = CartesianImpedance(ctx, **raw["controller"]["params"])
    sim = raw["simulation"]
    t0 = time.perf_counter()
    traj = exp.simulator.run(
        controller, exp.reference, exp.q0, exp.v0, duration_s=sim["duration_s"], rng=np.random.default_rng(0)
    )
    return traj, exp, time.perf_counter() - t0


def impedance_error(traj, raw) -> np.ndarray:
    """‖x − x_i‖ (m) per sample, x_i from the target impedance (7) integrated offline (exact ZOH)."""
    p = raw["controller"]["params"]
    axes = [("x", "y", "z").index(a) for a in p.get("task_axes", ["x", "y"])]
    n = len(axes)

    def mat(v):
        a = np.asarray(v, float)
        return a * np.eye(n) if a.ndim == 0 else (np.diag(a) if a.ndim == 1 else a)

    if "inertia" in p:  # rigid baseline: the same values under the Cartesian controller's names
        M, B, K = mat(p["inertia"]), mat(p["damping"]), mat(p["stiffness"])
    else:
        M, B, K = (mat(p[k]) for k in ("impedance_inertia", "impedance_damping", "impedance_stiffness"))
    dt = traj.metadata["control_dt_s"]
    Minv = np.linalg.inv(M)
    A = np.zeros((3 * n, 3 * n))
    A[:n, n : 2 * n] = np.eye(n)
    A[n : 2 * n, :n], A[n : 2 * n, n : 2 * n], A[n : 2 * n, 2 * n :] = -Minv @ K, -Minv @ B, Minv
    E = expm(A * dt)
    Phi, Gam = E[: 2 * n, : 2 * n], E[: 2 * n, 2 * n :]
    x = traj.tool_position[:, axes]
    xd = traj.desired_position[:, axes]
    vd = traj.desired_velocity[:, axes]
    w = traj.wrench_measured[:, axes]
    z = np.concatenate([x[0] - xd[0], np.zeros(n) - vd[0]])
    err = np.empty(len(traj))
    for k in range(len(traj)):
        err[k] = np.linalg.norm(x[k] - (xd[k] + z[:n]))
        z = Phi @ z + Gam @ w[k]
    return err


def per_period_rms(err, dt) -> np.ndarray:
    n = int(round(PERIOD_S / dt))
    m = len(err) // n
    return np.sqrt(np.mean(err[: m * n].reshape(m, n) ** 2, axis=1))


def fourier_capture() -> None:
    """How much of D_x(q(t)) and g_x(q(t)) along the desired circle N harmonics capture (why N = 5)."""
    import pinocchio as pin

    from impctl.approximators.fourier import FourierBasis
    from impctl.model import load_robot

    robot = load_robot("planar_2dof", gravity_mps2=[0.0, -9.81, 0.0])
    m, d = robot.model, robot.model.createData()
    fid = m.getFrameId("ee")
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    q = np.array(raw_scenario("huang_chien_free")["robot"]["q0"], dtype=float)
    pin.forwardKinematics(m, d, q)
    c = pin.updateFramePlacement(m, d, fid).translation[:2].copy()
    t = np.linspace(0.0, PERIOD_S, 401)
    Dx, gx = [], []
    for tt in t:  # the tool exactly on the circle (Newton IK), the unknowns of (26) there
        xd = c + 0.05 * np.array([-np.sin(np.pi * tt), np.cos(np.pi * tt)])
        for _ in range(20):
            pin.forwardKinematics(m, d, q)
            x = pin.updateFramePlacement(m, d, fid).translation[:2]
            pin.computeJointJacobians(m, d, q)
            J = pin.getFrameJacobian(m, d, fid, lwa)[:2]
            q = q + np.linalg.solve(J, xd - x)
        D = pin.crba(m, d, q)
        D = np.triu(D) + np.triu(D, 1).T
        Ji = np.linalg.inv(J)
        Dx.append((Ji.T @ D @ Ji).ravel())
        gx.append(Ji.T @ pin.computeGeneralizedGravity(m, d, q))
    for N in (1, 2, 3, 5):
        basis = FourierBasis(PERIOD_S, N)
        out = []
        for name, Y in (("D_x", np.array(Dx)), ("g_x", np.array(gx))):
            W = basis.fit(t, Y)
            res = Y - basis.many(t) @ W.reshape(basis.size, -1)
            out.append(f"{name} {np.sqrt(np.mean(res**2)) / np.sqrt(np.mean((Y - Y.mean(0)) ** 2)):.1e}")
        log(f"N = {N} (beta = {2 * N + 1}): residual / variation RMS: {', '.join(out)}")


def log(msg):
    print(msg, flush=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--sections", default="0123456", help="which sections to run, e.g. 456")
    args = ap.parse_args(argv)
    sections = args.sections
    long_s = 12.0 if args.quick else 60.0
    mid_s = 8.0 if args.quick else 30.0
    short_s = 6.0 if args.quick else 10.0
    free = raw_scenario("huang_chien_free")
    contact = raw_scenario("huang_chien_contact")
    dt = free["simulation"]["control_dt_s"]

    if "0" in sections:
        log("== 0. Fourier basis: the unknowns along the desired circle, captured by N harmonics")
        fourier_capture()

    if "1" in sections:
        log("== 1. known-model controller (II-A), free space, K = 1000 N m/rad")
        raw = as_controller(free, "known")
        traj, _, wall = run(raw, simulation__duration_s=short_s)
        rms = per_period_rms(impedance_error(traj, raw), dt)
        ctrl_rms = per_period_rms(np.linalg.norm(traj.info["impedance_tracking_error"], axis=1), dt)
        log(
            f"status {traj.status}; impedance error RMS per period (mm): {np.round(rms * 1e3, 3).tolist()}; "
            f"last period {rms[-1] * 1e3:.3f} mm (controller's own x_i: {ctrl_rms[-1] * 1e3:.3f} mm); "
            f"max |u| {np.abs(traj.info['motor_voltage_v']).max():.1f} V; wall {wall:.0f} s"
        )

    if "2" in sections:
        log("== 2. FAT controller (II-B), 60 s, voltage limit on")
        for label, base in (("free", free), ("contact", contact)):
            raw = as_controller(base, "fat")
            traj, exp, wall = run(raw, simulation__duration_s=long_s)
            rms = per_period_rms(impedance_error(traj, raw), dt)
            ratio = rms / rms[0]
            first_ok = next((k + 1 for k, r in enumerate(ratio) if r <= 0.1), None)
            wn = traj.info["weight_norms"]
            log(
                f"[{label}] status {traj.status} {traj.message}; RMS per period (mm): "
                f"{' '.join(f'{r * 1e3:.2f}' for r in rms)}"
            )
            log(
                f"[{label}] last/first = {ratio[-1]:.3f}; first period with <= 10 %: {first_ok}; "
                f"max|u| {np.abs(traj.info['motor_voltage_v']).max():.1f} V (first 0.1 s: "
                f"{np.abs(traj.info['motor_voltage_v'][:100]).max():.1f} V), max|i| "
                f"{np.abs(traj.info['motor_current_a']).max():.2f} A, max|tau_t| "
                f"{np.abs(traj.info['transmission_torque_nm']).max():.2f} N m, at voltage limit "
                f"{100 * traj.info['voltage_saturated'].mean():.2f} %, at current limit "
                f"{100 * traj.info['current_limited'].mean():.2f} %; weight norms max "
                f"{np.round(wn.max(axis=0), 2).tolist()} final {np.round(wn[-1], 2).tolist()}; "
                f"force max {np.abs(traj.wrench_true[:, :3]).max():.1f} N; wall {wall:.0f} s"
            )

    if "3" in sections:
        log("== 3. adaptation-gain range (adaptation_scale x every gamma), free space")
        raw = as_controller(free, "fat")
        for scale in (0.1, 0.3, 1.0, 3.0, 10.0, 30.0):
            traj, _, wall = run(raw, simulation__duration_s=mid_s, controller__params__adaptation_scale=scale)
            rms = per_period_rms(impedance_error(traj, raw), dt)
            if len(rms) < 2:
                log(f"scale {scale:5.1f}: status {traj.status:8s} after {len(traj) * dt:.2f} s: {traj.message}")
                continue
            log(
                f"scale {scale:5.1f}: status {traj.status:8s} last/first {rms[-1] / rms[0]:.3f} "
                f"last {rms[-1] * 1e3:.3f} mm, max|u| {np.abs(traj.info['motor_voltage_v']).max():.1f} V, "
                f"max weight norm {traj.info['weight_norms'].max():.3g}, wall {wall:.0f} s"
                + ("" if traj.status == "ok" else f" ({traj.message})")
            )

    if "4" in sections:
        log("== 4. error vs transmission stiffness K (last-period RMS of ||x - x_i||, mm)")
        log(f"{'K N m/rad':>10s} {'known':>10s} {'FAT':>10s} {'rigid':>10s}")
        for K in (100.0, 300.0, 1000.0, 3000.0, 1e4, 1e5, 1e6):
            row = []
            for kind, dur in (("known", short_s), ("fat", mid_s), ("rigid", short_s)):
                raw = as_controller(free, kind)
                set_key(raw, "plant.transmission.stiffness_nm_per_rad", K)
                probe_raw = copy.deepcopy(raw)
                set_key(probe_raw, "simulation.physics_dt_s", dt / 1000)  # any step passes the check
                probe = build(validate_document(Scenario, probe_raw, "<benchmark>"))
                h = probe.simulator.plant.recommended_step_s(probe.q0)
                sub = max(1, int(np.ceil(dt / h)))
                traj, _, wall = run(raw, simulation__duration_s=dur, simulation__physics_dt_s=dt / sub)
                rms = per_period_rms(impedance_error(traj, raw), dt) if len(traj) >= 2000 else [np.nan]
                row.append("diverged" if traj.status != "ok" else f"{rms[-1] * 1e3:.3f}")
            log(f"{K:10.0f} {row[0]:>10s} {row[1]:>10s} {row[2]:>10s}")

    if "5" in sections:
        log("== 5. UR10 with elastic joints, known-model vs rigid-model controller (4 s)")
        for name in ("huang_chien_ur10", "huang_chien_ur10_rigid"):
            raw = raw_scenario(name)
            traj, _, wall = run(raw, simulation__duration_s=4.0)
            key = "impedance_tracking_error" if "impedance_tracking_error" in traj.info else "pose_error"
            e = np.linalg.norm(traj.info[key][:, :3], axis=1)
            tail = e[-2000:] if len(e) >= 2000 else e
            log(
                f"{name}: status {traj.status} {traj.message}; position error RMS over the last 2 s "
                f"{np.sqrt(np.mean(tail**2)) * 1e3:.3f} mm (controller's own error signal); max |tau_m| "
                f"{np.round(np.abs(traj.info['motor_torque_nm']).max(axis=0), 1).tolist()} N m; wall {wall:.0f} s"
            )

    if "6" in sections:
        log("== 6. a diverging run: FAT with adaptation_scale 1000")
        raw = as_controller(free, "fat")
        traj, _, _ = run(raw, simulation__duration_s=short_s, controller__params__adaptation_scale=1000.0)
        log(f"status {traj.status}: {traj.message} ({len(traj)} samples kept)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
