"""TwoLayerMLP (Jung & Hsia eqs. (11)–(20)): the update is the gradient, and it learns."""

from __future__ import annotations

import numpy as np
import pytest

from impctl.approximators.mlp import TwoLayerMLP
from impctl.exceptions import ImpctlError


def _net(**kw):
    args = {"learning_rate": 1e-3, "momentum": 0.0, "weight_scale": 1.0}
    args.update(kw)
    return TwoLayerMLP(4, 6, 3, np.random.default_rng(1), **args)


def test_update_is_eta_times_gradient_of_vT_phi():
    """With α = 0, Δw = η ∂(vᵀΦ)/∂w (eq. (15)); checked against central differences."""
    net = _net(input_offset=[0.1, 0, 0, 0], input_scale=[2.0, 1, 1, 1])
    rng = np.random.default_rng(2)
    net.w2 = rng.normal(size=net.w2.shape)
    net.b2 = rng.normal(size=3)
    x, v = rng.normal(size=4), rng.normal(size=3)
    before = net.state()

    def objective(state):
        net.load_state(state)
        return float(v @ net.forward(x))

    numeric = {}
    h = 1e-6
    for key, arr in before.items():
        g = np.zeros_like(arr)
        for idx in np.ndindex(arr.shape):
            plus = {k: a.copy() for k, a in before.items()}
            minus = {k: a.copy() for k, a in before.items()}
            plus[key][idx] += h
            minus[key][idx] -= h
            g[idx] = (objective(plus) - objective(minus)) / (2 * h)
        numeric[key] = g
    net.load_state(before)
    net.forward(x)
    net.update(v)
    for key in before:
        np.testing.assert_allclose((getattr(net, key) - before[key]) / net.eta, numeric[key], atol=1e-6)


def test_momentum_accumulates():
    net = _net(momentum=0.5)
    x, v = np.ones(4), np.ones(3)
    b0 = net.b2.copy()
    net.forward(x)
    net.update(v)
    step1 = net.b2 - b0
    net.forward(x)
    net.update(v)
    step2 = net.b2 - b0 - step1
    np.testing.assert_allclose(step1, net.eta * v)
    np.testing.assert_allclose(step2, net.eta * v + 0.5 * step1)   # Δw(t) = η ∂Φᵀv + α Δw(t−1)


def test_learns_a_nonlinear_map_online_and_freezes():
    """Online descent on J = ½vᵀv with v = y − Φ(x) (∂v/∂Φ = −I, the paper's setting)."""
    net = TwoLayerMLP(2, 20, 2, np.random.default_rng(0), learning_rate=0.05, momentum=0.5,
                      input_scale=np.pi)
    rng = np.random.default_rng(1)

    def target(x):
        return np.array([np.sin(x[0]) * np.cos(x[1]), 0.5 * np.tanh(2 * x[1])])

    def mse(n=300):
        xs = rng.uniform(-np.pi, np.pi, (n, 2))
        return np.mean([np.sum((target(x) - net.forward(x)) ** 2) for x in xs])

    before = mse()
    for _ in range(20000):
        x = rng.uniform(-np.pi, np.pi, 2)
        net.update(target(x) - net.forward(x))
    after = mse()
    assert after < 0.1 * before, (before, after)
    net.freeze()
    w = net.parameters()
    net.forward(np.ones(2))
    net.update(np.ones(2))
    np.testing.assert_array_equal(net.parameters(), w)
    assert np.isfinite(net.weight_norm())


@pytest.mark.parametrize("kw, msg", [
    ({"learning_rate": 0.0}, "learning_rate"),
    ({"momentum": 1.0}, "momentum"),
    ({"input_scale": [1.0, 0.0, 1.0, 1.0]}, "input_scale"),
])
def test_bad_arguments(kw, msg):
    with pytest.raises(ImpctlError, match=msg):
        _net(**kw)
