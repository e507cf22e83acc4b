"""Plant effects between the controller and the robot, each against a closed-form expectation:
actuation/sensing delay, first-order actuator lag, velocity from differentiated position, URDF
joint damping, implicit friction."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import context

from impctl.controllers.base import Command, Controller
from impctl.controllers.joint import GravityCompensatedPD
from impctl.exceptions import ImpctlError
from impctl.friction import Exponential, ViscousCoulomb
from impctl.model import load_robot
from impctl.references import ConstantReference
from impctl.sim.actuators import Actuator, DelayLine
from impctl.sim.plant import Plant
from impctl.sim.sensors import JointStateSensor
from impctl.sim.simulator import Simulator

ROTOR_URDF = """<?xml version="1.0"?>
<robot name="rotor">
  <link name="base"/>
  <joint name="j" type="revolute">
    <parent link="base"/><child link="rotor"/>
    <axis xyz="0 0 1"/>
    <limit lower="-100" upper="100" velocity="1000" effort="1000"/>
    {dynamics}
  </joint>
  <link name="rotor">
    <inertial><origin xyz="0 0 0"/><mass value="1.0"/>
      <inertia ixx="{inertia}" ixy="0" ixz="0" iyy="{inertia}" iyz="0" izz="{inertia}"/></inertial>
  </link>
