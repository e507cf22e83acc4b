"""The learning runner and the P-type ILC baseline."""

from __future__ import annotations

import numpy as np
import pytest

from impctl.exceptions import ImpctlError
from impctl.experiment import run_scenario
from impctl.learning.runner import LearningResult, StopRule, run_trials
from impctl.resources import data_dir
from impctl.scenario import load_scenario
from impctl.trajectory import Trajectory

ILC = data_dir("scenarios") / "planar2dof_ilc.yaml"


def test_p_type_ilc_error_decreases_over_trials():
    result = run_scenario(load_scenario(ILC, ["learner.trials=12"]), None, viewer=False, plots=False)
    errors = [t["joint_error_rms_rad"] for t in result.summary["trials"]]
    assert len(errors) == 12
    assert all(b < a for a, b in zip(errors, errors[1:])), errors  # monotone on this task
    assert errors[-1] < 0.05 * errors[0]
    # the wall is touched in every trial (f > 0): learning happens through contact
    assert all(t["force_max_n"] > 1.0 for t in result.summary["trials"])


def test_ilc_trials_restart_from_same_state():
    result = run_scenario(
        load_scenario(ILC, ["learner.trials=3", "learner.keep_trials=all"]), None, viewer=False, plots=False
    )
    trajs = list(result.trajectories.values())
    assert len(trajs) == 3
    for tr in trajs[1:]:
        np.testing.assert_array_equal(tr.q[0], trajs[0].q[0])


class _FakeLearner:
    def __init__(self, stop_at=None):
        self.seen = []
        self.stop_at = stop_at

    def prepare(self, controller, k):
        pass

    def update(self, k, traj):
        self.seen.append((k, traj.status))
        out = {"score": 10.0 / k if k < 4 else 10.0}
        if self.stop_at == k:
            out.update(stop=True, stop_reason="exit strategy met")
        return out

    def result(self):
        return {}


def _fake_trial(status_for=lambda k: "ok"):
    def run(k, rng, trial_rng):
        n = 3
        z = np.zeros((n, 2))
        return Trajectory(
            t=np.arange(n) * 1e-3,
            q=z,
            v=z,
            tau=z,
            desired_position=z,
            desired_velocity=z,
            desired_acceleration=z,
            wrench_measured=np.zeros((n, 6)),
            wrench_true=np.zeros((n, 6)),
            tool_position=np.zeros((n, 3)),
            tool_rotation=np.zeros((n, 3, 3)),
            env_state=np.zeros((n, 0)),
            status=status_for(k),
            metadata={"noise": float(rng.normal()), "variation": float(trial_rng.normal())},
        )

    return run


def test_stopping_rules_and_divergence_reporting():
    learner = _FakeLearner()
    res: LearningResult = run_trials(
        _fake_trial(lambda k: "diverged" if k == 2 else "ok"),
        None,
        learner,
        StopRule(max_trials=20, metric="score", patience=3),
        seed=0,
        trial_metrics=lambda tr: {},
    )
    assert (2, "diverged") in learner.seen  # reported to the learner, not raised
    assert res.best_trial == 3 and len(res.trials) == 6
    assert "no improvement of score for 3 trials" in res.stop_reason
    res = run_trials(
        _fake_trial(),
        None,
        _FakeLearner(),
        StopRule(max_trials=20, metric="score", tolerance=4.0),
        seed=0,
        trial_metrics=lambda tr: {},
    )
    assert len(res.trials) == 3 and "<= tolerance 4" in res.stop_reason
    res = run_trials(
        _fake_trial(),
        None,
        _FakeLearner(stop_at=2),
        StopRule(max_trials=20),
        seed=0,
        trial_metrics=lambda tr: {},
    )
    assert len(res.trials) == 2 and res.stop_reason == "exit strategy met"
    flag = {"n": 0}

    def interrupted():
        flag["n"] += 1
        return flag["n"] >= 2

    res = run_trials(
        _fake_trial(),
        None,
        _FakeLearner(),
        StopRule(max_trials=20),
        seed=0,
        trial_metrics=lambda tr: {},
        should_stop=interrupted,
    )
    assert res.status == "stopped" and len(res.trials) == 2


def test_same_rng_state_every_trial_and_distinct_variations():
    res = run_trials(
        _fake_trial(), None, _FakeLearner(), StopRule(max_trials=3), seed=5, trial_metrics=lambda tr: {}
    )
    noises = [res.trajectories[k].metadata["noise"] for k in (1, 2, 3)]
    variations = [res.trajectories[k].metadata["variation"] for k in (1, 2, 3)]
    assert noises[0] == noises[1] == noises[2]
    assert len(set(variations)) == 3


def test_stop_rule_validation():
    with pytest.raises(ImpctlError, match="max_trials must be >= 1"):
        StopRule(max_trials=0)
    with pytest.raises(ImpctlError, match="needs a metric name"):
        StopRule(max_trials=3, tolerance=1.0)
