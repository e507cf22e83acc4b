"""Plots: which files a run's data gives, that they show that data, and that every axis has units."""

from __future__ import annotations

import re

import numpy as np
import pytest
from PIL import Image

from impctl import logged
from impctl.exceptions import ImpctlError
from impctl.logged import Logged, declarations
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
        info=info or {}, metadata={"reference_space": space, "logged": _declared(info or {})},
    )


# what a controller declares for these keys (impctl.logged): the plots look quantities up by role
_ROLE_OF = {"stiffness": logged.STIFFNESS, "damping": logged.DAMPING, "gamma_max_eig": logged.GAMMA_MAX_EIG,
            "impedance_error": logged.IMPEDANCE_ERROR, "position_error": logged.TASK_POSITION_ERROR}


def _declared(info: dict) -> list[dict]:
    return declarations(Logged(key, np.shape(v)[1:], "-", role=_ROLE_OF.get(key)) for key, v in info.items())


SUMMARY = {"status": "ok", "scenario": {"task": {"force_target_n": 10.0, "force_axis": [0, 0, 1]}},
           "metrics": {}, "trials": [], "impctl_version": "0"}


def learning_summary(n=8):
    trials = [{"k": k, "status": "ok", "force_rms_error_n": 3.0 / k, "position_error_rms_m": 1e-2 / k**2,
               "Gp": 1.0 + 0.1 * k, "xi": 0.5 + 0.02 * k, "duration_s": 1.0, "stop_reason": ""}
              for k in range(1, n + 1)]
    return {**SUMMARY, "trials": trials}


TRIAL_INDEX = "trial k"  # the one label without a unit: a trial number (x axes, colorbars)


def _colorbar_axes(fig):
    return {id(im.colorbar.ax) for ax in fig.axes for im in ax.collections if getattr(im, "colorbar", None)} | {
        id(ax) for ax in fig.axes if ax.get_label() == "<colorbar>"}


def check_units(fig):
    """Every axis label of a visible axis carries a unit in parentheses (a trial number: "trial k")."""
    bars = _colorbar_axes(fig)
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        if id(ax) in bars:
            assert ax.get_ylabel() == TRIAL_INDEX, ax.get_ylabel()
            continue
        if not ax.lines:
            continue
        label = ax.get_ylabel()
        assert re.search(r"\(.+\)", label), f"no unit in the y label {label!r} of {ax.get_title()!r}"
        assert "unknown" not in label, f"unknown unit in {label!r} of {ax.get_title()!r}"
        xlabel = ax.get_xlabel()
        assert not xlabel or xlabel == TRIAL_INDEX or re.search(r"\(.+\)", xlabel), xlabel
    bottoms = [ax for ax in fig.axes if ax.get_visible() and ax.get_xlabel() and id(ax) not in bars]
    assert bottoms and all(a.get_xlabel() in ("time (s)", TRIAL_INDEX) for a in bottoms)