</robot>
"""


def rotor(tmp_path, inertia=0.01, damping=None):
    """A 1-DoF rotor about the vertical axis (no gravity torque): I q̈ = τ − b q̇."""
    dyn = "" if damping is None else f'<dynamics damping="{damping}" friction="0"/>'
    path = tmp_path / f"rotor_{inertia}_{damping}.urdf"
    path.write_text(ROTOR_URDF.format(inertia=inertia, dynamics=dyn))
    return load_robot(str(path))


class Schedule(Controller):
    """Open-loop torque: tau(k) from a table."""

    requires_model = False

    def __init__(self, ctx, table):
        super().__init__(ctx)
        self.table = np.asarray(table, float)
        self.k = 0

    def reset(self):
        self.k = 0

    def step(self, t, q, v, setpoint, wrench):
        tau = self.table[min(self.k, len(self.table) - 1)]
        self.k += 1
        return Command(tau, {"v_seen": v.copy()})


def test_delay_line_and_actuator_validation():
    line = DelayLine(2)
    assert [line(x) for x in (5, 6, 7, 8)] == [5, 5, 5, 6]  # primed with the first value
    assert DelayLine(0)(3) == 3
    with pytest.raises(ImpctlError, match="whole number of control periods >= 0"):
        DelayLine(-1)
    with pytest.raises(ImpctlError, match="must be > 0 Hz or null"):
        Actuator(2, 0, 0.0)


@pytest.mark.parametrize("delay", [1, 3])
def test_actuation_delay_shifts_the_applied_torque_by_whole_periods(tmp_path, delay):
    robot = rotor(tmp_path)
    ref = ConstantReference([0.0])
    table = np.sin(np.arange(50) * 0.3)[:, None]
    sim = Simulator(Plant(robot), physics_dt_s=5e-4, control_dt_s=1e-3, actuator=Actuator(1, delay))
    tr = sim.run(Schedule(context(robot, ref), table), ref, [0.0], duration_s=0.05, rng=np.random.default_rng(0))
    applied = tr.info["tau_applied"][:, 0]
    np.testing.assert_array_equal(applied[delay:], table[: 50 - delay, 0])
    np.testing.assert_array_equal(applied[:delay], table[0, 0])  # held first command
    np.testing.assert_array_equal(tr.tau[:, 0], table[:, 0])  # the log keeps the command


def _dominant_root(inertia, kp, kd, tau_s):
    """Root of I s² + (K_d s + K_p) e^{−s τ} = 0 nearest the undelayed one (Newton)."""
    s = complex(-kd / (2 * inertia), np.sqrt(kp / inertia - (kd / (2 * inertia)) ** 2))
    for _ in range(50):
        e = np.exp(-s * tau_s)
        f = inertia * s * s + (kd * s + kp) * e
        df = 2 * inertia * s + kd * e - tau_s * (kd * s + kp) * e
        s -= f / df
    return s


def _decay_and_frequency(t, q):
    """σ (1/s, < 0 decays) and ω_d (rad/s) from the successive maxima of a decaying oscillation."""
    i = np.nonzero((q[1:-1] > q[:-2]) & (q[1:-1] >= q[2:]) & (q[1:-1] > 0))[0] + 1
    # parabolic refinement of each peak's time and height
    y0, y1, y2 = q[i - 1], q[i], q[i + 1]
    dt = t[1] - t[0]
    off = 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2)
    tp = t[i] + off * dt
    yp = y1 - 0.25 * (y0 - y2) * off
    period = np.diff(tp)
    sigma = np.log(yp[1:] / yp[:-1]) / period
    return float(np.mean(sigma[:4])), float(2 * np.pi / np.mean(period[:4]))


@pytest.mark.parametrize("delay", [0, 1, 3])
def test_delayed_pd_loop_matches_the_delay_differential_equation(tmp_path, delay):
    """I q̈ = −K_p q(t−τ) − K_d q̇(t−τ): the measured decay and frequency are the dominant root of
    I s² + (K_d s + K_p) e^{−sτ} = 0 with τ = (d + ½) T (d actuation periods plus the zero-order
    hold's half period). ζ = 0.3, ω_n = 100 rad/s, T = 1 ms. Measured (d = 0, 1, 3): σ = −28.4,
    −24.3, −12.8 1/s against −28.3, −24.1, −12.6 predicted; ω_d = 97.4, 101.5, 107.9 rad/s against
    97.5, 101.5, 107.9. Without the half period (τ = dT) the prediction is 6-25 % off in σ."""
    inertia, kp, kd, T = 0.01, 100.0, 0.6, 1e-3
    robot = rotor(tmp_path, inertia)
    ref = ConstantReference([0.0])
    ctrl = GravityCompensatedPD(context(robot, ref, model=None, duration_s=0.4), kp=kp, kd=kd)
    sim = Simulator(Plant(robot), physics_dt_s=T / 20, control_dt_s=T, actuator=Actuator(1, delay))
    tr = sim.run(ctrl, ref, [0.1], duration_s=0.4, rng=np.random.default_rng(0))
    sigma, omega = _decay_and_frequency(tr.t, tr.q[:, 0])
    s = _dominant_root(inertia, kp, kd, (delay + 0.5) * T)
    s0 = _dominant_root(inertia, kp, kd, 0.0)
    assert sigma == pytest.approx(s.real, rel=0.02), (sigma, s.real, s0.real)
    assert omega == pytest.approx(s.imag, rel=0.005), (omega, s.imag)
    if delay == 3:
        assert sigma > 0.5 * s0.real  # the delay halves the decay rate: far above the tolerance


def test_sensing_delay_delivers_old_measurements(tmp_path):
    robot = rotor(tmp_path)
    ref = ConstantReference([0.0])
    table = np.full((40, 1), 0.05)
    runs = {}
    for d in (0, 2):
        sim = Simulator(Plant(robot), physics_dt_s=1e-3, control_dt_s=1e-3, sensing_delay_steps=d)
        runs[d] = sim.run(Schedule(context(robot, ref), table), ref, [0.0], duration_s=0.04, rng=np.random.default_rng(0))
    np.testing.assert_array_equal(runs[2].info["v_seen"][2:], runs[0].info["v_seen"][:-2])
    np.testing.assert_array_equal(runs[2].info["v_seen"][:2], 0.0)  # the state at t = 0, twice
    np.testing.assert_array_equal(runs[2].v, runs[0].v)  # open loop: the plant is unchanged


def test_first_order_actuator_lag_step_response(tmp_path):
    """Torque step τ0 at t1 through τ̇_a = ω_b (τ_c − τ_a) into a free rotor:
    v(t) = (τ0/I) (s − (1 − e^{−ω_b s})/ω_b), s = t − t1; the applied torque settles at τ0."""
    inertia, tau0, fb = 0.01, 0.1, 20.0
    wb = 2 * np.pi * fb
    robot = rotor(tmp_path, inertia)
    ref = ConstantReference([0.0])
    table = np.zeros((400, 1))
    table[10:] = tau0
    h, T = 1e-5, 1e-3
    sim = Simulator(Plant(robot), physics_dt_s=h, control_dt_s=T, actuator=Actuator(1, 0, fb))
    tr = sim.run(Schedule(context(robot, ref), table), ref, [0.0], duration_s=0.4, rng=np.random.default_rng(0))
    s = tr.t[11:] - 10 * T  # samples after the step started acting
    v_pred = tau0 / inertia * (s - (1 - np.exp(-wb * s)) / wb)
    np.testing.assert_allclose(tr.v[11:, 0], v_pred, rtol=0, atol=2e-3 * v_pred.max())
    # mean applied torque over period n (exact average of the exponential over the period)
    n = np.arange(10, 400)
    a, b = (n - 10) * T, (n - 9) * T
    mean_pred = tau0 * (1 - (np.exp(-wb * a) - np.exp(-wb * b)) / (wb * T))
    np.testing.assert_allclose(tr.info["tau_applied"][10:, 0], mean_pred, atol=1e-3 * tau0)
    assert tr.info["tau_applied"][-1, 0] == pytest.approx(tau0, rel=1e-9)  # steady state
    # without a lag the same step gives v = τ0 s / I: the lag costs τ0/(I ω_b) of velocity
    assert tau0 / inertia * s[-1] - tr.v[-1, 0] == pytest.approx(tau0 / (inertia * wb), rel=0.01)


@pytest.mark.parametrize("cutoff", [None, 40.0])
def test_differentiated_velocity_gain_and_phase(cutoff):
    """q_k = A sin(ω k T): v_k = LP((q_k − q_{k−1})/T) is A ω |H| cos(ω k T + arg H) with
    H = (1 − e^{−iωT})/(iωT) · α/(1 − (1 − α) e^{−iωT}), α = 1 − e^{−2π f_c T}."""
    T, w, A = 8e-3, 2 * np.pi * 5.0, 0.2
    sensor = JointStateSensor(1, 1, velocity="differentiated", dt_s=T, velocity_cutoff_hz=cutoff)
    sensor.reset(np.random.default_rng(0), 1000)
    k = np.arange(1000)
    vm = np.array([sensor.measure(np.array([A * np.sin(w * T * i)]), np.zeros(1))[1][0] for i in k])
    z1 = np.exp(-1j * w * T)
    alpha = 1.0 if cutoff is None else 1 - np.exp(-2 * np.pi * cutoff * T)
    H = (1 - z1) / (1j * w * T) * alpha / (1 - (1 - alpha) * z1)
    tail = k > 200
    basis = np.stack([np.sin(w * T * k[tail]), np.cos(w * T * k[tail])], 1)
    (c_s, c_c), *_ = np.linalg.lstsq(basis, vm[tail], rcond=None)
    # v = Im(iωA H e^{iωt}) = Aω|H| cos(ωt + φ) = Aω|H| (cos φ cos ωt − sin φ sin ωt)
    measured = complex(c_c, -c_s) / (A * w)
    assert abs(measured) == pytest.approx(abs(H), rel=1e-6)
    assert np.angle(measured) == pytest.approx(np.angle(H), abs=1e-6)
    assert np.angle(H) < -w * T / 2 + 1e-12  # at least the half-sample lag of the difference


def test_differentiated_velocity_options_are_checked():
    with pytest.raises(ImpctlError, match="has no effect when the velocity is differentiated"):
        JointStateSensor(2, 2, 0.0, 0.01, velocity="differentiated", dt_s=1e-3)
    with pytest.raises(ImpctlError, match="applies only to velocity: differentiated"):
        JointStateSensor(2, 2, velocity_cutoff_hz=10.0)


@pytest.mark.parametrize("damping_on", [True, False])
@pytest.mark.parametrize("mode", ["implicit", "explicit"])
def test_urdf_joint_damping_free_decay(tmp_path, damping_on, mode):
    """I q̈ = −b q̇ (URDF <dynamics damping>): the implicit update gives exactly
    v_k = v0 / (1 + h b / I)^k, the explicit one v0 (1 − h b / I)^k; both tend to v0 e^{−b t / I}.
    Switched off, v stays v0."""
    inertia, b, h = 0.01, 0.05, 1e-4
    robot = rotor(tmp_path, inertia, damping=b)
    ref = ConstantReference([0.0])
    plant = Plant(robot, joint_damping=damping_on, friction_integration=mode)
    sim = Simulator(plant, physics_dt_s=h, control_dt_s=h)
    tr = sim.run(Schedule(context(robot, ref), np.zeros((1, 1))), ref, [0.0], [2.0], duration_s=0.5,
                 rng=np.random.default_rng(0))
    k = np.arange(len(tr))
    if damping_on:
        factor = 1 / (1 + h * b / inertia) if mode == "implicit" else 1 - h * b / inertia
        np.testing.assert_allclose(tr.v[:, 0], 2.0 * factor**k, rtol=1e-10)
        np.testing.assert_allclose(tr.v[:, 0], 2.0 * np.exp(-b / inertia * tr.t), rtol=2e-3)
    else:
        np.testing.assert_allclose(tr.v[:, 0], 2.0, rtol=1e-12)


def test_implicit_friction_is_stable_where_explicit_diverges(tmp_path):
    """Viscous b = 100 N·m·s/rad on I = 0.01 kg·m² at h = 1 ms: the explicit factor 1 − h b/I = −9
    diverges; the implicit one 1/(1 + h b/I) = 1/11 decays. Under a constant torque τ0 the
    implicit run settles at the closed-form steady state τ0 = b v + h_c tanh(v/v_s)."""
    inertia = 0.01
    robot = rotor(tmp_path, inertia)
    fr = ViscousCoulomb(viscous=[100.0], coulomb=[2.0], smoothing_velocity=0.01)
    ref = ConstantReference([0.0])
    table = np.full((1, 1), 12.0)
    out = {}
    for mode in ("explicit", "implicit"):
        sim = Simulator(Plant(robot, friction=fr, friction_integration=mode), physics_dt_s=1e-3, control_dt_s=1e-3)
        out[mode] = sim.run(Schedule(context(robot, ref), table), ref, [0.0], duration_s=0.3, rng=np.random.default_rng(0))
    assert out["explicit"].status == "diverged"
    assert out["implicit"].status == "ok"
    from scipy.optimize import brentq

    v_ss = brentq(lambda v: 100.0 * v + 2.0 * np.tanh(v / 0.01) - 12.0, 0.0, 1.0)
    assert out["implicit"].v[-1, 0] == pytest.approx(v_ss, rel=1e-9)


def test_ur10_with_table_i_friction_runs_at_1ms_without_armature():
    """Roveda Table I friction on the bare example-robot-data UR10 (wrist M66 ≈ 5.7e-4 kg·m²),
    physics and control at 1 ms, gravity-compensated PD hold with a small joint-space push:
    implicit friction stays bounded; the explicit update diverges within a few steps."""
    ur10 = load_robot("ur10")
    assert not ur10.armature.any()
    ref = ConstantReference(ur10.q_home + 0.05)
    out = {}
    for mode in ("explicit", "implicit"):
        ctrl = GravityCompensatedPD(context(ur10, ref, duration_s=0.5), kp=[800, 800, 400, 50, 50, 20], kd=[40, 40, 20, 2, 2, 1])
        sim = Simulator(Plant(ur10, friction=Exponential.roveda_table_i(), friction_integration=mode))
        out[mode] = sim.run(ctrl, ref, ur10.q_home, duration_s=0.5, rng=np.random.default_rng(0))
    assert out["explicit"].status == "diverged" and len(out["explicit"]) < 50
    tr = out["implicit"]
    assert tr.status == "ok"
    assert np.abs(tr.v).max() < 2.0


def test_quickstart_with_actuation_delay_of_1_and_3_periods():
    """The quickstart (UR10 pressing a 5000 N/m wall through K_z = 500 N/m) with d = 0, 1, 3:
    the delay shifts the applied torque by exactly d periods and leaves the statics alone — the
    force still settles at the series-spring value K_z k_w/(K_z + k_w)·0.022 m = 10.0 N. The
    transient is measured, not predicted here (benchmarks/plant_effects.py prints it): the first
    force peak after contact falls from 9.83 N (d = 0) to 9.14 N (d = 1) and 8.01 N (d = 3)."""
    from impctl.experiment import run_scenario
    from impctl.scenario import load_scenario

    f_series = 500.0 * 5000.0 / 5500.0 * 0.022
    peaks = {}
    for d in (0, 1, 3):
        sc = load_scenario("quickstart", [f"plant.actuation_delay_steps={d}", "outputs.plots=false", "outputs.viewer=false"])
        res = run_scenario(sc)
        tr = res.trajectories[""]
        assert res.summary["status"] == "ok"
        assert res.summary["metrics"]["force_final_n"] == pytest.approx(f_series, abs=0.1)
        if d:
            np.testing.assert_array_equal(tr.info["tau_applied"][d:], tr.tau[:-d])
        f = tr.wrench_true[:, 2]
        first = np.argmax(f > 0.5)
        window = f[first : first + 150]
        peaks[d] = window.max()
    assert peaks[0] > peaks[1] > peaks[3]


@pytest.mark.parametrize(
    "setting,path",
    [
        ("plant.actuation_delay_steps=-1", "plant.actuation_delay_steps"),
        ("plant.sensing_delay_steps=1.5", "plant.sensing_delay_steps"),
        ("plant.actuator_bandwidth_hz=0", "plant.actuator_bandwidth_hz"),
        ("plant.joint_damping=yes", "plant.joint_damping"),
        ("plant.sensors.joint_velocity_cutoff_hz=50", "plant.sensors.joint_velocity_cutoff_hz"),
        ("simulation.friction_integration=backward", "simulation.friction_integration"),
    ],
)
def test_plant_effect_keys_are_validated_with_their_path(setting, path):
    from impctl.exceptions import ScenarioError
    from impctl.scenario import load_scenario

    with pytest.raises(ScenarioError) as err:
        load_scenario("quickstart", [setting])
    assert path in str(err.value)


def test_scenario_keys_reach_the_simulator():
    from impctl.scenario import build, load_scenario

    exp = build(load_scenario("quickstart", [
        "plant.actuation_delay_steps=2", "plant.sensing_delay_steps=1", "plant.actuator_bandwidth_hz=30",
        "plant.sensors.joint_velocity=differentiated", "plant.sensors.joint_velocity_cutoff_hz=50",
        "simulation.friction_integration=explicit",
    ]))
    sim = exp.simulator
    assert (sim.actuator.delay_steps, sim.actuator.bandwidth_hz, sim._sense_line.delay) == (2, 30.0, 1)
    assert sim.joint_sensor.differentiated and sim.plant.friction_integration == "explicit"
    tr = sim.run(exp.controller, exp.reference, exp.q0, duration_s=0.2, rng=np.random.default_rng(0))
    assert tr.status == "ok" and tr.metadata["actuation_delay_steps"] == 2
