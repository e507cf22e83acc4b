"""Roveda et al.: friction learning (section III) and force-tracking learning (section IV) on the UR10."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest

from impctl.controllers.base import ControllerContext
from impctl.controllers.roveda import (
    RovedaForceTrackingImpedance,
    RovedaFrictionImpedance,
    roveda_table_ii_model,
    with_armature,
)
from impctl.dynamics import RobotDynamics
from impctl.exceptions import ImpctlError, InvalidGains, ModelError
from impctl.friction import Exponential
from impctl.learning.base import LearnerContext
from impctl.learning.roveda import (
    FrictionLeastSquaresLearner,
    RovedaForceTrackingLearner,
    RovedaFrictionLearner,
    coupled_damping_ratio,
    exponential_from_matrix,
    table_iv_exponential_params,
)
from impctl.learning.runner import StopRule, run_trials
from impctl.logged import declarations
from impctl.model import load_robot
from impctl.references import ConstantReference, CycloidalReference
from impctl.registry import lookup
from impctl.sim.contact import MassSpringDamperPlane
from impctl.sim.plant import Plant
from impctl.sim.simulator import Simulator

DT = 0.008  # Roveda V: 125 Hz

# Roveda Table II (estimated link mass and principal inertias), re-typed from the paper, links 1..6
TABLE_II_MASS_KG = (7.78, 10.0, 2.2, 1.96, 1.96, 0.2)
TABLE_II_INERTIA_XYZ_KGM2 = (
    (0.006, 0.005, 0.006),
    (0.2, 0.2, 0.02),
    (0.09, 0.09, 0.004),
    (0.001, 0.0009, 0.0007),
    (0.001, 0.0007, 0.0009),
    (0.0001, 0.0002, 0.0001),
)
# the benchmark's acceptance bar for the rule (benchmarks/roveda_reproduction.py): P_best <= 0.5 P(0)
RULE_ACCEPTANCE_RATIO = 0.5


@pytest.fixture(scope="module")
def ur10():
    return with_armature(load_robot("ur10"), 0.1)


def _q0(robot):
    q0 = robot.q_home.copy()
    q0[0] = -np.pi / 2  # the +x motion is tangential: x and R_z are the excited task directions (V-A)
    return q0


def _contexts(robot, reference, duration_s, friction=None):
    q0 = _q0(robot)
    n = int(round(duration_s / DT))
    ctx = ControllerContext(model=robot, friction=friction, control_dt_s=DT, tool_frame="tool0",
                            reference=reference, duration_s=duration_s, n_steps=n, nq=6, nv=6, q0=q0)
    lctx = LearnerContext(model=robot, control_dt_s=DT, n_steps=n, nq=6, nv=6, reference=reference,
                          tool_frame="tool0", duration_s=duration_s, rng=np.random.default_rng(0))
    return ctx, lctx


def _fake_trajectory(E, *, status="ok", v=None, mapped=None):
    E = np.asarray(E, float)
    info = {"friction_error_torque": E}
    if mapped is not None:
        info["friction_residual_torque"] = np.asarray(mapped, float)
    # what the simulator records for this controller: its declared logged quantities (impctl.logged)
    logged = declarations(RovedaFrictionImpedance.logged)
    return SimpleNamespace(info=info, status=status, message="", v=np.zeros_like(E) if v is None else v,
                           t=np.arange(len(E)) * DT, metadata={"control_dt_s": DT, "logged": logged})


# ---------------------------------------------------------------------------------------- models


def test_table_ii_model_takes_masses_and_inertias_keeps_coms_and_armature(ur10):
    cad = roveda_table_ii_model(ur10)
    for i in range(6):
        new, old = cad.model.inertias[i + 1], ur10.model.inertias[i + 1]
        assert new.mass == pytest.approx(TABLE_II_MASS_KG[i])
        np.testing.assert_allclose(new.lever, old.lever)
        np.testing.assert_allclose(np.diag(new.inertia), TABLE_II_INERTIA_XYZ_KGM2[i])
    np.testing.assert_allclose(cad.model.armature, 0.1)
    with pytest.raises(ModelError, match="6 links"):
        roveda_table_ii_model(load_robot("planar_2dof"))


def test_armature_adds_to_the_mass_matrix_diagonal():
    robot = load_robot("ur10")
    q = robot.q_home
    M0 = pin.crba(robot.model, robot.create_data(), q)
    M1 = pin.crba(with_armature(robot, [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]).model, robot.create_data(), q)
    np.testing.assert_allclose(np.diag(M1) - np.diag(M0), [0.1, 0.2, 0.3, 0.4, 0.5, 0.6], atol=1e-12)
    with pytest.raises(ModelError, match=">= 0"):
        with_armature(robot, -1.0)


# ---------------------------------------------------------------------------------------- friction controller


def test_friction_controller_logs_eqs_3_to_5_and_the_mapped_residual(ur10):
    p0 = RobotDynamics(ur10).frame_placement(_q0(ur10), "tool0").translation_m
    ref = ConstantReference(p0, space="cartesian")
    ctx, _ = _contexts(ur10, ref, 1.0)
    ctrl = RovedaFrictionImpedance(ctx)
    q = _q0(ur10) + np.array([0.01, -0.02, 0.015, 0.01, -0.01, 0.02])
    v = np.array([0.1, -0.05, 0.02, 0.0, 0.03, -0.1])
    setpoint = ref.sample(0.0)
    cmd = ctrl.step(0.0, q, v, setpoint, np.zeros(6))
    dyn = RobotDynamics(ur10)
    pose = dyn.frame_placement(q, "tool0")
    dx = np.concatenate([pose.translation_m - setpoint[0],
                         pin.log3(pose.rotation @ ctrl.R_d.T)])                  # Roveda eq. (3)
    J = dyn.frame_jacobian(q, "tool0")
    K = np.diag([5000.0] * 3 + [250.0] * 3)
    E = J.T @ (-K @ dx)                                                           # eqs. (4), (5)
    np.testing.assert_allclose(cmd.info["friction_error_torque"], E, rtol=1e-9, atol=1e-9)
    # r = M̂ J⁺ M⁻¹ (−K Δx): J M̂⁻¹ r = M⁻¹ (−K Δx) up to the damping λ of the pseudo-inverse
    r = cmd.info["friction_residual_torque"]
    M = dyn.mass_matrix(q)
    np.testing.assert_allclose(J @ np.linalg.solve(M, r), (-K @ dx) / 5.0, rtol=1e-4, atol=1e-6)
    np.testing.assert_array_equal(cmd.info["friction_torque"], np.zeros(6))
    # the estimate is added to the command as in eq. (30)
    fr = Exponential.roveda_table_i()
    tau0 = cmd.tau.copy()
    ctrl.set_friction(fr)
    tau1 = ctrl.step(0.0, q, v, setpoint, np.zeros(6)).tau
    np.testing.assert_allclose(tau1 - tau0, fr.torque(v), atol=1e-9)
    with pytest.raises(ImpctlError, match="torque"):
        ctrl.set_friction(object())


def test_mapped_residual_recovers_the_friction_that_E_distorts(ur10):
    """Free motion, exact rigid-body model, Table I friction uncompensated: the paper's E is not
    h_f (the target inertia M rescales an unmeasured joint torque), its mapped version is."""
    q0 = _q0(ur10)
    p0 = RobotDynamics(ur10).frame_placement(q0, "tool0").translation_m
    ref = CycloidalReference(p0, p0 + [0.1, 0.0, 0.0], 2.0, t0=0.2)
    ctx, _ = _contexts(ur10, ref, 2.5)
    fr = Exponential.roveda_table_i()
    sim = Simulator(Plant(ur10, friction=fr), physics_dt_s=2.5e-4, control_dt_s=DT)
    tr = sim.run(RovedaFrictionImpedance(ctx), ref, q0, duration_s=2.5, rng=np.random.default_rng(0))
    assert tr.status == "ok"
    h = fr.torque_many(tr.v)
    rms_h = np.sqrt(np.mean(h**2, axis=0))
    err_r = np.sqrt(np.mean((tr.info["friction_residual_torque"] - h) ** 2, axis=0))
    err_E = np.sqrt(np.mean((tr.info["friction_error_torque"] - h) ** 2, axis=0))
    moving = rms_h > 1.0  # joints 1-3 carry the motion
    assert moving.sum() >= 2
    assert np.all(err_r[moving] < 0.15 * rms_h[moving]), (err_r, rms_h)
    assert np.max(err_E[moving] / rms_h[moving]) > 0.5, (err_E, rms_h)


# ------------------------------------------------------------------------------ friction learner algebra


def _learner_ctx(nv=6):
    return LearnerContext(model=None, control_dt_s=DT, n_steps=3, nq=nv, nv=nv, reference=None,
                          tool_frame="tool0", duration_s=3 * DT, rng=np.random.default_rng(0))


class _FrictionSink:
    def __init__(self):
        self.friction = "unset"

    def set_friction(self, f):
        self.friction = f


def test_roveda_rule_gain_direction_and_update_eqs_6_to_10():
    F_init = np.array([[2.0, 1.0, 1.0, 10.0], [4.0, 2.0, 1.0, 20.0]])
    lrn = RovedaFrictionLearner(_learner_ctx(2), initial_params=F_init.tolist(), kappa_f=0.1,
                                patience_sigma=None)
    sink = _FrictionSink()
    lrn.prepare(sink, 1)
    assert sink.friction is None                                # k = 0: F_p^0 = 0, no compensation
    E0 = np.array([[3.0, 1.0], [-3.0, 1.0], [3.0, -1.0], [-3.0, -1.0]])   # R(:, 0) = [3, 1]
    m1 = lrn.update(1, _fake_trajectory(E0))
    assert m1["R"] == pytest.approx([3.0, 1.0]) and m1["P"] == pytest.approx(2.0) and m1["iteration"] == 0
    np.testing.assert_allclose(lrn.G, np.diag([1 / 3, 1.0]) @ F_init * 0.1)   # G = diag(R0)⁻¹ F̄ κ_f (V-A)
    lrn.prepare(sink, 2)
    np.testing.assert_allclose(sink.friction.params_vector(), F_init.T.reshape(-1))  # k = 1: initial
    # joint 1 improves (R 3 -> 1.5): S = -1, F grows; joint 2 worsens (1 -> 1.2): S = +1, F shrinks
    E1 = np.array([[1.5, 1.2], [-1.5, 1.2], [1.5, -1.2], [-1.5, -1.2]])
    m2 = lrn.update(2, _fake_trajectory(E1))
    assert m2["S"] == [-1.0, 1.0]
    L = np.diag([1.5, 1.2]) @ np.diag([-1.0, 1.0]) @ lrn.G
    np.testing.assert_allclose(lrn.next_F, F_init - L)          # eq. (9)
    assert m2["P"] == pytest.approx(1.35)
    assert lrn.result()["best_iteration"] == 1


def test_roveda_rule_divergence_shrinks_gain_and_parameters():
    lrn = RovedaFrictionLearner(_learner_ctx(1), initial_params=[[1.0, 1.0, 1.0, 1.0]], kappa_f=0.1,
                                reduction_lambda=0.5, divergence_ratio=2.0, patience_sigma=None)
    sink = _FrictionSink()
    seq = [([[2.0]], "ok"), ([[1.0]], "ok"), ([[5.0]], "ok"), ([[1.0]], "diverged")]
    for k, (E, status) in enumerate(seq, 1):
        lrn.prepare(sink, k)
        m = lrn.update(k, _fake_trajectory(E, status=status))
        if k == 3:   # P = 5 > 2 × min P (= 1): over-compensated
            assert m["diverged"] and m["G_scale"] == 0.5
            np.testing.assert_allclose(lrn.next_F, 0.5 * lrn.used[2])   # λ F_p(k−1)
        if k == 4:   # the simulator's own divergence flag
            assert m["diverged"] and m["G_scale"] == 0.25
    assert lrn.result()["best_trial"] == 2


@pytest.mark.parametrize("kwargs, E_seq, reason", [
    ({"tolerance_rho_nm": 0.5}, [[[2.0]], [[0.4]]], "rho"),
    ({"max_iterations_n": 2}, [[[2.0]], [[1.0]], [[0.9]]], "n = 2"),
    ({"patience_sigma": 2}, [[[2.0]], [[1.0]], [[1.1]], [[1.2]]], "2 iterations without"),
])
def test_roveda_rule_exit_strategies(kwargs, E_seq, reason):
    lrn = RovedaFrictionLearner(_learner_ctx(1), initial_params=[[1.0, 1.0, 1.0, 1.0]],
                                **{"patience_sigma": None, **kwargs})
    sink = _FrictionSink()
    for k, E in enumerate(E_seq, 1):
        lrn.prepare(sink, k)
        m = lrn.update(k, _fake_trajectory(E))
        assert bool(m.get("stop")) == (k == len(E_seq)), (k, m)
    assert reason in m["stop_reason"]


def test_friction_learners_reject_bad_input():
    with pytest.raises(ImpctlError, match="kappa_f"):
        RovedaFrictionLearner(_learner_ctx(), kappa_f=0.0)
    with pytest.raises(ImpctlError, match=r"initial_params: expected shape \(6, 4\)"):
        RovedaFrictionLearner(_learner_ctx(), initial_params=[[1.0, 2.0]])
    with pytest.raises(ImpctlError, match="signal"):
        FrictionLeastSquaresLearner(_learner_ctx(), signal="tau")
    lrn = RovedaFrictionLearner(_learner_ctx())
    with pytest.raises(ImpctlError, match="set_friction"):
        lrn.prepare(object(), 1)
    lrn.prepare(_FrictionSink(), 1)
    with pytest.raises(ImpctlError, match="friction_error_torque"):
        lrn.update(1, SimpleNamespace(info={}, status="ok", message="", v=np.zeros((2, 6))))


def test_table_iv_mapping():
    F = table_iv_exponential_params(50.0)
    assert F.shape == (6, 4)
    np.testing.assert_allclose(F[:, 0], [79.63, 56.73, 32.92, 8.22, 15.54, 12.07])
    np.testing.assert_array_equal(F[:, 1], F[:, 2])     # η2 = η3 = ᾱ2: no Stribeck term
    v = np.array([0.3, -0.2, 0.1, 0.05, -0.4, 0.2])
    expected = F[:, 0] * v + F[:, 2] * np.tanh(v / 0.01)
    np.testing.assert_allclose(exponential_from_matrix(F).torque(v), expected)


def test_least_squares_fit_recovers_the_model_it_fits():
    rng = np.random.default_rng(3)
    truth = np.array([[37.4, 9.9, 9.9, 100.0], [25.9, 6.0, 6.0, 100.0], [3.5, 1.0, 1.0, 100.0]])
    V = np.column_stack([0.3 * np.sin(np.linspace(0, 6, 800) + p) for p in rng.uniform(0, 3, 3)])
    Y = exponential_from_matrix(truth).torque_many(V)
    lrn = FrictionLeastSquaresLearner(_learner_ctx(3), ridge=1e-8)
    theta, cost = lrn.fit(V, Y, np.zeros((3, 4)))
    np.testing.assert_allclose(exponential_from_matrix(theta).torque_many(V), Y, atol=1e-3)
    np.testing.assert_allclose(theta[:, 0], truth[:, 0], rtol=1e-2)   # η2, η4 trade a little with η1
    assert cost < 1e-6 * np.sum(np.mean(Y**2, axis=0))   # (N·m)², relative to the signal power


def test_least_squares_learner_filters_joint_velocity_noise_before_the_fit():
    # one joint moving a slow sine (8 s period, the V-A time scale) with a noisy measured velocity
    # (0.05 rad/s): the fit on the raw samples is biased (errors in the variables), the optional
    # zero-phase low-pass (signal_filter_cutoff_hz 5 Hz) recovers the friction the joint saw
    rng = np.random.default_rng(0)
    t = np.arange(1000) * DT
    v_true = (0.3 * np.sin(2 * np.pi * t / 8.0))[:, None]
    truth = np.array([[3.5, 1.0, 1.0, 100.0]])
    Y = exponential_from_matrix(truth).torque_many(v_true)
    v_meas = v_true + rng.normal(0.0, 0.05, v_true.shape)
    errors = {}
    for cutoff in (None, 5.0):
        lrn = FrictionLeastSquaresLearner(_learner_ctx(1), signal_filter_cutoff_hz=cutoff, patience_sigma=None)
        lrn.prepare(_FrictionSink(), 1)
        traj = _fake_trajectory(Y, mapped=Y)
        traj.v_measured = v_meas
        lrn.update(1, traj)
        fitted = exponential_from_matrix(lrn.next_F).torque_many(v_true)
        errors[cutoff] = float(np.sqrt(np.mean((fitted - Y) ** 2)))   # N·m at the TRUE velocity
    assert errors[5.0] < 0.05 and errors[5.0] < 0.5 * errors[None], errors
    with pytest.raises(ImpctlError, match="signal_filter_cutoff_hz"):
        FrictionLeastSquaresLearner(_learner_ctx(1), signal_filter_cutoff_hz=100.0)  # above Nyquist (62.5 Hz)


# ------------------------------------------------------------------------------ friction closed loop


def _friction_setup(robot, T=2.0):
    q0 = _q0(robot)
    p0 = RobotDynamics(robot).frame_placement(q0, "tool0").translation_m
    ref = CycloidalReference(p0, p0 + [0.1, 0.0, 0.0], T, t0=0.2)
    dur = T + 0.5
    ctx, lctx = _contexts(robot, ref, dur)
    plant = Plant(robot.perturbed(mass_scale=1.02), friction=Exponential.roveda_table_i(),
                  torque_limit_nm=robot.effort_limit)
    sim = Simulator(plant, physics_dt_s=2.5e-4, control_dt_s=DT)
    ctrl = RovedaFrictionImpedance(ctx)

    def run_trial(k, rng, trial_rng):
        return sim.run(ctrl, ref, q0, duration_s=dur, rng=rng)

    return ctrl, lctx, run_trial


@pytest.fixture(scope="module")
def rule_run(ur10):
    """Nine trials of the paper's rule from Table IV (F̄_p) on the short V-A task, Table I plant."""
    ctrl, lctx, run_trial = _friction_setup(ur10)
    lrn = RovedaFrictionLearner(lctx, kappa_f=0.1, patience_sigma=None)
    res = run_trials(run_trial, ctrl, lrn, StopRule(max_trials=9), seed=0, trial_metrics=lambda tr: {})
    return res, lrn.result()


