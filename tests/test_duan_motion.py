"""Duan 3.2 motion model: OS-ELM DS, the named stabilisation, placement from 12 unseen starts."""

from __future__ import annotations

import numpy as np
import pytest

from impctl.duan.demonstrations import placement_teacher, placement_unseen_starts
from impctl.duan.motion import StabilizedDS, constrain_output_weights, learn_ds, learn_motion_model, rollout


def test_rollout_is_the_euler_rule_of_section_2():
    f = lambda x: -2.0 * x  # noqa: E731
    path = rollout(f, np.array([1.0, -2.0]), 0.01, 3)
    np.testing.assert_allclose(path[-1], np.array([1.0, -2.0]) * 0.98**3)
    assert rollout(f, np.ones((5, 2)), 0.01, 3).shape == (4, 5, 2)


@pytest.fixture(scope="module")
def placement():
    rng = np.random.default_rng(0)
    teacher_rng, motion_rng = rng.spawn(2)
    demos = placement_teacher(teacher_rng)
    model = learn_motion_model([(d.position, d.velocity) for d in demos], motion_rng)
    return demos, model


def test_placement_twelve_unseen_starts_reach_the_target(placement):
    demos, model = placement
    target = np.mean([d.position[-1] for d in demos], axis=0)
    np.testing.assert_allclose(model.target, target)
    starts = placement_unseen_starts(np.random.default_rng(1))
    path = rollout(model.field, starts, 0.002, 5000)                   # 10 s
    final = np.linalg.norm(path[-1] - target, axis=1)
    assert final.mean() <= 1.86e-3                                     # Duan 5.1: 1.8565 mm
    # and the reproductions from the demonstrated starts stay near the demonstrations
    from scipy.spatial import cKDTree

    path_d = rollout(model.field, np.array([d.position[0] for d in demos]), 0.002, 2500)
    dev = [cKDTree(d.position).query(path_d[:, i])[0].max() for i, d in enumerate(demos)]
    assert max(dev) < 0.05


def test_clf_projection_decreases_v_everywhere(placement):
    _, model = placement
    field = model.field
    assert isinstance(field, StabilizedDS)
    X = np.random.default_rng(2).uniform([0.2, -0.5, -0.4], [0.9, 0.5, 0.3], (3000, 3))
    E = X - field.target
    vdot = np.einsum("ni,ni->n", 2 * E @ field.P, field(X))
    V = np.einsum("ni,ni->n", E @ field.P, E)
    assert np.all(vdot <= -field.rate_far * V * 0.999)


def test_constraints_hold_after_the_re_solve():
    rng = np.random.default_rng(4)
    demos = placement_teacher(rng)
    ds = learn_ds([(d.position, d.velocity) for d in demos], rng, input_offset=demos[0].position[0],
                  input_scale=0.3, weight_scale=2.0, bias_scale=2.0, ridge=1e-4)
    target = np.mean([d.position[-1] for d in demos], axis=0)
    pts = rng.uniform([0.3, -0.35, -0.25], [0.75, 0.35, 0.15], (400, 3))
    E = pts - target
    before = np.einsum("ni,ni->n", E, ds(pts)) + 0.05 * np.einsum("ni,ni->n", E, E)
    n = constrain_output_weights(ds, target, pts, rate_per_s=0.05)
    after = np.einsum("ni,ni->n", E, ds(pts)) + 0.05 * np.einsum("ni,ni->n", E, E)
    assert n == int(np.sum(before > 0)) and n > 0
    assert after.max() <= 1e-9
    assert constrain_output_weights(ds, target, pts, rate_per_s=0.05) == 0
