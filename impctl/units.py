"""The one table of units of impctl's metrics: used by the plots, summary.json, the console and the viewer.

A metric's unit comes from its name: names that end in a unit suffix (``force_rms_error_n``
-> N, ``z_bar_max_radps`` -> rad/s) follow :data:`SUFFIXES`; names from the papers that carry
no suffix (Roveda's ``f_max`` and ``f_s`` are forces in N, ``Gp`` and ``xi`` are
dimensionless) are listed in :data:`NAMED`. :func:`metric_unit` returns ``None`` for a name
in neither, so a new metric without a unit is noticed (the bundled-scenario test checks every
metric the bundled runs write).
"""

from __future__ import annotations

DIMENSIONLESS = "–"

NAMED: dict[str, str] = {
    # Roveda et al., force-tracking learning (section IV): the parameters used and the indices
    "Gp": DIMENSIONLESS,       # force-tracking gain G_p
    "xi": DIMENSIONLESS,       # damping ratio ξ
    "xi_c": DIMENSIONLESS,     # coupled damping ratio estimated from the force response
    "xi_max": DIMENSIONLESS,   # the bound of ξ in Roveda eq. (23) (learning/roveda.py, sampled-loop limit)
    "f_s": "N",                # steady-state interaction force
    "f_max": "N",              # peak interaction force
    "P_Gp": DIMENSIONLESS,     # (f^d − f_s) / f^d, Roveda eq. (19)
    "P_xi": DIMENSIONLESS,     # (f^d − f_max) / f^d, Roveda eq. (24)
    "R_Gp": DIMENSIONLESS,
    "R_xi": DIMENSIONLESS,     # 1 − ξ_c, Roveda eq. (22)
    "n_peaks": "count",
    # Roveda et al., friction learning (section III)
    "P": "N·m",                # mean over joints of R, Roveda eq. (10)
    "P_E": "N·m",
    "P_mapped": "N·m",
    "R": "N·m",                # per-joint RMS of the error torque, Roveda eq. (6)
    "S": DIMENSIONLESS,        # update direction signs
    "G_scale": DIMENSIONLESS,  # product of the λ reductions
    "iteration": "count",
    "F_p": "η1 N·m·s/rad, η2 N·m, η3 N·m, η4 s/rad",  # per column (Roveda Table IV), see F_p_columns
    # Li & Ge: learned profile magnitudes (the units of the profiles they bound vary per entry)
    "b_hat_max": "N·m",        # learned switching bound b̂ (joint torque)
    "bounds_max": "N·m",
    "profile_change_max": DIMENSIONLESS,  # largest change of a learned weight between trials
    # generic
    "force_overshoot": DIMENSIONLESS,  # fraction of the target
    "k": "count",
    "trials_run": "count",
    "trials_not_ok": "count",
    "best_trial": "count",
    "P_ratio_best_to_no_compensation": DIMENSIONLESS,
}
"""Metric names without a unit suffix -> unit."""

SUFFIXES: tuple[tuple[str, str], ...] = (
    ("_nspm", "N·s/m"),
    ("_npm", "N/m"),
    ("_nmprad", "N·m/rad"),
    ("_kgm2", "kg·m²"),
    ("_radps", "rad/s"),
    ("_mps", "m/s"),
    ("_n2", "N²"),
    ("_nm", "N·m"),
    ("_mm", "mm"),
    ("_rad", "rad"),
    ("_hz", "Hz"),
    ("_kg", "kg"),
    ("_n", "N"),
    ("_m", "m"),
    ("_s", "s"),
    ("_ratio", DIMENSIONLESS),
    ("_fraction", DIMENSIONLESS),  # e.g. saturation_fraction: share of the control samples
)
"""Name suffix -> unit, longest match first (``_nspm`` before ``_npm`` before ``_m``)."""


def metric_unit(name: str) -> str | None:
    """The unit of metric ``name`` ("N", "N·m", "–" for dimensionless, ...); ``None`` if unknown."""
    if name in NAMED:
        return NAMED[name]
    low = name.lower()
    for suffix, unit in SUFFIXES:
        if low.endswith(suffix):
            return unit
    return None


def unit_text(name: str) -> str:
    """The unit for a label: :func:`metric_unit`, or "unit unknown" (never a wrong guess)."""
    unit = metric_unit(name)
    return "unit unknown" if unit is None else unit


def with_unit(name: str, value) -> str:
    """``value`` formatted with the unit of ``name`` (``10.5 N``; dimensionless: the number alone)."""
    text = f"{value:.6g}" if isinstance(value, (int, float)) and not isinstance(value, bool) else str(value)
    unit = metric_unit(name)
    return text if unit in (None, DIMENSIONLESS, "count") else f"{text} {unit}"


def _numeric(value) -> bool:
    if isinstance(value, bool):
        return False
    if isinstance(value, (int, float)):
        return True
    return isinstance(value, (list, tuple)) and len(value) > 0 and all(_numeric(v) for v in value)


def units_of(*records: dict) -> dict[str, str]:
    """``{name: unit}`` for the numeric entries of ``records`` (summary.json's ``units``).

    Nested mappings are searched too; a name without a known unit is left out.
    """
    out: dict[str, str] = {}
    stack = list(records)
    while stack:
        rec = stack.pop()
        for name, value in rec.items():
            if isinstance(value, dict):
                stack.append(value)
            elif _numeric(value):
                unit = metric_unit(name)
                if unit is not None:
                    out[name] = unit
    return dict(sorted(out.items()))
