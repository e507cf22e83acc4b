"""Run a built scenario (single trial or iterative learning) and write its results.

Results directory:
- ``summary.json``: ``{"status", "scenario" (resolved), "metrics", "trials", "impctl_version", ...}``
- ``trajectory.npz``: the recorded trajectory (learning runs: one entry per kept trial,
  ``trial_001/...``; see :mod:`impctl.trajectory`)
- PNG plots and ``viewer.html`` when requested (``impctl.viz``, imported lazily).
Every file is written atomically; a learning run writes summary.json after each trial so a
crash or Ctrl-C keeps what finished.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import logged
from . import metrics as M
from ._version import __version__
from .build import Experiment, build, make_stop_rule
from .learning.runner import run_trials
from .outcome import FailureLimits, assess_trial, pick_best_trial, saturation_fraction
from .rundir import RUN_OUTPUTS, RunDirectory
from .schema import Scenario
from .trajectory import Trajectory, _json_default, atomic_write_text, save_trajectories
from .units import units_of


@dataclass
class RunResult:
    summary: dict
    trajectories: dict[str, Trajectory] = field(default_factory=dict)
    out_dir: Path | None = None
    files: list[Path] = field(default_factory=list)


def trial_metrics(traj: Trajectory, task: dict, torque_limit_nm: np.ndarray | None = None) -> dict:
    """The runner's standard metrics of one trial (units in the key names)."""
    out: dict = {"duration_s": float(traj.t[-1] + traj.metadata.get("control_dt_s", 0.0)) if len(traj) else 0.0}
    if len(traj) == 0:
        return out
    if torque_limit_nm is not None:
        out["saturation_fraction"] = saturation_fraction(traj.tau, torque_limit_nm)
    if traj.reference_space == "cartesian":
        # a controller that generates its own desired path (Duan's learned DS) declares it
        own = logged.find(traj, logged.DESIRED_TOOL_POSITION)
        desired = own if own is not None else traj.desired_position
        track = M.position_tracking(desired, traj.tool_position)
        out["position_error_rms_m"], out["position_error_max_m"] = track["rms"], track["max"]
        out["position_error_rms_final_m"] = track["rms_final"]  # the last quarter of the trial
    else:
        track = M.position_tracking(traj.desired_position, traj.q)
        out["joint_error_rms_rad"], out["joint_error_max_rad"] = track["rms"], track["max"]
        out["joint_error_rms_final_rad"] = track["rms_final"]
    out["torque_total_variation_nm"] = M.torque_total_variation(traj.tau)
    if traj.metadata.get("controller_parameters"):
        out["controller"] = traj.metadata["controller_parameters"]
    force = traj.wrench_true[:, :3]
    if np.any(force):
        axis = np.asarray(task["force_axis"], dtype=float)
        axis = axis / np.linalg.norm(axis)
        fn = force @ axis
        out["force_max_n"] = float(fn.max())
        out["force_final_n"] = float(fn[-1])
        target = task.get("force_target_n")
        if target is not None:
            contact = np.nonzero(np.abs(fn) > task["contact_threshold_n"])[0]
            t0 = float(traj.t[contact[0]]) if len(contact) else float(traj.t[-1])
            out["contact_time_s"] = t0
            window = min(0.2, 0.25 * (traj.t[-1] - traj.t[0]))
            out["force_steady_state_error_n"] = float(M.steady_state_error(traj.t, fn, target, window=window))
            out["force_rms_error_n"] = M.force_rms_error(traj.t, fn, target, t_start=t0)
            if len(contact):
                mask = traj.t >= t0
                out["force_overshoot"] = M.overshoot(traj.t[mask], fn[mask], target, initial=0.0)
                ts = M.settling_time(traj.t[mask], fn[mask], target, band=task["settling_band"], initial=0.0)
                out["force_settling_time_s"] = float(ts - t0) if np.isfinite(ts) else None
    return out


def _first_best_last(learner):
    """Which trajectories a long learning run keeps in memory: the first, the latest, and the
    best so far (by the stop metric, and by the learner's own notion of best)."""

    def retain(k: int, best: int | None) -> set[int]:
        keep = {1, k}
        if best is not None:
            keep.add(best)
        learner_best = learner.result().get("best_trial")
        if learner_best is not None:
            keep.add(int(learner_best))
        return keep

    return retain


def _env_scale(exp: Experiment, trial_rng: np.random.Generator) -> float:
    lo, hi = exp.stiffness_scale_range
    return float(trial_rng.uniform(lo, hi)) if hi > lo else float(lo)


def _summary(scenario: Scenario, status: str, metrics: dict, trials: list, extra: dict | None = None,
             resolved: dict | None = None) -> dict:
    out = {
        "status": status,
        "scenario": scenario.to_dict() if resolved is None else resolved,
        "metrics": metrics,
        "trials": trials,
        "impctl_version": __version__,
        "seed": scenario.seed,
        "units": units_of(metrics, *trials),  # the one table of metric units (impctl/units.py)
    }
    if extra:
        out.update(extra)
    return out


