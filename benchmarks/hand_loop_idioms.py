"""The hand-tuned quickstart loop with impctl's numpy idioms: how much of impctl's gap is module boundaries.

``bench_closed_loop.py`` compares impctl's Python loop with :func:`bench_closed_loop.hand_loop` (issue
#17's baseline, left as it is). impctl's per-step code uses a few numpy idioms that the baseline does
not (each gives the same numbers bit for bit). This script builds a second hand loop from the
baseline's own source with exactly those idioms swapped in (the pairs below, each must occur once),
checks that all three loops compute the same trajectory, and prints interleaved CPU times: what is
left between impctl and the second loop is the price of impctl's module boundaries alone.

Run: ``OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/hand_loop_idioms.py [--repeats N]``.
"""

from __future__ import annotations

import argparse
import inspect
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ["IMPCTL_KERNEL"] = "0"  # impctl's Python loop

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_closed_loop as bench  # noqa: E402

from impctl.scenario import build, load_scenario  # noqa: E402

# (the baseline's line, impctl's idiom): dposv without copies (positional overwrite flags on the symmetric
# matrix's Fortran-ordered transpose), J Jᵀ as a plain product, the step and the filter factor as vectors
# (no per-call scalar conversion), the wall force from Python floats
IDIOMS = (
    ("        A = J.dot(J.T)\n", "        A = J.dot(J.T.copy())\n"),
    ("        gamma = JT.dot(dposv(A, xdd)[1])\n", "        gamma = JT.dot(dposv(A.T, xdd, 0, 1, 1)[1])\n"),
    ("        v = v + a * dt\n        q = integrate(pm, q, v * dt)\n",
     "        v = v + a * dt_vec\n        q = integrate(pm, q, v * dt_vec)\n"),
    ("        f[:] = normal * fn if fn > 0.0 else 0.0\n",
     "        if fn > 0.0:\n            f[:] = np.array((nx * fn, ny * fn, nz * fn))\n"
     "        else:\n            f[:] = 0.0\n"),
    ("            y += alpha * (wt + noise[n] - y)\n", "            y += alpha_vec * (wt + noise[n] - y)\n"),
    ("    n = 0\n    for k in range(n_steps):\n",
     "    n = 0\n    dt_vec, alpha_vec = np.full(nv, dt), np.full(6, alpha)\n    nx, ny, nz = normal.tolist()\n"
     "    for k in range(n_steps):\n"),
)


def tuned_hand_loop():
    """The baseline hand loop's source with :data:`IDIOMS` applied, compiled in the baseline's module."""
    source = inspect.getsource(bench.hand_loop).replace("def hand_loop(", "def hand_loop_idioms(", 1)
    for plain, tuned in IDIOMS:
        if source.count(plain) != 1:
            raise SystemExit(f"bench_closed_loop.hand_loop changed: {plain.strip()!r} no longer occurs once")
        source = source.replace(plain, tuned)
    namespace = dict(vars(bench))
    exec(compile(source, bench.__file__, "exec"), namespace)
    return namespace["hand_loop_idioms"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=11)
    args = parser.parse_args()
    scenario = load_scenario("quickstart", bench.EULER)
    exp = build(scenario)
    sim, ctrl, ref = exp.simulator, exp.controller, exp.reference
    duration = scenario.resolved["simulation"]["duration_s"]
    n = int(round(duration / scenario.resolved["simulation"]["control_dt_s"]))
    hand_args = bench.quickstart_hand_loop_args(scenario, exp)
    tuned = tuned_hand_loop()

    def impctl_loop():
        return sim.run(ctrl, ref, exp.q0, duration_s=duration, rng=np.random.default_rng(scenario.seed))

    traj = impctl_loop()
    for name, loop in (("hand loop", bench.hand_loop), ("hand loop + impctl's idioms", tuned)):
        deviation = bench.hand_loop_deviation(traj, loop(**hand_args))
        if not deviation <= 1e-12:
            raise SystemExit(f"the {name} deviates from impctl's trajectory by {deviation:.3g}")
    times: dict[str, list[float]] = {"impctl": [], "hand": [], "idioms": []}
    for r in range(args.repeats):
        for key, fn, kwargs in (("impctl", impctl_loop, {}), ("hand", bench.hand_loop, hand_args),
                                ("idioms", tuned, hand_args)):
            t0 = time.process_time()
            fn(**kwargs)
            times[key].append((time.process_time() - t0) / n * 1e6)
        print(f"  repeat {r + 1}/{args.repeats}: impctl {times['impctl'][-1]:.1f}, hand {times['hand'][-1]:.1f}, "
              f"hand + idioms {times['idioms'][-1]:.1f} us/step", flush=True)
    med = {key: float(np.median(val)) for key, val in times.items()}
    low = {key: min(val) for key, val in times.items()}
    print(f"quickstart, {n} steps, {args.repeats} interleaved repeats (CPU time); all three trajectories equal")
    for key, label in (("impctl", "impctl, Python loop"), ("hand", "hand loop (the baseline)"),
                       ("idioms", "hand loop + impctl's idioms")):
        print(f"{label:30s}: {med[key]:6.2f} us/step median, {low[key]:.2f} min")
    print(f"impctl / hand loop            : {med['impctl'] / med['hand']:.3f}x median, "
          f"{low['impctl'] / low['hand']:.3f}x min")
    print(f"impctl / hand loop + idioms   : {med['impctl'] / med['idioms']:.3f}x median, "
          f"{low['impctl'] / low['idioms']:.3f}x min   (the module boundaries' price: "
          f"{med['impctl'] - med['idioms']:.2f} us/step median)")


if __name__ == "__main__":
    main()
