"""Jung & Hsia controller, circle reference and stiffness-patch plane.

Closed-loop checks on the PUMA 560 (3 DOF) in short runs (a few simulated seconds each):
- with the exact model and Φ = 0 the closed loop is the target impedance, so v of (9) ≈ 0, and
  with a wrong model it is not (the sign and form of (3), (4), (9));
- the network reduces ‖v‖ and the position error against the plain law with the same wrong model;
- the fixed-x_r baseline settles at the force predicted by statics, f = f_d (1/k̂ + 1/K)/(1/k_e + 1/K)
  (an independent formula), and the k̂_e reference at f_d with k̂_e → k_e;
- a diverging network ends the run with status "diverged" and keeps the data.
The long acceptance runs are in benchmarks/jung_hsia_reproduction.py.
"""

from __future__ import annotations

import numpy as np
import pytest

from impctl.exceptions import ImpctlError, ScenarioError
from impctl.experiment import run_scenario
from impctl.references import CircleReference
from impctl.scenario import load_scenario
from impctl.sim.contact import VaryingStiffnessPlane

EXACT_NO_FRICTION = ["controller.model=nominal", "plant.friction=null"]


def _run(name, overrides, out=None):
    sc = load_scenario(name, overrides)
    res = run_scenario(sc, out, viewer=False, plots=False)
    return sc, res, res.trajectories[""]


def _rms_norm(x):
    return float(np.sqrt(np.mean(np.sum(np.square(x), axis=1))))


# --- circle reference --------------------------------------------------------------------------
def test_circle_derivatives_and_geometry():
    ref = CircleReference([0.4, -0.1, 0.6], radius=0.08, period=4.0, ramp=1.0, shift=[0.02, 0, 0],
                          shift_duration=1.0)
    t = np.linspace(0.0, 9.0, 9001)
    pos, vel, acc = ref.sample_many(t)
    np.testing.assert_allclose(pos[0], [0.4, -0.1, 0.6], atol=1e-15)
    np.testing.assert_allclose(vel[0], 0.0, atol=1e-15)
    h = t[1] - t[0]
    np.testing.assert_allclose(np.gradient(pos, h, axis=0)[1:-1], vel[1:-1], atol=2e-5)
    np.testing.assert_allclose(np.gradient(vel, h, axis=0)[1:-1], acc[1:-1], atol=2e-3)
    centre = np.array([0.42, -0.18, 0.6])
    late = t > 1.0
    np.testing.assert_allclose(np.linalg.norm(pos[late] - centre, axis=1), 0.08, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(vel[t > 1.0], axis=1), 0.08 * 2 * np.pi / 4.0, atol=1e-12)
    one, _, _ = ref.sample(3.3)
    np.testing.assert_allclose(one, ref.sample_many(np.array([3.3]))[0][0])
    with pytest.raises(ImpctlError, match="axis_w must not be parallel"):
        CircleReference([0, 0, 0], 0.1, 1.0, axis_u=[1, 0, 0], axis_w=[2, 0, 0])


# --- stiffness patches -----------------------------------------------------------------------
def test_varying_stiffness_plane_patches():
    env = VaryingStiffnessPlane([5e4, 5e3], [-0.08], along=[0, 1, 0], damping_nspm=0.0,
                                point_m=[0.5, 0.0, 0.0], normal=[-1, 0, 0])
    f = env.force(np.array([0.502, 0.01, 0.0]), np.zeros(3))    # a = 0.01 > −0.08: 5e3
    np.testing.assert_allclose(f, [-5e3 * 0.002, 0, 0])
    f = env.force(np.array([0.502, -0.1, 0.0]), np.zeros(3))
    np.testing.assert_allclose(f, [-5e4 * 0.002, 0, 0])
    assert not env.force(np.array([0.49, 0.0, 0.0]), np.zeros(3)).any()
    np.testing.assert_array_equal(env.stiffness_along([[0.5, 0.01, 0.0], [0.5, -0.1, 0.0]]), [5e3, 5e4])
    env.reset(2.0)
    assert env.stiffness_at(np.array([0.5, 0.0, 0.0])) == 1e4
    with pytest.raises(ImpctlError, match="need 1 boundaries"):
        VaryingStiffnessPlane([1e3, 1e4], [], [0, 1, 0], 0.0, [0, 0, 0], [1, 0, 0])