def test_roveda_friction_rule_improves_p_and_returns_the_best_iteration(rule_run):
    res, out = rule_run
    P = [t["P"] for t in res.trials]
    ok = [k for k, t in enumerate(res.trials) if not t["diverged"]]
    if res.trials[1]["diverged"]:
        # λ F_p(k−1) with F_p(k−1) = F_p^0 = 0: the trial after a divergence repeats trial 1 exactly
        assert res.trials[2]["F_p"] == res.trials[0]["F_p"]
        assert P[2] == pytest.approx(P[0], rel=1e-9)
    # after the last divergence the rule improves monotonically on this short task
    tail = [P[k] for k in ok if k > max([k for k, t in enumerate(res.trials) if t["diverged"]], default=0)]
    assert len(tail) >= 5 and all(b < a for a, b in zip(tail, tail[1:], strict=False)), P
    assert out["best_trial"] == int(np.argmin(P)) + 1
    assert all(len(t["R"]) == 6 and np.shape(t["F_p"]) == (6, 4) for t in res.trials)


@pytest.mark.xfail(
    strict=True,
    reason="not met (measured): on the 2 s V-A task the rule reaches P_best/P(0) = 0.69 in 9 trials "
    "(best 0.53 at trial 20 of 25, then it worsens and diverges); the benchmark's bar is 0.5",
)
def test_roveda_friction_rule_meets_the_benchmarks_50_percent_bar(rule_run):
    _, out = rule_run
    assert out["P_best_nm"] <= RULE_ACCEPTANCE_RATIO * out["P_no_compensation_nm"]


