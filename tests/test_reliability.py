"""Regression tests of issue #15: bad input refused cleanly, signals survived, run folders owned.

Each test names the input that used to crash, hang, be wrongly accepted or lose data.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from impctl.cli import main
from impctl.exceptions import ImpctlError, ModelError, SimulationDiverged
from impctl.resources import bundled_scenarios

SCENARIOS = bundled_scenarios()


def run_cli(*argv: str) -> tuple[int, str, str]:
    """impctl in-process: (exit code, stdout, stderr). Any exception escaping main() fails the test."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(argv))
    return code, out.getvalue(), err.getvalue()


def refused(*argv: str) -> str:
    code, _, err = run_cli(*argv)
    assert code == 2, err
    lines = [ln for ln in err.splitlines() if not ln.startswith("identify [")]  # progress lines of identify
    assert len(lines) == 1 and lines[0].startswith("impctl: error: "), err
    return lines[0]


# ------------------------------------------------------------------ sample limits


@pytest.mark.parametrize(
    "override, key, figure",
    [
        ("simulation.duration_s=1.0e+308", "simulation.duration_s", "inf samples"),  # was OverflowError
        ("simulation.duration_s=1.0e+9", "simulation.duration_s", "1e+12 samples"),  # was MemoryError
        ("simulation.duration_s=1.0e+5", "simulation.duration_s", "1e+08 samples"),  # was a 10 GB runaway
        ("simulation.control_dt_s=1.0e-9", "simulation.duration_s", "3e+09 samples"),  # was MemoryError
    ],
)
def test_sample_limit_names_the_key_and_the_override(override, key, figure):
    extra = ["--set", "simulation.physics_dt_s=1.0e-9"] if "control_dt" in override else []
    err = refused("validate", "quickstart", "--set", override, *extra)
    assert f"quickstart: {key}: " in err and figure in err
    assert "simulation.max_samples" in err and "1,000,000 samples" in err


def test_physics_step_limit_and_raising_the_limit():
    err = refused("validate", "quickstart", "--set", "simulation.physics_dt_s=1.0e-8")
    assert "simulation.physics_dt_s: 3 s at physics_dt_s 1e-08 s is 3e+08 physics steps" in err
    # a user who has the memory raises the limit
    code, out, err = run_cli("validate", "quickstart", "--set", "simulation.duration_s=2000.0",
                             "--set", "simulation.max_samples=3000000")
    assert code == 0, err
    err = refused("validate", "quickstart", "--set", "simulation.max_samples=0")
    assert "simulation.max_samples: expected an integer >= 1" in err


def test_learning_runs_count_the_trials_they_keep_in_memory():
    err = refused("validate", "li_ge_contact", "--set", "learner.keep_trials=all",
                  "--set", "simulation.duration_s=100.0")
    assert "× 30 trials held in memory = 3e+06 samples" in err
    # the default keeps first, best and latest: 4 trajectories at most
    code, _, err = run_cli("validate", "li_ge_contact", "--set", "learner.keep_trials=first_best_last",
                           "--set", "simulation.duration_s=100.0")
    assert code == 0, err


@pytest.mark.parametrize(
    "override, message",
    [
        # was a MemoryError at data generation (1e9 s), a ValueError traceback (1e308 s), a hang (1 ns step)
        ("identification.training.duration_s=1.0e+9",
         "identification.training.duration_s: 1e+09 s at control_dt_s 0.001 s is 1e+12 samples"),
        ("identification.validation.duration_s=1.0e+308", "identification.validation.duration_s: 1e+308 s at "),
        ("simulation.physics_dt_s=1.0e-9", "simulation.physics_dt_s: 60 s at physics_dt_s 1e-09 s is 6e+10 physics"),
        ("identification.data.sample_rate_hz=1.0e+9",
         "identification.training.duration_s: 60 s at 1e+09 Hz is 6e+10 samples, above the limit of 200,000"),
    ],
)
def test_identification_phases_are_bounded_at_validation(override, message):
    for cmd in ("validate", "identify"):  # identify refuses before generating any data
        assert message in refused(cmd, "ur10_identification", "--set", override)


