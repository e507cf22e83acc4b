"""Pure geometry for the viewer: stiffness ellipsoids, arrows, tubes along paths, playback frames.

Nothing here imports meshcat; every function maps numbers to numbers and is unit tested.

Conventions: positions in metres, world frame; rotations are 3×3 proper rotation matrices
(det = +1) whose columns are the body axes expressed in the world frame; 4×4 transforms are
homogeneous [R p; 0 1]. three.js (meshcat) draws cylinders and cones along their +y axis.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..exceptions import ImpctlError


class EllipsoidShape(NamedTuple):
    """A stiffness ellipsoid: semi-axis lengths (m) along the columns of ``rotation``."""

    radii_m: np.ndarray  # (3,)
    rotation: np.ndarray  # (3, 3), columns = principal directions (world axes), det = +1


def translational_block(stiffness: np.ndarray) -> np.ndarray:
    """The translational block of a logged stiffness matrix.

    (6, 6) over [x, y, z, rx, ry, rz] -> its upper-left (3, 3) block (N/m); (3, 3) -> itself;
    (2, 2) (a planar task over x, y) -> itself. Anything else raises :class:`ImpctlError`.
    """
    K = np.asarray(stiffness, dtype=float)
    if K.shape == (6, 6):
        return K[:3, :3]
    if K.shape in ((3, 3), (2, 2)):
        return K
    raise ImpctlError(
        f"stiffness matrix: expected shape (3, 3), (6, 6) or (2, 2) (planar x, y), got {K.shape}"
    )


def _checked_symmetric(K: np.ndarray, label: str) -> np.ndarray:
    if not np.all(np.isfinite(K)):
        raise ImpctlError(f"{label}: values must be finite, got {K.tolist()}")
    scale = max(1.0, float(np.abs(K).max()))
    if not np.allclose(K, K.T, rtol=1e-6, atol=1e-9 * scale):
        raise ImpctlError(f"{label}: matrix must be symmetric, got {K.tolist()}")
    return 0.5 * (K + K.T)


def stiffness_ellipsoid(stiffness: np.ndarray, scale_n: float, *, max_radius_m: float | None = None,
                        min_radius_m: float = 0.0) -> EllipsoidShape:
    """Ellipsoid whose semi-axes are inversely proportional to the stiffness (Duan et al., Fig. 14).

    With K = V diag(k₁, k₂, k₃) Vᵀ (eigen-decomposition of the symmetric 3×3 translational
    stiffness, N/m), the semi-axis along the principal direction vᵢ is rᵢ = c / kᵢ (m), with
    c = ``scale_n`` (N): a low stiffness along x gives a long semi-axis along x. Radii are
    clipped to [min_radius_m, max_radius_m]; a zero stiffness needs ``max_radius_m``.

    A (2, 2) matrix is a planar (x, y) task: the ellipse lies in the x-y plane and its third
    semi-axis (along z) is ``min_radius_m``.

    Returns radii (3,) in the order of ascending stiffness and the rotation (3, 3) whose
    columns are the corresponding unit directions (det = +1).
    Raises :class:`ImpctlError` for a non-symmetric, non-finite or indefinite matrix.
    """
    if not scale_n > 0 or not math.isfinite(scale_n):
        raise ImpctlError(f"ellipsoid scale must be a finite positive force (N), got {scale_n}")
    if min_radius_m < 0 or (max_radius_m is not None and not max_radius_m >= min_radius_m):
        raise ImpctlError(
            "ellipsoid radius bounds: expected 0 <= min_radius_m <= max_radius_m, "
            f"got {min_radius_m}, {max_radius_m}"
        )
    K = np.asarray(stiffness, dtype=float)
    if K.shape not in ((3, 3), (2, 2)):
        raise ImpctlError(
            f"stiffness ellipsoid: expected a (3, 3) or (2, 2) matrix (N/m), got shape {K.shape}")
    K = _checked_symmetric(K, "stiffness ellipsoid")
    eig, vec = np.linalg.eigh(K)
    tol = 1e-9 * max(1.0, float(np.abs(eig).max()))
    if eig.min() < -tol:
        raise ImpctlError(
            "stiffness ellipsoid: the stiffness must be positive semi-definite, "
            f"smallest eigenvalue {eig.min():.6g} N/m"
        )
    eig = np.maximum(eig, 0.0)
    with np.errstate(divide="ignore"):
        radii = np.where(eig > tol, scale_n / np.where(eig > tol, eig, 1.0), np.inf)
    if np.isinf(radii).any() and max_radius_m is None:
        raise ImpctlError(
            "stiffness ellipsoid: a zero stiffness gives an unbounded semi-axis; pass max_radius_m"
        )
    hi = np.inf if max_radius_m is None else max_radius_m
    radii = np.clip(radii, min_radius_m, hi)
    vec = vec.copy()
    if np.linalg.det(vec) < 0:  # a proper rotation (flip one direction; z stays +z when planar)
        vec[:, -1] *= -1.0
    if K.shape == (2, 2):
        rot = np.eye(3)
        rot[:2, :2] = vec
        radii = np.append(radii, min_radius_m)
    else:
        rot = vec
    return EllipsoidShape(radii, rot)


def nice_number(x: float) -> float:
    """The number of the form {1, 2, 5}·10ⁿ nearest to ``x`` (> 0) on a log scale (for stated scales)."""
    if not x > 0 or not math.isfinite(x):
        raise ImpctlError(f"nice_number: expected a finite positive number, got {x}")
    exp = math.floor(math.log10(x))
    best: tuple[float, float] | None = None
    for e in (exp - 1, exp, exp + 1):
        for m in (1.0, 2.0, 5.0):
            cand = m * 10.0 ** e
            err = abs(math.log(cand / x))
            if best is None or err < best[0]:
                best = (err, cand)
    assert best is not None
    return best[1]


def ellipsoid_scale_n(stiffness_matrices, reference_radius_m: float) -> float:
    """Scale c (N) such that the median positive principal stiffness k̃ draws a semi-axis of
    ``reference_radius_m``: c = nice(r_ref · k̃). ``stiffness_matrices``: (n, 3, 3) or (n, 2, 2)."""
    Ks = np.asarray(stiffness_matrices, dtype=float)
    if Ks.ndim != 3 or Ks.shape[1] != Ks.shape[2] or Ks.shape[0] == 0:
        raise ImpctlError(f"ellipsoid scale: expected a stack of square matrices (n, m, m), got {Ks.shape}")
    eig = np.linalg.eigvalsh(0.5 * (Ks + np.swapaxes(Ks, 1, 2))).ravel()
    eig = eig[eig > 1e-9 * max(1.0, np.abs(eig).max())]
    if eig.size == 0:
        raise ImpctlError("ellipsoid scale: every stiffness matrix is zero; nothing to draw")
    return nice_number(reference_radius_m * float(np.median(eig)))


def rotation_aligning(axis: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Rotation R (3, 3) with R·â = d̂ (Rodrigues), the shortest rotation taking unit ``axis`` to
    ``direction``. Antiparallel vectors rotate by π about an axis perpendicular to ``axis``."""
    a = np.asarray(axis, dtype=float)
    d = np.asarray(direction, dtype=float)
    na, nd = np.linalg.norm(a), np.linalg.norm(d)
    if a.shape != (3,) or d.shape != (3,) or not na > 0 or not nd > 0:
        raise ImpctlError(
            f"rotation_aligning: expected two non-zero 3-vectors, got {axis!r} and {direction!r}")
    a, d = a / na, d / nd
    c = float(a @ d)
    v = np.cross(a, d)
    s = float(np.linalg.norm(v))
    if s < 1e-12:
        if c > 0:
            return np.eye(3)
        # π about any axis perpendicular to a
        perp = np.cross(a, np.eye(3)[int(np.argmin(np.abs(a)))])
        perp /= np.linalg.norm(perp)
        return 2.0 * np.outer(perp, perp) - np.eye(3)
    k = v / s
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + s * kx + (1.0 - c) * (kx @ kx)


