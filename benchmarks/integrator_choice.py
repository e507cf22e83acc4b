"""Which integrator each bundled scenario should use: accuracy of semi-implicit Euler and RK4
against a fine reference, on the scenario's own first trial.

For every bundled run scenario with a rigid plant (a flexible-joint plant advances itself with
its own RK4 splitting and ignores ``simulation.integrator``), the first trial is simulated three
times with the scenario's controller, sensors and seed:

- ``semi_implicit_euler`` at the scenario's physics step (friction as the scenario integrates it);
- ``rk4`` at the scenario's physics step;
- the reference: ``rk4`` at 1/8 of the physics step (the control period unchanged).

Printed per scenario: the largest joint deviation from the reference (rad), the largest and the RMS tool
position deviation (m), the relative deviation of the trial's headline metric (force RMS error,
else position / joint RMS error), the wall time of each, or ``diverged``. A learning scenario's
first trial is its controller as built (no learner update), which is what every later trial
starts from.

Run: ``.venv/bin/python benchmarks/integrator_choice.py [SCENARIO ...] [--duration S]``
(``--duration`` caps each trial; default: the scenario's own).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from impctl.build import build
from impctl.experiment import trial_metrics
from impctl.loading import load_scenario
from impctl.resources import bundled_scenarios
from impctl.sim.flexible import FlexibleJointPlant

HEADLINES = ("force_rms_error_n", "position_error_rms_m", "joint_error_rms_rad")


def trial(name: str, overrides: list[str]):
    scenario = load_scenario(name, overrides)
    exp = build(scenario)
    if isinstance(exp.simulator.plant, FlexibleJointPlant):
        return None
    t0 = time.perf_counter()
    traj = exp.simulator.run(exp.controller, exp.reference, exp.q0, exp.v0,
                             duration_s=scenario.simulation.duration_s,
                             rng=np.random.default_rng(scenario.seed))
    wall = time.perf_counter() - t0
    metrics = trial_metrics(traj, scenario.task.model_dump(), exp.simulator.plant.torque_limit)
    return traj, metrics, wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenarios", nargs="*")
    parser.add_argument("--duration", type=float, default=None, help="cap each trial at this many s")
    parser.add_argument("--fine", type=int, default=8, help="the reference's physics step = physics_dt / FINE")
    args = parser.parse_args()
    names = args.scenarios or sorted(n for n in bundled_scenarios() if n != "ur10_identification")
    print(f"{'scenario':26s} {'integrator':20s} {'max |Δq| rad':>13s} {'max |Δp| m':>11s} {'rms |Δp| m':>11s} "
          f"{'headline':>22s} {'rel. Δ':>9s} {'wall s':>7s}", flush=True)
    for name in names:
        base = load_scenario(name)
        sim = base.simulation
        over = [] if args.duration is None else [f"simulation.duration_s={min(args.duration, sim.duration_s)}"]
        fine = [*over, "simulation.integrator=rk4", f"simulation.physics_dt_s={sim.physics_dt_s / args.fine!r}"]
        ref = trial(name, fine)
        if ref is None:
            print(f"{name:26s} flexible-joint plant: advances itself (RK4 splitting), integrator not used")
            continue
        rtraj, rmetrics, rwall = ref
        headline = next((k for k in HEADLINES if rmetrics.get(k) is not None), None)
        print(f"{name:26s} {'rk4 h/' + str(args.fine) + ' (reference)':20s} {'':13s} {'':11s} {'':11s} "
              f"{headline or '-':>13s} {rmetrics.get(headline, float('nan')):8.4g} {'':9s} {rwall:7.1f}"
              + ("" if rtraj.status == "ok" else f"  {rtraj.status}: {rtraj.message}"), flush=True)
        for integ in ("semi_implicit_euler", "rk4"):
            traj, metrics, wall = trial(name, [*over, f"simulation.integrator={integ}"])
            n = min(len(traj), len(rtraj))
            dq = float(np.abs(traj.q[:n] - rtraj.q[:n]).max())
            dpk = np.linalg.norm(traj.tool_position[:n] - rtraj.tool_position[:n], axis=1)
            dp, dp_rms = float(dpk.max()), float(np.sqrt(np.mean(dpk**2)))
            rel = float("nan")
            if headline and metrics.get(headline) is not None:
                rel = abs(metrics[headline] - rmetrics[headline]) / abs(rmetrics[headline])
            status = "" if traj.status == "ok" else f"  {traj.status}: {traj.message}"
            mark = " (scenario's)" if integ == sim.integrator else ""
            print(f"{'':26s} {integ + mark:20s} {dq:13.3e} {dp:11.3e} {dp_rms:11.3e} {'':13s} "
                  f"{metrics.get(headline, float('nan')):8.4g} {rel:9.2e} {wall:7.1f}{status}", flush=True)


if __name__ == "__main__":
    main()
