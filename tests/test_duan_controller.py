"""Duan's unified controller (eq. (4) through eq. (29)) on the 4-DoF WAM plant."""

from __future__ import annotations

import numpy as np
import pytest

from impctl.controllers.base import ControllerContext
from impctl.controllers.duan_unified import DuanUnified
from impctl.duan.demonstrations import DOLL_BOX_WAYPOINTS_M, position_ik
from impctl.exceptions import InvalidGains, ScenarioError
from impctl.model import load_robot
from impctl.references import ConstantReference
from impctl.registry import lookup
from impctl.sim.contact import ForcePulses
from impctl.sim.plant import Plant
from impctl.sim.simulator import Simulator

# a coarser teacher (100 Hz) keeps the learning in the constructor fast; same timeline as 5.3
FAST_DEMO = {"kind": "doll_box", "sample_rate_hz": 100.0}


@pytest.fixture(scope="module")
def wam():
    robot = load_robot("wam_4dof")
    q0 = position_ik(robot, DOLL_BOX_WAYPOINTS_M["start"], [0, 1.0, 0, 1.6])
    return robot, q0


def _context(robot, q0, duration):
    ref = ConstantReference(DOLL_BOX_WAYPOINTS_M["start"], space="cartesian")
    return ControllerContext(model=robot, friction=None, control_dt_s=1e-3, tool_frame="tool", reference=ref,
                             duration_s=duration, n_steps=int(round(duration / 1e-3)), nq=4, nv=4, q0=q0), ref


@pytest.fixture(scope="module")
def controller(wam):
    robot, q0 = wam
    ctx, ref = _context(robot, q0, 7.0)
    return DuanUnified(ctx, demonstration=FAST_DEMO, seed=0), ref


def test_registered():
    assert lookup("controller", "duan_unified") is DuanUnified


def test_torque_is_gravity_plus_jacobian_transpose_force(wam, controller):
    robot, q0 = wam
    ctrl, ref = controller
    ctrl.dn = 0.0
    try:
        q = q0 + np.array([0.05, -0.03, 0.02, 0.04])
        v = np.array([0.1, -0.2, 0.05, 0.3])
        tau, info = ctrl.step(0.5, q, v, ref.sample(0.5), np.zeros(6))
    finally:
        ctrl.dn = 2.0
    from impctl.dynamics import RobotDynamics

    dyn = RobotDynamics(robot)
    J = dyn.frame_jacobian(q, "tool")[:3]
    x = dyn.frame_placement(q, "tool").translation_m
    K, B = info["stiffness"], info["damping"]
    k = int(round(0.5 / 1e-3))
    F = (B @ (ctrl.desired_velocity[k] - J @ v) + K @ (ctrl.desired_position[k] - x)
         + ctrl.M @ ctrl.desired_acceleration[k])
    np.testing.assert_allclose(info["force_command"], F, atol=1e-10)
    np.testing.assert_allclose(tau, dyn.gravity(q) + J.T @ F, atol=1e-10)     # Duan eq. (29)


def test_closed_loop_tracks_and_logs_profiles(wam, controller):
    robot, q0 = wam
    ctrl, ref = controller
    tr = Simulator(Plant(robot)).run(ctrl, ref, q0, duration_s=7.0, rng=np.random.default_rng(0))
    assert tr.status == "ok"
    n = len(tr)
    assert tr.info["stiffness"].shape == (n, 3, 3) and tr.info["damping"].shape == (n, 3, 3)
    assert tr.info["gamma_max_eig"].shape == (n,) and np.all(tr.info["gamma_max_eig"] < 0)
    err = np.linalg.norm(tr.info["desired_position"] - tr.tool_position, axis=1)
    assert err.max() < 5e-3
    # the desired path passes the obstacle's right top corner near the demonstrated time (4.1 s)
    k = int(round(4.1 / 1e-3))
    assert np.linalg.norm(tr.info["desired_position"][k] - DOLL_BOX_WAYPOINTS_M["obstacle_right_top"]) < 0.02
    kz = tr.info["stiffness"][:, 2, 2]
    assert kz[:3000].max() < 160 and kz[6000:7000].min() > 700             # stiff in z over the obstacle


