"""Small input checks shared by the pure-numpy modules (references, metrics)."""

from __future__ import annotations

import math
from typing import Any

from .exceptions import ImpctlError


def finite_float(owner: str, name: str, value: Any, *, positive: bool = False, unit: str = "") -> float:
    """``value`` as a finite float (strictly positive if ``positive``); ImpctlError otherwise."""
    try:
        out = float(value)
    except (TypeError, ValueError) as exc:
        raise ImpctlError(f"{owner}: {name} must be a number, got {value!r}") from exc
    if not math.isfinite(out):
        raise ImpctlError(f"{owner}: {name} must be finite, got {out}")
    if positive and out <= 0.0:
        raise ImpctlError(f"{owner}: {name} must be > 0{' ' + unit if unit else ''}, got {out}")
    return out