def check_layout(fig):
    """No legend overlaps an axes, every legend lies inside the figure, the suptitle overlaps nothing.

    Bounding boxes in display pixels after drawing (matplotlib's window extents).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.transforms import Bbox

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    figbox = fig.bbox
    axes = [ax for ax in fig.axes if ax.get_visible()]

    def inner(box, px=1.0):
        return Bbox.from_extents(box.x0 + px, box.y0 + px, box.x1 - px, box.y1 - px)

    legends = list(fig.legends) + [ax.get_legend() for ax in axes if ax.get_legend() is not None]
    for legend in legends:
        box = legend.get_window_extent(renderer)
        assert figbox.x0 - 1 <= box.x0 and box.x1 <= figbox.x1 + 1 and figbox.y0 - 1 <= box.y0 \
            and box.y1 <= figbox.y1 + 1, f"legend {box} runs off the figure {figbox}"
        for ax in axes:
            assert not inner(box).overlaps(ax.get_window_extent(renderer)), (
                f"legend {[t.get_text() for t in legend.get_texts()]} overlaps the axes {ax.get_ylabel()!r}")
    # every text the draw shows lies inside the figure (nothing clipped), and no axis's tick labels,
    # label or offset text run into another axes (window extents of what was drawn)
    frames = {id(ax): ax.get_window_extent(renderer) for ax in axes}
    for ax in axes:
        boxes = [(f"{name} axis of {ax.get_ylabel() or ax.get_title()!r}", axis.get_tightbbox(renderer))
                 for name, axis in (("x", ax.xaxis), ("y", ax.yaxis))]
        boxes += [(f"title {t.get_text()!r}", t.get_window_extent(renderer))
                  for t in (ax.title, ax._left_title, ax._right_title) if t.get_text()]
        for what, box in boxes:
            if box is None or box.width == 0:
                continue
            assert figbox.x0 - 1 <= box.x0 and box.x1 <= figbox.x1 + 1 and figbox.y0 - 1 <= box.y0 \
                and box.y1 <= figbox.y1 + 1, f"the {what} runs off the figure: {box} vs {figbox}"
            for other in axes:
                if other is not ax and id(other) in frames:
                    assert not inner(box, 2.0).overlaps(frames[id(other)]), (
                        f"the {what} runs into the axes {other.get_ylabel() or other.get_title()!r}")
    title = fig._suptitle
    if title is not None and title.get_text():
        tbox = inner(title.get_window_extent(renderer))
        for ax in axes:
            assert not tbox.overlaps(ax.get_window_extent(renderer)), f"suptitle overlaps {ax.get_ylabel()!r}"
            if ax.get_title():
                assert not tbox.overlaps(ax.title.get_window_extent(renderer)), (
                    f"suptitle overlaps the title {ax.get_title()!r}")
    return legends


def test_single_free_space_run_gives_tracking_only(tmp_path):
    traj = make_traj(1, force=False)
    paths = plots.write_plots(tmp_path, SUMMARY, {"": traj})
    assert [p.name for p in paths] == ["tracking.png"]
    with Image.open(paths[0]) as img:
        assert img.format == "PNG" and img.size[0] >= 600
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tracking.png"]  # nothing temporary left


def test_write_plots_reports_progress_before_each_figure(tmp_path):
    traj = make_traj(1, force=False)
    calls = []
    paths = plots.write_plots(tmp_path, SUMMARY, {"": traj}, progress=lambda i, n, name: calls.append((i, n, name)))
    assert calls and [c[0] for c in calls] == list(range(1, len(calls) + 1))
    assert all(n == len(calls) for _, n, _ in calls)
    # every file written was announced before it was built
    assert {p.name for p in paths} <= {name for _, _, name in calls}


def test_tracking_figure_shows_desired_and_actual(tmp_path):
    traj = make_traj(2)
    fig = plots.figure_tracking({"": traj})
    check_units(fig)
    x_ax = fig.axes[0]
    ys = [line.get_ydata() for line in x_ax.lines]
    assert any(np.array_equal(y, traj.desired_position[:, 0]) for y in ys)
    assert any(np.array_equal(y, traj.tool_position[:, 0]) for y in ys)
    err = [ax for ax in fig.axes if ax.get_ylabel().startswith("‖")][0].lines[0].get_ydata()
    assert err == pytest.approx(1e3 * np.linalg.norm(traj.tool_position - traj.desired_position, axis=1))


def test_joint_space_tracking():
    traj = make_traj(1, force=False, space="joint")
    fig = plots.figure_tracking({"": traj})
    check_units(fig)
    check_layout(fig)
    assert fig.axes[0].get_ylabel() == "q1,d − q1 (rad)"
    assert fig.axes[0].lines[0].get_ydata() == pytest.approx(traj.desired_position[:, 0] - traj.q[:, 0])


def test_force_figure_shows_the_target_along_the_task_axis():
    traj = make_traj(1)
    fig = plots.figure_force({"": traj}, SUMMARY)
    check_units(fig)
    check_layout(fig)
    # only z carries force: f_z and the force along the task axis (z)
    assert [ax.get_ylabel() for ax in fig.axes] == ["f_z (N)", "f along task axis (N)"]
    axis_ax = fig.axes[-1]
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
    # Li/Ge Figs. 2-9: w of every joint in one panel on top, desired and actual positions below
    ifig = figs["impedance_error_trial_008.png"]
    assert ifig.axes[0].lines[0].get_ydata() == pytest.approx(w[:, 0])
    assert ifig.axes[0].lines[1].get_ydata() == pytest.approx(w[:, 1])
    assert ifig.axes[0].get_ylabel() == "impedance error (N·m)"  # as many components as joints
    pos = [line.get_ydata() for line in ifig.axes[1].lines] if len(ifig.axes) == 3 else None  # w, x, y
    assert pos is not None and np.array_equal(pos[1], trajs["trial_008"].tool_position[:, 0])
    # Roveda Fig. 5: Gp and xi against k
    gfig = figs["learned_gains.png"]
    assert gfig.axes[0].lines[0].get_xdata() == pytest.approx(np.arange(1, 9))
    assert gfig.axes[0].lines[0].get_ydata() == pytest.approx([1.0 + 0.1 * k for k in range(1, 9)])
    assert gfig.axes[1].lines[0].get_ydata() == pytest.approx([0.5 + 0.02 * k for k in range(1, 9)])
    # Roveda Fig. 6: one force curve per chosen trial, plus the target
    ffig = figs["interaction_force_trials.png"]
    labels = [line.get_label() for line in ffig.axes[0].lines]
    assert labels[1:] == ["k = 1 (first)", "k = 8 (last)", "target 10 N"] and labels[0].startswith("_")
    assert ffig.axes[0].lines[1].get_ydata() == pytest.approx(trajs["trial_001"].wrench_measured[:, 2])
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


def planar_traj(k: int) -> Trajectory:
    """A planar arm's trial: x and y move, z stays at 0 (desired and actual), force along x."""
    traj = make_traj(k)
    traj.desired_position[:, 2] = 0.0
    traj.tool_position[:, 2] = 0.0
    traj.wrench_measured[:, 0] = traj.wrench_measured[:, 2]
    traj.wrench_measured[:, 2] = 0.0
    traj.wrench_true[:] = traj.wrench_measured
    return traj


