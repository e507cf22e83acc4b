"""Plots: which files a run's data gives, that they show that data, and that every axis has units."""

from __future__ import annotations

import re

import numpy as np
import pytest
from PIL import Image

from impctl.exceptions import ImpctlError
from impctl.trajectory import Trajectory
from impctl.viz import plots

N = 400
T = np.arange(N) * 2.5e-3  # s


def make_traj(k: int, *, force=True, info=None, space="cartesian") -> Trajectory:
    """A synthetic trial: the tool follows a smooth path; a contact force along z that improves with k."""
    s = 0.5 - 0.5 * np.cos(np.pi * T / T[-1])
    desired = np.column_stack([0.4 + 0.1 * s, 0.05 * s, 0.3 - 0.02 * s])
    actual = desired + (0.01 / k) * np.column_stack([np.sin(5 * T), np.cos(3 * T), np.zeros(N)])
    wrench = np.zeros((N, 6))
    if force:
        wrench[:, 2] = 10.0 * (1 - np.exp(-T / 0.1)) * (1 + 0.3 / k * np.sin(20 * T))
    nq = 2
    q = np.column_stack([np.sin(T), np.cos(T)])
    return Trajectory(
        t=T, q=q, v=np.gradient(q, T, axis=0), tau=np.zeros((N, nq)),
        desired_position=desired if space == "cartesian" else q + 0.01 / k,
        desired_velocity=np.zeros((N, 3 if space == "cartesian" else nq)),
        desired_acceleration=np.zeros((N, 3 if space == "cartesian" else nq)),
        wrench_measured=wrench, wrench_true=wrench, tool_position=actual,
        tool_rotation=np.tile(np.eye(3), (N, 1, 1)), env_state=np.zeros((N, 0)),
        info=info or {}, metadata={"reference_space": space},
    )


SUMMARY = {"status": "ok", "scenario": {"task": {"force_target_n": 10.0, "force_axis": [0, 0, 1]}},
           "metrics": {}, "trials": [], "impctl_version": "0"}


def learning_summary(n=8):
    trials = [{"k": k, "status": "ok", "force_rms_error_n": 3.0 / k, "position_error_rms_m": 1e-2 / k**2,
               "Gp": 1.0 + 0.1 * k, "xi": 0.5 + 0.02 * k, "duration_s": 1.0, "stop_reason": ""}
              for k in range(1, n + 1)]
    return {**SUMMARY, "trials": trials}


def check_units(fig):
    """Every visible axis that shows data has a y label with a unit in parentheses."""
    for ax in fig.axes:
        if not ax.get_visible() or not ax.lines:
            continue
        label = ax.get_ylabel()
        assert re.search(r"\(.+\)", label), f"no unit in the y label {label!r} of {ax.get_title()!r}"
    bottoms = [ax for ax in fig.axes if ax.get_visible() and ax.get_xlabel()]
    assert bottoms and all(a.get_xlabel() in ("time (s)", "trial k") for a in bottoms)


def test_single_free_space_run_gives_tracking_only(tmp_path):
    traj = make_traj(1, force=False)
    paths = plots.write_plots(tmp_path, SUMMARY, {"": traj})
    assert [p.name for p in paths] == ["tracking.png"]
    with Image.open(paths[0]) as img:
        assert img.format == "PNG" and img.size[0] >= 600
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tracking.png"]  # nothing temporary left


def test_tracking_figure_shows_desired_and_actual(tmp_path):
    traj = make_traj(2)
    fig = plots.figure_tracking({"": traj})
    check_units(fig)
    x_ax = fig.axes[0]
    ys = [line.get_ydata() for line in x_ax.lines]
    assert any(np.array_equal(y, traj.desired_position[:, 0]) for y in ys)
    assert any(np.array_equal(y, traj.tool_position[:, 0]) for y in ys)
    err = fig.axes[-1].lines[0].get_ydata()
    assert err == pytest.approx(1e3 * np.linalg.norm(traj.tool_position - traj.desired_position, axis=1))


def test_joint_space_tracking():
    traj = make_traj(1, force=False, space="joint")
    fig = plots.figure_tracking({"": traj})
    check_units(fig)
    assert fig.axes[0].lines[0].get_ydata() == pytest.approx(traj.desired_position[:, 0] - traj.q[:, 0])


def test_force_figure_shows_the_target_along_the_task_axis():
    traj = make_traj(1)
    fig = plots.figure_force({"": traj}, SUMMARY)
    check_units(fig)
    axis_ax = fig.axes[3]
    assert axis_ax.lines[0].get_ydata() == pytest.approx(traj.wrench_measured[:, 2])
    target = [line for line in axis_ax.lines if "target" in line.get_label()]
    assert target and target[0].get_ydata()[0] == pytest.approx(10.0)