def test_a_push_deflects_less_where_the_learned_stiffness_is_high(wam, controller):
    robot, q0 = wam
    ctrl, ref = controller
    deflection = {}
    for label, (t_on, t_off) in {"compliant": (1.5, 2.3), "stiff": (6.0, 6.8)}.items():
        sim = Simulator(Plant(robot), ForcePulses([(t_on, t_off, [0, 0, -8.0])]))
        tr = sim.run(ctrl, ref, q0, duration_s=7.0, rng=np.random.default_rng(0))
        dz = tr.tool_position[:, 2] - tr.info["desired_position"][:, 2]
        sel = (tr.t >= t_on) & (tr.t < t_off)
        deflection[label] = -dz[sel].min()
    # static deflection f/k: 8/150 = 53 mm against 8/800 = 10 mm
    assert deflection["compliant"] > 0.04 and deflection["stiff"] < 0.015
    assert deflection["compliant"] > 3.5 * deflection["stiff"]


def test_a_profile_failing_the_stability_check_is_refused(wam):
    robot, q0 = wam
    ctx, _ = _context(robot, q0, 1.0)
    with pytest.raises(InvalidGains, match="refused before execution"):
        DuanUnified(ctx, demonstration={**FAST_DEMO, "ramp_s": 0.05, "sample_rate_hz": 500.0}, seed=0)


def test_demonstration_keys_are_checked(wam):
    robot, q0 = wam
    ctx, _ = _context(robot, q0, 1.0)
    with pytest.raises(ScenarioError, match=r"unknown key\(s\) \['ramp'\].*valid keys"):
        DuanUnified(ctx, demonstration={"kind": "doll_box", "ramp": 1.0}, seed=0)
    with pytest.raises(ScenarioError, match="expected kind one of"):
        DuanUnified(ctx, demonstration={"kind": "dolls"}, seed=0)


def test_a_controller_without_a_seeded_generator_is_refused(wam):
    robot, q0 = wam
    ctx, _ = _context(robot, q0, 1.0)
    with pytest.raises(InvalidGains, match="give controller.params.seed or a seeded ControllerContext.rng"):
        DuanUnified(ctx, demonstration=FAST_DEMO)


def test_null_space_term_is_dynamically_consistent(wam):
    from impctl.controllers.duan_unified import nullspace_torque
    from impctl.dynamics import RobotDynamics

    robot, q0 = wam
    dyn = RobotDynamics(robot)
    rng = np.random.default_rng(0)
    for q in (q0, q0 + rng.normal(0, 0.2, 4)):
        J = dyn.frame_jacobian(q, "tool")[:3]
        M = dyn.mass_matrix(q)
        Minv_Jt = np.linalg.solve(M, J.T)
        Lam = np.linalg.inv(J @ Minv_Jt)
        tau0 = rng.normal(size=4)
        dyn_t = nullspace_torque(J, tau0, Minv_Jt, Lam)
        kin_t = nullspace_torque(J, tau0)
        # no task-space acceleration from the dynamically consistent term: J M⁻¹ τ_n = 0
        assert np.linalg.norm(J @ np.linalg.solve(M, dyn_t)) < 1e-12 * np.linalg.norm(tau0)
        assert np.linalg.norm(J @ np.linalg.solve(M, kin_t)) > 1e-2 * np.linalg.norm(tau0)


