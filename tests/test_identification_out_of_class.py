"""Identification against plants outside the regressor's class: LuGre/Stribeck friction, joint
elasticity, torque ripple; automatic friction-model selection; raw-torque validation."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

from impctl.friction import Exponential, ViscousCoulomb
from impctl.identification import roveda_excitation, roveda_table_ii_nominal
from impctl.identification.selection import select_friction_model
from impctl.identification.synthetic import LuGre, TorqueRipple, simulate_measurements, to_identification_data
from impctl.model import load_robot

ARMATURE = np.array([1.5, 1.5, 0.6, 0.2, 0.2, 0.2])
VISCOUS = np.array([75.0, 60.0, 30.0, 8.0, 15.0, 12.0])
COULOMB = np.array([20.0, 18.0, 10.0, 2.5, 2.8, 1.5])
SIGMA_NM = 0.1 * 12.7                       # current noise 0.1 A × k_t (Roveda: 12.7 N·m/A)


@pytest.fixture(scope="module")
def robots():
    ur10 = load_robot("ur10")
    true = ur10.perturbed(mass_scale=[1.0, 1.08, 0.93, 1.05, 0.95, 1.2], com_offset_m=0.01, inertia_scale=1.2)
    m = pin.Model(true.model)
    m.armature = ARMATURE
    return ur10, dataclasses.replace(true, model=m), roveda_table_ii_nominal(ur10)


def _logs(truth, duration=20.0, seed=0, **plant):
    ph = np.random.default_rng(1).uniform(0, 2 * math.pi, (2, 6))
    rng = np.random.default_rng(seed)
    out = []
    for table, phase in (("III", ph[0]), ("V", ph[1])):
        log = simulate_measurements(truth, roveda_excitation(table, truth.q_home, phase), duration, 125.0,
                                    rng=rng, current_noise_a=0.1, k_t_nmpa=12.7, **plant)
        out.append(to_identification_data(log))
    return out


def test_lugre_slides_on_its_stribeck_curve_and_lags_at_reversals():
    lg = LuGre(sigma0=[1e4], sigma1=[1.0], sigma2=[10.0], coulomb=[5.0], static=[8.0], stribeck_velocity=[0.05])
    t = np.arange(0.0, 3.0, 1e-3)                 # ≥ 37 bristle time constants g/(σ0|v|) at 0.01 rad/s
    for v in (0.01, 0.05, 0.3, -0.2):
        h = lg.simulate(t, np.full((len(t), 1), v))
        # g(v) sign(v) + σ2 v: 8 N·m breakaway fading to 5 N·m
        np.testing.assert_allclose(h[-1], lg.steady_state([[v]])[0], rtol=1e-9)
    assert lg.steady_state([[1e-6]])[0, 0] == pytest.approx(8.0, rel=1e-3)
    # a velocity reversal: the bristles take time to re-deflect (pre-sliding), so unlike any static
    # model the friction is not yet at its new sliding value one sample after the reversal
    V = np.where(t < 1.5, 0.1, -0.1)[:, None]
    h = lg.simulate(t, V)
    k = int(1.5 / 1e-3)
    h_new = lg.steady_state([[-0.1]])[0, 0]
    assert abs(h[k + 1, 0] - h_new) > 1.0
    assert h[-1, 0] == pytest.approx(h_new, rel=1e-6)


def test_elastic_joints_log_the_motor_side_and_ripple_is_periodic_in_it(robots):
    _, truth, _ = robots
    ref = roveda_excitation("III", truth.q_home)
    k = np.full(6, 5e3)
    rigid = simulate_measurements(truth, ref, 2.0, 125.0)
    elastic = simulate_measurements(truth, ref, 2.0, 125.0, joint_stiffness_nmprad=k)
    np.testing.assert_allclose(rigid.q, rigid.q_link)
    np.testing.assert_array_equal(elastic.q_link, rigid.q_link)
    link = pin.Model(truth.model)
    link.armature = np.zeros(6)
    d = link.createData()
    _, V, A = ref.sample_many(elastic.t)
    tau_s = np.array([pin.rnea(link, d, q, v, a) for q, v, a in zip(elastic.q_link, V, A, strict=True)])
    np.testing.assert_allclose(elastic.q - elastic.q_link, tau_s / k, atol=1e-12)     # q_m = q_l + τ_s/k
    assert np.abs(elastic.q - elastic.q_link).max() > 1e-3                               # visible (rad)
    rip = TorqueRipple(np.full(6, 0.5), np.full(6, 5.0), np.zeros(6))
    with_rip = simulate_measurements(truth, ref, 2.0, 125.0, ripple=rip)
    np.testing.assert_allclose(with_rip.tau - rigid.tau, 0.5 * np.sin(5.0 * rigid.q), atol=1e-9)


def test_selection_keeps_the_simple_model_in_class_and_picks_stribeck_out_of_class(robots):
    ur10, truth, nominal = robots
    vc = ViscousCoulomb(viscous=VISCOUS, coulomb=COULOMB, smoothing_velocity=1e-2)
    st = Exponential(eta1=VISCOUS, eta2=1.6 * COULOMB, eta3=COULOMB, eta4=np.full(6, 1 / 0.08),
                     smoothing_velocity=1e-3)
    (tr, _), (val, raw) = _logs(truth, friction=vc)
    sel = select_friction_model(tr, val, nominal, armature=True)
    assert sel.chosen == "viscous_coulomb", sel.table()
    vc_rms = sel.scores["viscous_coulomb"]["validation_rms_nm"]
    # the filtered figure is below the noise; against the RAW torques it cannot beat the noise
    raw_rms = float(np.sqrt(np.mean((raw - sel.result.predict_data(val)) ** 2)))
    assert vc_rms < 0.6 * SIGMA_NM and SIGMA_NM * 0.95 < raw_rms < SIGMA_NM * 1.15, (vc_rms, raw_rms)
    (tr, _), (val, _) = _logs(truth, friction=st)
    sel = select_friction_model(tr, val, nominal, armature=True)
    assert sel.chosen == "exponential", sel.table()
    s = sel.scores
    # the in-class model pays for the Stribeck plant: more than 1.5x the exponential's error
    assert s["viscous_coulomb"]["validation_rms_nm"] > 1.5 * s["exponential"]["validation_rms_nm"]
    assert s["none"]["validation_rms_nm"] > 10 * s["exponential"]["validation_rms_nm"]
