"""Browser viewer of recorded trajectories: a meshcat scene, exported as a self-contained page
or served live on the loopback interface.

The scene: the robot with its URDF visual meshes (through Pinocchio's meshcat visualizer);
per trial, the desired and actual end-effector paths drawn as tubes (WebGL lines are 1 px
wide), stiffness ellipsoids at points along the actual path (semi-axes inversely
proportional to the translational stiffness, Duan et al. Fig. 14; the scale is stated on
the page); the contact surface of the environment; the measured force as an arrow; and a
meshcat animation of the robot, the force arrow and a moving surface, played at real time.
Several trials (e.g. the first, best and last of a learning run) share one scene: the page
has a selector that shows one trial's paths and plays its animation.

How the static page is made: meshcat commands are RECORDED (no server, no sockets) by a
window object handed to ``meshcat.Visualizer``; the page inlines meshcat's viewer
JavaScript (shipped in the meshcat wheel) and the msgpack-encoded commands, so it opens
offline from a file. Large commands (the meshes) are zlib-compressed and inflated in the
browser with the standard ``DecompressionStream`` (Chromium ≥ 80, Firefox ≥ 113,
Safari ≥ 16.4), which cuts the UR10 page from about 13 MB to about 4 MB.

meshcat is imported only inside functions of this module (``import impctl`` never imports it).
"""

from __future__ import annotations

import base64
import html
import ipaddress
import json
import math
import os
import subprocess
import sys
import time
import warnings
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import logged
from ..exceptions import ImpctlError
from ..model import RobotModel
from ..trajectory import Trajectory, atomic_write_text
from . import shapes

# colours (0xRRGGBB). Paths use unlit materials so that their colour on screen is exact.
DESIRED_COLOR = 0x1F77B4  # blue
ACTUAL_COLOR = 0xD62728  # red (Duan Fig. 14 draws the reproduction in red)
FORCE_COLOR = 0x2CA02C  # green
ELLIPSOID_COLOR = 0xFF9F1C  # amber
SURFACE_COLOR = 0x8C9DB5  # grey-blue
BACKGROUND_TOP = [0.98, 0.98, 0.98]
BACKGROUND_BOTTOM = [0.86, 0.87, 0.89]

ROBOT_NODE = "robot"
TRIALS_NODE = "trials"
FORCE_NODE = "force"
STIFFNESS_NODE = "stiffness_at_tool"
SURFACE_NODE = "environment/surface"
_COMPRESS_ABOVE_BYTES = 16_384


@dataclass
class TrialView:
    """One trial in the scene: its node, label, animation command and what was drawn."""

    key: str
    label: str
    node: str
    animation: dict
    duration_s: float
    n_frames: int
    status: str
    n_ellipsoids: int
    max_force_n: float


@dataclass
class ViewerScene:
    """Recorded meshcat commands (lowered dicts, in order) plus the page's legend."""

    commands: list[dict]
    trials: list[TrialView]
    default_trial: str
    fps: float
    ellipsoid_scale_n: float | None
    force_scale_m_per_n: float
    tube_radius_m: float
    camera_target_m: np.ndarray
    camera_position_m: np.ndarray
    notes: list[str] = field(default_factory=list)
    # what the camera frames (m, world; at most ~300 points) and the view direction: the page
    # refits the camera to its window's real aspect ratio (shapes.fit_camera, in JavaScript)
    frame_points_m: np.ndarray = field(default_factory=lambda: np.empty((0, 3)))
    view_direction: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))

    def trial(self, key: str) -> TrialView:
        for tv in self.trials:
            if tv.key == key:
                return tv
        raise ImpctlError(f"no trial {key!r} in the scene; trials: {', '.join(t.key for t in self.trials)}")


class _Lowered:
    """A pre-lowered meshcat command (what ``ViewerWindow.send`` expects: ``.lower()``)."""

    __slots__ = ("data",)

    def __init__(self, data: dict):
        self.data = data

    def lower(self) -> dict:
        return self.data


class _RecordingWindow:
    """Stands in for meshcat's ``ViewerWindow``: records each command's lowered dict."""

    def __init__(self):
        self.commands: list[dict] = []

    def send(self, command) -> None:
        self.commands.append(command.lower())

    def get_image(self):  # pinocchio checks for it
        raise ImpctlError("a recorded scene has no browser to capture an image from")


# --------------------------------------------------------------------------------------------
# scene construction
# --------------------------------------------------------------------------------------------

def _trial_label(key: str) -> str:
    if key == "":
        return "run"
    if key.startswith("trial_") and key[6:].isdigit():
        return f"trial {int(key[6:])}"
    return key


def _node_name(key: str) -> str:
    name = "".join(c if (c.isalnum() or c in "_-") else "_" for c in (key or "run"))
    return f"{TRIALS_NODE}/{name}"


