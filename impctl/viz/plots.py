"""Plots of a run (matplotlib's Agg canvas; no pyplot, no global backend state).

:func:`write_plots` writes PNG files, each labelled with units:

Generic, for any run:
- ``tracking.png``: desired and actual positions over time and the tracking error.
- ``force.png``: the measured interaction force over time (when there is contact), with the
  task's target force along its axis.
- ``metrics_per_trial.png``: every numeric per-trial metric against the trial number
  (learning runs).

In the layout of the papers, when the data is present:
- ``impedance_error_<trial>.png``: impedance error and positions at one trial (Li & Ge,
  Figs. 2–9 show k = 1, 10, 30, stacked over time as in the paper: w of every joint in one
  panel, then desired and actual x, then y); needs the logged role ``impedance_error`` (and
  uses ``task_position_error``). Logged quantities are found by their role (:mod:`impctl.logged`).

Per-trial figures (``impedance_error_``, ``jung_hsia_tracking_``, ``jung_hsia_force_``,
``huang_chien_``) are written for the trials the viewer shows: the first, best and last of a
learning run. Any other kept trial's are written on demand: ``impctl plot DIR --trials 10``
(:mod:`impctl.outputs`).
- ``interaction_force_trials.png``: interaction force through trials (Roveda et al., Fig. 6).
- ``learned_gains.png``: learned force-tracking gain G_p and damping ratio ξ through trials
  (Roveda et al., Fig. 5); needs per-trial metrics ``Gp`` and ``xi``.
- ``reward_per_trial.png``: the friction learner's reward P (eq. (10), N·m) through the trials
  with the optimal trial marked (Roveda et al., Fig. 4); needs the per-trial metric ``P``.
- ``stiffness_profile.png`` / ``damping_profile.png``: variable stiffness and damping in x, y, z
  (Duan et al., Figs. 8–9); need the logged roles ``stiffness`` and ``damping`` ((N, 3, 3) or (N, 6, 6)).
- ``gamma_eigenvalues.png``: the eigenvalues of Γ over time (Duan et al., Fig. 10, eq. (28));
  needs the logged role ``gamma_eigenvalues`` ((N, 3)) or else ``gamma_max_eig`` (the largest).
- ``jung_hsia_tracking_<trial>.png``: position error, training signal v (9) and NN output Φ per
  axis (Jung & Hsia); needs the logged roles ``training_signal`` and ``nn_output``.
- ``jung_hsia_force_<trial>.png``: pressing force vs f_d and k̂_e vs the true k_e (Jung & Hsia
  Fig. 9); needs the logged roles ``contact_force`` and ``environment_stiffness_estimate``.
- ``huang_chien_<trial>.png``: tool position x against the target-impedance state x_i, the
  transmission-torque error e_τ, the current error e_i and the FAT weight norms (Huang & Chien);
  needs info keys ``impedance_state``, ``torque_error``, ``current_error`` (``weight_norms``).

Learning runs: every kept trial is coloured along one colormap with a colorbar (trial k); the
first, best and last trials are drawn thicker and are the only legend entries. Legends sit
outside the axes (one figure legend below them), only the coordinates that move are drawn (a
planar arm: x and y), trial axes have integer ticks, and metric units come from the one table
in :mod:`impctl.units`.
"""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np

from .. import logged
from ..exceptions import ImpctlError
from ..trajectory import Trajectory, atomic_write_bytes
from ..units import DIMENSIONLESS, metric_unit, unit_text

AXES = ("x", "y", "z")
_DPI = 100
_CMAP = "viridis"
# per-trial record keys that are not metrics to plot against k
_NOT_METRICS = {"k", "status", "message", "reason", "divergence_reason", "stop", "stop_reason", "duration_s", "trial",
                "best_trial"}
# a coordinate "moves" when its range exceeds both of these (m or rad)
_MOVE_ABS = 1e-6
_MOVE_REL = 1e-3


def _figure(rows: int, cols: int, *, size=(8.0, 6.0), sharex=True):
    from matplotlib.figure import Figure

    from .layout import GridLayout

    # a grid layout measured from the axes' text (as constrained layout, cheaper): suptitle,
    # colorbar and the outside legend never overlap the axes
    fig = Figure(figsize=size, dpi=_DPI, layout=GridLayout())
    axs = fig.subplots(rows, cols, sharex=sharex, squeeze=False)
    return fig, axs