def transform(rotation: np.ndarray | None = None, translation=None, scale=None) -> np.ndarray:
    """4×4 homogeneous transform [R·diag(scale) p; 0 1]."""
    T = np.eye(4)
    if rotation is not None:
        T[:3, :3] = rotation
    if scale is not None:
        T[:3, :3] = T[:3, :3] @ np.diag(np.broadcast_to(np.asarray(scale, dtype=float), (3,)))
    if translation is not None:
        T[:3, 3] = translation
    return T


_Y = np.array([0.0, 1.0, 0.0])
_Z = np.array([0.0, 0.0, 1.0])


class ArrowPose(NamedTuple):
    """An arrow from ``origin`` along ``vector``: the rotation taking +y to the vector's
    direction, its drawn length (m), and whether it is drawn at all."""

    rotation: np.ndarray
    length_m: float
    visible: bool


def force_arrow(origin_m, force_n, scale_m_per_n: float, *, min_force_n: float = 1e-6) -> ArrowPose:
    """Arrow for a force: length = |f|·scale (m), pointing along f; hidden below ``min_force_n``."""
    f = np.asarray(force_n, dtype=float)
    if f.shape != (3,) or not np.all(np.isfinite(f)):
        raise ImpctlError(f"force arrow: expected a finite 3-vector (N), got {force_n!r}")
    if not scale_m_per_n > 0:
        raise ImpctlError(f"force arrow: scale must be > 0 m/N, got {scale_m_per_n}")
    mag = float(np.linalg.norm(f))
    if mag < min_force_n:
        return ArrowPose(np.eye(3), 0.0, False)
    return ArrowPose(rotation_aligning(_Y, f), mag * scale_m_per_n, True)


