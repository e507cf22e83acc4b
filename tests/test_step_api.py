"""The step API (Simulator.reset/step) and run() on top of it.

``run()`` must give bit-identical trajectories to the loop it replaced (frozen in
``frozen_run.py``) for every bundled scenario, run short.
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from frozen_run import frozen_run

from impctl.experiment import run_scenario
from impctl.resources import bundled_scenarios
from impctl.scenario import is_identification_scenario, load_scenario
from impctl.sim.simulator import Simulator

# shortened: the point is the loop, not the physics; learning scenarios run two trials so the
# learner's update reaches the second trial
SHORT = {
    "duan_doll_box": ["simulation.duration_s=2.5"],  # the first push starts at 2 s
    "duan_placement": ["simulation.duration_s=0.6"],
    # as before issue #12: explicit friction needs the added armature and 0.25 ms
    "ur10_force_tracking": ["simulation.duration_s=2.0", "robot.armature_kgm2=0.1", "simulation.physics_dt_s=0.00025"],
    "ur10_friction_learning": ["simulation.duration_s=1.0", "robot.armature_kgm2=0.1", "simulation.physics_dt_s=0.00025"],
}
FIELDS = ("t", "q", "v", "tau", "wrench_measured", "wrench_true", "tool_position", "tool_rotation", "env_state")
# the frozen loop predates the flexible-joint plant (it integrates (q, v) only): those scenarios
# are covered by tests/test_flexible_plant.py and tests/test_huang_chien.py
RUN_SCENARIOS = [
    n
    for n, p in bundled_scenarios().items()
    if not is_identification_scenario(p) and not (yaml.safe_load(p.read_text()).get("plant") or {}).get("transmission")
]


# the frozen loop knows none of the later plant effects: they are switched off for the comparison
IDEAL = [
    "simulation.friction_integration=explicit",
    "plant.actuation_delay_steps=0",
    "plant.sensing_delay_steps=0",
    "plant.actuator_bandwidth_hz=null",
    "plant.joint_damping=none",
    "plant.sensors.joint_velocity=measured",
]


def _run(name, monkeypatch, use_frozen):
    overrides = [*SHORT.get(name, ["simulation.duration_s=0.5"]), *IDEAL, "outputs.plots=false", "outputs.viewer=false"]
    scenario = load_scenario(name, overrides)
    if scenario.is_learning:
        scenario = load_scenario(name, [*overrides, "learner.trials=2", "learner.keep_trials=all"])
    with monkeypatch.context() as m:
        if use_frozen:
            # the frozen loop predates run()'s should_stop (signals): accepted and unused here
            m.setattr(Simulator, "run", lambda self, *a, should_stop=None, **kw: frozen_run(self, *a, **kw))
        return run_scenario(scenario)


@pytest.mark.parametrize("name", RUN_SCENARIOS)
def test_run_is_bit_identical_to_the_frozen_loop(name, monkeypatch):
    new = _run(name, monkeypatch, use_frozen=False)
    old = _run(name, monkeypatch, use_frozen=True)
    assert sorted(new.trajectories) == sorted(old.trajectories)
    for key, tr_old in old.trajectories.items():
        tr_new = new.trajectories[key]
        assert tr_new.status == tr_old.status and tr_new.message == tr_old.message
        for f in FIELDS:
            a, b = getattr(tr_new, f), getattr(tr_old, f)
            assert a.shape == b.shape and np.array_equal(a, b, equal_nan=True), (key, f)
        assert sorted(tr_new.info) == sorted(tr_old.info)
        for f in tr_old.info:
            assert np.array_equal(tr_new.info[f], tr_old.info[f], equal_nan=True), (key, f)
    np.testing.assert_equal(new.summary["metrics"], old.summary["metrics"])  # exact; NaN == NaN


# --- the step API directly -------------------------------------------------------------------------
from helpers import context  # noqa: E402

from impctl.controllers.joint import GravityCompensatedPD  # noqa: E402
from impctl.exceptions import ImpctlError, SimulationDiverged  # noqa: E402
from impctl.model import load_robot  # noqa: E402
from impctl.references import QuinticReference  # noqa: E402
from impctl.sim.contact import MassSpringDamperPlane  # noqa: E402
from impctl.sim.plant import Plant  # noqa: E402
from impctl.sim.sensors import ForceTorqueSensor, JointStateSensor  # noqa: E402


@pytest.fixture(scope="module")
def ur10():
    return load_robot("ur10")


def _noisy_contact_sim(ur10, integrator):
    # a moving plane 2 cm below the tool, noisy joints and wrench, 4 physics steps per control step
    from impctl.dynamics import RobotDynamics

    tool0 = RobotDynamics(ur10).frame_placement(ur10.q_home, ur10.tool_frame).translation_m
    env = MassSpringDamperPlane(2.0, 3000.0, 20.0, tool0 - [0, 0, 0.02], [0, 0, 1])
    return Simulator(
        Plant(ur10, torque_limit_nm=ur10.effort_limit),
        env,
        physics_dt_s=2.5e-4,
        control_dt_s=1e-3,
        integrator=integrator,
        joint_sensor=JointStateSensor(6, 6, 1e-4, 1e-3),
        force_sensor=ForceTorqueSensor(0.2, "gaussian", 80.0, 1e-3),
    )


def _pd(ur10, ref):
    return GravityCompensatedPD(context(ur10, ref, duration_s=0.4), kp=[800, 800, 400, 50, 50, 20], kd=20.0)


@pytest.mark.parametrize("integrator", ["semi_implicit_euler", "rk4"])
def test_run_matches_frozen_loop_with_noise_contact_and_substeps(ur10, integrator):
    # pushes the wrist down into the plane: contact, joint noise, filtered wrench noise, rk4
    ref = QuinticReference(ur10.q_home, ur10.q_home + [0, 0.15, -0.1, 0, 0, 0], 0.3)
    sim = _noisy_contact_sim(ur10, integrator)
    new = sim.run(_pd(ur10, ref), ref, ur10.q_home, duration_s=0.4, rng=np.random.default_rng(3))
    old = frozen_run(sim, _pd(ur10, ref), ref, ur10.q_home, duration_s=0.4, rng=np.random.default_rng(3))
    assert np.abs(old.wrench_true[:, 2]).max() > 1.0  # it did touch
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(new, f), getattr(old, f), err_msg=f)
    for f in old.info:
        np.testing.assert_array_equal(new.info[f], old.info[f], err_msg=f)


def test_external_step_loop_reproduces_run(ur10):
    """A caller driving reset/step with its own loop gets run()'s trajectory and measurements."""
    ref = QuinticReference(ur10.q_home, ur10.q_home + [0, 0.15, -0.1, 0, 0, 0], 0.3)
    sim = _noisy_contact_sim(ur10, "semi_implicit_euler")
    traj = sim.run(_pd(ur10, ref), ref, ur10.q_home, duration_s=0.4, rng=np.random.default_rng(3))
    ctrl = _pd(ur10, ref)
    ctrl.reset()
    obs = sim.reset(ur10.q_home, rng=np.random.default_rng(3), horizon_steps=len(traj))
    qs, qms, wms, ts = [], [], [], []
    while obs.t < 0.4 - 1e-9:
        qs.append(sim.true_state().q)
        qms.append(obs.q)
        wms.append(obs.wrench)
        ts.append(obs.t)
        pd_, vd, ad = ref.sample(obs.t)
        obs = sim.step(ctrl.step(obs.t, obs.q, obs.v, (pd_, vd, ad), obs.wrench))
        assert obs.status == "ok"
    np.testing.assert_allclose(ts, traj.t, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(np.array(qs), traj.q)
    np.testing.assert_array_equal(np.array(qms), traj.info["q_measured"])
    np.testing.assert_array_equal(np.array(wms), traj.wrench_measured)


def test_observation_is_a_copy_and_noise_continues_past_the_horizon(ur10):
    sim = Simulator(Plant(ur10), joint_sensor=JointStateSensor(6, 6, 1e-3, 0.0))
    obs = sim.reset(seed=5, horizon_steps=3)
    obs.q[:] = 100.0  # editing the (noisy) observation does not move the robot
    assert np.allclose(sim.true_state().q, ur10.q_home)
    exact = Simulator(Plant(ur10))
    obs = exact.reset()
    obs.q[:] = 100.0  # nor does editing an exact one
    obs.wrench[:] = 1.0
    assert np.allclose(exact.true_state().q, ur10.q_home)
    kept = exact.step(np.full(6, 1.0))
    kept_q = kept.q.copy()
    exact.step(np.full(6, 1.0))
    np.testing.assert_array_equal(kept.q, kept_q)  # a later step does not change a kept observation
    assert not exact.step(np.zeros(6)).wrench.any()
    noise = []
    g = np.zeros(6)
    for _ in range(7):
        obs = sim.step(g)
        noise.append(obs.q - sim.true_state().q)
    noise = np.array(noise)
    # blocks of 3 samples: no block repeats (the generator moved on), all with σ = 1e-3
    assert not np.allclose(noise[0:3], noise[3:6])
    assert 2e-4 < noise.std() < 5e-3


def test_step_api_errors_and_divergence(ur10):
    sim = Simulator(Plant(ur10), velocity_bound_radps=5.0)
    with pytest.raises(ImpctlError, match=r"call reset\(\) first"):
        sim.step(np.zeros(6))
    sim.reset(seed=0)
    with pytest.raises(ImpctlError, match=r"expected 6 joint torques \(N·m\), got shape \(5,\)"):
        sim.step(np.zeros(5))
    with pytest.raises(ImpctlError, match="give a seed or a generator"):
        sim.reset(seed=1, rng=np.random.default_rng(1))
    obs = sim.reset(seed=0)
    assert obs.t == 0.0 and obs.status == "ok" and not obs.in_contact
    for _ in range(1000):
        obs = sim.step(np.full(6, 5e4))
        if obs.status != "ok":
            break
    assert obs.status == "diverged" and "exceeds 5 rad/s" in obs.message
    with pytest.raises(ImpctlError, match="the trial has ended"):
        sim.step(np.zeros(6))
    sim_raise = Simulator(Plant(ur10), velocity_bound_radps=5.0, divergence="raise")
    sim_raise.reset()
    with pytest.raises(SimulationDiverged):
        for _ in range(1000):
            sim_raise.step(np.full(6, 5e4))
