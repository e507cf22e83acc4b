"""Plots of a run (matplotlib's Agg canvas; no pyplot, no global backend state).

:func:`write_plots` writes PNG files, each labelled with units:

Generic, for any run:
- ``tracking.png``: desired and actual positions over time and the tracking error.
- ``force.png``: the measured interaction force over time (when there is contact), with the
  task's target force along its axis.
- ``metrics_per_trial.png``: every numeric per-trial metric against the trial number
  (learning runs).

In the layout of the papers, when the data is present:
- ``impedance_error_<trial>.png``: impedance error and positions at each chosen trial
  (Li & Ge, Figs. 2–9: top row w per axis, bottom row actual and desired positions);
  needs info key ``impedance_error`` (and uses ``position_error`` for joint references).
- ``interaction_force_trials.png``: interaction force through trials (Roveda et al., Fig. 6).
- ``learned_gains.png``: learned force-tracking gain G_p and damping ratio ξ through trials
  (Roveda et al., Fig. 5); needs per-trial metrics ``Gp`` and ``xi``.
- ``stiffness_profile.png`` / ``damping_profile.png``: variable stiffness and damping in x, y, z
  (Duan et al., Figs. 8–9); need info keys ``stiffness`` and ``damping`` ((N, 3, 3) or (N, 6, 6)).
- ``gamma_eigenvalues.png``: the largest eigenvalue of Γ over time (Duan et al., Fig. 10, eq. (28));
  needs info key ``gamma_max_eig`` ((N,) or (N, k)).
- ``jung_hsia_tracking_<trial>.png``: position error, training signal v (9) and NN output Φ per
  axis (Jung & Hsia); needs info keys ``training_signal`` and ``nn_output``.
- ``jung_hsia_force_<trial>.png``: pressing force vs f_d and k̂_e vs the true k_e (Jung & Hsia
  Fig. 9); needs info keys ``contact_force`` and ``stiffness_estimate``.
"""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np

from ..exceptions import ImpctlError
from ..trajectory import Trajectory, atomic_write_bytes

AXES = ("x", "y", "z")
_STYLES = ("-", "--", "-.", ":")
_DPI = 100
# per-trial record keys that are not metrics to plot against k
_NOT_METRICS = {"k", "status", "message", "reason", "divergence_reason", "stop", "stop_reason", "duration_s", "trial",
                "best_trial"}


def _figure(rows: int, cols: int, *, size=(8.0, 6.0), sharex=True):
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, dpi=_DPI, layout="tight")
    axs = fig.subplots(rows, cols, sharex=sharex, squeeze=False)
    return fig, axs


def _save(fig, path: Path) -> Path:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=_DPI)
    atomic_write_bytes(path, buf.getvalue())
    return path


def _label(key: str) -> str:
    if key == "":
        return "run"
    if key.startswith("trial_") and key[6:].isdigit():
        return f"k = {int(key[6:])}"
    return key


def _style(i: int) -> str:
    return _STYLES[i % len(_STYLES)]


def _task(summary: dict) -> dict:
    scen = summary.get("scenario") or {}
    return scen.get("task") or {}


def _force_axis(summary: dict) -> np.ndarray:
    axis = np.asarray(_task(summary).get("force_axis") or [0.0, 0.0, 1.0], dtype=float)
    n = np.linalg.norm(axis)
    return axis / n if n > 0 else np.array([0.0, 0.0, 1.0])


def _check_inputs(summary, trajectories) -> None:
    if not isinstance(summary, dict):
        raise ImpctlError(f"plots: summary must be a dict (summary.json), got {type(summary).__name__}")
    if not isinstance(trajectories, dict):
        raise ImpctlError(
            f"plots: trajectories must be a dict keyed by trial name, got {type(trajectories).__name__}")
    for key, traj in trajectories.items():
        if not isinstance(traj, Trajectory):
            raise ImpctlError(
                f"plots: trajectories[{key!r}] is a {type(traj).__name__}, expected a Trajectory")


# --------------------------------------------------------------------------------------------
# generic plots
# --------------------------------------------------------------------------------------------

