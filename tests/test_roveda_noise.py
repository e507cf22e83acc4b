"""Roveda's force-tracking learner under F/T-sensor noise (issue #14): the estimates, the bound on ξ,
and the bundled scenario on the bare UR10 with 0.2 N of noise."""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.signal import butter, lfilter

from impctl.cli import main
from impctl.controllers.roveda import RovedaForceTrackingImpedance
from impctl.learning.base import LearnerContext
from impctl.learning.roveda import RovedaForceTrackingLearner
from impctl.logged import declarations

DT = 0.008                     # Roveda V: 125 Hz
M_AXIS, K_AXIS = 10.0, 100.0   # Roveda V-B's target inertia (kg) and stiffness (N/m) along x


def xi_sampled_bound(m_kg: float, k_npm: float, dt_s: float) -> float:
    """The largest ξ of Roveda eq. (20) that a loop sampled every dt still realises as damping.

    Along the force axis the command holds the acceleration −(G_d/M) ẋ for one period, so the
    velocity changes per period by the factor 1 − G_d dt / M; it decays without reversing its sign
    each period only while G_d dt / M <= 1, i.e. with G_d = 2 ξ √(K M): ξ <= √(M/K) / (2 dt)."""
    return math.sqrt(m_kg / k_npm) / (2.0 * dt_s)


class _Sink:
    """A force-tracking controller as the learner sees it (TracksForce + its axis impedance)."""

    def target_force_n(self):
        return 10.0

    def set_force_tracking_gains(self, gp, xi):
        self.gains = (gp, xi)

    def force_axis_impedance(self):
        return M_AXIS, K_AXIS


def _ctx():
    return LearnerContext(model=None, control_dt_s=DT, n_steps=3, nq=6, nv=6, reference=None,
                          tool_frame="tool0", duration_s=3 * DT, rng=np.random.default_rng(0))


