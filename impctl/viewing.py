"""Glue between a results directory and the viewer (``impctl view DIR``).

Reads ``DIR/summary.json`` (the resolved scenario: robot, environment) and
``DIR/trajectory.npz``, rebuilds the robot's kinematic model and hands both to
:mod:`impctl.viz.viewer` (imported lazily: ``import impctl`` never imports meshcat).
"""

from __future__ import annotations

import webbrowser
from pathlib import Path

import numpy as np

from .model import RobotModel, load_robot
from .outputs import load_results, shown_trial_keys
from .trajectory import Trajectory
from .units import with_unit


def robot_from_resolved(resolved: dict, base_dir: Path | None = None) -> RobotModel:
    """The robot of a resolved scenario (as written in summary.json)."""
    cfg = resolved["robot"]
    source = cfg.get("name") or cfg.get("urdf")
    if cfg.get("urdf") and base_dir is not None and not Path(cfg["urdf"]).is_absolute():
        source = str((base_dir / cfg["urdf"]).resolve())
    return load_robot(source, tool_frame=cfg.get("tool_frame"), gravity_mps2=cfg.get("gravity_mps2"),
                      armature_kgm2=cfg.get("armature_kgm2"))


def environment_for_viewer(resolved: dict, tool_position0_m) -> dict:
    """The environment section with the surface point resolved to world coordinates (m).

    Only surfaces (``plane``, ``moving_plane``) have a point; ``free`` and ``force_pulses``
    (external pushes at the tool, no surface) pass through unchanged.
    """
    env = dict(resolved.get("environment") or {"kind": "free"})
    if env.get("kind", "free") in ("plane", "moving_plane"):
        if env.get("point_m") is not None:
            env["point_resolved_m"] = list(env["point_m"])
        else:
            env["point_resolved_m"] = (np.asarray(tool_position0_m) + np.asarray(env["point_offset_m"])).tolist()
    return env


def trial_labels(summary: dict, keys) -> dict[str, str]:
    """Labels such as "trial 1 (first)", "trial 7 (best)", "trial 12 (last)" for kept trials.

    With a stop metric (``learner.stop.metric``), its value follows with its unit from the
    one table of metric units (:mod:`impctl.units`): "trial 7 (best), force_rms_error_n = 0.41 N".
    """
    metrics = summary.get("metrics", {})
    trials = summary.get("trials") or []
    best = metrics.get("best_trial")
    first = trials[0]["k"] if trials else None
    last = trials[-1]["k"] if trials else None
    stop_metric = (((summary.get("scenario") or {}).get("learner") or {}).get("stop") or {}).get("metric")
    records = {rec.get("k"): rec for rec in trials}
    labels = {}
    for key in keys:
        if not key.startswith("trial_"):
            continue
        k = int(key.split("_")[1])
        tags = [name for name, value in (("first", first), ("best", best), ("last", last)) if value == k]
        labels[key] = f"trial {k}" + (f" ({', '.join(tags)})" if tags else "")
        value = records.get(k, {}).get(stop_metric) if stop_metric else None
        if stop_metric and isinstance(value, (int, float)) and not isinstance(value, bool):
            labels[key] += f", {stop_metric} = {with_unit(stop_metric, value)}"
    return labels


def viewer_trials(summary: dict, trajectories: dict[str, Trajectory]) -> dict[str, Trajectory]:
    """The trials the viewer shows: the first, best and last of a learning run (all of a single run).

    A run that keeps every trial (``learner.keep_trials: all``, e.g. for the papers' Figs. 2-4)
    still shows only these three in the browser, so the page stays small and quick to load.
    """
    return {key: trajectories[key] for key in shown_trial_keys(summary, trajectories)}


def view_results(results_dir: Path, *, open_browser: bool = True, host: str = "127.0.0.1") -> str:
    """Serve a results directory's scene live on the loopback interface; returns the URL."""
    summary, trajectories = load_results(results_dir)
    trajectories = viewer_trials(summary, trajectories)
    resolved = summary["scenario"]
    robot = robot_from_resolved(resolved)
    first = next(iter(trajectories.values()))
    environment = environment_for_viewer(resolved, first.tool_position[0])
    from .viz.viewer import serve_viewer

    url = serve_viewer(robot, trajectories, environment, host=host, labels=trial_labels(summary, trajectories))
    if open_browser:
        try:
            webbrowser.open(str(url))
        except webbrowser.Error:
            pass
    return str(url)
