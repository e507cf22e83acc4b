"""Joint friction models.

Sign convention
---------------
``model.torque(v)`` returns h_f(q̇) in N·m: the friction torque that OPPOSES motion, written
the way Roveda et al. write it (h_f ≈ +F_v q̇ + F_c sign(q̇), eqs. (25) and (26) of "Iterative
learning reinforcement ... force tracking", UR10 experiments). So h_f has the sign of q̇:

* the simulated plant applies ``τ_motor − h_f(q̇)`` to the joints;
* a controller that compensates friction ADDS its estimate ĥ_f(q̇) to its command
  (Roveda eq. (30): τ = B γ + C + g + h_f).

With non-negative coefficients (and zero offset) every model here is passive:
h_f(q̇)·q̇ ≥ 0 joint by joint, and odd: h_f(−q̇) = −h_f(q̇).

Smoothing
---------
The ideal sign(q̇) is discontinuous at q̇ = 0, which makes a fixed-step simulation chatter and
makes the models non-differentiable. Every model replaces it with tanh(q̇ / v_s), v_s > 0 in
rad/s (``smoothing_velocity``); v_s → 0 recovers the ideal sign. The error is
|tanh(q̇/v_s) − sign(q̇)| = 2 / (exp(2|q̇|/v_s) + 1) < 2·exp(−2|q̇|/v_s), e.g. below 1e-6 for
|q̇| ≥ 7.3 v_s and about 4.1e-9 at |q̇| = 10 v_s. Where |q̇| is needed it is smoothed the same
way, |q̇| ≈ q̇·tanh(q̇/v_s), so the models stay differentiable everywhere.

Parameters
----------
Models are frozen dataclasses holding one array of shape (n,) per parameter (n = number of
joints); lists are converted, arrays are copied and made read-only, and everything is checked
in ``__post_init__``. ``uniform(n, **scalars)`` gives every joint the same value.
``params_vector()`` stacks the arrays parameter-major: all joints of the first parameter, then
all joints of the second, ... (the order of ``param_names()``); ``with_params(vector)`` builds
a new model from such a vector. Models linear in their parameters (``linear = True``) provide
``regressor(V)`` with ``torque_many(V)[k] == regressor(V)[k] @ params_vector()``; the column of
"p[j]" is non-zero only in joint j's row, so it can be appended to an inertial regressor.
Every model provides ``jacobian(V)`` = ∂ torque / ∂ params (equal to the regressor for linear
models), in the form ``scipy.optimize.least_squares`` expects once the first two axes are
flattened.

``friction_from_config(kind, n_joints, params)`` builds a model from a scenario-file section.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from numbers import Real
from typing import TYPE_CHECKING, Any, ClassVar, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from impctl.exceptions import ImpctlError

__all__ = [
    "FrictionModel",
    "NoFriction",
    "ViscousCoulomb",
    "Exponential",
    "FRICTION_KINDS",
    "friction_from_config",
]

FloatArray = NDArray[np.float64]
_M = TypeVar("_M", bound="FrictionModel")

_UNIT_VISCOUS = "N·m·s/rad"
_UNIT_TORQUE = "N·m"
_UNIT_INV_VELOCITY = "s/rad"

# Roveda et al., UR10, joints 1..6.
_TABLE_I = {
    "eta1": (37.40, 157.49, 25.98, 1.95, 8.35, 3.49),
    "eta2": (11.90, 31.28, 8.14, 2.99, 10.12, 4.38),
    "eta3": (9.91, 26.52, 6.02, 1.85, 4.16, 1.00),
    "eta4": (3.9755e6, 7.3053e6, 5.6843e6, 4.2840e6, 4.5838e6, 4.1280e6),
}
_TABLE_IV = {
    "viscous": (79.63, 56.73, 32.92, 8.22, 15.54, 12.07),
    "coulomb": (21.26, 17.61, 9.97, 2.59, 2.76, 1.51),
}


# --------------------------------------------------------------------------- validation helpers


def _is_number(value: object) -> bool:
    return isinstance(value, Real) and not isinstance(value, (bool, np.bool_))


def _check_n_joints(n: object, where: str) -> int:
    if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ImpctlError(f"{where}: the number of joints must be a positive integer, got {n!r}")
    return int(n)


def _param_array(owner: str, name: str, value: Any, n: int | None, first: str | None,
                 nonnegative: bool) -> FloatArray:
    """Convert one per-joint parameter to a read-only float array of shape (n,), or raise."""
    if np.ndim(value) == 0:
        raise ImpctlError(
            f"{owner}.{name}: expected a 1-D array with one value per joint, got the scalar {value!r}; "
            f"use {owner}.uniform(n, {name}=...) to give every joint the same value"
        )
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ImpctlError(f"{owner}.{name}: expected an array of numbers, got {value!r}") from None
    if n is None:
        if arr.ndim != 1 or arr.size == 0:
            raise ImpctlError(
                f"{owner}.{name}: expected a non-empty 1-D array (one value per joint), "
                f"got shape {arr.shape}"
            )
    elif arr.shape != (n,):
        raise ImpctlError(
            f"{owner}.{name}: expected shape ({n},) (one value per joint, like {first}), "
            f"got shape {arr.shape}"
        )
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        j = int(bad[0])
        raise ImpctlError(f"{owner}.{name}: every value must be finite, got {arr[j]} at joint {j}")
    if nonnegative:
        bad = np.flatnonzero(arr < 0.0)
        if bad.size:
            j = int(bad[0])
            raise ImpctlError(f"{owner}.{name}: every value must be >= 0, got {arr[j]} at joint {j}")
    arr.flags.writeable = False
    return arr


def _smoothing(owner: str, value: object) -> float:
    vs = float(value) if _is_number(value) else math.nan  # type: ignore[arg-type]
    if not (math.isfinite(vs) and vs > 0.0):
        raise ImpctlError(
            f"{owner}.smoothing_velocity: expected a finite number > 0 (rad/s), got {value!r}"
        )
    return vs


def _flag(owner: str, name: str, value: object) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise ImpctlError(f"{owner}.{name}: expected true or false, got {value!r}")
    return bool(value)


def _smooth_sign(v: FloatArray, inv_vs: float) -> FloatArray:
    return np.tanh(v * inv_vs)


# --------------------------------------------------------------------------- base class


class FrictionModel:
    """Common interface; see the module docstring for the sign convention and parameter layout.

    Subclasses are frozen dataclasses that declare ``_param_fields`` (per-joint arrays, in
    ``params_vector`` order), ``_param_units``, ``_required`` (fields ``uniform`` and the config
    loader insist on) and ``_option_fields`` (scalar settings that are not parameters).
    """

    kind: ClassVar[str]
    linear: ClassVar[bool]
    _param_fields: ClassVar[tuple[str, ...]] = ()
    _param_units: ClassVar[tuple[str, ...]] = ()
    _required: ClassVar[tuple[str, ...]] = ()
    _option_fields: ClassVar[tuple[str, ...]] = ()
    _nonnegative: ClassVar[frozenset[str]] = frozenset()
    _zero_default: ClassVar[frozenset[str]] = frozenset()

    # Set by __post_init__ (plain attributes, not dataclass fields, so dataclasses.replace and
    # with_params recompute them): _shape = (n,) and per-model precomputed constants.
    _shape: tuple[int]

    # -- size and parameters

    @property
    def n_joints(self) -> int:
        return self._shape[0]

    def param_names(self) -> list[str]:
        n = self.n_joints
        return [f"{name}[{j}]" for name in self._param_fields for j in range(n)]

    def param_units(self) -> list[str]:
        n = self.n_joints
        return [unit for unit in self._param_units for _ in range(n)]

    def params_vector(self) -> FloatArray:
        if not self._param_fields:
            return np.zeros(0)
        return np.concatenate([getattr(self, name) for name in self._param_fields])

    def with_params(self: _M, vector: ArrayLike) -> _M:
        """A new model of the same class and options with the parameters taken from ``vector``."""
        n, p = self.n_joints, len(self._param_fields)
        vec = np.asarray(vector, dtype=np.float64)
        if vec.shape != (n * p,):
            order = ", ".join(self._param_fields) or "none"
            raise ImpctlError(
                f"{type(self).__name__}.with_params: expected {n * p} values ({p} parameters x {n} joints, "
                f"order: {order}), got shape {vec.shape}"
            )
        changes = {name: vec[k * n:(k + 1) * n] for k, name in enumerate(self._param_fields)}
        return dataclasses.replace(self, **changes)  # type: ignore[type-var, no-any-return]

    @classmethod
    def uniform(cls: type[_M], n: int, **scalars: Any) -> _M:
        """The model with every joint given the same value of each parameter.

        Per-joint parameters must be scalars here; options (``smoothing_velocity``, ...) are passed
        through unchanged.
        """
        where = f"{cls.__name__}.uniform"
        n = _check_n_joints(n, where)
        accepted = cls._param_fields + cls._option_fields
        for name in scalars:
            if name not in accepted:
                raise ImpctlError(
                    f"{where}: unknown parameter {name!r}; accepted: {', '.join(accepted)}"
                )
        missing = [name for name in cls._required if name not in scalars]
        if missing:
            raise ImpctlError(f"{where}: missing {', '.join(missing)}; accepted: {', '.join(accepted)}")
        kwargs: dict[str, Any] = {}
        for name, value in scalars.items():
            if name in cls._param_fields:
                if not _is_number(value):
                    raise ImpctlError(
                        f"{where}: {name} must be a single number (use the constructor for "
                        f"per-joint values), got {value!r}"
                    )
                kwargs[name] = np.full(n, float(value))
            else:
                kwargs[name] = value
        return cls(**kwargs)

    def _options(self) -> tuple[Any, ...]:
        return tuple(getattr(self, name) for name in self._option_fields)

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        assert isinstance(other, FrictionModel)
        return (
            self.n_joints == other.n_joints
            and self._options() == other._options()
            and np.array_equal(self.params_vector(), other.params_vector())
        )

    def __hash__(self) -> int:
        return hash((type(self), self.n_joints, self._options(), self.params_vector().tobytes()))

    # -- evaluation

    def _eval(self, v: FloatArray) -> FloatArray:
        raise NotImplementedError

    def torque(self, v: ArrayLike) -> FloatArray:
        """h_f(q̇) of shape (n,) for one joint-velocity vector ``v`` of shape (n,) [rad/s] -> [N·m]."""
        v = np.asarray(v, dtype=np.float64)
        if v.shape != self._shape:
            raise ImpctlError(
                f"{type(self).__name__}.torque: expected a velocity vector of shape ({self.n_joints},), "
                f"got shape {v.shape}"
            )
        return self._eval(v)

    def velocity_slope(self, v: ArrayLike) -> FloatArray:
        """∂h_f,j/∂q̇_j at ``v`` (n,) [N·m·s/rad]: each joint's friction depends on its own
        velocity only, so the velocity Jacobian is this diagonal. Central difference with
        step δ = 1e-7·max(1, |q̇|) rad/s (subclasses may override with the analytic slope);
        used by the simulator's implicit friction integration."""
        v = np.asarray(v, dtype=np.float64)
        d = 1e-7 * np.maximum(1.0, np.abs(v))
        return (self._eval(v + d) - self._eval(v - d)) / (2.0 * d)

    def torque_many(self, V: ArrayLike) -> FloatArray:
        """h_f for N velocity samples: ``V`` of shape (N, n) -> (N, n)."""
        return self._eval(self._check_samples(V, "torque_many"))

    def regressor(self, V: ArrayLike) -> FloatArray:
        """(N, n, n·p) array Y with ``torque_many(V)[k] == Y[k] @ params_vector()`` (linear models)."""
        raise ImpctlError(
            f"{type(self).__name__} is not linear in its parameters, so it has no regressor; "
            f"use jacobian() (e.g. with scipy.optimize.least_squares)"
        )

    def jacobian(self, V: ArrayLike) -> FloatArray:
        """∂ torque_many(V) / ∂ params_vector(), shape (N, n, n·p). Linear models: the regressor."""
        return self.regressor(V)

    # -- helpers

    def _check_samples(self, V: ArrayLike, method: str) -> FloatArray:
        V = np.asarray(V, dtype=np.float64)
        if V.ndim != 2 or V.shape[1] != self.n_joints:
            raise ImpctlError(
                f"{type(self).__name__}.{method}: expected velocities of shape (N, {self.n_joints}), "
                f"got shape {V.shape}"
            )
        return V

    def _per_joint_columns(self, basis: FloatArray) -> FloatArray:
        """Spread a per-joint basis (N, n, p) to columns (N, n, p·n): column k·n + j lives in row j."""
        N, n, p = basis.shape
        out = basis[:, :, :, None] * np.eye(n)[None, :, None, :]
        return out.reshape(N, n, p * n)

    def _validate_params(self) -> None:
        """Check and convert every per-joint parameter in place; sets ``_shape``."""
        owner = type(self).__name__
        n: int | None = None
        first = self._param_fields[0]
        for name in self._param_fields:
            value = getattr(self, name)
            if value is None and name in self._zero_default and n is not None:
                value = np.zeros(n)
            arr = _param_array(owner, name, value, n, first, name in self._nonnegative)
            object.__setattr__(self, name, arr)
            n = arr.shape[0]
        object.__setattr__(self, "_shape", (n,))