@pytest.mark.xfail(
    strict=True,
    reason="does not reproduce (measured): Roveda V-A starts the rule from the identified Table IV friction "
    "and improves on it; against Table I friction in the plant, Table IV over-compensates and trial 2 "
    "diverges (P = 359 N m vs 5.74 N m without compensation)",
)
def test_table_iv_initial_friction_improves_on_no_compensation(rule_run):
    res, _ = rule_run
    assert not res.trials[1]["diverged"]
    assert res.trials[1]["P"] < res.trials[0]["P"]


def test_least_squares_learner_beats_the_rule_in_one_iteration(ur10):
    ctrl, lctx, run_trial = _friction_setup(ur10)
    lrn = FrictionLeastSquaresLearner(lctx, patience_sigma=None)
    res = run_trials(run_trial, ctrl, lrn, StopRule(max_trials=2), seed=0, trial_metrics=lambda tr: {})
    P_E = [t["P_E"] for t in res.trials]
    assert not res.trials[1]["diverged"]
    assert P_E[1] < 0.35 * P_E[0], P_E


# ---------------------------------------------------------------------------------------- force tracking


def test_force_tracking_set_point_law_15_and_damping_20(ur10):
    q0 = _q0(ur10)
    dyn = RobotDynamics(ur10)
    p0 = dyn.frame_placement(q0, "tool0").translation_m
    ref = ConstantReference(p0 + [0.05, 0.0, 0.0], space="cartesian")
    ctx, _ = _contexts(ur10, ref, 1.0)
    ctrl = RovedaForceTrackingImpedance(ctx, target_force_n=10.0, contact_threshold_n=5.0)
    ctrl.set_force_tracking_gains(1.3, 2.0)
    assert ctrl.g_d == pytest.approx(2 * 2.0 * 10.0 * math.sqrt(100.0 / 10.0))     # eq. (20)
    v = np.zeros(6)
    info = ctrl.step(0.0, q0, v, ref.sample(0.0), np.array([-4.0, 0, 0, 0, 0, 0])).info
    assert info["in_contact"] == 0.0 and info["setpoint_axis"] == pytest.approx(p0[0] + 0.05)
    info = ctrl.step(0.0, q0, v, ref.sample(0.0), np.array([-6.0, 0, 0, 0, 0, 0])).info
    assert info["in_contact"] == 1.0 and info["contact_force"] == pytest.approx(6.0)
    assert ctrl.xe0 == pytest.approx(p0[0])
    # eq. (15) with a moving tool: x^d = x_e^0 + Gp f^d / K − (G_d − D_axis) ẋ / K
    v = np.array([0.05, 0.0, 0.0, 0.0, 0.0, 0.0])
    x_dot = (dyn.frame_jacobian(q0, "tool0") @ v)[0]
    info = ctrl.step(0.0, q0, v, ref.sample(0.0), np.array([-8.0, 0, 0, 0, 0, 0])).info
    d_axis = 2 * 1.0 * math.sqrt(100.0 * 10.0)
    expected = p0[0] + (1.3 * 10.0 - (ctrl.g_d - d_axis) * x_dot) / 100.0
    assert info["setpoint_axis"] == pytest.approx(expected, rel=1e-9)
    ctrl.reset()
    assert not ctrl.in_contact and math.isnan(ctrl.xe0)
    with pytest.raises(InvalidGains, match="force_axis"):
        RovedaForceTrackingImpedance(ctx, force_axis="rx")
    with pytest.raises(InvalidGains, match="ξ"):
        ctrl.set_force_tracking_gains(1.0, -1.0)


