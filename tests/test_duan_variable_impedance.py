"""Duan 3.3 and 4: sliding-window force covariance, stiffness map, damping, α, stability check."""

from __future__ import annotations

import numpy as np
import pytest

from impctl.duan.demonstrations import doll_box_teacher
from impctl.duan.variable_impedance import (
    SlidingForceCovariance,
    alpha_from_damping,
    clamp_stiffness_rate,
    damping_from_stiffness,
    learn_impedance_profile,
    stability_check,
    stiffness_from_covariance,
    stiffness_map,
    stiffness_rate_bound,
    windowed_covariance_direct,
)
from impctl.exceptions import ImpctlError, InvalidGains


def test_incremental_covariance_equals_direct_window_formula():
    rng = np.random.default_rng(0)
    t = np.cumsum(rng.uniform(0.001, 0.004, 1500))          # irregular time stamps
    F = rng.normal(0, 2.0, (1500, 3)) + np.sin(t)[:, None] * [3.0, -1.0, 0.5]
    cov = SlidingForceCovariance(window_s=0.5)
    inc = np.empty((len(t), 3, 3))
    k = 0
    for size in [1, 7, 1, 40, 3] * 1000:                        # chunks of varying size
        if k >= len(t):
            break
        inc[k:k + size] = np.nan
        inc[min(k + size, len(t)) - 1] = cov.push_chunk(t[k:k + size], F[k:k + size])
        k += size
    direct = windowed_covariance_direct(t, F, 0.5)
    done = ~np.isnan(inc[:, 0, 0])
    assert done.sum() > 100
    np.testing.assert_allclose(inc[done], direct[done], atol=1e-10)


def test_covariance_rejects_samples_out_of_order():
    cov = SlidingForceCovariance(1.0)
    cov.push(0.5, [1.0, 0, 0])
    with pytest.raises(ImpctlError, match="chronological order"):
        cov.push(0.4, [1.0, 0, 0])


def test_stiffness_map_eq16_and_eigenvectors():
    np.testing.assert_allclose(stiffness_map([0.0, 0.05, 1.525, 3.0, 10.0]), [150, 150, 475, 800, 800])
    R = np.linalg.qr(np.random.default_rng(1).normal(size=(3, 3)))[0]
    Sigma = R @ np.diag([0.01, 1.525, 7.0]) @ R.T
    K, B = stiffness_from_covariance(Sigma, gamma=2.0)
    np.testing.assert_allclose(K, R @ np.diag([150, 475, 800]) @ R.T, atol=1e-9)
    np.testing.assert_allclose(B @ B, 4.0 * K, rtol=1e-10)                     # B = γ√K, eq. (20)
    np.testing.assert_allclose(damping_from_stiffness(K, 2.0), B, atol=1e-10)
    with pytest.raises(InvalidGains, match="k_min <= k_max"):
        stiffness_map(1.0, k_min=800, k_max=150)


def test_alpha_eq25_is_min_damping_over_max_inertia():
    K = np.array([np.diag([150, 300, 800]), np.diag([600, 700, 800])])
    B = damping_from_stiffness(K, 2.0)
    assert alpha_from_damping(B, [1.0, 2.0, 2.5]) == pytest.approx(2.0 * np.sqrt(150) / 2.5)


@pytest.fixture(scope="module")
def doll_box():
    demo = doll_box_teacher(np.random.default_rng(0))
    return demo, learn_impedance_profile(demo.t, demo.force, inertia=2.5)


def test_doll_box_profile_bounds_peaks_and_negative_gamma(doll_box):
    demo, prof = doll_box
    k = np.linalg.eigvalsh(prof.stiffness)
    assert k.min() >= 150 - 1e-6 and k.max() <= 800 + 1e-6
    assert np.all(prof.report.gamma_max_eig < 0) and prof.report.passed       # Fig. 10
    diag = prof.stiffness[:, [0, 1, 2], [0, 1, 2]]

    def phase(name):
        a, b = demo.phases[name]
        return diag[(demo.t >= a) & (demo.t < b)]

    assert np.allclose(phase("approach"), 150, atol=1.0)                      # compliant at first
    over, box = phase("over_obstacle"), phase("at_box")
    assert over[:, 2].max() > 790 and over[:, :2].max() < 200                 # stiff in z over the obstacle
    assert box[:, 0].max() > 790 and box[:, 1].max() > 790 and box[:, 2].max() < 250   # stiff in x, y at the box
    np.testing.assert_allclose(prof.damping @ prof.damping, 4.0 * prof.stiffness, rtol=1e-8, atol=1e-6)


def test_steep_teacher_is_refused_and_clamp_makes_it_stable():
    demo = doll_box_teacher(np.random.default_rng(0), ramp_s=0.2)
    with pytest.raises(InvalidGains, match=r"refused before execution.*\(23c\)/\(28\).*on_unstable: clamp"):
        learn_impedance_profile(demo.t, demo.force, inertia=2.5)
    accepted = learn_impedance_profile(demo.t, demo.force, inertia=2.5, on_unstable="accept")
    assert accepted.report.n_violations > 0
    clamped = learn_impedance_profile(demo.t, demo.force, inertia=2.5, on_unstable="clamp")
    assert clamped.report.passed and clamped.n_clamped > 0
    k = np.linalg.eigvalsh(clamped.stiffness)
    assert k.min() >= 150 - 1e-6 and k.max() <= 800 + 1e-6


def test_scalar_clamp_follows_eq27_rate_bound():
    dt, alpha, gamma = 0.002, 9.8, 2.0
    t = np.arange(0, 1.0, dt)
    k_target = np.where(t < 0.1, 150.0, 800.0)                                 # a step: far too fast
    K = k_target[:, None, None] * np.eye(3)
    Kc, Bc, n = clamp_stiffness_rate(t, K, alpha, gamma)
    k = Kc[:, 0, 0]
    rising = (k[1:] > k[:-1] + 1e-9) & (k[1:] < 799)
    rate = np.diff(k) / dt
    assert n > 10 and rising.sum() > 10
    # the discrete clamp sits at the continuous bound of eq. (27), within O(Δt)
    np.testing.assert_allclose(rate[rising], stiffness_rate_bound(k[:-1][rising], alpha, gamma), rtol=0.05)
    rep = stability_check(t, Kc, Bc, np.eye(3) * 2.5, alpha)
    assert np.all(rep.gamma_max_eig < 0)
