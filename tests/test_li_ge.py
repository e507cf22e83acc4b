"""Li/Ge NN learning impedance control and the [16] baseline (impctl.controllers/learning.li_ge).

The closed-loop tests run 10 trials of section 4 at 1 kHz (≈ 1 s each run); the 30-trial
acceptance figures are printed by benchmarks/li_ge_reproduction.py.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from impctl import registry
from impctl.controllers.base import ControllerContext
from impctl.controllers.li_ge import (
    LiGeHighGainBaseline,
    LiGeNNImpedance,
    LiGeNNImpedanceJoint,
    impedance_factors,
    li_ge_effective_gain,
    li_ge_increments,
)
from impctl.exceptions import ImpctlError, InvalidGains
from impctl.learning.base import LearnerContext
from impctl.learning.li_ge import LiGeHighGainLearner, LiGeNNLearner
from impctl.learning.runner import StopRule, run_trials
from impctl.model import load_robot
from impctl.references import QuinticReference
from impctl.sim.contact import FreeSpace, SpringDamperPlane
from impctl.sim.plant import Plant
from impctl.sim.sensors import ForceTorqueSensor
from impctl.sim.simulator import Simulator

Q0 = np.array([-np.pi / 3, 2 * np.pi / 3])
DT = 1e-3
ENGINEERED_CTRL = dict(centres="trajectory", switching="saturation", boundary_layer_radps=0.5)
ENGINEERED_LEARN = dict(law="previous", lead_steps=5, q_filter_cutoff_hz=20.0, gain_bound=1.0)


def contexts(reference=None, q0=Q0, n=2, tool="ee", duration=1.0, robot="planar_2dof"):
    reference = reference or QuinticReference([0.2, 0.0, 0.0], [0.3, 0.0, 0.0], 1.0, space="cartesian")
    steps = int(round(duration / DT))
    ctx = ControllerContext(
        model=None,
        friction=None,
        control_dt_s=DT,
        tool_frame=tool,
        reference=reference,
        duration_s=duration,
        n_steps=steps,
        nq=n,
        nv=n,
        q0=q0,
        kinematics=load_robot(robot, tool_frame=tool) if robot else None,
    )
    lctx = LearnerContext(
        model=None,
        control_dt_s=DT,
        n_steps=steps,
        nq=n,
        nv=n,
        reference=reference,
        tool_frame=tool,
        duration_s=duration,
        rng=np.random.default_rng(0),
    )
    return ctx, lctx


def learn(
    controller,
    learner,
    trials,
    contact=False,
    gravity=(0.0, 0.0, -9.81),
    robot="planar_2dof",
    tool="ee",
    duration=1.0,
):
    plant_robot = load_robot(robot, tool_frame=tool, gravity_mps2=gravity)
    plant = Plant(plant_robot, torque_limit_nm=plant_robot.effort_limit, contact_frame=tool)
    if contact:
        env = SpringDamperPlane(2.0, 0.0, [0.2, 0.0, 0.0], [-1.0, 0.0, 0.0])
        sensor = ForceTorqueSensor(noise_n=0.01, noise="uniform", dt_s=DT)
    else:
        env, sensor = FreeSpace(), ForceTorqueSensor(dt_s=DT)
    sim = Simulator(plant, env, physics_dt_s=DT, control_dt_s=DT, force_sensor=sensor)
    q0 = controller.context.q0

    def run_trial(k, rng, trial_rng):
        scale = float(trial_rng.uniform(1.0, 1.5)) if contact else 1.0
        return sim.run(
            controller,
            controller.context.reference,
            q0,
            duration_s=duration,
            rng=rng,
            env_stiffness_scale=scale,
        )

    return run_trials(
        run_trial,
        controller,
        learner,
        StopRule(max_trials=trials),
        seed=0,
        trial_metrics=lambda tr: {},
        retain=lambda k, best: {1, trials},
    )


def w_curve(result):
    return np.array([t["impedance_error_max_nm"] for t in result.trials])


# --- pieces ---------------------------------------------------------------------------------------
def test_registered_names():
    assert {"li_ge_nn", "li_ge_nn_joint", "li_ge_high_gain", "li_ge_high_gain_joint"} <= set(
        registry.names("controller")
    )
    assert {"li_ge_nn", "li_ge_high_gain"} <= set(registry.names("learner"))
    assert registry.lookup("controller", "li_ge_nn").requires_model is False


def test_impedance_factors_solve_eq_11():
    md, cd, gd = np.full(2, 0.1), np.full(2, 8.0), np.full(2, 8.0)
    for root in ("small", "large"):
        lam, gam = impedance_factors(md, cd, gd, root)
        np.testing.assert_allclose(lam + gam, cd / md, rtol=1e-12)
        np.testing.assert_allclose(lam * gam, gd / md, rtol=1e-12)
    lam, gam = impedance_factors(md, cd, gd, "small")
    np.testing.assert_allclose(lam, 40 - np.sqrt(1520), rtol=1e-12)  # 1.0128 1/s
    with pytest.raises(InvalidGains, match="real"):
        impedance_factors(md, np.full(2, 0.5), gd)


def test_desired_joint_motion_reproduces_the_cartesian_reference():
    ctx, _ = contexts()
    ctrl = LiGeNNImpedance(ctx)
    q_d, qd_d, qdd_d = ctrl.desired_joint_motion()
    np.testing.assert_allclose(q_d[0], Q0, atol=1e-10)  # resetting condition: q(0) = q_d(0)
    robot = load_robot("planar_2dof")
    model, data = robot.model, robot.create_data()
    fid = robot.frame_id("ee")
    pos, vel, _ = ctx.reference.sample_many(np.arange(1000) * DT)
    for i in (0, 250, 500, 999):
        pin.forwardKinematics(model, data, q_d[i], qd_d[i])
        pin.updateFramePlacement(model, data, fid)
        np.testing.assert_allclose(data.oMf[fid].translation[:2], pos[i, :2], atol=1e-10)
        v = pin.getFrameVelocity(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).linear
        np.testing.assert_allclose(v[:2], vel[i, :2], atol=1e-10)
    # q̈_d against central differences of q̇_d
    fd = (qd_d[2:] - qd_d[:-2]) / (2 * DT)
    np.testing.assert_allclose(qdd_d[1:-1], fd, atol=2e-3 * np.abs(qdd_d).max())


def test_force_enters_with_the_papers_sign():
    # The wall pushes the robot with h = (-1, 0, 0) N: the robot exerts f = +1 N along x on it.
    # Joint-space f̂ = J^T (1, 0, 0); w = M_d ë + C_d ė + G_d e − f̂ = −f̂ at rest on the reference,
    # and the torque gains +f̂ (eq. (17)).
    ctx, _ = contexts()
    ctrl = LiGeNNImpedance(ctx)
    robot = load_robot("planar_2dof")
    data = robot.create_data()
    J = pin.computeFrameJacobian(
        robot.model, data, Q0, robot.frame_id("ee"), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    )
    f_joint = J[:3].T @ np.array([1.0, 0.0, 0.0])
    setpoint = ctx.reference.sample(0.0)
    ctrl.reset()
    tau0, _ = ctrl.step(0.0, Q0, np.zeros(2), setpoint, np.zeros(6))
    tau0 = tau0.copy()
    ctrl.reset()
    tau1, info = ctrl.step(0.0, Q0, np.zeros(2), setpoint, np.array([-1.0, 0, 0, 0, 0, 0]))
    np.testing.assert_allclose(info["impedance_error"], -f_joint, atol=1e-9)
    np.testing.assert_allclose(tau1 - tau0, f_joint, atol=1e-9)


def test_increments_change_the_torque_by_gamma_times_zbar():
    rng = np.random.default_rng(5)
    N, n, p = 4, 2, 10
    xi_m, xi_c, xi_g = rng.uniform(0, 1, (N, p)), rng.uniform(0, 1, (N, p)), rng.uniform(0, 1, (N, p))
    zbar, qdd_r, qd_r = rng.normal(size=(N, n)), rng.normal(size=(N, n)), rng.normal(size=(N, n))
    s = np.array([1 / 0.33, 1 / 0.2])
    d_m, d_c, d_g, d_b = li_ge_increments(
        xi_m, xi_c, xi_g, zbar, qdd_r, qd_r, np.sign(zbar), s, 2 * s, 3 * s, 1.5
    )
    gamma = li_ge_effective_gain(xi_m, xi_c, xi_g, qdd_r, qd_r, s, 2 * s, 3 * s)
    for i in range(N):
        dtau = (d_m[i] @ xi_m[i]) @ qdd_r[i] + (d_c[i] @ xi_c[i]) @ qd_r[i] + d_g[i] @ xi_g[i]
        np.testing.assert_allclose(dtau, gamma[i] * zbar[i], rtol=1e-12)  # + sign: the derived law
        assert np.all(d_b[i] >= 0)  # Lᵀz̄ = ‖z̄‖₁ φ ≥ 0


def test_current_law_in_the_step_equals_the_vectorised_law():
    ctx, lctx = contexts()
    ctrl = LiGeNNImpedance(ctx, centres="trajectory", switching="saturation")
    learner = LiGeNNLearner(lctx)  # law "current": eq. (23) inside the step, from zero profiles
    learn(ctrl, learner, 1)
    r = ctrl.records
    d_m, d_c, d_g, d_b = li_ge_increments(
        r["xi_m"],
        r["xi_c"],
        r["xi_g"],
        r["zbar"],
        r["qdd_r"],
        r["qd_r"],
        r["switch"],
        learner.s_m_inv,
        learner.s_c_inv,
        learner.s_g_inv,
        learner.s_b_inv,
    )
    np.testing.assert_allclose(learner.profiles["theta_g"], d_g, atol=1e-12)
    np.testing.assert_allclose(learner.profiles["theta_m"], d_m, atol=1e-12)
    np.testing.assert_allclose(learner.profiles["b_hat"], d_b, atol=1e-12)
    assert np.abs(d_g).max() > 0


# --- closed loop ------------------------------------------------------------------------------------
@pytest.mark.parametrize("contact", [False, True])
def test_engineered_nn_learning_drives_the_impedance_error_down(contact):
    ctx, lctx = contexts()
    ctrl = LiGeNNImpedance(ctx, **ENGINEERED_CTRL)
    learner = LiGeNNLearner(lctx, **ENGINEERED_LEARN)
    result = learn(ctrl, learner, 10, contact=contact)
    w = w_curve(result)
    assert result.status == "ok"
    assert w[0] > 0.5  # N m: trial 1 is far from the target impedance
    assert w[-1] <= 0.1 * w[0]  # the acceptance threshold, already at k = 10 (30 in the benchmark)
    assert w[-1] < w[3] < w[0]


def test_nn_does_not_chatter_where_the_baseline_does():
    ctx, lctx = contexts()
    nn = learn(LiGeNNImpedance(ctx, **ENGINEERED_CTRL), LiGeNNLearner(lctx, **ENGINEERED_LEARN), 10)
    ctx, lctx = contexts()
    base = learn(LiGeHighGainBaseline(ctx), LiGeHighGainLearner(lctx), 10)
    tv_nn = nn.trials[-1]["torque_total_variation_nm"]
    tv_base = base.trials[-1]["torque_total_variation_nm"]
    assert tv_nn <= 0.5 * tv_base
    assert nn.trials[-1]["impedance_error_max_nm"] < base.trials[-1]["impedance_error_max_nm"]
    # the baseline's learned bounds only grow (k̂ᵏ = k̂ᵏ⁻¹ + L|z̄|ψ)
    assert base.trials[-1]["switching_torque_max_nm"] > base.trials[0]["switching_torque_max_nm"]


@pytest.mark.xfail(
    strict=True,
    reason="does not reproduce (measured): section 4 literally (centres 0.1, sgn, eq. (23) inside the trial) "
    "at 1 kHz grows the in-trial B̂ switching term past the 100 N m actuator limit within trial 1 "
    "(impedance error > 100 N m); see benchmarks/li_ge_reproduction.py for the 30-trial figures",
)
def test_literal_parameterisation_learns_as_section_4_reports():
    # Li/Ge section 4 reports the literal design learning the target impedance without
    # saturating: the switching torque stays inside the actuators and the error falls by trial 3.
    ctx, lctx = contexts()
    result = learn(LiGeNNImpedance(ctx), LiGeNNLearner(lctx), 3)
    w = w_curve(result)
    assert result.trials[0]["switching_torque_max_nm"] < 100.0
    assert w[-1] < w[0]


def test_ur10_joint_space_runs_and_learns():
    robot = load_robot("ur10")
    q0 = robot.q_home.copy()
    ref = QuinticReference(q0, q0 + np.array([0.3, -0.3, 0.3, 0.3, 0.3, 0.3]), 1.0, space="joint")
    ctx, lctx = contexts(ref, q0=q0, n=6, tool="tool0", duration=1.2, robot="ur10")
    K = np.array([300.0, 300.0, 150.0, 2.0, 2.0, 0.3])
    md = np.array([1.0, 1.0, 0.5, 0.05, 0.05, 0.005])
    ctrl = LiGeNNImpedanceJoint(
        ctx,
        md=md,
        cd=20 * md,
        gd=20 * md,
        feedback_gain=K,
        centres="trajectory",
        switching="saturation",
    )
    learner = LiGeNNLearner(
        lctx,
        s_m=0.0033,
        s_c=0.0025,
        s_g=0.0033,
        s_b=None,
        law="previous",
        lead_steps=5,
        q_filter_cutoff_hz=20.0,
        gain_bound=K,
    )
    result = learn(ctrl, learner, 4, gravity=(0.0, 0.0, -9.81), robot="ur10", tool="tool0", duration=1.2)
    w = w_curve(result)
    assert result.status == "ok"
    assert w[-1] < 0.5 * w[0]


# --- bad input ---------------------------------------------------------------------------------------
def test_bad_parameters_raise():
    ctx, lctx = contexts()
    with pytest.raises(InvalidGains, match="diagonal"):
        LiGeNNImpedance(ctx, md=[[0.1, 0.01], [0.01, 0.1]])
    with pytest.raises(ImpctlError, match="as many task axes as joints"):
        LiGeNNImpedance(ctx, task_axes=("x", "y", "z"))
    with pytest.raises(ImpctlError, match=r"need the robot's kinematics \(ControllerContext.kinematics\)"):
        LiGeNNImpedance(contexts(robot=None)[0])
    with pytest.raises(InvalidGains, match="centres"):
        LiGeNNImpedance(ctx, centres="grid")
    with pytest.raises(ImpctlError, match="gain_bound needs law 'previous'"):
        LiGeNNLearner(lctx, gain_bound=1.0)
    with pytest.raises(ImpctlError, match="lead_steps needs law 'previous'"):
        LiGeNNLearner(lctx, lead_steps=1)
    ctrl = LiGeNNImpedance(ctx)
    with pytest.raises(ImpctlError, match="expected shape"):
        ctrl.set_profiles({**ctrl.profiles(), "theta_g": np.zeros((3, 2, 10))})
    with pytest.raises(ImpctlError, match="needs a LiGeHighGainBaseline"):
        LiGeHighGainLearner(lctx).prepare(ctrl, 1)


@pytest.mark.parametrize(
    "name",
    ["li_ge_free", "li_ge_contact", "li_ge_baseline_free", "li_ge_baseline_contact", "li_ge_ur10_joint"],
)
def test_bundled_scenarios_build(name):
    from pathlib import Path

    from impctl.scenario import build, load_scenario

    path = Path(__file__).resolve().parents[1] / "scenarios" / f"{name}.yaml"
    exp = build(load_scenario(path))
    assert exp.controller_model is None  # controller.model: none
    assert exp.learner is not None and exp.scenario.resolved["learner"]["trials"] == 30