def _step_response(zeta, wn=20.0, f0=5.0, f1=10.0, T=4.0, dt=DT):
    t = np.arange(0, T, dt)
    if zeta < 1:
        wd = wn * math.sqrt(1 - zeta**2)
        y = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t))
    else:
        y = 1 - np.exp(-wn * t) * (1 + wn * t)
    return t, f0 + (f1 - f0) * y


@pytest.mark.parametrize("zeta", [0.1, 0.3])
def test_coupled_damping_ratio_from_the_log_decrement_21(zeta):
    t, f = _step_response(zeta)
    xi_c, n = coupled_damping_ratio(t, f, 10.0, 5.0, 0.01)
    assert n == 2
    assert xi_c == pytest.approx(zeta, abs=0.01)


def test_coupled_damping_ratio_without_oscillation():
    t, f = _step_response(1.0)
    assert coupled_damping_ratio(t, f, 10.0, 5.0, 0.01) == (1.0, 0)
    t, f = _step_response(0.6)      # one visible overshoot (9.5 % of the step), the next below 0.01 N
    xi_c, n = coupled_damping_ratio(t, f, 10.0, 5.0, 0.01)
    assert n == 1 and xi_c == pytest.approx(0.6, abs=0.02)


class _GainSink:
    """Satisfies impctl.controllers.base.TracksForce."""

    target_force = 10.0

    def target_force_n(self):
        return self.target_force

    def set_force_tracking_gains(self, gp, xi):
        self.gains = (gp, xi)


