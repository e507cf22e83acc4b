"""The learning runner: repeated trials from the same initial state and RNG state.

Every trial restarts the simulator from (q0, v0) with a generator built from the same
seed (identical sensor-noise draws: the repeatability that iterative learning assumes;
dm_control's ``fixed_initial_state``). Per-trial environment variations (e.g. Li/Ge's
K_e = 2(1 + 0.5Δ)) draw from a separate stream seeded by (seed, k), so they are
reproducible too. Stopping rules: a tolerance on a named metric, the maximum number of
trials, N trials without improvement of that metric, or the learner's own request.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..exceptions import ImpctlError
from ..outcome import summarise_run, trial_outcome
from ..trajectory import Trajectory


@dataclass(frozen=True)
class StopRule:
    """metric: name of the per-trial metric to watch (lower is better); tolerance: stop when
    metric ≤ tolerance; patience: stop after this many trials without improvement;
    max_trials: hard limit (≥ 1)."""

    max_trials: int
    metric: str | None = None
    tolerance: float | None = None
    patience: int | None = None

    def __post_init__(self):
        if self.max_trials < 1:
            raise ImpctlError(f"max_trials must be >= 1, got {self.max_trials}")
        if (self.tolerance is not None or self.patience is not None) and self.metric is None:
            raise ImpctlError("a stopping tolerance or patience needs a metric name")
        if self.patience is not None and self.patience < 1:
            raise ImpctlError(f"patience must be >= 1 trial, got {self.patience}")


@dataclass
class LearningResult:
    trials: list[dict] = field(default_factory=list)
    trajectories: dict[int, Trajectory] = field(default_factory=dict)
    status: str = "ok"
    status_reason: str = ""
    stop_reason: str = ""
    best_trial: int | None = None


def _metric_value(value) -> float:
    """A stopping metric as a float; missing, None or NaN count as +inf (never the best)."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        return math.inf
    return x if not math.isnan(x) else math.inf


def run_trials(
    run_trial: Callable[[int, np.random.Generator, np.random.Generator], Trajectory],
    controller,
    learner,
    stop: StopRule,
    *,
    seed: int,
    trial_metrics: Callable[[Trajectory], dict],
    on_trial: Callable[[dict], None] | None = None,
    should_stop: Callable[[], bool] = lambda: False,
    retain: Callable[[int, int | None], set[int]] | None = None,
    assess: Callable[[Trajectory, dict], list[str]] | None = None,
) -> LearningResult:
    """Run up to ``stop.max_trials`` trials.

    run_trial(k, rng, trial_rng) simulates trial k (1-based) with ``rng`` (same state every
    trial) and ``trial_rng`` (per-trial variations); trial_metrics(traj) gives the runner's
    standard metrics; the learner's update adds its own. ``retain(k, best)`` (after trial k,
    with the best trial so far by the stop metric) names the trials whose trajectories stay in
    memory; None keeps every trial. ``should_stop()`` is polled after each trial (a signal); a trial
    that ``run_trial`` returns with status ``"stopped"`` (interrupted mid-way) is kept with its
    metrics, is not given to the learner, and ends the run with status ``"stopped"``.
    ``assess(traj, record)`` lists the task failure conditions a trial met (evaluation on the
    ground truth, after the learner's update: the learner never sees it). Each record gets
    ``status`` (ok | failed | diverged, :mod:`impctl.outcome`) and ``reason``; the trajectory's
    status and message are set to the same. The run's status summarises all trials.
    """
    result = LearningResult()
    best_value = math.inf
    since_best = 0
    for k in range(1, stop.max_trials + 1):
        learner.prepare(controller, k)
        rng = np.random.default_rng(seed)
        trial_rng = np.random.default_rng([seed, k])
        traj = run_trial(k, rng, trial_rng)
        record = {"k": k, "status": traj.status}
        if traj.message:
            record["message"] = traj.message
        record.update(trial_metrics(traj))
        if traj.status == "stopped":
            # interrupted mid-trial (a signal): keep its samples and metrics, but the learner does
            # not learn from a partial trial and no stopping rule or assessment looks at it
            if traj.message:
                record["reason"] = traj.message
            result.trials.append(record)
            result.trajectories[k] = traj
            if on_trial is not None:
                on_trial(record)
            result.status = "stopped"
            result.stop_reason = f"interrupted during trial {k} (t = {record.get('duration_s', 0.0):.3f} s)"
            break
        learned = learner.update(k, traj) or {}
        learner_stop = bool(learned.pop("stop", False))
        learner_reason = learned.pop("stop_reason", "")
        record.update(learned)
        task_reasons = assess(traj, record) if assess is not None else []
        status, reason = trial_outcome(traj, task_reasons, learned)
        record["status"] = status
        if reason:
            record["reason"] = reason
        traj.status, traj.message = status, reason
        result.trials.append(record)
        result.trajectories[k] = traj
        if on_trial is not None:
            on_trial(record)

        if stop.metric is not None:
            if stop.metric not in record and k == 1:
                # a name that no trial reports is a user error; a metric that a later trial
                # lacks (no contact, diverged early) counts as the worst value
                raise ImpctlError(
                    f"stopping metric {stop.metric!r} is not among the trial metrics: {', '.join(sorted(record))}"
                )
            value = _metric_value(record.get(stop.metric)) if status == "ok" else math.inf
            if value < best_value:
                best_value, since_best, result.best_trial = value, 0, k
            else:
                since_best += 1
            if stop.tolerance is not None and value <= stop.tolerance:
                result.stop_reason = f"{stop.metric} = {value:.6g} <= tolerance {stop.tolerance:g} at trial {k}"
                break
            if stop.patience is not None and since_best >= stop.patience:
                result.stop_reason = f"no improvement of {stop.metric} for {stop.patience} trials (trial {k})"
                break
        if retain is not None:
            wanted = retain(k, result.best_trial)
            for old in [j for j in result.trajectories if j not in wanted]:
                del result.trajectories[old]
        if learner_stop:
            result.stop_reason = learner_reason or f"learner's exit condition met at trial {k}"
            break
        if should_stop():
            result.status = "stopped"
            result.stop_reason = f"interrupted after trial {k}"
            break
    else:
        result.stop_reason = f"reached max_trials = {stop.max_trials}"
    learned = learner.result() or {}
    converged = learned.get("converged")
    result.status, result.status_reason = summarise_run(
        result.trials,
        None if converged is None else bool(converged),
        str(learned.get("convergence_reason", "")),
        stopped=result.status == "stopped",
    )
    return result