def thirty_trials():
    trajs = {f"trial_{k:03d}": planar_traj(k) for k in range(1, 31)}
    trials = [{"k": k, "status": "ok", "force_rms_error_n": 3.0 / k, "f_max": 12.0 - 2.0 / k, "f_s": 10.0 - 1 / k,
               "Gp": 1.0 + 0.01 * k, "xi": 0.5, "n_peaks": 2} for k in range(1, 31)]
    summary = {**SUMMARY, "scenario": {"task": {"force_target_n": 10.0, "force_axis": [1, 0, 0]}},
               "metrics": {"best_trial": 17}, "trials": trials}
    return summary, trajs


def test_learning_figures_colour_trials_emphasise_first_best_last_and_keep_legends_off_the_axes():
    summary, trajs = thirty_trials()
    figs = plots.figures(summary, trajs)
    assert {"tracking.png", "force.png", "metrics_per_trial.png", "interaction_force_trials.png",
            "learned_gains.png"} <= set(figs)
    for name, fig in figs.items():
        check_units(fig)
        legends = check_layout(fig)
        for legend in legends:  # no per-trial entries: at most first/best/last, desired, target, best line
            assert len(legend.get_texts()) <= 6, (name, [t.get_text() for t in legend.get_texts()])
    # tracking: a planar arm draws x and y only, not an empty z panel
    tracking = figs["tracking.png"]
    bars = _colorbar_axes(tracking)
    panels = [ax for ax in tracking.axes if id(ax) not in bars]
    assert [ax.get_ylabel() for ax in panels] == ["x (m)", "y (m)", "‖x − x_d‖ (mm)"]
    assert len(panels[0].lines) == 30 + 3  # every trial, plus the desired path of first/best/last
    (legend,) = tracking.legends
    assert [t.get_text() for t in legend.get_texts()] == ["k = 1 (first)", "k = 17 (best)", "k = 30 (last)",
                                                          "desired"]
    # colours along one colormap, with a colorbar over the trials 1..30 with integer ticks
    (cbar_ax,) = [ax for ax in tracking.axes if id(ax) in bars]
    ticks = [t for t in cbar_ax.get_yticks() if 1 <= t <= 30]
    assert ticks and all(float(t).is_integer() for t in ticks)
    colorbar = cbar_ax._colorbar
    assert (colorbar.norm.vmin, colorbar.norm.vmax) == (1, 30)
    actual = [line for line in panels[0].lines if line.get_linestyle() == "-"]
    assert len(actual) == 30
    for k, line in zip(sorted(range(1, 31), key=lambda k: (k in (1, 17, 30), k)), actual):
        assert line.get_color() == pytest.approx(colorbar.cmap(colorbar.norm(k))), k
        assert line.get_linewidth() == (1.8 if k in (1, 17, 30) else 0.8)
    # force: only f_x carries force (z is zero, y is zero): f_x and the task axis
    force_panels = [ax for ax in figs["force.png"].axes if ax.get_ylabel() != TRIAL_INDEX]
    assert [ax.get_ylabel() for ax in force_panels] == ["f_x (N)", "f along task axis (N)"]


def test_metrics_per_trial_units_integer_trial_ticks_and_best_trial():
    summary, _ = thirty_trials()
    fig = plots.figure_metrics_per_trial(summary)
    check_units(fig)
    check_layout(fig)
    by_title = {ax.get_title(): ax for ax in fig.axes if ax.get_visible()}
    # Roveda's f_max and f_s are forces (they were labelled (–) and (s))
    assert by_title["f_max"].get_ylabel() == "(N)" and by_title["f_s"].get_ylabel() == "(N)"
    assert by_title["Gp"].get_ylabel() == "(–)" and by_title["n_peaks"].get_ylabel() == "(count)"
    for ax in by_title.values():
        ticks = [t for t in ax.get_xticks() if 1 <= t <= 30]
        assert ticks and all(float(t).is_integer() for t in ticks), (ax.get_title(), ticks)
        best = [line for line in ax.lines if line.get_label() == "best trial k = 17"]
        assert best and best[0].get_xdata()[0] == 17


def test_figures_of_a_real_learning_run_pass_the_same_checks():
    """li_ge_contact (planar 2-link arm on a wall), 4 trials: real data through the same checks."""
    from impctl.experiment import run_scenario
    from impctl.scenario import load_scenario

    result = run_scenario(load_scenario("li_ge_contact", ["learner.trials=4"]), None, viewer=False, plots=False)
    figs = plots.figures(result.summary, result.trajectories)
    assert "tracking.png" in figs and "force.png" in figs
    for fig in figs.values():
        check_units(fig)
        check_layout(fig)
    tracking = figs["tracking.png"]
    labels = [ax.get_ylabel() for ax in tracking.axes if ax.get_ylabel() != TRIAL_INDEX]
    assert "z (m)" not in labels and labels[:2] == ["x (m)", "y (m)"]
