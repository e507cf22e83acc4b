"""GL-matrix Gaussian RBF networks (Li/Ge eqs. (2)–(5), (16), Remark 1)."""

from __future__ import annotations

import numpy as np
import pytest

from impctl.approximators.rbf import GaussianRBF, GLMatrixRBF, gl_dot, gl_scale
from impctl.exceptions import ImpctlError


def test_gaussian_matches_formula():
    rng = np.random.default_rng(0)
    mu = rng.normal(size=(7, 3))
    s2 = rng.uniform(0.5, 2.0, 7)
    basis = GaussianRBF(mu, s2)
    x = rng.normal(size=3)
    expected = np.array([np.exp(-np.sum((x - mu[l]) ** 2) / s2[l]) for l in range(7)])
    np.testing.assert_allclose(basis(x), expected, rtol=1e-14)
    X = rng.normal(size=(5, 3))
    np.testing.assert_allclose(basis.many(X), np.stack([basis(xx) for xx in X]), rtol=1e-14)


def test_paper_centres_barely_act_on_the_section4_trajectory():
    # Li/Ge section 4: every centre at 0.1, sigma^2 = 1; at q(0) = [-pi/3, 2pi/3] each Gaussian is ~0.005
    basis = GaussianRBF.constant(10, 2, 0.1, 1.0)
    xi = basis(np.array([-np.pi / 3, 2 * np.pi / 3]))
    assert np.allclose(xi, xi[0])
    assert 0.004 < xi[0] < 0.006


def test_along_path_spreads_centres_by_arc_length():
    t = np.linspace(0.0, 1.0, 201)
    path = np.stack([t, 2.0 * t], axis=1)  # straight line, length sqrt(5)
    basis = GaussianRBF.along_path(path, 5, width=1.5)
    np.testing.assert_allclose(basis.centres[0], path[0])
    np.testing.assert_allclose(basis.centres[-1], path[-1])
    steps = np.linalg.norm(np.diff(basis.centres, axis=0), axis=1)
    np.testing.assert_allclose(steps, np.sqrt(5) / 4, rtol=1e-12)
    np.testing.assert_allclose(basis.sigma2, (1.5 * np.sqrt(5) / 4) ** 2)
    # every point of the path sees at least one Gaussian at >= exp(-1/(4*1.5^2))
    assert basis.many(path).max(axis=1).min() >= np.exp(-1 / (4 * 1.5**2)) - 1e-12


def test_gl_operations_equal_entrywise_definitions():
    rng = np.random.default_rng(1)
    A = rng.normal(size=(2, 3, 4))
    B = rng.normal(size=(2, 3, 4))
    C = rng.normal(size=(2, 3))
    dot = gl_dot(A, B)
    for i in range(2):
        for j in range(3):
            assert dot[i, j] == pytest.approx(A[i, j] @ B[i, j], rel=1e-14)
            np.testing.assert_allclose(gl_scale(A, C)[i, j], C[i, j] * A[i, j])
    with pytest.raises(ImpctlError, match="same stored shape"):
        gl_dot(A, B[:, :2])
    with pytest.raises(ImpctlError, match="shape"):
        gl_scale(A, C[:, :2])


def test_ragged_gl_matrix_masks_short_entries():
    rng = np.random.default_rng(2)
    small = GaussianRBF(rng.normal(size=(3, 2)), 1.0)
    big = GaussianRBF(rng.normal(size=(6, 2)), 0.7)
    gl = GLMatrixRBF((2, 2), [[small, big], [big, small]])
    assert gl.weight_shape == (2, 2, 6)
    np.testing.assert_array_equal(gl.node_counts, [[3, 6], [6, 3]])
    x = rng.normal(size=2)
    Xi = gl.activations(x)
    np.testing.assert_array_equal(Xi[0, 0, 3:], 0.0)
    np.testing.assert_allclose(Xi[0, 1], big(x))
    theta = rng.normal(size=gl.weight_shape)
    est = gl.evaluate(theta, x)
    assert est[0, 0] == pytest.approx(theta[0, 0, :3] @ small(x), rel=1e-13)
    assert est[1, 0] == pytest.approx(theta[1, 0] @ big(x), rel=1e-13)


