"""The compiled stepper (kernel/src/stepper.cpp, impctl.sim.kernel) against the Python path.

- The step API (``Simulator.reset`` / ``step``) and ``Simulator.run`` with a Python controller: the
  compiled plant (one control period per call) must give the Python plant's observations and true
  state to 1e-12 (relative to each quantity's size: a wall turns the tool position's last-bit
  differences into k_w × 1e-16 N).
- ``ImpedanceEnv`` with the compiled controller (its fast path): observations, rewards and info over
  episodes with changing, clipped and repeated actions, the RNG stream and the sensor's state after
  them, divergence, and the errors of refused actions, against the same environment on the Python path.
Without the kernel these tests skip; ``IMPCTL_KERNEL=0`` (the rest of the suite) is the Python path.
"""

from __future__ import annotations

import importlib.util
import warnings

import numpy as np
import pytest

from impctl.controllers.cartesian import CartesianImpedance
from impctl.envs import ImpedanceEnv
from impctl.exceptions import ImpctlError
from impctl.scenario import build, load_scenario
from impctl.sim import kernel

BUILT = importlib.util.find_spec(kernel.MODULE) is not None
pytestmark = pytest.mark.skipif(not BUILT, reason="the compiled kernel is not built (make builds it)")
QUIET = ["outputs.plots=false", "outputs.viewer=false"]
FRICTION = "plant.friction={kind: viscous_coulomb, viscous: [8, 6, 3, 1, 1.5, 1.2], coulomb: [2, 1.8, 1, 0.3, 0.3, 0.2]}"
EXPONENTIAL = ("plant.friction={kind: exponential, eta1: [2, 2, 1, 0.2, 0.2, 0.1], eta2: [1.5, 1.5, 1, 0.2, 0.2, 0.1], "
               "eta3: [1, 1, 0.5, 0.1, 0.1, 0.05], eta4: [30, 30, 30, 30, 30, 30], smoothing_velocity: 0.1}")


def _rel(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(a)))))


class PythonOnlyImpedance(CartesianImpedance):
    """The built-in law through a Python override of step: no compiled form (a user's own controller)."""

    def step(self, t, q, v, setpoint, wrench):
        self.seen.append(q)  # kept without a copy (lent for the call, but the Python plant's are new each step)
        return super().step(t, q, v, setpoint, wrench)


