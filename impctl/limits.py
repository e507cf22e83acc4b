"""Resource limits on user input, each named in its error and overridable where a user could need more.

A scenario or a log describes how much work and memory a run will take before anything is
allocated; these checks refuse what would exhaust the machine (a 1e9 s simulation, a 1 ns time
step, a log of 10⁸ rows) with one message naming the key, the figure asked for, the limit and
how to raise it. They are plain functions returning numbers or raising :class:`ImpctlError`, so
any validator (the scenario schema, the identification pipeline, the CLI) can call them.

Figures behind the defaults (measured on the bundled scenarios): a recorded trajectory costs
≈ 0.4–0.6 kB per control sample (q, q̇, τ, wrenches, tool pose, references and the controller's
logged quantities); an identification regressor ≈ 3.7 kB per sample on a 6-joint arm with
friction and armature columns.
"""

from __future__ import annotations

import math
import re

from .exceptions import ImpctlError

DEFAULT_MAX_SAMPLES = 1_000_000
"""Control samples held in memory by one run (``simulation.max_samples``): one trial's
duration_s / control_dt_s times the number of trials kept in memory (≈ 0.6 GB of logs)."""

PHYSICS_STEPS_PER_SAMPLE_LIMIT = 20
"""Physics steps per trial are limited to this many times ``simulation.max_samples``."""

DEFAULT_MAX_LOG_SAMPLES = 200_000
"""Samples of one identification data set (a log, or duration × sample rate of a phase):
the regressor costs ≈ 3.7 kB per sample on a 6-joint arm, ≈ 0.75 GB at the limit."""

BYTES_PER_SAMPLE = 600  # of a recorded trajectory, for the messages only
MAX_NAME_LENGTH = 100


def _count(duration_s: float, dt_s: float) -> float:
    """duration / dt as a float (inf when it overflows)."""
    with_ratio = duration_s / dt_s
    return with_ratio if math.isfinite(with_ratio) else math.inf


def check_run_samples(
    duration_s: float,
    control_dt_s: float,
    physics_dt_s: float,
    *,
    max_samples: int = DEFAULT_MAX_SAMPLES,
    trials_held: int = 1,
) -> tuple[str, str] | None:
    """None when a run fits the limits, else ``(key path, message)``.

    ``trials_held``: trajectories the run keeps in memory at once (1 for a single run; a learning
    run keeps the first, best and latest trials, or every trial with ``keep_trials: all``).
    """
    samples = _count(duration_s, control_dt_s)
    held = samples * max(int(trials_held), 1)
    if held > max_samples:
        what = f"{duration_s:g} s at control_dt_s {control_dt_s:g} s is {samples:.3g} samples per trial"
        if trials_held > 1:
            what += f" × {trials_held} trials held in memory = {held:.3g} samples"
        gb = held * BYTES_PER_SAMPLE / 1e9
        return (
            "simulation.duration_s",
            f"{what}, above the limit of {max_samples:,} samples (simulation.max_samples; ≈ {gb:.3g} GB "
            "of logs). Shorten the run, use a larger control_dt_s, or raise simulation.max_samples if "
            "the machine has the memory",
        )
    steps = _count(duration_s, physics_dt_s)
    step_limit = PHYSICS_STEPS_PER_SAMPLE_LIMIT * max_samples
    if steps > step_limit:
        return (
            "simulation.physics_dt_s",
            f"{duration_s:g} s at physics_dt_s {physics_dt_s:g} s is {steps:.3g} physics steps per trial, "
            f"above the limit of {step_limit:,} ({PHYSICS_STEPS_PER_SAMPLE_LIMIT} × simulation.max_samples); "
            "use a larger physics_dt_s or raise simulation.max_samples",
        )
    return None


def check_log_samples(n_samples: float, where: str, *, max_samples: int = DEFAULT_MAX_LOG_SAMPLES) -> None:
    """Raise ImpctlError when one identification data set has more than ``max_samples`` samples."""
    if not n_samples <= max_samples:
        raise ImpctlError(
            f"{where}: {n_samples:.3g} samples, above the limit of {max_samples:,} samples per identification "
            "data set (≈ 3.7 kB each in the regressor); decimate the log or pass --max-log-samples N"
        )


def data_set_samples_problem(duration_s: float, sample_rate_hz: float, *,
                             max_samples: int = DEFAULT_MAX_LOG_SAMPLES) -> str | None:
    """None when an identification phase of ``duration_s`` sampled at ``sample_rate_hz`` fits the
    per-data-set limit, else the message (for the phase's ``duration_s`` key)."""
    n = duration_s * sample_rate_hz
    n = n if math.isfinite(n) else math.inf
    if n > max_samples:
        return (
            f"{duration_s:g} s at {sample_rate_hz:g} Hz is {n:.3g} samples, above the limit of {max_samples:,} "
            "samples per identification data set (≈ 3.7 kB each in the regressor, impctl.limits); "
            "shorten the phase or lower identification.data.sample_rate_hz"
        )
    return None


def check_max_samples_value(value) -> str | None:
    """None when ``value`` is a usable ``simulation.max_samples`` (an integer ≥ 1), else a message."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        return f"expected an integer >= 1 (samples held in memory), got {value!r}"
    return None


def safe_name(name: str, fallback: str = "run") -> str:
    """A file-name-safe version of a scenario name: letters, digits, ``-`` and ``_`` only, no path
    separators or dots (``../..`` and ``/etc`` cannot leave the results folder), at most
    :data:`MAX_NAME_LENGTH` characters; ``fallback`` when nothing is left."""
    text = re.sub(r"[^A-Za-z0-9_-]+", "_", str(name)).strip("_-")
    return text[:MAX_NAME_LENGTH] or fallback