def png_bytes(fig) -> bytes:
    """``fig`` as PNG (at the figure's dpi, :data:`_DPI`), drawn once.

    ``Figure.savefig`` draws a figure with a layout engine twice (a pass with the renderer
    disabled to run the layout, then the real one); printing through the Agg canvas runs the
    layout inside its one draw. The file is byte-identical and costs about 30 % less
    (``metrics_per_trial.png``: 1.7 -> 1.2 s CPU, loaded machine).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    _pin_titles(fig)
    buf = io.BytesIO()
    FigureCanvasAgg(fig).print_png(buf)
    return buf.getvalue()


def _pin_titles(fig) -> None:
    """Fix each axes title where matplotlib would put it anyway (``y = 1``, above the axes).

    Matplotlib places a title at every draw (and at every pass of the constrained layout): it
    measures the x axis, when its ticks are at the top, and the y axis's offset text (a "1e-5"
    multiplier), which may push the title up. Measuring updates every tick of the axes once more,
    about 15 % of ``metrics_per_trial.png``'s drawing. Neither applies to an axes with its x ticks
    at the bottom, no twin or child axes and no y offset text, so its title is pinned at ``y = 1``
    (through ``set_title``'s own switch, ``_autotitlepos``); the image is byte-identical. Call after
    the data is plotted (the offset text depends on the limits).
    """
    for ax in fig.axes:
        if getattr(ax, "_autotitlepos", False) is not None or not ax.get_title():
            continue  # placed by hand already, a matplotlib without the switch, or no title
        if (ax.xaxis.get_ticks_position() != "bottom" or ax.xaxis.get_label_position() != "bottom"
                or ax.child_axes or len(ax._twinned_axes.get_siblings(ax)) > 1):
            continue
        formatter = ax.yaxis.get_major_formatter()
        formatter.format_ticks(ax.yaxis.get_majorticklocs())  # what the draw computes first
        if not formatter.get_offset():
            ax._autotitlepos = False


def save_figure(fig, path: Path) -> Path:
    """Write ``fig`` to ``path`` as PNG, atomically."""
    atomic_write_bytes(path, png_bytes(fig))
    return path


def _trial_k(key: str) -> int | None:
    if key.startswith("trial_") and key[6:].isdigit():
        return int(key[6:])
    return None


def _label(key: str) -> str:
    if key == "":
        return "run"
    k = _trial_k(key)
    return f"k = {k}" if k is not None else key


def unit_from_name(name: str) -> str:
    """The unit of a metric from the one table (:mod:`impctl.units`); "unit unknown" if none."""
    return unit_text(name)


class TrialStyle:
    """Colours and emphasis of the trials of a figure.

    A learning run: trial k is coloured along one colormap (``viridis``, from the first to the
    last trial of the run); the first, best and last trials are drawn thick and labelled
    ("k = 1 (first)"), the others thin, translucent and unlabelled. A single run: one colour.
    """

    def __init__(self, keys, summary: dict | None = None):
        from matplotlib import colormaps
        from matplotlib.colors import ListedColormap, Normalize

        summary = summary or {}
        self.keys = list(keys)
        ks = [k for k in (_trial_k(key) for key in self.keys) if k is not None]
        records = [r.get("k") for r in (summary.get("trials") or []) if isinstance(r.get("k"), int)]
        all_ks = sorted(set(ks) | set(records))
        self.learning = len(all_ks) > 1
        # viridis without its last, pale-yellow 15 %: the last trial stays visible on white
        self.cmap = ListedColormap(colormaps[_CMAP](np.linspace(0.0, 0.85, 256)), name="viridis_dark")
        lo, hi = (all_ks[0], all_ks[-1]) if all_ks else (1, 1)
        self.norm = Normalize(vmin=lo, vmax=hi if hi > lo else lo + 1)
        best = (summary.get("metrics") or {}).get("best_trial")
        self.tags: dict[int, list[str]] = {}
        if all_ks:
            for name, k in (("first", all_ks[0]), ("best", best), ("last", all_ks[-1])):
                if isinstance(k, int) and k in ks:
                    self.tags.setdefault(k, []).append(name)

    def emphasised(self, key: str) -> bool:
        k = _trial_k(key)
        return not self.learning or k in self.tags or k is None

    def color(self, key: str):
        k = _trial_k(key)
        return self.cmap(self.norm(k)) if (self.learning and k is not None) else "C0"

    def label(self, key: str) -> str | None:
        k = _trial_k(key)
        if not self.learning or k is None:
            return None
        return f"k = {k} ({', '.join(self.tags[k])})" if k in self.tags else None

    def line(self, key: str, **extra) -> dict:
        """Keyword arguments for ``ax.plot`` of trial ``key``."""
        strong = self.emphasised(key)
        kw = {"color": self.color(key), "lw": 1.8 if strong else 0.8, "alpha": 1.0 if strong else 0.45,
              "zorder": 3 if strong else 2, "label": self.label(key)}
        kw.update(extra)
        return kw

    def order(self, keys):
        """Plain trials first, the emphasised ones on top."""
        return sorted(keys, key=lambda key: (self.emphasised(key), _trial_k(key) or 0))

    def finish(self, fig, axs, *, extra_handles=()) -> None:
        """The colorbar (trial k, integer ticks) and one figure legend below the axes."""
        from matplotlib.cm import ScalarMappable
        from matplotlib.ticker import MaxNLocator

        visible = [ax for ax in np.ravel(axs) if ax.get_visible()]
        if self.learning:
            from .layout import GridLayout

            sm = ScalarMappable(norm=self.norm, cmap=self.cmap)
            engine = fig.get_layout_engine()
            if isinstance(engine, GridLayout):  # beside the whole grid, placed by the layout
                cax = fig.add_axes((0.9, 0.1, 0.02, 0.8), label="<colorbar>")
                cbar = fig.colorbar(sm, cax=cax)
                engine.colorbar = (cax, 0.9, 30.0)
            else:
                cbar = fig.colorbar(sm, ax=visible, shrink=0.9, aspect=30, pad=0.02)
            cbar.set_label("trial k")
            cbar.ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        _figure_legend(fig, visible, extra_handles)


def _figure_legend(fig, axes, extra_handles=()) -> None:
    """One legend for the figure, outside (below) the axes; duplicate labels once."""
    seen: dict[str, object] = {}
    for ax in axes:
        for handle, text in zip(*ax.get_legend_handles_labels()):
            if text and not text.startswith("_") and text not in seen:
                seen[text] = handle
    for handle in extra_handles:
        text = handle.get_label()
        if text and text not in seen:
            seen[text] = handle
    if seen:
        fig.legend(list(seen.values()), list(seen), loc="outside lower center",
                   ncol=min(len(seen), 4), fontsize=8, frameon=False)


def _integer_ticks(ax) -> None:
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(integer=True))


def moving_axes(arrays, n: int) -> list[int]:
    """Indices of the columns (of ``n``) that move in any of ``arrays`` (each (N, >= n))."""
    ranges = np.zeros(n)
    for a in arrays:
        a = np.asarray(a, dtype=float)[:, :n]
        finite = a[np.all(np.isfinite(a), axis=1)]
        if len(finite):
            ranges = np.maximum(ranges, finite.max(axis=0) - finite.min(axis=0))
    top = ranges.max() if n else 0.0
    moving = [i for i in range(n) if ranges[i] > _MOVE_ABS and ranges[i] > _MOVE_REL * top]
    return moving or list(range(n))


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


def desired_cartesian(traj: Trajectory) -> np.ndarray:
    """The desired tool position (m): the controller's own (role ``desired_tool_position``, e.g.
    Duan's dynamical system, whose scenario reference is a constant placeholder) when logged, else
    the reference's (as the viewer draws it)."""
    own = logged.find(traj, logged.DESIRED_TOOL_POSITION)
    if own is not None and np.shape(own) == (len(traj), 3) and traj.desired_position.shape[1] == 3:
        return np.asarray(own, dtype=float)
    return np.asarray(traj.desired_position, dtype=float)


def _desired_handle():
    from matplotlib.lines import Line2D

    return Line2D([], [], color="k", ls="--", lw=1.0, label="desired")


# --------------------------------------------------------------------------------------------
# generic plots
# --------------------------------------------------------------------------------------------

def figure_tracking(trajectories: dict[str, Trajectory], summary: dict | None = None):
    """Desired (dashed, black) and actual positions over time per moving axis, and the error norm."""
    trajs = {k: t for k, t in trajectories.items() if len(t)}
    if not trajs:
        return None
    style = TrialStyle(trajs, summary)
    keys = style.order(trajs)
    first = next(iter(trajs.values()))
    cartesian = first.reference_space == "cartesian" and first.desired_position.shape[1] in (2, 3)
    if cartesian:
        dims = first.desired_position.shape[1]
        desired = {k: desired_cartesian(t) for k, t in trajs.items()}
        shown = moving_axes([a for k, t in trajs.items() for a in (t.tool_position, desired[k])], dims)
        fig, axs = _figure(len(shown) + 1, 1, size=(8.0, 1.9 * (len(shown) + 1) + 0.8))
        for key in keys:
            tr = trajs[key]
            for row, a in enumerate(shown):
                ax = axs[row, 0]
                if style.emphasised(key):
                    ax.plot(tr.t, desired[key][:, a], color="k", ls="--", lw=1.0, alpha=0.8, zorder=4)
                ax.plot(tr.t, tr.tool_position[:, a], **style.line(key))
                ax.set_ylabel(f"{AXES[a]} (m)")
            err = np.linalg.norm(tr.tool_position[:, :dims] - desired[key], axis=1)
            axs[-1, 0].plot(tr.t, err * 1e3, **style.line(key, label=None))
        axs[-1, 0].set_ylabel("‖x − x_d‖ (mm)")
        if not style.learning:
            for row in range(len(shown)):
                axs[row, 0].lines[-1].set_label("actual")
    else:
        nq = min(first.q.shape[1], first.desired_position.shape[1])
        errs = {k: t.desired_position[:, :nq] - t.q[:, :nq] for k, t in trajs.items()}
        shown = moving_axes(list(errs.values()), nq)
        fig, axs = _figure(len(shown) + 1, 1, size=(8.0, 1.6 * (len(shown) + 1) + 0.8))
        for key in keys:
            tr, e = trajs[key], errs[key]
            for row, i in enumerate(shown):
                axs[row, 0].plot(tr.t, e[:, i], **style.line(key))
                axs[row, 0].set_ylabel(f"q{i + 1},d − q{i + 1} (rad)")
            axs[-1, 0].plot(tr.t, np.linalg.norm(e, axis=1), **style.line(key, label=None))
        axs[-1, 0].set_ylabel("‖q_d − q‖ (rad)")
    for ax in axs[:, 0]:
        ax.grid(True, alpha=0.3)
    axs[-1, 0].set_xlabel("time (s)")
    style.finish(fig, axs, extra_handles=[_desired_handle()] if cartesian else ())
    fig.suptitle("Position tracking: desired (dashed) and actual" if cartesian
                 else "Joint tracking error q_d − q")
    return fig


def _with_force(trajectories: dict[str, Trajectory]) -> dict[str, Trajectory]:
    """Trials with contact: a non-zero TRUE force (sensor noise alone makes no force figure)."""
    def touched(t):
        w = t.wrench_true if t.wrench_true.shape == t.wrench_measured.shape else t.wrench_measured
        return np.any(np.nan_to_num(w[:, :3]))
    return {k: t for k, t in trajectories.items() if len(t) and touched(t)}


def figure_force(trajectories: dict[str, Trajectory], summary: dict):
    """Measured force components that are non-zero (environment on robot, world axes) and the
    force along the task axis with its target, over time."""
    trajs = _with_force(trajectories)
    if not trajs:
        return None
    style = TrialStyle(trajs, summary)
    axis = _force_axis(summary)
    target = _task(summary).get("force_target_n")
    # which components carry force: judged on the true wrench (the measured one adds sensor noise
    # to components that are zero, e.g. f_z of a planar arm)
    peak = np.zeros(3)
    for tr in trajs.values():
        true = tr.wrench_true if tr.wrench_true.shape == tr.wrench_measured.shape else tr.wrench_measured
        peak = np.maximum(peak, np.nanmax(np.abs(np.nan_to_num(true[:, :3])), axis=0))
    shown = [a for a in range(3) if peak[a] > 1e-6 and peak[a] > 0.01 * peak.max()] or [int(np.argmax(peak))]
    fig, axs = _figure(len(shown) + 1, 1, size=(8.0, 1.8 * (len(shown) + 1) + 0.8))
    for key in style.order(trajs):
        f = trajs[key].wrench_measured[:, :3]
        for row, a in enumerate(shown):
            axs[row, 0].plot(trajs[key].t, f[:, a], **style.line(key))
            axs[row, 0].set_ylabel(f"f_{AXES[a]} (N)")
        axs[-1, 0].plot(trajs[key].t, f @ axis, **style.line(key))
        if not style.learning:
            for ax in axs[:, 0]:
                ax.lines[-1].set_label("measured")
    axs[-1, 0].set_ylabel("f along task axis (N)")
    if target is not None:
        axs[-1, 0].axhline(float(target), color="k", ls="--", lw=1.0, label=f"target {float(target):g} N")
    for ax in axs[:, 0]:
        ax.grid(True, alpha=0.3)
    axs[-1, 0].set_xlabel("time (s)")
    style.finish(fig, axs)
    fig.suptitle(f"Measured interaction force (task axis {np.round(axis, 3).tolist()})")
    return fig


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


def _best_line(ax, summary: dict):
    best = (summary.get("metrics") or {}).get("best_trial")
    if isinstance(best, int):
        ax.axvline(best, color="C3", ls=":", lw=1.2, label=f"best trial k = {best}")


def figure_metrics_per_trial(summary: dict):
    """Every numeric per-trial metric against the trial number k (log scale when it spans decades)."""
    trials = summary.get("trials") or []
    series = _numeric_metric_series(trials)
    if not series:
        return None
    names = sorted(series)
    cols = 2 if len(names) > 3 else 1
    rows = math.ceil(len(names) / cols)
    fig, axs = _figure(rows, cols, size=(8.0 if cols == 2 else 7.0, max(1.9 * rows + 0.8, 3.0)))
    for i, name in enumerate(names):
        ax = axs[i // cols, i % cols]
        ks, vs = series[name]
        ax.plot(ks, vs, "o-", ms=3, color="C0")
        _best_line(ax, summary)
        ax.set_title(name, fontsize=9)
        unit = metric_unit(name)
        ax.set_ylabel(f"({unit_text(name)})" if unit != "count" else "(count)")
        if np.all(vs > 0) and vs.max() / vs.min() > 20:
            ax.set_yscale("log")
        else:  # no "1e-5+1.9429e-1" offset text colliding with the title
            ax.ticklabel_format(axis="y", useOffset=False)
        ax.grid(True, alpha=0.3)
        _integer_ticks(ax)
    for i in range(len(names), rows * cols):
        axs[i // cols, i % cols].set_visible(False)
    for c in range(cols):
        axs[rows - 1, c].set_xlabel("trial k")
        axs[rows - 1, c].xaxis.set_tick_params(labelbottom=True)
    if rows > 1 and len(names) % cols:  # the last row's empty cell: label the axis above it
        axs[rows - 2, cols - 1].set_xlabel("trial k")
        axs[rows - 2, cols - 1].xaxis.set_tick_params(labelbottom=True)
    _figure_legend(fig, [axs[0, 0]])
    fig.suptitle("Per-trial metrics")
    return fig


# --------------------------------------------------------------------------------------------
# paper-layout plots
# --------------------------------------------------------------------------------------------

def figure_impedance_error(key: str, traj: Trajectory):
    """Li & Ge, Figs. 2–9 ("impedance error, actual trajectory and desired trajectory at k = …"),
    stacked over time as in the paper: the impedance error w (eq. (8)) of every joint in one panel
    (N·m; the paper's w1, w2), then one panel per moving axis with the desired (dashed) and the
    actual position (m; joint angles in rad for a joint reference). The paper's time axis is in
    units of 0.01 s; here it is in s."""
    found = logged.find(traj, logged.IMPEDANCE_ERROR)
    if found is None or not len(traj):
        return None
    w = np.asarray(found, dtype=float)
    if w.ndim == 1:
        w = w[:, None]
    joint_w = w.shape[1] == traj.v.shape[1]
    w_unit = "N·m" if joint_w else "N"
    w_shown = moving_axes([w], min(w.shape[1], 3))
    cartesian = traj.reference_space == "cartesian"
    if cartesian:
        pd = np.asarray(traj.desired_position, dtype=float)
        dims = min(pd.shape[1], 3)
        err = logged.find(traj, logged.TASK_POSITION_ERROR)
        if err is not None and err.ndim == 2:
            dims = min(dims, err.shape[1])
        actual, desired, unit, names = traj.tool_position[:, :dims], pd[:, :dims], "m", AXES[:dims]
    else:
        dims = min(traj.q.shape[1], traj.desired_position.shape[1], 3)
        actual, desired = traj.q[:, :dims], traj.desired_position[:, :dims]
        unit, names = "rad", tuple(f"q{i + 1}" for i in range(dims))
    p_shown = moving_axes([actual, desired], dims)
    rows = 1 + len(p_shown)
    fig, axs = _figure(rows, 1, size=(7.5, 1.9 * rows + 1.2))
    ax = axs[0, 0]
    for n, c in enumerate(w_shown):
        label = f"w{c + 1}" if joint_w else f"w_{AXES[c]}"
        ax.plot(traj.t, w[:, c], lw=1.2, ls=_LS[n % 4], color=f"C{2 + n}", label=label)
    ax.set_ylabel(f"impedance error ({w_unit})")
    ax.grid(True, alpha=0.3)
    for r, c in enumerate(p_shown, start=1):
        ax = axs[r, 0]
        ax.plot(traj.t, desired[:, c], "k--", lw=1.0, label="desired")
        ax.plot(traj.t, actual[:, c], lw=1.4, color="C0", label="actual")
        ax.set_ylabel(f"{names[c]} position ({unit})")
        ax.grid(True, alpha=0.3)
    axs[-1, 0].set_xlabel("time (s)")
    _figure_legend(fig, [ax for ax in axs.ravel() if ax.get_visible()])
    fig.suptitle(f"Impedance error, actual and desired trajectory at {_label(key)}")
    return fig


def figure_interaction_force_trials(trajectories: dict[str, Trajectory], summary: dict):
    """Roveda et al., Fig. 6: interaction force along the task axis at the kept trials, overlaid."""
    trajs = _with_force(trajectories)
    if len(trajs) < 2:
        return None
    style = TrialStyle(trajs, summary)
    axis = _force_axis(summary)
    target = _task(summary).get("force_target_n")
    fig, axs = _figure(1, 1, size=(8.0, 4.4))
    ax = axs[0, 0]
    for key in style.order(trajs):
        ax.plot(trajs[key].t, trajs[key].wrench_measured[:, :3] @ axis, **style.line(key))
    if target is not None:
        ax.axhline(float(target), color="k", ls="--", lw=1.0, label=f"target {float(target):g} N")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("interaction force (N)")
    ax.grid(True, alpha=0.3)
    style.finish(fig, axs)
    fig.suptitle("Interaction force through trials")
    return fig


def figure_learned_gains(summary: dict):
    """Roveda et al., Fig. 5: learned force-tracking gain G_p and damping ratio ξ through trials."""
    series = _numeric_metric_series(summary.get("trials") or [])
    if "Gp" not in series and "xi" not in series:
        return None
    names = [n for n in ("Gp", "xi") if n in series]
    fig, axs = _figure(len(names), 1, size=(7.0, 2.6 * len(names) + 0.6))
    labels = {"Gp": "force-tracking gain G_p", "xi": "damping ratio ξ"}
    for i, name in enumerate(names):
        ks, vs = series[name]
        axs[i, 0].plot(ks, vs, "o-", ms=3)
        _best_line(axs[i, 0], summary)
        axs[i, 0].set_ylabel(f"{labels[name]} ({metric_unit(name) or DIMENSIONLESS})")
        axs[i, 0].grid(True, alpha=0.3)
        _integer_ticks(axs[i, 0])
    axs[-1, 0].set_xlabel("trial k")
    _figure_legend(fig, [axs[0, 0]])
    fig.suptitle("Learned force-tracking gain and damping ratio through trials")
    return fig


def figure_reward(summary: dict):
    """Roveda et al., Fig. 4: the friction learner's reward P (eq. (10), N·m) through the trials,
    the optimal (best) trial marked (the paper's k_opt)."""
    series = _numeric_metric_series(summary.get("trials") or [])
    if "P" not in series:
        return None
    ks, vs = series["P"]
    fig, axs = _figure(1, 1, size=(7.0, 3.6))
    ax = axs[0, 0]
    ax.plot(ks, vs, "o-", ms=3, label="reward P (10)")
    best = (summary.get("metrics") or {}).get("best_trial")
    if best in list(ks):
        ax.plot([best], [vs[list(ks).index(best)]], "r*", ms=11, label=f"optimal trial k_opt = {best}")
    ax.set_ylabel(f"reward P ({metric_unit('P') or DIMENSIONLESS})")
    ax.set_xlabel("trial k")
    ax.grid(True, alpha=0.3)
    _integer_ticks(ax)
    _figure_legend(fig, [ax])
    fig.suptitle("Reward function P through the learning procedure")
    return fig


def _diag_series(values) -> np.ndarray | None:
    a = np.asarray(values, dtype=float)
    if a.ndim == 3 and a.shape[1] == a.shape[2] and a.shape[1] >= 2:
        return np.diagonal(a, axis1=1, axis2=2)[:, :3]
    if a.ndim == 2 and a.shape[1] >= 2:
        return a[:, :3]
    return None


def figure_profile(trajectories: dict[str, Trajectory], role: str, symbol: str, unit: str, title: str,
                   summary: dict | None = None):
    """Duan et al., Figs. 8–9: the diagonal (x, y, z) of a logged gain matrix over time (by its role,
    :mod:`impctl.logged`: ``stiffness`` or ``damping``)."""
    trajs = {k: t for k, t in trajectories.items() if logged.find(t, role) is not None and len(t)}
    diags = {}
    for name, tr in trajs.items():
        diag = _diag_series(logged.find(tr, role))
        if diag is not None and len(diag) == len(tr):
            diags[name] = diag
    if not diags:
        return None
    style = TrialStyle(diags, summary)
    n = max(d.shape[1] for d in diags.values())
    fig, axs = _figure(n, 1, size=(7.0, 1.9 * n + 0.8))
    for name in style.order(diags):
        diag = diags[name]
        for a in range(diag.shape[1]):
            axs[a, 0].plot(trajs[name].t, diag[:, a], **style.line(name))
            axs[a, 0].set_ylabel(f"{symbol}_{AXES[a]} ({unit})")
    for ax in axs[:, 0]:
        ax.grid(True, alpha=0.3)
    axs[-1, 0].set_xlabel("time (s)")
    style.finish(fig, axs)
    fig.suptitle(title)
    return fig


def _gamma_series(traj: Trajectory) -> np.ndarray | None:
    """(N, m) eigenvalues of Γ: every one (role ``gamma_eigenvalues``) or else the largest."""
    for role in (logged.GAMMA_EIGENVALUES, logged.GAMMA_MAX_EIG):
        found = logged.find(traj, role)
        if found is not None and len(found) == len(traj) and np.isfinite(found).any():
            g = np.asarray(found, dtype=float)
            return g.reshape(len(g), -1)
    return None


def figure_gamma_eigenvalues(trajectories: dict[str, Trajectory], summary: dict | None = None):
    """Duan et al., Fig. 10 ("the evolution of the eigenvalues in Eq. (28)"): every eigenvalue of
    Γ over time (λ1 ≤ λ2 ≤ λ3, or only the largest when a controller logs only that); all < 0:
    the stability condition holds."""
    trajs = {k: t for k, t in trajectories.items() if len(t) and _gamma_series(t) is not None}
    if not trajs:
        return None
    style = TrialStyle(trajs, summary)
    fig, axs = _figure(1, 1, size=(7.0, 3.8))
    ax = axs[0, 0]
    styles = ("-", "--", "-.", ":")
    for name in style.order(trajs):
        g = _gamma_series(trajs[name])
        assert g is not None  # filtered above
        for c in range(g.shape[1]):
            kw = style.line(name, ls=styles[c % len(styles)])
            kw["label"] = (f"λ{c + 1}" if g.shape[1] > 1 else "λ_max") + (f", {kw['label']}" if kw["label"] else "")
            ax.plot(trajs[name].t, g[:, c], **kw)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("eigenvalues of Γ (N/(m·s))")
    ax.grid(True, alpha=0.3)
    style.finish(fig, axs)
    fig.suptitle("Eigenvalues of Γ for the variable stiffness and damping (stable when < 0)")
    return fig


def figure_jung_hsia_tracking(key: str, traj: Trajectory):
    """Jung & Hsia: position error x_d − x, training signal v (9) and NN output Φ per axis over time.

    Needs the logged roles ``training_signal`` and ``nn_output`` ((N, 3), m/s²) and
    ``task_position_error`` (m) (:mod:`impctl.logged`).
    """
    series = {role: logged.find(traj, role) for role in
              (logged.TASK_POSITION_ERROR, logged.TRAINING_SIGNAL, logged.NN_OUTPUT)}
    if not len(traj) or any(v is None for v in series.values()):
        return None
    rows = ((logged.TASK_POSITION_ERROR, 1e3, "x_d − x (mm)"), (logged.TRAINING_SIGNAL, 1.0, "v (m/s²)"),
            (logged.NN_OUTPUT, 1.0, "Φ (m/s²)"))
    fig, axs = _figure(3, 3, size=(12.0, 7.5))
    for r, (name, scale, ylabel) in enumerate(rows):
        data = np.asarray(series[name], dtype=float) * scale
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
    force = logged.find(traj, logged.CONTACT_FORCE)
    k_est = logged.find(traj, logged.ENVIRONMENT_STIFFNESS_ESTIMATE)
    if not len(traj) or force is None or k_est is None:
        return None
    f_meas = np.asarray(force, dtype=float)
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
    k_hat = np.asarray(k_est, dtype=float)
    axs[1, 0].plot(traj.t, k_hat, lw=1.2, label="k̂_e (25)")
    k_true = _true_stiffness(traj, summary)
    if k_true is not None:
        axs[1, 0].plot(traj.t, k_true, "k--", lw=1.0, label="true k_e")
    if np.nanmin(k_hat) > 0:
        axs[1, 0].set_yscale("log")
    axs[1, 0].set_ylabel("environment stiffness (N/m)")
    axs[1, 0].set_xlabel("time (s)")
    _figure_legend(fig, axs.ravel())  # one legend below the axes, as every figure here
    fig.suptitle(f"Jung & Hsia: force tracking with on-line stiffness estimation ({_label(key)})")
    return fig


_LS = ("-", "--", "-.", ":")


def figure_huang_chien(key: str, traj: Trajectory):
    """Huang & Chien: x vs the target-impedance state x_i, the transmission-torque error
    e_τ = τ_t − τ_td, the current error e_i = i − i_d and the FAT weight norms over time.

    Needs info keys ``impedance_state`` (m), ``torque_error`` (N·m) and ``current_error`` (A);
    ``weight_norms`` (FAT) adds the fourth row.
    """
    need = ("impedance_state", "torque_error", "current_error")
    if not len(traj) or any(k not in traj.info for k in need):
        return None
    xi = np.asarray(traj.info["impedance_state"], dtype=float)
    n = xi.shape[1]
    pos = traj.tool_position
    weights = traj.info.get("weight_norms")
    rows = 4 if weights is not None else 3
    fig, axs = _figure(rows, 1, size=(9.0, 2.6 * rows))
    ax = axs[0, 0]
    for i in range(min(n, 3)):
        ax.plot(traj.t, pos[:, i], lw=1.3, ls=_LS[i % 4], label=f"{AXES[i]}")
        ax.plot(traj.t, xi[:, i], lw=1.0, ls=_LS[i % 4], color="k", alpha=0.6, label=f"{AXES[i]}_i")
    ax.set_ylabel("position (m)")
    ax.set_title("tool position x and target-impedance state x_i (7)", fontsize=9)
    for row, (name, unit, title) in enumerate(
        (
            ("torque_error", "N·m", "transmission-torque error e_τ = τ_t − τ_td"),
            ("current_error", "A", "current error e_i = i − i_d"),
        ),
        start=1,
    ):
        ax = axs[row, 0]
        val = np.asarray(traj.info[name], dtype=float)
        for j in range(val.shape[1]):
            ax.plot(traj.t, val[:, j], lw=1.0, ls=_LS[j % 4], label=f"joint {j + 1}")
        ax.set_ylabel(f"{name.split('_')[0]} error ({unit})")
        ax.set_title(title, fontsize=9)
    if weights is not None:
        ax = axs[3, 0]
        w = np.asarray(weights, dtype=float)
        for j, label in enumerate(("‖Ŵ_D‖", "‖Ŵ_C‖", "‖Ŵ_g‖", "‖Ŵ_h‖", "‖Ŵ_f‖")[: w.shape[1]]):
            ax.plot(traj.t, w[:, j], lw=1.2, ls=_LS[j % 4], label=label)
        ax.set_ylabel("Frobenius norm (entries' units)")
        ax.set_title("FAT weight norms (Frobenius)", fontsize=9)
    axs[-1, 0].set_xlabel("time (s)")
    for ax in axs[:, 0]:
        ax.legend(fontsize=7, ncol=6, loc="upper right")  # per panel: joints, axes and weights differ
    fig.suptitle(f"Huang & Chien at {_label(key)}")
    return fig


def _safe_name(key: str) -> str:
    return "".join(c if (c.isalnum() or c in "_-") else "_" for c in (key or "run"))


def figure_makers(summary: dict, trajectories: dict[str, Trajectory], trials=None, overview: bool = True):
    """(file name, zero-argument function building that Figure or None), in file order: a
    figure is built only when asked for, so a writer can build, save and drop one at a time.

    ``trials``: the keys that get per-trial figures (default: the trials the viewer shows, the
    first, best and last; :func:`impctl.outputs.shown_trial_keys`). ``overview`` False: only
    the per-trial figures (``impctl plot DIR --trials ...``).
    """
    from ..outputs import shown_trial_keys

    _check_inputs(summary, trajectories)
    keys = shown_trial_keys(summary, trajectories) if trials is None else list(trials)
    unknown = [k for k in keys if k not in trajectories]
    if unknown:
        raise ImpctlError(f"plots: trials {unknown} are not among the trajectories ({list(trajectories)})")
    if overview:
        yield "tracking.png", lambda: figure_tracking(trajectories, summary)
        yield "force.png", lambda: figure_force(trajectories, summary)
        yield "metrics_per_trial.png", lambda: figure_metrics_per_trial(summary)
    for key in keys:
        traj = trajectories[key]
        yield (f"impedance_error_{_safe_name(key)}.png",
               lambda key=key, traj=traj: figure_impedance_error(key, traj))
        yield (f"jung_hsia_tracking_{_safe_name(key)}.png",
               lambda key=key, traj=traj: figure_jung_hsia_tracking(key, traj))
        yield (f"jung_hsia_force_{_safe_name(key)}.png",
               lambda key=key, traj=traj: figure_jung_hsia_force(key, traj, summary))
        yield (f"huang_chien_{_safe_name(key)}.png",
               lambda key=key, traj=traj: figure_huang_chien(key, traj))
    if not overview:
        return
    yield "interaction_force_trials.png", lambda: figure_interaction_force_trials(trajectories, summary)
    yield "learned_gains.png", lambda: figure_learned_gains(summary)
    yield "reward_per_trial.png", lambda: figure_reward(summary)
    yield "stiffness_profile.png", lambda: figure_profile(trajectories, logged.STIFFNESS, "K", "N/m",
                                                          "Variable stiffness profiles", summary)
    yield "damping_profile.png", lambda: figure_profile(trajectories, logged.DAMPING, "D", "N·s/m",
                                                        "Variable damping profiles", summary)
    yield "gamma_eigenvalues.png", lambda: figure_gamma_eigenvalues(trajectories, summary)


def figures(summary: dict, trajectories: dict[str, Trajectory], trials=None, overview: bool = True) -> dict:
    """File name -> matplotlib Figure, for every plot the data supports (nothing is written);
    ``trials`` and ``overview`` as for :func:`write_plots`."""
    figs = {name: make() for name, make in figure_makers(summary, trajectories, trials, overview)}
    return {name: fig for name, fig in figs.items() if fig is not None}


def write_plots(out_dir: Path, summary: dict, trajectories: dict[str, Trajectory],
                progress=None, trials=None, overview: bool = True) -> list[Path]:
    """Write every plot the data supports into ``out_dir``; returns the paths written.

    summary: the run's summary.json dict ({"status", "scenario", "metrics", "trials", ...});
    trajectories: keyed like ``"trial_001"`` (the chosen trials of a learning run) or ``""``.
    Each file is written atomically. Raises :class:`ImpctlError` for inputs of the wrong type.
    progress: optional ``progress(i, n, name)`` called before figure ``i`` of ``n`` is built.
    trials: the keys that get per-trial figures (Li & Ge's impedance error, Jung & Hsia, Huang &
    Chien); default the trials the viewer shows (first, best, last). The others are written on
    demand (``impctl plot DIR --trials``). overview: False writes only those per-trial figures.
    """
    makers = list(figure_makers(summary, trajectories, trials, overview))  # checks the inputs before any file
    return write_figures(out_dir, makers, progress)


def write_figures(out_dir: Path, makers, progress=None) -> list[Path]:
    """Build, write and drop the figures of ``makers`` ((file name, maker) pairs of
    :func:`figure_makers`) one at a time in this process; returns the paths written."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    # one figure at a time: built, saved and dropped, so memory does not grow with the figures
    for i, (name, make) in enumerate(makers, start=1):
        if progress is not None:
            progress(i, len(makers), name)
        fig = make()
        if fig is not None:
            written.append(save_figure(fig, out_dir / name))
            fig.clear()
        del fig
    return written
