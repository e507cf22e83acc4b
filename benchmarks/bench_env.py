"""Throughput of the Gymnasium environment (``impctl.envs.ImpedanceEnv``) and the step API on the quickstart.

Prints, in one process (interleaved rounds, median and minimum), µs per control step and steps/s, each
case on the compiled kernel (``IMPCTL_KERNEL=1``: the env's compiled step, or the compiled plant under the
step API) and on the Python path (``IMPCTL_KERNEL=0``), with their ratio:

- ``Simulator.run()`` of the scenario (controller + plant + logging; the kernel runs the whole trial);
- ``env.step``, holding the scenario's impedance (``default_action()``): action checks, controller,
  plant, sensor, observation vector, reward and info dict;
- ``env.step`` with a new impedance every step (the cost an agent that changes its action pays);
- the same through ``gym.make`` (Gymnasium's OrderEnforcing / PassiveEnvChecker wrappers);
- ``env.step`` with ``record=True`` (always the Python controller; on the compiled plant with the kernel);
- the step API with a Python controller (``ctrl.step`` + ``Simulator.step``): compiled against Python plant;
- the step API with a constant torque (``Simulator.step`` alone): the plant's share;
- the compiled env step alone (``env._fast(action, out)``, no ``env.step`` around it): the floor the
  Python side of ``env.step`` adds to.
Times are CPU time of this process (``time.process_time``: on the shared 2-core machine other
processes' load does not count, as in bench_closed_loop.py); the minimum is the steadier figure.
Target (issue #17): >= 100k env steps/s (<= 10 µs per ``env.step``) with the kernel controller.

Run: ``.venv/bin/python benchmarks/bench_env.py [--repeats N] [--duration S]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import gymnasium as gym
import numpy as np

import impctl.envs  # noqa: F401  (registers impctl/Impedance-v0)
from impctl.build import build
from impctl.envs import ImpedanceEnv
from impctl.loading import load_scenario
from impctl.sim import kernel

QUIET = ["outputs.plots=false", "outputs.viewer=false"]


def _kernel(on: bool) -> None:
    os.environ[kernel.ENV_VAR] = "1" if on else "0"


def time_run(exp, duration: float, seed: int) -> float:
    t0 = time.process_time()
    traj = exp.simulator.run(exp.controller, exp.reference, exp.q0, exp.v0, duration_s=duration,
                             rng=np.random.default_rng(seed))
    assert traj.status == "ok", traj.message
    return (time.process_time() - t0) / len(traj)


def time_env(env, actions, seed: int, fast: bool | None) -> float:
    env.reset(seed=seed)
    inner = env.unwrapped
    if fast is not None:
        assert (inner._fast is not None) == fast, "the env did not take the expected path"
    n = 0
    done = False
    step = env.step
    t0 = time.process_time()
    while not done:
        _, _, terminated, truncated, _ = step(actions[n % len(actions)])
        n += 1
        done = terminated or truncated
    assert not terminated
    return (time.process_time() - t0) / n


def time_fast_alone(env, actions, seed: int) -> float:
    env.reset(seed=seed)
    fast = env._fast
    assert fast is not None
    n_obs = env._n_obs
    n = env.horizon - 1  # the last step needs the sensor's next noise block (env.step handles it)
    t0 = time.process_time()
    for k in range(n):
        out = np.empty(n_obs)
        code = fast(actions[k % len(actions)], out)[0]
    assert code in (0, 1)
    return (time.process_time() - t0) / n


def time_step_api(exp, n: int, seed: int, controller: bool) -> float:
    sim, ctrl = exp.simulator, exp.controller
    t = np.arange(n) * sim.control_dt
    pd, vd, ad = exp.reference.sample_many(t)
    obs = sim.reset(exp.q0, exp.v0, seed=seed, horizon_steps=n)
    ctrl.reset()
    step, cstep = sim.step, ctrl.step
    tau0 = np.asarray(cstep(0.0, obs.q, obs.v, (pd[0], vd[0], ad[0]), obs.wrench)[0], dtype=float)
    t0 = time.process_time()
    if controller:
        for k in range(n):
            obs = step(cstep(t[k], obs.q, obs.v, (pd[k], vd[k], ad[k]), obs.wrench)[0])
    else:
        for _ in range(n):
            obs = step(tau0)
    assert obs.status == "ok"
    return (time.process_time() - t0) / n


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--duration", type=float, default=3.0, help="episode length (s)")
    args = parser.parse_args()
    if not kernel.available():
        print("note: the compiled kernel is not installed (make builds it): only the Python path is measured")
    overrides = [f"simulation.duration_s={args.duration}", *QUIET]
    scenario = load_scenario("quickstart", overrides)
    seed = scenario.seed
    exp = build(scenario)
    env = ImpedanceEnv(scenario)
    env_rec = ImpedanceEnv(scenario, record=True)
    wrapped = gym.make("impctl/Impedance-v0", scenario="quickstart", overrides=overrides)
    fixed = [env.default_action()]
    # alternate two impedances: the gains are recomputed at every step
    other = env.default_action()
    m = len(env.impedance_axes)
    other[m:2 * m] *= 1.01
    varying = [fixed[0], other]
    n_steps = env.horizon
    have = kernel.available()
    cases = {
        "Simulator.run()": lambda on: time_run(exp, args.duration, seed),
        "env.step, fixed impedance": lambda on: time_env(env, fixed, seed, on),
        "env.step, impedance changed every step": lambda on: time_env(env, varying, seed, on),
        "gym.make env.step, changed every step": lambda on: time_env(wrapped, varying, seed, on),
        "env.step, record=True (Python controller)": lambda on: time_env(env_rec, fixed, seed, False),
        "step API, Python controller": lambda on: time_step_api(exp, n_steps, seed, True),
        "step API, constant torque (plant only)": lambda on: time_step_api(exp, n_steps, seed, False),
    }
    times: dict[tuple[str, bool], list[float]] = {}
    print(f"quickstart (UR10, Cartesian impedance, wall contact, semi-implicit Euler, F/T noise + low-pass), "
          f"{n_steps} control steps per episode, {args.repeats} interleaved rounds", flush=True)
    for r in range(args.repeats):
        for name, fn in cases.items():
            for on in ((True, False) if have else (False,)):
                _kernel(on)
                times.setdefault((name, on), []).append(fn(on))
        if have:
            _kernel(True)
            times.setdefault(("compiled env step alone (no env.step)", True), []).append(
                time_fast_alone(env, varying, seed))
        print(f"  round {r + 1}/{args.repeats} done", flush=True)
    _kernel(True)
    print(f"{'case':44s} {'path':7s} {'median µs':>10s} {'min µs':>8s} {'steps/s (min)':>14s} "
          f"{'Python / kernel (min)':>22s}")
    for (name, on), ts in times.items():
        med, low = statistics.median(ts), min(ts)
        py = times.get((name, False))
        ratio = f"{min(py) / low:22.2f}" if on and py else ""
        print(f"{name:44s} {'kernel' if on else 'Python':7s} {med * 1e6:10.2f} {low * 1e6:8.2f} {1.0 / low:14.0f} "
              f"{ratio}")
    if have:
        best = min(times[("env.step, impedance changed every step", True)])
        print(f"target >= 100k env steps/s with the kernel controller: {1.0 / best:.0f} steps/s "
              f"({'met' if best <= 1e-5 else 'not met'})")


if __name__ == "__main__":
    main()
