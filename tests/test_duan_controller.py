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
