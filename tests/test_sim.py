"""Simulator: integrators, energy, contact models, sensors, rates, divergence."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import context

from impctl.controllers.base import Command, Controller
from impctl.dynamics import RobotDynamics
from impctl.exceptions import ImpctlError, SimulationDiverged
from impctl.model import load_robot
from impctl.references import ConstantReference
from impctl.sim.contact import FreeSpace, MassSpringDamperPlane, SpringDamperPlane
from impctl.sim.integrators import rk4
from impctl.sim.plant import Plant
from impctl.sim.sensors import ForceTorqueSensor, JointStateSensor, LowPass
from impctl.sim.simulator import Simulator, check_timesteps


class ZeroTorque(Controller):
    requires_model = False

    def step(self, t, q, v, setpoint, wrench):
        return Command(np.zeros(self.context.nv), {})


class ConstantTorque(Controller):
    requires_model = False

    def __init__(self, ctx, tau):
        super().__init__(ctx)
        self.tau = np.asarray(tau, float)

    def step(self, t, q, v, setpoint, wrench):
        return Command(self.tau, {"tau_cmd": self.tau})


@pytest.fixture(scope="module")
def ur10():
    return load_robot("ur10")


def energy(dyn, q, v):
    return dyn.kinetic_energy(q, v) + dyn.potential_energy(q)


@pytest.mark.parametrize("integrator,dt,tol", [("semi_implicit_euler", 1e-4, 2e-3), ("rk4", 1e-3, 1e-7)])
def test_free_frictionless_plant_conserves_energy(ur10, integrator, dt, tol):
    ref = ConstantReference(ur10.q_home)
    sim = Simulator(Plant(ur10), FreeSpace(), physics_dt_s=dt, control_dt_s=dt * 10, integrator=integrator)
    q0 = ur10.q_home + 0.3
    traj = sim.run(
        ZeroTorque(context(ur10, ref)), ref, q0, np.full(6, 0.5), duration_s=0.5, rng=np.random.default_rng(0)
    )
    dyn = RobotDynamics(ur10)
    e = np.array([energy(dyn, q, v) for q, v in zip(traj.q, traj.v)])
    ke_max = max(dyn.kinetic_energy(q, v) for q, v in zip(traj.q, traj.v))  # the arm falls: ~170 J
    assert traj.status == "ok"
    drift = np.abs(e - e[0]).max() / ke_max
    assert drift < tol, drift


def test_rk4_is_fourth_order(ur10):
    """Halving h divides RK4's one-interval error by ~16 (order 4)."""
    plant = Plant(ur10)
    tau = np.zeros(6)

    def accel(q, v):
        return plant.acceleration(q, v, tau).copy()

    q0, v0 = ur10.q_home + 0.2, np.full(6, 0.8)

    def simulate(h, T=0.2):
        q, v = q0.copy(), v0.copy()
        for _ in range(int(round(T / h))):
            q, v = rk4(ur10.model, q, v, accel, h)
        return q, v

    q_ref, _ = simulate(0.2 / 512)
    errs = [np.linalg.norm(simulate(h)[0] - q_ref) for h in (0.2 / 16, 0.2 / 32, 0.2 / 64)]
    ratios = [errs[i] / errs[i + 1] for i in range(2)]
    for r in ratios:
        assert 12 < r < 20, ratios


def test_spring_plane_pushes_never_pulls():
    plane = SpringDamperPlane(1000.0, 100.0, [0, 0, 0], [0, 0, 2.0])
    np.testing.assert_allclose(plane.force(np.array([0, 0, -0.01]), np.zeros(3)), [0, 0, 10.0])
    # moving out fast: damping would pull, the clip keeps it at zero
    np.testing.assert_allclose(plane.force(np.array([0, 0, -0.001]), np.array([0, 0, 1.0])), 0.0)
    np.testing.assert_allclose(plane.force(np.array([0, 0, 0.01]), np.zeros(3)), 0.0)


def test_moving_plane_is_underdamped_mass_spring():
    plane = MassSpringDamperPlane(2.0, 1000.0, 20.0, [0, 0, 0], [0, 0, 1], contact_stiffness_npm=1e5)
    assert plane.damping_ratio == pytest.approx(20.0 / (2 * np.sqrt(2000.0)))
    # a fixed tool 1 cm into the rest surface: the plane is pushed back and rings before settling
    x = np.array([0.0, 0.0, -0.01])
    s = []
    for _ in range(30000):
        plane.advance(1e-4, plane.force(x, np.zeros(3)))
        s.append(plane.s)
    s = np.array(s)
    # equilibrium: series springs, s = Kc δ /(Kc + kp) with δ = 0.01
    assert s[-1] == pytest.approx(1e5 * 0.01 / (1e5 + 1000.0), rel=0.02)
    assert s.max() > 1.2 * s[-1]  # overshoot: under-damped


