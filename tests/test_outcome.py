"""Honest status: failure conditions of a trial, the run's summary status, best_trial, exit codes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from impctl.cli import main
from impctl.outcome import (
    FailureLimits,
    assess_trial,
    longest_contact_loss_s,
    pick_best_trial,
    saturation_fraction,
    summarise_run,
)
from impctl.trajectory import Trajectory

LIGE_LITERAL = [
    "controller.params.centres=paper", "controller.params.switching=sign", "learner.params.law=current",
    "learner.params.lead_steps=0", "learner.params.q_filter_cutoff_hz=null", "learner.params.gain_bound=null",
]


def _traj(force_n, tau=None, dt=0.01, status="ok"):
    n = len(force_n)
    w = np.zeros((n, 6))
    w[:, 2] = force_n
    z = np.zeros((n, 2))
    return Trajectory(t=np.arange(n) * dt, q=z, v=z, tau=z if tau is None else np.asarray(tau, float),
                      desired_position=np.zeros((n, 3)), desired_velocity=np.zeros((n, 3)),
                      desired_acceleration=np.zeros((n, 3)), wrench_measured=w, wrench_true=w,
                      tool_position=np.zeros((n, 3)), tool_rotation=np.zeros((n, 3, 3)),
                      env_state=np.zeros((n, 0)), status=status, metadata={"reference_space": "cartesian"})


def test_contact_loss_counts_the_longest_gap_after_the_first_touch():
    t = np.arange(10) * 0.1
    f = np.array([0, 0, 0, 5, 5, 0, 0, 0, 5, 0], float)   # leading zeros are the approach
    assert longest_contact_loss_s(t, f) == pytest.approx(0.3)
    assert longest_contact_loss_s(t, np.zeros(10)) == 0.0


def test_contact_loss_counts_from_the_tasks_contact_threshold():
    """Light touches during the approach (below the task's contact_threshold_n) are not a contact that
    was lost; a separation after the force first passed the threshold is."""
    t = np.arange(12) * 0.1
    f = np.array([0, 2, 0, 0, 0, 6, 8, 0, 0, 7, 9, 9], float)   # a 2 N touch, contact at 6 N, a 0.2 s gap
    assert longest_contact_loss_s(t, f) == pytest.approx(0.3)               # from the first touch
    assert longest_contact_loss_s(t, f, contact_n=5.0) == pytest.approx(0.2)
    assert longest_contact_loss_s(t, np.array([0, 2, 0, 0, 3, 0], float), contact_n=5.0) == 0.0


def test_saturation_fraction_is_the_share_of_samples_with_a_joint_at_its_limit():
    tau = np.array([[1.0, 0.0], [2.0, 0.0], [0.5, -3.0], [0.0, 0.0]])
    assert saturation_fraction(tau, np.array([2.0, 3.0])) == 0.5
    assert saturation_fraction(tau, None) == 0.0


def test_assess_trial_names_each_condition_it_meets():
    task = {"force_axis": [0, 0, 1]}
    f = np.concatenate([np.zeros(5), np.full(10, 12.0), np.zeros(30), np.full(5, 40.0)])
    tau = np.zeros((f.size, 2))
    tau[:10, 0] = 5.0
    limits = FailureLimits(force_max_n=30.0, contact_loss_max_s=0.1, saturation_fraction_max=0.1,
                           position_error_max_m=0.01)
    reasons = assess_trial(_traj(f, tau), {"position_error_max_m": 0.02}, limits, task, np.array([5.0, 5.0]))
    assert len(reasons) == 4, reasons
    assert reasons[0] == "actuators saturated in 20.0 % of the samples (limit 10 %)"
    assert reasons[1] == "tracking error 0.02 m above the bound 0.01 m"
    assert reasons[2].startswith("force 40 N above the limit 30 N (at t = 0.450 s)")
    assert reasons[3] == "lost contact for 0.3 s after the first contact (allowed 0.1 s)"
    # within every limit: no reason
    ok = FailureLimits(force_max_n=50.0, contact_loss_max_s=0.5, saturation_fraction_max=0.25)
    assert assess_trial(_traj(f, tau), {}, ok, task, np.array([5.0, 5.0])) == []


def test_run_status_summarises_every_trial():
    ok = {"status": "ok"}
    div = {"status": "diverged", "reason": "boom"}
    fail = {"status": "failed", "reason": "force"}
    trials = lambda *ts: [{**t, "k": i + 1} for i, t in enumerate(ts)]   # noqa: E731
    assert summarise_run(trials(ok, ok), None) == ("ok", "")
    status, reason = summarise_run(trials(ok, div, ok, fail), None)
    assert status == "degraded"
    assert reason == "1 of 4 trials diverged, 1 of 4 trials failed (trial 2 diverged: boom; trial 4 failed: force)"
    assert summarise_run(trials(div, fail), None)[0] == "diverged"
    assert summarise_run(trials(fail, fail), None)[0] == "failed"
    status, reason = summarise_run(trials(ok, ok), False, "exit not met")
    assert (status, reason) == ("not_converged", "exit not met")
    assert summarise_run(trials(ok, div), None, stopped=True)[0] == "stopped"


def test_best_trial_never_names_a_trial_that_is_not_ok():
    trials = [{"k": 1, "status": "ok"}, {"k": 2, "status": "diverged"}, {"k": 3, "status": "ok"},
              {"k": 4, "status": "failed"}]
    assert pick_best_trial(trials, 2, 4) == 3          # no candidate is ok: the last ok trial
    assert pick_best_trial(trials, 4, 1) == 1
    assert pick_best_trial([{"k": 1, "status": "failed"}], 1) is None


# --- the three runs of issue #14, shortened -------------------------------------------------------


def _run(args, tmp_path, capsys):
    code = main(["run", *args, "--out", str(tmp_path), "--no-viewer", "--set", "outputs.plots=false"])
    out = capsys.readouterr()
    summary = json.loads((tmp_path / "summary.json").read_text())
    return code, out.out + out.err, summary


def test_ilc_with_a_gain_that_diverges_every_other_trial_is_not_ok(tmp_path, capsys):
    code, console, summary = _run(["planar2dof_ilc", "--set", "learner.params.gain_p=1.0e+6",
                                   "--set", "learner.trials=4"], tmp_path, capsys)
    assert code == 1
    assert summary["status"] == "degraded"
    statuses = [t["status"] for t in summary["trials"]]
    assert statuses == ["ok", "diverged", "ok", "diverged"]
    assert summary["status_reason"].startswith("2 of 4 trials diverged (trial 2 diverged: state diverged at t = ")
    assert "status: degraded (2 of 4 trials diverged" in console
    assert summary["metrics"]["best_trial"] in (1, 3)


def test_literal_li_ge_with_saturated_actuators_fails(tmp_path, capsys):
    args = ["li_ge_contact", "--set", "learner.trials=2"]
    for a in LIGE_LITERAL:
        args += ["--set", a]
    code, console, summary = _run(args, tmp_path, capsys)
    assert code == 1
    assert summary["status"] == "failed"
    assert summary["metrics"]["best_trial"] is None
    reason = summary["trials"][1]["reason"]
    assert reason.startswith("actuators saturated in ") and reason.endswith("% of the samples (limit 5 %)")
    assert "status: failed (no trial succeeded: 2 of 2 trials failed" in console


def test_roveda_force_tracking_with_literal_estimates_under_noise_is_not_ok(tmp_path, capsys):
    """Issue #14's second run: 0.2 N of F/T noise and the paper's raw estimates (noise peaks taken as
    force peaks, ξ grows ≈ 10 per trial): Remark 3 is never met, and the run says so."""
    code, console, summary = _run(["ur10_force_tracking", "--set", "plant.sensors.force_noise_n=0.2",
                                   "--set", "learner.params.force_filter_cutoff_hz=null",
                                   "--set", "learner.params.force_ratio_max=null",
                                   "--set", "learner.params.damping_ratio_max=null", "--set", "learner.trials=3"],
                                  tmp_path, capsys)
    assert code == 1 and summary["status"] == "not_converged"
    assert summary["status_reason"].startswith("Remark 3's exit conditions (|P_Gp| <= 0.1, |P_xi| <= 0.05) not met")
    assert "status: not_converged (Remark 3" in console
    xi = [t["xi"] for t in summary["trials"]]
    assert xi[0] == 1.0 and xi[2] > xi[1] > 10.0     # ξ keeps growing on noise peaks


def test_roveda_force_tracking_meets_remark_3_under_noise_with_robust_estimates(tmp_path, capsys):
    # the learner's noise robustness on a robot whose contact step rings at ξ = 1: the UR10 with 0.1 kg·m²
    # of armature at 0.25 ms (issue #12 removed it from the scenario; on the bare UR10 the step does not
    # overshoot, Remark 3 is met in trial 1 with ξ = 1, and the true force peaks at 12.1 N from the
    # loop's noise gain, not from ringing: tests/test_roveda_noise.py)
    code, console, summary = _run(["ur10_force_tracking", "--set", "plant.sensors.force_noise_n=0.2",
                                   "--set", "robot.armature_kgm2=0.1", "--set", "simulation.physics_dt_s=0.00025"],
                                  tmp_path, capsys)
    assert code == 0 and summary["status"] == "ok", summary.get("status_reason")
    last = summary["metrics"]["last"]
    assert abs(last["P_Gp"]) <= 0.1 and abs(last["P_xi"]) <= 0.05 and summary["metrics"]["trials_run"] <= 8
    # ... and the TRUE force of the exit trial is within 10 % of f_d (the learner saw only the noisy one)
    assert last["force_max_n"] < 11.0 and abs(last["force_final_n"] - 10.0) < 1.0


def test_bad_input_exits_2_and_a_failed_run_exits_1(tmp_path, capsys):
    assert main(["run", "planar2dof_ilc", "--set", "task.failure.force_max_n=-1", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "task.failure.force_max_n: must be >= 0, got -1" in err
    # the quickstart with a tracking bound it cannot meet: ran, failed, exit 1
    code, console, summary = _run(["quickstart", "--set", "task.failure.position_error_max_m=1.0e-6"], tmp_path,
                                  capsys)
    assert code == 1 and summary["status"] == "failed"
    assert summary["status_reason"].startswith("tracking error ")
    assert summary["status_reason"].endswith(" m above the bound 1e-06 m")
