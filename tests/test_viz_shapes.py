"""Pure viewer geometry: stiffness ellipsoids, arrows, tubes, playback frames (no meshcat)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from impctl.exceptions import ImpctlError
from impctl.viz import shapes


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q @ np.diag(np.sign(np.diag(r)))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    return q


# --- stiffness ellipsoid ----------------------------------------------------------------------

def test_diagonal_stiffness_gives_axis_aligned_semi_axes_inverse_to_stiffness():
    # Duan Fig. 14: a low stiffness along x draws a long semi-axis along x
    e = shapes.stiffness_ellipsoid(np.diag([200.0, 1000.0, 500.0]), scale_n=10.0)
    assert e.radii_m == pytest.approx([10.0 / 200, 10.0 / 500, 10.0 / 1000])
    # radii come in ascending-stiffness order: the longest axis is x, then z, then y
    assert abs(e.rotation[:, 0] @ [1, 0, 0]) == pytest.approx(1.0)
    assert abs(e.rotation[:, 1] @ [0, 0, 1]) == pytest.approx(1.0)
    assert abs(e.rotation[:, 2] @ [0, 1, 0]) == pytest.approx(1.0)
    assert np.linalg.det(e.rotation) == pytest.approx(1.0)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1),
       log_k=st.lists(st.floats(1.0, 4.0), min_size=3, max_size=3),
       scale=st.floats(0.5, 100.0))
def test_ellipsoid_shape_matrix_is_scaled_compliance(seed, log_k, scale):
    """R diag(r) Rᵀ = c K⁻¹ for any symmetric positive-definite K (the defining identity)."""
    rng = np.random.default_rng(seed)
    R0 = random_rotation(rng)
    k = 10.0 ** np.array(log_k)
    K = R0 @ np.diag(k) @ R0.T
    e = shapes.stiffness_ellipsoid(K, scale)
    R = e.rotation
    assert R.T @ R == pytest.approx(np.eye(3), abs=1e-9)
    assert np.linalg.det(R) == pytest.approx(1.0)
    assert R @ np.diag(e.radii_m) @ R.T == pytest.approx(scale * np.linalg.inv(K), rel=1e-6, abs=1e-9)
    # each principal direction is an eigenvector: K v = (c / r) v
    for i in range(3):
        assert K @ R[:, i] == pytest.approx(scale / e.radii_m[i] * R[:, i], rel=1e-6, abs=1e-6)


def test_radius_bounds_clip_and_zero_stiffness_needs_a_bound():
    e = shapes.stiffness_ellipsoid(np.diag([0.0, 100.0, 1e6]), 10.0, max_radius_m=0.2, min_radius_m=0.001)
    assert e.radii_m == pytest.approx([0.2, 0.1, 0.001])
    with pytest.raises(ImpctlError, match="unbounded semi-axis; pass max_radius_m"):
        shapes.stiffness_ellipsoid(np.diag([0.0, 100.0, 100.0]), 10.0)


def test_planar_stiffness_gives_a_flat_ellipse_in_the_xy_plane():
    R2 = np.array([[math.cos(0.3), -math.sin(0.3)], [math.sin(0.3), math.cos(0.3)]])
    K = R2 @ np.diag([100.0, 400.0]) @ R2.T
    e = shapes.stiffness_ellipsoid(K, 4.0, min_radius_m=0.002)
    assert e.radii_m == pytest.approx([0.04, 0.01, 0.002])
    assert e.rotation[:, 2] == pytest.approx([0, 0, 1])
    shape = e.rotation[:2, :2] @ np.diag(e.radii_m[:2]) @ e.rotation[:2, :2].T
    assert shape == pytest.approx(4.0 * np.linalg.inv(K))


@pytest.mark.parametrize("K,match", [
    (np.array([[100.0, 5.0, 0], [0, 100, 0], [0, 0, 100]]), "must be symmetric"),
    (np.diag([100.0, -5.0, 100.0]), "positive semi-definite, smallest eigenvalue -5"),
    (np.diag([100.0, np.nan, 100.0]), "must be finite"),
    (np.eye(4), r"expected a \(3, 3\) or \(2, 2\) matrix \(N/m\), got shape \(4, 4\)"),
])
def test_bad_stiffness_matrices_are_rejected(K, match):
    with pytest.raises(ImpctlError, match=match):
        shapes.stiffness_ellipsoid(K, 1.0)


def test_bad_scale_is_rejected():
    with pytest.raises(ImpctlError, match="finite positive force"):
        shapes.stiffness_ellipsoid(np.eye(3), 0.0)


def test_translational_block():
    K6 = np.diag([1.0, 2, 3, 4, 5, 6])
    assert shapes.translational_block(K6) == pytest.approx(np.diag([1.0, 2, 3]))
    assert shapes.translational_block(np.eye(2)).shape == (2, 2)
    with pytest.raises(ImpctlError, match=r"got \(4, 4\)"):
        shapes.translational_block(np.eye(4))


@pytest.mark.parametrize("x,nice", [(1.0, 1.0), (0.021, 0.02), (48.0, 50.0), (7.5, 10.0), (3.0, 2.0),
                                    (0.0014, 0.001), (160.0, 200.0)])
def test_nice_number(x, nice):
    assert shapes.nice_number(x) == pytest.approx(nice)


def test_nice_number_rejects_non_positive():
    for bad in (0.0, -1.0, math.inf):
        with pytest.raises(ImpctlError):
            shapes.nice_number(bad)


def test_ellipsoid_scale_maps_the_median_stiffness_to_the_reference_radius():
    Ks = np.stack([np.diag([1000.0, 1000.0, 500.0])] * 4)
    c = shapes.ellipsoid_scale_n(Ks, 0.01)  # median 1000 N/m -> 10 N
    assert c == pytest.approx(10.0)
    with pytest.raises(ImpctlError, match="every stiffness matrix is zero"):
        shapes.ellipsoid_scale_n(np.zeros((2, 3, 3)), 0.01)


# --- rotations, arrows, planes ---------------------------------------------------------------

@settings(max_examples=60, deadline=None)
@given(a=st.lists(st.floats(-1, 1), min_size=3, max_size=3),
       d=st.lists(st.floats(-1, 1), min_size=3, max_size=3))
def test_rotation_aligning_maps_axis_onto_direction(a, d):
    a, d = np.array(a), np.array(d)
    if np.linalg.norm(a) < 1e-3 or np.linalg.norm(d) < 1e-3:
        return
    R = shapes.rotation_aligning(a, d)
    assert R.T @ R == pytest.approx(np.eye(3), abs=1e-9)
    assert np.linalg.det(R) == pytest.approx(1.0)
    assert R @ (a / np.linalg.norm(a)) == pytest.approx(d / np.linalg.norm(d), abs=1e-9)


def test_rotation_aligning_antiparallel_and_zero():
    R = shapes.rotation_aligning([0, 1, 0], [0, -2, 0])
    assert R @ [0, 1, 0] == pytest.approx([0, -1, 0])
    assert np.linalg.det(R) == pytest.approx(1.0)
    with pytest.raises(ImpctlError, match="two non-zero 3-vectors"):
        shapes.rotation_aligning([0, 0, 0], [1, 0, 0])


def test_force_arrow_length_and_direction():
    arrow = shapes.force_arrow([0, 0, 0], [0.0, 3.0, 4.0], 0.02)
    assert arrow.visible
    assert arrow.length_m == pytest.approx(5.0 * 0.02)
    assert arrow.rotation @ [0, 1, 0] == pytest.approx([0, 0.6, 0.8])  # three.js cylinders lie along +y
    hidden = shapes.force_arrow([0, 0, 0], [0.0, 0.0, 1e-4], 0.02, min_force_n=1e-3)
    assert not hidden.visible and hidden.length_m == 0.0
    with pytest.raises(ImpctlError, match="finite 3-vector"):
        shapes.force_arrow([0, 0, 0], [np.nan, 0, 0], 0.02)


def test_plane_rotation_takes_z_to_the_normal():
    n = np.array([1.0, -1.0, 0.5]) / np.linalg.norm([1.0, -1.0, 0.5])
    assert shapes.plane_rotation(n) @ [0, 0, 1] == pytest.approx(n)


def test_transform_composes_rotation_scale_translation():
    R = shapes.rotation_aligning([1, 0, 0], [0, 1, 0])
    T = shapes.transform(R, [1, 2, 3], [2, 3, 4])
    assert T[:3, :3] @ [1, 0, 0] == pytest.approx([0, 2, 0])
    assert T[:3, 3] == pytest.approx([1, 2, 3])


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_quaternion_matches_scipy(seed):
    R = random_rotation(np.random.default_rng(seed))
    q = shapes.quaternion_xyzw(R)
    ref = Rotation.from_matrix(R).as_quat()  # scipy: [x, y, z, w]
    assert min(np.abs(q - ref).max(), np.abs(q + ref).max()) < 1e-9


# --- paths -----------------------------------------------------------------------------------

def test_tube_around_a_straight_path_has_the_radius_everywhere():
    P = np.column_stack([np.linspace(0, 1, 11), np.zeros(11), np.zeros(11)])
    verts, faces = shapes.tube_mesh(P, 0.01, sides=8)
    assert verts.shape == (11 * 8, 3) and faces.shape == (10 * 8 * 2, 3)
    assert verts.dtype == np.float32 and faces.dtype == np.uint32
    assert np.hypot(verts[:, 1], verts[:, 2]) == pytest.approx(np.full(len(verts), 0.01), rel=1e-5)
    assert faces.min() == 0 and faces.max() == len(verts) - 1


def test_tube_rings_are_centred_on_the_path_and_perpendicular_to_it():
    s = np.linspace(0, 2 * np.pi, 60)
    P = np.column_stack([np.cos(s), np.sin(s), 0.2 * s])  # a helix
    verts, _ = shapes.tube_mesh(P, 0.02, sides=6)
    rings = verts.reshape(60, 6, 3).astype(float)
    assert rings.mean(axis=1) == pytest.approx(P, abs=1e-5)
    assert np.linalg.norm(rings - P[:, None, :], axis=2) == pytest.approx(np.full((60, 6), 0.02), rel=1e-4)
    tangent = np.gradient(P, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1)[:, None]
    radial = rings - P[:, None, :]
    assert np.abs(np.einsum("nsk,nk->ns", radial, tangent)).max() < 2e-3 * 0.02 * 10


def test_tube_needs_two_distinct_points_and_drops_duplicates():
    with pytest.raises(ImpctlError, match="at least two distinct points, got 1"):
        shapes.tube_mesh(np.zeros((5, 3)), 0.01)
    P = np.array([[0, 0, 0], [0, 0, 0], [1, 0, 0], [1, 0, 0], [1, 1, 0]], dtype=float)
    assert len(shapes.dedupe_path(P)) == 3


def test_spaced_indices_keep_lingering_points_from_piling_up():
    P = np.vstack([np.column_stack([np.linspace(0, 0.1, 50), np.zeros(50), np.zeros(50)]),
                   np.tile([0.1, 0.0, 0.0], (50, 1))])
    kept = shapes.spaced_indices(P, np.arange(0, 100, 10), 0.03)
    pts = P[kept]
    assert kept[0] == 0
    # candidates at x = 0, 0.0204, 0.0408, 0.0612, 0.0816 m, then five at rest at 0.1 m
    assert kept.tolist() == [0, 20, 40]  # the five samples at rest (0.018 m from x = 0.0816) add nothing
    d = np.linalg.norm(pts[:, None] - pts[None], axis=2) + np.eye(len(pts))
    assert d.min() >= 0.03


def test_subsample_indices():
    assert shapes.subsample_indices(5, 10).tolist() == [0, 1, 2, 3, 4]
    idx = shapes.subsample_indices(1000, 7)
    assert idx[0] == 0 and idx[-1] == 999 and len(idx) == 7
    with pytest.raises(ImpctlError):
        shapes.subsample_indices(10, 1)


# --- playback and camera ---------------------------------------------------------------------

def test_playback_frames_are_real_time():
    t = np.arange(3000) * 1e-3  # 0 .. 2.999 s at 1 kHz
    times, idx = shapes.playback_frames(t, 30.0)
    assert times[:-1] == pytest.approx(np.arange(len(times) - 1) / 30.0)
    assert times[-1] == pytest.approx(2.999)  # the last sample is the last frame
    assert np.abs(t[idx] - times).max() <= 0.5e-3 + 1e-12
    assert idx[-1] == 2999


def test_playback_frames_errors():
    with pytest.raises(ImpctlError, match="increase strictly"):
        shapes.playback_frames(np.array([0.0, 0.1, 0.1]), 30)
    with pytest.raises(ImpctlError, match="frame rate must be > 0"):
        shapes.playback_frames(np.array([0.0, 0.1]), 0)


def test_camera_pose_fits_the_bounding_sphere():
    pts = np.array([[0, 0, 0], [1, 0.5, 0.2]])
    target, cam = shapes.camera_pose(pts, direction=(1, 1, 1), fov_deg=60.0, margin=1.0)
    radius = 0.5 * np.linalg.norm([1, 0.5, 0.2])
    assert target == pytest.approx([0.5, 0.25, 0.1])
    assert np.linalg.norm(cam - target) * math.sin(math.radians(30)) == pytest.approx(radius)
    assert (cam - target) / np.linalg.norm(cam - target) == pytest.approx(np.ones(3) / math.sqrt(3))


def test_view_direction_planar_from_above_otherwise_low_side_view():
    rng = np.random.default_rng(0)
    planar = np.column_stack([rng.uniform(-0.4, 0.4, (50, 2)), np.full(50, 0.05)])
    d = shapes.view_direction(planar, [1, 0, 0])
    assert d @ [0, 0, 1] == pytest.approx(math.cos(math.radians(25)))
    spatial = rng.uniform(-0.5, 0.5, (50, 3))
    d = shapes.view_direction(spatial, [1, 0, 0], side_deg=40.0, elevation_deg=15.0)
    assert math.degrees(math.asin(d[2])) == pytest.approx(15.0)
    assert math.degrees(math.atan2(d[1], d[0])) == pytest.approx(40.0)


def test_fit_camera_shows_every_point_and_is_tight():
    """#19: the camera fitted to a motion's points sees them all inside the frame (a pinhole
    projection with the vertical field of view and aspect ratio), and one of them touches the
    ``fill`` border (no wasted zoom)."""
    rng = np.random.default_rng(3)
    pts = rng.uniform([-0.2, -0.9, 0.0], [1.1, 0.4, 1.3], size=(400, 3))
    for direction, aspect in (((1.2, 0.9, 0.7), 1.6), ((0.1, -1.0, 0.3), 0.75), ((0.0, 0.14, 0.99), 1.33)):
        target, cam = shapes.fit_camera(pts, direction, fov_deg=75.0, aspect=aspect, fill=0.9)
        d = (cam - target) / np.linalg.norm(cam - target)
        right, up = shapes.camera_basis(d)
        rel = pts - cam
        depth = -(rel @ d)
        assert np.all(depth > 0)
        tv = np.tan(np.radians(37.5))
        u, v = (rel @ right) / (depth * tv * aspect), (rel @ up) / (depth * tv)
        assert np.abs(u).max() <= 0.9 + 1e-9 and np.abs(v).max() <= 0.9 + 1e-9
        assert max(np.abs(u).max(), np.abs(v).max()) == pytest.approx(0.9, abs=1e-6)


def test_surface_patch_is_sized_to_the_path_not_the_view():
    """#19: the drawn contact surface is the tool path's footprint on the plane plus a margin
    (0.25 of the path's in-plane extent + 6 % of the motion box diagonal, within 3-30 cm)."""
    from impctl.viz.viewer import surface_patch

    # a 16 cm circle on the wall x = 0.42 (normal -x), a 1.0 m motion box
    t = np.linspace(0, 2 * np.pi, 200)
    path = np.column_stack([np.full_like(t, 0.425), 0.08 * np.cos(t), 0.6 + 0.08 * np.sin(t)])
    R = shapes.plane_rotation([-1.0, 0.0, 0.0])
    center, dims = surface_patch(path, [0.42, 0.0, 0.0], R, 1.0)
    margin = 0.25 * np.hypot(0.16, 0.16) + 0.06
    assert sorted(dims[:2]) == pytest.approx([0.16 + 2 * margin] * 2, rel=1e-3)
    assert center == pytest.approx([0.42, 0.0, 0.6], abs=1e-3)
    # a point-like path on a floor under a big robot: the margin stops at 30 cm
    _, dims = surface_patch(np.zeros((5, 3)), [0.0, 0.0, 0.0], np.eye(3), 10.0)
    assert dims[:2] == pytest.approx([0.6, 0.6])
