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


DUAN_FINAL_ERROR_M = 1.8565e-3     # Duan 5.1: mean distance of the 12 final points to the target


def _demo_duration(demos):
    return max(d.t[-1] - d.t[0] for d in demos)


def test_placement_twelve_unseen_starts_reach_the_target_within_the_demonstrated_time(placement):
    # The CLF guarantees convergence only asymptotically (at ρ_off = 0.5 1/s in V a start 0.3 m away
    # needs ≈ 20 s to come within 1.86 mm); reaching it by the demonstrations' own duration (≈ 5.4 s)
    # needs a learned field that moves the way the teacher did.
    demos, model = placement
    target = np.mean([d.position[-1] for d in demos], axis=0)
    np.testing.assert_allclose(model.target, target)
    starts = placement_unseen_starts(np.random.default_rng(1))
    dt = 0.002
    T = _demo_duration(demos)
    path = rollout(model.field, starts, dt, int(np.ceil(T / dt)))
    final = np.linalg.norm(path[-1] - target, axis=1)
    assert final.mean() <= DUAN_FINAL_ERROR_M
    # the transient joins the demonstrated motion: by half the demonstrations' duration the 12
    # reproductions run within 5 mm (mean) of a demonstrated sample, as Fig. 6's paths merge
    from scipy.spatial import cKDTree

    tree = cKDTree(np.vstack([d.position for d in demos]))
    half = int(0.5 * T / dt)
    assert tree.query(path[half])[0].mean() < 5e-3


def test_reproduction_from_a_demonstrated_start_follows_the_demonstration_in_time(placement):
    # Fig. 6: "the reproductions have the similar shapes with demonstrations". Checked in time, not
    # only as a path: sample by sample the reproduction from each demonstrated start stays within
    # 10 % of the demonstration's path length (≈ 0.43 m) of the teacher's position at that time.
    demos, model = placement
    for d in demos:
        p = rollout(model.field, d.position[0], d.dt_s, len(d.t) - 1)
        length = np.linalg.norm(np.diff(d.position, axis=0), axis=1).sum()
        dev = np.linalg.norm(p - d.position, axis=1)
        assert dev.max() < 0.1 * length, (dev.max(), length)


@pytest.mark.xfail(
    strict=True,
    reason="does not reproduce (measured): the paper's plain OS-ELM DS (stabilization: none) leaves the "
    "workspace from the 12 unseen starts (mean distance 4.9 m at 1 s, 131 m at 10 s); the 1.86 mm figure "
    "is met only with the CLF addition",
)
def test_unstabilised_ds_reaches_the_target_as_section_5_1_reports():
    rng = np.random.default_rng(0)
    teacher_rng, motion_rng = rng.spawn(2)
    demos = placement_teacher(teacher_rng)
    model = learn_motion_model([(d.position, d.velocity) for d in demos], motion_rng, stabilization="none")
    starts = placement_unseen_starts(np.random.default_rng(1))
    with np.errstate(all="ignore"):
        path = rollout(model.field, starts, 0.002, int(np.ceil(_demo_duration(demos) / 0.002)))
        final = np.linalg.norm(path[-1] - model.target, axis=1)
    assert final.mean() <= DUAN_FINAL_ERROR_M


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