# --------------------------------------------------------------------------- models


@dataclass(frozen=True, eq=False)
class NoFriction(FrictionModel):
    """No friction: h_f(q̇) = 0 for ``n`` joints (linear, no parameters)."""

    n: int

    kind: ClassVar[str] = "none"
    linear: ClassVar[bool] = True

    def __post_init__(self) -> None:
        n = _check_n_joints(self.n, "NoFriction")
        object.__setattr__(self, "n", n)
        object.__setattr__(self, "_shape", (n,))

    def param_names(self) -> list[str]:
        return []

    def param_units(self) -> list[str]:
        return []

    def with_params(self, vector: ArrayLike) -> NoFriction:
        vec = np.asarray(vector, dtype=np.float64)
        if vec.shape != (0,):
            raise ImpctlError(
                f"NoFriction.with_params: expected 0 values (no parameters), got shape {vec.shape}"
            )
        return NoFriction(self.n)

    @classmethod
    def uniform(cls, n: int, **scalars: Any) -> NoFriction:  # type: ignore[override]
        if scalars:
            raise ImpctlError(
                f"NoFriction.uniform: unknown parameter {next(iter(scalars))!r}; NoFriction has no parameters"
            )
        return cls(n)

    def _options(self) -> tuple[Any, ...]:
        return ()

    def _eval(self, v: FloatArray) -> FloatArray:
        return np.zeros_like(v)

    def regressor(self, V: ArrayLike) -> FloatArray:
        V = self._check_samples(V, "regressor")
        return np.zeros((V.shape[0], self.n, 0))


