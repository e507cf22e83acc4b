"""Dynamic identification: regressor, excitation, least squares, validation, model files.

Public API::

    from impctl.identification import (
        RegressorLayout, build_regressor, base_structure,               # regressor.py
        FourierReference, fourier_excitation, roveda_excitation, check_excitation,   # excitation.py
        identify, IdentificationResult,                                 # least_squares.py, result.py
        IdentificationData, load_log, save_log, simulate_inverse_dynamics, from_trajectory,  # data.py
        validation_metrics, write_report,                               # report.py
        write_model_file, load_identified_model, model_from_result,     # model_file.py
        roveda_table_ii_nominal, identify_from_source,
    )
"""

from __future__ import annotations

from .data import (
    IdentificationData,
    concatenate,
    estimate_derivatives,
    from_trajectory,
    load_log,
    save_log,
    simulate_inverse_dynamics,
)
from .excitation import FourierReference, check_excitation, fourier_excitation, roveda_excitation
from .least_squares import identify, is_physically_consistent
from .model_file import load_identified_model, model_from_result, write_model_file
from .nominal import roveda_table_ii_nominal
from .regressor import BaseStructure, RegressorLayout, base_structure, build_regressor
from .report import validation_metrics, write_report
from .result import IdentificationResult


def identify_from_source(source, out_dir, *, seed=None, overrides=(), progress=None, max_log_samples=None) -> dict:
    """See :func:`impctl.identification.pipeline.identify_from_source`.

    Imported lazily: it runs the simulator.
    """
    from .pipeline import identify_from_source as _impl

    return _impl(
        source, out_dir, seed=seed, overrides=overrides, progress=progress, max_log_samples=max_log_samples
    )


def check_identification_scenario(source, overrides=(), *, seed=None) -> dict:
    """See :func:`impctl.identification.pipeline.check_identification_scenario`."""
    from .pipeline import check_identification_scenario as _impl

    return _impl(source, overrides, seed=seed)


__all__ = [
    "BaseStructure",
    "FourierReference",
    "IdentificationData",
    "IdentificationResult",
    "RegressorLayout",
    "base_structure",
    "build_regressor",
    "check_excitation",
    "check_identification_scenario",
    "concatenate",
    "estimate_derivatives",
    "fourier_excitation",
    "from_trajectory",
    "identify",
    "identify_from_source",
    "is_physically_consistent",
    "load_identified_model",
    "load_log",
    "model_from_result",
    "roveda_excitation",
    "roveda_table_ii_nominal",
    "save_log",
    "simulate_inverse_dynamics",
    "validation_metrics",
    "write_model_file",
    "write_report",
]
