"""Noise audit of the learners that learn from joint measurements (issue #14): a printed table.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/learner_noise.py                 # every learner
    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/learner_noise.py --only p_ilc --seeds 3
    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/learner_noise.py --only roveda_friction --set KEY=VALUE

The Roveda force learner was made robust to F/T noise (benchmarks/roveda_noise.py); this audits
the learners whose update reads the joint sensors: P-ILC (planar2dof_ilc: τ_ff ← Q[τ_ff + L_p e +
L_d ė] from the MEASURED q, q̇), Roveda's friction rule (ur10_friction_learning: R, P from the
error function E = Jᵀ K (x^d − x) of the MEASURED pose) and the least-squares friction fit
(the same scenario with ``learner.type=friction_least_squares``, which also regresses on the
MEASURED q̇). Each bundled scenario runs as shipped, with Gaussian joint-sensor noise added:

    σ_q ∈ {0, 1e-5, 1e-4, 1e-3} rad   (plant.sensors.joint_position_noise_rad)
    σ_v = 100 s⁻¹ · σ_q               (plant.sensors.joint_velocity_noise_radps)

σ_q = 1e-5 rad is a good absolute encoder (a 20-bit count is 6e-6 rad), 1e-4 the order of Duan's
WAM scenario (its encoders plus a filtered differentiated velocity of 0.01 rad/s), 1e-3 a poor one.
σ_v = 100 σ_q is a differentiated position filtered at about 16 Hz. Every figure judged is TRUE
(the plant's q, x): the learners see the noisy measurements only.

The least-squares fit can low-pass its samples before fitting (``--set
learner.params.signal_filter_cutoff_hz=5``, zero phase; default off, see the README's "Learners
under joint-sensor noise" for both).

Printed per learner and noise level: the run status (impctl.outcome), trials run, and
- P-ILC: the true joint RMS error of trial 1, of the best trial and of the last trial (rad);
- friction learners: the true tool-position RMS error of trial 1 (no compensation, the paper's
  k = 0) and of the learned result (best trial), their ratio, and the learner's own (noisy) P of
  those trials (N·m).
"""

from __future__ import annotations

import argparse
import os
import sys
from concurrent.futures import ProcessPoolExecutor

NOISE_Q = (0.0, 1e-5, 1e-4, 1e-3)
VEL_PER_POS = 100.0
LS = ["learner.type=friction_least_squares",
      "learner.params={patience_sigma: 5, max_iterations_n: 40, divergence_ratio: 2.0}"]
CASES = {
    "p_ilc": ("planar2dof_ilc", []),
    "roveda_friction": ("ur10_friction_learning", []),
    "friction_least_squares": ("ur10_friction_learning", LS),
}


def one_run(args):
    case, sigma_q, seed, extra = args
    from impctl.experiment import run_scenario
    from impctl.scenario import load_scenario

    scenario, overrides = CASES[case]
    sets = [*overrides, *extra, f"plant.sensors.joint_position_noise_rad={sigma_q}",
            f"plant.sensors.joint_velocity_noise_radps={VEL_PER_POS * sigma_q}",
            "outputs.plots=false", "outputs.viewer=false", "outputs.trajectory=false"]
    s = load_scenario(scenario, sets, seed=seed)
    summary = run_scenario(s, None).summary
    trials = summary["trials"]
    m = summary["metrics"]
    best = m.get("best_trial")
    by_k = {t["k"]: t for t in trials}
    key = "joint_error_rms_rad" if case == "p_ilc" else "position_error_rms_m"
    row = {"case": case, "sigma_q": sigma_q, "seed": seed, "status": summary["status"],
           "reason": summary.get("status_reason", "") or "", "trials": m.get("trials_run"), "best": best,
           "first": by_k[1].get(key) if 1 in by_k else None,
           "best_err": by_k[best].get(key) if best in by_k else None,
           "last": trials[-1].get(key) if trials else None,
           "n_not_ok": m.get("trials_not_ok")}
    if case != "p_ilc":
        row["P_first"] = by_k[1].get("P") if 1 in by_k else None
        row["P_best"] = by_k[best].get("P") if best in by_k else None
    return row


def _f(v, fmt="{:.3g}"):
    return "—" if v is None else fmt.format(v)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default=",".join(CASES), help=f"comma list of {', '.join(CASES)}")
    ap.add_argument("--noise", type=float, nargs="*", default=list(NOISE_Q), help="σ_q values (rad)")
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="extra override for every run (e.g. to try a fix)")
    a = ap.parse_args(argv)
    cases = [c for c in a.only.split(",") if c]
    for c in cases:
        if c not in CASES:
            ap.error(f"unknown case {c!r}; accepted: {', '.join(CASES)}")
    jobs = [(c, n, s, tuple(a.set)) for c in cases for n in a.noise for s in range(a.seeds)]
    rows = []
    with ProcessPoolExecutor(a.workers) as pool:
        for i, r in enumerate(pool.map(one_run, jobs), 1):
            rows.append(r)
            print(f"  [{i}/{len(jobs)}] {r['case']} σ_q {r['sigma_q']:g} rad seed {r['seed']}: {r['status']} "
                  f"after {r['trials']} trials {r['reason'][:140]}", file=sys.stderr, flush=True)
    for c in cases:
        print(f"\n### {c} ({CASES[c][0]}{' ' + ' '.join(CASES[c][1]) if CASES[c][1] else ''}"
              f"{' ' + ' '.join(a.set) if a.set else ''}); σ_v = {VEL_PER_POS:g}/s × σ_q")
        if c == "p_ilc":
            print("| σ_q (rad) | seed | status | trials | true joint RMS error: trial 1 | best | last (rad) |")
            print("|---|---|---|---|---|---|---|")
            for r in (r for r in rows if r["case"] == c):
                print(f"| {r['sigma_q']:g} | {r['seed']} | {r['status']} | {r['trials']} | {_f(r['first'])} | "
                      f"{_f(r['best_err'])} (trial {r['best']}) | {_f(r['last'])} |")
        else:
            print("| σ_q (rad) | seed | status | trials | true pos. RMS: k=0 → best (mm) | ratio | "
                  "learner's P: k=0 → best (N·m) |")
            print("|---|---|---|---|---|---|---|")
            for r in (r for r in rows if r["case"] == c):
                ratio = (r["best_err"] / r["first"]) if r["best_err"] is not None and r["first"] else None
                print(f"| {r['sigma_q']:g} | {r['seed']} | {r['status']} | {r['trials']} | "
                      f"{_f(r['first'] and r['first'] * 1e3)} → {_f(r['best_err'] and r['best_err'] * 1e3)} "
                      f"(trial {r['best']}) | {_f(ratio)} | {_f(r.get('P_first'))} → {_f(r.get('P_best'))} |")
    return 0


if __name__ == "__main__":
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    sys.exit(main())
