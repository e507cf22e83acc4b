"""Discrete-time ILC helpers shared by the learners: the Q-filter and the lead shift."""

from __future__ import annotations

import numpy as np

from ..exceptions import ImpctlError


class QFilter:
    """Zero-phase Butterworth low-pass (``filtfilt``) of learned profiles along time.

    The usual robustness filter of discrete-time ILC: it keeps the learning from amplifying
    high frequencies the plant does not repeat. ``cutoff_hz`` None disables it (identity).
    Profiles are arrays (N, ...) over the N samples of a trial.
    """

    def __init__(self, cutoff_hz: float | None, order: int, control_dt_s: float, label: str = "learner.params",
                 key: str = "q_filter_cutoff_hz"):
        from scipy.signal import butter  # deferred: heavy SciPy import
        self.coefficients = None
        if cutoff_hz is None:
            return
        nyquist = 0.5 / control_dt_s
        if not 0 < cutoff_hz < nyquist:
            raise ImpctlError(f"{label}.{key} must be in (0, {nyquist:g}) Hz, got {cutoff_hz}")
        if int(order) < 1:
            raise ImpctlError(f"{label}.q_filter_order must be >= 1, got {order}")
        self.coefficients = butter(int(order), cutoff_hz / nyquist)

    def __call__(self, profile: np.ndarray) -> np.ndarray:
        from scipy.signal import filtfilt  # deferred: heavy SciPy import
        if self.coefficients is None:
            return profile
        b, a = self.coefficients
        if len(profile) <= 3 * max(len(a), len(b)):
            return profile  # too short for filtfilt's padding
        flat = profile.reshape(len(profile), -1)
        return filtfilt(b, a, flat, axis=0).reshape(profile.shape)


def shift_lead(a: np.ndarray, lead: int) -> np.ndarray:
    """a(t_{i+ℓ}) on the sample grid, the last sample held beyond the end (lead ℓ ≥ 0)."""
    if lead == 0:
        return a
    return np.concatenate([a[lead:], np.repeat(a[-1:], lead, axis=0)], axis=0)
