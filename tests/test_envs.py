"""The Gymnasium environment (impctl.envs): API conformance, seeding, action bounds, the reward's
link to the run's metrics, and a fixed schedule reproducing ``impctl run``."""

from __future__ import annotations

import importlib.util
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml

gym = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402

from impctl.envs import ENV_ID, ImpedanceEnv  # noqa: E402
from impctl.exceptions import ImpctlError, ScenarioError  # noqa: E402
from impctl.experiment import run_scenario  # noqa: E402
from impctl.loading import load_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SHORT = ["simulation.duration_s=0.05"]


def _example():
    spec = importlib.util.spec_from_file_location("impedance_env_schedule", ROOT / "examples/impedance_env_schedule.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _check(env) -> list[str]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    return [str(w.message) for w in caught]


def test_check_env_passes_on_the_quickstart_and_through_gym_make():
    env = ImpedanceEnv("quickstart", SHORT)
    _check(env)
    made = gym.make(ENV_ID, scenario="quickstart", overrides=SHORT)
    assert isinstance(made.unwrapped, ImpedanceEnv)
    _check(made.unwrapped)
    # the documented layout: robosuite's "variable" order, then the named observation blocks
    m = len(env.impedance_axes)
    assert env.impedance_axes == ("x", "y", "z", "rx", "ry", "rz")
    assert env.action_names[:m] == tuple(f"damping_ratio_{a}" for a in env.impedance_axes)
    assert len(env.observation_names) == env.observation_space.shape[0] == sum(f.size for f in env.observation_fields)
    assert [f.name for f in env.observation_fields] == [
        "time_s", "q", "v", "wrench", "position_error", "damping_ratio", "stiffness", "in_contact"]


def _rollout(env, seed: int, n: int = 40):
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(7)
    out = [obs]
    rewards = []
    for _ in range(n):
        obs, r, term, trunc, _ = env.step(env.action_space.sample())
        out.append(obs)
        rewards.append(r)
        assert not term
    return np.array(out), np.array(rewards)


def test_episodes_are_deterministic_per_seed_and_differ_between_seeds():
    env = ImpedanceEnv("quickstart", ["simulation.duration_s=0.2"])
    a_obs, a_rew = _rollout(env, 3)
    b_obs, b_rew = _rollout(env, 3)
    np.testing.assert_array_equal(a_obs, b_obs)
    np.testing.assert_array_equal(a_rew, b_rew)
    c_obs, _ = _rollout(env, 4)  # other F/T noise draws (0.05 N): the measured wrench differs
    wrench = env._slices["wrench"]
    assert np.abs(c_obs[:, wrench] - a_obs[:, wrench]).max() > 1e-3
    # a fresh environment's first reset() without a seed is the scenario's own episode (seed 0)
    first, _ = ImpedanceEnv("quickstart", ["simulation.duration_s=0.2"]).reset()
    again, _ = env.reset(seed=0)
    np.testing.assert_array_equal(first, again)


def test_out_of_bounds_actions_are_clipped_or_refused_as_configured():
    env = ImpedanceEnv("quickstart", SHORT)
    m = len(env.impedance_axes)
    high = env.action_space.high
    over = env.default_action()
    over[m + 2] = 1e9  # stiffness_z far above its bound (10 x 500 N/m)
    env.reset(seed=0)
    obs_over, r_over, *_, info = env.step(over)
    assert info["action_clipped"] is True
    assert obs_over[env._slices["stiffness"]][2] == high[m + 2] == 5000.0
    env.reset(seed=0)
    bound = env.default_action()
    bound[m + 2] = high[m + 2]
    obs_b, r_b, *_, info_b = env.step(bound)
    assert info_b["action_clipped"] is False
    np.testing.assert_array_equal(obs_over, obs_b)
    assert r_over == r_b

    strict = ImpedanceEnv("quickstart", [*SHORT, "gym_env.out_of_bounds=refuse"])
    strict.reset(seed=0)
    with pytest.raises(ImpctlError, match=r"action\[8\] \(stiffness_z_Npm\) = 1e\+09 is outside \[50, 5000\]"):
        strict.step(over)
    nan = env.default_action()
    nan[0] = np.nan
    env.reset(seed=0)
    with pytest.raises(ImpctlError, match=r"action\[0\] \(damping_ratio_x\) is not finite"):
        env.step(nan)
    with pytest.raises(ImpctlError, match=r"expected an action of shape \(12,\)"):
        env.step(np.zeros(3))


def test_a_fixed_schedule_of_the_scenarios_impedance_reproduces_impctl_run():
    ran, episode, total = _example().compare("quickstart", ["simulation.duration_s=1.0"])
    floats = [k for k, v in ran.items() if isinstance(v, float)]
    assert {"position_error_rms_m", "force_rms_error_n", "force_max_n", "torque_total_variation_nm"} <= set(floats)
    for key in floats:
        assert episode[key] == pytest.approx(ran[key], rel=1e-12, abs=1e-15), key
    assert np.isfinite(total) and total < 0


def test_the_reward_is_the_per_step_error_of_the_runs_metric():
    scenario = load_scenario("quickstart", ["simulation.duration_s=1.0"])
    ran = run_scenario(scenario, None, viewer=False, plots=False).summary["metrics"]
    env = ImpedanceEnv(scenario)
    assert env.reward_kind == "force" and env.reward_scale == 10.0
    _, info = env.reset(seed=scenario.seed)
    force, pos, rewards = [info["force_n"]], [info["position_error_m"]], []
    done = False
    while not done:
        _, r, term, trunc, info = env.step(env.default_action())
        done = term or trunc
        rewards.append(r)
        if not done:  # the run's samples are the states before each of its steps
            force.append(info["force_n"])
            pos.append(info["position_error_m"])
        assert r == pytest.approx(-((info["force_n"] - 10.0) / 10.0) ** 2, rel=1e-12)
    force, pos = np.array(force), np.array(pos)
    assert len(force) == env.horizon
    contact = np.nonzero(np.abs(force) > scenario.task.contact_threshold_n)[0][0]
    assert np.sqrt(np.mean((force[contact:] - 10.0) ** 2)) == pytest.approx(ran["force_rms_error_n"], rel=1e-12)
    assert np.sqrt(np.mean(pos**2)) == pytest.approx(ran["position_error_rms_m"], rel=1e-12)


def test_the_stiffness_action_sets_the_series_spring_force():
    # K_z = 1000 N/m (twice the scenario's) against the 5000 N/m wall, 2.2 cm past its surface:
    # two springs in series give f = K k_w / (K + k_w) * 0.022 m = 18.33 N (the scenario's 500 N/m: 10.0 N)
    env = ImpedanceEnv("quickstart")
    m = len(env.impedance_axes)
    action = env.default_action()
    action[m + 2] = 1000.0
    env.reset(seed=0)
    done = False
    while not done:
        _, _, term, trunc, info = env.step(action)
        done = term or trunc
    assert not term
    assert info["force_n"] == pytest.approx(1000.0 * 5000.0 / 6000.0 * 0.022, rel=0.01)


def test_a_joint_impedance_scenario_and_variable_kp_with_offsets(tmp_path):
    doc = yaml.safe_load((ROOT / "scenarios/planar2dof_ilc.yaml").read_text())
    doc.pop("learner")
    doc["name"] = "planar2dof_joint_impedance"
    doc["controller"] = {"type": "joint_impedance", "model": "nominal",
                         "params": {"inertia": 0.05, "stiffness": [40.0, 20.0], "damping_ratio": 0.9}}
    doc["simulation"]["duration_s"] = 0.3
    doc["outputs"] = {"plots": False, "viewer": False}
    path = tmp_path / "joint.yaml"
    path.write_text(yaml.safe_dump(doc))
    ran, episode, _ = _example().compare(str(path))
    assert episode["joint_error_rms_rad"] == pytest.approx(ran["joint_error_rms_rad"], rel=1e-12)
    assert episode["torque_total_variation_nm"] == pytest.approx(ran["torque_total_variation_nm"], rel=1e-12)

    env = ImpedanceEnv(path, ["gym_env.action=variable_kp", "gym_env.setpoint_offset=true"])
    assert env.action_names == ("stiffness_joint1_Nmprad", "stiffness_joint2_Nmprad",
                                "setpoint_offset_q0_rad", "setpoint_offset_q1_rad")
    np.testing.assert_array_equal(env.action_space.low, [4.0, 2.0, -0.1, -0.1])
    _check(env)
    # a constant offset moves the joint set-point: the observed error is against the task's reference
    env.reset(seed=0)
    action = env.default_action()
    action[2:] = [0.05, -0.05]
    for _ in range(300):
        obs, *_ = env.step(action)
    err = obs[env._slices["position_error"]]
    assert np.all(np.abs(err + action[2:]) < 0.02)  # q → q_d + offset (stiff enough against gravity)
    assert np.all(np.abs(err) > 0.03)


def test_bad_settings_and_controllers_are_refused_with_the_key_path():
    with pytest.raises(ScenarioError, match=r"controller\.type: controller 'pd_gravity' has no variable impedance.*"
                                            r"accepted: cartesian_impedance, joint_impedance"):
        ImpedanceEnv("planar2dof_ilc", SHORT)
    with pytest.raises(ScenarioError, match=r"gym_env\.damping_ratio_min: must be <= damping_ratio_max \(0\.5\)"):
        load_scenario("quickstart", ["gym_env.damping_ratio_max=0.5", "gym_env.damping_ratio_min=0.6"])
    with pytest.raises(ScenarioError, match=r"gym_env\.stiffness_min: expected one number or 6 values"):
        ImpedanceEnv("quickstart", [*SHORT, "gym_env.stiffness_min=[1, 2]"])
    with pytest.raises(ScenarioError, match=r"gym_env: the scenario's own impedance must lie within the action "
                                            r"bounds: stiffness_z_Npm = 500 is outside \[600, 5000\]"):
        ImpedanceEnv("quickstart", [*SHORT, "gym_env.stiffness_min=600"])


def test_divergence_terminates_the_episode_with_the_declared_reward():
    env = ImpedanceEnv("quickstart", [*SHORT, "simulation.velocity_bound_radps=1e-6",
                                      "gym_env.divergence_reward=-7.5"])
    env.reset(seed=0)
    _, reward, terminated, truncated, info = env.step(env.default_action())
    assert (terminated, truncated, reward, info["status"]) == (True, False, -7.5, "diverged")
    with pytest.raises(ImpctlError, match="the episode has ended; call reset"):
        env.step(env.default_action())


def test_set_impedance_designs_the_damping_from_the_ratio_and_the_target_inertia():
    from impctl.controllers.gains import modal_damping_ratios

    env = ImpedanceEnv("quickstart", SHORT)
    ctrl = env._ctrl
    G0, D0 = ctrl._G.copy(), ctrl.D.copy()
    k0, xi0 = ctrl.impedance()
    ctrl.set_impedance(k0 * 3.0, xi0 * 0.5)
    M = np.diag([5, 5, 5, 0.5, 0.5, 0.5])
    np.testing.assert_allclose(np.diag(ctrl.D), 2 * 0.5 * np.sqrt(3.0 * k0 * np.diag(M)), rtol=1e-14)
    ctrl.set_impedance(k0, xi0)  # back to the scenario's: the law is the one built
    np.testing.assert_array_equal(ctrl._G, G0)
    np.testing.assert_array_equal(ctrl.D, D0)
    # a coupled target inertia: one ratio for every mode (double diagonalisation); per-axis ratios refused
    coupled = load_scenario("quickstart", [*SHORT, "controller.params.inertia="
                                           "[[5,1,0,0,0,0],[1,5,0,0,0,0],[0,0,5,0,0,0],"
                                           "[0,0,0,0.5,0,0],[0,0,0,0,0.5,0],[0,0,0,0,0,0.5]]"])
    ctrl = ImpedanceEnv(coupled)._ctrl
    ctrl.set_impedance(k0, np.full(6, 0.3))
    np.testing.assert_allclose(modal_damping_ratios(ctrl.M, ctrl.K, ctrl.D), 0.3, rtol=1e-9)
    with pytest.raises(ImpctlError, match="one value per axis needs diagonal inertia and stiffness"):
        ctrl.set_impedance(k0, np.linspace(0.3, 0.8, 6))


def test_the_force_tracking_controller_follows_a_new_stiffness_on_its_force_axis():
    env = ImpedanceEnv("ur10_force_tracking", SHORT)
    ctrl = env._ctrl
    k, xi = ctrl.impedance()
    g_d = ctrl.g_d
    k2 = k.copy()
    k2[ctrl.axis] *= 4.0
    ctrl.set_impedance(k2, xi)
    # Roveda eq. (20): G_d = 2 ξ m √(k/m) scales with √k on the force axis
    assert ctrl.k_axis == k2[ctrl.axis]
    assert ctrl.g_d == pytest.approx(2.0 * g_d, rel=1e-12)
