"""Closed-loop properties of the classical controllers."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import context

from impctl.controllers.cartesian import CartesianImpedance
from impctl.controllers.joint import GravityCompensatedPD, JointImpedance
from impctl.dynamics import RobotDynamics
from impctl.exceptions import InvalidGains
from impctl.model import load_robot
from impctl.references import ConstantReference, QuinticReference
from impctl.sim.contact import SpringDamperPlane
from impctl.sim.plant import Plant
from impctl.sim.simulator import Simulator


@pytest.fixture(scope="module")
def ur10():
    return load_robot("ur10")


def run(robot, controller, reference, env=None, duration=2.0, plant_robot=None, q0=None):
    sim = Simulator(Plant(plant_robot or robot), env)
    return sim.run(
        controller,
        reference,
        robot.q_home if q0 is None else q0,
        duration_s=duration,
        rng=np.random.default_rng(0),
    )


def test_cartesian_impedance_tracks_in_free_space(ur10):
    p0 = RobotDynamics(ur10).frame_placement(ur10.q_home, "tool0").translation_m
    ref = QuinticReference(p0, p0 + [0.1, -0.05, 0.08], 1.0, space="cartesian")
    ctrl = CartesianImpedance(
        context(ur10, ref, duration_s=1.5),
        inertia=5.0,
        stiffness=[2000, 2000, 2000, 200, 200, 200],
        damping_ratio=1.0,
    )
    traj = run(ur10, ctrl, ref, duration=1.5)
    err = np.linalg.norm(traj.tool_position - traj.desired_position, axis=1)
    assert traj.status == "ok"
    assert err.max() < 1e-3, err.max()
    # orientation held: the rotation error stays tiny
    assert np.abs(traj.info["pose_error"][:, 3:]).max() < 1e-3


def test_joint_impedance_tracks_in_free_space(ur10):
    q0 = ur10.q_home
    ref = QuinticReference(q0, q0 + 0.3, 1.0)
    ctrl = JointImpedance(context(ur10, ref, duration_s=1.5), inertia=1.0, stiffness=400.0, damping_ratio=1.0)
    traj = run(ur10, ctrl, ref, duration=1.5)
    tool_des = np.array(
        [RobotDynamics(ur10).frame_placement(q, "tool0").translation_m for q in traj.desired_position]
    )
    err = np.linalg.norm(traj.tool_position - tool_des, axis=1)
    assert err.max() < 1e-3, err.max()


@pytest.mark.parametrize("k_ctrl,k_wall", [(500.0, 5000.0), (1000.0, 2000.0)])
def test_wall_force_matches_series_springs(ur10, k_ctrl, k_wall):
    """Pressing a spring wall: f = K k_w / (K + k_w) · (wall − x_d) within 2 %."""
    p0 = RobotDynamics(ur10).frame_placement(ur10.q_home, "tool0").translation_m
    wall_gap, overshoot = 0.02, 0.03
    ref = QuinticReference(p0, p0 - [0, 0, wall_gap + overshoot], 1.0, space="cartesian")
    env = SpringDamperPlane(k_wall, 30.0, p0 - [0, 0, wall_gap], [0, 0, 1])
    ctrl = CartesianImpedance(
        context(ur10, ref, duration_s=3.0),
        inertia=[5, 5, 5, 0.5, 0.5, 0.5],
        stiffness=[1000, 1000, k_ctrl, 100, 100, 100],
        damping_ratio=1.0,
    )
    traj = run(ur10, ctrl, ref, env, duration=3.0)
    predicted = k_ctrl * k_wall / (k_ctrl + k_wall) * overshoot
    assert traj.wrench_true[-1, 2] == pytest.approx(predicted, rel=0.02)


def test_panda_nullspace_keeps_posture():
    panda = load_robot("panda")
    p0 = RobotDynamics(panda).frame_placement(panda.q_home, panda.tool_frame).translation_m
    ref = QuinticReference(p0, p0 + [0.05, 0.05, -0.05], 1.0, space="cartesian")
    ctrl = CartesianImpedance(
        context(panda, ref, duration_s=1.5),
        inertia=2.0,
        stiffness=[1500, 1500, 1500, 150, 150, 150],
        damping_ratio=1.0,
        nullspace_stiffness=20.0,
    )
    traj = run(panda, ctrl, ref, duration=1.5)
    err = np.linalg.norm(traj.tool_position - traj.desired_position, axis=1)
    assert err.max() < 1e-3
    # without the posture term the redundant joint drifts; with it the posture error stays bounded
    assert np.abs(traj.q[-1] - panda.q_home).max() < 0.2


def test_model_error_degrades_tracking(ur10):
    """The controller knows the nominal model; a heavier plant makes it track worse (not better)."""
    p0 = RobotDynamics(ur10).frame_placement(ur10.q_home, "tool0").translation_m
    ref = QuinticReference(p0, p0 + [0.1, 0.0, 0.0], 1.0, space="cartesian")
    kw = dict(inertia=5.0, stiffness=[2000, 2000, 2000, 200, 200, 200], damping_ratio=1.0)
    exact = run(ur10, CartesianImpedance(context(ur10, ref), **kw), ref, duration=1.0)
    heavy = run(
        ur10,
        CartesianImpedance(context(ur10, ref), **kw),
        ref,
        duration=1.0,
        plant_robot=ur10.perturbed(mass_scale=1.3),
    )
    e_exact = np.abs(exact.tool_position - exact.desired_position).max()
    e_heavy = np.abs(heavy.tool_position - heavy.desired_position).max()
    assert e_heavy > 10 * e_exact


def test_pd_gravity_regulates_with_exact_gravity(ur10):
    ref = ConstantReference(ur10.q_home + 0.1)
    # gains scaled to each joint's inertia: an explicit 1 kHz loop with k_d·dt/I > 2 diverges
    ctrl = GravityCompensatedPD(
        context(ur10, ref, duration_s=3.0), kp=[400, 400, 200, 40, 40, 20], kd=[40, 40, 20, 2, 2, 0.2]
    )
    traj = run(ur10, ctrl, ref, duration=3.0)
    assert traj.status == "ok"
    assert np.abs(traj.q[-1] - ref.sample(0)[0]).max() < 1e-4


def test_gains_must_be_spd(ur10):
    ref = ConstantReference(np.zeros(3), space="cartesian")
    bad = np.diag([1000.0, 1000, 1000, 100, 100, 100])
    bad[0, 1] = 5.0
    with pytest.raises(InvalidGains, match="controller.params.stiffness: matrix must be symmetric"):
        CartesianImpedance(context(ur10, ref), inertia=5.0, stiffness=bad)
    with pytest.raises(InvalidGains, match="controller.params.inertia: must be symmetric positive definite"):
        CartesianImpedance(context(ur10, ref), inertia=[5, 5, -5, 1, 1, 1], stiffness=100.0)
    with pytest.raises(
        InvalidGains,
        match=r"controller.params.kp: expected a scalar, 6 diagonal values or a 6x6 matrix, got shape \(2,\)",
    ):
        GravityCompensatedPD(context(ur10, ConstantReference(ur10.q_home)), kp=[1, 2], kd=1.0)