def _step_api(overrides, compiled, monkeypatch, n=1100):
    monkeypatch.setenv(kernel.ENV_VAR, "1" if compiled else "0")
    exp = build(load_scenario("quickstart", [*overrides, *QUIET]))
    sim, ctrl = exp.simulator, exp.controller
    t = np.arange(n) * sim.control_dt
    pd, vd, ad = exp.reference.sample_many(t)
    obs = sim.reset(exp.q0, exp.v0, seed=3, horizon_steps=n // 2)  # a second noise block mid-way
    ctrl.reset()
    used = sim._compiled_stepper is not None
    rows = []
    for k in range(n):
        tau, _ = ctrl.step(t[k], obs.q, obs.v, (pd[k], vd[k], ad[k]), obs.wrench)
        obs = sim.step(tau)
        tr = sim.true_state()
        rows.append((obs.q, obs.v, obs.wrench, float(obs.in_contact), tr.q, tr.v, tr.wrench, tr.tool_position_m,
                     tr.tool_rotation.ravel(), tr.applied_torque_nm, obs.t))
        assert obs.status == "ok"
    return [np.array(col) for col in zip(*rows)], used, sim


@pytest.mark.parametrize(
    "overrides",
    [[], ["simulation.integrator=rk4", "simulation.physics_dt_s=0.00025"], ["environment={kind: free}"],
     ["environment.stiffness_npm=20000", "environment.damping_nspm=0"],
     [FRICTION],  # implicit (the scenario default)
     [EXPONENTIAL, "simulation.friction_integration=explicit"],
     ["robot={name: panda, q0: home}"]],  # 7 joints with URDF joint damping
    ids=["quickstart", "rk4-substeps", "free", "stiff-wall", "friction-implicit", "exponential-explicit",
         "panda-damping"],
)
def test_step_api_python_controller_on_the_compiled_plant(overrides, monkeypatch):
    py, used_py, sim_py = _step_api(overrides, False, monkeypatch)
    ck, used_ck, sim_ck = _step_api(overrides, True, monkeypatch)
    assert used_ck and not used_py
    assert max(_rel(a, b) for a, b in zip(ck, py)) <= 1e-12
    # contact was made where there is a wall (the comparison covers the force path)
    assert py[3].any() == ("free" not in str(overrides))
    # the sensors' generator was used alike (noise is drawn in numpy on both paths)
    assert sim_ck.force_sensor._rng.normal() == sim_py.force_sensor._rng.normal()


def test_run_with_a_python_controller_uses_the_compiled_plant(monkeypatch):
    trajs = {}
    for compiled in (False, True):
        monkeypatch.setenv(kernel.ENV_VAR, "1" if compiled else "0")
        exp = build(load_scenario("quickstart", ["simulation.duration_s=0.4", *QUIET]))
        ctrl = exp.controller
        ctrl.__class__ = PythonOnlyImpedance
        ctrl.seen = []
        assert ctrl.compiled_form() is None and kernel.plan(exp.simulator, ctrl) is None
        trajs[compiled] = exp.simulator.run(ctrl, exp.reference, exp.q0, duration_s=0.4,
                                            rng=np.random.default_rng(2))
        assert (exp.simulator._compiled_stepper is not None) == compiled
        # the joint states the controller kept are each step's own (new arrays, as from the Python plant)
        np.testing.assert_array_equal(np.array(ctrl.seen), trajs[compiled].q)
    a, b = trajs[True], trajs[False]
    assert a.status == b.status == "ok" and len(a) == len(b) == 400
    for field in ("q", "v", "tau", "wrench_measured", "wrench_true", "tool_position", "tool_rotation"):
        assert _rel(getattr(a, field), getattr(b, field)) <= 1e-12, field
    assert _rel(a.info["pose_error"], b.info["pose_error"]) <= 1e-12


def _actions(env, n, seed=0):
    """Changing actions: random within and beyond the bounds (clipped), and runs of repeats."""
    rng = np.random.default_rng(seed)
    lo, hi = env.action_space.low, env.action_space.high
    out = []
    for k in range(n):
        if k % 7 in (3, 4):
            out.append(out[-1])  # the same impedance again: no new gains
        elif k % 11 == 5:
            out.append(env.default_action())
        else:
            out.append(rng.uniform(lo - 0.1 * (hi - lo), hi + 0.1 * (hi - lo)))
    return out


def _episodes(overrides, compiled, monkeypatch, episodes=2, seed=4):
    monkeypatch.setenv(kernel.ENV_VAR, "1" if compiled else "0")
    env = ImpedanceEnv("quickstart", [*overrides, *QUIET])
    runs = []
    for e in range(episodes):
        obs, info = env.reset(seed=seed + e)
        used = env._fast is not None
        steps = [(obs, 0.0, False, False, info)]
        done = False
        for a in _actions(env, env.horizon, seed=e):
            if done:
                break
            step = env.step(a)
            steps.append(step)
            done = step[2] or step[3]
        sensor = env._sim.force_sensor
        runs.append((steps, used, sensor._k, sensor.filter.y.copy(), sensor._rng.normal(), env._sim.true_state()))
    return runs


def _compare_episodes(ck, py):
    for (s_ck, used_ck, k_ck, y_ck, r_ck, tr_ck), (s_py, used_py, k_py, y_py, r_py, tr_py) in zip(ck, py):
        assert used_ck and not used_py
        assert len(s_ck) == len(s_py)
        for (o1, r1, te1, tr1, i1), (o2, r2, te2, tr2, i2) in zip(s_ck, s_py):
            assert (te1, tr1) == (te2, tr2)
            assert sorted(i1) == sorted(i2)
            assert _rel(o1, o2) <= 1e-12
            assert abs(r1 - r2) <= 1e-12 * max(1.0, abs(r2))
            for key in i2:
                if isinstance(i2[key], float):
                    assert abs(i1[key] - i2[key]) <= 1e-12 * max(1.0, abs(i2[key])), key
                else:
                    assert i1[key] == i2[key], key
        # the RNG stream and the sensor's state as the Python path leaves them
        assert (k_ck, r_ck) == (k_py, r_py)
        assert _rel(y_ck, y_py) <= 1e-12
        assert _rel(tr_ck.q, tr_py.q) <= 1e-12 and tr_ck.t == tr_py.t


@pytest.mark.parametrize(
    "overrides",
    [["simulation.duration_s=0.3", "gym_env.setpoint_offset=true"],
     ["simulation.duration_s=0.2", "gym_env.action=variable_kp"],
     ["simulation.duration_s=0.1", "simulation.integrator=rk4", "simulation.physics_dt_s=0.0005",
      "gym_env.reward=position"],
     ["simulation.duration_s=0.1", "plant.sensors.force_noise_n=0", "plant.sensors.force_cutoff_hz=null"],
     ["simulation.duration_s=0.1", "plant.sensors.force_noise_n=0"],
     ["simulation.duration_s=0.1", "environment={kind: free}", "plant.sensors.force_cutoff_hz=null"],
     ["simulation.duration_s=0.1", FRICTION,
      "controller.friction={kind: exponential, eta1: [7, 5, 3, 1, 1, 1], eta2: [3, 3, 2, 0.5, 0.5, 0.5], "
      "eta3: [2, 2, 1, 0.3, 0.3, 0.3], eta4: [20, 20, 20, 20, 20, 20]}"],
     ["simulation.duration_s=0.1", "robot={name: panda, q0: home}"]],
    ids=["variable+offset", "variable_kp", "rk4-substeps-position-reward", "exact-sensor", "filter-only",
         "free-unfiltered", "friction-and-estimate", "panda-redundant-damping"],
)
def test_env_fast_path_matches_the_python_path(overrides, monkeypatch):
    py = _episodes(overrides, False, monkeypatch)
    ck = _episodes(overrides, True, monkeypatch)
    _compare_episodes(ck, py)
    # the episodes ran to the horizon, with clipped actions among them
    steps = ck[0][0]
    assert steps[-1][3] and any(s[4].get("action_clipped") for s in steps[1:])


def test_env_fast_path_divergence_matches(monkeypatch):
    # a velocity bound the approach exceeds: the same step terminates with the same status and message
    overrides = ["simulation.duration_s=0.3", "simulation.velocity_bound_radps=0.02"]
    py = _episodes(overrides, False, monkeypatch, episodes=1)
    ck = _episodes(overrides, True, monkeypatch, episodes=1)
    last = py[0][0][-1]
    assert last[2] and last[4]["status"] == "diverged" and len(py[0][0]) < 300
    _compare_episodes(ck, py)


def test_env_fast_path_refuses_like_python(monkeypatch):
    messages = {}
    for compiled in (False, True):
        monkeypatch.setenv(kernel.ENV_VAR, "1" if compiled else "0")
        env = ImpedanceEnv("quickstart", ["simulation.duration_s=0.01", "gym_env.out_of_bounds=refuse", *QUIET])
        env.reset(seed=0)
        assert (env._fast is not None) == compiled
        good = env.default_action()
        got = []
        for bad in (np.full(3, 1.0), np.where(np.arange(good.size) == 2, np.nan, good), good * 100.0,
                    good[None, :]):
            with pytest.raises(ImpctlError) as exc:
                env.step(bad)
            got.append(str(exc.value))
        while not env.step(list(good))[3]:  # a list is accepted as well
            pass
        with pytest.raises(ImpctlError) as exc:
            env.step(good)
        got.append(str(exc.value))
        messages[compiled] = got
    assert messages[True] == messages[False]
    assert "not finite" in messages[True][1] and "refuse" in messages[True][2] and "ended" in messages[True][4]


def test_env_python_path_when_switched_off(monkeypatch):
    monkeypatch.setenv(kernel.ENV_VAR, "0")
    env = ImpedanceEnv("quickstart", ["simulation.duration_s=0.01", *QUIET])
    env.reset(seed=0)
    assert env._fast is None and env._sim._compiled_stepper is None
    monkeypatch.setenv(kernel.ENV_VAR, "1")
    env_rec = ImpedanceEnv("quickstart", ["simulation.duration_s=0.01", *QUIET], record=True)
    env_rec.reset(seed=0)
    assert env_rec._fast is None  # record=True keeps every step's truth: the Python path
    assert env_rec._sim._compiled_stepper is not None  # ... on the compiled plant
    for _ in range(10):
        env_rec.step(env_rec.default_action())
    assert env_rec.episode_metrics()


def test_env_fast_path_passes_check_env_and_converts_actions(monkeypatch):
    from gymnasium.utils.env_checker import check_env

    monkeypatch.setenv(kernel.ENV_VAR, "1")
    env = ImpedanceEnv("quickstart", ["simulation.duration_s=0.05", *QUIET])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the unbounded observation space's notices (as in test_envs.py)
        check_env(env, skip_render_check=True)  # its determinism checks: same seed, same steps
    env.reset(seed=0)
    assert env._fast is not None
    a = env.default_action()
    # other dtypes and strides are converted as np.asarray(action, dtype=float) converts them
    strided = np.zeros(2 * a.size)
    strided[::2] = a
    for action in (a.astype(np.float32), np.round(a).astype(int), strided[::2], list(a)):
        assert env.step(action)[4]["action_clipped"] is False


def test_step_after_a_compiled_whole_trial_continues_from_its_end(monkeypatch):
    # run() with the compiled controller adopts the kernel's end state; step() then goes on from it
    out = {}
    for compiled in (False, True):
        monkeypatch.setenv(kernel.ENV_VAR, "1" if compiled else "0")
        exp = build(load_scenario("quickstart", ["simulation.duration_s=0.2", *QUIET]))
        sim = exp.simulator
        assert (kernel.plan(sim, exp.controller) is not None) == compiled
        traj = sim.run(exp.controller, exp.reference, exp.q0, duration_s=0.2, rng=np.random.default_rng(1))
        tau = traj.tau[-1]
        out[compiled] = np.array([np.concatenate([o.q, o.v, o.wrench]) for o in (sim.step(tau) for _ in range(20))])
    assert _rel(out[True], out[False]) <= 1e-12
