"""Roveda et al. on the simulated UR10: the acceptance figures of issue #5 (printed).

    .venv/bin/python benchmarks/roveda_reproduction.py            # everything (≈ 3–4 min on one core)
    .venv/bin/python benchmarks/roveda_reproduction.py --part friction --json out.json
    .venv/bin/python benchmarks/roveda_reproduction.py --quick     # fewer iterations, one stiffness

Parts:
  setup     integration stability of Table I friction on the UR10 (why armature and 0.25 ms),
            and why the Table II CAD nominal model cannot be used for friction learning.
  friction  section III / V-A: the paper's rule (P per iteration, optimal iteration, P_best / P(0)),
            the least-squares learner (iterations to reach the rule's best P), tracking errors.
  force     section IV / V-B: trials to meet |P_Gp| <= 0.1 and |P_xi| <= 0.05 for plate stiffness
            1e3, 5e3, 2e4 N/m, with and without (compensated) Table I friction in the plant.

Setup (all parts): UR10 of example-robot-data as loaded (no armature; ``--armature 0.1`` gives
the 0.1 kg·m² per joint that the scenarios carried before implicit friction integration);
q0 = (−π/2, −π/2, π/2, −π/2, −π/2, 0) rad (MuJoCo Menagerie's UR "home"; the +x motion is
tangential, so x and R_z are the excited task directions, as in V-A); plant = nominal with
link masses ×1.02 (a rigid-body error of the size of Roveda Table VI's torque residuals) and
Table I friction (Stribeck reading, v_s = 0.01 rad/s); control 125 Hz (8 ms), physics 1 ms with
the friction integrated implicitly (``--physics-dt``, ``--friction-integration``), torques acting
one control period late (``--actuation-delay``, as the bundled scenarios). Issue #12's before:
``--armature 0.1 --physics-dt 0.00025 --friction-integration explicit --actuation-delay 0``.
Reference of V-A: x^d = x0 + h (c − sin(2πc)/2π), c = 0:0.001:1 sampled at 125 Hz, i.e. T = 8 s;
h = 0.2 m (the paper gives no h), starting at t = 0.5 s; trials of 9.5 s.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time

import numpy as np

from impctl.controllers.base import ControllerContext
from impctl.controllers.roveda import (
    RovedaForceTrackingImpedance,
    RovedaFrictionImpedance,
    roveda_table_ii_model,
    with_armature,
)
from impctl.dynamics import RobotDynamics
from impctl.friction import Exponential, ViscousCoulomb
from impctl.learning.base import LearnerContext
from impctl.learning.roveda import (
    FrictionLeastSquaresLearner,
    RovedaForceTrackingLearner,
    RovedaFrictionLearner,
    exponential_from_matrix,
)
from impctl.learning.runner import StopRule, run_trials
from impctl.model import load_robot
from impctl.references import CycloidalReference
from impctl.sim.actuators import Actuator
from impctl.sim.contact import MassSpringDamperPlane
from impctl.sim.plant import Plant
from impctl.sim.simulator import Simulator

CONTROL_DT = 0.008
# set from the command line in main()
PHYSICS_DT = 0.001
ARMATURE = 0.0
FRICTION_INTEGRATION = "implicit"
ACTUATION_DELAY = 1
MASS_SCALE = 1.02
H_M, T_S, T0_S = 0.2, 8.0, 0.5
FRICTION_DURATION = T0_S + T_S + 1.0


def ur10(armature=None):
    armature = ARMATURE if armature is None else armature
    robot = load_robot("ur10")
    return with_armature(robot, armature) if armature else robot


def q_start(robot):
    q0 = robot.q_home.copy()
    q0[0] = -math.pi / 2
    return q0


def tool_position(robot, q):
    return RobotDynamics(robot).frame_placement(q, "tool0").translation_m


def contexts(nominal, reference, duration, q0):
    n = int(round(duration / CONTROL_DT))
    ctx = ControllerContext(model=nominal, friction=None, control_dt_s=CONTROL_DT, tool_frame="tool0",
                            reference=reference, duration_s=duration, n_steps=n, nq=6, nv=6, q0=q0)
    lctx = LearnerContext(model=nominal, control_dt_s=CONTROL_DT, n_steps=n, nq=6, nv=6, reference=reference,
                          tool_frame="tool0", duration_s=duration, rng=np.random.default_rng(0))
    return ctx, lctx


class FrictionTask:
    """Free motion along x (V-A) with the friction-compensated impedance."""

    def __init__(self, nominal=None, plant_robot=None, physics_dt=None, duration=FRICTION_DURATION,
                 T=T_S, friction_integration=None):
        physics_dt = PHYSICS_DT if physics_dt is None else physics_dt
        robot = ur10()
        self.nominal = robot if nominal is None else nominal
        plant_robot = robot.perturbed(mass_scale=MASS_SCALE) if plant_robot is None else plant_robot
        self.q0 = q_start(robot)
        p0 = tool_position(robot, self.q0)
        self.reference = CycloidalReference(p0, p0 + np.array([H_M, 0.0, 0.0]), T, t0=T0_S)
        self.duration = duration
        self.plant = Plant(plant_robot, friction=Exponential.roveda_table_i(),
                           torque_limit_nm=robot.effort_limit,
                           friction_integration=friction_integration or FRICTION_INTEGRATION)
        self.sim = Simulator(self.plant, physics_dt_s=physics_dt, control_dt_s=CONTROL_DT,
                             actuator=Actuator(6, ACTUATION_DELAY))
        self.ctx, self.lctx = contexts(self.nominal, self.reference, duration, self.q0)
        self.controller = RovedaFrictionImpedance(self.ctx)   # V-A: M 5, K [5000×3, 250×3], ξ 0.7

    def run(self, friction=None, rng=None):
        self.controller.set_friction(friction)
        return self.sim.run(self.controller, self.reference, self.q0, duration_s=self.duration,
                            rng=rng or np.random.default_rng(0))

    def run_trial(self, k, rng, trial_rng):
        return self.sim.run(self.controller, self.reference, self.q0, duration_s=self.duration, rng=rng)


def tracking(tr):
    e = tr.tool_position - tr.desired_position
    pe = tr.info["pose_error"]
    P_E = float(np.mean(np.sqrt(np.mean(tr.info["friction_error_torque"] ** 2, axis=0))))
    return {"status": tr.status, "pos_rms_mm": 1e3 * float(np.sqrt(np.mean(np.sum(e**2, axis=1)))),
            "pos_max_mm": 1e3 * float(np.max(np.linalg.norm(e, axis=1))),
            "x_rms_mm": 1e3 * float(np.sqrt(np.mean(e[:, 0] ** 2))),
            "rot_rms_mrad": 1e3 * float(np.sqrt(np.mean(np.sum(pe[:, 3:] ** 2, axis=1)))), "P_E": P_E}


def header(title):
    print()
    print("=" * len(title))
    print(title)
    print("=" * len(title))
    sys.stdout.flush()


# ------------------------------------------------------------------------------------------- setup


def part_setup(out):
    header("Setup: integration of Table I friction on the UR10 (free motion, no compensation, T = 2 s)")
    rows = []
    cases = [("explicit", 0.0, 1e-3), ("explicit", 0.0, 1e-4), ("explicit", 0.1, 1e-3), ("explicit", 0.1, 2.5e-4),
             ("implicit", 0.0, 1e-3), ("implicit", 0.0, 2.5e-4), ("implicit", 0.1, 1e-3)]
    for mode, arm, dt in cases:
        robot = ur10(arm)
        task = FrictionTask(nominal=robot, plant_robot=robot, physics_dt=dt, duration=3.0, T=2.0,
                            friction_integration=mode)
        tr = task.run()
        tail = np.abs(tr.v[-60:]).max(axis=0)       # last 0.48 s: the reference is at rest since 0.5 s
        row = {"friction_integration": mode, "armature_kgm2": arm, "physics_dt_s": dt, "status": tr.status,
               "t_end_s": float(tr.t[-1]), "tail_max_abs_v_radps": tail.tolist()}
        rows.append(row)
        print(f"  {mode:8s} friction, armature {arm:4.2f} kg·m², physics_dt {dt * 1e3:5.2f} ms: {tr.status:8s} "
              f"(t_end {tr.t[-1]:.3f} s); max|q̇| over the last 0.48 s (settling) [rad/s]: "
              + " ".join(f"{x:.2e}" for x in tail))
    out["setup_integration"] = rows

    header("Setup: nominal model — Table II CAD vs the robot as loaded (plant: loaded UR10, masses x1.02 "
           "only for the second)")
    robot = ur10()
    res = {}
    for name, nominal, plant_robot in (("table_ii_cad", roveda_table_ii_model(robot), robot),
                                       ("loaded_urdf", robot, robot.perturbed(mass_scale=MASS_SCALE))):
        task = FrictionTask(nominal=nominal, plant_robot=plant_robot)
        none = tracking(task.run(None))
        oracle = tracking(task.run(Exponential.roveda_table_i()))
        res[name] = {"no_compensation": none, "true_friction_compensated": oracle}
        print(f"  {name:13s}: P_E without compensation {none['P_E']:.3f} N·m, with the TRUE Table I "
              f"friction compensated (diagnostic floor) {oracle['P_E']:.3f} N·m "
              f"(ratio {oracle['P_E'] / none['P_E']:.2f}); "
              f"position rms {none['pos_rms_mm']:.2f} -> {oracle['pos_rms_mm']:.2f} mm")
    out["setup_nominal"] = res


# ------------------------------------------------------------------------------------------- friction


def learn(task, learner, max_trials):
    t0 = time.perf_counter()
    res = run_trials(task.run_trial, task.controller, learner, StopRule(max_trials=max_trials), seed=0,
                     trial_metrics=lambda tr: {"pos_rms_mm": tracking(tr)["pos_rms_mm"]})
    return res, time.perf_counter() - t0


def print_trials(res, keys=("P", "P_E", "pos_rms_mm")):
    for rec in res.trials:
        vals = " ".join(f"{k}={rec[k]:8.3f}" for k in keys if rec.get(k) is not None)
        flags = " diverged" if rec.get("diverged") else ""
        print(f"    it {rec['iteration']:2d}: {vals}  R=[{', '.join(f'{r:.2f}' for r in rec['R'])}]{flags}")


def part_friction(out, quick, kappa_f=0.1):
    n_max = 12 if quick else 40
    results = {}

    header(f"Friction learning, Roveda rule (eqs. (6)-(10)): κ_f = {kappa_f:g}, λ = 0.5, σ = 5, "
           "F_p(1) = F̄_p = Table IV, signal E")
    task = FrictionTask()
    rule = RovedaFrictionLearner(task.lctx, kappa_f=kappa_f, patience_sigma=5, max_iterations_n=n_max)
    res, secs = learn(task, rule, n_max + 1)
    print_trials(res)
    r = rule.result()
    print(f"  stop: {res.stop_reason}; {len(res.trials)} trials in {secs:.1f} s")
    print(f"  optimal iteration k_opt = {r['best_iteration']}: P = {r['P_best_nm']:.3f} N·m, "
          f"P(0) (no compensation) = {r['P_no_compensation_nm']:.3f} N·m, "
          f"ratio {r['P_ratio_best_to_no_compensation']:.3f} (acceptance: <= 0.5)")
    print("  learned F_p [η1 N·m·s/rad, η2 N·m, η3 N·m, η4 s/rad] per joint:")
    for j, row in enumerate(r["F_p_best"]):
        print(f"    joint {j + 1}: " + ", ".join(f"{x:8.3f}" for x in row))
    results["roveda_rule"] = {"trials": res.trials, "result": r, "stop_reason": res.stop_reason}
    rule_best = exponential_from_matrix(np.array(r["F_p_best"]))
    P_rule_best = r["P_best_nm"]

    header("Friction learning, Roveda rule with the mapped signal r = M̂ J⁻¹ M⁻¹ J⁻ᵀ E (our variant)")
    task_m = FrictionTask()
    rule_m = RovedaFrictionLearner(task_m.lctx, kappa_f=0.1, patience_sigma=5, max_iterations_n=n_max,
                                   signal="mapped")
    res_m, secs = learn(task_m, rule_m, n_max + 1)
    print_trials(res_m)
    rm = rule_m.result()
    best_PE = min(t["P_E"] for t in res_m.trials if not t["diverged"])
    print(f"  stop: {res_m.stop_reason}; best iteration {rm['best_iteration']} (by its own P); "
          f"min P_E {best_PE:.3f} N·m = {best_PE / res_m.trials[0]['P_E']:.3f} × P_E(0); {secs:.1f} s")
    results["roveda_rule_mapped"] = {"trials": res_m.trials, "result": rm}

    ls_models = {}
    for signal in ("mapped", "E"):
        header(f"Least squares on each trial's samples (beyond the paper), signal {signal}")
        task_ls = FrictionTask()
        ls = FrictionLeastSquaresLearner(task_ls.lctx, patience_sigma=5, max_iterations_n=min(n_max, 15),
                                         signal=signal)
        res_ls, secs = learn(task_ls, ls, min(n_max, 15) + 1)
        print_trials(res_ls)
        reach = next((t["iteration"] for t in res_ls.trials if t["P_E"] <= P_rule_best and not t["diverged"]),
                     None)
        rl = ls.result()
        print(f"  stop: {res_ls.stop_reason}; {secs:.1f} s")
        print(f"  iterations to reach the rule's best P_E ({P_rule_best:.3f} N·m): {reach}; "
              f"best iteration {rl['best_iteration']}")
        print("  fitted F_p (best) per joint:")
        for j, row in enumerate(rl["F_p_best"]):
            print(f"    joint {j + 1}: " + ", ".join(f"{x:8.3f}" for x in row))
        results[f"least_squares_{signal}"] = {"trials": res_ls.trials, "result": rl,
                                              "iterations_to_rule_best": reach}
        ls_models[signal] = exponential_from_matrix(np.array(rl["F_p_best"]))

    header("Tracking with the learned friction (V-A task), compared with least-squares identifications")
    estimates = {"none": None,
                 "Table IV (paper's LS identification, as printed)": ViscousCoulomb.roveda_table_iv(),
                 "Roveda rule, best iteration": rule_best,
                 "least squares (mapped), best": ls_models["mapped"]}
    ident = identification_friction()
    if isinstance(ident, str):
        print(f"  identification helper's LS friction: not available ({ident})")
    else:
        estimates["identification helper's LS friction (Table III excitation)"] = ident
    estimates["TRUE Table I friction (diagnostic only)"] = Exponential.roveda_table_i()
    task = FrictionTask()
    table = {}
    for name, fr in estimates.items():
        m = tracking(task.run(fr))
        table[name] = m
        print(f"  {name:62s} {m['status']:8s} pos rms {m['pos_rms_mm']:7.3f} mm  "
              f"max {m['pos_max_mm']:7.3f} mm  x rms {m['x_rms_mm']:7.3f} mm  "
              f"rot rms {m['rot_rms_mrad']:7.2f} mrad  P_E {m['P_E']:8.3f} N·m")
    results["tracking"] = table
    out["friction"] = results
    return rule_best, ls_models["mapped"]


def identification_friction():
    """Viscous + Coulomb friction identified by the identification helper's least squares (if present):
    Table III excitation (Roveda eq. (27)) on the TRUE plant, exact derivatives, 1 N·m torque noise."""
    try:
        from impctl.identification.data import simulate_inverse_dynamics
        from impctl.identification.least_squares import identify
        from impctl.references import SumOfCosinesReference
    except ImportError as exc:
        return f"import failed: {exc}"
    try:
        robot = ur10()
        plant_robot = robot.perturbed(mass_scale=MASS_SCALE)
        rng = np.random.default_rng(5)
        ref = SumOfCosinesReference.roveda("III", q_start(robot), phase=rng.uniform(0, 2 * np.pi, 6))
        t = np.arange(0.0, 60.0, CONTROL_DT)
        Q, V, A = ref.sample_many(t)
        data = simulate_inverse_dynamics(plant_robot, Q, V, A, t=t, friction=Exponential.roveda_table_i(),
                                         rng=rng, torque_noise_nm=1.0)
        res = identify(data, robot, friction="viscous_coulomb", armature=True)
        fr = res.friction_model()
        print("  identification helper's LS friction: viscous "
              + ", ".join(f"{x:.2f}" for x in fr.viscous) + " N·m·s/rad; coulomb "
              + ", ".join(f"{x:.2f}" for x in fr.coulomb) + " N·m")
        return fr
    except Exception as exc:  # the helper's API is still moving: report, do not fail the benchmark
        return f"{type(exc).__name__}: {exc}"


# ------------------------------------------------------------------------------------------- force


def force_task(k_p, plant_friction=None, compensation=None, m_p=5.0, xi_e=0.05, gap=0.005):
    robot = ur10()
    q0 = q_start(robot)
    p0 = tool_position(robot, q0)
    ref = CycloidalReference(p0, p0 + np.array([H_M, 0.0, 0.0]), T_S, t0=T0_S)
    duration = 10.0
    env = MassSpringDamperPlane(m_p, k_p, 2.0 * xi_e * math.sqrt(k_p * m_p), p0 + np.array([gap, 0.0, 0.0]),
                                [-1.0, 0.0, 0.0], contact_stiffness_npm=1e5, contact_damping_nspm=50.0)
    plant = Plant(robot.perturbed(mass_scale=MASS_SCALE), friction=plant_friction,
                  torque_limit_nm=robot.effort_limit, friction_integration=FRICTION_INTEGRATION)
    sim = Simulator(plant, env, physics_dt_s=PHYSICS_DT, control_dt_s=CONTROL_DT,
                    actuator=Actuator(6, ACTUATION_DELAY))
    ctx, lctx = contexts(robot, ref, duration, q0)
    ctx = dataclasses.replace(ctx, friction=compensation)
    ctrl = RovedaForceTrackingImpedance(ctx)     # V-B: M 10, K [100×3, 10×3], f^d 10 N, contact at 5 N
    lrn = RovedaForceTrackingLearner(lctx)        # G_Gp 1, G_ξ 10, Gp(1) 1, ξ(1) 1, Remark 3 exits
    return sim, ctrl, lrn, ref, q0, duration


def settling(tr):
    """Time from contact detection until the force stays within ±5 % of f^d (s; inf if never)."""
    f = tr.info["contact_force"]
    i0 = int(np.argmax(tr.info["in_contact"] > 0.5))
    outside = np.flatnonzero(np.abs(f[i0:] - 10.0) > 0.5)
    if outside.size == 0:
        return {"settle_s": 0.0}
    last = i0 + int(outside[-1]) + 1
    return {"settle_s": float(tr.t[last] - tr.t[i0]) if last < len(f) else math.inf}


def part_force(out, quick, compensation=None):
    stiffnesses = (5e3,) if quick else (1e3, 5e3, 2e4)
    cases = [("plant without friction", None, None)]
    if compensation is not None:
        cases.append(("plant with Table I friction, compensated by the rule's learned F_p",
                      Exponential.roveda_table_i(), compensation))
    res_all = {}
    for label, pf, comp in cases:
        header(f"Force tracking (V-B), {label}: plate m_p = 5 kg, ξ_e = 0.05, contact 1e5 N/m in series")
        for k_p in stiffnesses:
            sim, ctrl, lrn, ref, q0, dur = force_task(k_p, pf, comp)
            t0 = time.perf_counter()
            def run_trial(k, rng, trial_rng, sim=sim, ctrl=ctrl, ref=ref, q0=q0, dur=dur):
                return sim.run(ctrl, ref, q0, duration_s=dur, rng=rng)

            res = run_trials(run_trial, ctrl, lrn, StopRule(max_trials=8), seed=0, trial_metrics=settling)
            secs = time.perf_counter() - t0
            k_eff = k_p * 1e5 / (k_p + 1e5)
            print(f"  k_p = {k_p:7.0f} N/m (static K_e with the contact spring {k_eff:7.0f} N/m): "
                  f"{res.stop_reason} ({secs:.1f} s)")
            def fmt(x, spec):
                return "none" if x is None else format(x, spec)   # a diverged trial has no figures

            for rec in res.trials:
                g = rec.get
                print(f"    trial {rec['k']} ({rec['status']}): Gp {fmt(g('Gp'), '6.3f')}  ξ {fmt(g('xi'), '7.3f')}  "
                      f"ξ_c {fmt(g('xi_c'), '6.3f')} ({g('n_peaks')} peaks)  f_s {fmt(g('f_s'), '7.3f')} N  "
                      f"f_max {fmt(g('f_max'), '7.3f')} N  P_Gp {fmt(g('P_Gp'), '+.4f')}  "
                      f"P_ξ {fmt(g('P_xi'), '+.4f')}  settles (±5 % of f^d) "
                      f"{fmt(g('settle_s'), '.2f')} s after contact")
            done = "exit conditions met" in res.stop_reason
            last = res.trials[-1]
            p_gp = None if last.get("P_Gp") is None else abs(last["P_Gp"])
            p_xi = None if last.get("P_xi") is None else abs(last["P_xi"])
            res_all[f"{label} | k_p={k_p:g}"] = {
                "trials": res.trials, "trials_to_exit": len(res.trials) if done else None,
                "final_abs_P_Gp": p_gp, "final_abs_P_xi": p_xi}
            print(f"    -> trials needed: {len(res.trials) if done else 'not within 8'}; final |P_Gp| = "
                  f"{fmt(p_gp, '.4f')} (paper achieved 0.05), |P_ξ| = {fmt(p_xi, '.4f')} "
                  f"(paper achieved 0.025)")
    out["force"] = res_all


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", choices=("all", "setup", "friction", "force"), default="all")
    ap.add_argument("--quick", action="store_true", help="fewer iterations, one stiffness")
    ap.add_argument("--json", help="also write the figures to this JSON file")
    ap.add_argument("--kappa-f", type=float, default=0.1, help="κ_f of the Roveda rule (V-A: 0.01-0.1)")
    ap.add_argument("--armature", type=float, default=0.0, help="armature added to every joint (kg·m²)")
    ap.add_argument("--physics-dt", type=float, default=0.001, help="physics step (s)")
    ap.add_argument("--friction-integration", choices=("implicit", "explicit"), default="implicit")
    ap.add_argument("--actuation-delay", type=int, default=1, help="actuation delay (control periods)")
    args = ap.parse_args(argv)
    global ARMATURE, PHYSICS_DT, FRICTION_INTEGRATION, ACTUATION_DELAY
    ARMATURE, PHYSICS_DT = args.armature, args.physics_dt
    FRICTION_INTEGRATION, ACTUATION_DELAY = args.friction_integration, args.actuation_delay
    out: dict = {"control_dt_s": CONTROL_DT, "physics_dt_s": PHYSICS_DT, "armature_kgm2": ARMATURE,
                 "friction_integration": FRICTION_INTEGRATION, "actuation_delay_steps": ACTUATION_DELAY,
                 "plant_mass_scale": MASS_SCALE, "reference": {"h_m": H_M, "T_s": T_S, "t0_s": T0_S}}
    t0 = time.perf_counter()
    if args.part in ("all", "setup"):
        part_setup(out)
    comp = None
    if args.part in ("all", "friction"):
        comp, _ = part_friction(out, args.quick, args.kappa_f)
    if args.part in ("all", "force"):
        part_force(out, args.quick, comp)
    print(f"\ntotal {time.perf_counter() - t0:.1f} s")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1,
                      default=lambda o: o.tolist() if isinstance(o, np.ndarray) else str(o))


if __name__ == "__main__":
    main()
