"""Performance metrics over recorded signals.

Conventions: ``t`` is the sample-time vector, shape (N,), in s, non-decreasing; a signal is
shape (N,) (scalar) or (N, d) (d axes / joints).  Averages are plain sample means (they equal
time averages for uniformly sampled logs).  Each function returns plain Python floats, or per-axis
numpy arrays where stated.  Inputs of the wrong shape raise :class:`impctl.exceptions.ImpctlError`
whose message states the expected and the received shape.

Papers cited:

* Li/Ge — Y. Li and S. S. Ge, impedance learning: impedance error w, eq. (8).
* Roveda — L. Roveda et al.: damping ratio from the logarithmic decrement, eq. (21).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from impctl._checks import finite_float
from impctl.exceptions import ImpctlError

__all__ = [
    "TRIAL_METRIC_NAMES",
    "rms",
    "position_tracking",
    "force_rms_error",
    "steady_state_error",
    "overshoot",
    "settling_time",
    "rise_time",
    "impedance_error",
    "impedance_error_stats",
    "torque_total_variation",
    "torque_total_variation_per_joint",
    "logarithmic_decrement_damping",
    "find_peaks_above",
]


# --------------------------------------------------------------------------------------------------
# validation helpers
# --------------------------------------------------------------------------------------------------


TRIAL_METRIC_NAMES = (
    "duration_s",
    "position_error_rms_m",
    "position_error_max_m",
    "joint_error_rms_rad",
    "joint_error_max_rad",
    "position_error_rms_final_m",
    "joint_error_rms_final_rad",
    "torque_total_variation_nm",
    "saturation_fraction",
    "force_max_n",
    "force_final_n",
    "contact_time_s",
    "force_steady_state_error_n",
    "force_rms_error_n",
    "force_overshoot",
    "force_settling_time_s",
)
"""Every numeric per-trial metric the experiment runner reports (``impctl.experiment.trial_metrics``);
a learner adds its own (``Learner.metric_names``). A ``learner.stop.metric`` must be one of them."""


def _array(owner: str, name: str, value: Any) -> np.ndarray:
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ImpctlError(f"{owner}: {name} must be an array of numbers, got {type(value).__name__}") from exc


def _signal_2d(owner: str, name: str, value: Any, n: int | None = None) -> np.ndarray:
    """``value`` as shape (N, d); a (N,) array is read as (N, 1).  N >= 1 (and N == n if given)."""
    arr = _array(owner, name, value)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[0] == 0 or arr.shape[1] == 0:
        raise ImpctlError(f"{owner}: expected {name} of shape (N, d) with N, d >= 1, got {arr.shape}")
    if n is not None and arr.shape[0] != n:
        raise ImpctlError(f"{owner}: expected {name} of shape ({n}, d) (N={n} samples), got {arr.shape}")
    return arr


def _signal_1d(owner: str, name: str, value: Any, n: int | None = None) -> np.ndarray:
    """``value`` as shape (N,), N >= 1 (and N == n if given)."""
    arr = _array(owner, name, value)
    if arr.ndim != 1 or arr.size == 0:
        raise ImpctlError(f"{owner}: expected {name} of shape (N,) with N >= 1, got {arr.shape}")
    if n is not None and arr.size != n:
        raise ImpctlError(f"{owner}: expected {name} of shape ({n},) (N={n} samples), got {arr.shape}")
    return arr


def _time(owner: str, t: Any, n: int) -> np.ndarray:
    """Time vector of shape (n,), finite and non-decreasing (s)."""
    arr = _signal_1d(owner, "t", t, n)
    if not np.all(np.isfinite(arr)):
        raise ImpctlError(f"{owner}: t must be finite")
    if np.any(np.diff(arr) < 0.0):
        k = int(np.argmax(np.diff(arr) < 0.0))
        raise ImpctlError(f"{owner}: t must be non-decreasing, got t[{k}]={arr[k]} > t[{k + 1}]={arr[k + 1]}")
    return arr


def _step_size(owner: str, signal: np.ndarray, target: Any, initial: Any) -> tuple[float, float, float]:
    """(target, initial, target − initial) for a scalar step response; the step must be non-zero."""
    target_f = finite_float(owner, "target", target)
    initial_f = float(signal[0]) if initial is None else finite_float(owner, "initial", initial)
    step = target_f - initial_f
    if step == 0.0:
        raise ImpctlError(
            f"{owner}: target and initial value must differ (the step size |target - initial| normalises "
            f"the result), got target={target_f} and initial={initial_f}"
        )
    return target_f, initial_f, step


# --------------------------------------------------------------------------------------------------
# tracking
# --------------------------------------------------------------------------------------------------


def rms(x: Any) -> float:
    """Root mean square over all elements: sqrt(mean(x²)), in the unit of ``x``.

    ``x`` may have any non-empty shape (N,), (N, d), ...
    """
    arr = _array("rms", "x", x)
    if arr.size == 0:
        raise ImpctlError(f"rms: expected a non-empty array, got shape {arr.shape}")
    return float(np.sqrt(np.mean(arr * arr)))


def position_tracking(desired: Any, actual: Any) -> dict[str, float]:
    """Tracking error statistics of the per-sample error norm e_k = ‖x_d,k − x_k‖₂.

    Args:
        desired: x_d, shape (N, d) (m or rad); (N,) is read as (N, 1).
        actual: x, same shape as ``desired``.

    Returns:
        ``{"rms": sqrt(mean_k e_k²), "max": max_k e_k, "rms_final": the RMS over the last quarter
        of the samples}`` in m (Cartesian) or rad (joint). ``rms_final`` is the steady-state
        figure of a controller that adapts or learns during the trial (its early error is the
        transient it learns from).
    """
    owner = "position_tracking"
    xd = _signal_2d(owner, "desired", desired)
    x = _array(owner, "actual", actual)
    if x.ndim == 1:
        x = x[:, None]
    if x.shape != xd.shape:
        raise ImpctlError(
            f"{owner}: desired and actual must have the same shape (N, d), got {xd.shape} and {x.shape}"
        )
    err = np.linalg.norm(xd - x, axis=1)
    tail = err[(3 * len(err)) // 4:]
    return {"rms": float(np.sqrt(np.mean(err * err))), "max": float(np.max(err)),
            "rms_final": float(np.sqrt(np.mean(tail * tail)))}


def force_rms_error(t: Any, force: Any, force_desired: Any, t_start: float = 0.0) -> float:
    """RMS force-tracking error over the samples with t >= t_start.

    e_f = sqrt(mean_{k: t_k >= t_start} (f_d,k − f_k)²)   (N)

    Args:
        t: sample times, shape (N,) (s).
        force: measured force f, shape (N,) (N).
        force_desired: f_d, shape (N,) or a scalar (N).
        t_start: ignore samples before this time (s), e.g. the approach phase.
    """
    owner = "force_rms_error"
    f = _signal_1d(owner, "force", force)
    tt = _time(owner, t, f.size)
    fd = _array(owner, "force_desired", force_desired)
    if fd.ndim != 0 and fd.shape != f.shape:
        raise ImpctlError(
            f"{owner}: expected force_desired to be a scalar or of shape {f.shape} like force, got {fd.shape}"
        )
    t_start = finite_float(owner, "t_start", t_start)
    mask = tt >= t_start
    if not np.any(mask):
        raise ImpctlError(
            f"{owner}: no samples at or after t_start={t_start} s (last sample at t={tt[-1]} s)"
        )
    err = (np.broadcast_to(fd, f.shape) - f)[mask]
    return float(np.sqrt(np.mean(err * err)))


# --------------------------------------------------------------------------------------------------
# step-response characteristics
# --------------------------------------------------------------------------------------------------


def steady_state_error(t: Any, signal: Any, target: Any, window: float = 0.1) -> float | np.ndarray:
    """Mean of (target − signal) over the last ``window`` seconds.

    e_ss = mean_{k: t_k >= t_N − window} (target − y_k)   (unit of the signal)

    Args:
        t: sample times, shape (N,) (s).
        signal: y, shape (N,) or (N, d).
        target: scalar, shape (d,), or the shape of ``signal``.
        window: averaging window > 0 (s).

    Returns:
        a float for a (N,) signal, a (d,) array for a (N, d) signal.
    """
    owner = "steady_state_error"
    y = _array(owner, "signal", signal)
    if y.ndim not in (1, 2) or y.shape[0] == 0:
        raise ImpctlError(f"{owner}: expected signal of shape (N,) or (N, d) with N >= 1, got {y.shape}")
    tt = _time(owner, t, y.shape[0])
    window = finite_float(owner, "window", window)
    if window <= 0.0:
        raise ImpctlError(f"{owner}: window must be > 0 s, got {window}")
    tgt = _array(owner, "target", target)
    try:
        tgt = np.broadcast_to(tgt, y.shape)
    except ValueError as exc:
        accepted = f"shape {y.shape[1:]} or shape {y.shape}" if y.ndim == 2 else f"shape {y.shape}"
        raise ImpctlError(f"{owner}: target must be a scalar or of {accepted}, got {tgt.shape}") from exc
    mask = tt >= tt[-1] - window
    err = np.mean(tgt[mask] - y[mask], axis=0)
    return float(err) if y.ndim == 1 else err


def overshoot(t: Any, signal: Any, target: float, initial: float | None = None) -> float:
    """Peak overshoot of a scalar step response, as a fraction of the step size.

    OS = max(0, max_k σ (y_k − target)) / |target − y_0|,   σ = sign(target − y_0)

    e.g. 0.163 for a 2nd-order system with ξ = 0.5 (exp(−πξ/√(1−ξ²))).  0.0 if the signal never
    passes the target.

    Args:
        t: sample times, shape (N,) (s) (only checked for consistency).
        signal: y, shape (N,).
        target: final value of the step.
        initial: y_0, value before the step; defaults to ``signal[0]``.
    """
    owner = "overshoot"
    y = _signal_1d(owner, "signal", signal)
    _time(owner, t, y.size)
    target_f, _, step = _step_size(owner, y, target, initial)
    beyond = float(np.max(math.copysign(1.0, step) * (y - target_f)))
    return max(0.0, beyond) / abs(step)


def settling_time(
    t: Any, signal: Any, target: float, band: float = 0.02, initial: float | None = None
) -> float:
    """First time after which |y − target| stays within band·|target − y_0|.

    t_s = t_k for the smallest k with |y_j − target| <= band |target − y_0| for all j >= k   (s)

    The result is on the clock of ``t`` (subtract the step time yourself) and has the resolution of
    the sampling.  It is ``t[0]`` if the signal is always within the band, and ``np.inf`` if the
    last sample is outside the band (never settled).

    Args:
        t: sample times, shape (N,) (s).
        signal: y, shape (N,).
        target: final value of the step.
        band: relative half-width of the band, > 0 (default 2 %).
        initial: y_0, value before the step; defaults to ``signal[0]``.
    """
    owner = "settling_time"
    y = _signal_1d(owner, "signal", signal)
    tt = _time(owner, t, y.size)
    target_f, _, step = _step_size(owner, y, target, initial)
    band = finite_float(owner, "band", band)
    if band <= 0.0:
        raise ImpctlError(f"{owner}: band must be > 0 (a fraction of the step), got {band}")
    outside = np.abs(y - target_f) > band * abs(step)
    if not np.any(outside):
        return float(tt[0])
    last_out = int(np.flatnonzero(outside)[-1])
    if last_out == y.size - 1:
        return math.inf
    return float(tt[last_out + 1])


def rise_time(
    t: Any,
    signal: Any,
    target: float,
    initial: float | None = None,
    low: float = 0.1,
    high: float = 0.9,
) -> float:
    """Time to go from ``low`` to ``high`` of the step (default 10 % → 90 %).

    t_r = t(high) − t(low), where t(a) is the first time y crosses y_0 + a (target − y_0), found by
    linear interpolation between samples (s).  ``np.inf`` if the signal never reaches ``high``.

    Args:
        t: sample times, shape (N,) (s).
        signal: y, shape (N,).
        target: final value of the step.
        initial: y_0; defaults to ``signal[0]``.
        low, high: fractions of the step, 0 <= low < high.
    """
    owner = "rise_time"
    y = _signal_1d(owner, "signal", signal)
    tt = _time(owner, t, y.size)
    _, initial_f, step = _step_size(owner, y, target, initial)
    low = finite_float(owner, "low", low)
    high = finite_float(owner, "high", high)
    if not 0.0 <= low < high:
        raise ImpctlError(f"{owner}: expected 0 <= low < high, got low={low} and high={high}")
    progress = (y - initial_f) / step  # 0 at y_0, 1 at target

    def crossing(level: float) -> float:
        above = np.flatnonzero(progress >= level)
        if above.size == 0:
            return math.inf
        k = int(above[0])
        if k == 0:
            return float(tt[0])
        p0, p1 = progress[k - 1], progress[k]
        return float(tt[k - 1] + (level - p0) / (p1 - p0) * (tt[k] - tt[k - 1]))

    t_low = crossing(low)
    t_high = crossing(high)
    if math.isinf(t_high):
        return math.inf
    return t_high - t_low


# --------------------------------------------------------------------------------------------------
# impedance error
# --------------------------------------------------------------------------------------------------


def impedance_error(t: Any, e: Any, e_dot: Any, e_ddot: Any, f: Any, Md: Any, Cd: Any, Gd: Any) -> np.ndarray:
    """Impedance error per sample.  # Li/Ge eq. (8)

    w_k = Md ë_k + Cd ė_k + Gd e_k − f_k

    Zero when the closed loop realises the target impedance exactly.

    Args:
        t: sample times, shape (N,) (s) (only checked for consistency).
        e, e_dot, e_ddot: tracking error and its derivatives, shape (N, d) (m, m/s, m/s² or rad, ...).
        f: interaction force, shape (N, d) (N or N·m).
        Md: desired inertia, shape (d, d) (kg).
        Cd: desired damping, shape (d, d) (N·s/m).
        Gd: desired stiffness, shape (d, d) (N/m).

    Returns:
        w, shape (N, d) (N or N·m).
    """
    owner = "impedance_error"
    e_arr = _signal_2d(owner, "e", e)
    n, d = e_arr.shape
    _time(owner, t, n)
    e_dot_arr = _signal_2d(owner, "e_dot", e_dot, n)
    e_ddot_arr = _signal_2d(owner, "e_ddot", e_ddot, n)
    f_arr = _signal_2d(owner, "f", f, n)
    for name, arr in (("e_dot", e_dot_arr), ("e_ddot", e_ddot_arr), ("f", f_arr)):
        if arr.shape != (n, d):
            raise ImpctlError(f"{owner}: expected {name} of shape ({n}, {d}) like e, got {arr.shape}")
    mats = []
    for name, mat in (("Md", Md), ("Cd", Cd), ("Gd", Gd)):
        m = _array(owner, name, mat)
        if m.shape != (d, d):
            raise ImpctlError(f"{owner}: expected {name} of shape ({d}, {d}) (d={d} from e), got {m.shape}")
        mats.append(m)
    m_d, c_d, g_d = mats
    # row-wise M x_k  ==  (X M^T)_k
    return e_ddot_arr @ m_d.T + e_dot_arr @ c_d.T + e_arr @ g_d.T - f_arr


def impedance_error_stats(w: Any) -> dict[str, float]:
    """Statistics of the per-sample impedance-error norm ‖w_k‖₂.  # Li/Ge eq. (8)

    Args:
        w: impedance error, shape (N, d) (N or N·m); (N,) is read as (N, 1).

    Returns:
        ``{"rms": sqrt(mean_k ‖w_k‖²), "max": max_k ‖w_k‖}`` (N or N·m).
    """
    arr = _signal_2d("impedance_error_stats", "w", w)
    norm = np.linalg.norm(arr, axis=1)
    return {"rms": float(np.sqrt(np.mean(norm * norm))), "max": float(np.max(norm))}


# --------------------------------------------------------------------------------------------------
# chattering
# --------------------------------------------------------------------------------------------------


def torque_total_variation_per_joint(tau: Any) -> np.ndarray:
    """Total variation of each joint torque: TV_j = Σ_k |τ_{k+1,j} − τ_{k,j}|   (N·m), shape (n,).

    Args:
        tau: commanded torques, shape (N, n) (N·m); (N,) is read as (N, 1).
    """
    arr = _signal_2d("torque_total_variation_per_joint", "tau", tau)
    return np.sum(np.abs(np.diff(arr, axis=0)), axis=0)


def torque_total_variation(tau: Any) -> float:
    """Total variation summed over joints, the chattering measure: Σ_k Σ_j |τ_{k+1,j} − τ_{k,j}| (N·m).

    Args:
        tau: commanded torques, shape (N, n) (N·m); (N,) is read as (N, 1).
    """
    arr = _signal_2d("torque_total_variation", "tau", tau)
    return float(np.sum(np.abs(np.diff(arr, axis=0))))


# --------------------------------------------------------------------------------------------------
# damping from free oscillations
# --------------------------------------------------------------------------------------------------


def logarithmic_decrement_damping(peaks: Any) -> float:
    """Damping ratio from consecutive peak amplitudes.  # Roveda eq. (21)

    δ = mean_i ln(x_i / x_{i+1}) = ln(x_0 / x_{m−1}) / (m − 1),   ξ = δ / √(4π² + δ²)   (dimensionless)

    The amplitudes are measured from the equilibrium and taken one period apart (e.g. the
    successive maxima of a free oscillation about 0).  A growing oscillation gives ξ < 0.

    Args:
        peaks: x_i > 0, shape (m,), m >= 2.
    """
    owner = "logarithmic_decrement_damping"
    x = _array(owner, "peaks", peaks)
    if x.ndim != 1 or x.size < 2:
        raise ImpctlError(f"{owner}: expected peaks of shape (m,) with m >= 2, got {x.shape}")
    if not np.all(np.isfinite(x)) or np.any(x <= 0.0):
        raise ImpctlError(
            f"{owner}: peak amplitudes must be finite and > 0 (measured from the equilibrium), "
            f"got {x.tolist()}"
        )
    delta = math.log(x[0] / x[-1]) / (x.size - 1)
    return delta / math.sqrt(4.0 * math.pi**2 + delta * delta)


def find_peaks_above(t: Any, signal: Any, level: float) -> tuple[np.ndarray, np.ndarray]:
    """Local maxima of a scalar signal whose value is >= ``level``.

    Uses :func:`scipy.signal.find_peaks` (a sample strictly greater than its neighbours; plateaus
    count once; the first and last samples are never peaks).

    Args:
        t: sample times, shape (N,) (s).
        signal: y, shape (N,).
        level: minimum peak height, in the unit of the signal.

    Returns:
        (times (s), values), each of shape (P,).
    """
    owner = "find_peaks_above"
    y = _signal_1d(owner, "signal", signal)
    tt = _time(owner, t, y.size)
    level = finite_float(owner, "level", level)
    from scipy.signal import find_peaks  # deferred: scipy.signal costs ~0.6 s to import

    idx, _ = find_peaks(y, height=level)
    return tt[idx].copy(), y[idx].copy()