def test_null_space_damping_does_not_disturb_the_task(wam, controller):
    # start with a pure self-motion (J q̇0 = 0, 1 rad/s): damping it through the kinematic projector
    # pushes the tool off the path, through the dynamically consistent one it does not
    from impctl.dynamics import RobotDynamics

    robot, q0 = wam
    ctrl, ref = controller
    J = RobotDynamics(robot).frame_jacobian(q0, "tool")[:3]
    v0 = np.linalg.svd(J)[2][-1]
    err = {}
    saved = ctrl.dn, ctrl.dynamic_null
    try:
        for label, dn, dynamic in (("dynamic", 20.0, True), ("kinematic", 20.0, False)):
            ctrl.dn, ctrl.dynamic_null = dn, dynamic
            tr = Simulator(Plant(robot)).run(ctrl, ref, q0, v0, duration_s=1.0, rng=np.random.default_rng(0))
            err[label] = np.linalg.norm(tr.info["desired_position"] - tr.tool_position, axis=1).max()
            assert np.linalg.norm(tr.v[-1]) < 0.2                         # the self-motion is damped
    finally:
        ctrl.dn, ctrl.dynamic_null = saved
    assert err["dynamic"] < 1.5e-3 and err["kinematic"] > 5 * err["dynamic"], err


def test_executed_loop_certificate_uses_the_arms_task_inertia(wam, controller):
    from impctl.duan.variable_impedance import executed_loop_check

    robot, q0 = wam
    ctrl, ref = controller
    tr = Simulator(Plant(robot)).run(ctrl, ref, q0, duration_s=7.0, rng=np.random.default_rng(0))
    K, B, Lam = tr.info["stiffness"], tr.info["damping"], tr.info["task_inertia"]
    # Λ(q) logged is the granted model's task inertia at the measured q
    from impctl.dynamics import RobotDynamics

    dyn = RobotDynamics(robot)
    k = 3000
    J = dyn.frame_jacobian(tr.q[k], "tool")[:3]
    np.testing.assert_allclose(Lam[k], np.linalg.inv(J @ np.linalg.solve(dyn.mass_matrix(tr.q[k]), J.T)),
                               rtol=1e-9)
    rep = executed_loop_check(tr.t, K, B, Lam)
    lam_max = np.linalg.eigvalsh(Lam)[:, -1].max()
    assert rep.alpha == pytest.approx(np.linalg.eigvalsh(B).min() / lam_max)
    assert rep.passed, rep.message()
    # a heavier arm (4x Λ) leaves too little α for the stiffness rises of this profile
    assert not executed_loop_check(tr.t, K, B, 4.0 * Lam).passed


@pytest.mark.xfail(
    strict=True,
    reason="does not hold on a realistic plant (measured): with the bundled scenarios' model mismatch "
    "(masses +5 %, CoMs 5 mm, inertias +10 %) and joint noise, the tool stops 6.0 mm (mean of 12 starts, "
    "max 6.2; 5.8 mm from the start used here) from the target at K = 150 N/m — the gravity-model error over "
    "the stiffness; the exact plant "
    "gives 0.003 mm (benchmarks/duan_reproduction.py)",
)
def test_placement_on_the_mismatched_noisy_plant_meets_the_papers_1_86_mm(wam):
    from impctl.duan.demonstrations import placement_unseen_starts
    from impctl.sim.sensors import JointStateSensor

    robot, _ = wam
    start = placement_unseen_starts(np.random.default_rng(1))[0]
    q0 = position_ik(robot, start, [0.0, 1.0, 0.0, 1.6])
    ctx, ref = _context(robot, q0, 10.0)
    ctrl = DuanUnified(ctx, demonstration={"kind": "placement"}, seed=0)
    plant = Plant(robot.perturbed(mass_scale=1.05, com_offset_m=0.005, inertia_scale=1.1))
    sim = Simulator(plant, joint_sensor=JointStateSensor(4, 4, 1e-4, 0.01))
    tr = sim.run(ctrl, ref, q0, duration_s=10.0, rng=np.random.default_rng(0))
    assert np.linalg.norm(tr.tool_position[-1] - ctrl.motion.target) <= 1.8565e-3
