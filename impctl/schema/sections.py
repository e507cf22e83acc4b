"""The sections of a scenario, declared once: the only place keys, defaults and limits are written.

Checks here need nothing but the scenario text (types, ranges, exclusive keys, time-step
ratios, registered names and parameter keys). Checks that need the robot (joint counts,
frame names, masses staying positive, gains positive definite) run in
:func:`impctl.build.check`.

Extending: a new key is one field on its section; a new environment kind is one class added
to :data:`EnvironmentKinds`; a new controller / learner / reference needs no edit here (their
parameters are their constructor's keywords, see :mod:`impctl.schema.components`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BeforeValidator, Field, WithJsonSchema, field_validator, model_validator
from pydantic_core import PydanticCustomError

from .. import registry
from ..exceptions import ImpctlError
from ..friction import FRICTION_KINDS, friction_parameter_names
from ..limits import DEFAULT_MAX_SAMPLES, check_max_samples_value
from ..sim.integrators import INTEGRATORS
from ..sim.simulator import check_timesteps
from .components import REFERENCE_EXTRA_KEYS, check_component_params, reference_keywords
from .types import (
    Bool,
    Float,
    FrozenDict,
    Matrix3,
    NonNegFloat,
    NonNegInt,
    Params,
    PositiveFloat,
    PositiveInt,
    ScalarOrVector,
    Section,
    Str,
    Vector,
    Vector3,
    check_finite_tree,
    check_vector,
    choice,
    describe,
    fail,
    freeze,
    vector,
)


# --- robot -----------------------------------------------------------------------------------------
def _q0(value: Any) -> Any:
    if value == "home":
        return value
    return check_vector(value)


class Robot(Section):
    """``name`` (a known robot) or ``urdf`` (a file, relative to the scenario file); SI units."""

    name: Str | None = None
    urdf: Str | None = None
    tool_frame: Str | None = None
    gravity_mps2: Vector3 = (0.0, 0.0, -9.81)
    armature_kgm2: ScalarOrVector | None = None
    q0: Annotated[
        Literal["home"] | tuple[float, ...],
        BeforeValidator(_q0),
        WithJsonSchema({"anyOf": [{"const": "home"}, {"type": "array", "items": {"type": "number"}}]}),
    ] = "home"
    v0: Vector | None = None

    @model_validator(mode="after")
    def _one_source(self) -> Robot:
        if (self.name is None) == (self.urdf is None):
            raise fail("give exactly one of robot.name (a known robot) or robot.urdf (a file path)")
        return self


# --- plant -----------------------------------------------------------------------------------------
def _com_offset(value: Any) -> Any:
    if isinstance(value, (list, tuple)) and value and isinstance(value[0], (list, tuple)):
        try:
            return tuple(check_vector(row, 3) for row in value)
        except Exception:
            raise fail("expected a number, 3 values, or one row of 3 values per body") from None
    if isinstance(value, (list, tuple)):
        return check_vector(value, 3)
    return check_vector(value, allow_scalar=True)


class Perturbation(Section):
    """Per-body changes of the inertial parameters: one number for every body or one per body."""

    mass_scale: ScalarOrVector = 1.0
    mass_offset_kg: ScalarOrVector = 0.0
    com_offset_m: Annotated[
        float | tuple[float, ...] | tuple[tuple[float, ...], ...],
        BeforeValidator(_com_offset),
        WithJsonSchema(
            {
                "anyOf": [
                    {"type": "number"},
                    {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
                    {"type": "array", "items": {"type": "array", "items": {"type": "number"}}},
                ]
            }
        ),
    ] = 0.0
    inertia_scale: ScalarOrVector = 1.0

    @field_validator("inertia_scale")
    @classmethod
    def _positive_inertia(cls, value: Any) -> Any:
        # a zero rotational inertia leaves the mass matrix singular (NaN at the first step); a
        # tiny positive one is caught by the mass-matrix check of impctl.build
        values = value if isinstance(value, tuple) else (value,)
        if not all(v > 0 for v in values):
            got = list(values) if isinstance(value, tuple) else value
            raise fail(f"must be > 0 (a scale of the link inertias), got {got}")
        return value


class Payload(Section):
    NULL_IS_EMPTY = False
    frame: Str
    mass_kg: NonNegFloat
    com_m: Vector3 = (0.0, 0.0, 0.0)
    inertia_kgm2: Matrix3 = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


def _friction(value: Any) -> Any:
    kinds = ", ".join(FRICTION_KINDS)
    if not isinstance(value, Mapping):
        raise fail(f"expected a mapping with 'kind' ({kinds}) and its parameters, got {describe(value)}")
    if "kind" not in value:
        raise fail(f"required key is missing; accepted: {kinds}", subpath=("kind",))
    if not isinstance(value["kind"], str) or value["kind"] not in FRICTION_KINDS:
        raise fail(f"got {value['kind']!r}; accepted: {kinds}", subpath=("kind",))
    accepted = friction_parameter_names(value["kind"])
    for key in value:
        if key != "kind" and key not in accepted:
            raise fail(f"unknown parameter of {value['kind']!r} friction; accepted: kind, {', '.join(accepted)}"
                       if accepted else f"unknown key; {value['kind']!r} friction has no parameters", subpath=(key,))
    check_finite_tree(value)
    return freeze(value)


Friction = Annotated[
    FrozenDict,
    BeforeValidator(_friction),
    WithJsonSchema(
        {"type": "object", "required": ["kind"], "properties": {"kind": {"enum": list(FRICTION_KINDS)}}}
    ),
]
"""``{kind: none | viscous_coulomb | exponential, <parameters>}`` (see :mod:`impctl.friction`);
parameter values are checked against the joint count in :func:`impctl.build.check`."""


class Sensors(Section):
    """Sensor noise (rad, rad/s, N), the wrench low-pass (Hz), and where the joint velocity comes
    from: ``measured`` (true + noise) or ``differentiated`` (backward difference of the measured
    position over the control period, low-passed at ``joint_velocity_cutoff_hz``; what a UR or
    Franka reports; see :class:`impctl.sim.sensors.JointStateSensor`)."""

    joint_position_noise_rad: NonNegFloat = 0.0
    joint_velocity_noise_radps: NonNegFloat = 0.0
    force_noise_n: NonNegFloat = 0.0
    force_noise: choice(("gaussian", "uniform")) = "gaussian"  # type: ignore[valid-type]
    force_cutoff_hz: PositiveFloat | None = None
    joint_velocity: choice(("measured", "differentiated")) = "measured"  # type: ignore[valid-type]
    joint_velocity_cutoff_hz: PositiveFloat | None = None

    @model_validator(mode="after")
    def _velocity_source(self) -> Sensors:
        if self.joint_velocity == "differentiated":
            if self.joint_velocity_noise_radps > 0:
                raise fail(
                    "has no effect with joint_velocity: differentiated (the velocity noise comes from "
                    "joint_position_noise_rad); set it to 0",
                    subpath=("joint_velocity_noise_radps",),
                )
        elif self.joint_velocity_cutoff_hz is not None:
            raise fail("applies only to joint_velocity: differentiated", subpath=("joint_velocity_cutoff_hz",))
        return self


def _torque_limits(value: Any) -> Any:
    if isinstance(value, str):
        if value not in ("urdf", "none"):
            raise fail(f"got {value!r}; accepted: urdf, none, or one limit per joint (N·m)")
        return value
    limits = check_vector(value)
    if min(limits, default=1.0) <= 0:
        raise fail("limits must be > 0 N·m")
    return limits


def _per_joint_sign(value: Any, *, positive: bool, what: str) -> Any:
    values = value if isinstance(value, tuple) else (value,)
    bad = [v for v in values if not (v > 0 if positive else v >= 0)]
    if bad:
        raise fail(f"must be {'> 0' if positive else '>= 0'} (a physical {what}), got {list(values)}")
    return value


class Transmission(Section):
    """Elastic transmission per joint (:mod:`impctl.actuators`): one number for every joint or one per
    joint. K link side; rotor inertia and damping motor side, reflected through the gear ratio N."""

    NULL_IS_EMPTY = False
    stiffness_nm_per_rad: ScalarOrVector
    rotor_inertia_kgm2: ScalarOrVector
    rotor_damping_nms_per_rad: ScalarOrVector = 0.0
    gear_ratio: ScalarOrVector = 1.0

    @field_validator("stiffness_nm_per_rad", "rotor_inertia_kgm2", "gear_ratio")
    @classmethod
    def _positive(cls, value: Any, info: Any) -> Any:
        return _per_joint_sign(value, positive=True, what=info.field_name)

    @field_validator("rotor_damping_nms_per_rad")
    @classmethod
    def _nonneg(cls, value: Any, info: Any) -> Any:
        return _per_joint_sign(value, positive=False, what=info.field_name)


class Motor(Section):
    """DC motor per joint (armature circuit L i̇ + R i + k_b θ̇ = u), motor-side k_t, k_e; the supply
    (V) and drive (A) limits. Defaults: k_e = k_t (SI), 48 V, the stall current V/R."""

    NULL_IS_EMPTY = False
    inductance_h: ScalarOrVector
    resistance_ohm: ScalarOrVector
    torque_constant_nm_per_a: ScalarOrVector
    back_emf_vs_per_rad: ScalarOrVector | None = None
    voltage_limit_v: ScalarOrVector = 48.0
    current_limit_a: ScalarOrVector | None = None

    @field_validator("inductance_h", "torque_constant_nm_per_a", "voltage_limit_v", "current_limit_a")
    @classmethod
    def _positive(cls, value: Any, info: Any) -> Any:
        return value if value is None else _per_joint_sign(value, positive=True, what=info.field_name)

    @field_validator("resistance_ohm", "back_emf_vs_per_rad")
    @classmethod
    def _nonneg(cls, value: Any, info: Any) -> Any:
        return value if value is None else _per_joint_sign(value, positive=False, what=info.field_name)


class Plant(Section):
    """The simulated truth: the robot perturbed, a payload, friction, torque limits, sensors, and
    optionally elastic transmissions and DC motors (the flexible-joint plant, :mod:`impctl.sim.flexible`);
    and the effects between controller and robot (:mod:`impctl.sim.actuators`): a command acts
    ``actuation_delay_steps`` control periods after the measurement it came from, measurements
    arrive ``sensing_delay_steps`` periods late, the applied torque follows the command through a
    first-order lag of ``actuator_bandwidth_hz`` (null: ideal), and the URDF's joint damping acts
    (``joint_damping: urdf``) or not (``none``)."""

    perturbation: Perturbation = Perturbation()
    payload: Payload | None = None
    friction: Friction | None = None
    torque_limits: Annotated[
        Literal["urdf", "none"] | tuple[float, ...],
        BeforeValidator(_torque_limits),
        WithJsonSchema({"anyOf": [{"enum": ["urdf", "none"]}, {"type": "array", "items": {"type": "number"}}]}),
    ] = "urdf"
    sensors: Sensors = Sensors()
    transmission: Transmission | None = None
    motor: Motor | None = None

    @model_validator(mode="after")
    def _motor_needs_transmission(self) -> Plant:
        if self.motor is not None and self.transmission is None:
            raise fail("a motor needs a plant.transmission section (stiffness, rotor inertia)", subpath=("motor",))
        return self
    actuation_delay_steps: NonNegInt = 0
    sensing_delay_steps: NonNegInt = 0
    actuator_bandwidth_hz: PositiveFloat | None = None
    joint_damping: choice(("urdf", "none")) = "urdf"  # type: ignore[valid-type]


# --- environment -----------------------------------------------------------------------------------
class Free(Section):
    kind: Literal["free"] = "free"


class Pulse(Section):
    NULL_IS_EMPTY = False
    t_on_s: NonNegFloat
    t_off_s: PositiveFloat
    force_n: Vector3

    @model_validator(mode="after")
    def _order(self) -> Pulse:
        if not self.t_off_s > self.t_on_s:
            raise fail(f"must be after t_on_s ({self.t_on_s} s), got {self.t_off_s}", subpath=("t_off_s",))
        return self


class ForcePulses(Section):
    """External force pulses on the tool (world axes, N), no contact surface."""

    kind: Literal["force_pulses"] = "force_pulses"
    pulses: tuple[Pulse, ...]

    @field_validator("pulses", mode="before")
    @classmethod
    def _non_empty(cls, value: Any) -> Any:
        if not isinstance(value, (list, tuple)) or not value:
            raise fail(f"expected a list of pulses {{t_on_s, t_off_s, force_n}}, got {describe(value)}")
        return value


class _Surface(Section):
    """A contact plane: a point on it (world, or offset from the initial tool position) and its normal."""

    point_m: Vector3 | None = None
    point_offset_m: Vector3 | None = None
    normal: Vector3
    per_trial_stiffness_scale: vector(2) = (1.0, 1.0)  # type: ignore[valid-type]

    @model_validator(mode="after")
    def _surface(self) -> _Surface:
        if not np.linalg.norm(self.normal) > 0:
            raise fail("must be a non-zero vector", subpath=("normal",))
        if (self.point_m is None) == (self.point_offset_m is None):
            raise fail("give exactly one of point_m (world, m) or point_offset_m (from the initial tool position, m)")
        scale = self.per_trial_stiffness_scale
        if not 0 < scale[0] <= scale[1]:
            raise fail(
                f"expected [low, high] with 0 < low <= high, got {list(scale)}", subpath=("per_trial_stiffness_scale",)
            )
        return self


class Plane(_Surface):
    """A unilateral surface (pushes, never pulls): Kelvin–Voigt f = K δ + D δ̇ (``contact_model:
    kelvin_voigt``), or Hunt–Crossley f = K δⁿ (1 + λ δ̇) with no force jump at impact
    (``hunt_crossley``: ``stiffness_npm`` is then K in N/mⁿ, ``exponent`` n, ``hc_damping_spm`` λ
    in s/m; ``damping_nspm`` must stay 0)."""

    kind: Literal["plane"] = "plane"
    stiffness_npm: PositiveFloat
    damping_nspm: NonNegFloat = 0.0
    contact_model: Literal["kelvin_voigt", "hunt_crossley"] = "kelvin_voigt"
    exponent: PositiveFloat = 1.5
    hc_damping_spm: NonNegFloat = 0.0

    @model_validator(mode="after")
    def _contact_model(self) -> Plane:
        if self.contact_model == "hunt_crossley":
            if self.damping_nspm != 0.0:
                raise fail("Hunt–Crossley damping is hc_damping_spm (λ, s/m); leave damping_nspm at 0",
                           subpath=("damping_nspm",))
            if self.exponent < 1.0:
                raise fail(f"expected >= 1, got {self.exponent}", subpath=("exponent",))
        elif self.hc_damping_spm != 0.0 or self.exponent != 1.5:
            raise fail("exponent and hc_damping_spm need contact_model: hunt_crossley", subpath=("contact_model",))
        return self


class VaryingPlane(_Surface):
    """A spring-damper plane whose stiffness changes across ``boundaries_m`` along ``along``
    (:class:`impctl.sim.contact.VaryingStiffnessPlane`): one stiffness per patch (N/m)."""

    kind: Literal["varying_plane"] = "varying_plane"
    stiffness_npm: Vector
    boundaries_m: Vector = ()
    along: Vector3
    damping_nspm: NonNegFloat = 0.0

    @model_validator(mode="after")
    def _patches(self) -> VaryingPlane:
        if not self.stiffness_npm or min(self.stiffness_npm) <= 0:
            raise fail("expected one or more stiffness values > 0 N/m", subpath=("stiffness_npm",))
        n_b = len(self.stiffness_npm) - 1
        if len(self.boundaries_m) != n_b:
            raise fail(f"expected {n_b} values, got {len(self.boundaries_m)}", subpath=("boundaries_m",))
        b = self.boundaries_m
        if any(b1 <= b0 for b0, b1 in zip(b, b[1:])):
            raise fail(f"boundaries must increase, got {list(b)}", subpath=("boundaries_m",))
        return self


class MovingPlane(_Surface):
    """A mass on a spring-damper behind a stiff contact surface."""

    kind: Literal["moving_plane"] = "moving_plane"
    stiffness_npm: PositiveFloat
    mass_kg: PositiveFloat
    damping_nspm: NonNegFloat
    contact_stiffness_npm: PositiveFloat = 1e5
    contact_damping_nspm: NonNegFloat = 50.0


ENVIRONMENT_KINDS: dict[str, type[Section]] = {
    "free": Free,
    "plane": Plane,
    "moving_plane": MovingPlane,
    "force_pulses": ForcePulses,
    "varying_plane": VaryingPlane,
}
"""Environment kind → its section (add a kind here and to :data:`EnvironmentKinds`)."""


def _environment(value: Any) -> Any:
    if value is None or (isinstance(value, Mapping) and not value):
        return {"kind": "free"}
    kinds = ", ".join(ENVIRONMENT_KINDS)
    if not isinstance(value, Mapping):
        raise fail(f"expected a mapping with a 'kind' key ({kinds}), got {describe(value)}")
    if "kind" not in value:
        # a key no environment kind has (a misspelt 'kind', say) is named before the missing kind
        known = {name for section in ENVIRONMENT_KINDS.values() for name in section.model_fields}
        unknown = sorted(str(key) for key in value if key not in known)
        if unknown:
            raise fail(f"unknown key, and the required key 'kind' is missing ({kinds})", subpath=(unknown[0],))
        raise fail(f"required key is missing; accepted: {kinds}", subpath=("kind",))
    if not isinstance(value["kind"], str) or value["kind"] not in ENVIRONMENT_KINDS:
        raise fail(f"got {value['kind']!r}; accepted: {kinds}", subpath=("kind",))
    return value


EnvironmentKinds = Annotated[
    Free | Plane | MovingPlane | ForcePulses | VaryingPlane,
    Field(discriminator="kind"),
]
Environment = Annotated[EnvironmentKinds, BeforeValidator(_environment)]


# --- reference -------------------------------------------------------------------------------------
def _reference(value: Any) -> Any:
    known = registry.names("reference")
    kinds = ", ".join(known)
    if not isinstance(value, Mapping):
        raise fail(f"expected a mapping with a 'kind' key ({kinds}), got {describe(value)}")
    if "kind" not in value:
        raise fail(f"required key is missing; accepted: {kinds}", subpath=("kind",))
    kind = value["kind"]
    if not isinstance(kind, str) or kind not in known:
        raise fail(f"got {kind!r}; accepted: {kinds}", subpath=("kind",))
    accepted = [k.name for k in reference_keywords(kind, value)] + list(REFERENCE_EXTRA_KEYS)
    for key in value:
        if not isinstance(key, str):
            raise fail(f"keys must be strings, got {describe(key)}")
        if key != "kind" and key not in accepted:
            raise fail(f"unknown key of a {kind!r} reference; accepted: kind, {', '.join(accepted)}", subpath=(key,))
    check_finite_tree(value)
    for key in CURRENT_KEYS:
        if key in value and value[key] != "current":
            # a position (rad or m): 'current' (the initial configuration or tool position), a
            # list of numbers, or one number; its size is checked against the robot in impctl.build
            try:
                check_vector(value[key], allow_scalar=True)
            except PydanticCustomError:
                raise fail(f"expected 'current' or a list of numbers, got {describe(value[key])}",
                           subpath=(key,)) from None
    if "offset" in value:
        if "goal" in value:
            raise fail("give either goal or offset, not both", subpath=("offset",))
        if "start" not in value:
            raise fail("needs reference.start (a position or 'current')", subpath=("offset",))
        try:
            check_vector(value["offset"], allow_scalar=True)
        except PydanticCustomError:
            raise fail(f"expected a list of numbers, got {describe(value['offset'])}", subpath=("offset",)) from None
    return freeze(value)


CURRENT_KEYS = ("start", "q0", "position")
"""Reference keys that may be ``current`` (the initial tool position or configuration)."""


Reference = Annotated[
    FrozenDict,
    BeforeValidator(_reference),
    WithJsonSchema({"type": "object", "required": ["kind"]}),  # kinds: impctl.schema.export
]
"""``{kind, <the reference class's keywords>}`` (:mod:`impctl.references`); ``start``, ``q0`` and
``position`` may be ``current`` (the initial tool position or configuration); ``offset`` gives
``goal = start + offset``."""


# --- controller and learner ------------------------------------------------------------------------
def _model_source(value: Any) -> Any:
    if not isinstance(value, str):
        raise fail(f"expected a string, got {describe(value)}")
    if value not in ("nominal", "perturbed", "none") and not value.startswith("identified:"):
        raise fail(f"got {value!r}; accepted: nominal, perturbed, identified:PATH, none")
    return value


ModelSource = Annotated[
    str,
    BeforeValidator(_model_source),
    WithJsonSchema({"anyOf": [{"enum": ["nominal", "perturbed", "none"]}, {"pattern": "^identified:.+"}]}),
]
"""What the controller is granted: the nominal model, a perturbed copy, an identified model
file (``identified:PATH``, relative to the scenario file) or none (kinematics only)."""


def _registered(kind: str) -> Any:
    def check(value: Any) -> Any:
        if not isinstance(value, str):
            raise fail(f"expected a string, got {describe(value)}")
        names = registry.names(kind)
        if value not in names:
            raise fail(f"unknown {kind} {value!r}; accepted: {', '.join(names)}")
        return value

    return Annotated[str, BeforeValidator(check)]


class Controller(Section):
    NULL_IS_EMPTY = False
    type: _registered("controller")  # type: ignore[valid-type]
    model: ModelSource = "nominal"
    model_perturbation: Perturbation = Perturbation()
    friction: Friction | None = None
    params: Params = FrozenDict()

    @model_validator(mode="after")
    def _params(self) -> Controller:
        check_component_params("controller", self.type, self.params)
        return self


class Stop(Section):
    metric: Str | None = None
    tolerance: Float | None = None
    patience: PositiveInt | None = None

    @model_validator(mode="after")
    def _needs_metric(self) -> Stop:
        if (self.tolerance is not None or self.patience is not None) and self.metric is None:
            raise fail("a tolerance or patience needs the metric it applies to", subpath=("metric",))
        return self


class Learner(Section):
    NULL_IS_EMPTY = False
    type: _registered("learner")  # type: ignore[valid-type]
    trials: PositiveInt
    params: Params = FrozenDict()
    stop: Stop = Stop()
    keep_trials: choice(("all", "first_best_last")) = "first_best_last"  # type: ignore[valid-type]

    @model_validator(mode="after")
    def _params(self) -> Learner:
        check_component_params("learner", self.type, self.params)
        metric = self.stop.metric
        declared = getattr(registry.lookup("learner", self.type), "metric_names", None)
        if metric is not None and declared is not None:
            # the runner's standard metrics and the learner's own (a learner that declares none is
            # checked after its first trial, impctl.learning.runner)
            from ..metrics import TRIAL_METRIC_NAMES

            accepted = [*TRIAL_METRIC_NAMES, *(n for n in declared if n not in TRIAL_METRIC_NAMES)]
            if metric not in accepted:
                raise fail(f"unknown metric {metric!r}; accepted: {', '.join(accepted)}", subpath=("stop", "metric"))
        return self

    @property
    def trials_held(self) -> int:
        """Trial trajectories held in memory at once: every trial (``keep_trials: all``), or the first,
        best by the stop metric, best by the learner and latest, plus the one being simulated."""
        return self.trials if self.keep_trials == "all" else min(self.trials, 5)


# --- simulation, task, outputs ---------------------------------------------------------------------
def _max_samples(value: Any) -> Any:
    problem = check_max_samples_value(value)
    if problem:
        raise fail(problem)
    return value


class Rates(Section):
    """Integration and control periods (s) and the integrator.

    ``integrator`` (default ``rk4``; every bundled scenario states its own choice, measured by
    ``benchmarks/integrator_choice.py`` against RK4 at 1/8 of the step):

    - ``rk4``: fourth order; conserves a free swing's energy (WAM, 5 s at 1 ms: |ΔE| ≈ 1.5e-7 J)
      and stays 1.4× to 10¹⁰× closer (largest tool-path deviation) to RK4 at 1/8 of the step
      than semi-implicit Euler on the bundled rigid-plant scenarios with smooth inputs. Joint
      friction is evaluated explicitly in its stages, so stiff friction (Roveda's Table I on the
      bare UR10) diverges at a 1 ms step.
    - ``semi_implicit_euler``: first order, one forward-dynamics pass per step; not symplectic for
      a configuration-dependent M(q) (the same swing drifts by 4.7 J). With
      ``friction_integration: implicit`` it is stable under stiff joint friction at 1 ms: the
      choice of the Roveda scenarios (and of Duan's doll box, whose force pulses leave both
      integrators first order, and of the quickstart, the closed-loop speed benchmark's scenario).

    A flexible-joint plant (``plant.transmission``/``motor``) advances itself (RK4 splitting,
    :mod:`impctl.sim.flexible`) whatever ``integrator`` says.
    """

    physics_dt_s: PositiveFloat = 0.001
    control_dt_s: PositiveFloat = 0.001
    integrator: choice(tuple(INTEGRATORS)) = "rk4"  # type: ignore[valid-type]
    velocity_bound_radps: PositiveFloat = 100.0
    max_samples: Annotated[int, BeforeValidator(_max_samples), WithJsonSchema({"type": "integer", "minimum": 1})] = (
        DEFAULT_MAX_SAMPLES
    )
    """Control samples one run may hold in memory (impctl.limits); raise it if the machine has the memory."""

    @model_validator(mode="after")
    def _rates(self) -> Rates:
        try:
            check_timesteps(self.physics_dt_s, self.control_dt_s)
        except ImpctlError as exc:
            raise fail(str(exc), subpath=("control_dt_s",)) from None
        return self


class Simulation(Rates):
    """A run scenario's rates, its length, and how the plant's joint friction and damping enter the
    semi-implicit Euler velocity update: ``implicit`` (linearised, stable for stiff friction at a
    1 ms step) or ``explicit`` (see :mod:`impctl.sim.plant`). With ``integrator: rk4`` friction is
    explicit in the RK4 stages and this key has no effect."""

    NULL_IS_EMPTY = False
    duration_s: PositiveFloat
    friction_integration: choice(("implicit", "explicit")) = "implicit"  # type: ignore[valid-type]

    @model_validator(mode="after")
    def _duration(self) -> Simulation:
        if self.duration_s < self.control_dt_s:
            raise fail(
                f"must be at least one control step ({self.control_dt_s} s), got {self.duration_s}",
                subpath=("duration_s",),
            )
        return self


class Outputs(Section):
    plots: Bool = True
    viewer: Bool = True
    trajectory: Bool = True


class Failure(Section):
    """A trial meeting one of these is ``failed`` (:class:`impctl.outcome.FailureLimits`; null: not checked)."""

    force_max_n: NonNegFloat | None = None
    contact_loss_max_s: NonNegFloat | None = None
    saturation_fraction_max: NonNegFloat | None = 0.05
    position_error_max_m: NonNegFloat | None = None
    joint_error_max_rad: NonNegFloat | None = None
    position_error_rms_final_max_m: NonNegFloat | None = None
    joint_error_rms_final_max_rad: NonNegFloat | None = None

    @model_validator(mode="after")
    def _fraction(self) -> Failure:
        frac = self.saturation_fraction_max
        if frac is not None and frac > 1:
            raise fail(f"expected a fraction in [0, 1], got {frac}", subpath=("saturation_fraction_max",))
        return self


class Task(Section):
    """What the metrics measure: a force target along an axis (world), contact threshold, band;
    the trial's failure conditions."""

    force_target_n: Float | None = None
    force_axis: Vector3 = (0.0, 0.0, 1.0)
    contact_threshold_n: NonNegFloat = 0.5
    settling_band: PositiveFloat = 0.05
    failure: Failure = Failure()

    @model_validator(mode="after")
    def _axis(self) -> Task:
        if not np.linalg.norm(self.force_axis) > 0:
            raise fail("must be a non-zero vector", subpath=("force_axis",))
        return self


__all__ = [
    "ENVIRONMENT_KINDS",
    "Controller",
    "Environment",
    "ForcePulses",
    "Free",
    "Friction",
    "Learner",
    "MovingPlane",
    "NonNegInt",
    "Outputs",
    "Payload",
    "Perturbation",
    "Plane",
    "Plant",
    "Pulse",
    "Rates",
    "Reference",
    "Robot",
    "Sensors",
    "Simulation",
    "VaryingPlane",
    "Stop",
    "Task",
]
