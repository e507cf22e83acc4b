"""Flexible-joint, electrically driven plant (Huang & Chien eqs. (1a)–(1c)): energy, frequency, rigid limit."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from helpers import context

from impctl.actuators import actuators_from_config
from impctl.controllers.base import Command, Controller
from impctl.exceptions import ImpctlError
from impctl.model import load_robot
from impctl.references import ConstantReference
from impctl.sim.contact import FreeSpace
from impctl.sim.flexible import FlexibleJointPlant
from impctl.sim.plant import Plant
from impctl.sim.simulator import Simulator

ONE_LINK_URDF = """<?xml version="1.0"?>
<robot name="one_link">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/><origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" velocity="10" effort="100"/>
  </joint>
  <link name="l1">
    <inertial><origin xyz="0.25 0 0"/><mass value="2.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial>
  </link>
  <joint name="tip" type="fixed"><parent link="l1"/><child link="ee"/><origin xyz="0.5 0 0"/></joint>
  <link name="ee"/>
</robot>
"""


class Constant(Controller):
    requires_model = False

    def __init__(self, ctx, value, kind="torque"):
        super().__init__(ctx)
        self.value = np.asarray(value, float)
        self.command_kind = kind

    def step(self, t, q, v, setpoint, wrench):
        return Command(self.value, {})


def run(plant, robot, q0, v0, controller_value, *, kind, duration, dt, env=None):
    ref = ConstantReference(q0)
    sim = Simulator(plant, env or FreeSpace(), physics_dt_s=dt, control_dt_s=dt, integrator="rk4")
    ctrl = Constant(context(robot, ref, q0=q0), controller_value, kind)
    return sim.run(ctrl, ref, q0, v0, duration_s=duration, rng=np.random.default_rng(0))


MOTOR = {"inductance_h": 3.3e-4, "resistance_ohm": 1.16, "torque_constant_nm_per_a": 0.0603}


def _energy_run(robot, q0, v0, resistance, dt, duration=0.3):
    act = actuators_from_config(
        {"stiffness_nm_per_rad": 400.0, "rotor_inertia_kgm2": 1.34e-5, "gear_ratio": 50.0},
        {**MOTOR, "resistance_ohm": resistance, "voltage_limit_v": 48.0, "current_limit_a": 1e3},
        2,
    )
    plant = FlexibleJointPlant(robot, act)
    traj = run(plant, robot, q0, v0, np.zeros(2), kind="voltage", duration=duration, dt=dt)
    assert traj.status == "ok"
    data = robot.create_data()
    e, ke = [], []
    for k in range(len(traj)):  # the stored energy along the logged states
        plant.theta = traj.info["rotor_angle_rad"][k]
        plant.omega = traj.info["rotor_velocity_radps"][k]
        plant.current = traj.info["motor_current_a"][k]
        e.append(plant.energy(traj.q[k], traj.v[k]))
        ke.append(0.5 * traj.v[k] @ pin.crba(robot.model, data, traj.q[k]) @ traj.v[k])
    i = traj.info["motor_current_a"]
    loss = np.concatenate([[0.0], np.cumsum(0.5 * (i[1:] ** 2 + i[:-1] ** 2).sum(axis=1) * resistance * dt)])
    return np.array(e), loss, np.ptp(ke)


def test_energy_is_conserved_without_losses_and_balanced_with_resistance():
    """u = 0, B = 0, no friction, R = 0, k_b = H: link kinetic + gravity + rotor kinetic + spring + ½Li²
    stays constant up to the integrator's error, which is second order (Strang splitting).
    With R > 0 the stored energy falls by ∫ R i² dt (the only loss)."""
    robot = load_robot("planar_2dof", gravity_mps2=[0.0, -9.81, 0.0])
    q0, v0 = np.array([-0.4, 1.2]), np.array([3.0, -4.0])
    drifts = []
    for dt in (2e-4, 1e-4):
        e, _, exchanged = _energy_run(robot, q0, v0, 0.0, dt)
        assert exchanged > 0.1  # about 0.25 J moves between the stores: not a trivial run
        drifts.append(np.abs(e - e[0]).max())
    assert drifts[1] < 2e-3 * exchanged * 4, drifts
    assert 3.0 < drifts[0] / drifts[1] < 5.0, drifts  # second order
    e, loss, exchanged = _energy_run(robot, q0, v0, 1.16, 1e-4)
    assert loss[-1] > 0.05  # the resistance dissipates a good part of the energy
    assert np.abs(e + loss - e[0]).max() < 0.02 * loss[-1], (np.abs(e + loss - e[0]).max(), loss[-1])


@pytest.mark.parametrize("stiffness", [50.0, 2000.0])
def test_linearised_natural_frequency_of_one_joint(tmp_path, stiffness):
    """One link on a spring to a rotor, no gravity: ω² = K (1/J + 1/I) with I the link's inertia about the joint."""
    path = tmp_path / "one_link.urdf"
    path.write_text(ONE_LINK_URDF)
    robot = load_robot(str(path), tool_frame="ee", gravity_mps2=[0.0, 0.0, -9.81])
    J = 0.03
    act = actuators_from_config({"stiffness_nm_per_rad": stiffness, "rotor_inertia_kgm2": J}, None, 1)
    plant = FlexibleJointPlant(robot, act)
    inertia = 0.02 + 2.0 * 0.25**2
    w_analytic = np.sqrt(stiffness * (1.0 / J + 1.0 / inertia))
    dt = 0.05 / w_analytic
    plant_q0 = np.zeros(1)
    traj = run(plant, robot, plant_q0, None, np.ones(1), kind="torque", duration=40 * 2 * np.pi / w_analytic, dt=dt)
    # a torque step on the rotor: θ − q oscillates at ω about its mean (the common mode accelerates)
    rel = traj.info["rotor_angle_rad"][:, 0] - traj.q[:, 0]
    rel = rel - rel.mean()
    crossings = np.nonzero((rel[:-1] < 0) & (rel[1:] >= 0))[0]
    t_cross = traj.t[crossings] + dt * (-rel[crossings] / (rel[crossings + 1] - rel[crossings]))
    period = np.diff(t_cross).mean()
    w_measured = 2 * np.pi / period
    assert len(crossings) > 30
    assert abs(w_measured / w_analytic - 1) < 2e-3, (w_measured, w_analytic)
    assert abs(plant.highest_frequency_radps(plant_q0) / w_analytic - 1) < 1e-9