# ------------------------------------------------------------------ wrong accepts


def test_zero_inertia_scale_is_refused():
    err = refused("validate", "quickstart", "--set", "plant.perturbation.inertia_scale=0")
    assert "plant.perturbation.inertia_scale: must be > 0" in err
    # a tiny scale leaves the mass matrix singular at q0 (NaN at the first step before)
    err = refused("validate", "quickstart", "--set", "plant.perturbation.inertia_scale=1.0e-30")
    assert "quickstart: plant: the mass matrix of ur10 (plant) at robot.q0 is not positive definite" in err


def test_misspelt_stop_metric_fails_validation_not_trial_1():
    err = refused("validate", "planar2dof_ilc", "--set", "learner.stop.metric=joint_eror_rms_rad")
    assert "learner.stop.metric: unknown metric 'joint_eror_rms_rad'; accepted: " in err
    assert "joint_error_rms_rad" in err and "ilc_update_norm_nm" in err
    for metric in ("joint_error_rms_rad", "ilc_update_norm_nm"):  # runner's and learner's names pass
        assert run_cli("validate", "planar2dof_ilc", "--set", f"learner.stop.metric={metric}")[0] == 0


def test_declared_metric_names_cover_what_learners_report(tmp_path):
    """Every per-trial metric that a bundled learning scenario reports is a declared name, so the
    validation of learner.stop.metric never refuses a real one."""
    from impctl import registry
    from impctl.experiment import run_scenario
    from impctl.metrics import TRIAL_METRIC_NAMES
    from impctl.scenario import load_scenario

    runner_keys = {"k", "status", "message", "reason", "controller"}
    for name in ("planar2dof_ilc", "li_ge_free", "ur10_friction_learning", "ur10_force_tracking"):
        raw = yaml.safe_load(SCENARIOS[name].read_text())
        duration = min(float(raw["simulation"]["duration_s"]), 1.0 if name != "ur10_force_tracking" else 2.0)
        sc = load_scenario(name, ["learner.trials=2", f"simulation.duration_s={duration}"])
        result = run_scenario(sc, None, viewer=False, plots=False)
        declared = registry.lookup("learner", raw["learner"]["type"]).metric_names
        for record in result.summary["trials"]:
            unknown = set(record) - set(TRIAL_METRIC_NAMES) - set(declared) - runner_keys
            assert not unknown, (name, unknown)


def _model_file(tmp_path) -> Path:
    """A real identified-model file (noise-free inverse dynamics, WLS)."""
    from impctl.identification import identify, roveda_excitation, simulate_inverse_dynamics, write_model_file
    from impctl.model import load_robot

    ur10 = load_robot("ur10")
    ref = roveda_excitation("III", ur10.q_home, 0.0)
    t = np.arange(0.0, 20.0, 0.02)
    Q, V, A = ref.sample_many(t)
    data = simulate_inverse_dynamics(ur10, Q, V, A, t=t, rng=np.random.default_rng(0))
    path = tmp_path / "model.yaml"
    write_model_file(path, identify(data, ur10, armature=True, method="wls"), ur10)
    return path