def _force_trajectory(t, f, i0=0):
    in_contact = (np.arange(len(t)) >= i0).astype(float)
    return SimpleNamespace(t=t, info={"contact_force": f, "in_contact": in_contact}, status="ok", message="",
                           metadata={"control_dt_s": DT,
                                     "logged": declarations(RovedaForceTrackingImpedance.logged)})


LITERAL_ESTIMATES = {"force_filter_cutoff_hz": None, "force_ratio_max": None}


def test_force_tracking_learner_updates_17_18_22_23_and_exits_by_remark_3():
    lrn = RovedaForceTrackingLearner(_learner_ctx(), gain_rate_gp=1.0, gain_rate_xi=10.0, **LITERAL_ESTIMATES)
    sink = _GainSink()
    lrn.prepare(sink, 1)
    assert sink.gains == (1.0, 1.0)
    t, f = _step_response(0.2, f1=8.0)
    m = lrn.update(1, _force_trajectory(t, f))
    assert m["f_s"] == pytest.approx(8.0, abs=1e-3)
    assert m["R_Gp"] == pytest.approx(10.0 / m["f_s"] - 1.0)                # eq. (17)
    assert m["P_Gp"] == pytest.approx((10.0 - m["f_s"]) / 10.0)             # eq. (19)
    assert m["P_xi"] == pytest.approx((10.0 - f.max()) / 10.0)              # eq. (24)
    assert m["xi_c"] == pytest.approx(0.2, abs=0.01) and not m.get("stop")
    assert lrn.gp == pytest.approx(1.0 + m["R_Gp"])                         # eq. (18)
    assert lrn.xi == pytest.approx(1.0 + 10.0 * (1.0 - m["xi_c"]))          # eqs. (22), (23)
    lrn.prepare(sink, 2)
    t, f = _step_response(1.0, f1=9.7)
    m = lrn.update(2, _force_trajectory(t, f))
    assert m["stop"] and "trial 2" in m["stop_reason"]       # |P_Gp| = 0.03 <= 0.1, |P_ξ| = 0.03 <= 0.05
    assert lrn.result()["exit_trial"] == 2
    # an overshoot is P_ξ < 0: |P_ξ| must be within the tolerance too (our reading of Remark 3)
    t, f = _step_response(0.3, f1=10.0)
    lrn2 = RovedaForceTrackingLearner(_learner_ctx())
    lrn2.prepare(sink, 1)
    assert not lrn2.update(1, _force_trajectory(t, f)).get("stop")


