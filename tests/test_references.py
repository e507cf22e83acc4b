"""Tests of impctl.references: analytic derivatives, boundary conditions, factory, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from impctl.exceptions import ImpctlError
from impctl.references import (
    REFERENCE_KINDS,
    ROVEDA_TABLE_III,
    ROVEDA_TABLE_V,
    ConstantReference,
    CycloidalReference,
    QuinticReference,
    Reference,
    SumOfCosinesReference,
    WaypointReference,
    reference_from_config,
)

PI = math.pi


def _references() -> dict[str, Reference]:
    return {
        "quintic": QuinticReference(start=[0.1, -0.4, 1.0], goal=[1.2, 0.3, 1.0], duration=2.0, t0=0.5),
        "cycloidal": CycloidalReference(start=[0.4, 0.0, 0.3], goal=[0.5, 0.2, 0.1], duration=1.5, t0=0.25),
        "sum_of_cosines": SumOfCosinesReference.roveda(
            "III", q0=[0.0, -0.5, 0.2, 0.0, 0.3, 0.0], phase=[0.0, 0.3, -1.0, 2.0, 0.5, 0.1]
        ),
        "sum_of_cosines_v": SumOfCosinesReference.roveda("V", q0=np.zeros(6), phase=0.7),
        "waypoints": WaypointReference(
            times=[0.0, 0.4, 1.0, 2.5], positions=[[0.0, 0.0], [0.3, -0.2], [0.1, 0.5], [0.1, 0.0]]
        ),
        "constant": ConstantReference(position=[0.3, 0.1, 0.6], space="cartesian"),
    }


REFS = _references()
# Times that avoid the non-smooth points (starts, ends, knots) where the third derivative jumps.
SMOOTH_TIMES = {
    "quintic": [0.7, 1.1, 1.5, 2.3],
    "cycloidal": [0.3, 0.6, 1.0, 1.6],
    "sum_of_cosines": [0.0, 0.3, 7.1, 33.3, 61.0],
    "sum_of_cosines_v": [0.2, 5.0, 40.0],
    "waypoints": [0.1, 0.35, 0.7, 1.3, 2.4],
    "constant": [-1.0, 0.0, 3.0],
}
# Times probing the hold regions and the boundaries as well.
ALL_TIMES = np.array([-1.0, 0.0, 0.25, 0.4, 0.5, 0.9, 1.0, 1.75, 2.0, 2.5, 2.6, 3.0, 10.0])


# --------------------------------------------------------------------------------------------------
# analytic derivatives vs finite differences
# --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(REFS))
def test_velocity_and_acceleration_match_central_differences(name: str) -> None:
    ref = REFS[name]
    h = 1e-5
    for t in SMOOTH_TIMES[name]:
        x_m, v_m, _ = ref.sample(t - h)
        x_0, v_0, a_0 = ref.sample(t)
        x_p, v_p, _ = ref.sample(t + h)
        scale = 1.0 + np.max(np.abs(v_0))
        np.testing.assert_allclose(v_0, (x_p - x_m) / (2 * h), rtol=0, atol=1e-7 * scale, err_msg=f"t={t}")
        scale = 1.0 + np.max(np.abs(a_0))
        np.testing.assert_allclose(a_0, (v_p - v_m) / (2 * h), rtol=0, atol=1e-7 * scale, err_msg=f"t={t}")
        # second difference of the position alone (larger rounding error, h**-2)
        h2 = 1e-4
        x_mm = ref.sample(t - h2)[0]
        x_pp = ref.sample(t + h2)[0]
        np.testing.assert_allclose(a_0, (x_pp - 2 * x_0 + x_mm) / h2**2, rtol=0, atol=1e-4 * scale)


@pytest.mark.parametrize("name", sorted(REFS))
def test_sample_many_equals_repeated_sample(name: str) -> None:
    ref = REFS[name]
    times = np.concatenate([ALL_TIMES, np.asarray(SMOOTH_TIMES[name])])
    pos, vel, acc = ref.sample_many(times)
    assert pos.shape == vel.shape == acc.shape == (times.size, ref.dim)
    for k, t in enumerate(times):
        x, v, a = ref.sample(float(t))
        assert x.shape == v.shape == a.shape == (ref.dim,)
        np.testing.assert_allclose(pos[k], x, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(vel[k], v, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(acc[k], a, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("name", sorted(REFS))
def test_sample_returns_fresh_arrays(name: str) -> None:
    ref = REFS[name]
    x, v, a = ref.sample(0.6)
    x += 100.0
    v += 100.0
    a += 100.0
    x2, v2, a2 = ref.sample(0.6)
    assert np.all(np.abs(x2) < 50) and np.all(np.abs(v2) < 50) and np.all(np.abs(a2) < 50)


def test_sample_many_accepts_lists_and_scalars_rejects_2d() -> None:
    ref = REFS["quintic"]
    pos, _, _ = ref.sample_many([0.5, 1.5])
    assert pos.shape == (2, 3)
    pos, _, _ = ref.sample_many(1.5)
    assert pos.shape == (1, 3)
    with pytest.raises(ImpctlError) as info:
        ref.sample_many(np.zeros((2, 2)))
    assert str(info.value) == "QuinticReference: sample_many expects t of shape (N,), got (2, 2)"
    with pytest.raises(ImpctlError) as info:
        ref.sample(float("nan"))
    assert str(info.value) == "QuinticReference: sample expects a finite time t, got nan"


# --------------------------------------------------------------------------------------------------
# quintic
# --------------------------------------------------------------------------------------------------


def test_quintic_boundary_conditions_and_holds() -> None:
    x0 = np.array([0.1, -0.4, 1.0])
    xf = np.array([1.2, 0.3, 1.0])
    ref = QuinticReference(start=x0, goal=xf, duration=2.0, t0=0.5)
    assert ref.duration == 2.5
    assert ref.move_duration == 2.0
    assert ref.space == "joint" and ref.dim == 3
    for t in (-3.0, 0.0, 0.5):
        x, v, a = ref.sample(t)
        np.testing.assert_array_equal(x, x0)
        np.testing.assert_array_equal(v, 0.0)
        np.testing.assert_array_equal(a, 0.0)
    for t in (2.5, 2.6, 100.0):
        x, v, a = ref.sample(t)
        np.testing.assert_array_equal(x, xf)
        np.testing.assert_array_equal(v, 0.0)
        np.testing.assert_array_equal(a, 0.0)
    # Just inside the motion the velocity and acceleration tend to zero continuously.
    eps = 1e-6
    for t in (0.5 + eps, 2.5 - eps):
        _, v, a = ref.sample(t)
        assert np.max(np.abs(v)) < 1e-9
        assert np.max(np.abs(a)) < 1e-4


def test_quintic_known_values() -> None:
    ref = QuinticReference([0.0, 2.0], [1.0, -2.0], duration=4.0)
    h = np.array([1.0, -4.0])
    # midpoint: p(1/2) = 1/2, p'(1/2) = 15/8, p''(1/2) = 0
    x, v, a = ref.sample(2.0)
    np.testing.assert_allclose(x, [0.5, 0.0], atol=1e-15)
    np.testing.assert_allclose(v, h * 15.0 / 8.0 / 4.0, rtol=1e-14)
    np.testing.assert_allclose(a, 0.0, atol=1e-15)
    # s = 1/4: p = 6/1024 - 15/256 + 10/64 = 53/512; p' = 30 (1/16)(9/16) = 270/256; p'' = 60 (1/4)(3/4)(1/2)
    x, v, a = ref.sample(1.0)
    np.testing.assert_allclose(x, [0.0, 2.0] + h * 53.0 / 512.0, rtol=1e-14)
    np.testing.assert_allclose(v, h * (270.0 / 256.0) / 4.0, rtol=1e-14)
    np.testing.assert_allclose(a, h * (60.0 * 0.25 * 0.75 * 0.5) / 16.0, rtol=1e-14)


@settings(max_examples=60, deadline=None)
@given(
    start=st.lists(st.floats(-10, 10), min_size=1, max_size=4),
    delta=st.lists(st.floats(-10, 10), min_size=4, max_size=4),
    duration=st.floats(1e-3, 100.0),
    t0=st.floats(-5.0, 5.0),
    frac=st.floats(-0.5, 1.5),
)
def test_quintic_stays_between_start_and_goal(start, delta, duration, t0, frac) -> None:
    x0 = np.array(start)
    xf = x0 + np.array(delta[: x0.size])
    ref = QuinticReference(start=x0, goal=xf, duration=duration, t0=t0)
    x, v, _ = ref.sample(t0 + frac * duration)
    lo = np.minimum(x0, xf)
    hi = np.maximum(x0, xf)
    assert np.all(x >= lo - 1e-12) and np.all(x <= hi + 1e-12)
    # monotone: the velocity never points away from the goal
    assert np.all(v * (xf - x0) >= 0.0)


# --------------------------------------------------------------------------------------------------
# cycloidal
# --------------------------------------------------------------------------------------------------


def test_cycloidal_known_values_and_holds() -> None:
    x0 = np.array([0.4, 0.0, 0.3])
    xf = np.array([0.5, 0.2, 0.1])
    h = xf - x0
    T = 2.0
    ref = CycloidalReference(start=x0, goal=xf, duration=T, t0=1.0)
    assert ref.space == "cartesian" and ref.duration == 3.0
    # c = 1/4: x = x0 + h (1/4 - 1/(2 pi)), v = h / T, a = h 2 pi / T^2
    x, v, a = ref.sample(1.5)
    np.testing.assert_allclose(x, x0 + h * (0.25 - 1.0 / (2 * PI)), rtol=1e-14)
    np.testing.assert_allclose(v, h / T, rtol=1e-14)
    np.testing.assert_allclose(a, h * 2 * PI / T**2, rtol=1e-14)
    # c = 1/2: halfway, peak velocity 2 h / T
    x, v, a = ref.sample(2.0)
    np.testing.assert_allclose(x, x0 + h / 2, rtol=1e-14)
    np.testing.assert_allclose(v, 2 * h / T, rtol=1e-14)
    np.testing.assert_allclose(a, 0.0, atol=1e-14)
    for t, expected in ((0.0, x0), (1.0, x0), (3.0, xf), (7.0, xf)):
        x, v, a = ref.sample(t)
        np.testing.assert_array_equal(x, expected)
        np.testing.assert_array_equal(v, 0.0)
        np.testing.assert_array_equal(a, 0.0)


# --------------------------------------------------------------------------------------------------
# sum of cosines (Roveda eq. (27))
# --------------------------------------------------------------------------------------------------


def test_sum_of_cosines_at_t0_equals_q0_plus_a_cos_phi() -> None:
    q0 = np.array([0.0, -0.5, 0.2, 0.0, 0.3, 0.0])
    phase = np.array([0.0, 0.3, -1.0, 2.0, 0.5, 0.1])
    ref = SumOfCosinesReference.roveda("III", q0=q0, phase=phase)
    A = ROVEDA_TABLE_III["amplitude"]
    w1 = 2 * PI * ROVEDA_TABLE_III["f1"]
    x, v, a = ref.sample(0.0)
    np.testing.assert_allclose(x, q0 + A * np.cos(phase), rtol=1e-14, atol=1e-15)
    # theta_dot(0) = w1 (1 + 1/20), theta_ddot(0) = 0
    theta_d0 = w1 * 1.05
    np.testing.assert_allclose(v, -A * np.sin(phase) * theta_d0, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(a, -A * np.cos(phase) * theta_d0**2, rtol=1e-13, atol=1e-15)
    assert ref.duration == math.inf


def test_sum_of_cosines_matches_eq27_directly() -> None:
    q0 = np.array([0.1, 0.2])
    A = np.array([0.5, 1.5])
    f1 = np.array([0.1, 0.3])
    f2 = np.array([0.02, 0.05])
    phi = np.array([0.4, -0.2])
    ref = SumOfCosinesReference(q0=q0, amplitude=A, f1=f1, f2=f2, phase=phi)
    for t in (0.0, 1.3, 17.0, 250.0):
        expected = q0 + A * np.cos(2 * PI * f1 * (1 + np.cos(2 * PI * f2 * t) / 20) * t + phi)
        np.testing.assert_allclose(ref.sample(t)[0], expected, rtol=1e-13, atol=1e-13)


def test_sum_of_cosines_scalar_parameters_broadcast() -> None:
    ref = SumOfCosinesReference(q0=[0.0, 1.0, 2.0], amplitude=0.5, f1=0.1, f2=0.01, phase=0.0)
    assert ref.dim == 3
    np.testing.assert_array_equal(ref.f1, [0.1, 0.1, 0.1])
    np.testing.assert_allclose(ref.sample(0.0)[0], [0.5, 1.5, 2.5])


def test_roveda_tables() -> None:
    np.testing.assert_array_equal(ROVEDA_TABLE_III["f1"], [0.05, 0.075, 0.08, 0.1, 0.11, 0.12])
    np.testing.assert_array_equal(ROVEDA_TABLE_III["f2"], [0.0167] * 6)
    np.testing.assert_allclose(ROVEDA_TABLE_III["amplitude"], [PI / 6, PI / 9, PI / 6, PI, 5 * PI / 9, PI])
    np.testing.assert_array_equal(ROVEDA_TABLE_V["f1"], [0.04, 0.065, 0.07, 0.09, 0.1, 0.1])
    np.testing.assert_array_equal(ROVEDA_TABLE_V["f2"], [0.015] * 6)
    np.testing.assert_allclose(
        ROVEDA_TABLE_V["amplitude"], [PI / 5, PI / 7, PI / 5, 2 * PI / 3, PI / 2, 2 * PI / 3]
    )
    for table in (ROVEDA_TABLE_III, ROVEDA_TABLE_V):
        assert set(table) == {"f1", "f2", "amplitude"}
    ref = SumOfCosinesReference.roveda("v", q0=np.zeros(6))
    np.testing.assert_array_equal(ref.f1, ROVEDA_TABLE_V["f1"])


# --------------------------------------------------------------------------------------------------
# waypoints
# --------------------------------------------------------------------------------------------------


def test_waypoints_pass_through_knots_at_rest_and_are_continuous() -> None:
    times = np.array([0.0, 0.4, 1.0, 2.5])
    positions = np.array([[0.0, 0.0], [0.3, -0.2], [0.1, 0.5], [0.1, 0.0]])
    ref = WaypointReference(times=times, positions=positions)
    assert ref.duration == 2.5 and ref.dim == 2
    for tk, xk in zip(times, positions, strict=True):
        x, v, a = ref.sample(tk)
        np.testing.assert_allclose(x, xk, atol=1e-15)
        np.testing.assert_array_equal(v, 0.0)
        np.testing.assert_array_equal(a, 0.0)
    eps = 1e-7
    for tk in times[1:-1]:
        left = ref.sample(tk - eps)
        right = ref.sample(tk + eps)
        for lhs, rhs, tol in zip(left, right, (1e-12, 1e-9, 1e-4), strict=True):
            np.testing.assert_allclose(lhs, rhs, atol=tol)
    # segment 1 midpoint is the midpoint of its two waypoints, with the quintic peak velocity
    x, v, _ = ref.sample(0.7)
    np.testing.assert_allclose(x, (positions[1] + positions[2]) / 2, atol=1e-15)
    np.testing.assert_allclose(v, (positions[2] - positions[1]) * 15.0 / 8.0 / 0.6, rtol=1e-13)
    # holds
    np.testing.assert_array_equal(ref.sample(-1.0)[0], positions[0])
    np.testing.assert_array_equal(ref.sample(9.0)[0], positions[-1])


@settings(max_examples=40, deadline=None)
@given(
    steps=st.lists(st.floats(0.01, 5.0), min_size=1, max_size=5),
    data=st.data(),
)
def test_waypoints_stay_within_each_segment_box(steps, data) -> None:
    times = np.concatenate([[0.0], np.cumsum(steps)])
    positions = np.array(data.draw(st.lists(st.floats(-3, 3), min_size=times.size, max_size=times.size)))[
        :, None
    ]
    ref = WaypointReference(times, positions)
    t = data.draw(st.floats(-1.0, float(times[-1]) + 1.0))
    x = ref.sample(t)[0][0]
    k = int(np.clip(np.searchsorted(times, t, side="right") - 1, 0, times.size - 2))
    lo, hi = sorted((positions[k, 0], positions[k + 1, 0]))
    assert lo - 1e-12 <= x <= hi + 1e-12


# --------------------------------------------------------------------------------------------------
# constant
# --------------------------------------------------------------------------------------------------


def test_constant_reference() -> None:
    ref = ConstantReference([1.0, 2.0])
    assert ref.duration == 0.0 and ref.space == "joint"
    x, v, a = ref.sample(123.0)
    np.testing.assert_array_equal(x, [1.0, 2.0])
    np.testing.assert_array_equal(v, [0.0, 0.0])
    np.testing.assert_array_equal(a, [0.0, 0.0])


# --------------------------------------------------------------------------------------------------
# factory
# --------------------------------------------------------------------------------------------------


def test_reference_from_config_builds_every_kind() -> None:
    built = {
        "quintic": reference_from_config("quintic", start=[0, 0], goal=[1, 1], duration=1.0),
        "cycloidal": reference_from_config("cycloidal", start=[0, 0, 0], goal=[0.1, 0, 0], duration=1.0),
        "sum_of_cosines": reference_from_config(
            "sum_of_cosines", q0=[0.0], amplitude=[0.1], f1=[0.2], f2=[0.01], phase=[0.0]
        ),
        "waypoints": reference_from_config("waypoints", times=[0, 1], positions=[[0.0], [1.0]]),
        "constant": reference_from_config("constant", position=[0.5]),
        "circle": reference_from_config("circle", start=[0.0, 0.0, 0.0], radius=0.1, period=2.0),
    }
    assert set(built) == set(REFERENCE_KINDS)
    for kind, ref in built.items():
        assert isinstance(ref, REFERENCE_KINDS[kind])
    table = reference_from_config("sum_of_cosines", table="III", q0=np.zeros(6), phase=0.0)
    np.testing.assert_array_equal(table.amplitude, ROVEDA_TABLE_III["amplitude"])


def test_reference_from_config_errors() -> None:
    with pytest.raises(ImpctlError) as info:
        reference_from_config("spline", times=[0, 1])
    assert str(info.value) == (
        "reference_from_config: unknown reference kind 'spline'; accepted kinds: "
        "'quintic', 'cycloidal', 'sum_of_cosines', 'waypoints', 'constant', 'circle'"
    )
    with pytest.raises(ImpctlError) as info:
        reference_from_config("quintic", start=[0], goal=[1], T=1.0)
    assert str(info.value) == (
        "reference_from_config: 'quintic' does not accept parameter(s) T; "
        "accepted: start, goal, duration, t0, space"
    )
    with pytest.raises(ImpctlError) as info:
        reference_from_config("quintic", start=[0], goal=[1])
    assert str(info.value) == "reference_from_config: 'quintic' is missing required parameter(s) duration"


# --------------------------------------------------------------------------------------------------
# bad input
# --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (
            lambda: QuinticReference(start=[0, 0], goal=[1, 2, 3], duration=1.0),
            "QuinticReference: start and goal must have the same shape, got (2,) and (3,)",
        ),
        (
            lambda: QuinticReference(start=[0], goal=[1], duration=0.0),
            "QuinticReference: duration must be > 0 s, got 0.0",
        ),
        (
            lambda: CycloidalReference(start=[0, 0, 0], goal=[1, 1, 1], duration=-2),
            "CycloidalReference: duration must be > 0 s, got -2.0",
        ),
        (
            lambda: QuinticReference(start=[0], goal=[1], duration=1.0, space="task"),
            "QuinticReference: space must be 'joint' or 'cartesian', got 'task'",
        ),
        (
            lambda: CycloidalReference(start=[0, 0], goal=[1, 1], duration=1.0),
            "CycloidalReference: a cartesian reference is an end-effector position and needs dim 3, "
            "got dim 2",
        ),
        (
            lambda: QuinticReference(start=[[0, 1]], goal=[[1, 2]], duration=1.0),
            "QuinticReference: start must be a non-empty 1-D array, got shape (1, 2)",
        ),
        (
            lambda: QuinticReference(start=[0.0, float("nan")], goal=[1, 2], duration=1.0),
            "QuinticReference: start must be finite, got [0.0, nan]",
        ),
        (
            lambda: WaypointReference(times=[0.0, 1.0, 1.0], positions=[[0], [1], [2]]),
            "WaypointReference: times must be strictly increasing, got times[1]=1.0 and times[2]=1.0",
        ),
        (
            lambda: WaypointReference(times=[0.0, 1.0], positions=[[0, 1], [1, 2], [2, 3]]),
            "WaypointReference: positions must have shape (len(times), dim) = (2, dim), got (3, 2)",
        ),
        (
            lambda: WaypointReference(times=[0.0, 1.0], positions=[0.0, 1.0]),
            "WaypointReference: positions must have shape (len(times), dim) = (2, dim), got (2,)",
        ),
        (
            lambda: WaypointReference(times=[0.0], positions=[[0.0]]),
            "WaypointReference: need at least 2 waypoints, got 1",
        ),
        (
            lambda: SumOfCosinesReference(q0=[0, 0], amplitude=[1, 1, 1], f1=0.1, f2=0.01),
            "SumOfCosinesReference: amplitude must be a scalar or have the shape of q0 (2,), got (3,)",
        ),
        (
            lambda: SumOfCosinesReference(q0=[0, 0], amplitude=1.0, f1=[0.1, -0.1], f2=0.01),
            "SumOfCosinesReference: f1 must be >= 0 Hz, got [0.1, -0.1]",
        ),
        (
            lambda: SumOfCosinesReference.roveda("IV", q0=np.zeros(6)),
            "SumOfCosinesReference.roveda: table must be 'III' or 'V', got 'IV'",
        ),
        (
            lambda: SumOfCosinesReference.roveda("III", q0=np.zeros(7)),
            "SumOfCosinesReference: amplitude must be a scalar or have the shape of q0 (7,), got (6,)",
        ),
        (
            lambda: ConstantReference(position=[], space="joint"),
            "ConstantReference: position must be a non-empty 1-D array, got shape (0,)",
        ),
    ],
)
def test_bad_input_messages(build, message: str) -> None:
    with pytest.raises(ImpctlError) as info:
        build()
    assert str(info.value) == message
