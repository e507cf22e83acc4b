"""Closed-loop throughput and controller latency of the quickstart scenario (UR10, 1 kHz).

Prints, in one process so the ratios compare like with like:
- the floor: a bare loop of ``pin.aba`` + semi-implicit Euler (``pin.integrate``), µs/step;
- the quickstart closed loop (Cartesian impedance with dynamics compensation, wall contact,
  force-sensor noise and filter, logging): µs/step (median of repeats), steps/s, real-time
  factor, and its ratio to the floor;
- one Cartesian-impedance controller step on the UR10: median and p99 latency (µs) over
  states recorded along the quickstart run;
- the step API: the same trial driven from outside by ``Simulator.reset``/``step`` (a plain
  Python loop calling the controller, no logging), µs/step and its ratio to ``run()``
  (target ≤ 1.10: the step API costs at most 10 % more per step than ``run()``), and
  ``run()`` against the loop it replaced (``tests/frozen_run.py``, the pre-step-API run).
Medians and minima are printed: on a shared machine the minimum is the steadier figure.

Run: ``.venv/bin/python benchmarks/bench_closed_loop.py [--repeats N]``.
Targets (issue #2): closed loop ≥ 40× real time (≤ 25 µs/step), controller p99 ≤ 50 µs,
closed loop within 3× of the floor.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from impctl.scenario import build, load_scenario


def bare_floor(robot, q0, n_steps: int, dt: float) -> float:
    model = robot.model
    data = model.createData()
    q, v, tau = q0.copy(), np.zeros(model.nv), np.zeros(model.nv)
    t0 = time.perf_counter()
    for _ in range(n_steps):
        a = pin.aba(model, data, q, v, tau)
        v = v + a * dt
        q = pin.integrate(model, q, v * dt)
    return (time.perf_counter() - t0) / n_steps


def step_api_loop(sim, ctrl, ref, q0, n_steps: int, dt: float, seed: int) -> float:
    """The quickstart trial driven by an external loop over reset/step; seconds per step."""
    t = np.arange(n_steps) * dt
    pd, vd, ad = ref.sample_many(t)
    t0 = time.perf_counter()
    ctrl.reset()
    obs = sim.reset(q0, seed=seed, horizon_steps=n_steps)
    step, ctrl_step = sim.step, ctrl.step
    for k in range(n_steps):
        tau, _ = ctrl_step(obs.t, obs.q, obs.v, (pd[k], vd[k], ad[k]), obs.wrench)
        obs = step(tau)
    elapsed = time.perf_counter() - t0
    assert obs.status == "ok", obs.message
    return elapsed / n_steps


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    scenario = load_scenario("quickstart")
    exp = build(scenario)
    sim, ctrl, ref = exp.simulator, exp.controller, exp.reference
    duration = scenario.resolved["simulation"]["duration_s"]
    dt = scenario.resolved["simulation"]["control_dt_s"]
    n = int(round(duration / dt))

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
    from frozen_run import frozen_run  # the pre-step-API loop, kept as the reference

    floors, loops, steps, frozen = [], [], [], []
    traj = None
    for _ in range(args.repeats):
        floors.append(bare_floor(exp.robot, exp.q0, n, dt))
        t0 = time.perf_counter()
        traj = sim.run(ctrl, ref, exp.q0, duration_s=duration, rng=np.random.default_rng(scenario.seed))
        loops.append((time.perf_counter() - t0) / n)
        steps.append(step_api_loop(sim, ctrl, ref, exp.q0, n, dt, scenario.seed))
        t0 = time.perf_counter()
        frozen_run(sim, ctrl, ref, exp.q0, duration_s=duration, rng=np.random.default_rng(scenario.seed))
        frozen.append((time.perf_counter() - t0) / n)
    floor, loop, step_api = float(np.median(floors)), float(np.median(loops)), float(np.median(steps))
    assert traj is not None and traj.status == "ok"

    # controller latency over recorded states (measured wrench as the controller saw it)
    lat = []
    for k in range(0, len(traj), 2):
        sp = (traj.desired_position[k], traj.desired_velocity[k], traj.desired_acceleration[k])
        q, v, w = traj.q[k], traj.v[k], traj.wrench_measured[k]
        t0 = time.perf_counter_ns()
        ctrl.step(traj.t[k], q, v, sp, w)
        lat.append(time.perf_counter_ns() - t0)
    lat_us = np.array(lat) / 1e3

    print(
        f"quickstart: {n} control steps of {dt * 1e3:g} ms, physics {sim.physics_dt * 1e3:g} ms, repeats {args.repeats}"
    )
    print(f"bare aba + Euler floor     : {floor * 1e6:7.2f} us/step")
    print(
        f"closed loop (median)       : {loop * 1e6:7.2f} us/step  = {1 / loop:9.0f} steps/s  "
        f"= {dt / loop:6.1f}x real time"
    )
    print(f"closed loop / floor        : {loop / floor:7.2f}x")
    print(
        f"controller step latency    : median {np.median(lat_us):6.2f} us, p99 {np.percentile(lat_us, 99):6.2f} us"
    )
    print(f"step API loop (median)     : {step_api * 1e6:7.2f} us/step  (reset/step driven from outside, no logging)")
    print(
        f"step API / run()           : {step_api / loop:7.3f}x median, {min(steps) / min(loops):.3f}x min"
        "   (target <= 1.10)"
    )
    print(
        f"run() / pre-step-API run() : {loop / float(np.median(frozen)):7.3f}x median, "
        f"{min(loops) / min(frozen):.3f}x min"
    )
    print(f"all closed-loop repeats us : {', '.join(f'{x * 1e6:.1f}' for x in loops)}")
    print(f"all step-API repeats us    : {', '.join(f'{x * 1e6:.1f}' for x in steps)}")
    print(f"all pre-step-API run() us  : {', '.join(f'{x * 1e6:.1f}' for x in frozen)}")


if __name__ == "__main__":
    main()
