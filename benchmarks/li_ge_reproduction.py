"""Li/Ge NN learning impedance control vs the high-gain learning baseline "[16]": acceptance figures.

Runs (30 trials × 1 s at 1 kHz each, Simulator + controller + learner through
``impctl.learning.runner.run_trials``, the values of scenarios/li_ge_*.yaml):

* planar 2-DoF arm, section 4, free space and the soft wall, gravity normal to the plane
  (the scenarios' choice) — NN literal, NN literal without the switching term, NN engineered,
  baseline [16] (sign), baseline with a smooth threshold (saturation);
* the same with gravity in the plane (vertical plane, [0, −9.81, 0]) — NN engineered, baseline;
* UR10 in joint space (scenarios/li_ge_ur10_joint.yaml) — NN engineered, baseline.

Printed: max_t ‖w‖ over the trials (eq. (8), N·m), the k = 1, 10, 30 table (max/RMS ‖w‖,
max position error, torque total variation), the ratio max‖w‖(30)/max‖w‖(1), the TV ratio
NN/baseline at k = 30 and at a matched impedance error. ``--save DIR`` writes trials 1, 10, 30
of each planar run to DIR/<run>.npz (impctl.trajectory.save_trajectories) for the Figs. 2–9 plots.

Usage: .venv/bin/python benchmarks/li_ge_reproduction.py [--trials 30] [--save DIR] [--only planar|ur10]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from impctl.controllers.base import ControllerContext
from impctl.controllers.li_ge import (
    LiGeHighGainBaseline,
    LiGeHighGainBaselineJoint,
    LiGeNNImpedance,
    LiGeNNImpedanceJoint,
)
from impctl.learning.base import LearnerContext
from impctl.learning.li_ge import LiGeHighGainLearner, LiGeNNLearner
from impctl.learning.runner import StopRule, run_trials
from impctl.metrics import torque_total_variation
from impctl.model import load_robot
from impctl.references import QuinticReference
from impctl.sim.contact import FreeSpace, SpringDamperPlane
from impctl.sim.plant import Plant
from impctl.sim.sensors import ForceTorqueSensor
from impctl.sim.simulator import Simulator
from impctl.trajectory import save_trajectories

HORIZONTAL = (0.0, 0.0, -9.81)  # gravity normal to the plane of motion (the scenarios' choice)
VERTICAL = (0.0, -9.81, 0.0)  # gravity in the plane of motion
Q0_PLANAR = np.array([-np.pi / 3, 2 * np.pi / 3])
SEED = 0

# section 4 (both methods)
PLANAR_COMMON = dict(
    md=0.1,
    cd=8.0,
    gd=8.0,
    feedback_gain=1.0,
    lambda_root="small",
    task_axes=("x", "y"),
)
NN_LITERAL = (
    dict(centres="paper", centre_value=0.1, sigma2=1.0, n_nodes=10, switching="sign"),
    dict(s_m=0.33, s_c=0.25, s_g=0.33, s_b=0.67, law="current"),
)
NN_LITERAL_NO_SWITCH = (NN_LITERAL[0], {**NN_LITERAL[1], "s_b": None})
NN_ENGINEERED = (
    dict(
        centres="trajectory", centre_width=1.0, n_nodes=10, switching="saturation", boundary_layer_radps=0.5
    ),
    dict(
        s_m=0.33,
        s_c=0.25,
        s_g=0.33,
        s_b=0.67,
        law="previous",
        lead_steps=5,
        q_filter_cutoff_hz=20.0,
        gain_bound=1.0,
    ),
)
BASELINE = (dict(switching="sign"), dict(rate=0.04, law="current"))
BASELINE_SMOOTH = (dict(switching="saturation", boundary_layer_radps=0.05), dict(rate=0.04, law="current"))

UR10_K = np.array([300.0, 300.0, 150.0, 2.0, 2.0, 0.3])
UR10_MD = np.array([1.0, 1.0, 0.5, 0.05, 0.05, 0.005])
UR10_COMMON = dict(
    md=UR10_MD,
    cd=20 * UR10_MD,
    gd=20 * UR10_MD,
    feedback_gain=UR10_K,
    lambda_root="small",
)
UR10_NN = (
    dict(centres="trajectory", n_nodes=10, switching="saturation", boundary_layer_radps=0.5),
    dict(
        s_m=0.0033,
        s_c=0.0025,
        s_g=0.0033,
        s_b=None,
        law="previous",
        lead_steps=5,
        q_filter_cutoff_hz=20.0,
        gain_bound=UR10_K,
    ),
)
UR10_BASELINE = (dict(switching="sign"), dict(rate=0.04, law="current"))


def run_learning(
    robot_name,
    gravity,
    q0,
    reference,
    duration_s,
    contact,
    method,
    params,
    common,
    trials,
    tool_frame,
    keep=(1, 10, 30),
    dt=1e-3,
):
    """One learning run; returns (per-trial records, kept trajectories, wall time s)."""
    robot = load_robot(robot_name, tool_frame=tool_frame, gravity_mps2=gravity)
    n = robot.nv
    n_steps = int(round(duration_s / dt))
    ctx = ControllerContext(
        model=None,
        friction=None,
        control_dt_s=dt,
        tool_frame=tool_frame,
        reference=reference,
        duration_s=duration_s,
        n_steps=n_steps,
        nq=n,
        nv=n,
        q0=q0,
        kinematics=robot,
    )
    lctx = LearnerContext(
        model=None,
        control_dt_s=dt,
        n_steps=n_steps,
        nq=n,
        nv=n,
        reference=reference,
        tool_frame=tool_frame,
        duration_s=duration_s,
        rng=np.random.default_rng([SEED, 0xC0FFEE]),
    )
    ctrl_params, learn_params = params
    joint = reference.space == "joint"
    if method == "nn":
        cls = LiGeNNImpedanceJoint if joint else LiGeNNImpedance
        controller = cls(ctx, **common, **ctrl_params)
        learner = LiGeNNLearner(lctx, **learn_params)
    else:
        cls = LiGeHighGainBaselineJoint if joint else LiGeHighGainBaseline
        controller = cls(ctx, **common, **ctrl_params)
        learner = LiGeHighGainLearner(lctx, **learn_params)
    plant = Plant(robot, torque_limit_nm=robot.effort_limit, contact_frame=tool_frame)
    if contact:
        # Li/Ge section 4: f_x = K_e (x − x0), x0 = 0.2 m, K_e = 2 (1 + 0.5 Δ) N/m, force noise U(±0.01 N)
        env = SpringDamperPlane(2.0, 0.0, [0.2, 0.0, 0.0], [-1.0, 0.0, 0.0])
        sensor = ForceTorqueSensor(noise_n=0.01, noise="uniform", dt_s=dt)
    else:
        env, sensor = FreeSpace(), ForceTorqueSensor(dt_s=dt)
    sim = Simulator(plant, env, physics_dt_s=dt, control_dt_s=dt, force_sensor=sensor)

    def run_trial(k, rng, trial_rng):
        scale = float(trial_rng.uniform(1.0, 1.5)) if contact else 1.0
        return sim.run(
            controller,
            reference,
            q0,
            duration_s=duration_s,
            rng=rng,
            env_stiffness_scale=scale,
            metadata={"trial": k, "env_stiffness_scale": scale},
        )

    t0 = time.perf_counter()
    result = run_trials(
        run_trial,
        controller,
        learner,
        StopRule(max_trials=trials),
        seed=SEED,
        trial_metrics=lambda tr: {"torque_tv_nm": torque_total_variation(tr.tau) if len(tr) > 1 else 0.0},
        retain=lambda k, best: set(keep),
    )
    return result, time.perf_counter() - t0


def planar_reference():
    return QuinticReference([0.2, 0.0, 0.0], [0.3, 0.0, 0.0], 1.0, space="cartesian")  # Li/Ge eq. (43)


def fmt_curve(values):
    return " ".join(f"{v:.3g}" for v in values)


def summarise(tag, result, wall, pos_key):
    trials = result.trials
    w = [t.get("impedance_error_max_nm", np.nan) for t in trials]
    out = {
        "run": tag,
        "trials_run": len(trials),
        "status": result.status,
        "stop_reason": result.stop_reason,
        "w_max_curve_nm": w,
        "wall_time_s": wall,
    }
    print(f"\n== {tag}   ({len(trials)} trials, {wall:.1f} s, {result.stop_reason})")
    if trials[-1]["status"] != "ok":
        print(f"   {trials[-1].get('message', '')}")
    print(f"   max|w| per trial (N m): {fmt_curve(w)}")
    print(f"   {'k':>3} {'max|w| Nm':>11} {'rms|w| Nm':>11} {'max pos err':>12} {'torque TV Nm':>13}")
    for k in (1, 10, 30):
        if k <= len(trials):
            t = trials[k - 1]
            print(
                f"   {k:>3} {t.get('impedance_error_max_nm', np.nan):>11.4g}"
                f" {t.get('impedance_error_rms_nm', np.nan):>11.4g}"
                f" {t.get(pos_key, np.nan):>12.4g} {t.get('torque_total_variation_nm', np.nan):>13.4g}"
            )
    if len(trials) >= 2 and trials[-1]["status"] == "ok":
        ratio = w[-1] / w[0]
        out["w_ratio_last_first"] = ratio
        print(
            f"   max|w|(k={len(trials)}) / max|w|(k=1) = {ratio:.4f}  "
            f"({'PASS' if ratio <= 0.1 else 'FAIL'} <= 0.10)"
        )
    out["tv_curve_nm"] = [t.get("torque_total_variation_nm", np.nan) for t in trials]
    return out


def tv_comparison(nn, base, label):
    """TV ratio NN/baseline at the last trial, and at a matched impedance error."""
    wn, wb = np.array(nn["w_max_curve_nm"]), np.array(base["w_max_curve_nm"])
    tn, tb = np.array(nn["tv_curve_nm"]), np.array(base["tv_curve_nm"])
    k = min(len(wn), len(wb))
    ratio = tn[k - 1] / tb[k - 1]
    print(
        f"\n-- {label}: at k = {k}: TV NN {tn[k - 1]:.4g} N m, baseline {tb[k - 1]:.4g} N m, "
        f"ratio {ratio:.4f} ({'PASS' if ratio <= 0.5 else 'FAIL'} <= 0.5); "
        f"max|w| NN {wn[k - 1]:.4g}, baseline {wb[k - 1]:.4g} N m"
    )
    kb = int(np.nanargmin(wb))
    match = np.nonzero(wn <= wb[kb])[0]
    out = {
        "tv_ratio_last": float(ratio),
        "baseline_best_trial": kb + 1,
        "baseline_best_w_nm": float(wb[kb]),
        "baseline_best_tv_nm": float(tb[kb]),
    }
    if len(match):
        kn = int(match[0])
        print(
            f"   matched error: baseline's best trial k = {kb + 1} "
            f"(max|w| {wb[kb]:.4g} N m, TV {tb[kb]:.4g} N m); "
            f"NN first reaches it at k = {kn + 1} (max|w| {wn[kn]:.4g} N m, TV {tn[kn]:.4g} N m): "
            f"TV ratio {tn[kn] / tb[kb]:.4f}"
        )
        out.update({"nn_matched_trial": kn + 1, "tv_ratio_matched": float(tn[kn] / tb[kb])})
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--trials", type=int, default=30)
    parser.add_argument("--save", type=Path, default=None, help="directory for trials 1, 10, 30 (.npz)")
    parser.add_argument("--json", type=Path, default=None, help="write all figures to this JSON file")
    parser.add_argument("--only", choices=("planar", "ur10"), default=None)
    args = parser.parse_args()
    figures = {"planar": {}, "ur10": {}, "comparisons": {}}
    keep = (1, 10, args.trials)

    if args.only in (None, "planar"):
        runs = [
            ("nn_literal", "nn", NN_LITERAL, HORIZONTAL),
            ("nn_literal_no_switching", "nn", NN_LITERAL_NO_SWITCH, HORIZONTAL),
            ("nn_engineered", "nn", NN_ENGINEERED, HORIZONTAL),
            ("baseline", "hg", BASELINE, HORIZONTAL),
            ("baseline_smooth", "hg", BASELINE_SMOOTH, HORIZONTAL),
            ("nn_engineered_vertical", "nn", NN_ENGINEERED, VERTICAL),
            ("baseline_vertical", "hg", BASELINE, VERTICAL),
        ]
        for case in ("free", "contact"):
            for name, method, params, gravity in runs:
                tag = f"planar {case} {name}"
                result, wall = run_learning(
                    "planar_2dof",
                    gravity,
                    Q0_PLANAR,
                    planar_reference(),
                    1.0,
                    case == "contact",
                    method,
                    params,
                    PLANAR_COMMON,
                    args.trials,
                    "ee",
                    keep=keep,
                )
                figures["planar"][f"{case}/{name}"] = summarise(
                    tag, result, wall, "task_position_error_max_m"
                )
                if args.save is not None:
                    args.save.mkdir(parents=True, exist_ok=True)
                    save_trajectories(
                        args.save / f"li_ge_{case}_{name}.npz",
                        {f"trial_{k:03d}": tr for k, tr in sorted(result.trajectories.items())},
                    )
            for nn, base, label in (
                ("nn_engineered", "baseline", f"{case}, gravity normal to the plane"),
                ("nn_engineered", "baseline_smooth", f"{case}, vs baseline with saturation"),
                ("nn_engineered_vertical", "baseline_vertical", f"{case}, vertical plane"),
            ):
                figures["comparisons"][f"{case}/{nn}/{base}"] = tv_comparison(
                    figures["planar"][f"{case}/{nn}"], figures["planar"][f"{case}/{base}"], label
                )

    if args.only in (None, "ur10"):
        robot = load_robot("ur10")
        q0 = robot.q_home.copy()
        ref = QuinticReference(q0, q0 + np.array([0.3, -0.3, 0.3, 0.3, 0.3, 0.3]), 1.0, space="joint")
        for name, method, params in (("nn_engineered", "nn", UR10_NN), ("baseline", "hg", UR10_BASELINE)):
            result, wall = run_learning(
                "ur10",
                (0.0, 0.0, -9.81),
                q0,
                ref,
                1.2,
                False,
                method,
                params,
                UR10_COMMON,
                args.trials,
                "tool0",
                keep=keep,
            )
            figures["ur10"][name] = summarise(
                f"UR10 joint space {name}", result, wall, "task_position_error_max_rad"
            )
        figures["comparisons"]["ur10"] = tv_comparison(
            figures["ur10"]["nn_engineered"], figures["ur10"]["baseline"], "UR10 joint space"
        )
    if args.json is not None:
        args.json.write_text(json.dumps(figures, indent=1, default=float) + "\n")


if __name__ == "__main__":
    main()
