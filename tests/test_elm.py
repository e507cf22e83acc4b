"""ELM / OS-ELM (Duan eqs. (5)–(11)): the recursion equals batch least squares; errors; derivatives."""

from __future__ import annotations

import numpy as np
import pytest

from impctl.approximators import ELM, OSELM, sigmoid
from impctl.exceptions import ImpctlError


def _data(n=2000, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (n, 3))
    O = np.c_[np.sin(2 * X[:, 0]) * X[:, 1], np.cos(X[:, 2]), X[:, 0] * X[:, 2]]
    return X, O


def _chunked(elm, X, O, sizes):
    k, i = 0, 0
    while k < len(X):
        c = sizes[i % len(sizes)]
        elm.partial_fit(X[k:k + c], O[k:k + c])
        k += c
        i += 1
    return elm


@pytest.mark.parametrize("n_hidden, scale, ridge", [(50, 4.0, 0.0), (150, 4.0, 1e-3)])
def test_oselm_chunk_by_chunk_equals_batch_least_squares(n_hidden, scale, ridge):
    X, O = _data()
    os_elm = _chunked(OSELM(3, 3, n_hidden, np.random.default_rng(1), weight_scale=scale, bias_scale=scale,
                            ridge=ridge), X, O, sizes=[37, 1, 80, 5])
    batch = ELM(3, 3, n_hidden, np.random.default_rng(1), weight_scale=scale, bias_scale=scale).fit(X, O, ridge=ridge)
    rel = np.linalg.norm(os_elm.beta - batch.beta) / np.linalg.norm(batch.beta)
    assert rel < 1e-8
    assert os_elm.n_seen == len(X)
    # and the fit is a real one, not a trivial β
    assert np.sqrt(np.mean((batch.predict(X) - O) ** 2)) < 0.05


def test_qr_recursion_equals_batch_at_the_papers_150_nodes_without_ridge():
    """The square-root information form meets 1e-8 where eq. (11)'s covariance form drifts."""
    X, O = _data()
    kw = dict(weight_scale=4.0, bias_scale=4.0)
    batch = ELM(3, 3, 150, np.random.default_rng(1), **kw).fit(X, O)
    rel = {}
    for recursion in ("covariance", "qr"):
        os_elm = _chunked(OSELM(3, 3, 150, np.random.default_rng(1), recursion=recursion, **kw), X, O, [37, 1, 80, 5])
        rel[recursion] = np.linalg.norm(os_elm.beta - batch.beta) / np.linalg.norm(batch.beta)
    assert rel["qr"] < 1e-8, rel
    assert rel["covariance"] > 100 * rel["qr"], rel  # eq. (11)'s round-off grows with cond(HᵀH)


def test_partial_fit_buffers_until_n0_reaches_hidden_nodes():
    X, O = _data(300)
    elm = OSELM(3, 3, 50, np.random.default_rng(0), ridge=1e-6)
    elm.partial_fit(X[:30], O[:30])
    assert not elm.initialized and elm.n_pending == 30
    elm.partial_fit(X[30:60], O[30:60])
    assert elm.initialized and elm.n_pending == 0 and elm.n_chunks == 1


def test_initialisation_needs_n0_at_least_hidden_nodes():
    X, O = _data(40)
    with pytest.raises(ImpctlError, match=r"N0 >= Ñ = 50 samples.*got 40"):
        OSELM(3, 3, 50, np.random.default_rng(0)).initialize(X, O)


def test_rank_deficient_initial_chunk_is_rejected_without_ridge():
    X, O = _data(10)
    X0, O0 = np.repeat(X, 10, axis=0), np.repeat(O, 10, axis=0)   # 100 rows, rank <= 10
    with pytest.raises(ImpctlError, match=r"rank\(H0\) = Ñ = 50"):
        OSELM(3, 3, 50, np.random.default_rng(0)).initialize(X0, O0)
    OSELM(3, 3, 50, np.random.default_rng(0), ridge=1e-3).initialize(X0, O0)  # regularised: fine


def test_update_before_initialise_and_shape_errors():
    elm = OSELM(3, 2, 10, np.random.default_rng(0))
    with pytest.raises(ImpctlError, match="before initialisation"):
        elm.update(np.zeros((5, 3)), np.zeros((5, 2)))
    with pytest.raises(ImpctlError, match=r"expected shape \(N, 3\), got \(5, 2\)"):
        elm.partial_fit(np.zeros((5, 2)), np.zeros((5, 2)))
    with pytest.raises(ImpctlError, match="5 inputs but 4 targets"):
        elm.partial_fit(np.zeros((5, 3)), np.zeros((4, 2)))
    with pytest.raises(ImpctlError, match="Generator"):
        ELM(3, 2, 10, 0)


def test_random_layer_comes_only_from_the_seed():
    a = ELM(3, 3, 20, np.random.default_rng(7))
    b = ELM(3, 3, 20, np.random.default_rng(7))
    c = ELM(3, 3, 20, np.random.default_rng(8))
    assert np.array_equal(a.input_weights, b.input_weights) and np.array_equal(a.biases, b.biases)
    assert not np.allclose(a.input_weights, c.input_weights)


def test_jacobian_matches_finite_differences_with_normalisation():
    X, O = _data(500)
    elm = ELM(3, 3, 40, np.random.default_rng(2), input_offset=[0.1, -0.2, 0.3], input_scale=[0.5, 2.0, 1.0])
    elm.fit(X, O, ridge=1e-6)
    x = np.array([0.2, -0.4, 0.5])
    h = 1e-6
    fd = np.column_stack([(elm.predict(x + h * e) - elm.predict(x - h * e)) / (2 * h) for e in np.eye(3)])
    np.testing.assert_allclose(elm.jacobian(x), fd, rtol=1e-6, atol=1e-8)


def test_sigmoid_is_finite_for_large_arguments():
    z = np.array([-1e4, -50.0, 0.0, 50.0, 1e4])
    g = sigmoid(z)
    assert np.all(np.isfinite(g))
    np.testing.assert_allclose(g, [0.0, 1 / (1 + np.exp(50.0)), 0.5, 1 / (1 + np.exp(-50.0)), 1.0], atol=1e-15)