def test_truncated_or_damaged_model_file_is_refused(tmp_path):
    from impctl.identification import load_identified_model
    from impctl.model import load_robot

    ur10 = load_robot("ur10")
    path = _model_file(tmp_path)
    doc = yaml.safe_load(path.read_text())
    doc["accept_physically_inconsistent"] = True  # the WLS file's bodies are inconsistent; M(q) is fine
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    robot, friction = load_identified_model(path, ur10)  # the intact file loads
    assert friction is not None
    text = path.read_text()
    cut = text.index("armature_kgm2:")  # cut before armature and friction: used to load without them
    for n_chars in (cut, len(text) - 20, len(text) - 3):
        path.write_text(text[:n_chars])
        with pytest.raises(ModelError, match="incomplete identified-model file|not valid YAML"):
            load_identified_model(path, ur10)
    doc = yaml.safe_load(text)
    doc["bodies"][5]["parameters"][9] = -10.0  # Izz of the last body: a negative inertia
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    # even where inconsistent bodies are granted, a mass matrix that is not positive definite is not
    with pytest.raises(ModelError, match="mass matrix is not positive definite at q = .*physically inconsistent "
                       "bodies: .*wrist_3_joint"):
        load_identified_model(path, ur10)
    doc["accept_physically_inconsistent"] = False
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    with pytest.raises(ModelError, match=r"physically inconsistent inertial parameters \(.*bodies\[5\] \(wrist_3_joint\)"):
        load_identified_model(path, ur10)


def test_model_file_damaged_text_is_one_clear_error(tmp_path):
    """Found by the fuzz test: a model file with non-UTF-8 bytes raised UnicodeDecodeError, and
    the file was read without the scenario loader's limits (duplicate keys: the last one won)."""
    from impctl.identification import load_identified_model
    from impctl.model import load_robot

    ur10 = load_robot("ur10")
    path = _model_file(tmp_path)
    text = path.read_bytes()
    path.write_bytes(text[:100] + b"\xe9\xff" + text[100:])
    with pytest.raises(ModelError, match=r"model.yaml: not UTF-8 text: byte 0xe9 at offset 100"):
        load_identified_model(path, ur10)
    path.write_bytes(text + b"version: 1\n")
    with pytest.raises(ModelError, match=r"model.yaml: .*duplicate key 'version'"):
        load_identified_model(path, ur10)


# ------------------------------------------------------------------ non-finite and ill-typed values