@dataclass(frozen=True, eq=False)
class ViscousCoulomb(FrictionModel):
    """Viscous + Coulomb friction, Roveda eq. (26), plus a constant offset per joint:

        h_f(q̇) = viscous·q̇ + coulomb·tanh(q̇ / v_s) + offset

    ``viscous`` [N·m·s/rad] ≥ 0, ``coulomb`` [N·m] ≥ 0, ``offset`` [N·m] of any sign (defaults to
    zeros; a non-zero offset breaks oddness and passivity — it soaks up a constant torque bias
    during identification). ``smoothing_velocity`` v_s > 0 [rad/s]; v_s → 0 gives the ideal
    sign(q̇) of eq. (26).

    Linear in its parameters for a fixed v_s. ``params_vector()`` order: all viscous, then all
    coulomb, then all offset (``viscous[0..n-1], coulomb[0..n-1], offset[0..n-1]``).
    """

    viscous: FloatArray
    coulomb: FloatArray
    offset: FloatArray | None = None
    smoothing_velocity: float = 1e-2

    kind: ClassVar[str] = "viscous_coulomb"
    linear: ClassVar[bool] = True
    _param_fields: ClassVar[tuple[str, ...]] = ("viscous", "coulomb", "offset")
    _param_units: ClassVar[tuple[str, ...]] = (_UNIT_VISCOUS, _UNIT_TORQUE, _UNIT_TORQUE)
    _required: ClassVar[tuple[str, ...]] = ("viscous", "coulomb")
    if TYPE_CHECKING:  # derived in __post_init__, not constructor arguments
        _inv_vs: float = dataclasses.field(init=False)
        _has_offset: bool = dataclasses.field(init=False)
    _option_fields: ClassVar[tuple[str, ...]] = ("smoothing_velocity",)
    _nonnegative: ClassVar[frozenset[str]] = frozenset({"viscous", "coulomb"})
    _zero_default: ClassVar[frozenset[str]] = frozenset({"offset"})

    def __post_init__(self) -> None:
        self._validate_params()
        vs = _smoothing(type(self).__name__, self.smoothing_velocity)
        object.__setattr__(self, "smoothing_velocity", vs)
        object.__setattr__(self, "_inv_vs", 1.0 / vs)
        object.__setattr__(self, "_has_offset", bool(np.any(self.offset != 0.0)))

    @classmethod
    def roveda_table_iv(cls, smoothing_velocity: float = 1e-2) -> ViscousCoulomb:
        """UR10 friction identified by Roveda et al., Table IV (joints 1..6, zero offset):
        ᾱ1 = viscous [N·m·s/rad], ᾱ2 = coulomb [N·m]. The paper uses it as the first guess of
        the friction learning."""
        return cls(
            viscous=np.array(_TABLE_IV["viscous"]),
            coulomb=np.array(_TABLE_IV["coulomb"]),
            smoothing_velocity=smoothing_velocity,
        )

    def _eval(self, v: FloatArray) -> FloatArray:
        h = self.viscous * v
        h += self.coulomb * np.tanh(v * self._inv_vs)
        if self._has_offset and self.offset is not None:
            h += self.offset
        return h

    def velocity_slope(self, v: ArrayLike) -> FloatArray:
        """Analytic ∂h_f/∂q̇ = viscous + coulomb·(1 − tanh²(q̇/v_s))/v_s [N·m·s/rad], shape (n,)."""
        t = np.tanh(np.asarray(v, dtype=np.float64) * self._inv_vs)
        return self.viscous + self.coulomb * self._inv_vs * (1.0 - t * t)

    def regressor(self, V: ArrayLike) -> FloatArray:
        V = self._check_samples(V, "regressor")
        basis = np.stack([V, _smooth_sign(V, self._inv_vs), np.ones_like(V)], axis=2)
        return self._per_joint_columns(basis)


