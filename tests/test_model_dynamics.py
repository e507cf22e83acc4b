"""Rigid-body identities of the model and dynamics wrappers (UR10, Panda, planar arm)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from impctl.dynamics import RobotDynamics
from impctl.exceptions import ModelError
from impctl.model import Payload, available_robots, load_robot

ROBOTS = ["ur10", "ur5", "panda", "planar_2dof", "wam_4dof"]


def random_q(robot, rng):
    lo, hi = robot.position_limits
    lo = np.maximum(lo, -np.pi)
    hi = np.minimum(hi, np.pi)
    return rng.uniform(lo, hi)


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request):
    return load_robot(request.param)


def test_known_robots_listed():
    names = available_robots()
    for name in ROBOTS:
        assert name in names


def test_example_robot_meshes_resolve():
    ur10 = load_robot("ur10")
    _, visual = ur10.geometry_models()
    assert len(visual.geometryObjects) >= 6
    for geom in visual.geometryObjects:
        assert Path(geom.meshPath).is_file(), geom.meshPath


def test_panda_is_seven_dof_with_tcp():
    panda = load_robot("panda")
    assert panda.nq == panda.nv == 7
    assert panda.tool_frame == "panda_hand_tcp"


def test_load_from_urdf_path():
    path = Path(__file__).resolve().parents[1] / "robot_models" / "planar_2dof" / "planar_2dof.urdf"
    r = load_robot(str(path), tool_frame="ee")
    assert r.nv == 2 and r.tool_frame == "ee"


def test_unknown_robot_and_frame_errors():
    with pytest.raises(
        ModelError, match=r"unknown robot 'nosuch': not a known name and not an existing \.urdf file"
    ):
        load_robot("nosuch")
    with pytest.raises(ModelError, match=r"robot 'ur10' has no frame 'hand'; valid frames: universe, "):
        load_robot("ur10", tool_frame="hand")


def test_mass_matrix_spd_and_coriolis_skew(robot):
    rng = np.random.default_rng(0)
    dyn = RobotDynamics(robot)
    for _ in range(3):
        q = random_q(robot, rng)
        v = rng.normal(size=robot.nv)
        M = dyn.mass_matrix(q)
        np.testing.assert_allclose(M, M.T, atol=1e-12)
        assert np.linalg.eigvalsh(M).min() > 0
        # Ṁ by central finite differences along q̇ = v
        h = 1e-6
        Mdot = (
            dyn.mass_matrix(pin.integrate(robot.model, q, v * h))
            - dyn.mass_matrix(pin.integrate(robot.model, q, -v * h))
        ) / (2 * h)
        S = Mdot - 2 * dyn.coriolis(q, v)
        np.testing.assert_allclose(S, -S.T, atol=1e-6 * max(1.0, np.abs(Mdot).max()))
        # C q̇ + g = bias
        np.testing.assert_allclose(dyn.coriolis(q, v) @ v + dyn.gravity(q), dyn.bias(q, v), atol=1e-9)


def test_regressor_times_parameters_equals_rnea(robot):
    rng = np.random.default_rng(1)
    dyn = RobotDynamics(robot)
    pi = robot.inertial_parameters()
    for _ in range(3):
        q, v, a = random_q(robot, rng), rng.normal(size=robot.nv), rng.normal(size=robot.nv)
        np.testing.assert_allclose(
            dyn.torque_regressor(q, v, a) @ pi, dyn.inverse_dynamics(q, v, a), atol=1e-9
        )


def test_jacobian_matches_finite_differences_and_jdot_v(robot):
    rng = np.random.default_rng(2)
    dyn = RobotDynamics(robot)
    frame = robot.tool_frame
    q, v = random_q(robot, rng), rng.normal(size=robot.nv)
    J = dyn.frame_jacobian(q, frame)
    h = 1e-6
    p_plus = dyn.frame_placement(pin.integrate(robot.model, q, v * h), frame).translation_m
    p_minus = dyn.frame_placement(pin.integrate(robot.model, q, -v * h), frame).translation_m
    np.testing.assert_allclose(J[:3] @ v, (p_plus - p_minus) / (2 * h), atol=1e-6)
    np.testing.assert_allclose(J @ v, dyn.frame_velocity(q, v, frame), atol=1e-10)
    # J̇ v = d/dt (J v) at constant v: finite differences of the Jacobian along v
    Jdot = (
        dyn.frame_jacobian(pin.integrate(robot.model, q, v * h), frame)
        - dyn.frame_jacobian(pin.integrate(robot.model, q, -v * h), frame)
    ) / (2 * h)
    expected = Jdot @ v
    # classical acceleration = J̇v + (ω × v_lin) correction is zero for LOCAL_WORLD_ALIGNED linear part
    np.testing.assert_allclose(dyn.jdot_v(q, v, frame), expected, atol=1e-5)


def test_task_space_inertia_is_inverse_of_operational_compliance():
    ur10 = load_robot("ur10")
    dyn = RobotDynamics(ur10)
    q = ur10.q_home + 0.1
    lam = dyn.task_space_inertia(q, "tool0")
    J, M = dyn.frame_jacobian(q, "tool0"), dyn.mass_matrix(q)
    np.testing.assert_allclose(lam @ (J @ np.linalg.solve(M, J.T)), np.eye(6), atol=1e-8)


def test_perturbed_copy_and_payload_leave_nominal_untouched():
    ur10 = load_robot("ur10")
    before = ur10.inertial_parameters().copy()
    heavy = ur10.perturbed(mass_scale=1.2, com_offset_m=[0.0, 0.0, 0.01])
    np.testing.assert_array_equal(ur10.inertial_parameters(), before)
    masses = heavy.inertial_parameters()[0::10]
    np.testing.assert_allclose(masses, 1.2 * before[0::10])
    loaded = ur10.with_payload(Payload("tool0", 2.0, (0, 0, 0.05)))
    dyn_n, dyn_p = RobotDynamics(ur10), RobotDynamics(loaded)
    q = ur10.q_home
    # extra gravity torque = Jᵀ (m g) at the payload CoM
    extra = dyn_p.gravity(q) - dyn_n.gravity(q)
    assert np.linalg.norm(extra) > 1.0
    with pytest.raises(ModelError, match="masses must stay positive"):
        ur10.perturbed(mass_offset_kg=-100.0)
    with pytest.raises(
        ModelError, match=r"perturbation mass_scale: expected a scalar or shape \(6,\), got \(4,\)"
    ):
        ur10.perturbed(mass_scale=[1, 1, 1, 1])


def test_shape_errors_name_sizes():
    dyn = RobotDynamics(load_robot("ur10"))
    with pytest.raises(ModelError, match=r"ur10: expected q of shape \(6,\), got \(5,\)"):
        dyn.mass_matrix(np.zeros(5))