@pytest.mark.parametrize("zeta, n_peaks", [(0.15, 2), (0.4, 1)])   # ζ = 0.4: a_2 = 0.08 N is in the noise
def test_force_tracking_estimates_hold_under_sensor_noise(zeta, n_peaks):
    """0.2 N of white noise on the 125 Hz force: the robust estimates find the response's own
    damping and overshoot; the noise alone (an over-damped response) is no overshoot."""
    rng = np.random.default_rng(3)
    t, f = _step_response(zeta, wn=15.0, T=6.0)
    noisy = f + rng.normal(0.0, 0.2, f.size)
    lrn = RovedaForceTrackingLearner(_learner_ctx())
    lrn.prepare(_GainSink(), 1)
    m = lrn.update(1, _force_trajectory(t, noisy))
    assert m["n_peaks"] == n_peaks and m["xi_c"] == pytest.approx(zeta, abs=0.05)
    assert m["force_noise_n"] == pytest.approx(0.2, rel=0.2)
    assert m["P_xi"] == pytest.approx((10.0 - f.max()) / 10.0, abs=0.01)     # eq. (24) on the clean peak
    t, f = _step_response(1.0, wn=15.0, T=6.0)
    lrn = RovedaForceTrackingLearner(_learner_ctx())
    lrn.prepare(_GainSink(), 1)
    m = lrn.update(1, _force_trajectory(t, f + rng.normal(0.0, 0.2, f.size)))
    assert m["n_peaks"] == 0 and m["xi_c"] == 1.0 and m["f_max"] == m["f_s"]
    assert m["stop"]                                                         # Remark 3 met: no overshoot


