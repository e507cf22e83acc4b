"""Record, or compare against a recording, the first trial of every bundled scenario (Python loop).

A check for changes that must not change results (speed work on the per-step path of
``Simulator.run``, the plant, contact, sensors and controllers): run it once with ``--save`` before the
change and with ``--check`` after it. Every run scenario's first trial (its built controller, seed and
reference, as ``impctl run`` starts it) is simulated through the pure-Python loop (the compiled kernel
switched off) for a shortened duration, and every recorded array (joint state, torques, wrenches, tool
pose, environment state, the controller's info) is compared; also the quickstart under semi-implicit
Euler (the issue #17 benchmark's variant) and a few scenarios through the step API (``reset``/``step``
driven from outside). Identification scenarios (no ``Simulator.run`` trial) are listed as skipped.

Run: ``OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/trajectory_fingerprint.py --save /tmp/before.npz``
then ``... --check /tmp/before.npz [--tolerance 1e-12]`` (exit 1 on any difference above the tolerance).
About a minute on an idle machine.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ["IMPCTL_KERNEL"] = "0"  # the Python loop is what is checked

import numpy as np

from impctl.build import build
from impctl.exceptions import ImpctlError
from impctl.loading import load_scenario
from impctl.resources import bundled_scenarios

DURATION_S = 1.5  # long enough for the contact scenarios to touch their surfaces
# scenarios whose first contact comes later, or whose physics step is small (cost)
DURATIONS = {"ur10_force_tracking": 4.0, "huang_chien_ur10": 0.5, "huang_chien_ur10_rigid": 0.5}
STEP_API = ("quickstart", "li_ge_contact", "jung_hsia_wall", "huang_chien_ur10")
ARRAYS = ("t", "q", "v", "tau", "desired_position", "desired_velocity", "desired_acceleration", "wrench_measured",
          "wrench_true", "tool_position", "tool_rotation", "env_state")


def _cases():
    for name in bundled_scenarios():
        yield name, name, []
    yield "quickstart[euler]", "quickstart", ["simulation.integrator=semi_implicit_euler"]


def record() -> tuple[dict[str, np.ndarray], list[str]]:
    out: dict[str, np.ndarray] = {}
    skipped = []
    for label, name, overrides in _cases():
        t0 = time.perf_counter()
        duration = DURATIONS.get(name, DURATION_S)
        try:
            scenario = load_scenario(name, [*overrides, f"simulation.duration_s={duration}"])
        except ImpctlError as exc:
            skipped.append(f"{label}: {str(exc).splitlines()[0][:90]}")
            continue
        exp = build(scenario)
        traj = exp.simulator.run(exp.controller, exp.reference, exp.q0, exp.v0, duration_s=duration,
                                 rng=np.random.default_rng(scenario.seed))
        for field in ARRAYS:
            out[f"{label}/{field}"] = np.asarray(getattr(traj, field))
        for key, value in traj.info.items():
            out[f"{label}/info.{key}"] = np.asarray(value)
        out[f"{label}/status"] = np.array(f"{traj.status}: {traj.message}")
        if name in STEP_API and not overrides:
            # the step API: the controller driven from outside over reset/step, the true state logged
            sim, ctrl, ref = exp.simulator, exp.controller, exp.reference
            n = int(round(duration / sim.control_dt))
            pd, vd, ad = ref.sample_many(np.arange(n) * sim.control_dt)
            ctrl.reset()
            obs = sim.reset(exp.q0, exp.v0, seed=scenario.seed, horizon_steps=n)
            qs, ws = [], []
            for k in range(n):
                if obs.actuators is not None:
                    ctrl.observe_actuators(obs.actuators)  # the motor-side sensors (flexible joints)
                tau, _ = ctrl.step(obs.t, obs.q, obs.v, (pd[k], vd[k], ad[k]), obs.wrench)
                obs = sim.step(tau)
                truth = sim.true_state()
                qs.append(np.concatenate([obs.q, obs.v, truth.q, truth.v, truth.applied_torque_nm]))
                ws.append(np.concatenate([obs.wrench, truth.wrench, truth.tool_position_m]))
                if obs.status != "ok":
                    break
            out[f"{label}/step_api.state"] = np.array(qs)
            out[f"{label}/step_api.wrench"] = np.array(ws)
        print(f"  {label}: {len(traj)} samples, {traj.status} ({time.perf_counter() - t0:.1f} s)", flush=True)
    return out, skipped


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--save", metavar="FILE", help="write the recording (.npz)")
    group.add_argument("--check", metavar="FILE", help="compare against a recording")
    parser.add_argument("--tolerance", type=float, default=0.0, help="largest accepted absolute difference")
    args = parser.parse_args()
    data, skipped = record()
    for line in skipped:
        print(f"  skipped {line}")
    if args.save:
        np.savez(args.save, **data)
        print(f"wrote {len(data)} arrays to {args.save}")
        return 0
    with np.load(args.check) as ref:
        before = {key: ref[key] for key in ref.files}
    bad = []
    worst = 0.0
    for key in sorted(set(before) | set(data)):
        if key not in before or key not in data:
            bad.append(f"{key}: only in {'the recording' if key in before else 'this run'}")
            continue
        a, b = before[key], data[key]
        if a.dtype.kind in "US":
            if str(a) != str(b):
                bad.append(f"{key}: {str(a)!r} -> {str(b)!r}")
            continue
        if a.shape != b.shape:
            bad.append(f"{key}: shape {a.shape} -> {b.shape}")
            continue
        dev = float(np.max(np.abs(a - b))) if a.size else 0.0
        if not (dev <= args.tolerance or (np.isnan(dev) and np.array_equal(a, b, equal_nan=True))):
            bad.append(f"{key}: max |difference| {dev:.3g}")
        worst = max(worst, dev) if np.isfinite(dev) else worst
    print(f"compared {len(before)} arrays: largest difference {worst:.3g} (tolerance {args.tolerance:g})")
    for line in bad:
        print(f"  DIFFERS {line}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
