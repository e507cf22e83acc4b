"""UR10 identification against plants OUTSIDE the regressor's model class (issue #16).

The truth: the UR10 of example-robot-data perturbed as in scenarios/ur10_identification.yaml
(masses, CoMs, inertias ×1.2, armature 1.5/1.5/0.6/0.2/0.2/0.2 kg·m²), following Roveda eq. (27)
with Table III (training, 60 s) and Table V (validation, 60 s, another random phase); logged at
125 Hz (q_m and τ_m only, current noise 0.1 A × k_t 12.7 N·m/A = 1.27 N·m); velocities and
accelerations from the 10 Hz zero-phase filtered positions, as the bundled scenario does. Plant
variants (friction magnitudes those of the scenario: viscous 75/60/30/8/15/12 N·m·s/rad, Coulomb
20/18/10/2.5/2.8/1.5 N·m):

  viscous_coulomb   the regressor's own family (tanh, v_s = 0.01 rad/s): the in-class control
  stribeck          Coulomb + static excess 0.6 F_c fading at v_s = 0.08 rad/s (Roveda eq. (25)
                    Stribeck reading), sign smoothed at 1e-3 rad/s instead of 1e-2
  lugre             LuGre: σ0 = F_c / 2 mrad, σ1 = 2√(σ0 J_a), σ2 = viscous, F_s = 1.6 F_c,
                    v_s = 0.08 rad/s (dynamic: pre-sliding hysteresis)
  stribeck+elastic  stribeck + joint elasticity k = 2e4/2e4/1e4/3e3/3e3/3e3 N·m/rad (encoder
                    on the motor side)
  stribeck+ripple   stribeck + torque ripple 1.5/1.5/0.8/0.3/0.3/0.3 N·m, 5 cycles per rad

For each plant every friction candidate is fitted (WLS, armature identified) and the automatic
selection (lowest validation RMS, impctl.identification.selection) is printed with:
validation RMS against the filtered torques (as the pipeline reports) AND against the RAW
torques (as Roveda Table VI), and the rigid-body error against the truth: the RMS over the
validation motion of τ_rb(β̂) − τ_rb(β_true) (inertial base parameters only, the same
regressor), relative to the RMS of τ_rb(β_true), and the median relative error of the inertial
base parameters larger than 1 % of the largest.

    .venv/bin/python benchmarks/identification_out_of_class.py [--duration 60] [--seed 0]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time

import numpy as np
import pinocchio as pin

from impctl.friction import Exponential, ViscousCoulomb
from impctl.identification import roveda_excitation, roveda_table_ii_nominal
from impctl.identification.regressor import build_regressor
from impctl.identification.selection import select_friction_model
from impctl.identification.synthetic import LuGre, TorqueRipple, simulate_measurements, to_identification_data
from impctl.model import load_robot

ARMATURE = np.array([1.5, 1.5, 0.6, 0.2, 0.2, 0.2])
VISCOUS = np.array([75.0, 60.0, 30.0, 8.0, 15.0, 12.0])
COULOMB = np.array([20.0, 18.0, 10.0, 2.5, 2.8, 1.5])
K_JOINT = np.array([2e4, 2e4, 1e4, 3e3, 3e3, 3e3])
RIPPLE = TorqueRipple(np.array([1.5, 1.5, 0.8, 0.3, 0.3, 0.3]), np.full(6, 5.0), np.linspace(0, 2.5, 6))
SIGMA_I, K_T = 0.1, 12.7


def truth_robot():
    ur10 = load_robot("ur10")
    true = ur10.perturbed(mass_scale=[1.0, 1.08, 0.93, 1.05, 0.95, 1.2],
                          com_offset_m=[[0, 0, 0], [0.01, 0, -0.02], [0, 0.005, 0.015], [0, 0.003, 0],
                                        [0.002, 0, 0.004], [0, 0, 0.01]], inertia_scale=1.2)
    m = pin.Model(true.model)
    m.armature = ARMATURE
    return ur10, dataclasses.replace(true, model=m)


def plants():
    vc = ViscousCoulomb(viscous=VISCOUS, coulomb=COULOMB, smoothing_velocity=1e-2)
    st = Exponential(eta1=VISCOUS, eta2=1.6 * COULOMB, eta3=COULOMB, eta4=np.full(6, 1 / 0.08),
                     smoothing_velocity=1e-3)
    sigma0 = COULOMB / 2e-3
    lg = LuGre(sigma0=sigma0, sigma1=2 * np.sqrt(sigma0 * ARMATURE), sigma2=VISCOUS, coulomb=COULOMB,
               static=1.6 * COULOMB, stribeck_velocity=np.full(6, 0.08))
    return {
        "viscous_coulomb": {"friction": vc},
        "stribeck": {"friction": st},
        "lugre": {"friction": lg},
        "stribeck+elastic": {"friction": st, "joint_stiffness_nmprad": K_JOINT},
        "stribeck+ripple": {"friction": st, "ripple": RIPPLE},
    }


def rigid_body_error(res, truth, nominal, val):
    """(relative RMS of the inertial-model torque error on the validation motion, median rel. base error)."""
    s = res.structure
    inertial = s.independent < s.layout.friction_slice.start
    beta_true = s.base_parameters(s.layout.parameter_vector(truth, None))[inertial]
    beta_hat = res.base_params[: len(s.independent)][inertial]
    Wb = s.base_regressor(build_regressor(nominal, s.layout, val.q, val.v, val.a))[..., inertial]
    e = np.einsum("tjp,p->tj", Wb, beta_hat - beta_true)
    ref = np.einsum("tjp,p->tj", Wb, beta_true)
    rel_torque = float(np.sqrt(np.mean(e**2)) / np.sqrt(np.mean(ref**2)))
    big = np.abs(beta_true) > 0.01 * np.abs(beta_true).max()
    rel_param = float(np.median(np.abs(beta_hat[big] - beta_true[big]) / np.abs(beta_true[big])))
    return rel_torque, rel_param


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=60.0, help="training and validation length (s)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    nominal_urdf, truth = truth_robot()
    nominal = roveda_table_ii_nominal(nominal_urdf)
    rng = np.random.default_rng(args.seed)
    ph_train, ph_val = rng.uniform(0, 2 * math.pi, (2, 6))
    ref_train = roveda_excitation("III", truth.q_home, ph_train)
    ref_val = roveda_excitation("V", truth.q_home, ph_val)
    sigma = SIGMA_I * K_T
    print(f"UR10, Table III / V, {args.duration:g} s each at 125 Hz, current noise σ = {sigma:.2f} N·m, "
          f"10 Hz zero-phase filter; WLS, armature identified; seed {args.seed}")
    summary = []
    for name, spec in plants().items():
        t0 = time.perf_counter()
        noise_rng = np.random.default_rng([args.seed, len(summary)])
        logs = [simulate_measurements(truth, ref, args.duration, 125.0, rng=noise_rng, current_noise_a=SIGMA_I,
                                      k_t_nmpa=K_T, **spec) for ref in (ref_train, ref_val)]
        (train, _), (val, val_raw) = (to_identification_data(lg) for lg in logs)
        sel = select_friction_model(train, val, nominal, armature=True, method="wls")
        print(f"\n== plant: {name}  ({time.perf_counter() - t0:.1f} s)")
        print(f"  {'fitted friction':24s} {'params':>6s} {'BIC':>10s} {'val. RMS filt.':>14s} "
              f"{'val. RMS raw':>12s} {'rigid-body err':>14s} {'median |Δβ|/β':>13s}")
        for label, s in sel.scores.items():
            res = sel.results[label]
            raw_rms = float(np.sqrt(np.mean((val_raw - res.predict_data(val)) ** 2)))
            rb, rp = rigid_body_error(res, truth, nominal_urdf, val)
            mark = "  <- chosen" if label == sel.chosen else ""
            mark += " (BIC's too)" if label == sel.chosen_by_bic and label == sel.chosen else (
                "  <- BIC" if label == sel.chosen_by_bic else "")
            print(f"  {label:24s} {s['n_parameters']:6d} {s['bic']:10.0f} {s['validation_rms_nm']:14.3f} "
                  f"{raw_rms:12.3f} {100 * rb:13.1f}% {100 * rp:12.1f}%{mark}")
            if label == sel.chosen:
                summary.append((name, label, sel.chosen_by_bic, s["validation_rms_nm"], raw_rms, rb, rp))
    print(f"\nSummary (automatic selection by validation RMS; noise floor on raw torques ≈ {sigma:.2f} N·m)")
    print(f"  {'plant':18s} {'chosen':24s} {'BIC would pick':24s} {'filt. RMS':>9s} {'raw RMS':>8s} "
          f"{'rigid-body err':>14s} {'median |Δβ|/β':>13s}")
    for name, label, bic, vf, vr, rb, rp in summary:
        print(f"  {name:18s} {label:24s} {bic:24s} {vf:9.3f} {vr:8.3f} {100 * rb:13.1f}% {100 * rp:12.1f}%")


if __name__ == "__main__":
    main()