def plane_rotation(normal) -> np.ndarray:
    """Rotation taking +z to the plane's unit normal (for a box whose thin side is along z)."""
    return rotation_aligning(_Z, np.asarray(normal, dtype=float))


def dedupe_path(points: np.ndarray, min_step_m: float = 1e-6) -> np.ndarray:
    """Points (n, 3) without consecutive near-duplicates (steps shorter than ``min_step_m``)."""
    P = np.asarray(points, dtype=float)
    if P.ndim != 2 or P.shape[1] != 3:
        raise ImpctlError(f"path: expected points of shape (n, 3), got {P.shape}")
    P = P[np.all(np.isfinite(P), axis=1)]
    if len(P) == 0:
        return P
    keep = [0]
    for i in range(1, len(P)):
        if np.linalg.norm(P[i] - P[keep[-1]]) >= min_step_m:
            keep.append(i)
    return P[keep]


def subsample_indices(n: int, max_count: int) -> np.ndarray:
    """At most ``max_count`` (>= 2) indices spread evenly over range(n), first and last included."""
    if max_count < 2:
        raise ImpctlError(f"subsample: max_count must be >= 2, got {max_count}")
    if n <= max_count:
        return np.arange(max(n, 0))
    return np.unique(np.round(np.linspace(0, n - 1, max_count)).astype(int))


def spaced_indices(positions_m: np.ndarray, candidates, min_distance_m) -> np.ndarray:
    """Greedy thinning: keep candidate i (in order) if its position is at least
    ``min_distance_m`` (a scalar, or one value per candidate) from every kept one; the first
    finite candidate is always kept. For ellipsoids along a path that lingers (pressing a
    wall), this keeps them from piling up on one spot."""
    P = np.asarray(positions_m, dtype=float)
    cand = np.asarray(candidates, dtype=int)
    dmin = np.broadcast_to(np.asarray(min_distance_m, dtype=float), cand.shape)
    kept: list[int] = []
    kept_d: list[float] = []
    for i, d in zip(cand, dmin, strict=True):
        p = P[i]
        if not np.all(np.isfinite(p)):
            continue
        if all(np.linalg.norm(p - P[j]) >= max(d, dj) for j, dj in zip(kept, kept_d, strict=True)):
            kept.append(int(i))
            kept_d.append(float(d))
    return np.array(kept, dtype=int)