def _trial(zeta, *, sensor_sigma=0.2, fluctuation_n=0.0, seed=0, wn=20.0, t_contact=2.0, T=9.0):
    """A measured force: free space (sensor noise only), a touch rising to 5 N over the 0.2 s before
    t_contact (the controller detects contact at 5 N), then the step 5 N → 10 N of
    a second-order system with damping ratio ``zeta``, plus a slow closed-loop force fluctuation of
    rms ``fluctuation_n`` (white noise low-passed at 1.5 Hz: what the bare UR10's loop makes of the
    sensor noise) and the sensor's white noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, T, DT)
    tau = np.clip(t - t_contact, 0.0, None)
    if zeta < 1:
        wd = wn * math.sqrt(1 - zeta**2)
        y = 1 - np.exp(-zeta * wn * tau) * (np.cos(wd * tau) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * tau))
    else:
        y = 1 - np.exp(-wn * tau) * (1 + wn * tau)
    touching = t >= t_contact
    f = np.where(touching, 5.0 + 5.0 * y, np.clip(25.0 * (t - t_contact + 0.2), 0.0, 5.0))
    if fluctuation_n:
        b, a = butter(2, 1.5 / (0.5 / DT))
        slow = lfilter(b, a, rng.normal(size=t.size + 500))[500:]
        f = f + np.where(touching, fluctuation_n * slow / slow.std(), 0.0)
    f = f + rng.normal(0.0, sensor_sigma, t.size)
    traj = SimpleNamespace(t=t, info={"contact_force": f, "in_contact": touching.astype(float)}, status="ok",
                           message="", metadata={"control_dt_s": DT,
                                                 "logged": declarations(RovedaForceTrackingImpedance.logged)})
    return traj, f


def _update(traj):
    lrn = RovedaForceTrackingLearner(_ctx())
    lrn.prepare(_Sink(), 1)
    return lrn, lrn.update(1, traj)


def test_sensor_noise_is_measured_before_contact():
    # 0.3 N of sensor noise, a 0.7 N slow loop fluctuation in contact: σ̂ is the sensor's, not the loop's
    _, m = _update(_trial(1.0, sensor_sigma=0.3, fluctuation_n=0.7)[0])
    assert m["force_noise_n"] == pytest.approx(0.3, rel=0.15)
    assert m["force_fluctuation_n"] == pytest.approx(0.7, rel=0.35)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_slow_force_fluctuation_is_not_read_as_ringing(seed):
    """An over-damped response (ζ = 1: no overshoot) under a 0.6 N slow fluctuation and 0.2 N of sensor
    noise: no peaks, ξ_c = 1, no overshoot in (24), so ξ is not raised and Remark 3 is met."""
    _, m = _update(_trial(1.0, fluctuation_n=0.6, seed=seed)[0])
    assert m["n_peaks"] == 0 and m["xi_c"] == 1.0
    assert abs(m["P_xi"]) <= 0.05 and m["stop"]


@pytest.mark.parametrize("zeta", [0.08, 0.15])
def test_ringing_is_still_found_under_fluctuation_and_noise(zeta):
    """A ringing response (a 5 N step, ζ known) under a 0.3 N slow fluctuation and 0.2 N noise: the
    successive lobes give eq. (21)'s ξ_c near ζ (at ζ = 0.15 the second peak, 1.2 N, is at the
    resolution: then the overshoot alone gives it), and eq. (24) sees the overshoot."""
    traj, _ = _trial(zeta, fluctuation_n=0.3, seed=4)
    lrn, m = _update(traj)
    assert m["n_peaks"] == (2 if zeta < 0.1 else 1) and m["xi_c"] == pytest.approx(zeta, abs=0.06)
    overshoot = 5.0 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
    assert -m["P_xi"] * 10.0 == pytest.approx(overshoot, abs=0.8)
    assert not m.get("stop") and lrn.xi > 1.0


def test_xi_is_kept_within_the_sampled_loops_bound():
    """A response that keeps ringing (ξ_c ≈ 0 whatever ξ): eq. (23) alone would add ≈ 10 per trial;
    ξ stays at or below √(M/K) / (2T) ≈ 19.8 (derived here, not imported)."""
    bound = xi_sampled_bound(M_AXIS, K_AXIS, DT)
    lrn = RovedaForceTrackingLearner(_ctx())
    sink = _Sink()
    for k in range(1, 6):
        lrn.prepare(sink, k)
        assert 0.0 <= sink.gains[1] <= bound + 1e-9
        lrn.update(k, _trial(0.02, sensor_sigma=0.0, seed=k)[0])
    assert lrn.xi == pytest.approx(bound)
    # null: the paper's unbounded (23)
    free = RovedaForceTrackingLearner(_ctx(), damping_ratio_max=None)
    for k in range(1, 4):
        free.prepare(sink, k)
        free.update(k, _trial(0.02, sensor_sigma=0.0, seed=k)[0])
    assert free.xi > bound


def test_bare_ur10_meets_remark_3_with_0_2_n_of_noise(tmp_path, capsys):
    """The bundled scenario as shipped (bare UR10), 0.2 N of F/T noise, seed 1 (before issue #14's
    fix: ξ ran to 41–55 over 7 trials, beyond the sampled loop's bound, and the run ended failed)."""
    code = main(["run", "ur10_force_tracking", "--set", "plant.sensors.force_noise_n=0.2", "--seed", "1",
                 "--set", "outputs.plots=false", "--set", "outputs.viewer=false", "--out", str(tmp_path)])
    capsys.readouterr()
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert code == 0 and summary["status"] == "ok", summary.get("status_reason")
    assert summary["metrics"]["learned"]["converged"] and summary["metrics"]["trials_run"] <= 8
    last = summary["metrics"]["last"]
    assert abs(last["P_Gp"]) <= 0.1 and abs(last["P_xi"]) <= 0.05
    bound = xi_sampled_bound(M_AXIS, K_AXIS, DT)
    assert all(0.0 <= t["xi"] <= bound for t in summary["trials"])
    # the TRUE force stays far from the failure bound (30 N) and settles near f_d
    assert max(t["force_max_n"] for t in summary["trials"]) < 20.0
    assert abs(last["force_final_n"] - 10.0) < 3.0


def test_damping_ratio_max_rejects_bad_input():
    from impctl.exceptions import ImpctlError

    for bad in ("max", -1.0, 0.0):
        with pytest.raises(ImpctlError, match="damping_ratio_max"):
            RovedaForceTrackingLearner(_ctx(), damping_ratio_max=bad)
    assert RovedaForceTrackingLearner(_ctx(), damping_ratio_max=12.0).xi_max == 12.0
