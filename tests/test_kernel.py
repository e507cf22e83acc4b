"""The compiled closed-loop kernel (impctl.sim.kernel, package kernel/) against the Python path.

``make`` builds the kernel; a trial it covers must give the Python loop's trajectory to 1e-12 (the
Pinocchio calls are the same compiled library functions and the friction uses numpy's own tanh/exp;
only the rounding of the small dense products differs, Eigen against BLAS/LAPACK). Without the kernel
(not built, or ``IMPCTL_KERNEL=0``) every trial runs in Python: the coverage and fallback tests run
whether or not it was built.
"""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

from impctl.resources import bundled_scenarios
from impctl.scenario import build, is_identification_scenario, load_scenario
from impctl.sim import kernel

BUILT = importlib.util.find_spec(kernel.MODULE) is not None
needs_kernel = pytest.mark.skipif(not BUILT, reason="the compiled kernel is not built (make builds it)")
FIELDS = ("q", "v", "tau", "wrench_measured", "wrench_true", "tool_position", "tool_rotation")
QUIET = ["outputs.plots=false", "outputs.viewer=false"]
# The bundled scenarios whose trials the kernel runs (a coverage regression fails
# test_bundled_scenarios; the others are skipped with the reason the kernel gives)
COVERED = {"quickstart", "planar2dof_ilc"}


def _trial(name, overrides, compiled, monkeypatch, seed=None, feedforward=None):
    scenario = load_scenario(name, [*overrides, *QUIET])
    exp = build(scenario)
    monkeypatch.setenv(kernel.ENV_VAR, "1" if compiled else "0")
    if feedforward is not None:
        exp.controller.set_feedforward(feedforward(exp))
    planned = kernel.plan(exp.simulator, exp.controller) is not None
    duration = scenario.resolved["simulation"]["duration_s"]
    rng = np.random.default_rng(scenario.seed if seed is None else seed)
    traj = exp.simulator.run(exp.controller, exp.reference, exp.q0, duration_s=duration, rng=rng)
    return traj, planned


def _deviation(a, b, relative=False) -> float:
    """Largest |a − b| over the logged fields and info; ``relative``: each field's divided by max(1, its largest |a|)."""
    assert len(a) == len(b) and sorted(a.info) == sorted(b.info)
    pairs = [(getattr(a, f), getattr(b, f)) for f in FIELDS] + [(a.info[k], b.info[k]) for k in a.info]
    return float(max(np.max(np.abs(x - y)) / (max(1.0, np.max(np.abs(x))) if relative else 1.0) for x, y in pairs))


def _compare(name, overrides, monkeypatch, seed=3, relative=True, feedforward=None):
    py, planned_py = _trial(name, overrides, False, monkeypatch, seed, feedforward)
    ck, planned_ck = _trial(name, overrides, True, monkeypatch, seed, feedforward)
    assert not planned_py and planned_ck
    assert (ck.status, ck.message) == (py.status, py.message)
    assert ck.metadata == py.metadata
    # relative to each quantity's size: a stiff wall turns the last-bit differences of the tool
    # position (1e-16 m, from the small dense products' rounding) into force differences of
    # k_w × 1e-16 N, about 2e-12 N against 20000 N/m, however the kernel is written
    assert _deviation(ck, py, relative=relative) <= 1e-12
    return py


@pytest.mark.parametrize("name", sorted(bundled_scenarios()))
def test_bundled_scenarios(name, monkeypatch):
    path = bundled_scenarios()[name]
    if is_identification_scenario(path):
        pytest.skip("an identification scenario: no closed-loop trial")
    exp = build(load_scenario(name, QUIET))
    reason = kernel.uncovered(exp.simulator, exp.controller)
    if name not in COVERED:
        assert reason is not None, f"{name}: now covered by the kernel; add it to COVERED"
        pytest.skip(f"not covered by the kernel: {reason}")
    assert reason is None, f"{name}: no longer covered: {reason}"
    if not BUILT:
        pytest.skip("the compiled kernel is not built (make builds it)")
    py = _compare(name, [], monkeypatch, seed=None, relative=False)
    assert py.status == "ok"


