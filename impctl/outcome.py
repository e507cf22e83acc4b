"""Honest status of trials and runs: declared failure conditions and how a run is summarised.

Trial statuses (``summary.json`` → ``trials[i].status`` and ``reason``):

``ok``        the trial ran to its end and met none of the failure conditions.
``diverged``  the state became non-finite or exploded (the simulator's divergence policy), or
              the learner's own divergence rule flagged the trial (e.g. Roveda's friction
              learner: P(k) > ratio × min P; the reason names the rule).
``failed``    the trial ran to its end but met a task failure condition (:class:`FailureLimits`):
              lost contact in a force task, a force above the stated limit, actuators saturated
              over more than the stated fraction of the samples, a tracking error above the bound
              (its maximum, or its RMS over the last quarter of the trial).

Run statuses (``summary.json`` → ``status`` and ``status_reason``):

``ok``             every trial ``ok`` (and the learner's own exit condition met, when it has one).
``degraded``       the learned result (best trial) is ``ok`` but some trials failed or diverged
                   (the reason gives the count and the first reasons).
``not_converged``  the learner declares an exit condition (``Learner.result()["converged"]``)
                   that no trial met.
``diverged``       no trial is ``ok`` and at least one diverged (a single-trial run: it diverged).
``failed``         no trial is ``ok`` and none diverged (a single-trial run: it failed).
``stopped``        interrupted (Ctrl-C); what finished is kept.

The failure conditions are evaluated on the recorded ground truth (``wrench_true``, ``q``,
``tau``) — evaluation, never something a learner sees. ``best_trial`` is always an ``ok`` trial
(or null when there is none).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .trajectory import Trajectory

TRIAL_STATUSES = ("ok", "failed", "diverged")
RUN_STATUSES = ("ok", "degraded", "not_converged", "diverged", "failed", "stopped")


@dataclass(frozen=True)
class FailureLimits:
    """A task's declared failure conditions (None: not checked).

    force_max_n: the pressing force along the task's force axis may not exceed this (N).
    contact_loss_max_s: after the first contact (the force first above the task's
        ``contact_threshold_n``), the tool may be out of contact (zero force along the axis) for at
        most this long in one stretch (s); 0 means any separation fails.
    saturation_fraction_max: at most this fraction of the control samples may have a joint torque
        at the actuator limit (checked when the plant has torque limits).
    position_error_max_m / joint_error_max_rad: bound on the tracking error's maximum (Cartesian
        references: tool position error, m; joint references: ‖q_d − q‖, rad).
    position_error_rms_final_max_m / joint_error_rms_final_max_rad: bound on the tracking error's
        RMS over the last quarter of the trial (the steady state of an adapting controller, whose
        reference may start away from the tool; the metric ``position_error_rms_final_m``).
    """

    force_max_n: float | None = None
    contact_loss_max_s: float | None = None
    saturation_fraction_max: float | None = 0.05
    position_error_max_m: float | None = None
    joint_error_max_rad: float | None = None
    position_error_rms_final_max_m: float | None = None
    joint_error_rms_final_max_rad: float | None = None

    @classmethod
    def from_task(cls, task: dict) -> FailureLimits:
        cfg = task.get("failure") or {}
        return cls(**{k: cfg.get(k, getattr(cls, k)) for k in cls.__dataclass_fields__})


def saturation_fraction(tau: np.ndarray, torque_limit_nm: np.ndarray | None) -> float:
    """Fraction of samples at which any joint's applied torque is at its limit (relative 1e-9)."""
    tau = np.asarray(tau, dtype=float)
    if torque_limit_nm is None or tau.size == 0:
        return 0.0
    limit = np.asarray(torque_limit_nm, dtype=float)
    at_limit = np.abs(tau) >= limit * (1.0 - 1e-9)
    return float(np.mean(np.any(at_limit, axis=1)))


def longest_contact_loss_s(t: np.ndarray, force_n: np.ndarray, contact_n: float = 0.0) -> float:
    """Longest stretch (s) with zero pressing force after the first contact: the first sample with
    force > ``contact_n`` (N; the task's ``contact_threshold_n``, so that light touches during the
    approach, before the task's contact is made, are not a contact that was lost)."""
    f = np.asarray(force_n, dtype=float).reshape(-1)
    t = np.asarray(t, dtype=float).reshape(-1)
    touching = f > 0.0
    made = f > max(0.0, float(contact_n))
    if not made.any():
        return 0.0
    first = int(np.argmax(made))
    off = ~touching[first:]
    if not off.any():
        return 0.0
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    # run lengths of consecutive out-of-contact samples
    padded = np.concatenate([[False], off, [False]])
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    longest = int(np.max(edges[1::2] - edges[0::2]))
    return longest * dt


