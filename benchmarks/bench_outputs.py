"""What writing a learning run's outputs costs (issue #17): time share and peak memory.

Runs ``scenarios/li_ge_free.yaml`` (planar 2-DoF, Li & Ge learning, ``keep_trials: all``) with
``learner.trials`` = 10, 30 and 100, each in a fresh subprocess (so peak RSS is that run's own),
once with the outputs the scenario asks for (summary, trajectory.npz, PNG plots, viewer.html)
and once with the simulation alone (no results directory). Prints per configuration the wall
time, the outputs' share of the wall time ``(t_outputs - t_sim_only) / t_outputs``, the number
of files written and the peak RSS, and the ratios of peak RSS 100 vs 10 trials.

The CPU time (user + system, the run's process and its plot workers) and its outputs share are
printed too: on a machine shared with other jobs the wall-time share swings with their load, the
CPU share much less (but it does not show what rendering the figures in worker processes saves
in wall time). ``worker`` is the peak RSS of the largest plot worker (forked from the run, so its
RSS counts the pages it shares with the run; 0 when the figures were rendered in the run's process).

A learning run's figures and viewer.html are written by an output worker forked when the run
starts (``impctl.outputs.OutputWorker``): it imports matplotlib and meshcat, prepares the robot's
meshes and draws the first trial's figures while the trials run, so on an idle 2-core machine that
work is off the wall time; a machine whose other core is busy shows less of that (the load average
is printed).

Targets: outputs ≤ 25 % of the wall time (30 and 100 trials); peak RSS of the 100-trial run
≤ 1.3× the 10-trial run (with outputs), for the run's process and for a plot worker. Both runs of
a pair are interleaved in rounds, so a loaded machine slows them alike; the share is a ratio within
one round.

Run: ``.venv/bin/python benchmarks/bench_outputs.py [--trials 10 30 100] [--repeats N]``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

_CHILD = r"""
import json, os, resource, sys, time
from pathlib import Path
from impctl.loading import load_scenario
from impctl.experiment import run_scenario
trials, out = int(sys.argv[1]), sys.argv[2]
scenario = load_scenario(sys.argv[3], [f"learner.trials={trials}"])
c0, t0 = os.times(), time.perf_counter()
result = run_scenario(scenario, Path(out) if out != "-" else None)
wall, c1 = time.perf_counter() - t0, os.times()
cpu = sum(getattr(c1, a) - getattr(c0, a) for a in ("user", "system", "children_user", "children_system"))
files = len([p for p in Path(out).iterdir() if not p.name.startswith(".")]) if out != "-" else 0
print(json.dumps({"wall_s": wall, "cpu_s": cpu, "files": files,
                  "trials_run": result.summary["metrics"].get("trials_run"),
                  "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
                  "worker_rss_mb": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0}))
"""


def _child(trials: int, out: str, scenario: Path) -> dict:
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    proc = subprocess.run([sys.executable, "-c", _CHILD, str(trials), out, str(scenario)],
                          capture_output=True, text=True, env=env, cwd=ROOT)
    if proc.returncode != 0:
        raise SystemExit(f"li_ge_free with {trials} trials failed: {proc.stderr[-600:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--trials", type=int, nargs="+", default=[10, 30, 100],
                        help="learner.trials values to measure (default 10 30 100)")
    parser.add_argument("--repeats", type=int, default=1,
                        help="interleaved rounds per value (default 1; medians are printed)")
    parser.add_argument("--scenario", type=Path, default=ROOT / "scenarios" / "li_ge_free.yaml",
                        help="learning scenario to run (default scenarios/li_ge_free.yaml)")
    args = parser.parse_args(argv)
    load_before = os.getloadavg()[0]
    rows = {}
    for n in args.trials:
        with_out, sim_only = [], []
        for r in range(args.repeats):
            with tempfile.TemporaryDirectory() as tmp:
                with_out.append(_child(n, str(Path(tmp) / "out"), args.scenario))
            sim_only.append(_child(n, "-", args.scenario))
            print(f"  {n} trials, round {r + 1}/{args.repeats}: with outputs "
                  f"{with_out[-1]['wall_s']:.1f} s, simulation only {sim_only[-1]['wall_s']:.1f} s",
                  file=sys.stderr, flush=True)
        shares = [(w["wall_s"] - s["wall_s"]) / w["wall_s"] for w, s in zip(with_out, sim_only)]
        cpu_shares = [(w["cpu_s"] - s["cpu_s"]) / w["cpu_s"] for w, s in zip(with_out, sim_only)]
        rows[n] = {
            "wall_s": statistics.median(w["wall_s"] for w in with_out),
            "sim_s": statistics.median(s["wall_s"] for s in sim_only),
            "share": statistics.median(shares),
            "cpu_s": statistics.median(w["cpu_s"] for w in with_out),
            "cpu_share": statistics.median(cpu_shares),
            "files": with_out[0]["files"],
            "trials_run": with_out[0]["trials_run"],
            "rss_mb": statistics.median(w["peak_rss_mb"] for w in with_out),
            "worker_rss_mb": statistics.median(w["worker_rss_mb"] for w in with_out),
            "rss_sim_mb": statistics.median(s["peak_rss_mb"] for s in sim_only),
        }
    print(f"{args.scenario.name}: outputs vs simulation only (fresh process each; machine shared: load average "
          f"{load_before:.1f} before, {os.getloadavg()[0]:.1f} after, {os.cpu_count()} cores)")
    print(f"{'trials':>6s} {'run':>5s} {'wall s':>8s} {'sim s':>8s} {'outputs':>8s} {'cpu s':>8s} {'out cpu':>8s} "
          f"{'files':>6s} {'RSS MB':>8s} {'worker':>8s} {'RSS sim':>8s}")
    for n, row in rows.items():
        print(f"{n:6d} {row['trials_run']!s:>5s} {row['wall_s']:8.2f} {row['sim_s']:8.2f} "
              f"{100 * row['share']:7.1f}% {row['cpu_s']:8.2f} {100 * row['cpu_share']:7.1f}% {row['files']:6d} "
              f"{row['rss_mb']:8.0f} {row['worker_rss_mb']:8.0f} {row['rss_sim_mb']:8.0f}")
    met = True
    for n, row in rows.items():
        if n >= 30:
            ok = row["share"] <= 0.25
            met &= ok
            print(f"outputs share at {n} trials: {100 * row['share']:.1f} % (≤ 25 %: {'met' if ok else 'NOT met'})")
    lo, hi = min(rows), max(rows)
    if lo != hi:
        for label, key in (("peak RSS", "rss_mb"), ("peak RSS of a plot worker", "worker_rss_mb")):
            if rows[lo][key] <= 0:
                continue  # no workers (figures rendered in the run's process)
            ratio = rows[hi][key] / rows[lo][key]
            ok = ratio <= 1.3
            met &= ok
            print(f"{label} {hi} vs {lo} trials: {ratio:.2f}x (≤ 1.3x: {'met' if ok else 'NOT met'})")
    print("targets: " + ("all met" if met else "NOT all met"))
    return 0 if met else 1


if __name__ == "__main__":
    raise SystemExit(main())