def _numeric_leaves(node, path=()):
    if isinstance(node, bool):
        return
    if isinstance(node, (int, float)):
        yield path
    elif isinstance(node, dict):
        for k, v in node.items():
            yield from _numeric_leaves(v, (*path, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _numeric_leaves(v, (*path, i))


def _dotted(path) -> str:
    return "".join(f"[{p}]" if isinstance(p, int) else (f".{p}" if i else p) for i, p in enumerate(path))


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_no_key_of_a_bundled_scenario_accepts_nan_or_infinity(name):
    """Every number of every bundled scenario, set to NaN, +inf or -inf in turn, is refused by the
    schema with the key path (or its parent vector) named. Found by the fuzzer: the free-form
    parts (controller.params, learner.params, reference, friction) took them
    (li_ge_free's boundary_layer_radps = inf was accepted)."""
    import copy

    from impctl.exceptions import ScenarioError
    from impctl.loading import read_yaml
    from impctl.schema import IdentificationScenario, Scenario

    raw = read_yaml(SCENARIOS[name])  # YAML 1.2 as impctl reads it (1.0e5 is a number)
    cls = IdentificationScenario if "identification" in raw else Scenario
    leaves = list(_numeric_leaves(raw))
    assert len(leaves) >= 3
    for i, path in enumerate(leaves):
        tree = copy.deepcopy(raw)
        node = tree
        for p in path[:-1]:
            node = node[p]
        bad = (float("nan"), float("inf"), float("-inf"))[i % 3]
        node[path[-1]] = bad
        with pytest.raises(ScenarioError) as info:
            cls.from_dict(tree, source=name)
        key, wanted = info.value.key_path or "", _dotted(path)
        assert wanted == key or wanted.startswith((key + ".", key + "[")), (wanted, str(info.value))


@pytest.mark.parametrize(
    "overrides, message",
    [
        (["controller.params.boundary_layer_radps=.inf"],  # was accepted (fuzzer)
         "controller.params.boundary_layer_radps: expected a finite number, got inf"),
        (["environment.kind=[]"], "environment.kind: got []; accepted: free, plane"),  # TypeError: unhashable
        (["reference.kind={a: 1}"], "reference.kind: got {'a': 1}; accepted: "),
        (["reference.start=abc"], "reference.start: expected 'current' or a list of numbers, got str 'abc'"),
        (["reference.start=[a, b, c]"], "reference.start: expected 'current' or a list of numbers"),
        (["reference.start=[0.1, 0.2]"], "reference.start: a cartesian reference needs 3 tool coordinates (m), got 2"),
    ],
)
def test_free_form_values_are_refused_with_their_key(overrides, message):
    args = ["validate", "li_ge_free"]
    for o in overrides:
        args += ["--set", o]
    assert f"li_ge_free: {message}" in refused(*args)
    err = refused("validate", "quickstart", "--set", "reference.offset={x: 1}")  # was a ValueError traceback
    assert "quickstart: reference.offset: expected a list of numbers, got a mapping" in err


def test_friction_keys_and_kinds_are_checked_by_the_schema():
    err = refused("validate", "ur10_friction_learning", "--set", "plant.friction.zz=1")
    assert "plant.friction.zz: unknown parameter of 'exponential' friction; accepted: kind, eta1" in err
    err = refused("validate", "ur10_friction_learning", "--set", "plant.friction.kind=[1]")
    assert "plant.friction.kind: got [1]; accepted: none, viscous_coulomb, exponential" in err
    err = refused("validate", "ur10_identification", "--set", "identification.training.reference.kind=[1]")
    assert "identification.training.reference.kind: got [1]; accepted: sum_of_cosines, fourier" in err
    err = refused("validate", "ur10_identification", "--set",
                  "identification.data.tracking.kp=[4000, .nan, 2000, 500, 500, 500]")  # was accepted (fuzzer)
    assert "identification.data.tracking.kp: values must be finite" in err


def test_a_circle_without_space_starts_at_the_tool_not_at_q0(tmp_path):
    """'start: current' of a circle (cartesian by default) used the joint configuration q0 when the
    scenario did not repeat 'space: cartesian' (the PUMA's 3 joints made the sizes agree)."""
    from impctl.build import build
    from impctl.scenario import load_scenario

    raw = yaml.safe_load(SCENARIOS["jung_hsia_free"].read_text())
    del raw["reference"]["space"]
    path = tmp_path / "circle.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    exp = build(load_scenario(path))
    assert np.allclose(exp.reference.start, exp.tool_position0_m)
    assert not np.allclose(exp.reference.start, exp.q0)


# ------------------------------------------------------------------ identification input


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("logs")
    t = np.arange(0.0, 10.0, 0.01)
    q = np.sin(t[:, None] * np.arange(1, 7))
    tau = np.cos(t[:, None] * np.arange(1, 7))
    np.savez(d / "good.npz", t=t, q=q, tau=tau, robot=np.array("ur10"))
    blob = (d / "good.npz").read_bytes()
    (d / "truncated.npz").write_bytes(blob[: len(blob) // 2])
    np.savez(d / "strings.npz", t=t, q=np.array(["a"] * 6), tau=tau, robot=np.array("ur10"))
    head = "# robot: ur10\nt," + ",".join(f"q_{j}" for j in range(1, 7)) + "," + ",".join(
        f"tau_{j}" for j in range(1, 7))
    rows = [",".join(f"{x:.6g}" for x in (t[k], *q[k], *tau[k])) for k in range(len(t))]
    (d / "three_rows.csv").write_text("\n".join([head, *rows[:3]]) + "\n")
    (d / "long.csv").write_text("\n".join([head, *rows]) + "\n")
    (d / "latin1.csv").write_bytes(b"# robot: caf\xe9\n" + "\n".join([head, *rows[:50]]).encode())
    (d / "ragged.csv").write_text("\n".join([head, rows[0], rows[1] + ",1.0", *rows[2:40]]) + "\n")
    return d


@pytest.mark.parametrize(
    "name, message",
    [
        ("truncated.npz", "truncated.npz: not a readable .npz archive (BadZipFile"),
        ("strings.npz", "strings.npz: array 'q' must be numeric"),
        ("three_rows.csv", "three_rows.csv: 3 samples are too few for the zero-phase low-pass filter"),
        ("latin1.csv", "latin1.csv: not a UTF-8 text file"),
        ("ragged.csv", "ragged.csv: data row 2 has 14 values, the header names 13"),
    ],
)
def test_bad_logs_are_refused_with_the_file_named(logs, tmp_path, name, message):
    err = refused("identify", str(logs / name), "--out", str(tmp_path / "out"))
    assert message in err


def test_log_sample_limit_and_negative_seed(logs, tmp_path):
    err = refused("identify", str(logs / "long.csv"), "--out", str(tmp_path / "o"), "--max-log-samples", "500")
    assert "long.csv: 1e+03 samples, above the limit of 500 samples" in err and "--max-log-samples" in err
    for cmd in (("identify", str(logs / "good.npz")), ("identify", "ur10_identification"), ("run", "quickstart")):
        err = refused(*cmd, "--seed", "-1", "--out", str(tmp_path / "o"))  # was ValueError from numpy
        assert "--seed: expected an integer in 0 .. 2**63 - 1, got -1" in err


def test_identify_never_overwrites_its_input_log(logs, tmp_path):
    out = tmp_path / "id"
    code, _, err = run_cli("identify", str(logs / "good.npz"), "--out", str(out))
    assert code == 0, err
    saved = (out / "training_data.npz").read_bytes()
    err = refused("identify", str(out / "training_data.npz"), "--out", str(out))
    assert "is in the results folder" in err and "choose another --out" in err
    assert (out / "training_data.npz").read_bytes() == saved
    # a log of another name in the folder is an input the run neither writes nor removes
    other = out / "robot_log.npz"
    other.write_bytes((logs / "good.npz").read_bytes())
    assert run_cli("identify", str(other), "--out", str(out))[0] == 0
    assert other.is_file()
    # the folder holds this run's files, all of them listed in its manifest, and the other log
    manifest = json.loads((out / ".impctl-run.json").read_text())
    present = {p.name for p in out.iterdir() if not p.name.startswith(".")}
    assert manifest["status"] == "complete" and set(manifest["files"]) == present - {"robot_log.npz"}
    assert {"summary.json", "model.yaml", "training_data.npz", "validation_torques.png"} <= present


def test_identify_prints_the_fit_warnings_and_refuses_a_negative_seed(logs, tmp_path):
    """The rewritten pipeline dropped the fit's warnings from summary.json (the CLI printed none)."""
    from fuzz_strategies import good_log_arrays

    from impctl.identification import identify_from_source

    t, q, tau = good_log_arrays(100)  # 1 s at 100 Hz: too short to identify every parameter
    short = tmp_path / "short.npz"
    np.savez(short, t=t, q=q, tau=tau, robot=np.array("ur10"))
    code, _, err = run_cli("identify", str(short), "--out", str(tmp_path / "o"))
    assert code == 0, err
    assert "impctl: warning: ill-conditioned data (" in err
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert any(w.startswith("ill-conditioned data (") for w in summary["warnings"])
    with pytest.raises(ImpctlError, match=r"seed: expected an integer in 0 .. 2\*\*63 - 1, got -1"):
        identify_from_source(logs / "good.npz", tmp_path / "o2", seed=-1)  # the Python API, not only the CLI


def test_log_cholesky_start_of_a_strongly_inconsistent_body():
    """The bundled identification with inverse-dynamics data and 10 s phases crashed with
    'Matrix is not positive definite': a start body with tr(J) <= 0 but large eigenvalues."""
    from impctl.identification.least_squares import (
        log_cholesky_to_parameters,
        parameters_to_log_cholesky,
        pseudo_inertia,
    )

    pi = np.array([2.0, 0.1, -0.3, 0.2, -5.0, 0.4, -3.0, 0.1, 0.2, 1.0])  # negative inertias, tr J < 0
    assert np.trace(pseudo_inertia(pi)) < 0
    theta = parameters_to_log_cholesky(pi)
    J = pseudo_inertia(log_cholesky_to_parameters(theta))
    assert np.linalg.eigvalsh(J)[0] > 0  # moved inside the consistent set


def test_short_noisy_excitation_identifies_and_physically_consistent_is_not_worse_than_ols():
    """6 s of training with torque noise (crashed before); the consistent fit reports convergence and
    predicts the validation data as well as OLS (within 1 %)."""
    from impctl.identification import identify, roveda_excitation, simulate_inverse_dynamics, validation_metrics
    from impctl.identification.nominal import nominal_model
    from impctl.model import load_robot

    robot = load_robot("ur10").with_armature([1.5, 1.5, 0.6, 0.2, 0.2, 0.2])
    truth = robot.perturbed(mass_scale=1.05, inertia_scale=1.2)
    nominal = nominal_model(robot, "roveda_table_ii")
    rng = np.random.default_rng(3)

    def data(table, duration):
        ref = roveda_excitation(table, robot.q_home, rng.uniform(0, 2 * np.pi, 6))
        t = np.arange(0.0, duration, 1 / 125)
        Q, V, A = ref.sample_many(t)
        return simulate_inverse_dynamics(truth, Q, V, A, t=t, rng=rng, torque_noise_nm=3.0)

    train, val = data("III", 6.0), data("V", 10.0)
    kw = dict(friction="none", armature=True, prior=nominal)
    ols = identify(train, nominal, method="ols", **kw)
    pc = identify(train, nominal, method="physically_consistent", **kw)
    assert pc.extra["optimizer"]["converged"], pc.extra["optimizer"]
    rms_ols = np.array(validation_metrics(val.tau, ols.predict_data(val))["rms_nm"])
    rms_pc = np.array(validation_metrics(val.tau, pc.predict_data(val))["rms_nm"])
    assert np.all(rms_pc <= 1.01 * rms_ols), (rms_pc, rms_ols)


def test_too_short_excitation_falls_back_to_a_regularised_fit_with_a_warning():
    from impctl.identification import identify, roveda_excitation, simulate_inverse_dynamics
    from impctl.model import load_robot

    ur10 = load_robot("ur10")
    ref = roveda_excitation("III", ur10.q_home, 0.0)
    t = np.arange(0.0, 0.4, 1 / 125)  # 50 samples: far too short to excite 52 base parameters
    Q, V, A = ref.sample_many(t)
    data = simulate_inverse_dynamics(ur10, Q, V, A, t=t, rng=np.random.default_rng(0))
    res = identify(data, ur10, method="wls")
    assert res.extra["regularized"] and res.extra["unidentifiable"]
    assert "ill-conditioned data (50 samples; condition number" in res.warnings[0]
    assert np.all(np.isfinite(res.base_params))


# ------------------------------------------------------------------ simulator and Duan


class _Failing:
    """A controller whose numerics fail at t >= 0.05 s."""

    def reset(self):
        pass

    def constant_info(self):
        return {}

    def step(self, t, q, v, setpoint, wrench):
        if t >= 0.05:
            np.linalg.solve(np.zeros((3, 3)), np.ones(3))
        return np.zeros(len(v)), {}


def test_a_controller_linalg_error_ends_the_trial_diverged_with_its_data():
    from impctl.model import load_robot
    from impctl.references import reference_from_config
    from impctl.sim.plant import Plant
    from impctl.sim.simulator import Simulator

    robot = load_robot("planar_2dof")
    sim = Simulator(Plant(robot))
    ref = reference_from_config("constant", position=robot.q_home.tolist())
    traj = sim.run(_Failing(), ref, robot.q_home, duration_s=0.2, rng=np.random.default_rng(0))
    assert traj.status == "diverged" and "LinAlgError" in traj.message
    assert len(traj) == 50  # the 50 samples before the failing step are kept
    with pytest.raises(SimulationDiverged):
        Simulator(Plant(robot), divergence="raise").run(
            _Failing(), ref, robot.q_home, duration_s=0.2, rng=np.random.default_rng(0))
    stopped = sim.run(_Failing(), ref, robot.q_home, duration_s=0.2, rng=np.random.default_rng(0),
                      should_stop=lambda: True)
    assert stopped.status == "stopped" and len(stopped) == 0


def test_duan_plain_ds_from_an_unseen_start_ends_diverged(tmp_path):
    """stabilization: none from a start outside the demonstrations raised LinAlgError (singular
    matrix) in duan_unified.py; it ends 'diverged' with the reason and keeps its data."""
    code, out, err = run_cli("run", "duan_placement", "--out", str(tmp_path / "d"), "--no-viewer",
                             "--set", "controller.params.stabilization=none",
                             "--set", "robot.q0=[1.2, 0.4, 0.5, 1.0]", "--set", "outputs.plots=false")
    assert code == 1, err
    summary = json.loads((tmp_path / "d" / "summary.json").read_text())
    assert summary["status"] == "diverged"
    assert "the learned motion diverged: the desired position x_d left the demonstrations' region" in summary["message"]
    assert (tmp_path / "d" / "trajectory.npz").is_file()


# ------------------------------------------------------------------ run folders


def test_a_second_run_into_a_locked_folder_is_refused_with_the_pid(tmp_path):
    from impctl.rundir import RunDirectory

    out = tmp_path / "busy"
    with RunDirectory(out):
        err = refused("run", "quickstart", "--out", str(out), "--no-viewer", "--set", "simulation.duration_s=0.1")
        assert f"is in use by another impctl run (PID {os.getpid()})" in err
    assert not (out / "summary.json").exists()
    assert run_cli("run", "quickstart", "--out", str(out), "--no-viewer", "--set", "simulation.duration_s=0.1",
                   "--set", "outputs.plots=false")[0] == 0  # the lock is released with the run


def test_a_rerun_removes_the_previous_runs_outputs_only(tmp_path):
    out = tmp_path / "r"
    short = ["--set", "simulation.duration_s=0.2"]
    assert run_cli("run", "quickstart", "--out", str(out), *short)[0] == 0
    first = {p.name for p in out.iterdir()}
    assert {"summary.json", "trajectory.npz", "viewer.html"} <= first and any(n.endswith(".png") for n in first)
    (out / "my_notes.txt").write_text("mine")
    assert run_cli("run", "quickstart", "--out", str(out), "--no-viewer", "--set", "outputs.plots=false", *short)[0] == 0
    names = {p.name for p in out.iterdir() if not p.name.startswith(".")}
    assert names == {"summary.json", "trajectory.npz", "my_notes.txt"}  # no stale PNG or viewer.html
    manifest = json.loads((out / ".impctl-run.json").read_text())
    assert manifest["status"] == "complete" and manifest["files"] == ["summary.json", "trajectory.npz"]


@pytest.mark.parametrize("name", ["../..", "/tmp/elsewhere", "a/../../b", ".."])
def test_the_default_out_is_a_sanitised_name_inside_results(tmp_path, monkeypatch, name):
    monkeypatch.chdir(tmp_path)
    raw = yaml.safe_load(SCENARIOS["quickstart"].read_text())
    raw["name"] = name
    raw["simulation"]["duration_s"] = 0.05
    raw["outputs"] = {"plots": False, "viewer": False}
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(raw))
    code, out, err = run_cli("run", "s.yaml")
    assert code == 0, err
    written = [p for p in tmp_path.rglob("summary.json")]
    assert len(written) == 1 and written[0].parent.parent == tmp_path / "results", written


# ------------------------------------------------------------------ signals


def _start(args, out):
    return subprocess.Popen([sys.executable, "-m", "impctl.cli", *args, "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_every_stop_signal_ends_a_learning_run_with_its_finished_trials(tmp_path, sig):
    from impctl.trajectory import load_trajectories

    out = tmp_path / "run"
    proc = _start(["run", "planar2dof_ilc", "--no-viewer", "--set", "learner.trials=400",
                   "--set", "learner.keep_trials=all", "--set", "outputs.plots=false"], out)
    summary_path = out / "summary.json"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        with contextlib.suppress(OSError, ValueError):
            if len(json.loads(summary_path.read_text())["trials"]) >= 2:
                break
        time.sleep(0.05)
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 0, stderr
    assert f"{signal.Signals(sig).name}: stopping the run and saving what was simulated" in stderr
    summary = json.loads(summary_path.read_text())
    assert summary["status"] == "stopped"
    trials = summary["trials"]
    assert 2 <= len(trials) < 400
    assert all(r["status"] == "ok" for r in trials[:-1])
    reason = summary["metrics"]["stop_reason"]
    if trials[-1]["status"] == "stopped":  # the signal came during a trial: its part is kept too
        assert reason.startswith(f"interrupted during trial {trials[-1]['k']} (t = ")
    else:  # between two trials
        assert reason == f"interrupted after trial {trials[-1]['k']}"
    saved = load_trajectories(out / "trajectory.npz")
    assert sorted(saved) == [f"trial_{r['k']:03d}" for r in trials]  # every trial's data, none lost
    sim = yaml.safe_load(SCENARIOS["planar2dof_ilc"].read_text())["simulation"]
    n_full = round(sim["duration_s"] / sim["control_dt_s"])
    for r in trials:  # finished trials are complete; a stopped one has its part
        n = len(saved[f"trial_{r['k']:03d}"])
        assert n == n_full if r["status"] == "ok" else n < n_full


def test_a_single_run_keeps_the_part_it_simulated(tmp_path):
    from impctl.trajectory import load_trajectories

    out = tmp_path / "single"
    proc = _start(["run", "quickstart", "--no-viewer", "--set", "outputs.plots=false",
                   "--set", "simulation.duration_s=200.0"], out)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (out / ".impctl-run.json").exists():
        time.sleep(0.05)  # the folder is taken when the simulation starts (after imports and the build)
    time.sleep(1.0)
    proc.send_signal(signal.SIGTERM)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 0, stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "stopped" and "stopped by request at t = " in summary["message"]
    traj = load_trajectories(out / "trajectory.npz")[""]
    assert 0 < len(traj) < 200_000 and summary["metrics"]["duration_s"] == pytest.approx(len(traj) * 1e-3)


def test_view_stops_its_server_on_sigterm(tmp_path):
    """SIGTERM to impctl view orphaned its server child, still listening (SIGHUP and SIGINT: the
    same handler; all three in benchmarks/fuzz_inputs.py)."""
    out = tmp_path / "v"
    assert run_cli("run", "quickstart", "--out", str(out), "--no-viewer", "--set", "outputs.plots=false",
                   "--set", "simulation.duration_s=0.05")[0] == 0
    for sig in (signal.SIGTERM,):
        proc = subprocess.Popen([sys.executable, "-m", "impctl.cli", "view", str(out), "--no-browser"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = proc.stdout.readline()
        assert line.startswith("viewer: http://127.0.0.1:"), (line, proc.stderr.read() if proc.poll() else "")
        children = subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True, text=True).stdout.split()
        assert children, "the viewer's server child is running"
        proc.send_signal(sig)
        assert proc.wait(timeout=30) == 0
        for pid in children:
            deadline = time.monotonic() + 10
            while time.monotonic() < deadline and Path(f"/proc/{pid}").exists():
                time.sleep(0.05)
            assert not Path(f"/proc/{pid}").exists(), f"server {pid} left running after {signal.Signals(sig).name}"


def test_run_directory_rejects_a_file_as_out(tmp_path):
    from impctl.rundir import RunDirectory

    (tmp_path / "f").write_text("x")
    with pytest.raises(ImpctlError, match="exists and is not a folder"):
        RunDirectory(tmp_path / "f").acquire()
