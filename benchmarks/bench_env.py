"""Throughput of the Gymnasium environment (``impctl.envs.ImpedanceEnv``) on the quickstart.

Prints, in one process (interleaved rounds, median and minimum), µs per control step and steps/s:
- ``Simulator.run()`` of the scenario (the baseline: controller + plant + logging);
- the environment holding the scenario's impedance (``default_action()``): one ``env.step`` per
  control step (action checks, controller, plant, true-state reward, observation vector);
- the environment with a new impedance every step (``set_impedance`` each step, the cost an agent
  that changes its action pays);
- the environment with ``record=True`` (what ``episode_metrics`` needs);
and each one's ratio to ``run()``. On a shared machine the minimum is the steadier figure.

Run: ``.venv/bin/python benchmarks/bench_env.py [--repeats N] [--duration S]``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from impctl.build import build
from impctl.envs import ImpedanceEnv
from impctl.loading import load_scenario


def time_run(exp, duration: float, seed: int) -> float:
    t0 = time.perf_counter()
    traj = exp.simulator.run(exp.controller, exp.reference, exp.q0, exp.v0, duration_s=duration,
                             rng=np.random.default_rng(seed))
    assert traj.status == "ok", traj.message
    return (time.perf_counter() - t0) / len(traj)


def time_env(env: ImpedanceEnv, actions, seed: int) -> float:
    env.reset(seed=seed)
    n = 0
    done = False
    step = env.step
    t0 = time.perf_counter()
    while not done:
        _, _, terminated, truncated, _ = step(actions[n % len(actions)])
        n += 1
        done = terminated or truncated
    assert not terminated
    return (time.perf_counter() - t0) / n


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--duration", type=float, default=3.0, help="episode length (s)")
    args = parser.parse_args()
    scenario = load_scenario("quickstart", [f"simulation.duration_s={args.duration}"])
    exp = build(scenario)
    env = ImpedanceEnv(scenario)
    env_rec = ImpedanceEnv(scenario, record=True)
    fixed = [env.default_action()]
    # alternate two impedances: set_impedance runs at every step
    other = env.default_action()
    m = len(env.impedance_axes)
    other[m:2 * m] *= 1.01
    varying = [fixed[0], other]
    cases = {
        "Simulator.run()": lambda: time_run(exp, args.duration, scenario.seed),
        "env, fixed impedance": lambda: time_env(env, fixed, scenario.seed),
        "env, impedance changed every step": lambda: time_env(env, varying, scenario.seed),
        "env, fixed impedance, record=True": lambda: time_env(env_rec, fixed, scenario.seed),
    }
    times: dict[str, list[float]] = {name: [] for name in cases}
    n_steps = env.horizon
    print(f"quickstart (UR10, Cartesian impedance, wall contact), {n_steps} control steps per episode, "
          f"{args.repeats} interleaved rounds", flush=True)
    for r in range(args.repeats):
        for name, fn in cases.items():
            times[name].append(fn())
        print(f"  round {r + 1}/{args.repeats} done", flush=True)
    base_med = statistics.median(times["Simulator.run()"])
    base_min = min(times["Simulator.run()"])
    print(f"{'case':38s} {'median µs/step':>15s} {'min µs/step':>12s} {'steps/s (min)':>14s} "
          f"{'ratio to run() (median / min)':>30s}")
    for name, ts in times.items():
        med, low = statistics.median(ts), min(ts)
        print(f"{name:38s} {med * 1e6:15.1f} {low * 1e6:12.1f} {1.0 / low:14.0f} "
              f"{med / base_med:15.2f} / {low / base_min:.2f}")


if __name__ == "__main__":
    main()
