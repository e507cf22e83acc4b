"""The ``identification:`` section of an identification scenario (``impctl identify``).

The rest of an identification scenario (robot, plant, simulation rates, outputs) uses the same
sections as a run scenario (:mod:`impctl.schema.sections`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Annotated, Any, Literal

from pydantic import BeforeValidator, Field, WithJsonSchema, model_validator

from .types import (
    Bool,
    NonNegFloat,
    PositiveFloat,
    PositiveInt,
    ScalarOrVector,
    Section,
    Str,
    Vector,
    check_vector,
    choice,
    describe,
    fail,
)


def _methods() -> tuple[str, ...]:
    # imported when needed: impctl.identification pulls in scipy.signal (seconds on a busy machine)
    from ..identification.least_squares import METHODS

    return METHODS


def _friction_choices() -> tuple[str, ...]:
    from ..identification.least_squares import FRICTION_CHOICES

    return (*FRICTION_CHOICES, "auto")       # auto: chosen on a hold-out of the training data


def _q_or_home(value: Any) -> Any:
    if value == "home":
        return value
    return check_vector(value)


QOrHome = Annotated[
    Literal["home"] | tuple[float, ...],
    BeforeValidator(_q_or_home),
    WithJsonSchema({"anyOf": [{"const": "home"}, {"type": "array", "items": {"type": "number"}}]}),
]


def _phase(value: Any) -> Any:
    if value == "random":
        return value
    return check_vector(value, allow_scalar=True)


class SumOfCosinesExcitation(Section):
    """Roveda eq. (27) with Table III or V; ``phase``: rad (one or per joint) or ``random``."""

    kind: Literal["sum_of_cosines"] = "sum_of_cosines"
    table: choice(("III", "V")) = "III"  # type: ignore[valid-type]
    q0: QOrHome | None = None
    phase: Annotated[
        Literal["random"] | float | tuple[float, ...],
        BeforeValidator(_phase),
        WithJsonSchema(
            {"anyOf": [{"const": "random"}, {"type": "number"}, {"type": "array", "items": {"type": "number"}}]}
        ),
    ] = 0.0


class FourierExcitation(Section):
    """An optimised finite Fourier series (:func:`impctl.identification.fourier_excitation`)."""

    kind: Literal["fourier"] = "fourier"
    n_harmonics: PositiveInt | None = None
    period_s: PositiveFloat | None = None
    q_start: QOrHome | None = None
    optimize: Bool = True
    max_excursion_rad: ScalarOrVector | None = None
    velocity_fraction: PositiveFloat | None = None
    n_candidates: PositiveInt | None = None
    max_iterations: PositiveInt | None = None


EXCITATION_KINDS = {"sum_of_cosines": SumOfCosinesExcitation, "fourier": FourierExcitation}


def _excitation(value: Any) -> Any:
    if value is None:
        value = {}
    if not isinstance(value, Mapping):
        raise fail(f"expected a mapping with a 'kind' key ({', '.join(EXCITATION_KINDS)}), got {describe(value)}")
    kind = value.get("kind", "sum_of_cosines")
    if not isinstance(kind, str) or kind not in EXCITATION_KINDS:
        raise fail(f"got {kind!r}; accepted: {', '.join(EXCITATION_KINDS)}", subpath=("kind",))
    return {**value, "kind": kind}


Excitation = Annotated[
    Annotated[SumOfCosinesExcitation | FourierExcitation, Field(discriminator="kind")],
    BeforeValidator(_excitation),
]


class Phase(Section):
    """Training or validation data: an excitation ``reference`` run for ``duration_s``, or a ``log``
    (CSV/NPZ, relative to the scenario file)."""

    NULL_IS_EMPTY = False
    reference: Excitation | None = None
    duration_s: PositiveFloat = 60.0
    log: Str | None = None

    @model_validator(mode="after")
    def _data(self) -> Phase:
        if self.reference is None and not self.log:
            raise fail("needs a 'reference' (or a 'log')")
        return self


class Tracking(Section):
    """PD gains of the tracking controller that records closed-loop data (N·m/rad, N·m·s/rad)."""

    kp: Vector = (4000.0, 4000.0, 2000.0, 500.0, 500.0, 500.0)
    kd: Vector = (200.0, 200.0, 100.0, 20.0, 20.0, 20.0)


class Data(Section):
    source: choice(("closed_loop", "inverse_dynamics")) = "closed_loop"  # type: ignore[valid-type]
    sample_rate_hz: PositiveFloat = 125.0
    derivatives: choice(("filter", "difference")) = "filter"  # type: ignore[valid-type]
    filter_cutoff_hz: PositiveFloat = 10.0
    filter_order: PositiveInt = 4
    tracking: Tracking = Tracking()


class Measurement(Section):
    """Measurement noise (σ, one number or one per joint); torque = k_t · (current + noise), Roveda eq. (28)."""

    torque_noise_nm: ScalarOrVector = 0.0
    current_noise_a: ScalarOrVector = 0.0
    k_t_nmpa: ScalarOrVector | None = None
    position_noise_rad: NonNegFloat = 0.0
    velocity_noise_radps: NonNegFloat = 0.0


def _compare(value: Any) -> Any:
    if value is None:
        return ()
    methods = _methods()
    if not isinstance(value, (list, tuple)) or any(c not in methods for c in value):
        raise fail(f"expected a list of methods from {', '.join(methods)}, got {describe(value)}")
    return tuple(value)


class _MethodList:
    def __get_pydantic_json_schema__(self, schema: Any, handler: Any) -> dict:
        return {"type": "array", "items": {"enum": list(_methods())}}


class IdentifiedModel(Section):
    friction: choice(_friction_choices) = "viscous_coulomb"  # type: ignore[valid-type]
    friction_offset: Bool = False
    armature: Bool = False
    smoothing_velocity: PositiveFloat = 0.01
    method: choice(_methods) = "wls"  # type: ignore[valid-type]
    compare: Annotated[tuple[str, ...], BeforeValidator(_compare), _MethodList()] = ()
    regularization: NonNegFloat = 1e-6


class Identification(Section):
    NULL_IS_EMPTY = False
    nominal: choice(("urdf", "roveda_table_ii")) = "urdf"  # type: ignore[valid-type]
    training: Phase
    validation: Phase
    data: Data = Data()
    measurement: Measurement = Measurement()
    model: IdentifiedModel = IdentifiedModel()


__all__ = [
    "Data",
    "Excitation",
    "FourierExcitation",
    "Identification",
    "IdentifiedModel",
    "Measurement",
    "Phase",
    "SumOfCosinesExcitation",
    "Tracking",
]