def _tool_stiffness_from_joints(robot: RobotModel, traj: Trajectory, joint_stiffness) -> np.ndarray:
    """(N, 3, 3) translational stiffness at the tool (N/m) of a joint stiffness K_q (N·m/rad):
    (n,) or (n, n) constant, or (N, n, n) per sample (as logged with the role ``joint_stiffness``).

    The compliance maps through the tool Jacobian: C_x = J_v K_q⁻¹ J_vᵀ (m/N), K_x = C_x⁻¹. Along
    a direction the arm cannot move (a planar arm's normal) C_x is 0: a tiny regularisation
    (1e-9 of its trace) makes K_x very stiff there, i.e. a flat ellipsoid in the arm's plane.
    """
    import pinocchio as pin

    Kq = np.asarray(joint_stiffness, dtype=float)
    Kq = np.diag(Kq) if Kq.ndim == 1 else Kq
    per_sample = Kq.ndim == 3
    model, data = robot.model, robot.create_data()
    frame = robot.frame_id(traj.metadata.get("tool_frame") or robot.tool_frame)
    out = np.full((len(traj), 3, 3), np.nan)
    Cq = None if per_sample else np.linalg.inv(Kq)
    for i, q in enumerate(np.asarray(traj.q, dtype=float)):
        if not np.all(np.isfinite(q)) or (per_sample and not np.all(np.isfinite(Kq[i]))):
            continue
        Jv = pin.computeFrameJacobian(model, data, q, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
        C = Jv @ (np.linalg.inv(Kq[i]) if per_sample else Cq) @ Jv.T
        C = 0.5 * (C + C.T) + 1e-9 * max(float(np.trace(C)), 1e-12) * np.eye(3)
        out[i] = np.linalg.inv(C)
    return 0.5 * (out + np.transpose(out, (0, 2, 1)))


def _declared_constant(traj: Trajectory, role: str) -> bool:
    """Whether the controller declared the quantity playing ``role`` constant over a trial."""
    for entry in traj.metadata.get("logged") or ():
        if entry.get("role") == role:
            return bool(entry.get("constant"))
    return False


def _stiffness_series(traj: Trajectory, robot: RobotModel | None = None) -> tuple[np.ndarray | None, str]:
    """(N, 3, 3) or (N, 2, 2) translational stiffness (N/m) the controller declared (role
    ``stiffness``, :mod:`impctl.logged`) — or, for a controller with a joint-space target
    stiffness (role ``joint_stiffness``, N·m/rad, e.g. Li & Ge's G_d), that stiffness seen at the
    tool along the path — and a note on where it came from, or None and why not."""
    found = logged.find(traj, logged.STIFFNESS)
    if found is None and robot is not None:
        joint = logged.find(traj, logged.JOINT_STIFFNESS)
        if joint is not None and np.ndim(joint) == 3 and len(joint) == len(traj):
            what = "constant" if _declared_constant(traj, logged.JOINT_STIFFNESS) else "logged"
            return _tool_stiffness_from_joints(robot, traj, joint), (
                f"ellipsoids: the controller's {what} joint target stiffness K_q seen at the tool, "
                "K = (J K_q⁻¹ Jᵀ)⁻¹ (N/m), along the path")
    if found is None:
        return None, "the controller logged no stiffness (role 'stiffness'): no ellipsoids drawn"
    K = np.asarray(found, dtype=float)
    n = len(traj)
    if K.ndim == 2 and K.shape[1] in (2, 3, 6):  # diagonals
        K = np.stack([np.diag(row) for row in K])
    if K.ndim != 3 or K.shape[0] != n:
        return None, f"the logged stiffness has shape {K.shape}, expected (N, 3, 3), (N, 6, 6) or (N, 2, 2)"
    try:
        K = np.stack([shapes.translational_block(k) for k in K]) if K.shape[1:] == (6, 6) else K
        shapes.translational_block(K[0])
    except ImpctlError as exc:
        return None, f"the logged stiffness: {exc}"
    if _declared_constant(traj, logged.STIFFNESS):
        return K, "ellipsoids: the controller's constant target stiffness K (its parameters), along the path"
    return K, "ellipsoids: the stiffness K(t) the controller logged, along the path (varying)"


WALL_MAX_NORMAL_Z = 0.7
"""A surface whose unit normal has |n_z| below this is a wall (seen from its free side)."""
WALL_SIDE_DEG = 50.0
WALL_ELEVATION_DEG = 20.0
CAMERA_FILL = 0.9
"""The motion's bounding box fills at most this fraction of the frame's half-width and half-height."""


def _local_boxes(visual_model) -> list[np.ndarray | None]:
    """The corners (8, 3) of each visual geometry's bounding box in its own frame (m), or None."""
    out: list[np.ndarray | None] = []
    for g in visual_model.geometryObjects:
        try:
            g.geometry.computeLocalAABB()
            bb = g.geometry.aabb_local
            lo, hi = np.asarray(bb.min_, dtype=float), np.asarray(bb.max_, dtype=float)
            out.append(shapes.box_corners(lo, hi) if np.all(np.isfinite([lo, hi])) else None)
        except (AttributeError, RuntimeError):
            out.append(None)
    return out


def _motion_box(robot: RobotModel, visual_model, trajectories: dict[str, Trajectory], tool_points: np.ndarray,
                max_frames: int = 60) -> np.ndarray:
    """Points (m, world) that bound the motion: the corners of every visual geometry's box at up
    to ``max_frames`` samples of every trajectory, and ``tool_points`` (the recorded paths)."""
    import pinocchio as pin

    boxes = _local_boxes(visual_model)
    mdata, gdata = robot.create_data(), visual_model.createData()
    pts = [np.asarray(tool_points, dtype=float)]
    for traj in trajectories.values():
        q_all = np.asarray(traj.q, dtype=float)
        for i in shapes.subsample_indices(len(q_all), max_frames):
            if not np.all(np.isfinite(q_all[i])):
                continue
            pin.forwardKinematics(robot.model, mdata, q_all[i])
            pin.updateGeometryPlacements(robot.model, mdata, visual_model, gdata)
            for g, corners in enumerate(boxes):
                M = gdata.oMg[g]
                local = corners if corners is not None else np.zeros((1, 3))
                pts.append(local @ np.asarray(M.rotation).T + np.asarray(M.translation))
    P = np.vstack(pts)
    return P[np.all(np.isfinite(P), axis=1)]


def _extreme_points(points: np.ndarray, direction, n_angles: int = 72) -> np.ndarray:
    """The points that can bind a camera fit along ``direction``: for each of ``n_angles``
    directions across the view and each depth slab, the farthest point (≤ ~300 points)."""
    P = np.asarray(points, dtype=float)
    if len(P) <= 300:
        return P
    right, up = shapes.camera_basis(direction)
    d = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    x, y, z = P @ right, P @ up, P @ d
    x, y = x - 0.5 * (x.max() + x.min()), y - 0.5 * (y.max() + y.min())
    keep = set()
    slabs = np.digitize(z, np.linspace(z.min(), z.max(), 4)[1:-1])
    for a in np.linspace(0.0, 2.0 * np.pi, n_angles, endpoint=False):
        score = np.cos(a) * x + np.sin(a) * y
        for s in np.unique(slabs):
            idx = np.where(slabs == s)[0]
            keep.add(int(idx[np.argmax(score[idx])]))
    return P[sorted(keep)]


def surface_patch(tool_points_m, point_m, rotation, box_diag_m: float, *, thickness_m: float = 0.005,
                  band: bool = False) -> tuple[np.ndarray, list[float]]:
    """Centre (on the plane, m) and box dimensions [along R's x, along R's y, thickness] (m) of the
    drawn contact surface: the recorded tool path projected on the plane, with a margin of
    0.25 of the path's in-plane extent plus 6 % of the motion box's diagonal (at least 3 cm,
    at most 30 cm) on every side; the workspace, not a plane filling the frame. ``band``: a
    planar arm's wall across its plane, 2-5 cm wide across the plane."""
    P = np.asarray(tool_points_m, dtype=float)
    R = np.asarray(rotation, dtype=float)
    u, w = R[:, 0], R[:, 1]
    point = np.asarray(point_m, dtype=float)
    a, b = (P - point) @ u, (P - point) @ w
    extent = float(np.hypot(np.ptp(a), np.ptp(b)))
    margin = float(np.clip(0.25 * extent + 0.06 * box_diag_m, 0.03, 0.3))
    a0, a1, b0, b1 = a.min() - margin, a.max() + margin, b.min() - margin, b.max() + margin
    center = point + 0.5 * (a0 + a1) * u + 0.5 * (b0 + b1) * w
    width, height = float(a1 - a0), float(b1 - b0)
    if band:
        height = float(np.clip(0.2 * width, 0.02, 0.05))
        center = point + 0.5 * (a0 + a1) * u + (float(np.mean(b))) * w
    return center, [width, height, thickness_m]


PLANAR_TILT_DEG = 8.0
"""A planar arm is seen along its plane's normal tilted by this much (exactly along it, the
orbit camera's up direction would be degenerate)."""


def _planar_normal(robot: RobotModel, q: np.ndarray) -> np.ndarray | None:
    """The normal of a planar arm's plane (world), or None for a spatial robot.

    Planar: every joint rotates about the same world axis (the angular rows of the tool
    Jacobian are parallel and non-zero), e.g. the 2-link arms of Li & Ge and the ILC example.
    """
    import pinocchio as pin

    if robot.nv < 1:
        return None
    model, data = robot.model, robot.create_data()
    J = pin.computeFrameJacobian(model, data, np.asarray(q, dtype=float), robot.frame_id(robot.tool_frame),
                                 pin.ReferenceFrame.WORLD)
    w = J[3:, :]
    norms = np.linalg.norm(w, axis=0)
    if np.any(norms < 1e-9):
        return None  # a prismatic joint: not a planar revolute arm
    axes = w / norms
    if np.all(np.linalg.norm(np.cross(axes.T, axes[:, 0]), axis=1) < 1e-6):
        return axes[:, 0]
    return None


def _tool_path_from_joints(robot: RobotModel, q: np.ndarray, frame: str) -> np.ndarray:
    import pinocchio as pin

    model, data = robot.model, robot.create_data()
    fid = robot.frame_id(frame)
    out = np.empty((len(q), 3))
    for i, qi in enumerate(q):
        pin.forwardKinematics(model, data, qi)
        out[i] = pin.updateFramePlacement(model, data, fid).translation
    return out


def _desired_path(robot: RobotModel, traj: Trajectory, idx: np.ndarray) -> np.ndarray | None:
    """Desired tool path (m): the controller's own (info "desired_position", e.g. Duan's
    dynamical system) when logged, else the reference (through forward kinematics for a
    joint-space reference)."""
    own = logged.find(traj, logged.DESIRED_TOOL_POSITION)
    if own is not None and np.shape(own) == (len(traj), 3):
        return np.asarray(own, dtype=float)[idx]
    pd = np.asarray(traj.desired_position)
    if pd.ndim != 2 or len(pd) != len(traj):
        return None
    if traj.reference_space == "cartesian":
        if pd.shape[1] == 3:
            return pd[idx]
        if pd.shape[1] == 2:  # planar task: z from the actual path
            return np.column_stack([pd[idx], traj.tool_position[idx, 2]])
        return None
    if pd.shape[1] == robot.nq:
        frame = traj.metadata.get("tool_frame") or robot.tool_frame
        return _tool_path_from_joints(robot, pd[idx], frame)
    return None


def _three(p) -> list[float]:
    """A z-up world point in three.js (y-up) world coordinates."""
    return [float(p[0]), float(p[2]), float(-p[1])]


def _color_material(mg, color: int, *, unlit: bool = False, opacity: float = 1.0):
    cls = mg.MeshBasicMaterial if unlit else mg.MeshPhongMaterial
    kwargs: dict[str, Any] = {"color": color}
    if opacity < 1.0:
        kwargs.update(transparent=True, opacity=opacity)
    return cls(**kwargs)


def _track(name: str, jstype: str, values) -> dict:
    return {"name": "." + name, "type": jstype,
            "keys": [{"time": int(k), "value": [float(x) for x in v]} for k, v in enumerate(values)]}


def _clip(path: str, fps: float, tracks: list[dict]) -> dict:
    return {"path": "/meshcat/" + path, "clip": {"fps": float(fps), "name": "default", "tracks": tracks}}


def build_scene(robot: RobotModel, trajectories: dict[str, Trajectory], *, environment: dict | None = None,
                fps: float = 30.0, n_ellipsoids: int = 10, max_path_points: int = 400,
                labels: dict[str, str] | None = None, aspect: float = 1.6) -> ViewerScene:
    """Record the meshcat scene for ``trajectories`` (keyed like ``"trial_001"``, or ``""``).

    The last key is the trial selected when the page opens. ``labels`` optionally renames
    trials on the page (e.g. ``{"trial_012": "trial 12 (best)"}``). ``environment`` is the
    resolved scenario's ``environment`` section (kind ``free``, ``plane``, ``moving_plane``
    with ``point_m`` and ``normal``). Stiffness ellipsoids come from what the controller declared
    and logged (:mod:`impctl.logged`): a Cartesian ``stiffness`` (constant, from its parameters, or
    varying), or a ``joint_stiffness`` seen at the tool. ``aspect``: the width/height of the frame
    the camera is fitted to (the page's window). Raises :class:`ImpctlError` for an empty or
    inconsistent input.
    """
    import pinocchio as pin

    with warnings.catch_warnings():  # meshcat's server module imports a deprecated pyzmq ioloop
        warnings.simplefilter("ignore", DeprecationWarning)
        import meshcat
        import meshcat.geometry as mg
        from pinocchio.visualize import MeshcatVisualizer

    if not isinstance(trajectories, dict) or not trajectories:
        raise ImpctlError("viewer: expected a non-empty dict of trajectories keyed by trial name")
    for key, traj in trajectories.items():
        if not isinstance(traj, Trajectory):
            raise ImpctlError(
                f"viewer: trajectories[{key!r}] is a {type(traj).__name__}, expected a Trajectory")
        if len(traj) == 0:
            raise ImpctlError(f"viewer: trajectory {key!r} has no samples")
        if traj.q.shape[1:] != (robot.nq,):
            raise ImpctlError(
                f"viewer: trajectory {key!r} has q of shape {traj.q.shape}, "
                f"robot {robot.name!r} has nq = {robot.nq}"
            )
    if not fps > 0:
        raise ImpctlError(f"viewer: fps must be > 0 frames/s, got {fps}")
    if n_ellipsoids < 0:
        raise ImpctlError(f"viewer: n_ellipsoids must be >= 0, got {n_ellipsoids}")
    labels = labels or {}
    env = dict(environment or {"kind": "free"})
    kind = env.get("kind", "free")
    drawable = ("free", "plane", "moving_plane", "force_pulses", "varying_plane")
    if kind not in drawable:
        raise ImpctlError(f"viewer: environment kind {kind!r} not drawable; accepted: {', '.join(drawable)}")

    rec = _RecordingWindow()
    vis = meshcat.Visualizer(window=rec)
    notes: list[str] = []
    if kind == "force_pulses":  # pushes applied at the tool: no surface to draw, the force arrow shows them
        notes.append("external force pulses at the tool (no contact surface); the force arrow shows them")

    # --- robot -------------------------------------------------------------------------------
    part = _robot_part(robot)
    visual_model = part["visual"]
    viz = MeshcatVisualizer(robot.model, None, visual_model)
    viz.initViewer(viewer=vis)
    first_robot_command = len(rec.commands)
    viz.loadViewerModel(rootNodeName=ROBOT_NODE)
    if part["commands"] is None:
        _keep_robot_commands(part, rec.commands[first_robot_command:])
    else:  # the same meshes as recorded before (prepare_robot): reused with their packed form
        rec.commands[first_robot_command:] = part["commands"]
    q_first = np.asarray(next(reversed(trajectories.values())).q[0], dtype=float)
    viz.display(q_first)
    geom_names = [viz.getViewerNodeName(g, pin.GeometryType.VISUAL) for g in visual_model.geometryObjects]
    gdata = visual_model.createData()
    mdata = robot.create_data()

    vis["/Background"].set_property("top_color", BACKGROUND_TOP)
    vis["/Background"].set_property("bottom_color", BACKGROUND_BOTTOM)
    # meshcat's world axes are 1 px lines in red/green/blue across the scene: hidden, so that
    # only the paths carry those colours (the grid stays as the floor)
    vis["/Axes"].set_property("visible", False)

    # --- sizes shared by every trial ------------------------------------------------------------
    all_pos = np.concatenate([np.asarray(t.tool_position, dtype=float) for t in trajectories.values()])
    finite = all_pos[np.all(np.isfinite(all_pos), axis=1)]
    if len(finite) == 0:
        raise ImpctlError("viewer: no finite tool positions in the trajectories")
    pin.forwardKinematics(robot.model, mdata, q_first)
    pin.updateGeometryPlacements(robot.model, mdata, visual_model, gdata)
    robot_points = np.array([gdata.oMg[i].translation for i in range(visual_model.ngeoms)]).reshape(-1, 3)
    scene_points = np.vstack([finite, robot_points]) if len(robot_points) else finite
    extent = float(np.linalg.norm(scene_points.max(axis=0) - scene_points.min(axis=0)))
    path_extent = float(np.linalg.norm(finite.max(axis=0) - finite.min(axis=0)))
    # the motion's bounding box: every visual geometry's box over the played frames, and the paths;
    # the camera frames it, the surface is sized from it
    motion_bound = _motion_box(robot, visual_model, trajectories, finite)
    box_lo, box_hi = motion_bound.min(axis=0), motion_bound.max(axis=0)
    box_diag = float(np.linalg.norm(box_hi - box_lo))
    # glyphs (ellipsoids, arrows) follow the path's neighbourhood; tubes follow the framed box, so
    # that a path is a few pixels wide however much robot is around it
    view_radius = max(0.75 * path_extent, min(0.5 * extent, 0.22), 0.05)
    tube_radius = float(np.clip(0.005 * box_diag, 0.0015, 0.01))

    forces = np.concatenate([np.asarray(t.wrench_measured, dtype=float)[:, :3]
                             for t in trajectories.values()])
    fmag = np.linalg.norm(forces, axis=1)
    fmag = fmag[np.isfinite(fmag)]
    max_force = float(fmag.max()) if len(fmag) else 0.0
    arrow_target_m = float(np.clip(0.5 * view_radius, 0.03, 0.3))
    force_scale = shapes.nice_number(arrow_target_m / max_force) if max_force > 1e-6 else 0.001
    min_force_n = max(1e-3, 0.02 * max_force)

    stiff = {k: _stiffness_series(t, robot) for k, t in trajectories.items()}
    stacks = [K for K, _ in stiff.values() if K is not None]
    ell_scale = None
    if stacks and n_ellipsoids:
        ref_radius = max(0.35 * path_extent / max(n_ellipsoids, 1), 0.08 * view_radius)
        ref_radius = float(np.clip(ref_radius, 0.01, 0.1))
        try:
            ell_scale = shapes.ellipsoid_scale_n(np.concatenate(stacks), ref_radius)
        except ImpctlError as exc:
            notes.append(f"no ellipsoids: {exc}")
    for _, why in stiff.values():
        if why and why not in notes:
            notes.append(why)

    # --- environment ---------------------------------------------------------------------------
    plane_normal = _planar_normal(robot, q_first)  # a planar arm's plane, or None
    surface_pose = None
    surface_corners = np.empty((0, 3))
    if kind in ("plane", "moving_plane", "varying_plane"):   # stiffness patches drawn as one plane
        try:
            if env.get("point_m") is not None:
                point = np.asarray(env["point_m"], dtype=float).reshape(3)
            elif env.get("point_resolved_m") is not None:
                point = np.asarray(env["point_resolved_m"], dtype=float).reshape(3)
            else:  # offset from the initial tool position (the scenario's point_offset_m)
                first = next(iter(trajectories.values()))
                point = np.asarray(first.tool_position[0], dtype=float) + np.asarray(
                    env["point_offset_m"], dtype=float).reshape(3)
            normal = np.asarray(env.get("normal", [0, 0, 1]), dtype=float).reshape(3)
        except (KeyError, ValueError, TypeError) as exc:
            raise ImpctlError(
                f"viewer: a {kind} environment needs point_m or point_offset_m (3 numbers, m) and normal "
                f"(3 numbers); got {env!r}"
            ) from exc
        if not np.linalg.norm(normal) > 0:
            raise ImpctlError(f"viewer: environment normal must be non-zero, got {normal.tolist()}")
        normal = normal / np.linalg.norm(normal)
        thickness = 0.005
        R = shapes.plane_rotation(normal)
        band = plane_normal is not None and abs(float(plane_normal @ normal)) < 1e-6
        if band and plane_normal is not None:
            # a planar arm against a wall across its plane: a band along the plane (seen edge-on
            # from the camera, which looks along the arm's plane normal), not a wall filling the view
            u = np.cross(plane_normal, normal)
            R = np.column_stack([u / np.linalg.norm(u), plane_normal, normal])
        center, dims = surface_patch(finite, point, R, box_diag, thickness_m=thickness, band=band)
        vis[SURFACE_NODE].set_object(mg.Box(dims), _color_material(mg, SURFACE_COLOR, opacity=0.55))
        surface_pose = (R, center - 0.5 * thickness * normal, normal)
        half = 0.5 * np.asarray(dims[:2])
        surface_corners = np.array([center + sa * half[0] * R[:, 0] + sb * half[1] * R[:, 1]
                                    for sa in (-1, 1) for sb in (-1, 1)])
        vis[SURFACE_NODE].set_transform(shapes.transform(R, surface_pose[1]))

    # --- force arrow (one, animated per trial) ---------------------------------------------------
    shaft_r = max(tube_radius * 1.2, 0.003)
    head_len = 4.0 * shaft_r
    force_mat = _color_material(mg, FORCE_COLOR, unlit=True)
    vis[FORCE_NODE + "/shaft"].set_object(mg.Cylinder(1.0, shaft_r), force_mat)
    vis[FORCE_NODE + "/head"].set_object(
        mg.Cylinder(head_len, radiusTop=0.0, radiusBottom=2.2 * shaft_r), force_mat)

    if ell_scale is not None:
        vis[STIFFNESS_NODE].set_object(mg.Sphere(1.0), _color_material(mg, ELLIPSOID_COLOR, opacity=0.25))
        vis[STIFFNESS_NODE].set_transform(shapes.transform(scale=1e-4))

    # --- per trial: paths, ellipsoids, animation -------------------------------------------------
    trial_views: list[TrialView] = []
    motion_points = [finite]
    actual_mat = _color_material(mg, ACTUAL_COLOR, unlit=True)
    desired_mat = _color_material(mg, DESIRED_COLOR, unlit=True)
    ell_mat = _color_material(mg, ELLIPSOID_COLOR, opacity=0.35)
    default_key = list(trajectories)[-1]
    for key, traj in trajectories.items():
        node = _node_name(key)
        n = len(traj)
        idx = shapes.subsample_indices(n, max_path_points)
        actual = np.asarray(traj.tool_position, dtype=float)[idx]
        desired = _desired_path(robot, traj, idx)
        for name, pts, mat in (("actual", actual, actual_mat), ("desired", desired, desired_mat)):
            if pts is None:
                notes.append(f"{_trial_label(key)}: no desired Cartesian path to draw")
                continue
            radius = tube_radius if name == "actual" else 0.8 * tube_radius
            try:
                verts, faces = shapes.tube_mesh(pts, radius)
                vis[f"{node}/{name}_path"].set_object(mg.TriangularMeshGeometry(verts, faces), mat)
            except ImpctlError:  # a path that does not move: a dot
                vis[f"{node}/{name}_path"].set_object(mg.Sphere(2.0 * radius), mat)
                vis[f"{node}/{name}_path"].set_transform(shapes.transform(translation=pts[0]))
        K, _ = stiff[key]
        drawn = 0
        ell_radii = None  # per playback frame, for the animated ellipsoid at the tool
        if K is not None and ell_scale is not None and n_ellipsoids:
            max_r = 4.0 * ell_scale / max(float(np.median(np.linalg.eigvalsh(K[0]))), 1e-9)
            max_r = float(np.clip(max_r, 0.02, 0.25))

            def ellipsoid(i, K=K, max_r=max_r):
                return shapes.stiffness_ellipsoid(K[i], ell_scale, max_radius_m=max_r, min_radius_m=0.002)

            cand = shapes.subsample_indices(n, max(4 * n_ellipsoids, 2))
            shapes_at: dict[int, shapes.EllipsoidShape] = {}
            for i in cand:
                if np.all(np.isfinite(K[i])):
                    try:
                        shapes_at[int(i)] = ellipsoid(i)
                    except ImpctlError as exc:
                        notes.append(
                            f"{_trial_label(key)}: ellipsoid at t = {traj.t[i]:.3f} s skipped: {exc}")
            cand = np.array(sorted(shapes_at), dtype=int)
            if len(cand):
                # evenly in time, then thinned so that neighbours barely overlap (1.5 semi-axes apart)
                even = cand[shapes.subsample_indices(len(cand), max(n_ellipsoids, 2))][:n_ellipsoids]
                spaced = shapes.spaced_indices(traj.tool_position, even,
                                               [1.5 * float(shapes_at[int(i)].radii_m.max()) for i in even])
                for i in spaced:
                    e = shapes_at[int(i)]
                    path = f"{node}/ellipsoids/e{drawn:02d}"
                    vis[path].set_object(mg.Sphere(1.0), ell_mat)
                    vis[path].set_transform(shapes.transform(e.rotation, traj.tool_position[i], e.radii_m))
                    drawn += 1
            ell_radii = []
            for i in shapes.playback_frames(traj.t, fps)[1]:
                try:
                    ell_radii.append(ellipsoid(i) if np.all(np.isfinite(K[i])) else None)
                except ImpctlError:
                    ell_radii.append(None)
        if key != default_key:
            vis[node].set_property("visible", False)

        # animation frames at real time
        times, fidx = shapes.playback_frames(traj.t, fps)
        frames = len(times)
        clips = []
        pos_tracks: dict[str, list] = {name: [] for name in geom_names}
        quat_tracks: dict[str, list] = {name: [] for name in geom_names}
        for i in fidx:
            q = traj.q[i]
            if not np.all(np.isfinite(q)):
                q = traj.q[max(0, i - 1)] if np.all(np.isfinite(traj.q[max(0, i - 1)])) else q_first
            pin.forwardKinematics(robot.model, mdata, q)
            pin.updateGeometryPlacements(robot.model, mdata, visual_model, gdata)
            motion_points.append(np.array([gdata.oMg[g].translation for g in range(len(geom_names))]))
            for g, name in enumerate(geom_names):
                M = gdata.oMg[g]
                pos_tracks[name].append(np.array(M.translation))  # a copy: .translation is a view
                quat_tracks[name].append(shapes.quaternion_xyzw(M.rotation))
        for name in geom_names:
            clips.append(_clip(name, fps, [_track("position", "vector3", pos_tracks[name]),
                                           _track("quaternion", "quaternion", quat_tracks[name])]))
        # keyframe times are frame numbers; a frame added at the end of a recording that does not
        # end on a frame gets its true time (fractional frame number)
        # the arrow pushes on the tool: its tip is at the contact point, its tail |f|·scale back
        # along the force (inside the environment, which is drawn translucent)
        group_pos, group_quat, group_scale = [], [], []
        shaft_pos, shaft_scale, head_pos, head_scale = [], [], [], []
        wm = np.asarray(traj.wrench_measured, dtype=float)
        for i in fidx:
            f = wm[i, :3] if np.all(np.isfinite(wm[i, :3])) else np.zeros(3)
            arrow = shapes.force_arrow(np.zeros(3), f, force_scale, min_force_n=min_force_n)
            p = traj.tool_position[i] if np.all(np.isfinite(traj.tool_position[i])) else finite[-1]
            L = max(arrow.length_m, 1e-4)  # total length, head included
            h = min(head_len, L)
            shaft = max(L - h, 1e-5)
            group_pos.append(p)
            group_quat.append(shapes.quaternion_xyzw(arrow.rotation))
            group_scale.append([1.0, 1.0, 1.0] if arrow.visible else [1e-4, 1e-4, 1e-4])
            shaft_pos.append([0.0, -h - 0.5 * shaft, 0.0])
            shaft_scale.append([1.0, shaft, 1.0])
            head_pos.append([0.0, -0.5 * h, 0.0])
            head_scale.append([h / head_len, h / head_len, h / head_len])
        clips.append(_clip(FORCE_NODE, fps, [_track("position", "vector3", group_pos),
                                             _track("quaternion", "quaternion", group_quat),
                                             _track("scale", "vector3", group_scale)]))
        clips.append(_clip(FORCE_NODE + "/shaft", fps, [_track("position", "vector3", shaft_pos),
                                                        _track("scale", "vector3", shaft_scale)]))
        clips.append(_clip(FORCE_NODE + "/head", fps, [_track("position", "vector3", head_pos),
                                                       _track("scale", "vector3", head_scale)]))
        if ell_radii is not None:
            frames_ok = [e for e in ell_radii if e is not None]
            fallback = frames_ok[0] if frames_ok else shapes.EllipsoidShape(np.full(3, 1e-4), np.eye(3))
            es = [e if e is not None else fallback for e in ell_radii]
            clips.append(_clip(STIFFNESS_NODE, fps, [
                _track("position", "vector3", group_pos),
                _track("quaternion", "quaternion", [shapes.quaternion_xyzw(e.rotation) for e in es]),
                _track("scale", "vector3", [e.radii_m for e in es])]))
        elif ell_scale is not None:  # this trial logged no stiffness: hide the tool's ellipsoid
            clips.append(_clip(STIFFNESS_NODE, fps, [_track("scale", "vector3", [[1e-4] * 3] * frames)]))
        if surface_pose is not None and kind == "moving_plane" and traj.env_state.ndim == 2 \
                and traj.env_state.shape[1] >= 1:
            R, base, normal = surface_pose
            s = np.nan_to_num(np.asarray(traj.env_state[fidx, 0], dtype=float))
            clips.append(_clip(SURFACE_NODE, fps, [
                _track("position", "vector3", [base - si * normal for si in s]),
                _track("quaternion", "quaternion", [shapes.quaternion_xyzw(R)] * frames)]))
        for clip in clips:
            for track in clip["clip"]["tracks"]:
                for k, tk in enumerate(track["keys"]):
                    tk["time"] = float(times[k] * fps)
        animation = {"type": "set_animation", "path": "", "animations": clips,
                     "options": {"play": True, "repetitions": math.inf}}
        fm = np.linalg.norm(wm[:, :3], axis=1)
        label = labels.get(key, _trial_label(key)) + ("" if traj.status == "ok" else f" ({traj.status})")
        trial_views.append(TrialView(
            key=key, label=label,
            node=node, animation=animation, duration_s=float(times[-1]), n_frames=frames, status=traj.status,
            n_ellipsoids=drawn, max_force_n=float(np.nanmax(fm)) if np.isfinite(fm).any() else 0.0,
        ))

    # --- camera: the meshcat rig is rotated (three.js is y-up); the orbit target is the rig origin
    all_motion = np.vstack(motion_points)
    path_center = 0.5 * (finite.min(axis=0) + finite.max(axis=0))
    base = robot_points[0] if len(robot_points) else np.zeros(3)
    if plane_normal is not None:  # a planar arm: seen along its plane's normal (a slight tilt for depth)
        direction = shapes.view_direction(all_motion, path_center - base, plane_normal=plane_normal,
                                          planar_tilt_deg=PLANAR_TILT_DEG)
    elif surface_pose is not None and abs(float(surface_pose[2][2])) < WALL_MAX_NORMAL_Z:
        # a wall: seen from its free side (where its normal points), obliquely, so that the robot
        # stands in front of it and the path on it shows (not from behind the wall)
        direction = shapes.view_direction(all_motion, surface_pose[2], side_deg=WALL_SIDE_DEG,
                                          elevation_deg=WALL_ELEVATION_DEG)
    else:
        direction = shapes.view_direction(all_motion, path_center - base)
    # frame the motion (the corners of the robot's geometry boxes over the played frames, and the paths)
    framed = np.vstack([motion_bound, surface_corners])
    target, cam = shapes.fit_camera(framed, direction, aspect=aspect, fill=CAMERA_FILL)
    # three.js is y-up: meshcat's scene is rotated by −90° about x and its camera rig by +90°, so
    # the camera's local coordinates are three.js world coordinates (x, z, −y) of a z-up point.
    # The orbit target (three.js world) is set by the page's script: meshcat 0.3 has no command.
    vis["/Cameras/default/rotated/<object>"].set_property("position", _three(cam))

    return ViewerScene(
        commands=rec.commands, trials=trial_views, default_trial=default_key, fps=float(fps),
        ellipsoid_scale_n=ell_scale, force_scale_m_per_n=force_scale, tube_radius_m=tube_radius,
        camera_target_m=target, camera_position_m=cam, notes=notes,
        frame_points_m=_extreme_points(framed, direction), view_direction=direction,
    )


# --------------------------------------------------------------------------------------------
# static page
# --------------------------------------------------------------------------------------------

def _pack(cmd: dict, compress: bool) -> dict:
    packed = _ROBOT_PART.get("packed")
    if packed is not None and (id(cmd), compress) in packed:
        return packed[(id(cmd), compress)]  # a robot mesh, packed before
    import umsgpack

    data = umsgpack.packb(cmd)
    if compress and len(data) > _COMPRESS_ABOVE_BYTES:
        out = {"z": 1, "d": base64.b64encode(zlib.compress(data, 6)).decode("ascii")}
    else:
        out = {"z": 0, "d": base64.b64encode(data).decode("ascii")}
    if packed is not None and id(cmd) in _ROBOT_PART["ids"]:
        packed[(id(cmd), compress)] = out
    return out


# The robot's part of a scene does not depend on the trials: its visual geometry (the meshes
# loaded from the URDF's files: 0.5 s for the UR10) and the meshcat objects of its meshes with
# their packed form on the page (zlib: 0.85 s for the UR10). It is kept for the last robot drawn,
# so that a learning run's output worker prepares it while the trials run (prepare_robot) and the
# page written at the end reuses it.
_ROBOT_PART: dict = {}


def _robot_part(robot: RobotModel) -> dict:
    if _ROBOT_PART.get("robot") is not robot:
        _, visual = robot.geometry_models()
        _ROBOT_PART.clear()
        _ROBOT_PART.update(robot=robot, visual=visual, commands=None, ids=set(), packed={})
    return _ROBOT_PART


def _keep_robot_commands(part: dict, commands: list[dict]) -> None:
    part["commands"] = list(commands)
    part["ids"] = {id(c) for c in commands}


def prepare_robot(robot: RobotModel, *, compress: bool = True) -> None:
    """Load, convert and pack ``robot``'s meshes for the next viewer pages of this robot (what
    :func:`build_scene` and :func:`scene_html` would do first, without the trials)."""
    import meshcat
    from pinocchio.visualize import MeshcatVisualizer

    part = _robot_part(robot)
    if part["commands"] is None:
        rec = _RecordingWindow()
        viz = MeshcatVisualizer(robot.model, None, part["visual"])
        viz.initViewer(viewer=meshcat.Visualizer(window=rec))
        viz.loadViewerModel(rootNodeName=ROBOT_NODE)
        _keep_robot_commands(part, rec.commands)
    for cmd in part["commands"]:
        _pack(cmd, compress)


def _hex(color: int) -> str:
    return f"#{color:06x}"


def _legend(scene: ViewerScene) -> list[tuple[str, str]]:
    items = [(_hex(DESIRED_COLOR), "desired end-effector path"),
             (_hex(ACTUAL_COLOR), "actual end-effector path"),
             (_hex(FORCE_COLOR), f"measured force (environment on robot, tip at the tool): 1 cm of arrow = "
                                 f"{0.01 / scene.force_scale_m_per_n:.4g} N")]
    if scene.ellipsoid_scale_n is not None:
        c = scene.ellipsoid_scale_n
        items.append((_hex(ELLIPSOID_COLOR),
                      f"stiffness ellipsoids (translational K): semi-axis r = c / k with c = {c:.4g} N, "
                      f"so r = 1 cm at k = {c / 0.01:.4g} N/m (low stiffness = long axis)"))
    if any(cmd.get("path", "").endswith(SURFACE_NODE) for cmd in scene.commands):
        items.append((_hex(SURFACE_COLOR), "contact surface (rest position)"))
    return items


_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
  /* the 3-D view above, the legend below it (never over the scene, so nothing in it is hidden) */
  html, body {{ height: 100%; }}
  body {{ margin: 0; font-family: sans-serif; display: flex; flex-direction: column; }}
  #meshcat-pane {{ flex: 1 1 auto; min-height: 0; width: 100vw; overflow: hidden; position: relative; }}
  #impctl-panel {{ flex: 0 0 auto; padding: 4px 10px 5px 10px; background: #fff;
    border-top: 1px solid #c8c8c8; font-size: 11px; color: #222; }}
  #impctl-panel h1 {{ font-size: 13px; margin: 0 0 2px 0; display: inline-block; margin-right: 1em; }}
  #impctl-panel .sw {{ display: inline-block; width: 10px; height: 10px; margin-right: 5px;
    border: 1px solid #444; vertical-align: middle; }}
  #impctl-panel ul {{ margin: 2px 0; padding-left: 0; list-style: none; columns: 2; column-gap: 2em; }}
  #impctl-panel li {{ break-inside: avoid; }}
  #impctl-panel .note {{ color: #7a4b00; }}
  #impctl-panel .err {{ color: #b00; font-weight: bold; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="impctl-panel">
  <h1>{title}</h1>
  <div>{selector}</div>
  <ul>{legend}</ul>
  <div>Playback at real time ({fps:g} frames/s); play, pause and scrub in
    Open Controls &rarr; Animations.</div>
  {notes}
  <div id="impctl-status">loading&hellip;</div>
</div>
<script>
{mainjs}
</script>
<script>
"use strict";
const IMPCTL_DATA = {data};
const IMPCTL_COMMANDS = {commands};
window.impctl = {{ ready: false, error: null, data: IMPCTL_DATA, trial: null }};
function impctlFail(msg) {{
  window.impctl.error = String(msg);
  document.body.dataset.impctlError = String(msg);
  const s = document.getElementById("impctl-status");
  s.className = "err"; s.textContent = "Error: " + msg;
}}
window.addEventListener("error", (e) => impctlFail(e.message));
function impctlBytes(b64) {{
  const bin = atob(b64); const out = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
  return out;
}}
async function impctlDecode(c) {{
  let bytes = impctlBytes(c.d);
  if (c.z) {{
    if (typeof DecompressionStream === "undefined")
      throw new Error("this browser lacks DecompressionStream " +
                      "(needs Chromium 80+, Firefox 113+, Safari 16.4+)");
    const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("deflate"));
    bytes = new Uint8Array(await new Response(stream).arrayBuffer());
  }}
  return bytes;
}}
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
// meshcat sizes its canvas to the window's height (on load, resize and a new camera); here the
// legend sits below the 3-D pane, so every default size is the pane's own
(function () {{
  const base = viewer.set_3d_pane_size.bind(viewer);
  const pane = document.getElementById("meshcat-pane");
  viewer.set_3d_pane_size = (w, h) => base(w === undefined ? pane.offsetWidth : w,
                                           h === undefined ? pane.offsetHeight : h);
  viewer.set_3d_pane_size();
}})();
function impctlSelect(key) {{
  for (const t of IMPCTL_DATA.trials) {{
    viewer.handle_command({{type: "set_property", path: "/meshcat/" + t.node, property: "visible",
                            value: t.key === key}});
  }}
  const t = IMPCTL_DATA.trials.find((x) => x.key === key);
  viewer.handle_command_bytearray(IMPCTL_ANIMATIONS[key]);
  window.impctl.trial = key;
  const sel = document.getElementById("impctl-trial");
  if (sel) sel.value = key;
  document.getElementById("impctl-status").textContent =
    t.label + ": " + t.duration_s.toFixed(2) + " s, max |f| = " + t.max_force_n.toFixed(3) + " N, " +
    t.n_ellipsoids + " ellipsoids";
}}
window.impctl.select = impctlSelect;
// the camera frames the motion for this window's aspect ratio (impctl.viz.shapes.fit_camera):
// three.js coordinates (y up), looking along -d; a point at depth z, offset (x, y) across the view
// is inside the frame when the distance D >= z + |x| / tan(h/2) and D >= z + |y| / tan(v/2)
function impctlFitCamera() {{
  const f = IMPCTL_DATA.camera_fit;
  if (!f || !f.points_three.length) return;
  const V = viewer.camera.position.constructor;
  const el = viewer.renderer.domElement;
  const aspect = el.clientWidth / Math.max(el.clientHeight, 1);
  const d = new V(f.direction_three[0], f.direction_three[1], f.direction_three[2]).normalize();
  const hint = Math.abs(d.y) < 0.999 ? new V(0, 1, 0) : new V(0, 0, -1);
  const right = new V().crossVectors(hint, d).normalize();
  const up = new V().crossVectors(d, right);
  const pts = f.points_three.map((p) => new V(p[0], p[1], p[2]));
  const tv = Math.tan(viewer.camera.fov * Math.PI / 360) * f.fill, th = tv * aspect;
  let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
  const c = new V();
  for (const p of pts) {{
    const x = p.dot(right), y = p.dot(up);
    x0 = Math.min(x0, x); x1 = Math.max(x1, x); y0 = Math.min(y0, y); y1 = Math.max(y1, y);
    c.add(p);
  }}
  c.multiplyScalar(1 / pts.length);
  const target = c.clone().addScaledVector(right, 0.5 * (x0 + x1) - c.dot(right))
                          .addScaledVector(up, 0.5 * (y0 + y1) - c.dot(up));
  let dist = 0.1;
  for (const p of pts) {{
    const r = p.clone().sub(target);
    const z = r.dot(d);
    dist = Math.max(dist, z + Math.abs(r.dot(right)) / th, z + Math.abs(r.dot(up)) / tv, z + 0.05);
  }}
  viewer.controls.target.copy(target);
  viewer.camera.position.copy(target.clone().addScaledVector(d, dist));
  window.impctl.camera_fit = {{aspect: aspect, distance_m: dist}};
}}
const IMPCTL_ANIMATIONS = {{}};
(async function () {{
  try {{
    // inflate everything concurrently, then apply the commands in order without yielding
    const keys = Object.keys(IMPCTL_COMMANDS.animations);
    const [scene, anims] = await Promise.all([
      Promise.all(IMPCTL_COMMANDS.scene.map(impctlDecode)),
      Promise.all(keys.map((k) => impctlDecode(IMPCTL_COMMANDS.animations[k])))]);
    keys.forEach((k, i) => {{ IMPCTL_ANIMATIONS[k] = anims[i]; }});
    const t0 = performance.now();
    for (const bytes of scene) viewer.handle_command_bytearray(bytes);
    window.impctl.apply_ms = performance.now() - t0;
    const ct = IMPCTL_DATA.camera_target_three;
    viewer.controls.target.set(ct[0], ct[1], ct[2]);
    impctlFitCamera();
    viewer.controls.update();
    impctlSelect(IMPCTL_DATA.default_trial);
    const sel = document.getElementById("impctl-trial");
    if (sel) sel.addEventListener("change", (e) => impctlSelect(e.target.value));
    viewer.set_dirty();
    requestAnimationFrame(() => requestAnimationFrame(() => {{
      window.impctl.ready = true; window.impctl.ready_ms = performance.now();
      document.body.dataset.impctlReady = "1";
    }}));
  }} catch (e) {{ impctlFail(e && e.message ? e.message : e); }}
}})();
</script>
</body>
</html>
"""


def scene_html(scene: ViewerScene, title: str = "", *, compress: bool = True) -> str:
    """The self-contained page (viewer JavaScript and every mesh inlined; no network access)."""
    import meshcat

    js_path = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    try:
        mainjs = js_path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ImpctlError(f"meshcat's viewer JavaScript is missing ({js_path}): reinstall meshcat") from exc
    mainjs = mainjs.replace("</script", "<\\/script")
    title = title or "impctl reproduction"
    esc = html.escape
    trials = [{"key": t.key, "label": t.label, "node": t.node, "duration_s": t.duration_s,
               "n_frames": t.n_frames, "status": t.status, "n_ellipsoids": t.n_ellipsoids,
               "max_force_n": t.max_force_n} for t in scene.trials]
    data = {
        "trials": trials, "default_trial": scene.default_trial, "fps": scene.fps,
        "ellipsoid_scale_n": scene.ellipsoid_scale_n, "force_scale_m_per_n": scene.force_scale_m_per_n,
        "colors": {"desired": DESIRED_COLOR, "actual": ACTUAL_COLOR, "force": FORCE_COLOR,
                   "ellipsoid": ELLIPSOID_COLOR, "surface": SURFACE_COLOR},
        "robot_node": "/meshcat/" + ROBOT_NODE,
        "camera_target_m": [float(x) for x in scene.camera_target_m],
        "camera_position_m": [float(x) for x in scene.camera_position_m],
        "camera_target_three": _three(scene.camera_target_m),
        "notes": list(scene.notes),
        "camera_fit": {"points_three": [_three(p) for p in scene.frame_points_m],
                       "direction_three": _three(scene.view_direction), "fill": CAMERA_FILL},
    }
    commands = {"scene": [_pack(c, compress) for c in scene.commands],
                "animations": {t.key: _pack(t.animation, compress) for t in scene.trials}}
    if len(scene.trials) > 1:
        opts = "".join(f'<option value="{esc(t.key, quote=True)}">{esc(t.label)}</option>'
                       for t in scene.trials)
        selector = f'<label>Trial <select id="impctl-trial">{opts}</select></label>'
    else:
        selector = esc(scene.trials[0].label)
    legend = "".join(f'<li><span class="sw" style="background:{c}"></span>{esc(text)}</li>'
                     for c, text in _legend(scene))
    notes = "".join(f'<div class="note">{esc(n)}</div>' for n in scene.notes)

    def js(obj) -> str:
        return json.dumps(obj, separators=(",", ":")).replace("</", "<\\/")

    return _PAGE.format(title=esc(title), selector=selector, legend=legend, fps=scene.fps, notes=notes,
                        mainjs=mainjs, data=js(data), commands=js(commands))


def write_viewer_html(out_path: Path, robot: RobotModel, trajectories: dict[str, Trajectory], *,
                      environment: dict | None = None, title: str = "", labels: dict[str, str] | None = None,
                      fps: float = 30.0, n_ellipsoids: int = 10, compress: bool = True,
                      ) -> Path:
    """Write the self-contained viewer page to ``out_path`` atomically; returns the path.

    trajectories: keyed like ``"trial_001"`` (the caller picks e.g. the first, best and last
    trials of a learning run) or ``{"": traj}`` for a single run; the last key is shown
    first. See :func:`build_scene` for ``environment`` and ``labels``.
    """
    scene = build_scene(robot, trajectories, environment=environment, fps=fps, n_ellipsoids=n_ellipsoids,
                        labels=labels)
    out_path = Path(out_path)
    atomic_write_text(out_path, scene_html(scene, title, compress=compress))
    return out_path


# --------------------------------------------------------------------------------------------
# live server (loopback only)
# --------------------------------------------------------------------------------------------

class ViewerURL(str):
    """The URL of a live viewer (a ``str``), with the server process it belongs to.

    ``close()`` stops the server; it is also stopped when the Python process exits.
    """

    process: subprocess.Popen
    zmq_url: str

    def close(self) -> None:
        proc = getattr(self, "process", None)
        if proc is not None and proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


_LIVE: list[ViewerURL] = []


def _close_all() -> None:
    for url in _LIVE:
        url.close()


def close_live_viewers() -> None:
    """Stop every live viewer server this process started (also done at exit)."""
    _close_all()
    _LIVE.clear()


def _loopback_host(host: str) -> str:
    if host == "localhost":
        return "127.0.0.1"
    try:
        addr = ipaddress.ip_address(host)
    except ValueError as exc:
        raise ImpctlError(
            f"viewer host must be a loopback IPv4 address such as 127.0.0.1, got {host!r}") from exc
    if addr.version != 4 or not addr.is_loopback:
        raise ImpctlError(
            f"viewer host must be a loopback IPv4 address (127.0.0.0/8), got {host!r}: "
            "the live viewer is never exposed on other interfaces"
        )
    return host


def _start_server(host: str, timeout_s: float = 30.0) -> tuple[subprocess.Popen, str, str]:
    env = dict(os.environ)
    proc = subprocess.Popen([sys.executable, "-u", "-m", "impctl.viz._server", "--host", host],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env=env)
    zmq_url = web_url = None
    deadline = time.monotonic() + timeout_s
    while (zmq_url is None or web_url is None) and time.monotonic() < deadline:
        assert proc.stdout is not None  # stdout=PIPE
        line = proc.stdout.readline().decode("utf-8", "replace").strip()
        if not line and proc.poll() is not None:
            break
        if line.startswith("zmq_url="):
            zmq_url = line[len("zmq_url="):]
        elif line.startswith("web_url="):
            web_url = line[len("web_url="):]
    if zmq_url is None or web_url is None:
        proc.kill()
        proc.wait()
        raise ImpctlError(f"the meshcat server did not start on {host} (exit code {proc.poll()})")
    return proc, zmq_url, web_url


class _ZmqClient:
    """Minimal meshcat client: one REQ socket; each command is [type, path, msgpack(dict)]."""

    def __init__(self, zmq_url: str, timeout_ms: int = 20000):
        import zmq

        self._zmq = zmq
        self.socket: Any = zmq.Context.instance().socket(zmq.REQ)
        self.socket.setsockopt(zmq.RCVTIMEO, timeout_ms)
        self.socket.setsockopt(zmq.LINGER, 0)
        self.socket.connect(zmq_url)

    def send(self, cmd: dict) -> None:
        import umsgpack

        self.socket.send_multipart([cmd["type"].encode(), cmd.get("path", "").encode(), umsgpack.packb(cmd)])
        try:
            reply = self.socket.recv()
        except self._zmq.Again as exc:
            raise ImpctlError("the meshcat server did not answer within 20 s") from exc
        if reply != b"ok":
            raise ImpctlError(f"the meshcat server refused a {cmd['type']} command: {reply!r}")

    def close(self) -> None:
        self.socket.close()


def serve_viewer(robot: RobotModel, trajectories: dict[str, Trajectory], environment: dict | None = None,
                 host: str = "127.0.0.1", *, trial: str | None = None, labels: dict[str, str] | None = None,
                 fps: float = 30.0) -> ViewerURL:
    """Serve the scene live from a meshcat server bound to the loopback interface only.

    Starts the server (a subprocess: ZeroMQ and the web server both bound to ``host``, which
    must be a 127.x.x.x address), sends the scene and the animation of ``trial`` (default:
    the last key) and returns the page URL (a :class:`ViewerURL`; ``.close()`` stops it).
    Trials other than the played one are hidden; toggle them in the meshcat Scene panel.
    """
    host = _loopback_host(host)
    scene = build_scene(robot, trajectories, environment=environment, fps=fps, labels=labels)
    key = scene.default_trial if trial is None else trial
    chosen = scene.trial(key)
    proc, zmq_url, web_url = _start_server(host)
    url = ViewerURL(web_url)
    url.process, url.zmq_url = proc, zmq_url
    if not _LIVE:
        import atexit

        atexit.register(_close_all)
    _LIVE.append(url)
    client = _ZmqClient(zmq_url)
    try:
        for cmd in scene.commands:
            client.send(cmd)
        for tv in scene.trials:
            client.send({"type": "set_property", "path": "/meshcat/" + tv.node, "property": "visible",
                         "value": tv.key == key})
        # meshcat's served page orbits about the world origin (no command sets the target): put
        # the camera on the ray from the origin through the scene's target, so the target is centred
        target = scene.camera_target_m
        dist = float(np.linalg.norm(scene.camera_position_m - target))
        if np.linalg.norm(target) > 1e-3:
            cam = target + dist * target / np.linalg.norm(target) + np.array([0.0, 0.0, 0.3 * dist])
            client.send({"type": "set_property", "path": "/Cameras/default/rotated/<object>",
                         "property": "position", "value": _three(cam)})
        client.send(chosen.animation)
    except BaseException:
        url.close()
        raise
    finally:
        client.close()
    return url
