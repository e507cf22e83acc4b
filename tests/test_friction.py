"""Tests for impctl.friction."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from scipy.optimize import least_squares

from impctl.exceptions import ImpctlError
from impctl.friction import (
    FRICTION_KINDS,
    Exponential,
    NoFriction,
    ViscousCoulomb,
    friction_from_config,
)

RNG_SEED = 20240611


def _rng() -> np.random.Generator:
    return np.random.default_rng(RNG_SEED)


def _vc(n: int = 4, offset: bool = False, vs: float = 0.05) -> ViscousCoulomb:
    rng = _rng()
    return ViscousCoulomb(
        viscous=rng.uniform(0.5, 5.0, n),
        coulomb=rng.uniform(0.1, 3.0, n),
        offset=rng.uniform(-1.0, 1.0, n) if offset else None,
        smoothing_velocity=vs,
    )


def _exp(n: int = 3, literal: bool = False, vs: float = 0.05) -> Exponential:
    rng = _rng()
    eta2 = rng.uniform(2.0, 6.0, n)
    return Exponential(
        eta1=rng.uniform(0.5, 5.0, n),
        eta2=eta2,
        eta3=eta2 * rng.uniform(0.2, 0.8, n),
        eta4=rng.uniform(2.0, 20.0, n),
        smoothing_velocity=vs,
        literal_eq25=literal,
    )


ALL_MODELS = [
    pytest.param(NoFriction(3), id="none"),
    pytest.param(_vc(), id="viscous_coulomb"),
    pytest.param(_vc(offset=True), id="viscous_coulomb_offset"),
    pytest.param(_exp(), id="exponential_stribeck"),
    pytest.param(_exp(literal=True), id="exponential_literal"),
]


# --------------------------------------------------------------------------- sign convention, shapes


def test_friction_has_the_sign_of_the_velocity() -> None:
    # h_f opposes motion as Roveda writes it: +F_v q̇ + F_c sign(q̇); the plant applies τ − h_f.
    m = ViscousCoulomb(viscous=[2.0], coulomb=[1.0], smoothing_velocity=1e-3)
    assert m.torque([0.5])[0] == pytest.approx(2.0 * 0.5 + 1.0)
    assert m.torque([-0.5])[0] == pytest.approx(-(2.0 * 0.5 + 1.0))
    e = Exponential.uniform(1, eta1=1.0, eta2=3.0, eta3=2.0, eta4=1.0, smoothing_velocity=1e-4)
    assert e.torque([0.5])[0] > 0.0 > e.torque([-0.5])[0]


@pytest.mark.parametrize("model", ALL_MODELS)
def test_torque_matches_torque_many_rows(model) -> None:
    V = _rng().uniform(-2.0, 2.0, (7, model.n_joints))
    many = model.torque_many(V)
    assert many.shape == V.shape
    for k in range(V.shape[0]):
        np.testing.assert_array_equal(model.torque(V[k]), many[k])


@pytest.mark.parametrize("model", ALL_MODELS)
def test_wrong_velocity_shapes_are_rejected(model) -> None:
    n = model.n_joints
    name = type(model).__name__
    with pytest.raises(ImpctlError) as exc:
        model.torque(np.zeros(n + 1))
    expected = f"{name}.torque: expected a velocity vector of shape ({n},), got shape ({n + 1},)"
    assert str(exc.value) == expected
    with pytest.raises(ImpctlError) as exc:
        model.torque_many(np.zeros(n))
    assert str(exc.value) == f"{name}.torque_many: expected velocities of shape (N, {n}), got shape ({n},)"


@pytest.mark.parametrize(
    "model",
    [_vc(), _exp(), _exp(literal=True), Exponential.roveda_table_i(), ViscousCoulomb.roveda_table_iv()],
)
def test_torque_is_odd_without_offset(model) -> None:
    V = _rng().uniform(-3.0, 3.0, (50, model.n_joints))
    np.testing.assert_allclose(model.torque_many(-V), -model.torque_many(V), rtol=1e-14, atol=0.0)
    np.testing.assert_array_equal(model.torque(np.zeros(model.n_joints)), 0.0)


def test_offset_is_added_and_breaks_oddness() -> None:
    m = _vc(offset=True)
    V = _rng().uniform(-3.0, 3.0, (20, m.n_joints))
    both = m.torque_many(V) + m.torque_many(-V)
    np.testing.assert_allclose(both, np.broadcast_to(2.0 * m.offset, V.shape), rtol=1e-12)
    np.testing.assert_allclose(m.torque(np.zeros(m.n_joints)), m.offset)


def test_no_friction_is_zero_and_has_no_parameters() -> None:
    m = NoFriction(4)
    V = _rng().normal(size=(5, 4))
    np.testing.assert_array_equal(m.torque_many(V), 0.0)
    np.testing.assert_array_equal(m.torque(V[0]), 0.0)
    assert m.n_joints == 4 and m.linear and m.kind == "none"
    assert m.param_names() == [] and m.param_units() == []
    assert m.params_vector().shape == (0,)
    assert m.regressor(V).shape == (5, 4, 0)
    assert m.with_params([]) == m
    with pytest.raises(ImpctlError, match="positive integer"):
        NoFriction(0)


# --------------------------------------------------------------------------- parameters


def test_param_names_units_and_vector_order() -> None:
    m = ViscousCoulomb(viscous=[1.0, 2.0], coulomb=[3.0, 4.0], offset=[5.0, -6.0])
    assert m.param_names() == [
        "viscous[0]", "viscous[1]", "coulomb[0]", "coulomb[1]", "offset[0]", "offset[1]"
    ]
    assert m.param_units() == ["N·m·s/rad"] * 2 + ["N·m"] * 4
    np.testing.assert_array_equal(m.params_vector(), [1.0, 2.0, 3.0, 4.0, 5.0, -6.0])
    e = Exponential.uniform(2, eta1=1.0, eta2=2.0, eta3=3.0, eta4=4.0)
    assert e.param_names() == [f"eta{i}[{j}]" for i in range(1, 5) for j in range(2)]
    assert e.param_units() == ["N·m·s/rad"] * 2 + ["N·m"] * 4 + ["s/rad"] * 2
    np.testing.assert_array_equal(e.params_vector(), [1.0, 1.0, 2.0, 2.0, 3.0, 3.0, 4.0, 4.0])
    assert len(e.param_names()) == len(e.param_units()) == e.params_vector().size


@pytest.mark.parametrize("model", ALL_MODELS)
def test_with_params_round_trip(model) -> None:
    theta = model.params_vector()
    same = model.with_params(theta)
    assert type(same) is type(model) and same == model and same is not model
    assert hash(same) == hash(model)
    if theta.size == 0:
        return
    new_theta = theta * 1.5 + 0.25
    new = model.with_params(new_theta)
    assert type(new) is type(model)
    np.testing.assert_array_equal(new.params_vector(), new_theta)
    np.testing.assert_array_equal(model.params_vector(), theta)  # the original is untouched
    assert new != model
    assert new.smoothing_velocity == model.smoothing_velocity
    if isinstance(model, Exponential):
        assert new.literal_eq25 == model.literal_eq25
    # the precomputed constants follow the new parameters
    V = _rng().uniform(-1.0, 1.0, (5, model.n_joints))
    rebuilt = dataclasses.replace(model, **{k: getattr(new, k) for k in model._param_fields})
    np.testing.assert_array_equal(new.torque_many(V), rebuilt.torque_many(V))


def test_with_params_rejects_wrong_length_and_negative_values() -> None:
    m = _vc(n=2)
    with pytest.raises(ImpctlError) as exc:
        m.with_params(np.zeros(5))
    assert str(exc.value) == (
        "ViscousCoulomb.with_params: expected 6 values (3 parameters x 2 joints, "
        "order: viscous, coulomb, offset), got shape (5,)"
    )
    with pytest.raises(ImpctlError) as exc:
        m.with_params([1.0, 1.0, 1.0, -2.0, 0.0, 0.0])
    assert str(exc.value) == "ViscousCoulomb.coulomb: every value must be >= 0, got -2.0 at joint 1"


def test_models_are_frozen_and_own_their_arrays() -> None:
    viscous = np.array([1.0, 2.0])
    m = ViscousCoulomb(viscous=viscous, coulomb=[0.5, 0.5])
    viscous[0] = 100.0
    assert m.viscous[0] == 1.0
    assert isinstance(m.coulomb, np.ndarray) and m.coulomb.dtype == np.float64
    with pytest.raises(ValueError):
        m.viscous[0] = 3.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.viscous = np.zeros(2)  # type: ignore[misc]


def test_constructor_validation_messages() -> None:
    cases = [
        (lambda: ViscousCoulomb(viscous=[1.0, 2.0], coulomb=[1.0, 2.0, 3.0]),
         "ViscousCoulomb.coulomb: expected shape (2,) (one value per joint, like viscous), got shape (3,)"),
        (lambda: ViscousCoulomb(viscous=1.0, coulomb=[1.0]),
         "ViscousCoulomb.viscous: expected a 1-D array with one value per joint, got the scalar 1.0; "
         "use ViscousCoulomb.uniform(n, viscous=...) to give every joint the same value"),
        (lambda: ViscousCoulomb(viscous=[[1.0, 2.0]], coulomb=[1.0, 2.0]),
         "ViscousCoulomb.viscous: expected a non-empty 1-D array (one value per joint), got shape (1, 2)"),
        (lambda: ViscousCoulomb(viscous=[1.0, -0.5], coulomb=[1.0, 1.0]),
         "ViscousCoulomb.viscous: every value must be >= 0, got -0.5 at joint 1"),
        (lambda: ViscousCoulomb(viscous=[1.0, 1.0], coulomb=[np.nan, 1.0]),
         "ViscousCoulomb.coulomb: every value must be finite, got nan at joint 0"),
        (lambda: ViscousCoulomb(viscous=[1.0], coulomb=[1.0], smoothing_velocity=0.0),
         "ViscousCoulomb.smoothing_velocity: expected a finite number > 0 (rad/s), got 0.0"),
        (lambda: Exponential(eta1=[1.0], eta2=[1.0], eta3=[1.0], eta4=[-1.0]),
         "Exponential.eta4: every value must be >= 0, got -1.0 at joint 0"),
        (lambda: Exponential(eta1=[1.0], eta2=[1.0], eta3=[1.0], eta4=[1.0], literal_eq25="yes"),
         "Exponential.literal_eq25: expected true or false, got 'yes'"),
        (lambda: ViscousCoulomb.uniform(3, viscous=1.0, coulomb=[1.0, 2.0, 3.0]),
         "ViscousCoulomb.uniform: coulomb must be a single number (use the constructor for per-joint "
         "values), got [1.0, 2.0, 3.0]"),
        (lambda: Exponential.uniform(3, eta1=1.0, eta2=1.0),
         "Exponential.uniform: missing eta3, eta4; accepted: eta1, eta2, eta3, eta4, smoothing_velocity, "
         "literal_eq25"),
        (lambda: ViscousCoulomb.uniform(3, viscous=1.0, coulomb=1.0, damping=2.0),
         "ViscousCoulomb.uniform: unknown parameter 'damping'; accepted: viscous, coulomb, offset, "
         "smoothing_velocity"),
    ]
    for make, message in cases:
        with pytest.raises(ImpctlError) as exc:
            make()
        assert str(exc.value) == message


def test_offset_may_be_negative_but_not_of_another_shape() -> None:
    m = ViscousCoulomb(viscous=[1.0, 1.0], coulomb=[1.0, 1.0], offset=[-0.3, 0.2])
    np.testing.assert_array_equal(m.offset, [-0.3, 0.2])
    with pytest.raises(ImpctlError, match=r"ViscousCoulomb\.offset: expected shape \(2,\)"):
        ViscousCoulomb(viscous=[1.0, 1.0], coulomb=[1.0, 1.0], offset=[0.0])


def test_uniform_broadcasts_scalars() -> None:
    m = ViscousCoulomb.uniform(3, viscous=2.0, coulomb=1, smoothing_velocity=0.1)
    assert m == ViscousCoulomb(viscous=[2.0] * 3, coulomb=[1.0] * 3, smoothing_velocity=0.1)
    e = Exponential.uniform(2, eta1=1.0, eta2=2.0, eta3=1.5, eta4=3.0, literal_eq25=True)
    assert e.n_joints == 2 and e.literal_eq25
    assert NoFriction.uniform(5) == NoFriction(5)


def test_roveda_tables_are_kept_as_printed() -> None:
    e = Exponential.roveda_table_i()
    np.testing.assert_array_equal(e.eta1, [37.40, 157.49, 25.98, 1.95, 8.35, 3.49])
    np.testing.assert_array_equal(e.eta2, [11.90, 31.28, 8.14, 2.99, 10.12, 4.38])
    np.testing.assert_array_equal(e.eta3, [9.91, 26.52, 6.02, 1.85, 4.16, 1.00])
    np.testing.assert_array_equal(e.eta4, [3.9755e6, 7.3053e6, 5.6843e6, 4.2840e6, 4.5838e6, 4.1280e6])
    assert not e.literal_eq25 and e.smoothing_velocity == 1e-2
    m = ViscousCoulomb.roveda_table_iv()
    np.testing.assert_array_equal(m.viscous, [79.63, 56.73, 32.92, 8.22, 15.54, 12.07])
    np.testing.assert_array_equal(m.coulomb, [21.26, 17.61, 9.97, 2.59, 2.76, 1.51])
    np.testing.assert_array_equal(m.offset, 0.0)
    # with η4 ~ 4e6 s/rad the exponential is gone at any resolvable speed: Stribeck -> η1 q̇ + η3,
    # literal -> η1 q̇ only.
    v = np.full(6, 0.1)
    coulomb = e.eta3 * np.tanh(v / e.smoothing_velocity)
    np.testing.assert_allclose(e.torque(v), e.eta1 * v + coulomb, rtol=1e-14)
    lit = Exponential.roveda_table_i(literal_eq25=True)
    np.testing.assert_allclose(lit.torque(v), e.eta1 * v, rtol=1e-14)


# --------------------------------------------------------------------------- regressor, jacobian


@pytest.mark.parametrize("offset", [False, True])
def test_viscous_coulomb_regressor_reproduces_torque(offset: bool) -> None:
    m = _vc(n=5, offset=offset)
    V = _rng().uniform(-1.0, 1.0, (40, 5))
    Y = m.regressor(V)
    assert Y.shape == (40, 5, 15)
    np.testing.assert_allclose(Y @ m.params_vector(), m.torque_many(V), rtol=1e-12, atol=1e-12)
    assert m.linear and m.jacobian(V).shape == Y.shape
    np.testing.assert_array_equal(m.jacobian(V), Y)


def test_regressor_columns_live_in_their_joint_row() -> None:
    m = _vc(n=4, offset=True)
    V = _rng().uniform(-1.0, 1.0, (10, 4))
    Y = m.regressor(V)
    for col, name in enumerate(m.param_names()):
        joint = int(name[name.index("[") + 1:-1])
        others = np.delete(Y[:, :, col], joint, axis=1)
        np.testing.assert_array_equal(others, 0.0)
        assert np.any(Y[:, joint, col] != 0.0)
    np.testing.assert_array_equal(Y[:, 2, m.param_names().index("offset[2]")], 1.0)
    np.testing.assert_array_equal(Y[:, 1, m.param_names().index("viscous[1]")], V[:, 1])


def test_exponential_has_no_regressor() -> None:
    e = _exp()
    assert not e.linear
    with pytest.raises(ImpctlError, match="not linear in its parameters"):
        e.regressor(np.zeros((2, e.n_joints)))


@pytest.mark.parametrize("literal", [False, True])
def test_exponential_jacobian_matches_finite_differences(literal: bool) -> None:
    e = _exp(n=3, literal=literal, vs=0.05)
    V = _rng().uniform(-0.6, 0.6, (25, 3))
    J = e.jacobian(V)
    theta = e.params_vector()
    assert J.shape == (25, 3, theta.size)
    J_fd = np.empty_like(J)
    for k in range(theta.size):
        step = 1e-6 * max(1.0, abs(theta[k]))
        up, down = theta.copy(), theta.copy()
        up[k] += step
        down[k] -= step
        J_fd[:, :, k] = (e.with_params(up).torque_many(V) - e.with_params(down).torque_many(V)) / (2 * step)
    np.testing.assert_allclose(J, J_fd, rtol=1e-6, atol=1e-8)
    # every parameter actually matters on this data (the check above is not vacuous)
    assert np.all(np.abs(J).max(axis=(0, 1)) > 1e-3)


def test_least_squares_recovers_exponential_parameters_with_the_jacobian() -> None:
    truth = Exponential(eta1=[2.0, 0.5], eta2=[4.0, 3.0], eta3=[1.5, 1.0], eta4=[8.0, 15.0],
                        smoothing_velocity=1e-3)
    V = np.linspace(-1.0, 1.0, 401)[:, None] * np.array([1.0, 0.7])
    tau = truth.torque_many(V)

    def residual(theta: np.ndarray) -> np.ndarray:
        return (truth.with_params(theta).torque_many(V) - tau).ravel()

    def jac(theta: np.ndarray) -> np.ndarray:
        return truth.with_params(theta).jacobian(V).reshape(-1, theta.size)

    guess = truth.params_vector() * np.array([1.3, 0.8, 1.2, 0.7, 0.6, 1.4, 1.5, 0.6])
    fit = least_squares(residual, guess, jac=jac, bounds=(0.0, np.inf), xtol=1e-14, ftol=1e-14, gtol=1e-14)
    np.testing.assert_allclose(fit.x, truth.params_vector(), rtol=1e-6)


# --------------------------------------------------------------------------- Stribeck vs literal reading


def _stribeck_pair(literal: bool) -> Exponential:
    # decay scale 1/η4 (0.1 and 0.05 rad/s) far above the smoothing band v_s = 1e-5 rad/s
    return Exponential(eta1=[3.0, 0.7], eta2=[5.0, 3.0], eta3=[2.0, 1.0], eta4=[10.0, 20.0],
                       smoothing_velocity=1e-5, literal_eq25=literal)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_stribeck_reading_goes_from_static_level_to_coulomb_level(sign: float) -> None:
    e = _stribeck_pair(literal=False)
    eta1, eta2, eta3, eta4 = e.eta1, e.eta2, e.eta3, e.eta4
    # just above the smoothing band (20 v_s): the static level η2
    v = np.full(2, sign * 20 * e.smoothing_velocity)
    dry = e.torque(v) - eta1 * v
    bound = (eta2 - eta3) * eta4 * np.abs(v) + eta2 * 1e-15  # 1 − e^{−x} ≤ x, 1 − tanh(20) ≈ 8e-18
    assert np.all(np.abs(dry - sign * eta2) <= bound)
    assert np.all(bound < 0.01 * eta2)
    # at speed: the Coulomb level η3
    v = np.full(2, sign * 10.0)
    np.testing.assert_allclose(e.torque(v) - eta1 * v, sign * eta3, rtol=1e-12)
    # in between it decreases monotonically from η2 to η3
    speeds = np.linspace(1e-3, 0.5, 200)[:, None] * np.ones(2)
    dry = e.torque_many(speeds) - eta1 * speeds
    assert np.all(np.diff(dry, axis=0) < 0.0)
    assert np.all((dry < eta2) & (dry > eta3))


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_literal_reading_has_no_friction_level_at_speed(sign: float) -> None:
    e = _stribeck_pair(literal=True)
    eta1, eta2, eta3, eta4 = e.eta1, e.eta2, e.eta3, e.eta4
    v = np.full(2, sign * 20 * e.smoothing_velocity)
    dry = e.torque(v) - eta1 * v
    assert np.all(np.abs(dry - sign * (eta2 - eta3)) <= (eta2 - eta3) * eta4 * np.abs(v) + 1e-14)
    v = np.full(2, sign * 10.0)
    np.testing.assert_allclose(e.torque(v), eta1 * v, rtol=0.0, atol=1e-12)  # viscous only


def test_readings_differ_by_the_coulomb_level() -> None:
    stribeck, literal = _stribeck_pair(False), _stribeck_pair(True)
    V = _rng().uniform(-2.0, 2.0, (30, 2))
    s = np.tanh(V / stribeck.smoothing_velocity)
    difference = stribeck.torque_many(V) - literal.torque_many(V)
    np.testing.assert_allclose(difference, s * stribeck.eta3, rtol=1e-12)


# --------------------------------------------------------------------------- smoothing


def test_smoothed_sign_error_bound() -> None:
    vs = 1e-2
    m = ViscousCoulomb(viscous=[0.0], coulomb=[1.0], smoothing_velocity=vs)  # h = tanh(v / v_s)
    v = np.concatenate([-np.geomspace(1e-6, 1.0, 400), [0.0], np.geomspace(1e-6, 1.0, 400)])[:, None]
    err = np.abs(m.torque_many(v) - np.sign(v))
    # |tanh(x) − sign(x)| = 2 / (e^{2|x|} + 1) < 2 e^{−2|x|}
    assert np.all(err <= 2.0 * np.exp(-2.0 * np.abs(v) / vs) + 1e-15)
    outside = np.abs(v) >= 10 * vs
    assert outside.sum() > 50
    assert err[outside].max() < 5e-9  # 2 / (e^20 + 1) ≈ 4.1e-9
    assert np.abs(m.torque([vs])[0] - np.tanh(1.0)) < 1e-15  # genuinely smooth inside the band
    # v_s -> 0 recovers the ideal sign at a fixed velocity
    errors = [abs(ViscousCoulomb([0.0], [1.0], smoothing_velocity=s).torque([1e-3])[0] - 1.0)
              for s in (1e-3, 1e-4, 1e-5)]
    assert errors[0] > errors[1] > errors[2] and errors[2] < 1e-15


def test_exponential_is_smooth_through_zero() -> None:
    e = _exp(n=1, vs=0.05)
    v = np.linspace(-1e-3, 1e-3, 201)[:, None]
    h = e.torque_many(v)[:, 0]
    slope = np.diff(h) / np.diff(v[:, 0])
    # no jump: the slope near zero is bounded by η1 + η2 / v_s (+ small Stribeck correction)
    assert np.all(np.abs(slope) < e.eta1[0] + e.eta2[0] / e.smoothing_velocity * 1.01)


# --------------------------------------------------------------------------- passivity (property)


@st.composite
def _passive_models(draw):
    n = draw(st.integers(1, 4))
    level = hnp.arrays(np.float64, n, elements=st.floats(0.0, 1e3))
    vs = draw(st.floats(1e-6, 1.0))
    if draw(st.booleans()):
        return ViscousCoulomb(viscous=draw(level), coulomb=draw(level), smoothing_velocity=vs)
    eta2 = draw(level)
    literal = draw(st.booleans())
    if literal:  # the literal form is dissipative only for η2 ≥ η3
        eta3 = eta2 * draw(hnp.arrays(np.float64, n, elements=st.floats(0.0, 1.0)))
    else:
        eta3 = draw(level)
    eta4 = draw(hnp.arrays(np.float64, n, elements=st.floats(0.0, 1e7)))
    return Exponential(eta1=draw(level), eta2=eta2, eta3=eta3, eta4=eta4, smoothing_velocity=vs,
                       literal_eq25=literal)


@settings(max_examples=300, deadline=None)
@given(model=_passive_models(), data=st.data())
def test_friction_is_passive(model, data) -> None:
    n = model.n_joints
    V = data.draw(hnp.arrays(np.float64, (5, n), elements=st.floats(-1e3, 1e3)))
    assert np.all(model.torque_many(V) * V >= 0.0)
    assert np.all(model.torque(V[0]) * V[0] >= 0.0)


# --------------------------------------------------------------------------- configuration


def test_config_builds_each_kind() -> None:
    assert set(FRICTION_KINDS) == {"none", "viscous_coulomb", "exponential"}
    assert friction_from_config("none", 3, {}) == NoFriction(3)
    assert friction_from_config("none", 3, None) == NoFriction(3)
    m = friction_from_config("viscous_coulomb", 3, {"viscous": 2.0, "coulomb": [1, 2, 3], "offset": 0.5,
                                                     "smoothing_velocity": 0.02})
    assert m == ViscousCoulomb(viscous=[2.0] * 3, coulomb=[1.0, 2.0, 3.0], offset=[0.5] * 3,
                               smoothing_velocity=0.02)
    e = friction_from_config("exponential", 2, {"eta1": 1, "eta2": [3, 4], "eta3": 2, "eta4": 1e3,
                                                "literal_eq25": True})
    assert isinstance(e, Exponential) and e.literal_eq25
    np.testing.assert_array_equal(e.eta2, [3.0, 4.0])
    assert friction_from_config("viscous_coulomb", 2, {"viscous": 1, "coulomb": 1}).smoothing_velocity == 1e-2


def test_config_presets() -> None:
    table_i = friction_from_config("exponential", 6, {"preset": "roveda_table_i"})
    assert table_i == Exponential.roveda_table_i()
    assert friction_from_config("viscous_coulomb", 6, {"preset": "roveda_table_iv"}) == (
        ViscousCoulomb.roveda_table_iv()
    )
    lit = friction_from_config("exponential", 6, {"preset": "roveda_table_i", "literal_eq25": True,
                                                   "smoothing_velocity": 1e-3})
    assert lit == Exponential.roveda_table_i(smoothing_velocity=1e-3, literal_eq25=True)


@pytest.mark.parametrize(
    ("kind", "n", "params", "message"),
    [
        ("stribeck", 6, {}, "friction.kind: unknown friction kind 'stribeck'; accepted: 'none', "
         "'viscous_coulomb', 'exponential'"),
        ("viscous_coulomb", 6, {"viscous": [1, 2, 3, 4], "coulomb": 1.0},
         "friction.viscous: expected 6 values (one per joint) or one scalar, got 4"),
        ("viscous_coulomb", 6, {"viscous": 1.0, "coulomb": 1.0, "damping": 3.0},
         "friction: unknown parameter 'damping' for kind 'viscous_coulomb'; accepted: viscous, coulomb, "
         "offset, smoothing_velocity, preset"),
        ("exponential", 6, {"eta1": 1.0, "eta5": 1.0},
         "friction: unknown parameter 'eta5' for kind 'exponential'; accepted: eta1, eta2, eta3, eta4, "
         "smoothing_velocity, literal_eq25, preset"),
        ("none", 6, {"viscous": 1.0},
         "friction: unknown parameter 'viscous' for kind 'none'; accepted: none "
         "(this kind has no parameters)"),
        ("viscous_coulomb", 6, {"viscous": 1.0},
         "friction: kind 'viscous_coulomb' needs viscous, coulomb (optional: offset, smoothing_velocity, "
         "preset); missing: coulomb"),
        ("viscous_coulomb", 6, {"viscous": "fast", "coulomb": 1.0},
         "friction.viscous: expected one number or a list of 6 numbers, got 'fast'"),
        ("viscous_coulomb", 2, {"viscous": [1.0, True], "coulomb": 1.0},
         "friction.viscous: expected one number or a list of 2 numbers, got [1.0, True]"),
        ("viscous_coulomb", 2, {"viscous": 1.0, "coulomb": 1.0, "smoothing_velocity": -1.0},
         "friction.smoothing_velocity: expected a finite number > 0 (rad/s), got -1.0"),
        ("viscous_coulomb", 2, {"viscous": -1.0, "coulomb": 1.0},
         "ViscousCoulomb.viscous: every value must be >= 0, got -1.0 at joint 0"),
        ("exponential", 7, {"preset": "roveda_table_i"},
         "friction.preset: preset 'roveda_table_i' holds the 6 joints of Roveda et al.'s UR10, but the "
         "robot has 7 joints"),
        ("viscous_coulomb", 4, {"preset": "roveda_table_iv"},
         "friction.preset: preset 'roveda_table_iv' holds the 6 joints of Roveda et al.'s UR10, but the "
         "robot has 4 joints"),
        ("exponential", 6, {"preset": "roveda_table_iv"},
         "friction.preset: preset 'roveda_table_iv' is for kind 'viscous_coulomb', not 'exponential'; "
         "accepted for 'exponential': 'roveda_table_i'"),
        ("viscous_coulomb", 6, {"preset": "ur5"},
         "friction.preset: unknown preset 'ur5' for kind 'viscous_coulomb'; accepted: 'roveda_table_iv'"),
        ("viscous_coulomb", 6, {"preset": "roveda_table_iv", "viscous": 1.0},
         "friction.preset: preset 'roveda_table_iv' sets every parameter; do not also give viscous "
         "(only smoothing_velocity may accompany it)"),
        ("viscous_coulomb", 0, {"viscous": 1.0, "coulomb": 1.0},
         "friction: the number of joints must be a positive integer, got 0"),
    ],
)
def test_config_errors(kind: str, n: int, params: dict, message: str) -> None:
    with pytest.raises(ImpctlError) as exc:
        friction_from_config(kind, n, params)
    assert str(exc.value) == message