@dataclass(frozen=True, eq=False)
class Exponential(FrictionModel):
    """Exponential (Stribeck-type) friction, after Roveda eq. (25).

    Eq. (25) as printed reads

        h_f(q̇) = η1·q̇ + sign(q̇)·(η2 − η3)·exp(−η4·|q̇|)          (literal reading)

    Read literally, the only Coulomb-like term DECAYS with speed: there is no Coulomb friction
    at all once |q̇| ≫ 1/η4, η2 and η3 only ever appear as their difference (so they cannot be
    identified separately), and friction is dissipative only if η2 ≥ η3. That contradicts
    Table I, which lists η2 and η3 as two separate friction levels, and the exponential
    (Stribeck) model the equation is drawn from, where a Coulomb level η3 is always present and
    a static excess η2 − η3 fades out with speed:

        h_f(q̇) = η1·q̇ + sign(q̇)·(η3 + (η2 − η3)·exp(−η4·|q̇|))   (default, Stribeck reading)

    so η2 is the breakaway (static) level as q̇ → 0⁺ and η3 the Coulomb level at speed. This
    default is a DELIBERATE DEVIATION from the printed equation; pass ``literal_eq25=True`` to
    get the equation exactly as printed.

    sign(q̇) is smoothed as tanh(q̇/v_s) and |q̇| as q̇·tanh(q̇/v_s), v_s = ``smoothing_velocity``
    > 0 [rad/s]. The Stribeck dip is visible only if v_s ≪ 1/η4: for |q̇| ≪ v_s the smoothed
    |q̇| is ≈ q̇²/v_s, so the exponential has already vanished once |q̇| > ~sqrt(v_s/η4).

    Parameters (all ≥ 0, one per joint): η1 = ``eta1`` viscous [N·m·s/rad], η2 = ``eta2`` static
    level [N·m], η3 = ``eta3`` Coulomb level [N·m], η4 = ``eta4`` decay rate [s/rad]. With
    non-negative parameters the Stribeck reading is always passive; the literal one needs
    η2 ≥ η3 (not enforced, so that box-bounded least squares can cross it). ``params_vector()``
    order: all eta1, all eta2, all eta3, all eta4. Nonlinear in η4: no ``regressor``, but an
    analytic ``jacobian``.
    """

    eta1: FloatArray
    eta2: FloatArray
    eta3: FloatArray
    eta4: FloatArray
    smoothing_velocity: float = 1e-2
    literal_eq25: bool = False

    if TYPE_CHECKING:  # derived in __post_init__, not constructor arguments
        _inv_vs: float = dataclasses.field(init=False)
        _neg_eta4: FloatArray = dataclasses.field(init=False)
        _excess: FloatArray = dataclasses.field(init=False)

    kind: ClassVar[str] = "exponential"
    linear: ClassVar[bool] = False
    _param_fields: ClassVar[tuple[str, ...]] = ("eta1", "eta2", "eta3", "eta4")
    _param_units: ClassVar[tuple[str, ...]] = (_UNIT_VISCOUS, _UNIT_TORQUE, _UNIT_TORQUE, _UNIT_INV_VELOCITY)
    _required: ClassVar[tuple[str, ...]] = ("eta1", "eta2", "eta3", "eta4")
    _option_fields: ClassVar[tuple[str, ...]] = ("smoothing_velocity", "literal_eq25")
    _nonnegative: ClassVar[frozenset[str]] = frozenset({"eta1", "eta2", "eta3", "eta4"})

    def __post_init__(self) -> None:
        owner = type(self).__name__
        self._validate_params()
        vs = _smoothing(owner, self.smoothing_velocity)
        object.__setattr__(self, "smoothing_velocity", vs)
        object.__setattr__(self, "literal_eq25", _flag(owner, "literal_eq25", self.literal_eq25))
        object.__setattr__(self, "_inv_vs", 1.0 / vs)
        object.__setattr__(self, "_neg_eta4", -self.eta4)
        object.__setattr__(self, "_excess", self.eta2 - self.eta3)

    @classmethod
    def roveda_table_i(cls, smoothing_velocity: float = 1e-2, literal_eq25: bool = False) -> Exponential:
        """UR10 friction learned by Roveda et al., Table I (joints 1..6), values kept as printed.

        Remarks on the magnitudes: η4 ≈ 4e6–7e6 s/rad means the exponential decays over
        1/η4 ≈ 1.4e-7–2.5e-7 rad/s and is below 2 % for any |q̇| above ~1e-6 rad/s, far below what a
        125 Hz encoder-differentiated velocity resolves — the Stribeck term is effectively a
        jump at q̇ = 0, and with the default v_s = 1e-2 rad/s it is smoothed away entirely (the
        model then behaves as η1·q̇ + η3·tanh(q̇/v_s), or η1·q̇ alone in the literal reading).
        η1 = 157 N·m·s/rad on joint 2 is very large (157 N·m of viscous torque at 1 rad/s; Table IV
        identified 56.7). Table I's header gives [Ns/m] for η1..η3; in joint space they are
        N·m·s/rad (η1) and N·m (η2, η3).
        """
        return cls(
            **{name: np.array(values) for name, values in _TABLE_I.items()},
            smoothing_velocity=smoothing_velocity,
            literal_eq25=literal_eq25,
        )

    def _eval(self, v: FloatArray) -> FloatArray:
        s = np.tanh(v * self._inv_vs)
        level = self._excess * np.exp(self._neg_eta4 * (v * s))
        if not self.literal_eq25:
            level += self.eta3
        h = self.eta1 * v
        h += s * level
        return h

    def jacobian(self, V: ArrayLike) -> FloatArray:
        V = self._check_samples(V, "jacobian")
        s = _smooth_sign(V, self._inv_vs)
        a = V * s  # smoothed |q̇|
        e = np.exp(self._neg_eta4 * a)
        se = s * e
        d_eta3 = -se if self.literal_eq25 else s - se
        d_eta4 = -self._excess * a * se
        basis = np.stack([V, se, d_eta3, d_eta4], axis=2)
        return self._per_joint_columns(basis)


