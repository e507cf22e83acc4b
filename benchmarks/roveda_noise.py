"""Roveda force-tracking learning (ur10_force_tracking) under F/T-sensor noise: a printed table.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/roveda_noise.py              # ≈ 4 min on 2 cores
    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/roveda_noise.py --noise 0.2 --seeds 5

For each Gaussian force noise σ (N, ``plant.sensors.force_noise_n``) and seed, the bundled scenario
runs as shipped (at most 8 trials, Remark 3's exit |P_Gp| <= 0.1, |P_xi| <= 0.05) with the robust
estimates (default learner) and with the literal ones (``learner.params.force_filter_cutoff_hz=null``,
``force_ratio_max=null``, ``damping_ratio_max=null``); ``--set KEY=VALUE`` (repeatable) runs a variant
(e.g. ``environment.stiffness_npm=20000``, or ``robot.armature_kgm2=0.1`` with
``simulation.physics_dt_s=0.00025``). Printed per σ: runs that met the exit conditions (of the
seeds), trials to exit (median, max), the learned ξ (median) and the largest ξ any trial used, G_p
(median), the TRUE force's overshoot over f_d in the last trial (median, max; N), the TRUE force's
peak over all trials, the trials that lost contact, and the run statuses. The noise draws differ per
seed.
"""

from __future__ import annotations

import argparse
import os
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

LITERAL = ["learner.params.force_filter_cutoff_hz=null", "learner.params.force_ratio_max=null",
           "learner.params.damping_ratio_max=null"]


def one_run(args):
    noise, seed, literal, extra = args
    from impctl.experiment import run_scenario
    from impctl.scenario import load_scenario

    overrides = [f"plant.sensors.force_noise_n={noise}", "outputs.plots=false", "outputs.viewer=false",
                 "outputs.trajectory=false"] + (LITERAL if literal else []) + list(extra)
    s = load_scenario("ur10_force_tracking", overrides, seed=seed)
    summary = run_scenario(s, None).summary
    m = summary["metrics"]
    last = m["last"]
    learned = m["learned"]
    return {
        "noise": noise, "seed": seed, "literal": literal, "status": summary["status"],
        "converged": bool(learned.get("converged")), "trials": m["trials_run"],
        "xi": learned.get("xi"), "Gp": learned.get("Gp"),
        "overshoot_n": (last.get("force_max_n") or np.nan) - 10.0,
        "peak_n": max((t.get("force_max_n") or np.nan) for t in summary["trials"]),
        "xi_max": max(t["xi"] for t in summary["trials"]),
        "lost_contact": sum("lost contact" in (t.get("reason") or "") for t in summary["trials"]),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--noise", type=float, nargs="*", default=[0.0, 0.1, 0.2, 0.3, 0.4, 0.5])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--robust-only", action="store_true")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a scenario override for every run (e.g. environment.stiffness_npm=20000, "
                         "robot.armature_kgm2=0.1)")
    a = ap.parse_args(argv)
    jobs = [(n, s, lit, tuple(a.set)) for lit in ((False,) if a.robust_only else (False, True)) for n in a.noise
            for s in range(a.seeds)]
    results = []
    with ProcessPoolExecutor(a.workers) as pool:
        for i, r in enumerate(pool.map(one_run, jobs), 1):
            results.append(r)
            print(f"  [{i}/{len(jobs)}] noise {r['noise']:.2f} N seed {r['seed']} "
                  f"{'literal' if r['literal'] else 'robust'}: {r['status']} after {r['trials']} trials",
                  file=sys.stderr, flush=True)
    print(f"\nur10_force_tracking{' ' + ' '.join(a.set) if a.set else ''}, {a.seeds} seeds per noise level, "
          "<= 8 trials, exit |P_Gp| <= 0.1 and |P_xi| <= 0.05")
    print("  overshoot: the TRUE force's maximum over f_d in the last trial; peak: the TRUE force's maximum over "
          "all trials of all seeds; xi max: the largest xi any trial used; lost: trials that lost contact")
    print(f"{'estimates':9s} {'σ (N)':>6s} {'exit met':>9s} {'trials med/max':>15s} {'xi med':>7s} {'xi max':>7s} "
          f"{'Gp med':>7s} {'overshoot med/max (N)':>22s} {'peak (N)':>9s} {'lost':>5s}  statuses")
    for lit in sorted({r["literal"] for r in results}):
        for n in a.noise:
            rows = [r for r in results if r["noise"] == n and r["literal"] == lit]
            ok = [r for r in rows if r["converged"]]
            tr = [r["trials"] for r in ok]
            stat = {}
            for r in rows:
                stat[r["status"]] = stat.get(r["status"], 0) + 1
            os_ = np.array([r["overshoot_n"] for r in rows], float)
            xi = np.median([r["xi"] for r in rows])
            gp = np.median([r["Gp"] for r in rows])
            trials = f"{int(np.median(tr))}/{max(tr)}" if tr else "-"
            xi_hi = max(r["xi_max"] for r in rows)
            peak = np.nanmax([r["peak_n"] for r in rows])
            lost = sum(r["lost_contact"] for r in rows)
            print(f"{'literal' if lit else 'robust':9s} {n:6.2f} {len(ok):>4d} of {len(rows):<2d} {trials:>15s} "
                  f"{xi:7.2f} {xi_hi:7.2f} {gp:7.3f} {np.nanmedian(os_):10.2f} / {np.nanmax(os_):<9.2f} {peak:9.2f} "
                  f"{lost:5d}  "
                  + ", ".join(f"{k} {v}" for k, v in sorted(stat.items())))


if __name__ == "__main__":
    main()
