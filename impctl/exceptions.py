"""One exception hierarchy for impctl.

Every message says what was asked, what was found and what is accepted, so a user
can fix the input without reading a traceback (the CLI prints only the message).
"""

from __future__ import annotations


class ImpctlError(Exception):
    """Base class of every error impctl raises on purpose."""


class ScenarioError(ImpctlError):
    """A scenario file (or a --set override) is invalid.

    ``file`` and ``key_path`` locate the problem; the message is complete on its own.
    """

    def __init__(self, message: str, *, file: str | None = None, key_path: str | None = None):
        self.file = file
        self.key_path = key_path
        prefix = ""
        if file:
            prefix += f"{file}: "
        if key_path:
            prefix += f"{key_path}: "
        super().__init__(prefix + message)
        self.bare_message = message


class ModelError(ImpctlError):
    """A robot model cannot be loaded, or a frame / joint name does not exist."""


class InvalidGains(ImpctlError):
    """Controller gains are not usable (wrong shape, not symmetric positive definite, ...)."""


class SimulationDiverged(ImpctlError):
    """The simulated state became non-finite or exploded."""

    def __init__(self, message: str, *, time: float | None = None):
        self.time = time
        super().__init__(message)


class IdentificationError(ImpctlError):
    """Identification data or settings are unusable."""


class LogFormatError(ImpctlError):
    """A recorded log file (CSV / NPZ) has missing or malformed columns."""
