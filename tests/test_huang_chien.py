"""Huang & Chien controllers on the flexible-joint electrically driven plant, and the Fourier basis.

Closed-loop properties measured against an impedance state integrated HERE (not the
controller's own x_i), so a wrong target-impedance integration in the controller fails.
Long reproductions (60 s, K sweeps, gain ranges) are in benchmarks/huang_chien_reproduction.py.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from impctl.approximators.fourier import FourierBasis
from impctl.controllers.huang_chien import fat_only_parameters
from impctl.exceptions import ImpctlError, ScenarioError
from impctl.scenario import build, load_scenario

FREE = "huang_chien_free"
FAT_ONLY = fat_only_parameters()


def _run(name, overrides, duration):
    exp = build(load_scenario(name, [*overrides, f"simulation.duration_s={duration}"]))
    traj = exp.simulator.run(
        exp.controller, exp.reference, exp.q0, exp.v0, duration_s=duration, rng=np.random.default_rng(0)
    )
    return traj, exp


def _impedance_error(traj, M=1.0, B=40.0, K=400.0):
    """‖x − x_i‖ with x_i from M(ẍ_i − ẍ_d) + B(ẋ_i − ẋ_d) + K(x_i − x_d) = w, x_i(0) = x(0), ẋ_i(0) = 0 (x, y)."""
    dt = traj.metadata["control_dt_s"]
    A = np.array([[0, 1, 0], [-K / M, -B / M, 1 / M], [0, 0, 0]]) * dt
    E = expm(A)
    x, xd, vd, w = (
        a[:, :2] for a in (traj.tool_position, traj.desired_position, traj.desired_velocity, traj.wrench_measured)
    )
    z = np.stack([x[0] - xd[0], -vd[0]])  # (2 states, 2 axes)
    err = np.empty(len(traj))
    for k in range(len(traj)):
        err[k] = np.linalg.norm(x[k] - xd[k] - z[0])
        z = E[:2, :2] @ z + E[:2, 2:3] * w[k]
    return err


def _as_known(path_name, tmp_path):
    import yaml

    from impctl.resources import bundled_scenarios

    raw = yaml.safe_load(bundled_scenarios()[path_name].read_text())
    raw["controller"]["type"], raw["controller"]["model"] = "huang_chien_known", "nominal"
    for key in FAT_ONLY:
        raw["controller"]["params"].pop(key, None)
    path = tmp_path / f"{path_name}_known.yaml"
    path.write_text(yaml.safe_dump(raw))
    return str(path)


def test_known_model_controller_holds_the_target_impedance_within_1_mm(tmp_path):
    """Section II-A on the voltage-driven plant, free space: steady-state ‖x − x_i‖ RMS < 1 mm
    (the 5 cm circle moves at 0.16 m/s), with volts and amperes far from the limits."""
    traj, _ = _run(_as_known(FREE, tmp_path), [], 3.0)
    assert traj.status == "ok"
    err = _impedance_error(traj)
    rms_last = np.sqrt(np.mean(err[-1000:] ** 2))
    assert rms_last < 1e-3, rms_last
    assert np.abs(traj.tool_position[:, 0] - traj.tool_position[0, 0]).max() > 0.03  # it really moves
    assert np.abs(traj.info["motor_voltage_v"]).max() < 24.0
    assert not traj.info["voltage_saturated"].any()


def test_known_model_error_grows_when_its_transmission_model_is_wrong(tmp_path):
    """The same controller believing the transmission 3x stiffer than it is: the error rises well above
    the matched case (the controller really uses its actuator model, it does not fit by feedback alone)."""
    path = _as_known(FREE, tmp_path)
    traj_ok, _ = _run(path, [], 2.0)
    traj_bad, _ = _run(path, ["controller.params.datasheet_scale={stiffness_nm_per_rad: 3.0}"], 2.0)
    e_ok = np.sqrt(np.mean(_impedance_error(traj_ok)[-1000:] ** 2))
    e_bad = np.sqrt(np.mean(_impedance_error(traj_bad)[-1000:] ** 2)) if traj_bad.status == "ok" else np.inf
    assert e_bad > 3 * e_ok, (e_ok, e_bad)


def test_fat_controller_reduces_its_error_from_zero_weights():
    """Section II-B, no link model, weights from zero, voltage limit on: the RMS error of the third
    2 s period is below half of the first one's, volts stay below 48 V and the weights stay bounded."""
    traj, _ = _run(FREE, [], 6.0)
    assert traj.status == "ok"
    err = _impedance_error(traj)
    per = np.sqrt(np.mean(err.reshape(3, -1) ** 2, axis=1))
    assert per[2] < 0.5 * per[0], per
    assert np.abs(traj.info["motor_voltage_v"]).max() < 48.0
    w = traj.info["weight_norms"]
    assert np.all(np.isfinite(w)) and w.max() < 100.0


def test_fat_with_excessive_adaptation_gain_ends_diverged_and_keeps_its_data():
    traj, _ = _run(FREE, ["controller.params.adaptation_scale=1000"], 3.0)
    assert traj.status == "diverged", traj.message
    assert 0 < len(traj) < 3000
    assert "diverged" in traj.message


def test_huang_chien_controllers_need_the_flexible_plant():
    with pytest.raises(ScenarioError, match="plant.transmission"):
        build(load_scenario(FREE, ["plant.transmission=null", "plant.motor=null"]))


def test_fourier_basis_represents_a_periodic_signal_and_rejects_bad_settings():
    basis = FourierBasis(2.0, 3)
    t = np.linspace(0.0, 4.0, 801)
    signal = 1.5 + 0.3 * np.cos(np.pi * t) - 0.7 * np.sin(3 * np.pi * t)
    W = basis.fit(t, signal)
    np.testing.assert_allclose(W, [1.5, 0.3, 0.0, 0.0, 0.0, 0.0, -0.7], atol=1e-12)
    np.testing.assert_allclose(basis(0.37), basis.many(np.array([0.37]))[0])
    # a harmonic above N is not representable: the residual stays
    W4 = basis.fit(t, np.cos(4 * np.pi * t))
    assert np.abs(basis.many(t) @ W4 - np.cos(4 * np.pi * t)).max() > 0.9
    with pytest.raises(ImpctlError, match="period_s"):
        FourierBasis(0.0, 3)
    with pytest.raises(ImpctlError, match="n_harmonics"):
        FourierBasis(1.0, -1)