def test_rigid_limit_agrees_with_rigid_plant_with_rotor_armature():
    """K → large: link and rotor move together; the rigid plant with armature J and viscous B is the limit.
    The deviation falls as K grows (it is O(1/K)), it is not merely small."""
    robot = load_robot("planar_2dof", gravity_mps2=[0.0, -9.81, 0.0])
    J, B = 0.0335, 0.02
    q0 = np.array([-0.5, 1.0])
    tau = np.array([1.5, -0.4])
    rigid_robot = robot.with_armature(J)
    from impctl.friction import friction_from_config

    rigid = Plant(rigid_robot, friction=friction_from_config("viscous_coulomb", 2, {"viscous": B, "coulomb": 0.0}))
    ref = ConstantReference(q0)
    sim = Simulator(rigid, FreeSpace(), physics_dt_s=1e-4, control_dt_s=1e-4, integrator="rk4")
    # the rigid plant starts in the same state: it is not in equilibrium, as the flexible one starts
    traj_r = sim.run(
        Constant(context(rigid_robot, ref, q0=q0), tau), ref, q0, None, duration_s=0.4, rng=np.random.default_rng(0)
    )
    errors = []
    for K in (1e4, 1e5, 1e6):
        act = actuators_from_config(
            {"stiffness_nm_per_rad": K, "rotor_inertia_kgm2": J, "rotor_damping_nms_per_rad": B}, None, 2
        )
        plant = FlexibleJointPlant(robot, act)
        dt = min(1e-4, plant.recommended_step_s(q0))
        dt = 1e-4 / int(np.ceil(1e-4 / dt))
        traj_f = run(plant, robot, q0, None, tau, kind="torque", duration=0.4, dt=dt)
        stride = int(round(1e-4 / dt))
        errors.append(np.abs(traj_f.q[::stride] - traj_r.q).max())
    assert np.abs(traj_r.q[-1] - q0).max() > 0.3  # the arm really moved
    assert errors[-1] < 1e-4, errors
    assert errors[0] > 3 * errors[1] > 9 * errors[2], errors