def test_timestep_ratio_must_be_integer():
    assert check_timesteps(0.001, 0.008) == 8
    with pytest.raises(
        ImpctlError,
        match=r"control_dt \(0\.0025 s\) must be an integer multiple of physics_dt \(0\.001 s\); their ratio is 2\.5",
    ):
        check_timesteps(0.001, 0.0025)
    with pytest.raises(ImpctlError, match="time steps must be > 0 s"):
        check_timesteps(0.0, 0.001)


def test_zero_order_hold_and_torque_limits(ur10):
    ref = ConstantReference(ur10.q_home)
    big = np.array([1000.0, 0, 0, 0, 0, 0])
    sim = Simulator(Plant(ur10, torque_limit_nm=ur10.effort_limit), physics_dt_s=1e-3, control_dt_s=4e-3)
    traj = sim.run(
        ConstantTorque(context(ur10, ref), big),
        ref,
        ur10.q_home,
        duration_s=0.04,
        rng=np.random.default_rng(0),
    )
    assert len(traj) == 10
    np.testing.assert_allclose(traj.tau[:, 0], 330.0)  # UR10 shoulder limit
    np.testing.assert_allclose(traj.info["tau_cmd"][:, 0], 1000.0)


def test_divergence_ends_trial_and_keeps_data(ur10):
    ref = ConstantReference(ur10.q_home)
    sim = Simulator(Plant(ur10), velocity_bound_radps=5.0)
    huge = np.full(6, 5e4)
    traj = sim.run(
        ConstantTorque(context(ur10, ref), huge),
        ref,
        ur10.q_home,
        duration_s=1.0,
        rng=np.random.default_rng(0),
    )
    assert traj.status == "diverged"
    assert 0 < len(traj) < 1000
    assert "exceeds 5 rad/s" in traj.message
    sim_raise = Simulator(Plant(ur10), velocity_bound_radps=5.0, divergence="raise")
    with pytest.raises(SimulationDiverged):
        sim_raise.run(
            ConstantTorque(context(ur10, ref), huge),
            ref,
            ur10.q_home,
            duration_s=1.0,
            rng=np.random.default_rng(0),
        )


def test_sensors_are_seeded_and_filtered():
    s1, s2 = ForceTorqueSensor(0.5), ForceTorqueSensor(0.5)
    s1.reset(np.random.default_rng(3))
    s2.reset(np.random.default_rng(3))
    w = np.zeros(6)
    np.testing.assert_array_equal(s1.measure(w), s2.measure(w))
    uni = ForceTorqueSensor(0.01, noise="uniform")
    uni.reset(np.random.default_rng(0), 2000)
    samples = np.array([uni.measure(w)[:3] for _ in range(2000)])
    assert np.abs(samples).max() <= 0.01
    assert samples.std() == pytest.approx(0.01 / np.sqrt(3), rel=0.1)
    lp = LowPass(10.0, 1e-3, 1)
    lp(np.zeros(1))
    out = [lp(np.ones(1))[0] for _ in range(16)]
    # first-order step response: 1 − e^{−2π f_c t}; after 1/(2π f_c) ≈ 15.9 ms → 63 %
    assert out[15] == pytest.approx(1 - np.exp(-2 * np.pi * 10 * 0.016), rel=1e-6)
    js = JointStateSensor(2, 2, 0.01, 0.0)
    js.reset(np.random.default_rng(0))
    q, v = js.measure(np.zeros(2), np.ones(2))
    assert np.any(q != 0) and np.all(v == 1)


def test_contact_wrench_enters_dynamics_at_tool(ur10):
    """A wall force at the tool shows up in the joint accelerations as Jᵀf."""
    plant = Plant(ur10)
    dyn = RobotDynamics(ur10)
    q, v, tau = ur10.q_home + 0.1, np.zeros(6), np.zeros(6)
    pos, vel, rot = plant.contact_point_state(q, v)
    f = np.array([3.0, -2.0, 10.0])
    a = plant.acceleration(q, v, tau, f, rot).copy()
    J = dyn.frame_jacobian(q, "tool0")
    expected = dyn.forward_dynamics(q, v, tau + J[:3].T @ f)
    np.testing.assert_allclose(a, expected, atol=1e-9)


def test_measured_joint_state_is_logged_beside_the_truth(ur10):
    ref = ConstantReference(ur10.q_home)
    sensor = JointStateSensor(6, 6, position_noise_rad=1e-3, velocity_noise_radps=1e-2)
    sim = Simulator(Plant(ur10), joint_sensor=sensor)
    traj = sim.run(ZeroTorque(context(ur10, ref)), ref, ur10.q_home, duration_s=0.05, rng=np.random.default_rng(0))
    noise = traj.q_measured - traj.q
    assert noise.std() == pytest.approx(1e-3, rel=0.2)
    assert (traj.v_measured - traj.v).std() == pytest.approx(1e-2, rel=0.2)
    exact = Simulator(Plant(ur10)).run(ZeroTorque(context(ur10, ref)), ref, ur10.q_home, duration_s=0.05,
                                       rng=np.random.default_rng(0))
    assert exact.q_measured is exact.q and "q_measured" not in exact.info