VARIANTS = {
    # quickstart (UR10, Cartesian impedance, Kelvin–Voigt wall, semi-implicit Euler) beyond its settings
    "substeps": ("quickstart", ["simulation.physics_dt_s=0.00025", "simulation.duration_s=1.5"]),
    "uniform-unfiltered": ("quickstart", ["plant.sensors.force_noise=uniform", "plant.sensors.force_noise_n=0.5",
                                          "plant.sensors.force_cutoff_hz=null", "simulation.duration_s=1.5"]),
    "stiff-wall": ("quickstart", ["environment.stiffness_npm=20000", "environment.damping_nspm=0",
                                  "simulation.duration_s=2.0"]),
    "free": ("quickstart", ["environment={kind: free}", "simulation.duration_s=1.0"]),
    "rk4": ("quickstart", ["simulation.integrator=rk4", "simulation.duration_s=1.5"]),
    "exact-sensor": ("quickstart", ["plant.sensors.force_noise_n=0", "plant.sensors.force_cutoff_hz=null",
                                    "simulation.duration_s=1.5"]),
    # joint friction of the plant: implicit (the scenario default) and explicit, both models
    "viscous-coulomb-implicit": ("quickstart", [
        "plant.friction={kind: viscous_coulomb, viscous: [8, 6, 3, 1, 1.5, 1.2], coulomb: [2, 1.8, 1, 0.3, 0.3, 0.2]}",
        "simulation.duration_s=1.5"]),
    # (explicit: friction soft enough for the explicit update's h < 2 m_jj / D_jj on the light wrist)
    "viscous-coulomb-offset-explicit": ("quickstart", [
        "plant.friction={kind: viscous_coulomb, viscous: [2, 2, 1, 0.2, 0.2, 0.1], coulomb: [1, 1, 0.5, 0.1, 0.1, 0.05], "
        "offset: [0.1, -0.2, 0.05, 0, 0, 0.01], smoothing_velocity: 0.1}",
        "simulation.friction_integration=explicit", "simulation.duration_s=1.5"]),
    "exponential-implicit": ("quickstart", [
        "plant.friction={kind: exponential, eta1: [8, 6, 3, 1, 1.5, 1.2], eta2: [4, 3, 2, 0.6, 0.6, 0.4], "
        "eta3: [2, 1.8, 1, 0.3, 0.3, 0.2], eta4: [30, 30, 30, 30, 30, 30], smoothing_velocity: 0.005}",
        "simulation.duration_s=1.5"]),
    "exponential-literal-explicit": ("quickstart", [
        "plant.friction={kind: exponential, eta1: [2, 2, 1, 0.2, 0.2, 0.1], eta2: [1.5, 1.5, 1, 0.2, 0.2, 0.1], "
        "eta3: [1, 1, 0.5, 0.1, 0.1, 0.05], eta4: [30, 30, 30, 30, 30, 30], literal_eq25: true, "
        "smoothing_velocity: 0.1}",
        "simulation.friction_integration=explicit", "simulation.duration_s=1.5"]),
    "friction-rk4": ("quickstart", [
        "plant.friction={kind: viscous_coulomb, viscous: [8, 6, 3, 1, 1.5, 1.2], coulomb: [2, 1.8, 1, 0.3, 0.3, 0.2]}",
        "simulation.integrator=rk4", "simulation.duration_s=1.0"]),
    # the controller's granted friction estimate (added to its command)
    "friction-estimate": ("quickstart", [
        "plant.friction={kind: viscous_coulomb, viscous: [8, 6, 3, 1, 1.5, 1.2], coulomb: [2, 1.8, 1, 0.3, 0.3, 0.2]}",
        "controller.friction={kind: exponential, eta1: [7, 5, 3, 1, 1, 1], eta2: [3, 3, 2, 0.5, 0.5, 0.5], "
        "eta3: [2, 2, 1, 0.3, 0.3, 0.3], eta4: [20, 20, 20, 20, 20, 20]}",
        "simulation.duration_s=1.5"]),
    # a redundant arm (7 DoF: the null-space posture term) with URDF joint damping, implicit and explicit
    "panda-damping-implicit": ("quickstart", ["robot={name: panda, q0: home}", "simulation.duration_s=1.5"]),
    "panda-damping-explicit": ("quickstart", ["robot={name: panda, q0: home}",
                                              "simulation.friction_integration=explicit",
                                              "simulation.duration_s=1.5"]),
    # the planar 2-DoF arm (nv = 2) under Cartesian impedance on the x, y axes, RK4, friction, a wall
    "planar-cartesian-xy": ("planar2dof_ilc", [
        "reference={kind: quintic, space: cartesian, start: current, offset: [0.12, 0.0, 0.0], duration: 1.0}",
        "controller={type: cartesian_impedance, model: nominal, params: {inertia: 1.0, stiffness: 300.0, "
        "damping_ratio: 1.0, task_axes: [x, y]}}",
        "learner=null", "plant.actuation_delay_steps=0"]),
    # joint impedance with tight torque limits (saturating), an actuation delay and a lag, RK4 sub-steps
    "joint-impedance-limits": ("planar2dof_ilc", [
        "controller={type: joint_impedance, model: nominal, params: {inertia: 0.05, stiffness: 60.0}}",
        "plant.torque_limits=[1.5, 0.8]", "learner=null"]),
    "joint-impedance-lag-substeps": ("planar2dof_ilc", [
        "controller={type: joint_impedance, model: nominal, params: {inertia: 0.05, stiffness: 60.0}}",
        "plant.actuator_bandwidth_hz=40", "simulation.physics_dt_s=0.0005", "learner=null",
        "simulation.integrator=semi_implicit_euler"]),
}


