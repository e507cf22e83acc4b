"""The hand-tuned quickstart loop of ``benchmarks/bench_closed_loop.py`` computes impctl's trajectory.

The benchmark's impctl-vs-hand-loop ratio (issue #17) only means something if both loops do the
same work: here a shortened quickstart (through the wall contact, semi-implicit Euler as the hand
loop is written) is run by ``Simulator.run`` and by the hand loop, and every logged quantity must
agree to 1e-12.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from impctl.scenario import build, load_scenario

_BENCH = Path(__file__).resolve().parent.parent / "benchmarks" / "bench_closed_loop.py"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("bench_closed_loop", _BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_hand_loop_reproduces_the_quickstart_trajectory(bench):
    # 1.2 s: the tool reaches the wall at about 0.8 s, so contact, the wall force and the noisy
    # filtered wrench all enter both loops
    scenario = load_scenario("quickstart", [*bench.EULER, "simulation.duration_s=1.2", "outputs.plots=false",
                                            "outputs.viewer=false"])
    exp = build(scenario)
    traj = exp.simulator.run(exp.controller, exp.reference, exp.q0, duration_s=1.2,
                             rng=np.random.default_rng(scenario.seed))
    logs = bench.hand_loop(**bench.quickstart_hand_loop_args(scenario, exp))
    assert traj.status == "ok" and len(traj) == len(logs["q"]) == 1200
    assert np.max(traj.wrench_true[:, 2]) > 1.0  # the wall was pressed (N)
    for field in bench.HAND_FIELDS:
        np.testing.assert_allclose(logs[field], getattr(traj, field), rtol=0, atol=1e-12, err_msg=field)
    np.testing.assert_allclose(logs["pose_error"], traj.info["pose_error"], rtol=0, atol=1e-12)
    assert bench.hand_loop_deviation(traj, logs) <= 1e-12


def test_hand_loop_deviation_sees_a_changed_trajectory(bench):
    # the check itself can fail: a different seed (other sensor noise) moves the trajectory
    scenario = load_scenario("quickstart", [*bench.EULER, "simulation.duration_s=1.2"])
    exp = build(scenario)
    traj = exp.simulator.run(exp.controller, exp.reference, exp.q0, duration_s=1.2, rng=np.random.default_rng(1))
    logs = bench.hand_loop(**bench.quickstart_hand_loop_args(scenario, exp))
    assert bench.hand_loop_deviation(traj, logs) > 1e-6