# --------------------------------------------------------------------------- configuration

FRICTION_KINDS: dict[str, type[FrictionModel]] = {
    NoFriction.kind: NoFriction,
    ViscousCoulomb.kind: ViscousCoulomb,
    Exponential.kind: Exponential,
}

_PRESETS: dict[str, tuple[str, Any]] = {
    "roveda_table_i": (Exponential.kind, Exponential.roveda_table_i),
    "roveda_table_iv": (ViscousCoulomb.kind, ViscousCoulomb.roveda_table_iv),
}


def _config_per_joint(name: str, value: object, n: int) -> FloatArray:
    if _is_number(value):
        return np.full(n, float(value))  # type: ignore[arg-type]
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, (list, tuple, np.ndarray)):
        raise ImpctlError(f"friction.{name}: expected one number or a list of {n} numbers, got {value!r}")
    if not all(_is_number(x) for x in np.ravel(np.asarray(value, dtype=object))) or np.ndim(value) != 1:
        raise ImpctlError(f"friction.{name}: expected one number or a list of {n} numbers, got {value!r}")
    if len(value) != n:
        raise ImpctlError(
            f"friction.{name}: expected {n} values (one per joint) or one scalar, got {len(value)}"
        )
    return np.array(value, dtype=np.float64)


def friction_parameter_names(kind: str) -> list[str]:
    """The keys a friction section of ``kind`` accepts besides ``kind``: its parameters, options and
    ``preset`` where the kind has presets."""
    cls = FRICTION_KINDS[kind]
    presets = [name for name, (k, _) in _PRESETS.items() if k == kind]
    return list(cls._param_fields) + list(cls._option_fields) + (["preset"] if presets else [])