@needs_kernel
@pytest.mark.parametrize("case", sorted(VARIANTS))
def test_kernel_matches_python_beyond_the_bundled_settings(case, monkeypatch):
    name, overrides = VARIANTS[case]
    py = _compare(name, overrides, monkeypatch)
    assert py.status == "ok"


def _random_feedforward(exp):
    ctx = exp.controller.context
    return np.random.default_rng(7).normal(0.0, 0.3, (ctx.n_steps, ctx.nv))


@needs_kernel
@pytest.mark.parametrize("controller", [None, "{type: joint_impedance, model: nominal, params: {inertia: 0.05, "
                                              "stiffness: 60.0}}"], ids=["pd_gravity", "joint_impedance"])
def test_kernel_adds_the_learned_feedforward_like_python(controller, monkeypatch):
    # the ILC learners' hook: a feed-forward torque profile per trial (planar2dof_ilc's second trial on)
    overrides = [] if controller is None else [f"controller={controller}", "learner=null"]
    py = _compare("planar2dof_ilc", overrides, monkeypatch, feedforward=_random_feedforward)
    assert py.status == "ok"


@needs_kernel
def test_kernel_friction_is_numpys_bit_for_bit():
    # numpy's SIMD tanh/exp differ from the C library's in the last bit for many inputs; the kernel
    # calls numpy's own loops, so its friction torques and slopes are the Python models' exactly
    from impctl.friction import Exponential, ViscousCoulomb

    assert kernel.available() and kernel._numpy_math
    rng = np.random.default_rng(0)
    models = [ViscousCoulomb(viscous=rng.uniform(0, 9, 6), coulomb=rng.uniform(0, 3, 6),
                             offset=rng.normal(0, 0.2, 6), smoothing_velocity=0.01),
              Exponential(eta1=rng.uniform(0, 9, 6), eta2=rng.uniform(0, 4, 6), eta3=rng.uniform(0, 2, 6),
                          eta4=rng.uniform(1, 100, 6), smoothing_velocity=0.003),
              Exponential(eta1=rng.uniform(0, 9, 6), eta2=rng.uniform(0, 4, 6), eta3=rng.uniform(0, 2, 6),
                          eta4=rng.uniform(1, 100, 6), literal_eq25=True)]
    for model in models:
        compiled = kernel._compiled_friction(kernel._module, model)
        for _ in range(300):
            v = rng.normal(0.0, 0.05, 6) * rng.choice([0.01, 1.0, 30.0])
            assert np.array_equal(compiled.torque(v), model.torque(v)), type(model).__name__
            assert np.array_equal(compiled.velocity_slope(v), model.velocity_slope(v)), type(model).__name__