def assess_trial(traj: Trajectory, metrics: dict, limits: FailureLimits, task: dict,
                 torque_limit_nm: np.ndarray | None) -> list[str]:
    """The failure conditions ``traj`` meets, as human-readable reasons (empty: none)."""
    reasons: list[str] = []
    if len(traj) == 0:
        return ["the trial recorded no samples"]
    state = np.concatenate([np.ravel(traj.q), np.ravel(traj.v), np.ravel(traj.tau)])
    if not np.all(np.isfinite(state)):
        reasons.append("non-finite state or torque")
    if limits.saturation_fraction_max is not None and torque_limit_nm is not None:
        frac = saturation_fraction(traj.tau, torque_limit_nm)
        if frac > limits.saturation_fraction_max:
            reasons.append(f"actuators saturated in {100 * frac:.1f} % of the samples "
                           f"(limit {100 * limits.saturation_fraction_max:g} %)")
    bound = limits.position_error_max_m if traj.reference_space == "cartesian" else limits.joint_error_max_rad
    key, unit = (("position_error_max_m", "m") if traj.reference_space == "cartesian"
                 else ("joint_error_max_rad", "rad"))
    err = metrics.get(key)
    if bound is not None and err is not None and not err <= bound:
        reasons.append(f"tracking error {err:.4g} {unit} above the bound {bound:g} {unit}")
    cart = traj.reference_space == "cartesian"
    bound = limits.position_error_rms_final_max_m if cart else limits.joint_error_rms_final_max_rad
    err = metrics.get("position_error_rms_final_m" if cart else "joint_error_rms_final_rad")
    if bound is not None and err is not None and not err <= bound:
        reasons.append(f"final tracking error (RMS, last quarter of the trial) {err:.4g} {unit} "
                       f"above the bound {bound:g} {unit}")
    if limits.force_max_n is not None or limits.contact_loss_max_s is not None:
        axis = np.asarray(task.get("force_axis", (0.0, 0.0, 1.0)), dtype=float)
        axis = axis / np.linalg.norm(axis)
        fn = np.asarray(traj.wrench_true, dtype=float)[:, :3] @ axis
        if limits.force_max_n is not None:
            fmax = float(np.max(fn))
            if not fmax <= limits.force_max_n:
                reasons.append(f"force {fmax:.4g} N above the limit {limits.force_max_n:g} N "
                               f"(at t = {float(traj.t[int(np.argmax(fn))]):.3f} s)")
        if limits.contact_loss_max_s is not None and np.any(fn > 0.0):
            lost = longest_contact_loss_s(traj.t, fn, task.get("contact_threshold_n") or 0.0)
            if lost > limits.contact_loss_max_s:
                reasons.append(f"lost contact for {lost:.3g} s after the first contact "
                               f"(allowed {limits.contact_loss_max_s:g} s)")
    return reasons


def trial_outcome(traj: Trajectory, task_reasons: list[str], learner_record: dict) -> tuple[str, str]:
    """(status, reason) of one trial: simulator divergence, then the learner's divergence rule,
    then the task's failure conditions."""
    if traj.status == "diverged":
        return "diverged", traj.message or "the state diverged"
    if learner_record.get("diverged") is True:
        return "diverged", str(learner_record.get("divergence_reason") or "the learner's divergence rule")
    if task_reasons:
        return "failed", "; ".join(task_reasons)
    return "ok", ""


def _first_reasons(trials: list[dict], n: int = 3) -> str:
    bad = [t for t in trials if t.get("status") != "ok"]
    parts = [f"trial {t['k']} {t['status']}: {t.get('reason', '')}" for t in bad[:n]]
    if len(bad) > n:
        parts.append(f"... ({len(bad) - n} more)")
    return "; ".join(parts)


def summarise_run(trials: list[dict], converged: bool | None, convergence_reason: str = "",
                  stopped: bool = False) -> tuple[str, str]:
    """(status, reason) of a learning run from all its trials (module docstring)."""
    n = len(trials)
    n_div = sum(t.get("status") == "diverged" for t in trials)
    n_fail = sum(t.get("status") == "failed" for t in trials)
    n_ok = n - n_div - n_fail
    counts = ", ".join(x for x in (f"{n_div} of {n} trials diverged" if n_div else "",
                                   f"{n_fail} of {n} trials failed" if n_fail else "") if x)
    detail = f"{counts} ({_first_reasons(trials)})" if counts else ""
    if stopped:
        return "stopped", "interrupted" + (f"; {detail}" if detail else "")
    if n == 0:
        return "failed", "no trial ran"
    if n_ok == 0:
        return ("diverged" if n_div else "failed"), f"no trial succeeded: {detail}"
    if converged is False:
        why = convergence_reason or "the learner's exit condition was not met"
        return "not_converged", why + (f"; {detail}" if detail else "")
    if counts:
        return "degraded", detail
    return "ok", ""


def pick_best_trial(trials: list[dict], *candidates: int | None) -> int | None:
    """The first candidate that names an ``ok`` trial, else the last ``ok`` trial, else None."""
    ok = {t["k"] for t in trials if t.get("status") == "ok"}
    for c in candidates:
        if c is not None and int(c) in ok:
            return int(c)
    return max(ok) if ok else None
