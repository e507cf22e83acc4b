"""Jung & Hsia NN-compensated robust impedance control: the acceptance table of issue #10.

Every run is a bundled scenario (scenarios/jung_hsia_*.yaml) with ``--set``-style overrides, run
through impctl.experiment.run_scenario (the same path as ``impctl run``); baselines run in the same
process on the same scenario. Forces are the TRUE contact forces (the controller sees the noisy
sensor); positions the plant's tool positions.

Sections (``--only``):
  free     PUMA 560, free-space circle, masses ±30 %, no friction model, 60 s: RMS ‖v‖ and RMS
           ‖x_d − x‖ over 50–60 s for no compensator, NN (literal: η = 0.01, 10 hidden, spacing 1),
           integral of v (γ_I = 35 and 150 1/s), NN frozen after 30 s; the same for a slow-learning
           NN (η = 1e-4, α = 0.9, 30 hidden, spacing 100 ms). Learning time: first 4 s window whose
           RMS ‖v‖ is within 1.5× of the 50–60 s value.
  wall     Fig. 9 task, k_e ∈ {1e3, 1e4, 1e5} N/m, true k_e = 0.3× and 3× the controller's guess,
           sensor noise 0.5 N: mean force error over 20–30 s (% of f_d) and RMS (N) with the k̂_e
           reference (27)/(29) vs the fixed x_r of (22)–(23); plus no compensator and wrong x_e.
  varying  stiffness patches 5e4 ↔ 5e3 N/m every 2 s, 60 s: settling time after each change (the
           50 ms causal mean of the force error back inside ±5 % f_d and staying there 0.25 s),
           and the boundedness of ‖w‖, |Φ|, |τ|, k̂_e (first vs last 10 s).
  ur10     the UR10 scenario: estimated vs fixed vs no NN.
  variants seeds, sensor noise 2 N, faster circle, ±50 % masses, 2 kg payload, k_e 300 and 3e5,
           wrong x_e (±2 mm), joint-velocity noise.

Usage: OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/jung_hsia_reproduction.py [--only free,wall,...]
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from impctl.experiment import run_scenario
from impctl.scenario import load_scenario
from impctl.sim.contact import VaryingStiffnessPlane

FREE, WALL, VARYING, UR10 = ("jung_hsia_free", "jung_hsia_wall", "jung_hsia_varying_ke", "jung_hsia_ur10")
SLOW_NN = ["controller.params.learning_rate=0.0001", "controller.params.momentum=0.9",
           "controller.params.n_hidden=30", "controller.params.input_spacing_steps=100",
           "controller.params.weight_scale=3.0"]
T0 = time.time()


def log(msg: str) -> None:
    print(f"[{time.time() - T0:6.0f} s] {msg}", file=sys.stderr, flush=True)


# the bundled scenarios are short (they run in the test suite); the benchmark runs them longer
DURATION_S = {FREE: 60.0, WALL: 30.0, VARYING: 60.0, UR10: 20.0}


def run(name: str, overrides=(), label: str = ""):
    t = time.time()
    overrides = [f"simulation.duration_s={DURATION_S[name]}", *overrides]
    sc = load_scenario(name, overrides=list(overrides))
    tr = run_scenario(sc, None, viewer=False, plots=False).trajectories[""]
    log(f"{name} {label or ' '.join(overrides)}: {tr.status} ({time.time() - t:.0f} s)")
    return sc, tr


def _window(tr, a, b):
    return (tr.t >= a) & (tr.t < b)


def _rms(x):
    return float(np.sqrt(np.mean(np.square(x)))) if len(x) else float("nan")


def pressing_force(sc, tr):
    p = np.asarray(sc.resolved["controller"]["params"]["push_direction"], dtype=float)
    p /= np.linalg.norm(p)
    return -(tr.wrench_true[:, :3] @ p)


# ---------------------------------------------------------------------------------------------
def free_metrics(tr, a=50.0, b=60.0):
    m = _window(tr, a, b)
    v = np.linalg.norm(tr.info["training_signal"], axis=1)
    e = np.linalg.norm(tr.info["position_error"], axis=1)
    final = _rms(v[m])
    learn = None
    for s in np.arange(0.0, a, 1.0):
        w = _window(tr, s, s + 4.0)
        if _rms(v[w]) <= 1.5 * final:
            learn = s + 4.0
            break
    return {"v": final, "e_mm": 1e3 * _rms(e[m]), "learn_s": learn, "status": tr.status,
            "wn": float(np.max(tr.info["weight_norm"]))}


def section_free():
    print("\n## Free space (PUMA 560, masses ±30 %, no friction model): RMS over 50–60 s")
    runs = [
        ("none (plain impedance (3)-(4))", ["controller.params.compensator=none"]),
        ("NN literal (eta 0.01, 10 hidden, spacing 1)", []),
        ("integral of v, gamma_I = 35 1/s", ["controller.params.compensator=integral",
                                             "controller.params.integral_gain=35"]),
        ("integral of v, gamma_I = 150 1/s", ["controller.params.compensator=integral",
                                              "controller.params.integral_gain=150"]),
        ("NN literal, frozen after 30 s", ["controller.params.freeze_after_s=30"]),
        ("NN slow (eta 1e-4, alpha 0.9, 30 hidden, 100 ms)", SLOW_NN),
        ("NN slow, frozen after 30 s", SLOW_NN + ["controller.params.freeze_after_s=30"]),
    ]
    rows = []
    for label, ov in runs:
        sc, tr = run(FREE, ov, label)
        rows.append((label, free_metrics(tr)))
    base = rows[0][1]
    print(f"| {'compensator':50s} | status | RMS ‖v‖ m/s² | RMS ‖e‖ mm | none/this ‖v‖ | none/this ‖e‖ "
          "| learned by (s) |")
    print("|---|---|---|---|---|---|---|")
    for i, (label, r) in enumerate(rows):
        learns = i > 0 and "frozen" not in label   # a learning time means nothing for none / frozen
        learn = r["learn_s"] if learns and r["learn_s"] is not None else "-"
        print(f"| {label:50s} | {r['status']} | {r['v']:.4f} | {r['e_mm']:.3f} | {base['v'] / r['v']:.1f} | "
              f"{base['e_mm'] / r['e_mm']:.1f} | {learn} |")
    nn = rows[1][1]
    ok = base["v"] / nn["v"] >= 5 and base["e_mm"] / nn["e_mm"] >= 5
    print(f"\nacceptance (NN literal >= 5x better in RMS ‖v‖ AND RMS ‖e‖ than none): {'PASS' if ok else 'FAIL'}")
    return rows


# ---------------------------------------------------------------------------------------------
def wall_metrics(sc, tr, a, b):
    fd = sc.resolved["controller"]["params"]["target_force_n"]
    f = pressing_force(sc, tr)
    m = _window(tr, a, b)
    return {"err_pct": 100.0 * (float(np.mean(f[m])) - fd) / fd, "rms": _rms(f[m] - fd), "status": tr.status,
            "khat": float(np.nanmean(tr.info["stiffness_estimate"][m]))}


def section_wall():
    print("\n## Wall (Fig. 9 task), f_d = 20 N, sensor noise 0.5 N: force error over 20–30 s")
    print("| true k_e N/m | guess N/m (true/guess) | k̂_e reference: mean err % | RMS N | k̂_e N/m "
          "| fixed x_r: mean err % | RMS N |")
    print("|---|---|---|---|---|---|---|")
    worst = 0.0
    for ke in (1e3, 1e4, 1e5):
        for factor in (0.3, 3.0):
            guess = ke / factor
            ov = [f"environment.stiffness_npm={ke:.1f}", f"controller.params.stiffness_guess_npm={guess:.1f}"]
            sc, tr = run(WALL, ov)
            est = wall_metrics(sc, tr, 20.0, 30.0)
            sc2, tr2 = run(WALL, ov + ["controller.params.force_tracking=fixed"])
            fix = wall_metrics(sc2, tr2, 20.0, 30.0)
            worst = max(worst, abs(est["err_pct"]))
            print(f"| {ke:.0e} | {guess:.3g} ({factor}) | {est['err_pct']:+.3f} ({est['status']}) | {est['rms']:.3f} | "
                  f"{est['khat']:.4g} | {fix['err_pct']:+.2f} ({fix['status']}) | {fix['rms']:.3f} |")
    print(f"\nacceptance (|mean error| <= 2 % of f_d with the k̂_e reference, all six): "
          f"{'PASS' if worst <= 2.0 else 'FAIL'} (worst {worst:.3f} %)")
    print("\n| wall variant (k_e 1e4, guess 3.3e3) | mean err % | RMS N | k̂_e N/m | RMS tangential ‖e‖ mm |")
    print("|---|---|---|---|---|")
    for label, ov in [("as bundled", []),
                      ("no compensator (plain (3)-(4)) + k̂_e reference", ["controller.params.compensator=none"]),
                      ("x_e guess 2 mm short (offset 3 mm)", ["controller.params.surface_offset_m=0.003"]),
                      ("x_e guess 2 mm deep (offset 7 mm)", ["controller.params.surface_offset_m=0.007"])]:
        sc, tr = run(WALL, ov, label)
        r = wall_metrics(sc, tr, 20.0, 30.0)
        m = _window(tr, 20.0, 30.0)
        tang = _rms(np.linalg.norm(tr.info["position_error"][m][:, 1:], axis=1))
        print(f"| {label} | {r['err_pct']:+.3f} ({r['status']}) | {r['rms']:.3f} | {r['khat']:.4g} "
              f"| {1e3 * tang:.3f} |")


# ---------------------------------------------------------------------------------------------
def settle_times(sc, tr, band=0.05, hold_s=0.25, avg_s=0.05):
    fd = sc.resolved["controller"]["params"]["target_force_n"]
    f = pressing_force(sc, tr)
    env = sc.resolved["environment"]
    point = np.asarray(tr.tool_position[0]) + np.asarray(env["point_offset_m"])
    ke = VaryingStiffnessPlane(env["stiffness_npm"], env["boundaries_m"], env["along"], env["damping_nspm"],
                               point, env["normal"]).stiffness_along(tr.tool_position)
    dt = tr.t[1] - tr.t[0]
    n_avg, n_hold = int(round(avg_s / dt)), int(round(hold_s / dt))
    err = f - fd
    csum = np.concatenate(([0.0], np.cumsum(err)))
    causal = np.empty_like(err)
    for i in range(len(err)):
        j = max(0, i + 1 - n_avg)
        causal[i] = (csum[i + 1] - csum[j]) / (i + 1 - j)
    inside = np.abs(causal) <= band * fd
    changes = np.nonzero(np.diff(ke) != 0)[0] + 1
    out = []
    for c_i, i in enumerate(changes):
        end = changes[c_i + 1] if c_i + 1 < len(changes) else len(ke)
        if (end - i) * dt < 1.0:   # the run ends less than 1 s after this change
            continue
        settle = None
        for j in range(i, end - n_hold):
            if inside[j:j + n_hold].all():
                settle = (j - i) * dt
                break
        out.append((float(tr.t[i]), float(ke[i]), settle, float(np.max(np.abs(err[i:end])))))
    return out


def bounded(tr, a0=0.0, a1=10.0, b0=50.0, b1=60.0):
    first, last = _window(tr, a0, a1), _window(tr, b0, b1)
    rows = {}
    for key, series in (("weight norm", tr.info["weight_norm"]),
                        ("|Phi| m/s^2", np.abs(tr.info["nn_output"]).max(axis=1)),
                        ("|tau| N m", np.abs(tr.tau).max(axis=1)),
                        ("k_e_hat N/m", tr.info["stiffness_estimate"])):
        s = np.asarray(series, dtype=float)
        if not np.isfinite(s).any():
            continue
        rows[key] = (float(np.nanmax(s[first])) if first.any() else np.nan,
                     float(np.nanmax(s[last])) if last.any() else np.nan)
    return rows


def section_varying():
    print("\n## Varying k_e (patches 5e4 <-> 5e3 N/m, a change every 2 s), 60 s")
    sc, tr = run(VARYING)
    st = settle_times(sc, tr)
    after_contact = [s for s in st if s[0] > 2.0]
    settles = [s[2] for s in after_contact]
    up = [s[2] for s in after_contact if s[1] > 1e4]
    down = [s[2] for s in after_contact if s[1] < 1e4]
    never = sum(1 for s in settles if s is None)
    print(f"status {tr.status}; {len(after_contact)} changes; settling (s) to 5e4: "
          f"median {np.median([s for s in up if s is not None]):.3f}, max "
          f"{max((s for s in up if s is not None), default=float('nan')):.3f}; to 5e3: median "
          f"{np.median([s for s in down if s is not None]):.3f}, max "
          f"{max((s for s in down if s is not None), default=float('nan')):.3f}; never settled: {never}")
    print(f"peak |f - f_d| after a change to 5e4: {max(s[3] for s in after_contact if s[1] > 1e4):.1f} N, "
          f"to 5e3: {max(s[3] for s in after_contact if s[1] < 1e4):.1f} N")
    worst = max((s for s in settles if s is not None), default=np.inf) if never == 0 else np.inf
    print(f"acceptance (every change re-converges within 0.5 s): {'PASS' if worst <= 0.5 else 'FAIL'} "
          f"(worst {worst:.3f} s)")
    print("\n| 60 s boundedness | max over 0–10 s | max over 50–60 s |")
    print("|---|---|---|")
    for key, (a, b) in bounded(tr).items():
        print(f"| {key} | {a:.4g} | {b:.4g} |")
    sc2, tr2 = run(FREE, [], "boundedness (free)")
    for key, (a, b) in bounded(tr2).items():
        if key != "k_e_hat N/m":
            print(f"| free space: {key} | {a:.4g} | {b:.4g} |")


def section_ur10():
    print("\n## UR10 (translation by Jung & Hsia, orientation held), table k_e 2e4 (guess 6.7e3), f_d 20 N: 10–20 s")
    print("| run | status | mean force err % | RMS N | RMS tangential ‖e‖ mm | max orientation error deg |")
    print("|---|---|---|---|---|---|")
    for label, ov in [("NN + k̂_e reference", []), ("no NN + k̂_e reference", ["controller.params.compensator=none"]),
                      ("NN + fixed x_r", ["controller.params.force_tracking=fixed"])]:
        sc, tr = run(UR10, ov, label)
        r = wall_metrics(sc, tr, 10.0, 20.0)
        m = _window(tr, 10.0, 20.0)
        tang = _rms(np.linalg.norm(tr.info["position_error"][m][:, :2], axis=1))
        R0 = tr.tool_rotation[0]
        ang = [np.degrees(np.arccos(np.clip((np.trace(R0.T @ R) - 1) / 2, -1, 1))) for R in tr.tool_rotation[m]]
        print(f"| {label} | {r['status']} | {r['err_pct']:+.3f} | {r['rms']:.3f} | {1e3 * tang:.3f} | {max(ang):.3f} |")


def section_variants():
    print("\n## Variants beyond the bundled settings")
    print("| scenario | variant | status | result |")
    print("|---|---|---|---|")
    wall = [("seed 1", ["seed=1"]), ("seed 2", ["seed=2"]),
            ("sensor noise 2 N", ["plant.sensors.force_noise_n=2.0"]),
            ("circle period 2 s (0.25 m/s)", ["reference.period=2.0"]),
            ("k_e 300 N/m (guess 1000)", ["environment.stiffness_npm=300.0",
                                          "controller.params.stiffness_guess_npm=1000.0"]),
            ("k_e 3e5 N/m (guess 1e5)", ["environment.stiffness_npm=300000.0",
                                         "controller.params.stiffness_guess_npm=100000.0"]),
            ("masses ±50 %", ["controller.model_perturbation.mass_scale=[1.5,0.5,1.5]",
                              "controller.model_perturbation.inertia_scale=[1.5,0.5,1.5]"]),
            ("2 kg payload on the plant", ["plant.payload={frame: tool, mass_kg: 2.0}"]),
            ("joint velocity noise 0.002 rad/s", ["plant.sensors.joint_velocity_noise_radps=0.002"]),
            ("f_d 50 N", ["controller.params.target_force_n=50.0", "task.force_target_n=50.0"])]
    for label, ov in wall:
        sc, tr = run(WALL, ov, label)
        r = wall_metrics(sc, tr, 20.0, 30.0)
        print(f"| wall | {label} | {r['status']} | mean force err {r['err_pct']:+.3f} %, RMS {r['rms']:.3f} N, "
              f"k̂_e {r['khat']:.4g} |")
    free = [("masses ±50 %", ["controller.model_perturbation.mass_scale=[1.5,0.5,1.5]",
                              "controller.model_perturbation.inertia_scale=[1.5,0.5,1.5]"]),
            ("2 kg payload", ["plant.payload={frame: tool, mass_kg: 2.0}"]),
            ("circle period 2 s", ["reference.period=2.0"]),
            ("joint velocity noise 0.002 rad/s", ["plant.sensors.joint_velocity_noise_radps=0.002"])]
    for label, ov in free:
        pair = []
        for comp in ("none", "nn"):
            sc, tr = run(FREE, ov + [f"controller.params.compensator={comp}", "simulation.duration_s=30.0"],
                         f"{label} / {comp}")
            pair.append(free_metrics(tr, 20.0, 30.0))
        n, w = pair
        print(f"| free | {label} | {w['status']} | RMS ‖e‖ none {n['e_mm']:.3f} mm -> NN {w['e_mm']:.3f} mm "
              f"({n['e_mm'] / w['e_mm']:.1f}x), RMS ‖v‖ {n['v']:.3f} -> {w['v']:.3f} ({n['v'] / w['v']:.1f}x) |")


SECTIONS = {"free": section_free, "wall": section_wall, "varying": section_varying, "ur10": section_ur10,
            "variants": section_variants}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default=",".join(SECTIONS), help=f"comma-separated subset of {', '.join(SECTIONS)}")
    args = ap.parse_args(argv)
    chosen = [s.strip() for s in args.only.split(",") if s.strip()]
    bad = [s for s in chosen if s not in SECTIONS]
    if bad:
        ap.error(f"unknown section(s) {bad}; accepted: {', '.join(SECTIONS)}")
    print("# Jung & Hsia reproduction (issue #10)")
    for s in chosen:
        SECTIONS[s]()
    log("done")
    return 0


if __name__ == "__main__":
    sys.exit(main())