def test_shared_fast_path_equals_general_path():
    rng = np.random.default_rng(3)
    basis = GaussianRBF(rng.normal(size=(5, 4)), 2.0)
    shared = GLMatrixRBF((3, 3), basis)
    general = GLMatrixRBF((3, 3), [[basis] * 3 for _ in range(3)])
    assert general.shared is None
    x = rng.normal(size=4)
    theta = rng.normal(size=shared.weight_shape)
    np.testing.assert_allclose(shared.evaluate(theta, x), gl_dot(theta, general.activations(x)), rtol=1e-13)
    np.testing.assert_allclose(shared.activations_shared(x), basis(x))
    vec = GLMatrixRBF((3,), basis)
    np.testing.assert_allclose(vec.evaluate(theta[0], x), theta[0] @ basis(x))


def test_rbf_network_approximates_a_planar_inertia_entry():
    # a 7x7 grid of Gaussians on [-1.5, 0] x [1, 2.5] rad fits m11(q2) = 0.06 + 0.04 cos q2 of the
    # planar arm (Li/Ge eq. (2): m_ij = theta^T xi + eps with a small eps): RMS eps < 1e-3 kg m^2,
    # against 0.04 kg m^2 of variation of the entry (a constant fit leaves ~1.4e-2)
    g1, g2 = np.meshgrid(np.linspace(-1.5, 0.0, 7), np.linspace(1.0, 2.5, 7))
    basis = GaussianRBF(np.stack([g1.ravel(), g2.ravel()], axis=1), 0.25**2 * 2)
    rng = np.random.default_rng(4)
    Q = np.stack([rng.uniform(-1.5, 0.0, 400), rng.uniform(1.0, 2.5, 400)], axis=1)
    target = 0.06 + 0.04 * np.cos(Q[:, 1])
    theta, *_ = np.linalg.lstsq(basis.many(Q), target, rcond=None)
    Qt = np.stack([rng.uniform(-1.4, -0.1, 200), rng.uniform(1.1, 2.4, 200)], axis=1)
    err = basis.many(Qt) @ theta - (0.06 + 0.04 * np.cos(Qt[:, 1]))
    assert np.sqrt(np.mean(err**2)) < 1e-3
    const = (0.06 + 0.04 * np.cos(Qt[:, 1])) - np.mean(target)
    assert np.sqrt(np.mean(const**2)) > 1e-2


@pytest.mark.parametrize(
    "build, message",
    [
        (lambda: GaussianRBF(np.zeros(3), 1.0), "shape"),
        (lambda: GaussianRBF(np.zeros((2, 2)), 0.0), "sigma2"),
        (lambda: GaussianRBF.along_path(np.zeros((1, 2)), 3), "N >= 2"),
        (lambda: GLMatrixRBF((2, 2), [[GaussianRBF(np.zeros((2, 2)), 1.0)]]), "nested sequence"),
        (
            lambda: GLMatrixRBF(
                (2,), [GaussianRBF(np.zeros((2, 2)), 1.0), GaussianRBF(np.zeros((2, 3)), 1.0)]
            ),
            "same input size",
        ),
    ],
)
def test_bad_input_raises_with_a_message(build, message):
    with pytest.raises(ImpctlError, match=message):
        build()


def test_evaluate_checks_weight_shape():
    gl = GLMatrixRBF((2,), GaussianRBF(np.zeros((3, 2)), 1.0))
    with pytest.raises(ImpctlError, match=r"expected weights of shape \(2, 3\)"):
        gl.evaluate(np.zeros((2, 4)), np.zeros(2))
