"""Sweep throughput: a 2-D sweep of 50 quickstart variants, serial in one process vs the local pool.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_sweep.py            # ≈ 1.5 min on 2 cores
    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_sweep.py --duration 0.5 --workers 2

Grid: environment.stiffness_npm (5 values) × controller.params.damping_ratio (10 values) = 50 variants,
each a normal run (summary.json, trajectory.npz; no plots) in its own folder. Printed: wall time and
variants/s of (a) every variant one after the other in this process (imports already paid), (b) the
local process pool with N workers (its start-up, the workers' imports included), their ratio, and
whether the two Parquet tables are identical.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from impctl.sweep import LocalEngine, SerialEngine, default_workers, make_spec, read_table, run_sweep


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=1.5, help="simulated seconds per variant")
    ap.add_argument("--workers", type=int, default=default_workers())
    a = ap.parse_args(argv)
    stiffness = ",".join(f"{k:g}" for k in np.geomspace(1000, 20000, 5).round())
    damping = ",".join(f"{z:.2f}" for z in np.linspace(0.4, 1.6, 10))
    spec = make_spec([f"environment.stiffness_npm={stiffness}", f"controller.params.damping_ratio={damping}"],
                     fixed=["outputs.plots=false", "outputs.viewer=false", f"simulation.duration_s={a.duration}"])
    # pay the imports and the URDF parse of this process before timing the serial baseline
    import impctl.experiment  # noqa: F401
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        times = {}
        for name, engine in (("serial (1 process)", SerialEngine()), (f"local pool ({a.workers} workers)",
                                                                        LocalEngine(a.workers))):
            t0 = time.perf_counter()
            res = run_sweep("quickstart", spec, tmp / name.split()[0], engine)
            times[name] = time.perf_counter() - t0
            print(f"  {name}: {res.n_run} variants in {times[name]:.1f} s", file=sys.stderr, flush=True)
        same = read_table(tmp / "serial" / "results.parquet").equals(read_table(tmp / "local" / "results.parquet"))
    (n1, t1), (n2, t2) = times.items()
    print(f"\n2-D sweep of 50 variants (quickstart, {a.duration:g} s each), same machine, same run")
    print(f"{'engine':28s} {'wall (s)':>9s} {'variants/s':>11s}")
    for name, t in times.items():
        print(f"{name:28s} {t:9.1f} {50 / t:11.2f}")
    print(f"throughput ratio local pool / serial: {t1 / t2:.2f}x   (tables identical: {same})")


if __name__ == "__main__":
    main()
