"""The compiled kernel (impctl.sim.kernel) against impctl's Python loop on the trials it covers.

Prints, in one process, for each case: µs per control step through the Python loop and through the
kernel (CPU time of this process, ``time.process_time``, interleaved repeats: median and minimum),
the speed-up, and the largest deviation between the two trajectories (relative to each logged
quantity's size, as tests/test_kernel.py measures it). The cases: the quickstart (UR10, Cartesian
impedance, wall, semi-implicit Euler), the quickstart with implicit viscous + Coulomb joint
friction and with implicit exponential (Stribeck) friction, the 7-DoF Panda with URDF joint damping
(null-space posture term), and planar2dof_ilc's trial (PD + gravity, RK4, friction, actuation delay).

Run: ``.venv/bin/python benchmarks/bench_kernel.py [--repeats N]`` (needs the kernel: ``make``).
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy: single-threaded small-matrix BLAS

import numpy as np

from impctl.scenario import build, load_scenario
from impctl.sim import kernel

FRICTION_VC = ("plant.friction={kind: viscous_coulomb, viscous: [8, 6, 3, 1, 1.5, 1.2], "
               "coulomb: [2, 1.8, 1, 0.3, 0.3, 0.2]}")
FRICTION_EXP = ("plant.friction={kind: exponential, eta1: [8, 6, 3, 1, 1.5, 1.2], eta2: [4, 3, 2, 0.6, 0.6, 0.4], "
                "eta3: [2, 1.8, 1, 0.3, 0.3, 0.2], eta4: [30, 30, 30, 30, 30, 30]}")
CASES = {
    "quickstart": ("quickstart", []),
    "quickstart + viscous/Coulomb friction (implicit)": ("quickstart", [FRICTION_VC]),
    "quickstart + exponential friction (implicit)": ("quickstart", [FRICTION_EXP]),
    "Panda 7-DoF, joint damping (implicit)": ("quickstart", ["robot={name: panda, q0: home}"]),
    "planar2dof_ilc trial (PD, RK4, friction, delay)": ("planar2dof_ilc", []),
}
FIELDS = ("q", "v", "tau", "wrench_measured", "wrench_true", "tool_position", "tool_rotation")


def _deviation(a, b) -> float:
    pairs = [(getattr(a, f), getattr(b, f)) for f in FIELDS] + [(a.info[k], b.info[k]) for k in a.info]
    return float(max(np.max(np.abs(x - y)) / max(1.0, np.max(np.abs(x))) for x, y in pairs))


def _timed(exp, duration, seed, compiled):
    os.environ[kernel.ENV_VAR] = "1" if compiled else "0"
    if compiled != (kernel.plan(exp.simulator, exp.controller) is not None):
        raise SystemExit(f"the kernel does not run this trial: {kernel.uncovered(exp.simulator, exp.controller)}")
    t0 = time.process_time()
    traj = exp.simulator.run(exp.controller, exp.reference, exp.q0, duration_s=duration,
                             rng=np.random.default_rng(seed))
    return traj, (time.process_time() - t0) / len(traj) * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    if not kernel.available():
        raise SystemExit("the compiled kernel is not built (make builds it)")
    print(f"{'case':50s} {'Python µs/step':>18s} {'kernel µs/step':>18s} {'speed-up':>9s} {'max rel. dev.':>14s}")
    for label, (name, overrides) in CASES.items():
        scenario = load_scenario(name, [*overrides, "outputs.plots=false", "outputs.viewer=false"])
        exp = build(scenario)
        duration = scenario.resolved["simulation"]["duration_s"]
        py_t, ck_t, dev = [], [], 0.0
        for _ in range(args.repeats):
            py, tp = _timed(exp, duration, scenario.seed, False)
            ck, tk = _timed(exp, duration, scenario.seed, True)
            py_t.append(tp)
            ck_t.append(tk)
            dev = max(dev, _deviation(ck, py))
        mp, mk = float(np.median(py_t)), float(np.median(ck_t))
        print(f"{label:50s} {mp:8.2f} (min {min(py_t):6.2f}) {mk:8.2f} (min {min(ck_t):6.2f}) {mp / mk:8.1f}× "
              f"{dev:14.1e}", flush=True)
    os.environ.pop(kernel.ENV_VAR, None)


if __name__ == "__main__":
    main()