@needs_kernel
def test_kernel_reports_divergence_like_python(monkeypatch):
    # a stiff controller on a 10 ms physics step blows up: same step, same status and message
    overrides = ["simulation.physics_dt_s=0.01", "simulation.control_dt_s=0.01",
                 "controller.params.stiffness=[1e6, 1e6, 1e6, 1e5, 1e5, 1e5]", "controller.params.inertia=0.01",
                 "simulation.duration_s=1.0", "plant.torque_limits=[1e6, 1e6, 1e6, 1e6, 1e6, 1e6]"]
    py, _ = _trial("quickstart", overrides, False, monkeypatch)
    ck, planned = _trial("quickstart", overrides, True, monkeypatch)
    assert planned and py.status == "diverged"
    assert (ck.status, ck.message, len(ck)) == (py.status, py.message, len(py))
    np.testing.assert_allclose(ck.q, py.q, rtol=0, atol=1e-9)


@needs_kernel
def test_rng_and_sensor_state_after_a_compiled_trial_match(monkeypatch):
    # a learning runner reuses the generator: the kernel must leave it (and the filter) as Python does
    after = {}
    for compiled in (False, True):
        monkeypatch.setenv(kernel.ENV_VAR, "1" if compiled else "0")
        scenario = load_scenario("quickstart", ["simulation.duration_s=0.5", *QUIET])
        exp = build(scenario)
        rng = np.random.default_rng(5)
        exp.simulator.run(exp.controller, exp.reference, exp.q0, duration_s=0.5, rng=rng)
        after[compiled] = (rng.normal(), exp.simulator.force_sensor.filter.y.copy())
    assert after[True][0] == after[False][0]
    np.testing.assert_allclose(after[True][1], after[False][1], rtol=0, atol=1e-12)


def test_python_path_when_switched_off_or_absent(monkeypatch):
    scenario = load_scenario("quickstart", ["simulation.duration_s=0.3", *QUIET])
    exp = build(scenario)
    monkeypatch.setenv(kernel.ENV_VAR, "0")
    assert kernel.plan(exp.simulator, exp.controller) is None
    assert "switched off" in kernel.describe() or "not installed" in kernel.describe()
    monkeypatch.setenv(kernel.ENV_VAR, "1")
    # the module missing (a failed build): plan() is None and run() still works
    monkeypatch.setattr(kernel, "_module", None)
    monkeypatch.setattr(kernel, "_import_error", "No module named '_impctl_kernel'")
    assert kernel.plan(exp.simulator, exp.controller) is None
    traj = exp.simulator.run(exp.controller, exp.reference, exp.q0, duration_s=0.3, rng=np.random.default_rng(0))
    assert traj.status == "ok" and len(traj) == 300


def test_what_the_kernel_does_not_cover():
    # Python-only controllers and plants, a sensing delay, noisy joints, a subclass's own friction law: Python
    for name, overrides, why in [
        ("li_ge_ur10_joint", [], "compiled_form"),
        ("quickstart", ["plant.sensing_delay_steps=1"], "sensing delay"),
        ("quickstart", ["plant.sensors.joint_position_noise_rad=1e-4"], "joint sensors"),
        ("jung_hsia_varying_ke", [], "environment"),
        ("huang_chien_ur10_rigid", [], "plant"),
    ]:
        exp = build(load_scenario(name, [*overrides, *QUIET]))
        reason = kernel.uncovered(exp.simulator, exp.controller)
        assert reason is not None and why in reason, (name, overrides, reason)
        assert not kernel.covers(exp.simulator, exp.controller)


def test_impctl_list_reports_the_kernel(capsys):
    from impctl.cli import main

    assert main(["list"]) == 0
    out = capsys.readouterr().out
    line = next(x for x in out.splitlines() if x.startswith("closed-loop kernel:"))
    assert line.startswith("closed-loop kernel: installed") == BUILT