def test_varying_plane_scenario_key_errors():
    with pytest.raises(ScenarioError, match=r"environment.boundaries_m: expected 1 values"):
        load_scenario("jung_hsia_varying_ke", ["environment.boundaries_m=[]"])


# --- the control law ---------------------------------------------------------------------------
def test_exact_model_gives_target_impedance_and_wrong_model_does_not():
    common = ["simulation.duration_s=2.0", "controller.params.compensator=none"]
    _, _, exact = _run("jung_hsia_free", common + EXACT_NO_FRICTION)
    _, _, wrong = _run("jung_hsia_free", common)
    v_exact = _rms_norm(exact.info["training_signal"][500:])
    v_wrong = _rms_norm(wrong.info["training_signal"][500:])
    # exact: only the filter and the one-step differentiation remain (m/s²)
    assert v_exact < 0.02, v_exact
    assert v_wrong > 50 * v_exact, (v_exact, v_wrong)
    assert _rms_norm(exact.info["position_error"][500:]) < 2e-4     # m


def test_network_beats_plain_impedance_with_the_same_wrong_model():
    res = {}
    for comp in ("none", "nn"):
        _, _, tr = _run("jung_hsia_free", ["simulation.duration_s=6.0", f"controller.params.compensator={comp}"])
        late = tr.t >= 4.0
        res[comp] = (_rms_norm(tr.info["training_signal"][late]), _rms_norm(tr.info["position_error"][late]))
        assert tr.status == "ok"
    assert res["none"][0] > 5 * res["nn"][0], res
    assert res["none"][1] > 5 * res["nn"][1], res


def _pressing(tr):
    return -tr.wrench_true[:, 0]


def test_fixed_reference_force_matches_statics_and_estimate_reaches_fd():
    k_e, guess, K, fd = 1e4, 3300.0, 2500.0, 20.0
    base = ["simulation.duration_s=4.0", "plant.sensors.force_noise_n=0.0", *EXACT_NO_FRICTION,
            "controller.params.compensator=none", "reference.period=1000.0"]   # (almost) still circle
    _, _, fixed = _run("jung_hsia_wall", base + ["controller.params.force_tracking=fixed"])
    predicted = fd * (1 / guess + 1 / K) / (1 / k_e + 1 / K)              # 28.08 N
    assert np.mean(_pressing(fixed)[-500:]) == pytest.approx(predicted, rel=0.01)
    _, _, est = _run("jung_hsia_wall", base)
    assert np.mean(_pressing(est)[-500:]) == pytest.approx(fd, rel=0.005)
    assert est.info["stiffness_estimate"][-1] == pytest.approx(k_e, rel=0.01)


def test_wall_with_noise_and_model_error_tracks_force():
    sc, res, tr = _run("jung_hsia_wall", ["simulation.duration_s=6.0"])
    f = _pressing(tr)[tr.t >= 4.0]
    assert abs(np.mean(f) - 20.0) < 0.4, np.mean(f)                      # 2 % of f_d
    k = tr.info["stiffness_estimate"][tr.t >= 4.0]
    assert np.all(np.abs(k / 1e4 - 1) < 0.05), (k.min(), k.max())


def test_diverging_network_ends_with_status_and_keeps_data(tmp_path):
    sc, res, tr = _run("jung_hsia_free", ["simulation.duration_s=3.0", "controller.params.learning_rate=50.0",
                                          "controller.params.max_weight_norm=100.0"], tmp_path)
    assert tr.status == "diverged" and "network diverged" in tr.message
    assert 0 < len(tr) < 3000
    assert np.all(tr.info["weight_norm"] <= 100.0)
    assert res.summary["status"] == "diverged"
    assert (tmp_path / "trajectory.npz").is_file()


@pytest.mark.parametrize("override, path", [
    ("controller.params.compensator=magic", "controller.params.compensator"),
    ("controller.params.push_direction=null", "controller.params.push_direction"),
    ("controller.params.freeze_after_s=-1", "controller.params.freeze_after_s"),
])
def test_bad_parameters_name_their_key(override, path):
    # parameter values are the controller's own checks: impctl.build.check (impctl validate) runs them
    from impctl.build import check

    with pytest.raises(ScenarioError, match=path.replace(".", r"\.")):
        check(load_scenario("jung_hsia_wall", [override]))
