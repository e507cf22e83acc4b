"""The meshcat scene of a recorded trajectory, its self-contained page and the loopback server."""

from __future__ import annotations

import base64
import dataclasses
import json
import os
import re
import subprocess
import sys
import urllib.request
import zlib
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from helpers import context

from impctl.controllers.cartesian import CartesianImpedance
from impctl.dynamics import RobotDynamics
from impctl.exceptions import ImpctlError
from impctl.model import load_robot
from impctl.references import QuinticReference
from impctl.sim.contact import FreeSpace, SpringDamperPlane
from impctl.sim.plant import Plant
from impctl.sim.simulator import Simulator
from impctl.viz import shapes, viewer

umsgpack = pytest.importorskip("umsgpack")

WALL_X = 0.27  # m, the planar arm's wall (normal −x)
K_TASK = np.diag([300.0, 800.0])  # N/m over (x, y)


class StiffnessLoggingImpedance(CartesianImpedance):
    """The Cartesian impedance controller, also logging its (x, y) stiffness like Duan's controller."""

    def step(self, t, q, v, setpoint, wrench):
        cmd = super().step(t, q, v, setpoint, wrench)
        cmd.info["stiffness"] = self.K
        return cmd


def planar_run(goal_x=0.3, duration=0.8, wall=True):
    robot = load_robot("planar_2dof", gravity_mps2=[0.0, -9.81, 0.0])
    q0 = np.array([-np.pi / 3, 2 * np.pi / 3])  # tip at (0.2, 0) m (Li/Ge section 4)
    p0 = RobotDynamics(robot).frame_placement(q0, robot.tool_frame).translation_m
    assert p0 == pytest.approx([0.2, 0.0, 0.0], abs=1e-9)
    ref = QuinticReference(p0, [goal_x, 0.0, 0.0], 0.5, space="cartesian")
    ctrl = StiffnessLoggingImpedance(context(robot, ref, duration_s=duration, q0=q0), inertia=1.0,
                                     stiffness=K_TASK, damping_ratio=1.0, task_axes=("x", "y"))
    env = SpringDamperPlane(2000.0, 5.0, [WALL_X, 0, 0], [-1, 0, 0]) if wall else FreeSpace()
    traj = Simulator(Plant(robot), env).run(ctrl, ref, q0, duration_s=duration, rng=np.random.default_rng(0))
    assert traj.status == "ok"
    return robot, traj


@pytest.fixture(scope="module")
def planar():
    robot, traj = planar_run()
    _, traj2 = planar_run(goal_x=0.25, wall=False)
    return robot, traj, traj2


PLANE = {"kind": "plane", "point_m": [WALL_X, 0.0, 0.0], "normal": [-1.0, 0.0, 0.0]}


def by_path(commands, kind=None):
    out = {}
    for c in commands:
        if kind is None or c["type"] == kind:
            out.setdefault(c["path"], []).append(c)
    return out


def matrix(cmd):
    return np.array(cmd["matrix"], dtype=float).reshape(4, 4).T  # meshcat sends column-major


def vertices(cmd):
    ext = cmd["object"]["geometries"][0]["data"]["attributes"]["position"]["array"]
    return np.frombuffer(ext.data, dtype=np.float32).reshape(-1, 3)


def test_import_impctl_does_not_import_meshcat_or_matplotlib():
    code = ("import sys, impctl, impctl.viz, impctl.viz.shapes; "
            "bad = [m for m in ('meshcat', 'matplotlib', 'zmq') if m in sys.modules]; "
            "print(bad); sys.exit(1 if bad else 0)")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stdout + res.stderr