def tube_mesh(points: np.ndarray, radius_m: float, sides: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Triangle mesh of a tube of ``radius_m`` around a polyline (visible at any zoom, unlike
    WebGL lines, which are 1 px wide).

    Ring frames are carried along the path by projection (a discrete parallel transport),
    so the tube does not twist. Returns vertices (n·sides, 3) float32 and faces
    ((n−1)·sides·2, 3) uint32. Needs at least two distinct points.
    """
    P = dedupe_path(points, min_step_m=1e-3 * radius_m)
    if len(P) < 2:
        raise ImpctlError(f"tube: need at least two distinct points, got {len(P)}")
    if not radius_m > 0 or sides < 3:
        raise ImpctlError(f"tube: expected radius > 0 m and sides >= 3, got {radius_m}, {sides}")
    n = len(P)
    tang = np.empty_like(P)
    tang[1:-1] = P[2:] - P[:-2]
    tang[0] = P[1] - P[0]
    tang[-1] = P[-1] - P[-2]
    norms = np.linalg.norm(tang, axis=1)
    # a reversal (P[i+1] == P[i-1]) gives a zero central difference: use the forward step
    bad = norms < 1e-12
    if bad.any():
        idx = np.where(bad)[0]
        tang[idx] = P[np.minimum(idx + 1, n - 1)] - P[idx]
        norms = np.linalg.norm(tang, axis=1)
    tang /= norms[:, None]
    t0 = tang[0]
    normal = np.cross(t0, np.eye(3)[int(np.argmin(np.abs(t0)))])
    normal /= np.linalg.norm(normal)
    theta = 2.0 * np.pi * np.arange(sides) / sides
    cos, sin = np.cos(theta), np.sin(theta)
    verts = np.empty((n, sides, 3))
    for i in range(n):
        t = tang[i]
        normal = normal - (normal @ t) * t
        nn = np.linalg.norm(normal)
        if nn < 1e-9:  # tangent turned onto the old normal: restart the frame
            normal = np.cross(t, np.eye(3)[int(np.argmin(np.abs(t)))])
            nn = np.linalg.norm(normal)
        normal = normal / nn
        binormal = np.cross(t, normal)
        verts[i] = P[i] + radius_m * (cos[:, None] * normal + sin[:, None] * binormal)
    rows = np.arange(n - 1)[:, None]
    j = np.arange(sides)[None, :]
    a = rows * sides + j
    b = rows * sides + (j + 1) % sides
    c = a + sides
    d = b + sides
    faces = np.concatenate([np.stack([a, c, b], -1).reshape(-1, 3), np.stack([b, c, d], -1).reshape(-1, 3)])
    return verts.reshape(-1, 3).astype(np.float32), faces.astype(np.uint32)


def playback_frames(t_s: np.ndarray, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """Frames for real-time playback at ``fps``: frame k is shown at k/fps seconds and shows
    the recorded sample nearest to t₀ + k/fps. Returns (frame_times_s, sample_indices);
    the last frame is the last sample when the recording does not end on a frame."""
    t = np.asarray(t_s, dtype=float)
    if t.ndim != 1 or len(t) == 0:
        raise ImpctlError(f"playback: expected a non-empty 1-D time array, got shape {t.shape}")
    if not fps > 0:
        raise ImpctlError(f"playback: frame rate must be > 0 frames/s, got {fps}")
    if len(t) > 1 and np.any(np.diff(t) <= 0):
        raise ImpctlError("playback: time stamps must increase strictly")
    span = float(t[-1] - t[0])
    count = int(math.floor(span * fps + 1e-9)) + 1
    times = np.arange(count) / fps
    idx = np.searchsorted(t, t[0] + times)
    idx = np.clip(idx, 0, len(t) - 1)
    prev = np.clip(idx - 1, 0, len(t) - 1)
    closer_prev = np.abs(t[prev] - (t[0] + times)) <= np.abs(t[idx] - (t[0] + times))
    idx = np.where(closer_prev, prev, idx)
    if times[-1] < span - 1e-9:
        times = np.append(times, span)
        idx = np.append(idx, len(t) - 1)
    return times, idx


def quaternion_xyzw(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternion [x, y, z, w] (three.js order) of a rotation matrix (Shepperd's method)."""
    R = np.asarray(rotation, dtype=float)
    tr = np.trace(R)
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = [(R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, 0.25 * s]
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q = [0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s, (R[2, 1] - R[1, 2]) / s]
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q = [(R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s, (R[0, 2] - R[2, 0]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q = [(R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s, (R[1, 0] - R[0, 1]) / s]
    quat = np.array(q)
    return quat / np.linalg.norm(quat)


def camera_pose(points_m: np.ndarray, *, direction=(1.2, 0.9, 0.7), fov_deg: float = 75.0,
                margin: float = 1.15) -> tuple[np.ndarray, np.ndarray]:
    """(target, camera position) (m, world) looking at the bounding sphere of ``points_m`` from
    ``direction``, far enough that the sphere fits in the vertical field of view ``fov_deg``."""
    P = np.asarray(points_m, dtype=float).reshape(-1, 3)
    P = P[np.all(np.isfinite(P), axis=1)]
    if len(P) == 0:
        raise ImpctlError("camera: no finite points to frame")
    lo, hi = P.min(axis=0), P.max(axis=0)
    center = 0.5 * (lo + hi)
    radius = max(0.5 * float(np.linalg.norm(hi - lo)), 0.05)
    d = np.asarray(direction, dtype=float)
    d /= np.linalg.norm(d)
    dist = margin * radius / math.sin(math.radians(fov_deg) / 2.0)
    return center, center + dist * d


def view_direction(points_m: np.ndarray, horizontal, *, side_deg: float = 40.0, elevation_deg: float = 15.0,
                   planar_tolerance: float = 0.05, planar_tilt_deg: float = 25.0,
                   plane_normal=None) -> np.ndarray:
    """Unit direction from the target to the camera (world).

    If the points lie near a plane (smallest principal extent below ``planar_tolerance`` of
    the largest), or ``plane_normal`` is given (a planar arm's joint axis), look along the
    plane's normal, on the upper side, tilted by ``planar_tilt_deg`` towards ``horizontal`` (a
    planar arm seen from above). Otherwise look from ``horizontal`` (e.g. from the robot base
    towards the tool) turned ``side_deg`` about z, at ``elevation_deg`` above the horizon (a
    low view shows what lies under a tool).
    """
    P = np.asarray(points_m, dtype=float).reshape(-1, 3)
    P = P[np.all(np.isfinite(P), axis=1)]
    h = np.asarray(horizontal, dtype=float).copy()
    h[2] = 0.0
    h = h / np.linalg.norm(h) if np.linalg.norm(h) > 1e-9 else np.array([1.0, 0.0, 0.0])
    a = math.radians(side_deg)
    side = np.array([math.cos(a) * h[0] - math.sin(a) * h[1], math.sin(a) * h[0] + math.cos(a) * h[1], 0.0])
    n = None
    if plane_normal is not None:
        n = np.asarray(plane_normal, dtype=float).reshape(3)
        n = n / np.linalg.norm(n)
    elif len(P) >= 3:
        _, sv, vt = np.linalg.svd(P - P.mean(axis=0), full_matrices=False)
        if sv[0] > 0 and sv[-1] < planar_tolerance * sv[0]:
            n = vt[-1] / np.linalg.norm(vt[-1])
    if n is not None:
        if n[2] < 0 or (abs(n[2]) < 1e-9 and n @ side < 0):
            n = -n
        tangent = side - (side @ n) * n
        if np.linalg.norm(tangent) < 1e-9:
            tangent = np.cross(n, [0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.cross(n, [1.0, 0.0, 0.0])
        tangent /= np.linalg.norm(tangent)
        t = math.radians(planar_tilt_deg)
        return math.cos(t) * n + math.sin(t) * tangent
    e = math.radians(elevation_deg)
    d = math.cos(e) * side + np.array([0.0, 0.0, math.sin(e)])
    return d / np.linalg.norm(d)


def box_corners(lo, hi) -> np.ndarray:
    """The 8 corners (8, 3) of the axis-aligned box [lo, hi] (m)."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    return np.array([[(lo, hi)[i][0], (lo, hi)[j][1], (lo, hi)[k][2]]
                     for i in (0, 1) for j in (0, 1) for k in (0, 1)])


def camera_basis(direction) -> tuple[np.ndarray, np.ndarray]:
    """(right, up) unit vectors of a camera looking along −``direction`` with world z up (an
    orbit camera's convention); a direction along ±z takes world y as its up."""
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    up_hint = np.array([0.0, 0.0, 1.0]) if abs(d[2]) < 0.999 else np.array([0.0, 1.0, 0.0])
    right = np.cross(up_hint, d)
    right /= np.linalg.norm(right)
    return right, np.cross(d, right)


def fit_camera(points_m, direction, *, fov_deg: float = 75.0, aspect: float = 1.5,
               fill: float = 0.9) -> tuple[np.ndarray, np.ndarray]:
    """(target, camera position) (m, world) of a perspective camera looking along −``direction``
    that shows every point of ``points_m`` (e.g. the corners of a motion's bounding box).

    ``fov_deg`` is the vertical field of view (three.js convention), ``aspect`` the frame's
    width/height; the points fill at most ``fill`` of the frame's half-width and half-height.
    The target is the centre of the points' extent across the view, so the picture is centred.
    A point at depth z towards the camera and offset (x, y) across the view is inside the frame
    when the camera stands at D ≥ z + |x| / (tan(h/2)·fill) and D ≥ z + |y| / (tan(v/2)·fill).
    """
    P = np.asarray(points_m, dtype=float).reshape(-1, 3)
    P = P[np.all(np.isfinite(P), axis=1)]
    if len(P) == 0:
        raise ImpctlError("camera: no finite points to frame")
    if not (0 < fov_deg < 180 and aspect > 0 and 0 < fill <= 1):
        raise ImpctlError(f"camera: expected 0 < fov < 180°, aspect > 0, 0 < fill <= 1; got "
                          f"{fov_deg}, {aspect}, {fill}")
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    right, up = camera_basis(d)
    tan_v = math.tan(math.radians(fov_deg) / 2.0) * fill
    tan_h = tan_v * aspect
    x, y = P @ right, P @ up
    # centre across the view (an orthographic estimate; perspective shifts it a little)
    center = P.mean(axis=0)
    target = center + (0.5 * (x.max() + x.min()) - center @ right) * right \
        + (0.5 * (y.max() + y.min()) - center @ up) * up
    rel = P - target
    z, x, y = rel @ d, rel @ right, rel @ up
    dist = float(np.max(np.maximum(z + np.abs(x) / tan_h, z + np.abs(y) / tan_v)))
    dist = max(dist, float(z.max()) + 0.05, 0.1)
    return target, target + dist * d
