"""Identification: regressor identities, base parameters, recovery, logs, model files, pipeline."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from impctl.exceptions import LogFormatError, ModelError
from impctl.friction import Exponential, ViscousCoulomb
from impctl.identification import (
    FourierReference,
    IdentificationData,
    RegressorLayout,
    base_structure,
    build_regressor,
    check_excitation,
    fourier_excitation,
    from_trajectory,
    identify,
    identify_from_source,
    is_physically_consistent,
    load_identified_model,
    load_log,
    roveda_excitation,
    roveda_table_ii_nominal,
    save_log,
    simulate_inverse_dynamics,
    validation_metrics,
    write_model_file,
)
from impctl.identification.least_squares import log_cholesky_to_parameters, parameters_to_log_cholesky
from impctl.identification.model_file import InconsistentModelWarning
from impctl.model import load_robot

ARMATURE = np.array([1.5, 1.5, 0.6, 0.2, 0.2, 0.2])
FRICTION = ViscousCoulomb(
    viscous=np.array([75.0, 60.0, 30.0, 8.0, 15.0, 12.0]), coulomb=np.array([20.0, 18.0, 10.0, 2.5, 2.8, 1.5])
)


@pytest.fixture(scope="module")
def ur10():
    return load_robot("ur10")


@pytest.fixture(scope="module")
def nominal(ur10):
    return roveda_table_ii_nominal(ur10)


@pytest.fixture(scope="module")
def truth(ur10):
    true = ur10.perturbed(mass_scale=[1.0, 1.08, 0.93, 1.05, 0.95, 1.2], com_offset_m=0.01, inertia_scale=1.2)
    m = pin.Model(true.model)
    m.armature = ARMATURE
    return dataclasses.replace(true, model=m)


def _data(robot, table, duration, rate, rng=None, sigma=0.0, friction=FRICTION, phase_seed=1):
    phase = np.random.default_rng(phase_seed).uniform(0, 2 * math.pi, 6)
    ref = roveda_excitation(table, robot.q_home, phase)
    t = np.arange(0.0, duration, 1.0 / rate)
    Q, V, A = ref.sample_many(t)
    return simulate_inverse_dynamics(robot, Q, V, A, t=t, friction=friction, rng=rng, torque_noise_nm=sigma)


def _rel_err(est, ref, floor=1e-6):
    return np.abs(est - ref) / np.maximum(np.abs(ref), floor)


# ------------------------------------------------------------------ regressor and base parameters


def test_regressor_times_parameters_is_inverse_dynamics_plus_friction(truth, ur10):
    rng = np.random.default_rng(0)
    Q = rng.uniform(-np.pi, np.pi, (20, 6))
    V, A = rng.standard_normal((20, 6)), rng.standard_normal((20, 6))
    layout = RegressorLayout(6, armature=True, offset=True)
    fr = dataclasses.replace(FRICTION, offset=np.array([0.5, -0.2, 0.1, 0.0, 0.3, -0.4]))
    W = build_regressor(ur10, layout, Q, V, A)  # nominal kinematics = true kinematics
    tau = W @ layout.parameter_vector(truth, fr)
    d = truth.create_data()
    expected = np.array([pin.rnea(truth.model, d, q, v, a) for q, v, a in zip(Q, V, A, strict=True)]) + fr.torque_many(
        V
    )
    np.testing.assert_allclose(tau, expected, rtol=1e-12, atol=1e-9)


def test_ur10_base_parameter_count_and_regrouping(ur10):
    s_in = base_structure(ur10, RegressorLayout(6, friction="none"))
    s_vc = base_structure(ur10, RegressorLayout(6))
    assert s_in.rank == 36 and s_in.pivoted_rank == 36  # FIGAROH's UR10 figure
    assert s_vc.rank == 48 and s_vc.n_inertial_base == 36  # + 12 friction columns
    assert "m[0]" in s_in.unidentifiable
    # W = W_b K on fresh samples
    rng = np.random.default_rng(5)
    Q, V, A = rng.uniform(-3, 3, (30, 6)), rng.standard_normal((30, 6)), rng.standard_normal((30, 6))
    W = build_regressor(ur10, s_vc.layout, Q, V, A)
    np.testing.assert_allclose(s_vc.base_regressor(W) @ s_vc.K, W, atol=1e-9)
    assert s_in.names[0].startswith("Izz[0] + ")


# ------------------------------------------------------------------ recovery


def test_noise_free_recovery_of_base_parameters(truth, nominal):
    train = _data(truth, "III", 30.0, 50.0)
    val = _data(truth, "V", 30.0, 50.0, phase_seed=2)
    res = identify(train, nominal, armature=True, method="ols")
    beta_true = res.structure.base_parameters(res.layout.parameter_vector(truth, FRICTION))
    assert res.structure.rank == 52
    assert np.max(_rel_err(res.base_params, beta_true)) < 1e-6
    rms = validation_metrics(val.tau, res.predict_data(val))["rms_nm"]
    assert max(rms) < 1e-6


def test_noisy_validation_rms_matches_noise_and_friction_within_5_percent(truth, nominal):
    sigma = np.array([1.3, 1.3, 1.0, 0.5, 0.5, 0.5])
    train = _data(truth, "III", 60.0, 100.0, np.random.default_rng(11), sigma)
    val = _data(truth, "V", 60.0, 100.0, np.random.default_rng(12), sigma, phase_seed=2)
    for method in ("ols", "wls"):
        res = identify(train, nominal, armature=True, method=method)
        rms = np.array(validation_metrics(val.tau, res.predict_data(val))["rms_nm"])
        assert np.all(np.abs(rms / sigma - 1.0) < 0.10), (method, rms / sigma)
        fr = res.friction_model()
        assert np.all(_rel_err(fr.viscous, FRICTION.viscous) < 0.05)
        assert np.all(_rel_err(fr.coulomb, FRICTION.coulomb) < 0.05)
        se = res.standard_errors
        assert np.all(np.isfinite(se)) and np.all(se >= 0)
    assert res.joint_weights is not None and res.joint_weights[5] > res.joint_weights[0]


def test_physically_consistent_and_mass_com_fits(truth, nominal):
    sigma = 0.5
    train = _data(truth, "III", 30.0, 50.0, np.random.default_rng(3), sigma)
    val = _data(truth, "V", 30.0, 50.0, np.random.default_rng(4), sigma, phase_seed=2)
    ols = identify(train, nominal, armature=True, method="ols")
    rms_ols = np.array(validation_metrics(val.tau, ols.predict_data(val))["rms_nm"])
    for method in ("physically_consistent", "roveda_mass_com"):
        res = identify(train, nominal, armature=True, method=method, max_evaluations=150)
        pi = res.standard_params
        np.testing.assert_allclose(res.structure.K @ pi, res.base_params, rtol=1e-12, atol=1e-12)
        if method == "physically_consistent":
            assert all(is_physically_consistent(pi[10 * j : 10 * j + 10]) for j in range(6))
        rms = np.array(validation_metrics(val.tau, res.predict_data(val))["rms_nm"])
        # Roveda's fit keeps the CAD inertias, so it may lose a little; neither may lose much
        assert np.all(rms < rms_ols * 1.15), (method, rms / rms_ols)


def test_log_cholesky_round_trip_and_jacobian():
    rng = np.random.default_rng(2)
    theta = rng.normal(size=10) * 0.5
    pi, jac = log_cholesky_to_parameters(theta, with_jacobian=True)
    assert is_physically_consistent(pi)
    np.testing.assert_allclose(log_cholesky_to_parameters(parameters_to_log_cholesky(pi, margin=0.0)), pi, atol=1e-12)
    eps = 1e-6
    fd = np.array(
        [
            (log_cholesky_to_parameters(theta + eps * e) - log_cholesky_to_parameters(theta - eps * e)) / (2 * eps)
            for e in np.eye(10)
        ]
    ).T
    np.testing.assert_allclose(jac, fd, rtol=1e-6, atol=1e-8)


def test_exponential_friction_by_nonlinear_least_squares(truth, nominal):
    fe = Exponential(
        eta1=np.array([60.0, 50, 30, 8, 12, 10]),
        eta2=np.array([25.0, 20, 12, 3.5, 3.5, 2.5]),
        eta3=np.array([20.0, 16, 10, 2.5, 2.7, 1.5]),
        eta4=np.array([5.0, 8, 10, 3, 4, 6]),
    )
    train = _data(truth, "III", 15.0, 20.0, friction=fe)
    res = identify(train, nominal, armature=True, friction="exponential", method="ols")
    got = res.friction_model()
    assert isinstance(got, Exponential)
    np.testing.assert_allclose(got.params_vector(), fe.params_vector(), rtol=1e-5)
    assert res.names[-1] == "eta4[5]" and res.units[-1] == "s/rad"


def test_rank_deficient_data_is_reported_and_regularised_towards_the_prior(nominal):
    t = np.arange(0.0, 5.0, 0.01)
    q = np.tile(nominal.q_home, (t.size, 1))  # the robot never moves
    z = np.zeros_like(q)
    m, d = nominal.model, nominal.create_data()
    tau = np.array([pin.computeGeneralizedGravity(m, d, qk) for qk in q])  # the nominal's statics
    data = IdentificationData(t, q, z, z, tau)
    res = identify(data, nominal)
    assert res.extra["regularized"] is True
    assert res.warnings and "ill-conditioned" in res.warnings[0]
    # velocity-dependent columns are never excited: reported by name
    assert {f"viscous[{j}]" for j in range(6)} <= set(res.extra["unidentifiable"])
    # the ridge keeps what the data cannot see at the prior (here the nominal, which also explains
    # the data): the fit reproduces the static torques and stays at the nominal base parameters
    np.testing.assert_allclose(res.predict_data(data), tau, atol=1e-6 * np.abs(tau).max())
    names = res.structure.names
    friction = [i for i, nm in enumerate(names) if nm.startswith(("viscous", "coulomb"))]
    np.testing.assert_allclose(res.base_params[friction], 0.0, atol=1e-9)  # the prior has no friction


# ------------------------------------------------------------------ excitation


def test_fourier_reference_derivatives_and_rest_start(ur10):
    ref, report = fourier_excitation(ur10, np.random.default_rng(0), n_candidates=3, optimize=False)
    q0, v0, a0 = ref.sample(0.0)
    np.testing.assert_allclose(q0, ur10.q_home, atol=1e-12)
    np.testing.assert_allclose(v0, 0.0, atol=1e-12)
    np.testing.assert_allclose(a0, 0.0, atol=1e-12)
    t = np.linspace(0.1, 9.9, 50)
    h = 1e-6
    qp, vp, _ = ref.sample_many(t + h)
    qm, vm, _ = ref.sample_many(t - h)
    _, v, a = ref.sample_many(t)
    np.testing.assert_allclose((qp - qm) / (2 * h), v, atol=1e-6)
    np.testing.assert_allclose((vp - vm) / (2 * h), a, atol=1e-5)
    assert report["violations"] == []
    assert np.isfinite(report["condition_number"]) and report["condition_number"] > 1
    # periodic: the series returns to its start after one period
    np.testing.assert_allclose(ref.sample(ref.period_s)[0], q0, atol=1e-9)
    assert isinstance(ref, FourierReference)


def test_roveda_excitation_speed_grows_with_duration(ur10):
    ref = roveda_excitation("III", ur10.q_home)
    short = check_excitation(ur10, ref, 60.0, 100.0)
    long = check_excitation(ur10, ref, 120.0, 100.0)
    assert short["violations"] == []
    assert any("joint 6" in v and "peak speed" in v for v in long["violations"])
    assert long["joints"][5]["qd_max_radps"] > short["joints"][5]["qd_max_radps"]


# ------------------------------------------------------------------ logs


def test_log_round_trip_csv_with_currents(tmp_path, truth):
    data = _data(truth, "III", 2.0, 50.0)
    path = tmp_path / "log.csv"
    save_log(path, data, robot="ur10", current_k_t=12.7)
    back = load_log(path)
    assert back.robot == "ur10" and back.notes["k_t_nmpa"] == [12.7] * 6
    np.testing.assert_allclose(back.tau, data.tau, rtol=1e-12)
    np.testing.assert_allclose(back.a, data.a, rtol=1e-12)


def test_log_without_derivatives_is_filtered_and_differentiated(tmp_path, truth):
    data = _data(truth, "V", 20.0, 125.0)
    path = tmp_path / "log.npz"
    np.savez(path, t=data.t, q=data.q, tau=data.tau, robot=np.array("ur10"))
    back = load_log(path, cutoff_hz=10.0)
    k = back.notes["trimmed_samples_each_end"]
    assert k > 0 and back.n_samples == data.n_samples - 2 * k
    ref = data.select(slice(k, data.n_samples - k))
    assert np.max(np.abs(back.v - ref.v)) < 1e-3 * np.max(np.abs(ref.v)) + 1e-4
    assert np.max(np.abs(back.a - ref.a)) < 2e-2 * np.max(np.abs(ref.a)) + 1e-3


def test_log_format_errors(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("t,q_1,speed_1,tau_1\n0,0,0,0\n")
    with pytest.raises(LogFormatError, match="unknown column 'speed_1'"):
        load_log(p)
    p.write_text("# robot: ur10\nt,q_1,qd_1,qdd_1,current_1\n0,0,0,0,1\n0.01,0,0,0,1\n")
    with pytest.raises(LogFormatError, match="k_t"):
        load_log(p)
    p.write_text("t,q_1,q_3,tau_1,tau_2\n0,0,0,0,0\n")
    with pytest.raises(LogFormatError, match="q_1..q_2"):
        load_log(p)


# ------------------------------------------------------------------ model files


def test_model_file_round_trip_reproduces_predictions(tmp_path, truth, nominal, ur10):
    train = _data(truth, "III", 20.0, 50.0)
    val = _data(truth, "V", 10.0, 50.0, phase_seed=2)
    res = identify(train, nominal, armature=True, method="wls")
    path = tmp_path / "model.yaml"
    doc = write_model_file(path, res, nominal)
    assert doc["standard_parameters_method"] == "min_norm_correction"
    assert doc["base_parameters_max_deviation"] < 1e-8
    # an OLS/WLS fit corrected by the minimum norm is not physically consistent: refused by default
    assert doc["physically_consistent"] is False
    with pytest.raises(ModelError, match=r"physically inconsistent inertial parameters \(bodies\[0\]"):
        load_identified_model(path, ur10)
    with pytest.warns(InconsistentModelWarning, match="granting a physically inconsistent model"):
        robot, fr = load_identified_model(path, ur10, on_inconsistent="warn")
    d = robot.create_data()
    tau = np.array(
        [pin.rnea(robot.model, d, q, v, a) for q, v, a in zip(val.q, val.v, val.a, strict=True)]
    ) + fr.torque_many(val.v)
    np.testing.assert_allclose(tau, res.predict_data(val), atol=1e-6)
    np.testing.assert_allclose(tau, val.tau, atol=1e-6)  # noise-free: the loaded model is exact
    with pytest.raises(ModelError, match="identified for robot 'ur10'"):
        load_identified_model(path, load_robot("ur5"))
    bad = yaml.safe_load(path.read_text())
    bad["bodies"][2]["parameters"] = [1.0, 2.0]
    path.write_text(yaml.safe_dump(bad))
    with pytest.raises(ModelError, match=r"bodies\[2\]\.parameters must be 10 numbers"):
        load_identified_model(path, ur10)


# ------------------------------------------------------------------ closed loop and pipeline


def _closed_loop_traj(truth, nominal, duration, physics_dt):
    from impctl.identification.pipeline import DEFAULTS, _closed_loop

    ref = roveda_excitation("III", truth.q_home, np.random.default_rng(9).uniform(0, 2 * math.pi, 6))
    return _closed_loop(
        nominal,
        truth,
        FRICTION,
        ref,
        duration,
        {"physics_dt_s": physics_dt, "control_dt_s": 1e-3},
        truth.effort_limit,
        DEFAULTS["data"]["tracking"],
        (0.0, 0.0),
        np.random.default_rng(0),
    )


def test_closed_loop_data_with_exact_differences_recover_the_plant(truth, nominal):
    traj, info = _closed_loop_traj(truth, nominal, 12.0, 1e-3)
    assert max(info["max_tracking_error_rad"]) < 0.1
    data = from_trajectory(traj, derivatives="difference")
    res = identify(data, nominal, armature=True)
    beta_true = res.structure.base_parameters(res.layout.parameter_vector(truth, FRICTION))
    assert np.max(res.residual_rms_per_joint) < 1e-6
    assert np.max(_rel_err(res.base_params, beta_true, floor=1e-3)) < 1e-4


def test_identify_from_scenario_writes_outputs(tmp_path):
    scenario = {
        "name": "tiny_identification",
        "seed": 3,
        "robot": {"name": "ur10", "armature_kgm2": ARMATURE.tolist()},
        "plant": {
            "perturbation": {"mass_scale": 1.1},
            "friction": {
                "kind": "viscous_coulomb",
                "viscous": FRICTION.viscous.tolist(),
                "coulomb": FRICTION.coulomb.tolist(),
            },
        },
        "identification": {
            "nominal": "roveda_table_ii",
            "training": {
                "reference": {"kind": "sum_of_cosines", "table": "III", "phase": "random"},
                "duration_s": 60,
            },
            "validation": {
                "reference": {"kind": "sum_of_cosines", "table": "V", "phase": "random"},
                "duration_s": 10,
            },
            "data": {"source": "inverse_dynamics", "sample_rate_hz": 50},
            "measurement": {"current_noise_a": 0.05, "k_t_nmpa": 12.7},
            "model": {"armature": True, "method": "wls", "compare": ["ols"]},
        },
        "outputs": {"plots": False},
    }
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(scenario))
    out = tmp_path / "out"
    summary = identify_from_source(path, out)
    for key in ("parameters", "model", "report", "validation_json", "training_data", "validation_data"):
        assert Path(summary["files"][key]).is_file(), key
    assert (out / "summary.json").is_file()
    assert summary["n_base_parameters"] == 52 and summary["n_inertial_base_parameters"] == 40
    sigma = 12.7 * 0.05
    rms = np.array(summary["validation"]["rms_nm"])
    assert np.all(np.abs(rms / sigma - 1) < 0.2)
    assert summary["validation_raw_torques"] is None          # inverse-dynamics data are not filtered
    assert "| [N m] | 1 | 2 | 3 | 4 | 5 | 6 |" in (out / "validation.md").read_text()
    with pytest.warns(InconsistentModelWarning):
        robot, fr = load_identified_model(out / "model.yaml", load_robot("ur10"), on_inconsistent="warn")
    assert robot.model.armature[3] > 0 and isinstance(fr, ViscousCoulomb)
    assert any("physically inconsistent" in n for n in summary["notes"])
    # a log written by the run identifies again through the log path (70/30 split)
    again = identify_from_source(out / "training_data.npz", tmp_path / "again")
    assert again["kind"] == "log" and again["n_base_parameters"] == 52
    # strict keys
    scenario["identification"]["model"]["metod"] = "ols"
    path.write_text(yaml.safe_dump(scenario))
    from impctl.exceptions import ScenarioError

    with pytest.raises(ScenarioError, match=r"identification\.model\.metod: unknown key; accepted keys here: armature, "):
        identify_from_source(path, out)


def test_physically_consistent_model_file_loads_and_a_marked_inconsistent_one_warns(tmp_path, truth, nominal, ur10):
    train = _data(truth, "III", 20.0, 50.0, np.random.default_rng(3), 0.5)
    res = identify(train, nominal, armature=True, method="physically_consistent", max_evaluations=100)
    path = tmp_path / "pc.yaml"
    doc = write_model_file(path, res, nominal)
    assert doc["physically_consistent"] is True
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_identified_model(path, ur10)                      # no warning, no error
    # one body made non-physical by hand (Ixx > Iyy + Izz: a triangle inequality broken)
    bad = yaml.safe_load(path.read_text())
    p = bad["bodies"][3]["parameters"]
    p[4] = 10.0 * (abs(p[6]) + abs(p[9]) + 1.0)
    path.write_text(yaml.safe_dump(bad))
    with pytest.raises(ModelError, match=r"bodies\[3\] \(wrist_1_joint\): smallest pseudo-inertia eigenvalue -"):
        load_identified_model(path, ur10)
    bad["accept_physically_inconsistent"] = True
    path.write_text(yaml.safe_dump(bad))
    with pytest.warns(InconsistentModelWarning, match=r"bodies\[3\]"):
        load_identified_model(path, ur10)
    bad["accept_physically_inconsistent"] = "yes"
    path.write_text(yaml.safe_dump(bad))
    with pytest.raises(ModelError, match="accept_physically_inconsistent must be true or false"):
        load_identified_model(path, ur10)


def test_closed_loop_filtered_data_keep_the_raw_torques_for_validation(truth, nominal):
    """The pipeline's 10 Hz filter lowers the validation RMS below the noise; against the raw
    torques (Roveda Table VI's data) the figure cannot beat the noise σ."""
    traj, _ = _closed_loop_traj(truth, nominal, 20.0, 1e-3)
    sigma = 1.27
    kw = dict(rng=np.random.default_rng(5), torque_noise_nm=sigma, derivatives="filter", cutoff_hz=10.0,
              sample_rate_hz=125.0)
    data = from_trajectory(traj, **kw)
    assert data.tau_raw is not None and data.tau_raw.shape == data.tau.shape
    res = identify(data.select(slice(0, 1500)), nominal, armature=True, method="wls")
    val = data.select(slice(1500, None))
    pred = res.predict_data(val)
    filt = np.sqrt(np.mean((val.tau - pred) ** 2, axis=0))
    raw = np.sqrt(np.mean((val.tau_raw - pred) ** 2, axis=0))
    assert np.all(filt < 0.6 * sigma), filt
    assert np.all(raw > 0.95 * sigma) and np.all(raw < 1.3 * sigma), raw


def test_friction_auto_chooses_on_a_hold_out_and_reports_the_choice(tmp_path):
    # a Stribeck (exponential) truth: the automatic choice must leave the regressor's own
    # viscous + Coulomb family for the exponential model, and say so in the summary
    stribeck = {"kind": "exponential", "eta1": FRICTION.viscous.tolist(), "eta2": (1.6 * FRICTION.coulomb).tolist(),
                "eta3": FRICTION.coulomb.tolist(), "eta4": 12.5, "smoothing_velocity": 0.001}
    scenario = {
        "name": "auto_friction",
        "seed": 3,
        "robot": {"name": "ur10", "armature_kgm2": ARMATURE.tolist()},
        "plant": {"perturbation": {"mass_scale": 1.1}, "friction": stribeck},
        "identification": {
            "nominal": "roveda_table_ii",
            "training": {"reference": {"kind": "sum_of_cosines", "table": "III", "phase": "random"},
                         "duration_s": 40},
            "validation": {"reference": {"kind": "sum_of_cosines", "table": "V", "phase": "random"},
                           "duration_s": 10},
            "data": {"source": "inverse_dynamics", "sample_rate_hz": 50},
            "measurement": {"current_noise_a": 0.05, "k_t_nmpa": 12.7},
            "model": {"armature": True, "method": "wls", "friction": "auto"},
        },
        "outputs": {"plots": False},
    }
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(scenario))
    summary = identify_from_source(path, tmp_path / "out")
    sel = summary["friction_selection"]
    assert sel["chosen"] == "exponential", sel
    s = sel["scores"]
    assert s["viscous_coulomb"]["validation_rms_nm"] > 1.5 * s["exponential"]["validation_rms_nm"]
    assert summary["method"] == "exponential_nls" and summary["friction"]["kind"] == "exponential"