def test_scene_has_robot_paths_surface_and_ellipsoids(planar):
    robot, traj, _ = planar
    scene = viewer.build_scene(robot, {"": traj}, environment=PLANE, fps=30.0, n_ellipsoids=6)
    objs = by_path(scene.commands, "set_object")
    # every visual geometry of the URDF is in the scene
    _, visual = robot.geometry_models()
    for g in visual.geometryObjects:
        assert f"/meshcat/robot/visuals/{g.name}" in objs
    # the actual path tube surrounds the recorded tool path within the tube radius
    v = vertices(objs["/meshcat/trials/run/actual_path"][0]).astype(float)
    d = np.min(np.linalg.norm(v[:, None, :] - traj.tool_position[None, ::5, :], axis=2), axis=1)
    step = np.max(np.linalg.norm(np.diff(traj.tool_position[::5], axis=0), axis=1))
    assert d.max() <= scene.tube_radius_m * 1.001 + 0.5 * step
    assert np.median(d) == pytest.approx(scene.tube_radius_m, rel=0.2)
    # the desired path follows the reference
    vd = vertices(objs["/meshcat/trials/run/desired_path"][0]).astype(float)
    assert vd[:, 0].max() == pytest.approx(traj.desired_position[:, 0].max(), abs=2 * scene.tube_radius_m)
    # the wall: a thin box whose top face is the plane x = WALL_X, facing −x
    box = matrix(by_path(scene.commands, "set_transform")["/meshcat/environment/surface"][0])
    assert box[:3, :3] @ [0, 0, 1] == pytest.approx([-1, 0, 0], abs=1e-12)
    thickness = objs["/meshcat/environment/surface"][0]["object"]["geometries"][0]["depth"]
    normal = np.array(PLANE["normal"])
    assert (box[:3, 3] + 0.5 * thickness * normal) @ normal == pytest.approx(WALL_X * normal[0])
    # stiffness ellipsoids: semi-axes c/k in the plane (inverse to stiffness, Duan Fig. 14)
    c = scene.ellipsoid_scale_n
    ells = {p: m for p, m in by_path(scene.commands, "set_transform").items() if "/ellipsoids/" in p}
    assert 2 <= len(ells) <= 6
    for cmds in ells.values():
        T = matrix(cmds[0])
        A = T[:3, :3] @ T[:3, :3].T  # = R diag(r²) Rᵀ
        assert A[:2, :2] == pytest.approx(np.linalg.matrix_power(c * np.linalg.inv(K_TASK), 2), rel=1e-6)
        assert np.min(np.linalg.norm(traj.tool_position - T[:3, 3], axis=1)) < 1e-9
    # the longest semi-axis is along x, where the stiffness is lower
    T = matrix(next(iter(ells.values()))[0])
    assert np.linalg.norm(T[:3, 0]) > np.linalg.norm(T[:3, 1])