@pytest.mark.parametrize(
    "section,key,value",
    [
        ("transmission", "stiffness_nm_per_rad", 0.0),
        ("transmission", "stiffness_nm_per_rad", -5.0),
        ("motor", "inductance_h", 0.0),
        ("motor", "resistance_ohm", -0.1),
        ("transmission", "rotor_inertia_kgm2", [1e-5, -1e-5]),
    ],
)
def test_non_physical_parameters_are_refused_naming_the_key(section, key, value):
    trans = {"stiffness_nm_per_rad": 100.0, "rotor_inertia_kgm2": 1e-5}
    motor = dict(MOTOR)
    (trans if section == "transmission" else motor)[key] = value
    with pytest.raises(ImpctlError, match=rf"plant\.{section}\.{key}: must be"):
        actuators_from_config(trans, motor, 2)


def test_torque_controller_on_a_voltage_plant_is_refused():
    robot = load_robot("planar_2dof")
    act = actuators_from_config({"stiffness_nm_per_rad": 100.0, "rotor_inertia_kgm2": 1e-5}, MOTOR, 2)
    with pytest.raises(ImpctlError, match="commands torque but the plant takes voltage"):
        run(
            FlexibleJointPlant(robot, act), robot, np.zeros(2), None, np.zeros(2), kind="torque", duration=0.01, dt=1e-3
        )


def test_voltage_and_current_limits_saturate_and_are_logged():
    robot = load_robot("planar_2dof")
    act = actuators_from_config(
        {"stiffness_nm_per_rad": 300.0, "rotor_inertia_kgm2": 1.34e-5, "gear_ratio": 50.0},
        {**MOTOR, "voltage_limit_v": 24.0, "current_limit_a": 4.0},
        2,
    )
    traj = run(
        FlexibleJointPlant(robot, act),
        robot,
        np.array([0.0, 1.0]),
        None,
        np.array([100.0, 0.0]),
        kind="voltage",
        duration=0.05,
        dt=5e-4,
    )
    assert np.all(traj.tau[:, 0] == 24.0)  # the applied voltage is the supply limit
    assert np.all(traj.info["voltage_saturated"][:, 0] == 1.0)
    assert np.all(traj.info["voltage_saturated"][:, 1] == 0.0)
    i = traj.info["motor_current_a"][:, 0]
    assert np.abs(i).max() <= 4.0 + 1e-12
    assert traj.info["current_limited"][:, 0].any()  # 24 V / 1.16 Ω ≈ 20 A would flow at stall


def test_scenario_builds_the_flexible_plant_and_names_bad_keys(tmp_path):
    from impctl.exceptions import ScenarioError
    from impctl.scenario import build, load_scenario

    text = """
name: flex
robot: {name: planar_2dof, q0: [0.3, 1.2]}
plant:
  transmission: {stiffness_nm_per_rad: 500.0, rotor_inertia_kgm2: 1.34e-5, gear_ratio: 50}
  motor: {inductance_h: 3.3e-4, resistance_ohm: 1.16, torque_constant_nm_per_a: 0.0603}
reference: {kind: constant, space: joint, position: current}
controller: {type: joint_impedance, params: {inertia: 1.0, stiffness: 10.0}}
simulation: {duration_s: 0.01, physics_dt_s: 0.0005, control_dt_s: 0.001}
"""
    path = tmp_path / "flex.yaml"
    path.write_text(text)
    exp = build(load_scenario(str(path)))
    assert isinstance(exp.simulator.plant, FlexibleJointPlant)
    assert exp.controller.context.actuators.electrical
    np.testing.assert_allclose(exp.simulator.plant.J, 2500 * 1.34e-5)  # N² J_m
    with pytest.raises(ScenarioError, match=r"plant\.motor\.inductance_h: must be > 0"):
        load_scenario(str(path), ["plant.motor.inductance_h=-1e-3"])
    with pytest.raises(ScenarioError, match=r"plant\.transmission\.stiffness_nm_per_rad: must be > 0"):
        load_scenario(str(path), ["plant.transmission.stiffness_nm_per_rad=0"])
    with pytest.raises(ScenarioError, match=r"simulation\.physics_dt_s: .*stability bound"):
        build(
            load_scenario(str(path), ["simulation.physics_dt_s=0.001", "plant.transmission.stiffness_nm_per_rad=1e7"])
        )