def test_force_tracking_gain_step_is_bounded_when_contact_is_lost():
    t = np.arange(0, 4, DT)
    f = np.where(t < 1.0, 10.0, 0.01)          # touched, then bounced off: f_s ≈ 0
    lrn = RovedaForceTrackingLearner(_learner_ctx())
    lrn.prepare(_GainSink(), 1)
    m = lrn.update(1, _force_trajectory(t, f))
    assert m["R_Gp"] == pytest.approx(1.0) and lrn.gp == pytest.approx(2.0)   # f^d / f_s clipped to 2


def test_force_tracking_learner_without_contact_stops():
    lrn = RovedaForceTrackingLearner(_learner_ctx())
    lrn.prepare(_GainSink(), 1)
    t = np.arange(0, 1, DT)
    m = lrn.update(1, _force_trajectory(t, np.zeros_like(t), i0=len(t)))
    assert m["stop"] and "no contact" in m["stop_reason"]
    with pytest.raises(ImpctlError, match="target_force_n"):
        RovedaForceTrackingLearner(_learner_ctx(), target_force_n=5.0).prepare(_GainSink(), 1)


def test_force_tracking_learning_closed_loop_meets_exit_conditions(ur10):
    """V-B on the UR10: compliant plate with its own mass (k_p = 5e3 N/m, ξ_e = 0.05), Gp(1) = 1, ξ(1) = 1."""
    q0 = _q0(ur10)
    p0 = RobotDynamics(ur10).frame_placement(q0, "tool0").translation_m
    ref = CycloidalReference(p0, p0 + [0.2, 0.0, 0.0], 8.0, t0=0.5)
    dur = 7.0
    ctx, lctx = _contexts(ur10, ref, dur)
    k_p, m_p = 5e3, 5.0
    env = MassSpringDamperPlane(m_p, k_p, 2 * 0.05 * math.sqrt(k_p * m_p), p0 + [0.005, 0, 0], [-1.0, 0, 0])
    sim = Simulator(Plant(ur10.perturbed(mass_scale=1.02), torque_limit_nm=ur10.effort_limit), env,
                    physics_dt_s=1e-3, control_dt_s=DT)
    ctrl = RovedaForceTrackingImpedance(ctx)
    lrn = RovedaForceTrackingLearner(lctx)
    res = run_trials(lambda k, rng, trng: sim.run(ctrl, ref, q0, duration_s=dur, rng=rng), ctrl, lrn,
                     StopRule(max_trials=8), seed=0, trial_metrics=lambda tr: {})
    first, last = res.trials[0], res.trials[-1]
    assert first["P_xi"] < -0.05                  # trial 1 (ξ = 1) overshoots: under-damped coupled system
    assert first["xi_c"] < 0.5
    assert "exit conditions met" in res.stop_reason and len(res.trials) <= 8
    assert abs(last["P_Gp"]) <= 0.1 and abs(last["P_xi"]) <= 0.05
    assert last["xi"] > first["xi"]


def test_roveda_names_are_registered():
    assert lookup("controller", "roveda_friction_impedance") is RovedaFrictionImpedance
    assert lookup("controller", "roveda_force_tracking_impedance") is RovedaForceTrackingImpedance
    assert lookup("learner", "roveda_friction") is RovedaFrictionLearner
    assert lookup("learner", "roveda_force_tracking") is RovedaForceTrackingLearner
    assert lookup("learner", "friction_least_squares") is FrictionLeastSquaresLearner