def test_animation_is_real_time_and_replays_the_recorded_motion(planar):
    robot, traj, _ = planar
    fps = 25.0
    scene = viewer.build_scene(robot, {"": traj}, environment=PLANE, fps=fps)
    anim = scene.trials[0].animation
    clips = {c["path"]: c["clip"] for c in anim["animations"]}
    span = traj.t[-1] - traj.t[0]
    times, idx = shapes.playback_frames(traj.t, fps)
    _, visual = robot.geometry_models()
    vdata, data = visual.createData(), robot.create_data()
    for g, geom in enumerate(visual.geometryObjects):
        clip = clips[f"/meshcat/robot/visuals/{geom.name}"]
        assert clip["fps"] == fps
        keys = clip["tracks"][0]["keys"]
        assert clip["tracks"][0]["name"] == ".position"
        # keyframe times are frame numbers at the clip's fps: the last one is the recording's length
        assert keys[-1]["time"] / fps == pytest.approx(span)
        assert len(keys) == len(times)
        for k in (0, len(keys) // 2, len(keys) - 1):
            pin.forwardKinematics(robot.model, data, traj.q[idx[k]])
            pin.updateGeometryPlacements(robot.model, data, visual, vdata)
            assert keys[k]["value"] == pytest.approx(vdata.oMg[g].translation, abs=1e-9)
    # the link moves (it is not a still picture)
    tip_keys = clips[f"/meshcat/robot/visuals/{visual.geometryObjects[-1].name}"]["tracks"][0]["keys"]
    assert np.linalg.norm(np.subtract(tip_keys[-1]["value"], tip_keys[0]["value"])) > 0.05
    # the force arrow: length |f| · scale along the measured force
    f = np.linalg.norm(traj.wrench_measured[idx, :3], axis=1)
    k = int(np.argmax(f))
    shaft = clips["/meshcat/force/shaft"]
    shaft_len = next(tr for tr in shaft["tracks"] if tr["name"] == ".scale")["keys"][k]["value"][1]
    head = next(c["clip"] for c in anim["animations"] if c["path"] == "/meshcat/force/head")
    head_y = head["tracks"][0]["keys"][k]["value"][1]  # the head's centre, half its length behind the tip
    assert f[k] > 1.0
    assert shaft_len - 2.0 * head_y == pytest.approx(f[k] * scene.force_scale_m_per_n, rel=1e-9)
    quat = next(tr for tr in clips["/meshcat/force"]["tracks"] if tr["name"] == ".quaternion")
    quat = quat["keys"][k]["value"]
    from scipy.spatial.transform import Rotation

    R = Rotation.from_quat(quat).as_matrix()
    fdir = traj.wrench_measured[idx[k], :3] / f[k]
    assert R @ [0, 1, 0] == pytest.approx(fdir, abs=1e-9)
    assert fdir @ [-1, 0, 0] > 0.99  # the wall pushes the tip back along its normal


def test_several_trials_share_one_scene_and_the_last_one_is_shown(planar):
    robot, traj, traj2 = planar
    scene = viewer.build_scene(robot, {"trial_001": traj2, "trial_012": traj}, environment=PLANE,
                               labels={"trial_012": "trial 12 (best)"})
    assert [t.key for t in scene.trials] == ["trial_001", "trial_012"]
    assert scene.default_trial == "trial_012"
    assert scene.trial("trial_012").label == "trial 12 (best)"
    props = by_path(scene.commands, "set_property")
    hidden = [c for c in props.get("/meshcat/trials/trial_001", []) if c["property"] == "visible"]
    assert hidden and hidden[-1]["value"] is False
    assert "/meshcat/trials/trial_012" not in props
    # each trial has its own animation of its own length
    assert scene.trial("trial_001").duration_s == pytest.approx(traj2.t[-1])
    with pytest.raises(ImpctlError, match="no trial 'trial_999'"):
        scene.trial("trial_999")


def _decode_page(text):
    m = re.search(r"const IMPCTL_COMMANDS = (\{.*?\});\n", text, re.S)
    assert m, "the page carries its commands"
    commands = json.loads(m.group(1))
    d = re.search(r"const IMPCTL_DATA = (\{.*?\});\n", text, re.S)

    def unpack(c):
        raw = base64.b64decode(c["d"])
        return umsgpack.unpackb(zlib.decompress(raw) if c["z"] else raw)

    return (json.loads(d.group(1)), [unpack(c) for c in commands["scene"]],
            {k: unpack(c) for k, c in commands["animations"].items()})


def test_static_page_is_self_contained_and_carries_the_scene(planar, tmp_path):
    robot, traj, _ = planar
    out = viewer.write_viewer_html(tmp_path / "sub" / "viewer.html", robot, {"": traj}, environment=PLANE,
                                   title="planar <wall> & ellipsoids")
    assert out == tmp_path / "sub" / "viewer.html"
    assert sorted(p.name for p in out.parent.iterdir()) == ["viewer.html"]  # no temporary left behind
    text = out.read_text(encoding="utf-8")
    # offline: no external script, stylesheet, image or font; the viewer JavaScript is inline
    assert not re.search(r"<(script|link|img|iframe)[^>]+(src|href)\s*=", text, re.I)
    assert not re.search(r"https?://(?!www\.w3\.org/)", text)
    assert "MeshCat.Viewer" in text and "planar &lt;wall&gt; &amp; ellipsoids" in text
    # the scale of the ellipsoids and of the force arrow is stated on the page
    scene = viewer.build_scene(robot, {"": traj}, environment=PLANE)
    assert f"c = {scene.ellipsoid_scale_n:.4g} N" in text
    assert f"1 cm of arrow = {0.01 / scene.force_scale_m_per_n:.4g} N" in text
    data, cmds, anims = _decode_page(text)
    assert data["default_trial"] == "" and data["trials"][0]["n_frames"] == scene.trials[0].n_frames
    assert [c["path"] for c in cmds] == [c["path"] for c in scene.commands]
    assert [c["type"] for c in cmds] == [c["type"] for c in scene.commands]
    assert anims[""]["type"] == "set_animation" and anims[""]["options"]["repetitions"] == float("inf")
    # uncompressed pages decode to the same commands
    raw = viewer.scene_html(scene, "t", compress=False)
    _, cmds_raw, _ = _decode_page(raw)
    assert [c["path"] for c in cmds_raw] == [c["path"] for c in cmds]


def test_ur10_page_size_and_meshes(tmp_path):
    robot = load_robot("ur10")
    p0 = np.array([0.688, 0.164, 0.647])
    ref = QuinticReference(p0, p0 + [0.05, 0.0, -0.05], 0.3, space="cartesian")
    ctrl = CartesianImpedance(context(robot, ref, duration_s=0.4), inertia=5.0,
                              stiffness=[1000, 1000, 1000, 100, 100, 100], damping_ratio=1.0)
    traj = Simulator(Plant(robot), FreeSpace()).run(ctrl, ref, robot.q_home, duration_s=0.4,
                                                    rng=np.random.default_rng(0))
    out = viewer.write_viewer_html(tmp_path / "viewer.html", robot, {"": traj})
    size = out.stat().st_size
    raw_size = len(viewer.scene_html(viewer.build_scene(robot, {"": traj}), compress=False))
    # the UR10's Collada meshes are about 9 MB of text; compressed, the page stays near 5 MB
    assert 2e6 < size < 7e6, size
    assert raw_size > 1.8 * size
    _, cmds, _ = _decode_page(out.read_text(encoding="utf-8"))
    dae = [c for c in cmds if c["type"] == "set_object" and c["object"]["object"].get("format") == "dae"]
    assert len(dae) == 7  # base, shoulder, upper arm, forearm, three wrists
    notes = viewer.build_scene(robot, {"": traj}).notes
    # the Cartesian impedance controller logs its stiffness: the ellipsoids are drawn
    assert not any("logged no stiffness" in n for n in notes)


def test_moving_plane_surface_follows_the_environment_state(planar):
    robot, traj, _ = planar
    s = np.linspace(0.0, 0.01, len(traj))
    traj = dataclasses.replace(traj, env_state=np.column_stack([s, np.gradient(s, traj.t)]))
    scene = viewer.build_scene(robot, {"": traj}, environment={**PLANE, "kind": "moving_plane"})
    clip = next(c["clip"] for c in scene.trials[0].animation["animations"]
                if c["path"] == "/meshcat/environment/surface")
    pos = np.array([k["value"] for k in clip["tracks"][0]["keys"]])
    # the surface moves along −n = +x by s
    assert pos[-1] - pos[0] == pytest.approx([0.01, 0.0, 0.0], abs=1e-6)


@pytest.mark.parametrize("trajs,env,match", [
    ({}, None, "non-empty dict of trajectories"),
    ({"": "not a trajectory"}, None, r"trajectories\[''\] is a str"),
    (None, {"kind": "cylinder"}, "environment kind 'cylinder' not drawable"),
    (None, {"kind": "plane", "normal": [0, 0, 1]}, "needs point_m or point_offset_m"),
])
def test_bad_input_is_rejected(planar, trajs, env, match):
    robot, traj, _ = planar
    with pytest.raises(ImpctlError, match=match):
        viewer.build_scene(robot, {"": traj} if trajs is None else trajs, environment=env)


def test_trajectory_of_another_robot_is_rejected(planar):
    _, traj, _ = planar
    with pytest.raises(ImpctlError, match=r"q of shape \(\d+, 2\), robot 'ur10' has nq = 6"):
        viewer.build_scene(load_robot("ur10"), {"": traj})


@pytest.mark.parametrize("host", ["0.0.0.0", "192.168.1.10", "::1", "example.org", "10.0.0.1"])
def test_live_viewer_refuses_non_loopback_hosts(planar, host):
    robot, traj, _ = planar
    with pytest.raises(ImpctlError, match="loopback"):
        viewer.serve_viewer(robot, {"": traj}, PLANE, host=host)


def _listening_addresses(pid: int) -> set[str]:
    """Local addresses of the TCP sockets that process ``pid`` listens on (from /proc)."""
    inodes = set()
    for fd in os.listdir(f"/proc/{pid}/fd"):
        try:
            link = os.readlink(f"/proc/{pid}/fd/{fd}")
        except OSError:
            continue
        if link.startswith("socket:["):
            inodes.add(link[8:-1])
    out = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        with open(table) as fh:
            next(fh)
            for line in fh:
                parts = line.split()
                local, state, inode = parts[1], parts[3], parts[9]
                if state == "0A" and inode in inodes:  # LISTEN
                    out.add(local)
    return out


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux /proc to inspect sockets")
def test_live_viewer_listens_on_loopback_only(planar):
    robot, traj, _ = planar
    url = viewer.serve_viewer(robot, {"": traj}, PLANE)
    try:
        assert re.fullmatch(r"http://127\.0\.0\.1:\d+/static/", url)
        page = urllib.request.urlopen(url, timeout=10).read().decode()
        assert "MeshCat.Viewer" in page and "viewer.connect()" in page
        addrs = _listening_addresses(url.process.pid)
        assert len(addrs) == 2, addrs  # ZeroMQ and the web server
        assert all(a.startswith("0100007F:") for a in addrs), addrs  # 127.0.0.1, nothing else
    finally:
        url.close()
    assert url.process.poll() is not None


def test_planar_arm_is_seen_along_its_plane_normal_and_a_wall_across_it_is_a_band(planar):
    """#19: a planar arm (every joint about world z) is viewed from (almost) along z; a wall
    across its plane is drawn as a band along the plane, not a square filling the view."""
    robot, traj, _ = planar
    assert viewer._planar_normal(robot, traj.q[0]) == pytest.approx([0.0, 0.0, 1.0])
    assert viewer._planar_normal(load_robot("ur10"), np.zeros(6)) is None
    scene = viewer.build_scene(robot, {"": traj}, environment=PLANE)
    view = np.asarray(scene.camera_position_m) - np.asarray(scene.camera_target_m)
    angle = np.degrees(np.arccos(view[2] / np.linalg.norm(view)))
    assert angle == pytest.approx(viewer.PLANAR_TILT_DEG, abs=1e-6)
    (surface,) = [c for c in scene.commands if c["type"] == "set_object" and c["path"].endswith("environment/surface")]
    geometry = surface["object"]["geometries"][0]
    dims = sorted([geometry["width"], geometry["height"], geometry["depth"]])
    assert dims[1] <= 0.05 < dims[2]  # thin (5 mm), a narrow band across the arm's plane, long along it


def test_constant_joint_stiffness_is_drawn_at_the_tool(planar):
    """#19: a controller that declares a joint-space target stiffness (role ``joint_stiffness``,
    Li & Ge's G_d, N·m/rad) and logs no Cartesian stiffness gets ellipsoids of
    K_x = (J K_q⁻¹ Jᵀ)⁻¹ along the path — from the trajectory alone, not the controller object."""
    robot, traj, _ = planar
    declared = [e for e in traj.metadata["logged"] if e["role"] != "stiffness"]
    bare = dataclasses.replace(traj, info={k: v for k, v in traj.info.items() if k != "stiffness"},
                               metadata={**traj.metadata, "logged": declared})
    scene = viewer.build_scene(robot, {"": bare}, environment=PLANE)
    assert scene.trials[0].n_ellipsoids == 0 and any("logged no stiffness" in n for n in scene.notes)
    Kq = np.array([8.0, 3.0])  # N·m/rad
    joint = dataclasses.replace(
        bare, info={**bare.info, "gd": np.repeat(np.diag(Kq)[None], len(bare), axis=0)},
        metadata={**bare.metadata, "logged": [*declared, {"name": "gd", "shape": ["nv", "nv"], "unit": "N·m/rad",
                                                          "role": "joint_stiffness", "constant": True}]})
    scene = viewer.build_scene(robot, {"": joint}, environment=PLANE)
    assert scene.trials[0].n_ellipsoids > 0 and not any("logged no stiffness" in n for n in scene.notes)
    assert any("constant joint target stiffness" in n for n in scene.notes)
    Kx = viewer._tool_stiffness_from_joints(robot, joint, joint.info["gd"])
    i = len(traj) // 2
    model, data = robot.model, robot.model.createData()
    J = pin.computeFrameJacobian(model, data, traj.q[i], model.getFrameId(robot.tool_frame),
                                 pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:2, :]  # x, y rows: the arm's plane
    expected = np.linalg.inv(J @ np.diag(1.0 / Kq) @ J.T)
    np.testing.assert_allclose(Kx[i][:2, :2], expected, rtol=1e-6)
    assert Kx[i][2, 2] > 1e6 * np.abs(expected).max()  # out of the plane: no compliance (flat ellipsoid)


@pytest.mark.parametrize("name, overrides, source", [
    ("li_ge_contact", ["learner.trials=1", "simulation.duration_s=0.3"], "constant joint target stiffness"),
    ("huang_chien_contact", ["simulation.duration_s=0.3"], "constant target stiffness K"),
    ("jung_hsia_wall", ["simulation.duration_s=0.3"], "constant target stiffness K"),
])
def test_paper_impedance_controllers_declare_their_stiffness(name, overrides, source):
    """#19: Li & Ge (G_d), Huang & Chien (K_i) and Jung & Hsia (K) get ellipsoids from what their
    run recorded (the declared, logged target stiffness), through the same path as ``impctl run``."""
    from impctl.experiment import run_scenario
    from impctl.loading import load_scenario
    from impctl.viewing import environment_for_viewer, viewer_trials

    scenario = load_scenario(name, overrides)
    result = run_scenario(scenario, viewer=False, plots=False)
    shown = viewer_trials(result.summary, result.trajectories)
    first = next(iter(shown.values()))
    robot = load_robot(scenario.robot.name, tool_frame=scenario.robot.tool_frame,
                       gravity_mps2=scenario.robot.gravity_mps2, armature_kgm2=scenario.robot.armature_kgm2)
    env = environment_for_viewer(scenario.to_dict(), first.tool_position[0])
    scene = viewer.build_scene(robot, shown, environment=env)
    assert scene.trials[-1].n_ellipsoids > 0, scene.notes
    assert any(source in n for n in scene.notes), scene.notes
    assert scene.ellipsoid_scale_n > 0


def test_a_prepared_robot_gives_the_same_page_with_its_meshes_packed_once(planar):
    """The output worker prepares the robot's meshes while the trials run (prepare_robot); the page
    written at the end reuses them: the same commands as a page built from nothing."""
    robot, traj, _ = planar
    viewer._ROBOT_PART.clear()
    cold = viewer.build_scene(robot, {"": traj}, environment=PLANE)
    _, cold_cmds, _ = _decode_page(viewer.scene_html(cold))
    viewer._ROBOT_PART.clear()
    viewer.prepare_robot(robot)
    prepared = viewer._ROBOT_PART["commands"]
    assert any(c["type"] == "set_object" for c in prepared)
    packed = dict(viewer._ROBOT_PART["packed"])
    warm = viewer.build_scene(robot, {"": traj}, environment=PLANE)
    assert all(any(c is p for c in warm.commands) for p in prepared)  # recorded once, reused
    _, warm_cmds, _ = _decode_page(viewer.scene_html(warm))
    assert viewer._ROBOT_PART["packed"] == packed  # nothing packed again

    def strip(cmds):  # meshcat names its objects with time-based UUIDs
        return json.loads(re.sub(r"[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}", "u",
                                 json.dumps(cmds, default=lambda o: [o.type, base64.b64encode(o.data).decode()])))

    assert strip(warm_cmds) == strip(cold_cmds)
    other = load_robot("planar_2dof")  # another robot model: nothing of the first one is reused
    scene = viewer.build_scene(other, {"": traj}, environment=PLANE)
    assert viewer._ROBOT_PART["robot"] is other and not any(c is p for c in scene.commands for p in prepared)