def friction_from_config(kind: str, n_joints: int, params: Mapping[str, Any] | None = None) -> FrictionModel:
    """Build a friction model from a configuration section.

    ``kind``: "none", "viscous_coulomb" or "exponential". ``params``: the model's parameters by
    name, each one number (given to every joint) or a list of ``n_joints`` numbers, plus its
    options (``smoothing_velocity``, ``literal_eq25``). Instead of parameters,
    ``{"preset": "roveda_table_iv"}`` (viscous_coulomb) or ``{"preset": "roveda_table_i"}``
    (exponential) loads Roveda et al.'s UR10 values (6 joints only); options may accompany a
    preset. Raises ImpctlError on anything else.
    """
    kinds = ", ".join(repr(k) for k in FRICTION_KINDS)
    if not isinstance(kind, str) or kind not in FRICTION_KINDS:
        raise ImpctlError(f"friction.kind: unknown friction kind {kind!r}; accepted: {kinds}")
    n = _check_n_joints(n_joints, "friction")
    params = {} if params is None else params
    if not isinstance(params, Mapping):
        raise ImpctlError(f"friction: expected a mapping of parameter names to values, got {params!r}")
    cls = FRICTION_KINDS[kind]
    presets = [name for name, (k, _) in _PRESETS.items() if k == kind]
    accepted = friction_parameter_names(kind)
    for name in params:
        if name not in accepted:
            raise ImpctlError(
                f"friction: unknown parameter {name!r} for kind {kind!r}; accepted: "
                f"{', '.join(accepted) if accepted else 'none (this kind has no parameters)'}"
            )

    options: dict[str, Any] = {}
    for name in cls._option_fields:
        if name in params:
            value = params[name]
            if name == "smoothing_velocity":
                _smoothing("friction", value)
            else:
                _flag("friction", name, value)
            options[name] = value

    if "preset" in params:
        preset = params["preset"]
        if isinstance(preset, str) and preset in _PRESETS and preset not in presets:
            raise ImpctlError(
                f"friction.preset: preset {preset!r} is for kind {_PRESETS[preset][0]!r}, not {kind!r}; "
                f"accepted for {kind!r}: {', '.join(repr(p) for p in presets)}"
            )
        if not isinstance(preset, str) or preset not in presets:
            raise ImpctlError(
                f"friction.preset: unknown preset {preset!r} for kind {kind!r}; accepted: "
                f"{', '.join(repr(p) for p in presets)}"
            )
        given = [name for name in cls._param_fields if name in params]
        if given:
            raise ImpctlError(
                f"friction.preset: preset {preset!r} sets every parameter; do not also give "
                f"{', '.join(given)} (only {', '.join(cls._option_fields)} may accompany it)"
            )
        if n != 6:
            raise ImpctlError(
                f"friction.preset: preset {preset!r} holds the 6 joints of Roveda et al.'s UR10, "
                f"but the robot has {n} joints"
            )
        return _PRESETS[preset][1](**options)

    if cls is NoFriction:
        return NoFriction(n)
    missing = [name for name in cls._required if name not in params]
    if missing:
        optional = [name for name in accepted if name not in cls._required]
        raise ImpctlError(
            f"friction: kind {kind!r} needs {', '.join(cls._required)} (optional: {', '.join(optional)}); "
            f"missing: {', '.join(missing)}"
        )
    arrays = {name: _config_per_joint(name, params[name], n) for name in cls._param_fields if name in params}
    return cls(**arrays, **options)