def test_learning_run_gives_the_paper_layouts(tmp_path):
    K = np.stack([np.diag([300.0 + 100 * np.sin(t), 500.0, 800.0 + t]) for t in T])
    D = 2 * np.sqrt(K)
    w = np.column_stack([np.sin(7 * T), 0.5 * np.cos(7 * T)])
    info = {"stiffness": K, "damping": D, "gamma_max_eig": -1.0 - T, "impedance_error": w,
            "position_error": np.zeros((N, 2))}
    trajs = {"trial_001": make_traj(1, info=info), "trial_004": make_traj(4),
             "trial_008": make_traj(8, info=info)}
    summary = learning_summary()
    paths = plots.write_plots(tmp_path, summary, trajs)
    names = {p.name for p in paths}
    assert names == {"tracking.png", "force.png", "metrics_per_trial.png", "impedance_error_trial_001.png",
                     "impedance_error_trial_008.png", "interaction_force_trials.png", "learned_gains.png",
                     "stiffness_profile.png", "damping_profile.png", "gamma_eigenvalues.png"}
    for p in paths:
        with Image.open(p) as img:
            assert img.format == "PNG"
    figs = plots.figures(summary, trajs)
    for fig in figs.values():
        check_units(fig)

    # Duan Figs. 8-9: the diagonal of K and D over time, one axis per direction
    kfig = figs["stiffness_profile.png"]
    assert kfig.axes[0].lines[0].get_ydata() == pytest.approx(K[:, 0, 0])
    assert kfig.axes[2].get_ylabel() == "K_z (N/m)"
    assert figs["damping_profile.png"].axes[1].lines[0].get_ydata() == pytest.approx(D[:, 1, 1])
    assert figs["damping_profile.png"].axes[1].get_ylabel() == "D_y (N·s/m)"
    # Duan Fig. 10
    assert figs["gamma_eigenvalues.png"].axes[0].lines[0].get_ydata() == pytest.approx(-1.0 - T)
    # Li/Ge Figs. 2-9: w per axis on top, desired and actual positions below
    ifig = figs["impedance_error_trial_008.png"]
    assert ifig.axes[0].lines[0].get_ydata() == pytest.approx(w[:, 0])
    assert ifig.axes[1].lines[0].get_ydata() == pytest.approx(w[:, 1])
    assert ifig.axes[0].get_ylabel() == "impedance error w (N·m)"  # as many components as joints
    pos = [line.get_ydata() for line in ifig.axes[2].lines] if len(ifig.axes) == 4 else None
    assert pos is not None and np.array_equal(pos[1], trajs["trial_008"].tool_position[:, 0])
    # Roveda Fig. 5: Gp and xi against k
    gfig = figs["learned_gains.png"]
    assert gfig.axes[0].lines[0].get_xdata() == pytest.approx(np.arange(1, 9))
    assert gfig.axes[0].lines[0].get_ydata() == pytest.approx([1.0 + 0.1 * k for k in range(1, 9)])
    assert gfig.axes[1].lines[0].get_ydata() == pytest.approx([0.5 + 0.02 * k for k in range(1, 9)])
    # Roveda Fig. 6: one force curve per chosen trial, plus the target
    ffig = figs["interaction_force_trials.png"]
    assert [line.get_label() for line in ffig.axes[0].lines] == ["k = 1", "k = 4", "k = 8", "target 10 N"]
    # per-trial metrics: strings and the trial number are not plotted; log scale over decades
    mfig = figs["metrics_per_trial.png"]
    titles = {ax.get_title(): ax for ax in mfig.axes if ax.get_visible()}
    assert set(titles) == {"force_rms_error_n", "position_error_rms_m", "Gp", "xi"}
    assert titles["position_error_rms_m"].get_yscale() == "log"
    assert titles["xi"].get_yscale() == "linear"


@pytest.mark.parametrize("name,unit", [("force_rms_error_n", "N"), ("position_error_rms_m", "m"),
                                       ("P_best_nm", "N·m"), ("settling_time_s", "s"), ("Gp", "–"),
                                       ("joint_error_max_rad", "rad"), ("G_d_nspm", "N·s/m")])
def test_metric_units_from_names(name, unit):
    assert plots.unit_from_name(name) == unit


def test_bad_inputs_are_rejected(tmp_path):
    with pytest.raises(ImpctlError, match="summary must be a dict"):
        plots.write_plots(tmp_path, [], {})
    with pytest.raises(ImpctlError, match=r"trajectories\['x'\] is a int, expected a Trajectory"):
        plots.write_plots(tmp_path, SUMMARY, {"x": 3})
