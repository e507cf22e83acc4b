"""The compiled closed-loop kernel (impctl.sim.kernel, package kernel/) against the Python path.

``make`` builds the kernel; a trial it covers must give the Python loop's trajectory to 1e-12 (the
Pinocchio calls are the same compiled instantiations; only the rounding of the small dense
products differs). Without the kernel (not built, or ``IMPCTL_KERNEL=0``) every trial runs in
Python: those tests run whether or not it was built.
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


def _trial(name, overrides, compiled, monkeypatch, seed=None):
    scenario = load_scenario(name, [*overrides, *QUIET])
    exp = build(scenario)
    monkeypatch.setenv(kernel.ENV_VAR, "1" if compiled else "0")
    planned = kernel.covers(exp.simulator, exp.controller) and kernel.enabled() and kernel.available()
    duration = scenario.resolved["simulation"]["duration_s"]
    rng = np.random.default_rng(scenario.seed if seed is None else seed)
    traj = exp.simulator.run(exp.controller, exp.reference, exp.q0, duration_s=duration, rng=rng)
    return traj, planned, exp


def _deviation(a, b, relative=False) -> float:
    """Largest |a − b| over the logged fields; ``relative``: each field's divided by max(1, its largest |a|)."""
    assert len(a) == len(b) and sorted(a.info) == sorted(b.info)
    pairs = [(getattr(a, f), getattr(b, f)) for f in FIELDS] + [(a.info[k], b.info[k]) for k in a.info]
    return float(max(np.max(np.abs(x - y)) / (max(1.0, np.max(np.abs(x))) if relative else 1.0) for x, y in pairs))


def _covered() -> list[str]:
    names = []
    for name, path in bundled_scenarios().items():
        if is_identification_scenario(path):
            continue
        scenario = load_scenario(name, QUIET)
        if scenario.is_learning:
            continue
        exp = build(scenario)
        if kernel.covers(exp.simulator, exp.controller):
            names.append(name)
    return names


COVERED = _covered()


def test_some_bundled_scenario_is_covered():
    # the coverage rules are the kernel's own (no module needed): the quickstart is a trial it runs
    assert "quickstart" in COVERED


@needs_kernel
@pytest.mark.parametrize("name", COVERED)
def test_kernel_matches_python_on_bundled_scenarios(name, monkeypatch):
    py, planned_py, _ = _trial(name, [], False, monkeypatch)
    ck, planned_ck, _ = _trial(name, [], True, monkeypatch)
    assert not planned_py and planned_ck
    assert ck.status == py.status and ck.message == py.message
    assert _deviation(ck, py) <= 1e-12


@needs_kernel
@pytest.mark.parametrize(
    "overrides",
    [
        ["simulation.physics_dt_s=0.00025", "simulation.duration_s=2.0"],           # 4 physics sub-steps
        ["plant.sensors.force_noise=uniform", "plant.sensors.force_noise_n=0.5",
         "plant.sensors.force_cutoff_hz=null", "simulation.duration_s=2.0"],          # unfiltered, uniform
        ["environment.stiffness_npm=20000", "environment.damping_nspm=0", "simulation.duration_s=2.0"],
        ["environment={kind: free}", "simulation.duration_s=1.0"],
        ["simulation.integrator=rk4", "simulation.duration_s=2.0"],
        ["plant.sensors.force_noise_n=0", "plant.sensors.force_cutoff_hz=null", "simulation.duration_s=2.0"],
    ],
    ids=["substeps", "uniform-unfiltered", "stiff-wall", "free", "rk4", "exact-sensor"],
)
def test_kernel_matches_python_beyond_the_bundled_settings(overrides, monkeypatch):
    py, _, _ = _trial("quickstart", overrides, False, monkeypatch, seed=3)
    ck, planned, _ = _trial("quickstart", overrides, True, monkeypatch, seed=3)
    assert planned and ck.status == py.status == "ok"
    # relative to each quantity's size: the wall turns the last-bit differences of the tool position
    # (1e-16 m, from the small dense products' rounding) into force differences of k_w × 1e-16 N,
    # about 2e-12 N against 20000 N/m, however the kernel is written
    assert _deviation(ck, py, relative=True) <= 1e-12


@needs_kernel
def test_kernel_reports_divergence_like_python(monkeypatch):
    # a stiff controller on a 10 ms physics step blows up: same step, same status and message
    overrides = ["simulation.physics_dt_s=0.01", "simulation.control_dt_s=0.01",
                 "controller.params.stiffness=[1e6, 1e6, 1e6, 1e5, 1e5, 1e5]", "controller.params.inertia=0.01",
                 "simulation.duration_s=1.0", "plant.torque_limits=[1e6, 1e6, 1e6, 1e6, 1e6, 1e6]"]
    py, _, _ = _trial("quickstart", overrides, False, monkeypatch)
    ck, planned, _ = _trial("quickstart", overrides, True, monkeypatch)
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


def test_python_controllers_and_other_plants_are_not_covered():
    # a Python-only (joint-space) controller, an actuation delay, plant friction, noisy joints: Python
    for name, overrides in [
        ("li_ge_ur10_joint", []),
        ("quickstart", ["plant.actuation_delay_steps=1"]),
        ("quickstart", ["plant.friction={kind: viscous_coulomb, viscous: 0.5, coulomb: 1.0}"]),
        ("quickstart", ["plant.sensors.joint_position_noise_rad=1e-4"]),
    ]:
        exp = build(load_scenario(name, [*overrides, *QUIET]))
        assert not kernel.covers(exp.simulator, exp.controller), (name, overrides)


def test_impctl_list_reports_the_kernel(capsys):
    from impctl.cli import main

    assert main(["list"]) == 0
    out = capsys.readouterr().out
    line = next(x for x in out.splitlines() if x.startswith("closed-loop kernel:"))
    assert line.startswith("closed-loop kernel: installed") == BUILT
