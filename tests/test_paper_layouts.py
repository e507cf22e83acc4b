"""The papers' figure layouts (issue #19): each figure shows what its caption in the paper plots
against what, with the axis quantities and units the caption implies.

| paper figure | caption (paper text) | impctl file |
|---|---|---|
| Li & Ge Figs. 2–9 | "impedance error, actual trajectory and desired trajectory at k = 1, 10, 30" (panels: impedance error (Nm) w1, w2; position (m) x_d, x; position (m) y_d, y; against time) | ``impedance_error_<trial>.png`` |
| Roveda Fig. 4 | "Reward function P through the learning procedure. Optimal iteration k_opt" | ``reward_per_trial.png`` |
| Roveda Fig. 5 | "Learned force-tracking control gain and impedance control damping ratio through iterations" | ``learned_gains.png`` |
| Roveda Fig. 6 | "Interaction force through iterations" | ``interaction_force_trials.png`` |
| Duan Fig. 8 | "Varying stiffness profiles" (x, y and z directions, over time) | ``stiffness_profile.png`` |
| Duan Fig. 9 | "Varying damping profiles" | ``damping_profile.png`` |
| Duan Fig. 10 | "The evolution of the eigenvalues in Eq. (28)" | ``gamma_eigenvalues.png`` |
| Jung & Hsia Fig. 9 | "Force Tracking Circular Trajectory with Environment Stiffness Identification Method" | ``jung_hsia_force_<trial>.png`` |

Huang & Chien's text ends before its simulation section: it has no figure to compare with.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_plots import N, T, learning_summary, make_traj

from impctl import logged
from impctl.logged import Logged, declarations
from impctl.viz import plots


def _with(traj, info: dict, declared: list[Logged]):
    traj.info.update(info)
    traj.metadata["logged"] = declarations(declared)
    return traj


def _labels(fig):
    return [ax.get_ylabel() for ax in fig.axes if ax.get_visible() and ax.lines]


def _bottom_xlabel(fig):
    return [ax.get_xlabel() for ax in fig.axes if ax.get_visible() and ax.get_xlabel()]


def test_li_ge_figs_2_to_9_impedance_error_and_positions_over_time():
    """Li & Ge: one panel with every joint's impedance error (N·m) — the paper's w1 and w2 together —
    then the desired and actual x and y positions (m), all against time."""
    w = np.column_stack([np.sin(7 * T), 0.5 * np.cos(7 * T)])
    traj = _with(make_traj(3), {"impedance_error": w},
                 [Logged("impedance_error", ("nv",), "N·m", role=logged.IMPEDANCE_ERROR)])
    traj.desired_position[:, 2] = traj.desired_position[0, 2]  # a planar task: z does not move
    traj.tool_position[:, 2] = traj.tool_position[0, 2]
    fig = plots.figure_impedance_error("trial_010", traj)
    labels = _labels(fig)
    assert labels == ["impedance error (N·m)", "x position (m)", "y position (m)"]
    err, x, y = [ax for ax in fig.axes if ax.get_visible() and ax.lines]
    assert [line.get_label() for line in err.lines] == ["w1", "w2"]
    assert err.lines[0].get_ydata() == pytest.approx(w[:, 0]) and err.lines[1].get_ydata() == pytest.approx(w[:, 1])
    for ax, c in ((x, 0), (y, 1)):
        desired, actual = ax.lines
        assert desired.get_linestyle() == "--" and desired.get_ydata() == pytest.approx(traj.desired_position[:, c])
        assert actual.get_ydata() == pytest.approx(traj.tool_position[:, c])
        assert desired.get_xdata() == pytest.approx(T)
    assert _bottom_xlabel(fig) == ["time (s)"]
    assert fig._suptitle.get_text().endswith("at k = 10")  # the caption's "at k=10"


def test_roveda_fig_4_reward_through_the_trials_with_the_optimal_one():
    summary = learning_summary(6)
    for rec in summary["trials"]:
        rec["P"] = 5.0 / rec["k"] + 0.3 * rec["k"]
    summary["metrics"] = {"best_trial": 4}
    fig = plots.figure_reward(summary)
    (ax,) = fig.axes
    assert ax.get_ylabel() == "reward P (N·m)" and ax.get_xlabel() == "trial k"
    assert ax.lines[0].get_xdata() == pytest.approx(np.arange(1, 7))
    assert ax.lines[0].get_ydata() == pytest.approx([5.0 / k + 0.3 * k for k in range(1, 7)])
    star = ax.lines[1]
    assert list(star.get_xdata()) == [4] and "k_opt = 4" in star.get_label()
    assert plots.figure_reward(learning_summary(3)) is None  # no reward: no Fig. 4


def test_roveda_figs_5_and_6_gains_and_force_through_the_trials():
    summary = learning_summary(5)
    gains = plots.figure_learned_gains(summary)
    assert _labels(gains) == ["force-tracking gain G_p (–)", "damping ratio ξ (–)"]
    assert _bottom_xlabel(gains) == ["trial k"]
    trajs = {f"trial_00{k}": make_traj(k) for k in (1, 3, 5)}
    force = plots.figure_interaction_force_trials(trajs, summary)
    ax = force.axes[0]
    assert ax.get_ylabel() == "interaction force (N)" and ax.get_xlabel() == "time (s)"
    assert len([line for line in ax.lines if np.size(line.get_xdata()) == N]) == 3  # one curve per trial


def test_duan_figs_8_to_10_profiles_and_every_eigenvalue_over_time():
    K = np.stack([np.diag([300.0 + 100 * np.sin(t), 500.0, 800.0 + t]) for t in T])
    eig = np.column_stack([-30.0 - T, -20.0 - T, -1.0 - T])
    traj = _with(make_traj(1), {"stiffness": K, "damping": 2 * np.sqrt(K), "gamma_eigenvalues": eig,
                                "gamma_max_eig": eig[:, -1]},
                 [Logged("stiffness", (3, 3), "N/m", role=logged.STIFFNESS),
                  Logged("damping", (3, 3), "N·s/m", role=logged.DAMPING),
                  Logged("gamma_eigenvalues", (3,), "N/(m·s)", role=logged.GAMMA_EIGENVALUES),
                  Logged("gamma_max_eig", (), "N/(m·s)", role=logged.GAMMA_MAX_EIG)])
    trajs = {"": traj}
    kfig = plots.figure_profile(trajs, logged.STIFFNESS, "K", "N/m", "Variable stiffness profiles")
    assert _labels(kfig) == ["K_x (N/m)", "K_y (N/m)", "K_z (N/m)"] and _bottom_xlabel(kfig) == ["time (s)"]
    dfig = plots.figure_profile(trajs, logged.DAMPING, "D", "N·s/m", "Variable damping profiles")
    assert _labels(dfig) == ["D_x (N·s/m)", "D_y (N·s/m)", "D_z (N·s/m)"]
    gfig = plots.figure_gamma_eigenvalues(trajs)
    (ax,) = gfig.axes
    assert ax.get_ylabel() == "eigenvalues of Γ (N/(m·s))" and ax.get_xlabel() == "time (s)"
    curves = [line for line in ax.lines if np.size(line.get_xdata()) == N]
    assert [line.get_label() for line in curves] == ["λ1", "λ2", "λ3"]  # every eigenvalue, as the caption
    for c, line in enumerate(curves):
        assert line.get_ydata() == pytest.approx(eig[:, c])


def test_jung_hsia_fig_9_force_tracking_and_stiffness_identification_over_time():
    f = 20.0 * (1 - np.exp(-T / 0.2))
    traj = _with(make_traj(1), {"contact_force": f, "stiffness_estimate": np.full(N, 9000.0)},
                 [Logged("contact_force", (), "N", role=logged.CONTACT_FORCE),
                  Logged("stiffness_estimate", (), "N/m", role=logged.ENVIRONMENT_STIFFNESS_ESTIMATE)])
    summary = {"scenario": {"environment": {"kind": "plane", "stiffness_npm": 10000.0},
                            "controller": {"params": {"target_force_n": 20.0, "push_direction": [0, 0, 1]}}}}
    fig = plots.figure_jung_hsia_force("", traj, summary)
    force, stiffness = fig.axes
    assert force.get_ylabel() == "pressing force (N)" and stiffness.get_ylabel() == "environment stiffness (N/m)"
    assert _bottom_xlabel(fig) == ["time (s)"]
    assert any(line.get_label() == "f_d" and set(line.get_ydata()) == {20.0} for line in force.lines)
    assert any(line.get_label() == "true k_e" for line in stiffness.lines)


def test_duan_controller_logs_every_eigenvalue_of_gamma():
    """The Duan controller's logged eigenvalues of Γ (eq. (28)): three, ascending, the largest the
    logged gamma_max_eig; Fig. 10 draws all three from a real run."""
    from impctl.experiment import run_scenario
    from impctl.loading import load_scenario

    result = run_scenario(load_scenario("duan_placement", ["simulation.duration_s=1"]), viewer=False, plots=False)
    traj = result.trajectories[""]
    eig = logged.find(traj, logged.GAMMA_EIGENVALUES)
    assert eig.shape == (len(traj), 3) and np.all(np.diff(eig, axis=1) >= 0)
    np.testing.assert_array_equal(eig[:, -1], logged.find(traj, logged.GAMMA_MAX_EIG))
    fig = plots.figure_gamma_eigenvalues(result.trajectories, result.summary)
    assert len([line for line in fig.axes[0].lines if np.size(line.get_xdata()) == len(traj)]) == 3
