"""Tests of impctl.metrics on signals whose metrics are known in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from impctl import metrics
from impctl.exceptions import ImpctlError


def second_order_step(xi: float, wn: float, t: np.ndarray) -> np.ndarray:
    """Unit step response of wn² / (s² + 2 ξ wn s + wn²), 0 < ξ < 1."""
    wd = wn * math.sqrt(1.0 - xi**2)
    return 1.0 - np.exp(-xi * wn * t) * (np.cos(wd * t) + xi / math.sqrt(1.0 - xi**2) * np.sin(wd * t))


DT = 1e-4
T = np.arange(0.0, 5.0 + DT / 2, DT)


# --------------------------------------------------------------------------------------------------
# tracking
# --------------------------------------------------------------------------------------------------


def test_rms_known_values() -> None:
    assert metrics.rms([3.0, 4.0]) == pytest.approx(math.sqrt(12.5), rel=1e-15)
    assert metrics.rms(np.full((4, 3), -2.0)) == pytest.approx(2.0, rel=1e-15)
    t = np.linspace(0.0, 2.0, 2000, endpoint=False)  # two full periods
    assert metrics.rms(1.5 * np.sin(2 * math.pi * t)) == pytest.approx(1.5 / math.sqrt(2), rel=1e-12)
    assert isinstance(metrics.rms([1.0]), float)


def test_position_tracking() -> None:
    desired = np.zeros((3, 2))
    actual = np.array([[3.0, 4.0], [0.0, 0.0], [1.0, 0.0]])  # error norms 5, 0, 1
    out = metrics.position_tracking(desired, actual)
    # rms_final: the last quarter of the samples (here the last one, error 1)
    assert out == {"rms": pytest.approx(math.sqrt(26.0 / 3.0), rel=1e-15), "max": 5.0, "rms_final": 1.0}
    eight = metrics.position_tracking(np.zeros(8), [9.0, 9.0, 9.0, 9.0, 9.0, 9.0, 3.0, 4.0])
    assert eight["rms_final"] == pytest.approx(math.sqrt(12.5))
    assert isinstance(out["rms"], float) and isinstance(out["max"], float)
    one_axis = metrics.position_tracking([1.0, 2.0], [1.0, 0.0])
    assert one_axis["max"] == 2.0 and one_axis["rms"] == pytest.approx(math.sqrt(2.0))


def test_force_rms_error() -> None:
    t = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
    force = np.array([100.0, -50.0, 9.0, 12.0, 10.0])
    # from t = 1 s only: errors 1, -2, 0 -> rms sqrt(5/3)
    assert metrics.force_rms_error(t, force, 10.0, t_start=1.0) == pytest.approx(math.sqrt(5.0 / 3.0))
    desired = np.array([100.0, -50.0, 10.0, 10.0, 10.0])
    assert metrics.force_rms_error(t, force, desired) == pytest.approx(math.sqrt(5.0 / 5.0))


def test_steady_state_error() -> None:
    t = np.arange(0.0, 1.0 + 1e-9, 0.01)
    y = np.where(t < 0.85, 0.0, 0.9)  # last 0.1 s (t >= 0.9) is all 0.9
    assert metrics.steady_state_error(t, y, 1.0, window=0.1) == pytest.approx(0.1)
    y2 = np.column_stack([y, 2.0 * y])
    err = metrics.steady_state_error(t, y2, [1.0, 2.0])
    assert isinstance(err, np.ndarray) and err.shape == (2,)
    np.testing.assert_allclose(err, [0.1, 0.2])
    # the sign is target - signal
    assert metrics.steady_state_error(t, y, 0.8) == pytest.approx(-0.1)


# --------------------------------------------------------------------------------------------------
# step-response characteristics
# --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("xi", [0.1, 0.3, 0.5, 0.7])
def test_overshoot_of_second_order_system(xi: float) -> None:
    y = second_order_step(xi, 10.0, T)
    expected = math.exp(-math.pi * xi / math.sqrt(1.0 - xi**2))
    assert metrics.overshoot(T, y, 1.0) == pytest.approx(expected, rel=0.01)
    # same overshoot for a downward step, and with an explicit initial value
    assert metrics.overshoot(T, 3.0 - 2.0 * y, 1.0, initial=3.0) == pytest.approx(expected, rel=0.01)


def test_overshoot_zero_when_never_beyond_target() -> None:
    y = 1.0 - np.exp(-T / 0.3)
    assert metrics.overshoot(T, y, 1.0) == 0.0


def test_settling_time_first_order_is_tau_ln_50() -> None:
    tau = 0.3
    y = 1.0 - np.exp(-T / tau)
    assert metrics.settling_time(T, y, 1.0, band=0.02) == pytest.approx(tau * math.log(50.0), abs=1.5 * DT)
    assert metrics.settling_time(T, y, 1.0, band=0.05) == pytest.approx(tau * math.log(20.0), abs=1.5 * DT)


@pytest.mark.parametrize("xi", [0.2, 0.5])
def test_settling_time_of_second_order_system(xi: float) -> None:
    wn = 10.0
    y = second_order_step(xi, wn, T)
    ts = metrics.settling_time(T, y, 1.0, band=0.02)
    k = int(round(ts / DT))
    assert np.all(np.abs(y[k:] - 1.0) <= 0.02)
    assert abs(y[k - 1] - 1.0) > 0.02
    # bounded by the envelope exp(-ξ wn t)/√(1-ξ²) reaching 2 %
    t_envelope = -math.log(0.02 * math.sqrt(1.0 - xi**2)) / (xi * wn)
    assert 0.7 * t_envelope < ts <= t_envelope


def test_settling_time_never_and_always() -> None:
    t = np.linspace(0.0, 1.0, 101)
    assert metrics.settling_time(t, np.sin(40 * t), 1.0, initial=0.0) == math.inf
    assert metrics.settling_time(t + 2.0, np.full(101, 1.001), 1.0, initial=0.0) == 2.0


def test_rise_time_first_order_is_tau_ln_9() -> None:
    tau = 0.3
    y = 2.0 * (1.0 - np.exp(-T / tau))
    assert metrics.rise_time(T, y, 2.0) == pytest.approx(tau * math.log(9.0), rel=1e-6)
    assert metrics.rise_time(T, 0.1 * y, 1.0) == math.inf  # never reaches 90 % of 1.0


# --------------------------------------------------------------------------------------------------
# impedance error (Li/Ge eq. (8))
# --------------------------------------------------------------------------------------------------


def test_impedance_error_matches_per_sample_formula() -> None:
    rng = np.random.default_rng(0)
    n, d = 7, 3
    t = np.linspace(0.0, 0.6, n)
    e, e_dot, e_ddot, f = (rng.normal(size=(n, d)) for _ in range(4))
    Md = np.diag([1.0, 2.0, 3.0]) + 0.1
    Cd = rng.normal(size=(d, d))
    Gd = rng.normal(size=(d, d))
    w = metrics.impedance_error(t, e, e_dot, e_ddot, f, Md, Cd, Gd)
    assert w.shape == (n, d)
    for k in range(n):
        np.testing.assert_allclose(w[k], Md @ e_ddot[k] + Cd @ e_dot[k] + Gd @ e[k] - f[k], rtol=1e-13)


def test_impedance_error_zero_for_exact_impedance_behaviour() -> None:
    # 1-D: Md ë + Cd ė + Gd e = f with e = exp(-t), ė = -exp(-t), ë = exp(-t)  =>  f = (M - C + G) exp(-t)
    M, C, G = 2.0, 5.0, 40.0
    t = np.linspace(0.0, 1.0, 11)
    e = np.exp(-t)[:, None]
    f = (M - C + G) * e
    w = metrics.impedance_error(t, e, -e, e, f, [[M]], [[C]], [[G]])
    np.testing.assert_allclose(w, 0.0, atol=1e-12)


def test_impedance_error_stats() -> None:
    w = np.array([[3.0, 4.0], [0.0, 0.0]])
    assert metrics.impedance_error_stats(w) == {"rms": pytest.approx(math.sqrt(12.5)), "max": 5.0}


# --------------------------------------------------------------------------------------------------
# chattering
# --------------------------------------------------------------------------------------------------


def test_torque_total_variation_known_sequence() -> None:
    tau = np.array([[0.0, 0.0], [1.0, -1.0], [0.0, 2.0], [0.5, 2.0]])
    # joint 0: 1 + 1 + 0.5 = 2.5; joint 1: 1 + 3 + 0 = 4
    np.testing.assert_allclose(metrics.torque_total_variation_per_joint(tau), [2.5, 4.0])
    assert metrics.torque_total_variation(tau) == pytest.approx(6.5)
    assert isinstance(metrics.torque_total_variation(tau), float)
    assert metrics.torque_total_variation(np.ones((1, 3))) == 0.0


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-100, 100), min_size=2, max_size=30), st.floats(-50, 50))
def test_total_variation_properties(values, offset) -> None:
    tau = np.array(values)[:, None]
    tv = metrics.torque_total_variation(tau)
    assert tv >= abs(values[-1] - values[0]) - 1e-9  # triangle inequality
    assert metrics.torque_total_variation(tau + offset) == pytest.approx(tv, rel=1e-9, abs=1e-9)


# --------------------------------------------------------------------------------------------------
# damping from the logarithmic decrement (Roveda eq. (21))
# --------------------------------------------------------------------------------------------------


def test_log_decrement_exact_peaks() -> None:
    delta = 0.4
    peaks = 2.0 * np.exp(-delta * np.arange(5))
    expected = delta / math.sqrt(4 * math.pi**2 + delta**2)
    assert metrics.logarithmic_decrement_damping(peaks) == pytest.approx(expected, rel=1e-12)
    assert metrics.logarithmic_decrement_damping([1.0, 1.0]) == 0.0


@pytest.mark.parametrize("xi", [0.02, 0.05, 0.2])
def test_log_decrement_recovers_damping_of_damped_cosine(xi: float) -> None:
    wn = 2 * math.pi * 2.0  # 2 Hz
    wd = wn * math.sqrt(1.0 - xi**2)
    t = np.arange(0.0, 3.0, 1e-4)
    x = np.exp(-xi * wn * t) * np.cos(wd * t)
    times, values = metrics.find_peaks_above(t, x, level=0.0)
    assert times.size >= 3
    np.testing.assert_allclose(np.diff(times), 2 * math.pi / wd, rtol=1e-3)
    assert metrics.logarithmic_decrement_damping(values) == pytest.approx(xi, rel=0.01)


def test_find_peaks_above_level() -> None:
    t = np.linspace(0.0, 3.0, 3001)
    y = np.sin(2 * math.pi * t) * np.array([1.0 if tk < 2.0 else 0.3 for tk in t])
    times, values = metrics.find_peaks_above(t, y, level=0.5)
    np.testing.assert_allclose(times, [0.25, 1.25], atol=1e-12)
    np.testing.assert_allclose(values, [1.0, 1.0], atol=1e-12)
    times, _ = metrics.find_peaks_above(t, y, level=0.2)
    np.testing.assert_allclose(times, [0.25, 1.25, 2.25], atol=1e-12)


# --------------------------------------------------------------------------------------------------
# bad input
# --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: metrics.rms([]), "rms: expected a non-empty array, got shape (0,)"),
        (
            lambda: metrics.position_tracking(np.zeros((5, 3)), np.zeros((5, 2))),
            "position_tracking: desired and actual must have the same shape (N, d), got (5, 3) and (5, 2)",
        ),
        (
            lambda: metrics.position_tracking(np.zeros((5, 3, 1)), np.zeros((5, 3, 1))),
            "position_tracking: expected desired of shape (N, d) with N, d >= 1, got (5, 3, 1)",
        ),
        (
            lambda: metrics.force_rms_error(np.arange(4.0), np.zeros(5), 0.0),
            "force_rms_error: expected t of shape (5,) (N=5 samples), got (4,)",
        ),
        (
            lambda: metrics.force_rms_error(np.arange(5.0), np.zeros(5), np.zeros(4)),
            "force_rms_error: expected force_desired to be a scalar or of shape (5,) like force, got (4,)",
        ),
        (
            lambda: metrics.force_rms_error(np.arange(5.0), np.zeros(5), 1.0, t_start=10.0),
            "force_rms_error: no samples at or after t_start=10.0 s (last sample at t=4.0 s)",
        ),
        (
            lambda: metrics.steady_state_error(np.arange(5.0), np.zeros(5), 1.0, window=0.0),
            "steady_state_error: window must be > 0 s, got 0.0",
        ),
        (
            lambda: metrics.steady_state_error(np.arange(5.0), np.zeros((5, 2)), [1.0, 2.0, 3.0]),
            "steady_state_error: target must be a scalar or of shape (2,) or shape (5, 2), got (3,)",
        ),
        (
            lambda: metrics.overshoot(np.arange(3.0), [1.0, 1.0, 1.0], 1.0),
            "overshoot: target and initial value must differ (the step size |target - initial| "
            "normalises the result), got target=1.0 and initial=1.0",
        ),
        (
            lambda: metrics.settling_time([0.0, 2.0, 1.0], [0.0, 1.0, 1.0], 1.0),
            "settling_time: t must be non-decreasing, got t[1]=2.0 > t[2]=1.0",
        ),
        (
            lambda: metrics.settling_time(np.arange(3.0), np.zeros((3, 2)), 1.0),
            "settling_time: expected signal of shape (N,) with N >= 1, got (3, 2)",
        ),
        (
            lambda: metrics.settling_time(np.arange(3.0), [0.0, 1.0, 1.0], 1.0, band=-0.1),
            "settling_time: band must be > 0 (a fraction of the step), got -0.1",
        ),
        (
            lambda: metrics.impedance_error(
                np.arange(4.0),
                np.zeros((4, 2)),
                np.zeros((4, 2)),
                np.zeros((4, 2)),
                np.zeros((4, 2)),
                np.eye(3),
                np.eye(2),
                np.eye(2),
            ),
            "impedance_error: expected Md of shape (2, 2) (d=2 from e), got (3, 3)",
        ),
        (
            lambda: metrics.impedance_error(
                np.arange(4.0),
                np.zeros((4, 2)),
                np.zeros((4, 2)),
                np.zeros((3, 2)),
                np.zeros((4, 2)),
                np.eye(2),
                np.eye(2),
                np.eye(2),
            ),
            "impedance_error: expected e_ddot of shape (4, d) (N=4 samples), got (3, 2)",
        ),
        (
            lambda: metrics.impedance_error(
                np.arange(4.0),
                np.zeros((4, 2)),
                np.zeros((4, 3)),
                np.zeros((4, 2)),
                np.zeros((4, 2)),
                np.eye(2),
                np.eye(2),
                np.eye(2),
            ),
            "impedance_error: expected e_dot of shape (4, 2) like e, got (4, 3)",
        ),
        (
            lambda: metrics.torque_total_variation(np.zeros((2, 2, 2))),
            "torque_total_variation: expected tau of shape (N, d) with N, d >= 1, got (2, 2, 2)",
        ),
        (
            lambda: metrics.logarithmic_decrement_damping([1.0]),
            "logarithmic_decrement_damping: expected peaks of shape (m,) with m >= 2, got (1,)",
        ),
        (
            lambda: metrics.logarithmic_decrement_damping([1.0, -0.5]),
            "logarithmic_decrement_damping: peak amplitudes must be finite and > 0 (measured from the "
            "equilibrium), got [1.0, -0.5]",
        ),
    ],
)
def test_bad_input_messages(call, message: str) -> None:
    with pytest.raises(ImpctlError) as info:
        call()
    assert str(info.value) == message