def _finite_or_null(obj):
    """NaN and ±inf become null: summary.json stays valid JSON."""
    if isinstance(obj, float):
        return obj if np.isfinite(obj) else None
    if isinstance(obj, np.floating):
        return float(obj) if np.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite_or_null(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite_or_null(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _finite_or_null(obj.tolist())
    return obj


def write_summary(out_dir: Path, summary: dict, *, checkpoint: bool = False) -> Path:
    """summary.json, atomically. ``checkpoint``: the "running" summary a learning run rewrites
    after every trial (compact JSON and no fsync: it is replaced by the final, durable one)."""
    path = Path(out_dir) / "summary.json"
    indent = None if checkpoint else 2
    atomic_write_text(
        path, json.dumps(_finite_or_null(summary), indent=indent, default=_json_default, allow_nan=False) + "\n",
        durable=not checkpoint,
    )
    return path


def run_scenario(
    scenario: Scenario,
    out_dir: Path | None = None,
    *,
    viewer: bool | None = None,
    plots: bool | None = None,
    progress: Callable[[int, int, dict], None] | None = None,
    should_stop: Callable[[], bool] = lambda: False,
    experiment: Experiment | None = None,
    output_progress: Callable[[str], None] | None = None,
) -> RunResult:
    """Build (unless ``experiment``, built from ``scenario``, is given) and run ``scenario``;
    write results to ``out_dir`` when given. ``output_progress(message)`` is told which output
    is being written (the outputs of a long learning run take seconds).

    ``out_dir`` is owned by this run (:class:`impctl.rundir.RunDirectory`): locked against a
    concurrent run, cleared of a previous run's outputs, listed in its manifest. ``should_stop()``
    is polled at every control step: when it turns True (a signal), the current trial ends there
    (status ``stopped``), and what was simulated is written as usual.
    """
    if out_dir is None:
        return _run_scenario(scenario, None, viewer, plots, progress, should_stop, experiment, output_progress)
    out_dir = Path(out_dir)
    with RunDirectory(out_dir, outputs=RUN_OUTPUTS) as rundir:
        result = _run_scenario(scenario, out_dir, viewer, plots, progress, should_stop, experiment, output_progress)
        rundir.record(*result.files)
    return result


def _run_scenario(scenario, out_dir, viewer, plots, progress, should_stop, experiment, output_progress) -> RunResult:
    exp = experiment if experiment is not None else build(scenario)
    outputs = scenario.outputs
    viewer = outputs.viewer if viewer is None else viewer
    plots = outputs.plots if plots is None else plots
    task = scenario.task.model_dump()
    duration = scenario.simulation.duration_s
    meta = {"scenario": scenario.name, "seed": scenario.seed, "robot": exp.robot.name}
    limits = FailureLimits.from_task(task)
    torque_limit = exp.simulator.plant.torque_limit

    def metrics_of(traj):
        return trial_metrics(traj, task, torque_limit)

    def assess(traj, record):
        # the task's failure conditions, on the ground truth (after the learner's update)
        return assess_trial(traj, record, limits, task, torque_limit)

    def run_trial(k, rng, trial_rng):
        scale = _env_scale(exp, trial_rng)
        traj = exp.simulator.run(
            exp.controller,
            exp.reference,
            exp.q0,
            exp.v0,
            duration_s=duration,
            rng=rng,
            env_stiffness_scale=scale,
            metadata={**meta, "trial": k, "env_stiffness_scale": scale},
            should_stop=should_stop,
        )
        # the controller's declared logged quantities (the simulator records them; a simulator
        # that does not is completed here): metrics and plots look quantities up by role
        traj.metadata.setdefault("logged", logged.declarations(type(exp.controller).logged))
        params = exp.controller.trial_parameters()
        if params:
            traj.metadata["controller_parameters"] = params
        if k == 1 and worker is not None:
            latest["traj"] = traj
        return traj

    result = RunResult(summary={}, out_dir=out_dir)
    latest: dict = {}  # the first trial's trajectory, for the output worker
    # a learning run's figures and viewer.html are prepared in a worker process while its trials
    # run (impctl.outputs.OutputWorker); a single run, or a process that may not fork, writes
    # them at the end (PlotWriter, in this process's forked workers)
    worker = _output_worker(exp, out_dir, plots, viewer) if exp.learner is not None else None
    try:
        if exp.learner is None:
            traj = run_trial(1, np.random.default_rng(scenario.seed), np.random.default_rng([scenario.seed, 1]))
            metrics = metrics_of(traj)
            if traj.status in ("diverged", "stopped"):  # stopped: a signal; the part simulated is kept
                status, reason = traj.status, traj.message
            else:
                reasons = assess(traj, metrics)
                status, reason = ("failed", "; ".join(reasons)) if reasons else ("ok", "")
            traj.status, traj.message = status, reason
            metrics["status"] = status
            extra = {"status_reason": reason, "message": reason} if reason else None
            result.summary = _summary(scenario, status, metrics, [], extra)
            result.trajectories = {"": traj}
            if progress:
                progress(1, 1, metrics)
        else:
            stop = make_stop_rule(scenario)
            assert scenario.learner is not None
            keep_all = scenario.learner.keep_trials == "all"
            finished: list = []
            resolved = scenario.to_dict()  # once, not after every trial

            def on_trial(record):
                # summary.json after every trial: a crash or Ctrl-C keeps what finished
                finished.append(record)
                if "traj" in latest:  # the first trial: the output worker draws its figures now
                    worker.trial(f"trial_{record['k']:03d}", latest.pop("traj"))
                if progress:
                    progress(record["k"], stop.max_trials, record)
                if out_dir is not None:
                    write_summary(out_dir, _summary(scenario, "running", {}, finished, resolved=resolved),
                                  checkpoint=True)

            lr = run_trials(
                run_trial,
                exp.controller,
                exp.learner,
                stop,
                seed=scenario.seed,
                trial_metrics=metrics_of,
                on_trial=on_trial,
                should_stop=should_stop,
                retain=None if keep_all else _first_best_last(exp.learner),
                assess=assess,
            )
            trajectories = lr.trajectories
            ks = sorted(trajectories)
            learned = exp.learner.result()
            # the learner's own notion of its best trial (e.g. Roveda's optimal iteration) wins over
            # the stop metric's; without either, the last ok trial; never a trial that failed
            best = pick_best_trial(lr.trials, learned.get("best_trial"), lr.best_trial, ks[-1])
            chosen = ks if keep_all else sorted({ks[0], ks[-1]} | ({best} if best in trajectories else set()))
            kept = {k: trajectories[k] for k in chosen}
            if learned.get("best_trial") is not None and learned["best_trial"] != best:
                # the learner picked a trial that failed a task condition: not a result to show
                rejected = next((t for t in lr.trials if t["k"] == learned["best_trial"]), {})
                learned = {**learned, "best_trial": best, "learner_best_trial_rejected": {
                    "k": rejected.get("k"), "status": rejected.get("status"), "reason": rejected.get("reason", "")}}
            result.trajectories = {f"trial_{k:03d}": kept[k] for k in kept}
            n_bad = sum(t["status"] != "ok" for t in lr.trials)
            metrics = {
                "trials_run": len(lr.trials),
                "trials_not_ok": n_bad,
                "best_trial": best,
                "stop_reason": lr.stop_reason,
                "first": lr.trials[0],
                "last": lr.trials[-1],
                "learned": learned,
            }
            extra = {"status_reason": lr.status_reason} if lr.status_reason else None
            result.summary = _summary(scenario, lr.status, metrics, lr.trials, extra)
        if out_dir is not None:
            def tell(message: str) -> None:
                if output_progress is not None:
                    output_progress(message)

            result.files.append(write_summary(out_dir, result.summary))
            if worker is not None:  # figures and viewer.html in the output worker, meanwhile the .npz here
                worker.finish(result.summary, result.trajectories)
            # else the figures (the costliest output) are rendered in worker processes where that
            # is safe (impctl.outputs.PlotWriter) while this process writes the trajectories and viewer
            writer = _plots(out_dir, result, tell) if plots and worker is None else None
            try:
                if outputs.trajectory:
                    tell("trajectory.npz")
                    path = out_dir / "trajectory.npz"
                    single = result.trajectories.get("")
                    save_trajectories(path, single if single is not None else result.trajectories)
                    result.files.append(path)
                if viewer and worker is None:
                    tell("viewer.html")
                    result.files.extend(_viewer(out_dir, exp, result))
            except BaseException:
                if writer is not None:
                    writer.cancel()
                raise
            if writer is not None:
                result.files.extend(writer.wait())
            if worker is not None:
                result.files.extend(worker.wait(tell))
    except BaseException:
        if worker is not None:
            worker.cancel()  # the run failed or was aborted: what the worker finished stays
        raise
    return result


def _plots(out_dir: Path, result: RunResult, tell: Callable[[str], None]):
    from .outputs import PlotWriter  # matplotlib: imported only when plots are written

    return PlotWriter(out_dir, result.summary, result.trajectories,
                      progress=lambda i, n, name: tell(f"plot {i}/{n} {name}")).start()


def _output_worker(exp: Experiment, out_dir: Path | None, plots: bool, viewer: bool):
    """An :class:`impctl.outputs.OutputWorker` for a learning run that writes figures or a viewer
    page, when this process may fork one; else None (the outputs are written at the end)."""
    if out_dir is None or not (plots or viewer):
        return None
    from .outputs import OutputWorker, may_fork_worker

    if not may_fork_worker():
        return None
    return OutputWorker(out_dir, plots=plots, viewer=viewer, robot=exp.robot, resolved=exp.scenario.to_dict(),
                        tool_position0_m=exp.tool_position0_m, title=exp.scenario.name)


def _viewer(out_dir: Path, exp: Experiment, result: RunResult) -> list[Path]:
    from .outputs import viewer_page

    return [viewer_page(out_dir, exp.robot, exp.scenario.to_dict(), exp.tool_position0_m, exp.scenario.name,
                        result.summary, result.trajectories)]