def figure_tracking(trajectories: dict[str, Trajectory]):
    """Desired (dashed, black) and actual positions over time per axis, and the error norm."""
    trajs = {k: t for k, t in trajectories.items() if len(t)}
    if not trajs:
        return None
    first = next(iter(trajs.values()))
    cartesian = first.reference_space == "cartesian" and first.desired_position.shape[1] in (2, 3)
    if cartesian:
        dims = first.desired_position.shape[1]
        fig, axs = _figure(dims + 1, 1, size=(8.0, 2.0 * (dims + 1)))
        for j, (key, tr) in enumerate(trajs.items()):
            for a in range(dims):
                ax = axs[a, 0]
                if j == 0 or len(trajs) > 1:
                    ax.plot(tr.t, tr.desired_position[:, a], "k", ls=_style(j), lw=1.0, alpha=0.7,
                            label=f"{AXES[a]}_d ({_label(key)})")
                ax.plot(tr.t, tr.tool_position[:, a], ls=_style(j), lw=1.4,
                        label=f"{AXES[a]} ({_label(key)})")
                ax.set_ylabel(f"{AXES[a]} (m)")
            err = np.linalg.norm(tr.tool_position[:, :dims] - tr.desired_position, axis=1)
            axs[dims, 0].plot(tr.t, err * 1e3, ls=_style(j), label=_label(key))
        axs[dims, 0].set_ylabel("‖x − x_d‖ (mm)")
        for a in range(dims):
            axs[a, 0].legend(fontsize=7, ncol=2, loc="best")
    else:
        fig, axs = _figure(2, 1, size=(8.0, 5.0))
        for j, (key, tr) in enumerate(trajs.items()):
            nq = min(tr.q.shape[1], tr.desired_position.shape[1])
            for i in range(nq):
                axs[0, 0].plot(tr.t, tr.desired_position[:, i] - tr.q[:, i], ls=_style(j), lw=1.0,
                               label=f"joint {i + 1} ({_label(key)})" if j == 0 or len(trajs) > 1 else None)
            axs[1, 0].plot(tr.t, np.linalg.norm(tr.desired_position[:, :nq] - tr.q[:, :nq], axis=1),
                           ls=_style(j), label=_label(key))
        axs[0, 0].set_ylabel("q_d − q (rad)")
        axs[0, 0].legend(fontsize=7, ncol=3, loc="best")
        axs[1, 0].set_ylabel("‖q_d − q‖ (rad)")
    axs[-1, 0].set_xlabel("time (s)")
    axs[-1, 0].legend(fontsize=7, loc="best")
    fig.suptitle("Position tracking: desired (dashed) and actual")
    return fig


def _with_force(trajectories: dict[str, Trajectory]) -> dict[str, Trajectory]:
    return {k: t for k, t in trajectories.items()
            if len(t) and np.any(np.nan_to_num(t.wrench_measured[:, :3]))}


def figure_force(trajectories: dict[str, Trajectory], summary: dict):
    """Measured force components (environment on robot, world axes) and the target, over time."""
    trajs = _with_force(trajectories)
    if not trajs:
        return None
    axis = _force_axis(summary)
    target = _task(summary).get("force_target_n")
    fig, axs = _figure(4, 1, size=(8.0, 7.0))
    for j, (key, tr) in enumerate(trajs.items()):
        f = tr.wrench_measured[:, :3]
        for a in range(3):
            axs[a, 0].plot(tr.t, f[:, a], ls=_style(j), lw=1.0, label=_label(key))
            axs[a, 0].set_ylabel(f"f_{AXES[a]} (N)")
        axs[3, 0].plot(tr.t, f @ axis, ls=_style(j), lw=1.2, label=_label(key))
    axs[3, 0].set_ylabel("f along task axis (N)")
    if target is not None:
        axs[3, 0].axhline(float(target), color="k", ls="--", lw=1.0, label=f"target {float(target):g} N")
    axs[3, 0].legend(fontsize=7, loc="best")
    axs[3, 0].set_xlabel("time (s)")
    fig.suptitle(f"Measured interaction force (task axis {np.round(axis, 3).tolist()})")
    return fig


