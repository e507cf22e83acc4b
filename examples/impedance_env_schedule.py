"""Drive ``ImpedanceEnv`` with a fixed impedance schedule and compare with ``impctl run``.

The schedule holds the scenario's own impedance (``env.default_action()``) at every step, so the
episode is the trial ``impctl run`` simulates: the script runs both in this process and prints
their metrics side by side (they agree to rounding; exit status 1 if they do not). With
``--stiffness-scale S`` the schedule scales every stiffness by S instead (a different policy; the
comparison is then only printed).

    python examples/impedance_env_schedule.py quickstart
    python examples/impedance_env_schedule.py quickstart --stiffness-scale 2 --set simulation.duration_s=2

Needs the ``rl`` extra (``pip install 'impctl[rl]'``).
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from impctl.envs import ImpedanceEnv
from impctl.experiment import run_scenario
from impctl.loading import load_scenario


def run_episode(env: ImpedanceEnv, action: np.ndarray, seed: int) -> tuple[float, int, float]:
    """One episode holding ``action``; (return, steps, wall time s)."""
    env.reset(seed=seed)
    total, steps, done = 0.0, 0, False
    start = time.perf_counter()
    while not done:
        _, reward, terminated, truncated, _ = env.step(action)
        total += reward
        steps += 1
        done = terminated or truncated
    return total, steps, time.perf_counter() - start


def compare(name: str, overrides: list[str] = (), stiffness_scale: float = 1.0) -> tuple[dict, dict, float]:
    """(``impctl run``'s metrics, the env episode's metrics, the episode's return) for ``name``."""
    scenario = load_scenario(name, list(overrides))
    if scenario.learner is not None:
        raise SystemExit(f"{name}: a learning scenario runs several trials; pick a single-trial scenario")
    ran = run_scenario(scenario, None, viewer=False, plots=False).summary["metrics"]
    env = ImpedanceEnv(scenario, record=True)
    action = env.default_action()
    if stiffness_scale != 1.0:
        m = len(env.impedance_axes)
        k = slice(m, 2 * m) if env.variable_damping else slice(0, m)
        action[k] *= stiffness_scale
    total, _, _ = run_episode(env, action, scenario.seed)
    return ran, env.episode_metrics(), total


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="quickstart", help="bundled scenario name or YAML path")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override a scenario key (repeatable)")
    parser.add_argument("--stiffness-scale", type=float, default=1.0,
                        help="scale the schedule's stiffness (1: the scenario's own impedance)")
    args = parser.parse_args(argv)
    ran, env_metrics, total = compare(args.scenario, args.overrides, args.stiffness_scale)
    print(f"{'metric':32s} {'impctl run':>16s} {'env schedule':>16s}")
    worst = 0.0
    for key, value in ran.items():
        if not isinstance(value, float):
            continue
        other = env_metrics.get(key)
        print(f"{key:32s} {value:16.9g} {other if other is not None else float('nan'):16.9g}")
        if other is not None:
            worst = max(worst, abs(other - value) / max(abs(value), 1e-300))
    print(f"episode return {total:.6g}; largest relative difference {worst:.3g}")
    return 0 if args.stiffness_scale != 1.0 or worst <= 1e-9 else 1


if __name__ == "__main__":
    sys.exit(main())
