"""Scenario validation, the CLI's exit codes and messages, results files, determinism."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from impctl.cli import main
from impctl.exceptions import ScenarioError
from impctl.experiment import run_scenario
from impctl.resources import bundled_scenarios, data_dir
from impctl.scenario import load_scenario
from impctl.trajectory import load_trajectories

QUICKSTART = data_dir("scenarios") / "quickstart.yaml"


def write_variant(tmp_path: Path, edit, name="variant.yaml") -> str:
    raw = yaml.safe_load(QUICKSTART.read_text())
    edit(raw)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(raw))
    return str(path)


def cli_error(args, capsys) -> str:
    code = main(args)
    captured = capsys.readouterr()
    assert code == 2, (code, captured.err)
    assert "Traceback" not in captured.err
    return captured.err.strip()


def test_unknown_key(tmp_path, capsys):
    f = write_variant(tmp_path, lambda r: r["controller"].update(parmas={}))
    assert cli_error(["validate", f], capsys) == (
        f"impctl: error: {f}: controller.parmas: unknown key; accepted keys here: "
        "friction, model, model_perturbation, params, type"
    )


def test_unknown_controller_parameter(tmp_path, capsys):
    f = write_variant(tmp_path, lambda r: r["controller"]["params"].update(damping_limits=[0, 1]))
    err = cli_error(["validate", f], capsys)
    assert err.startswith(
        f"impctl: error: {f}: controller.params.damping_limits: unknown parameter of "
        "'cartesian_impedance'; accepted: inertia, stiffness, damping, damping_ratio,"
    )


def test_wrong_type_and_shape(tmp_path, capsys):
    f = write_variant(tmp_path, lambda r: r["simulation"].update(duration_s="long"))
    assert cli_error(["validate", f], capsys) == (
        f"impctl: error: {f}: simulation.duration_s: expected a number, got str 'long'"
    )
    f = write_variant(tmp_path, lambda r: r["robot"].update(q0=[0.0, 1.0]))
    assert cli_error(["validate", f], capsys) == f"impctl: error: {f}: robot.q0: expected 6 values, got 2"


def test_stiffness_not_spd(tmp_path, capsys):
    f = write_variant(
        tmp_path, lambda r: r["controller"]["params"].update(stiffness=[1000, 1000, -5, 100, 100, 100])
    )
    assert cli_error(["validate", f], capsys) == (
        f"impctl: error: {f}: controller.params.stiffness: must be positive semi-definite, smallest eigenvalue -5"
    )


def test_nonpositive_dt(tmp_path, capsys):
    f = write_variant(tmp_path, lambda r: r["simulation"].update(physics_dt_s=0))
    assert (
        cli_error(["validate", f], capsys)
        == f"impctl: error: {f}: simulation.physics_dt_s: must be > 0, got 0"
    )


def test_rates_not_divisible(tmp_path, capsys):
    f = write_variant(tmp_path, lambda r: r["simulation"].update(control_dt_s=0.0025))
    assert cli_error(["validate", f], capsys) == (
        f"impctl: error: {f}: simulation.control_dt_s: control_dt (0.0025 s) must be an integer multiple of "
        "physics_dt (0.001 s); their ratio is 2.5"
    )


def test_missing_robot_urdf_and_frame(tmp_path, capsys):
    f = write_variant(tmp_path, lambda r: r["robot"].update(name="ur11"))
    assert cli_error(["validate", f], capsys).startswith(
        f"impctl: error: {f}: robot.name: unknown robot 'ur11': not a known name and not an existing .urdf file; "
        "known robots: panda, planar_2dof,"
    )
    f = write_variant(tmp_path, lambda r: r["robot"].update(name=None, urdf="missing/arm.urdf"))
    assert cli_error(["validate", f], capsys) == (
        f"impctl: error: {f}: robot.urdf: URDF file not found: {(tmp_path / 'missing/arm.urdf').resolve()}"
    )
    f = write_variant(tmp_path, lambda r: r["robot"].update(tool_frame="flange"))
    assert cli_error(["validate", f], capsys).startswith(
        f"impctl: error: {f}: robot.tool_frame: robot 'ur10' has no frame 'flange'; valid frames: universe,"
    )


def test_missing_required_and_bad_yaml(tmp_path, capsys):
    f = write_variant(tmp_path, lambda r: r.pop("reference"))
    assert cli_error(["validate", f], capsys) == f"impctl: error: {f}: reference: required key is missing"
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nrobot: [unclosed\n")
    assert cli_error(["validate", str(bad)], capsys).startswith(
        f"impctl: error: {bad}: not valid YAML (line 3"
    )
    assert cli_error(["validate", str(tmp_path / "none.yaml")], capsys).startswith(
        f"impctl: error: scenario file not found: {tmp_path / 'none.yaml'}; bundled scenarios:"
    )


def test_set_overrides_go_through_validation(capsys):
    assert cli_error(["validate", str(QUICKSTART), "--set", "simulation.integrator=leapfrog"], capsys) == (
        f"impctl: error: {QUICKSTART}: simulation.integrator: got 'leapfrog'; accepted: semi_implicit_euler, rk4"
    )
    assert cli_error(["validate", str(QUICKSTART), "--set", "controller.type"], capsys) == (
        f"impctl: error: {QUICKSTART}: --set expects KEY=VALUE, got 'controller.type'"
    )
    s = load_scenario(QUICKSTART, ["environment.stiffness_npm=8000", "plant.sensors.force_noise_n=0"])
    assert s.resolved["environment"]["stiffness_npm"] == 8000.0
    assert s.resolved["plant"]["sensors"]["force_noise_n"] == 0.0


def test_identification_scenarios_one_rule_for_run_validate_identify(tmp_path, capsys):
    """Every command that takes a scenario accepts an identification scenario (README)."""
    path = bundled_scenarios()["ur10_identification"]
    assert main(["validate", str(path)]) == 0
    assert "valid (ur10_identification, identification scenario" in capsys.readouterr().out
    assert main(["validate", "ur10_identification", "--set", "identification.training.duration_s=5"]) == 0
    capsys.readouterr()
    # validate runs the identification's own checks (without generating data)
    assert cli_error(["validate", str(path), "--set", "identification.model.method=magic"], capsys) == (
        f"impctl: error: {path}: identification.model.method: got 'magic'; accepted: ols, wls, "
        "physically_consistent, roveda_mass_com"
    )
    assert cli_error(["run", str(path), "--set", "identification.bogus=1"], capsys) == (
        f"impctl: error: {path}: identification.bogus: unknown key; accepted keys here: data, measurement, model, "
        "nominal, training, validation"
    )
    log = tmp_path / "log.csv"
    log.write_text("")
    assert cli_error(["identify", str(log), "--set", "seed=1"], capsys) == (
        f"impctl: error: {log}: --set applies to scenarios, not to a log"
    )
    missing = "identified:/nonexistent/model.yaml"
    assert cli_error(["validate", str(QUICKSTART), "--set", f"controller.model={missing}"], capsys) == (
        f"impctl: error: {QUICKSTART}: controller.model: identified model file not found: /nonexistent/model.yaml"
    )


def test_environment_point_rules(tmp_path):
    f = write_variant(tmp_path, lambda r: r["environment"].update(point_m=[0, 0, 0]))
    with pytest.raises(ScenarioError, match="give exactly one of point_m"):
        load_scenario(f)


def test_quickstart_results_and_determinism(tmp_path):
    s = load_scenario(QUICKSTART, ["simulation.duration_s=1.5"])
    a = run_scenario(s, tmp_path / "a", viewer=False, plots=False)
    b = run_scenario(
        load_scenario(QUICKSTART, ["simulation.duration_s=1.5"]), tmp_path / "b", viewer=False, plots=False
    )
    sa = json.loads((tmp_path / "a" / "summary.json").read_text())
    sb = json.loads((tmp_path / "b" / "summary.json").read_text())
    assert sa == sb
    assert sa["status"] == "ok" and sa["scenario"]["name"] == "quickstart"
    assert sa["impctl_version"]
    trajs = load_trajectories(tmp_path / "a" / "trajectory.npz")
    traj = trajs[""]
    np.testing.assert_array_equal(traj.wrench_measured, a.trajectories[""].wrench_measured)
    for name in ("t", "q", "v", "tau", "tool_position", "desired_position", "wrench_measured", "wrench_true"):
        assert getattr(traj, name).shape[0] == 1500
    # a different seed changes the sensor noise, hence the numbers
    c = run_scenario(
        load_scenario(QUICKSTART, ["simulation.duration_s=1.5"], seed=7), None, viewer=False, plots=False
    )
    assert not np.array_equal(c.trajectories[""].wrench_measured, traj.wrench_measured)
    assert b.summary["metrics"] == a.summary["metrics"]


def test_quickstart_presses_with_ten_newtons():
    result = run_scenario(load_scenario(QUICKSTART), None, viewer=False, plots=False)
    m = result.summary["metrics"]
    assert result.summary["status"] == "ok"
    assert m["force_final_n"] == pytest.approx(10.0, rel=0.03)


def test_divergence_is_a_status_not_a_crash(tmp_path):
    s = load_scenario(QUICKSTART, ["simulation.duration_s=0.5", "simulation.velocity_bound_radps=0.01"])
    result = run_scenario(s, tmp_path, viewer=False, plots=False)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "diverged" and "exceeds 0.01 rad/s" in summary["message"]
    assert len(load_trajectories(tmp_path / "trajectory.npz")[""].t) == len(result.trajectories[""].t) > 0


def test_console_script_exit_code(tmp_path):
    f = write_variant(tmp_path, lambda r: r["simulation"].update(duration_s=-1))
    proc = subprocess.run([sys.executable, "-m", "impctl.cli", "validate", f], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.strip() == f"impctl: error: {f}: simulation.duration_s: must be > 0, got -1"


def test_identified_model_presses_what_the_nominal_misses(tmp_path):
    """ur10_identification at full length; the identified model granted to the quickstart.

    (Every bundled scenario, with its default outputs, runs in test_bundled_scenarios.py.)
    """
    from impctl.identification import identify_from_source

    path = bundled_scenarios()["ur10_identification"]
    raw = yaml.safe_load(path.read_text())
    summary = identify_from_source(path, tmp_path)
    assert summary["n_base_parameters"] > 0
    # the identified model, granted to the quickstart's controller on the SAME true plant
    # (armature, perturbed masses, CoMs and inertias, friction) presses with the 10 N that
    # the nominal URDF model misses; the identified friction is compensated too
    plant = raw["plant"]["perturbation"]
    same_plant = [
        f"robot.armature_kgm2={raw['robot']['armature_kgm2']}",
        f"plant.perturbation.mass_scale={plant['mass_scale']}",
        f"plant.perturbation.com_offset_m={plant['com_offset_m']}",
        f"plant.perturbation.inertia_scale={plant['inertia_scale']}",
        f"plant.friction={raw['plant']['friction']}",
    ]
    forces = {}
    for model in (f"identified:{tmp_path / 'model.yaml'}", "nominal"):
        s = load_scenario(QUICKSTART, [*same_plant, f"controller.model={model}"])
        result = run_scenario(s, None, viewer=False, plots=False)
        assert result.summary["status"] == "ok"
        forces[model.split(":")[0]] = result.summary["metrics"]["force_final_n"]
    assert forces["identified"] == pytest.approx(10.0, rel=0.03), forces
    assert abs(forces["nominal"] - 10.0) > 3 * abs(forces["identified"] - 10.0), forces


@pytest.mark.parametrize(
    "overrides, message",
    [
        (["controller.params.damping_lambda=-1"], "controller.params.damping_lambda: must be a finite number >= 0, got -1"),
        (["controller.params.nullspace_stiffness=-1"],
         "controller.params.nullspace_stiffness: must be a finite number >= 0, got -1"),
        (["plant.perturbation.inertia_scale=-1"],
         "plant.perturbation.inertia_scale: must be > 0 (a scale of the link inertias), got -1.0"),
        (["controller.model=perturbed", "controller.model_perturbation.mass_offset_kg=-1000"],
         "controller.model_perturbation: perturbation gives body 1 (shoulder_pan_joint) a mass of -992.222 kg; "
         "masses must stay positive"),
        (["reference.offset=[0.0, 0.1]"], "reference.offset: expected 3 values like reference.start, got 2"),
        (["environment={stiffness_npm: 5, normal: [0, 0, 1]}"],
         "environment.kind: required key is missing; accepted: free, plane, moving_plane, force_pulses"),
        (["plant.payload={frame: tool0, mass_kg: 1.0, inertia_kgm2: [[-1, 0, 0], [0, 1, 0], [0, 0, 1]]}"],
         "plant.payload: payload inertia must be a symmetric positive semi-definite 3x3 matrix (kg·m²), "
         "got [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]"),
    ],
)
def test_more_bad_input_is_one_clear_message(overrides, message, capsys):
    args = ["validate", str(QUICKSTART)]
    for o in overrides:
        args += ["--set", o]
    err = cli_error(args, capsys)
    assert err.startswith(f"impctl: error: {QUICKSTART}: {message}"), err


def test_joint_reference_size_is_checked(capsys):
    ilc = str(data_dir("scenarios") / "planar2dof_ilc.yaml")
    err = cli_error(["validate", ilc, "--set", "reference.start=[0, 0, 0]", "--set", "reference.goal=[0, 0, 0]"], capsys)
    assert err == f"impctl: error: {ilc}: reference.start: a joint reference needs 2 joint positions (rad), got 3 values"


def test_unwritable_output_is_exit_2(tmp_path, capsys):
    blocker = tmp_path / "afile"
    blocker.write_text("")
    err = cli_error(["run", str(QUICKSTART), "--out", str(blocker), "--no-viewer", "--set", "simulation.duration_s=0.1"],
                    capsys)
    assert err == f"impctl: error: results folder {blocker} exists and is not a folder; choose another --out"