_UNIT_SUFFIXES = (("_nspm", "N·s/m"), ("_npm", "N/m"), ("_nm", "N·m"), ("_mm", "mm"), ("_rad", "rad"),
                  ("_hz", "Hz"), ("_n", "N"), ("_m", "m"), ("_s", "s"))


def unit_from_name(name: str) -> str:
    """The unit a metric's name ends with (``force_rms_error_n`` -> N); "–" (dimensionless) otherwise."""
    low = name.lower()
    for suffix, unit in _UNIT_SUFFIXES:
        if low.endswith(suffix):
            return unit
    return "–"


def _numeric_metric_series(trials: list[dict]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    out: dict[str, tuple[list, list]] = {}
    for rec in trials:
        k = rec.get("k")
        if not isinstance(k, (int, float)):
            continue
        for name, value in rec.items():
            if name in _NOT_METRICS or isinstance(value, bool):
                continue
            if isinstance(value, (int, float)) and math.isfinite(float(value)):
                out.setdefault(name, ([], []))
                out[name][0].append(float(k))
                out[name][1].append(float(value))
    return {name: (np.array(ks), np.array(vs)) for name, (ks, vs) in out.items() if len(ks) >= 2}


def figure_metrics_per_trial(summary: dict):
    """Every numeric per-trial metric against the trial number k (log scale when it spans decades)."""
    trials = summary.get("trials") or []
    series = _numeric_metric_series(trials)
    if not series:
        return None
    names = sorted(series)
    cols = 2 if len(names) > 3 else 1
    rows = math.ceil(len(names) / cols)
    fig, axs = _figure(rows, cols, size=(8.0 if cols == 2 else 7.0, max(2.0 * rows, 3.0)))
    for i, name in enumerate(names):
        ax = axs[i // cols, i % cols]
        ks, vs = series[name]
        ax.plot(ks, vs, "o-", ms=3)
        ax.set_title(name, fontsize=9)
        ax.set_ylabel(f"({unit_from_name(name)})")
        if np.all(vs > 0) and vs.max() / vs.min() > 20:
            ax.set_yscale("log")
        ax.grid(True, alpha=0.3)
    for i in range(len(names), rows * cols):
        axs[i // cols, i % cols].set_visible(False)
    for c in range(cols):
        axs[rows - 1, c].set_xlabel("trial k")
    fig.suptitle("Per-trial metrics (units in the metric names)")
    return fig


# --------------------------------------------------------------------------------------------
# paper-layout plots
# --------------------------------------------------------------------------------------------

def figure_impedance_error(key: str, traj: Trajectory):
    """Li & Ge, Figs. 2–9: impedance error per axis (top) and actual/desired positions (bottom)."""
    if "impedance_error" not in traj.info or not len(traj):
        return None
    w = np.asarray(traj.info["impedance_error"], dtype=float)
    if w.ndim == 1:
        w = w[:, None]
    d = min(w.shape[1], 3)
    joint_w = w.shape[1] == traj.v.shape[1]
    w_unit = "N·m" if joint_w else "N"
    cartesian = traj.reference_space == "cartesian"
    if cartesian:
        pd = np.asarray(traj.desired_position, dtype=float)
        dims = min(pd.shape[1], 3)
        if "position_error" in traj.info and np.asarray(traj.info["position_error"]).ndim == 2:
            dims = min(dims, np.asarray(traj.info["position_error"]).shape[1])
        actual, desired, unit, names = traj.tool_position[:, :dims], pd[:, :dims], "m", AXES[:dims]
    else:
        dims = min(traj.q.shape[1], traj.desired_position.shape[1], 3)
        actual, desired = traj.q[:, :dims], traj.desired_position[:, :dims]
        unit, names = "rad", tuple(f"q{i + 1}" for i in range(dims))
    cols = max(d, dims)
    fig, axs = _figure(2, cols, size=(4.0 * cols, 6.0))
    for i in range(cols):
        ax = axs[0, i]
        if i < d:
            label = f"joint {i + 1}" if joint_w else AXES[i]
            ax.plot(traj.t, w[:, i], lw=1.2)
            ax.set_ylabel(f"impedance error w ({w_unit})")
            ax.set_title(f"w, {label}", fontsize=9)
        else:
            ax.set_visible(False)
        ax = axs[1, i]
        if i < dims:
            ax.plot(traj.t, desired[:, i], "k--", lw=1.0, label=f"{names[i]}_d")
            ax.plot(traj.t, actual[:, i], lw=1.4, label=names[i])
            ax.set_ylabel(f"position ({unit})")
            ax.legend(fontsize=8, loc="best")
        else:
            ax.set_visible(False)
        axs[1, i].set_xlabel("time (s)")
    fig.suptitle(f"Impedance error, actual and desired trajectory at {_label(key)}")
    return fig


def figure_interaction_force_trials(trajectories: dict[str, Trajectory], summary: dict):
    """Roveda et al., Fig. 6: interaction force along the task axis at the chosen trials, overlaid."""
    trajs = _with_force(trajectories)
    if len(trajs) < 2:
        return None
    axis = _force_axis(summary)
    target = _task(summary).get("force_target_n")
    fig, axs = _figure(1, 1, size=(8.0, 4.0))
    ax = axs[0, 0]
    for j, (key, tr) in enumerate(trajs.items()):
        ax.plot(tr.t, tr.wrench_measured[:, :3] @ axis, ls=_style(j), lw=1.2, label=_label(key))
    if target is not None:
        ax.axhline(float(target), color="k", ls="--", lw=1.0, label=f"target {float(target):g} N")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("interaction force (N)")
    ax.legend(fontsize=8, loc="best")
    ax.grid(True, alpha=0.3)
    fig.suptitle("Interaction force through trials")
    return fig


def figure_learned_gains(summary: dict):
    """Roveda et al., Fig. 5: learned force-tracking gain G_p and damping ratio ξ through trials."""
    series = _numeric_metric_series(summary.get("trials") or [])
    if "Gp" not in series and "xi" not in series:
        return None
    names = [n for n in ("Gp", "xi") if n in series]
    fig, axs = _figure(len(names), 1, size=(7.0, 2.6 * len(names)))
    labels = {"Gp": "force-tracking gain G_p (–)", "xi": "damping ratio ξ (–)"}
    for i, name in enumerate(names):
        ks, vs = series[name]
        axs[i, 0].plot(ks, vs, "o-", ms=3)
        axs[i, 0].set_ylabel(labels[name])
        axs[i, 0].grid(True, alpha=0.3)
    axs[-1, 0].set_xlabel("trial k")
    fig.suptitle("Learned force-tracking gain and damping ratio through trials")
    return fig


def _diag_series(values) -> np.ndarray | None:
    a = np.asarray(values, dtype=float)
    if a.ndim == 3 and a.shape[1] == a.shape[2] and a.shape[1] >= 2:
        return np.diagonal(a, axis1=1, axis2=2)[:, :3]
    if a.ndim == 2 and a.shape[1] >= 2:
        return a[:, :3]
    return None


def figure_profile(trajectories: dict[str, Trajectory], key: str, symbol: str, unit: str, title: str):
    """Duan et al., Figs. 8–9: the diagonal (x, y, z) of a logged gain matrix over time."""
    trajs = {k: t for k, t in trajectories.items() if key in t.info and len(t)}
    if not trajs:
        return None
    fig, axs = _figure(3, 1, size=(7.0, 6.0))
    drew = False
    for j, (name, tr) in enumerate(trajs.items()):
        diag = _diag_series(tr.info[key])
        if diag is None or len(diag) != len(tr):
            continue
        for a in range(diag.shape[1]):
            axs[a, 0].plot(tr.t, diag[:, a], ls=_style(j), lw=1.2, label=_label(name))
            axs[a, 0].set_ylabel(f"{symbol}_{AXES[a]} ({unit})")
        drew = True
    if not drew:
        return None
    for a in range(3):
        if not axs[a, 0].lines:
            axs[a, 0].set_visible(False)
    if len(trajs) > 1:
        axs[0, 0].legend(fontsize=8, loc="best")
    axs[-1, 0].set_xlabel("time (s)")
    fig.suptitle(title)
    return fig


def figure_gamma_eigenvalues(trajectories: dict[str, Trajectory]):
    """Duan et al., Fig. 10: eigenvalues of Γ (eq. (28)) over time; < 0: the stability condition holds."""
    trajs = {k: t for k, t in trajectories.items() if "gamma_max_eig" in t.info and len(t)}
    if not trajs:
        return None
    fig, axs = _figure(1, 1, size=(7.0, 3.5))
    ax = axs[0, 0]
    for j, (name, tr) in enumerate(trajs.items()):
        g = np.asarray(tr.info["gamma_max_eig"], dtype=float)
        g = g.reshape(len(g), -1)
        for c in range(g.shape[1]):
            ax.plot(tr.t, g[:, c], ls=_style(j), lw=1.2,
                    label=f"{_label(name)}" + (f", λ{c + 1}" if g.shape[1] > 1 else ""))
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("eigenvalue of Γ (N/(m·s))")
    ax.legend(fontsize=8, loc="best")
    ax.grid(True, alpha=0.3)
    fig.suptitle("Eigenvalues of Γ for the variable stiffness and damping (stable when < 0)")
    return fig


def figure_jung_hsia_tracking(key: str, traj: Trajectory):
    """Jung & Hsia: position error x_d − x, training signal v (9) and NN output Φ per axis over time.

    Needs info keys ``training_signal`` and ``nn_output`` ((N, 3), m/s²) and ``position_error`` (m).
    """
    info = traj.info
    if not len(traj) or "training_signal" not in info or "nn_output" not in info:
        return None
    rows = (("position_error", 1e3, "x_d − x (mm)"), ("training_signal", 1.0, "v (m/s²)"),
            ("nn_output", 1.0, "Φ (m/s²)"))
    fig, axs = _figure(3, 3, size=(12.0, 7.5))
    for r, (name, scale, ylabel) in enumerate(rows):
        data = np.asarray(info[name], dtype=float) * scale
        for a in range(3):
            axs[r, a].plot(traj.t, data[:, a], lw=0.9)
            axs[r, a].set_ylabel(ylabel)
            if r == 0:
                axs[r, a].set_title(AXES[a], fontsize=9)
    for a in range(3):
        axs[2, a].set_xlabel("time (s)")
    fig.suptitle(f"Jung & Hsia: position error, impedance error signal v (9), NN output Φ ({_label(key)})")
    return fig


def _true_stiffness(traj: Trajectory, summary: dict):
    """True k_e over time (N/m): a varying plane logs it as env_state; a plane's is in the scenario."""
    env = (summary.get("scenario") or {}).get("environment") or {}
    scale = float(traj.metadata.get("env_stiffness_scale", 1.0))
    if env.get("kind") == "varying_plane":
        # the patch under the logged tool path (impctl.sim.contact.VaryingStiffnessPlane's rule)
        point = np.asarray(env["point_m"] if env.get("point_m") is not None
                           else np.asarray(traj.tool_position[0]) + np.asarray(env["point_offset_m"]), dtype=float)
        n = np.asarray(env["normal"], dtype=float)
        n = n / np.linalg.norm(n)
        along = np.asarray(env["along"], dtype=float)
        along = along - (along @ n) * n
        along = along / np.linalg.norm(along)
        a = (np.asarray(traj.tool_position) - point) @ along
        k = np.asarray(env["stiffness_npm"], dtype=float) * scale
        return k[np.searchsorted(np.asarray(env.get("boundaries_m") or [], dtype=float), a, side="right")]
    if env.get("kind") == "plane":
        return np.full(len(traj), float(env["stiffness_npm"]) * scale)
    return None


def figure_jung_hsia_force(key: str, traj: Trajectory, summary: dict):
    """Jung & Hsia Fig. 9 layout: pressing force (true and measured) against f_d; k̂_e against the true k_e."""
    info = traj.info
    if not len(traj) or "stiffness_estimate" not in info or "contact_force" not in info:
        return None
    f_meas = np.asarray(info["contact_force"], dtype=float)
    if not np.isfinite(f_meas).any():
        return None
    params = ((summary.get("scenario") or {}).get("controller") or {}).get("params") or {}
    push = np.asarray(params.get("push_direction") or [0.0, 0.0, 1.0], dtype=float)
    push = push / np.linalg.norm(push)
    f_true = -(traj.wrench_true[:, :3] @ push)
    fig, axs = _figure(2, 1, size=(9.0, 6.5))
    axs[0, 0].plot(traj.t, f_meas, color="0.7", lw=0.6, label="f measured")
    axs[0, 0].plot(traj.t, f_true, lw=1.2, label="f (true)")
    if params.get("target_force_n") is not None:
        axs[0, 0].axhline(float(params["target_force_n"]), color="k", ls="--", lw=1.0, label="f_d")
    axs[0, 0].set_ylabel("pressing force (N)")
    axs[0, 0].legend(fontsize=8, loc="best")
    k_hat = np.asarray(info["stiffness_estimate"], dtype=float)
    axs[1, 0].plot(traj.t, k_hat, lw=1.2, label="k̂_e (25)")
    k_true = _true_stiffness(traj, summary)
    if k_true is not None:
        axs[1, 0].plot(traj.t, k_true, "k--", lw=1.0, label="true k_e")
    if np.nanmin(k_hat) > 0:
        axs[1, 0].set_yscale("log")
    axs[1, 0].set_ylabel("environment stiffness (N/m)")
    axs[1, 0].set_xlabel("time (s)")
    axs[1, 0].legend(fontsize=8, loc="best")
    fig.suptitle(f"Jung & Hsia: force tracking with on-line stiffness estimation ({_label(key)})")
    return fig


def _safe_name(key: str) -> str:
    return "".join(c if (c.isalnum() or c in "_-") else "_" for c in (key or "run"))


def figures(summary: dict, trajectories: dict[str, Trajectory]) -> dict:
    """File name -> matplotlib Figure, for every plot the data supports (nothing is written)."""
    _check_inputs(summary, trajectories)
    figs = {
        "tracking.png": figure_tracking(trajectories),
        "force.png": figure_force(trajectories, summary),
        "metrics_per_trial.png": figure_metrics_per_trial(summary),
    }
    for key, traj in trajectories.items():
        figs[f"impedance_error_{_safe_name(key)}.png"] = figure_impedance_error(key, traj)
        figs[f"jung_hsia_tracking_{_safe_name(key)}.png"] = figure_jung_hsia_tracking(key, traj)
        figs[f"jung_hsia_force_{_safe_name(key)}.png"] = figure_jung_hsia_force(key, traj, summary)
    figs.update({
        "interaction_force_trials.png": figure_interaction_force_trials(trajectories, summary),
        "learned_gains.png": figure_learned_gains(summary),
        "stiffness_profile.png": figure_profile(trajectories, "stiffness", "K", "N/m",
                                                "Variable stiffness profiles"),
        "damping_profile.png": figure_profile(trajectories, "damping", "D", "N·s/m",
                                              "Variable damping profiles"),
        "gamma_eigenvalues.png": figure_gamma_eigenvalues(trajectories),
    })
    return {name: fig for name, fig in figs.items() if fig is not None}


def write_plots(out_dir: Path, summary: dict, trajectories: dict[str, Trajectory]) -> list[Path]:
    """Write every plot the data supports into ``out_dir``; returns the paths written.

    summary: the run's summary.json dict ({"status", "scenario", "metrics", "trials", ...});
    trajectories: keyed like ``"trial_001"`` (the chosen trials of a learning run) or ``""``.
    Each file is written atomically. Raises :class:`ImpctlError` for inputs of the wrong type.
    """
    figs = figures(summary, trajectories)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    return [_save(fig, out_dir / name) for name, fig in figs.items()]
