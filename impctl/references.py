"""Desired trajectories with analytic first and second derivatives.

A :class:`Reference` gives, at any time ``t`` (s), the desired position ``x_d``, velocity
``x_d_dot`` and acceleration ``x_d_ddot``, each of shape ``(dim,)``.  Two spaces are supported:

* ``"joint"``: joint positions (rad for revolute, m for prismatic joints), any ``dim >= 1``;
* ``"cartesian"``: end-effector position in the world frame (m), ``dim == 3``.

Every derivative is analytic (no finite differences), so feed-forward terms and impedance errors
computed from a reference are exact.  Point-to-point references (quintic, cycloidal, waypoints)
hold the start before they begin and the goal, with exactly zero velocity and acceleration, after
they end.

:meth:`Reference.sample` is meant to be called once per control step of a 1 kHz loop: all
constants are precomputed in ``__init__`` and a call allocates little more than its three
output arrays.  :meth:`Reference.sample_many` is the vectorised form, for plotting and metrics.

Papers cited (equation numbers as used throughout impctl):

* Li/Ge — Y. Li and S. S. Ge, impedance learning for robots interacting with unknown
  environments: quintic point-to-point law, eq. (43).
* Roveda — L. Roveda et al.: sum-of-cosines excitation, eq. (27), with the identification
  (Table III) and validation (Table V) parameters; cycloidal set-point law, section V-A.
"""

from __future__ import annotations

import bisect
import inspect
import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Any

import numpy as np

from impctl._checks import finite_float
from impctl.exceptions import ImpctlError

__all__ = [
    "SPACES",
    "REFERENCE_KINDS",
    "ROVEDA_TABLE_III",
    "ROVEDA_TABLE_V",
    "Reference",
    "QuinticReference",
    "CycloidalReference",
    "SumOfCosinesReference",
    "WaypointReference",
    "ConstantReference",
    "reference_from_config",
]

SPACES = ("joint", "cartesian")
"""Accepted values of ``space``."""

_TWO_PI = 2.0 * math.pi

# Roveda Table III: sum-of-cosines excitation used for identification (6 joints).
ROVEDA_TABLE_III: dict[str, np.ndarray] = {
    "f1": np.array([0.05, 0.075, 0.08, 0.1, 0.11, 0.12]),  # Hz
    "f2": np.full(6, 0.0167),  # Hz
    "amplitude": np.array([math.pi / 6, math.pi / 9, math.pi / 6, math.pi, 5 * math.pi / 9, math.pi]),  # rad
}
"""Roveda Table III (identification trajectory): ``f1`` (Hz), ``f2`` (Hz), ``amplitude`` (rad), each (6,)."""

# Roveda Table V: sum-of-cosines trajectory used for validation (6 joints).
ROVEDA_TABLE_V: dict[str, np.ndarray] = {
    "f1": np.array([0.04, 0.065, 0.07, 0.09, 0.1, 0.1]),  # Hz
    "f2": np.full(6, 0.015),  # Hz
    "amplitude": np.array(
        [math.pi / 5, math.pi / 7, math.pi / 5, 2 * math.pi / 3, math.pi / 2, 2 * math.pi / 3]
    ),  # rad
}
"""Roveda Table V (validation trajectory): ``f1`` (Hz), ``f2`` (Hz), ``amplitude`` (rad), each (6,)."""

_ROVEDA_TABLES = {"III": ROVEDA_TABLE_III, "V": ROVEDA_TABLE_V}


# --------------------------------------------------------------------------------------------------
# validation helpers
# --------------------------------------------------------------------------------------------------


def _vector(owner: str, name: str, value: Any) -> np.ndarray:
    """``value`` as a finite, non-empty, 1-D float array (a copy); ImpctlError otherwise."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ImpctlError(f"{owner}: {name} must be a 1-D array of numbers, got {value!r}") from exc
    if arr.ndim != 1 or arr.size == 0:
        raise ImpctlError(f"{owner}: {name} must be a non-empty 1-D array, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ImpctlError(f"{owner}: {name} must be finite, got {arr.tolist()}")
    return arr


def _space(owner: str, space: Any, dim: int) -> str:
    """Check ``space`` is one of :data:`SPACES` and, for Cartesian space, that ``dim == 3``."""
    if space not in SPACES:
        raise ImpctlError(f"{owner}: space must be 'joint' or 'cartesian', got {space!r}")
    if space == "cartesian" and dim != 3:
        raise ImpctlError(
            f"{owner}: a cartesian reference is an end-effector position and needs dim 3, got dim {dim}"
        )
    return space


def _times(owner: str, t: Any) -> np.ndarray:
    """Sample times for :meth:`Reference.sample_many`: finite, shape (N,) (a scalar counts as N=1)."""
    arr = np.atleast_1d(np.asarray(t, dtype=float))
    if arr.ndim != 1:
        raise ImpctlError(f"{owner}: sample_many expects t of shape (N,), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ImpctlError(f"{owner}: sample_many expects finite times, got non-finite values in t")
    return arr


# --------------------------------------------------------------------------------------------------
# base class
# --------------------------------------------------------------------------------------------------


class Reference(ABC):
    """A desired trajectory ``t -> (x_d, x_d_dot, x_d_ddot)``.

    Attributes:
        space: ``"joint"`` (rad or m per joint) or ``"cartesian"`` (end-effector position in the
            world frame, m).
        dim: number of coordinates (``3`` in Cartesian space).
    """

    space: str
    dim: int

    @abstractmethod
    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at time ``t`` (s), each a new array of shape (dim,).

        Units: position in m or rad, velocity in m/s or rad/s, acceleration in m/s² or rad/s².
        """

    @abstractmethod
    def sample_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Vectorised :meth:`sample`: ``t`` of shape (N,) (s) gives three arrays of shape (N, dim)."""

    @property
    @abstractmethod
    def duration(self) -> float:
        """Time (s, on the same clock as ``t``) after which the reference is constant; ``np.inf`` if never."""

    def _check_t(self, t: float) -> float:
        t = float(t)
        if not math.isfinite(t):
            raise ImpctlError(f"{type(self).__name__}: sample expects a finite time t, got {t}")
        return t

    def __repr__(self) -> str:
        return f"{type(self).__name__}(space={self.space!r}, dim={self.dim}, duration={self.duration})"


# --------------------------------------------------------------------------------------------------
# point-to-point references built on a scalar time-scaling profile p(s), s in [0, 1]
# --------------------------------------------------------------------------------------------------


def _quintic_profile(s: float) -> tuple[float, float, float]:
    """p(s) = 6s⁵ − 15s⁴ + 10s³ and its first two derivatives w.r.t. s.  # Li/Ge eq. (43)

    p'(s) = 30 s² (1 − s)²,  p''(s) = 60 s (1 − s)(1 − 2s);  p(0)=0, p(1)=1, p', p'' vanish at both ends.
    """
    s2 = s * s
    one_m = 1.0 - s
    return (
        s2 * s * (10.0 + s * (6.0 * s - 15.0)),
        30.0 * s2 * one_m * one_m,
        60.0 * s * one_m * (1.0 - 2.0 * s),
    )


def _quintic_profile_many(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vectorised :func:`_quintic_profile` (s of shape (N,)).  # Li/Ge eq. (43)"""
    s2 = s * s
    one_m = 1.0 - s
    return (
        s2 * s * (10.0 + s * (6.0 * s - 15.0)),
        30.0 * s2 * one_m * one_m,
        60.0 * s * one_m * (1.0 - 2.0 * s),
    )


def _cycloidal_profile(c: float) -> tuple[float, float, float]:
    """p(c) = c − sin(2πc)/(2π), p'(c) = 1 − cos(2πc), p''(c) = 2π sin(2πc).  # Roveda section V-A"""
    a = _TWO_PI * c
    return c - math.sin(a) / _TWO_PI, 1.0 - math.cos(a), _TWO_PI * math.sin(a)


def _cycloidal_profile_many(c: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vectorised :func:`_cycloidal_profile` (c of shape (N,)).  # Roveda section V-A"""
    a = _TWO_PI * c
    sin_a = np.sin(a)
    return c - sin_a / _TWO_PI, 1.0 - np.cos(a), _TWO_PI * sin_a


class _ProfileReference(Reference):
    """x(t) = x0 + h p(s), s = (t − t0)/T clipped to [0, 1], h = x_f − x0.

    ẋ = h p'(s)/T,  ẍ = h p''(s)/T²  (chain rule, ds/dt = 1/T).  Outside (t0, t0 + T) the reference
    returns exactly x0 (before) or x_f (after) with zero velocity and acceleration.
    """

    _profile: Callable[[float], tuple[float, float, float]]
    _profile_many: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]

    def __init__(self, start: Any, goal: Any, duration: float, t0: float, space: str) -> None:
        owner = type(self).__name__
        start_arr = _vector(owner, "start", start)
        goal_arr = _vector(owner, "goal", goal)
        if start_arr.shape != goal_arr.shape:
            raise ImpctlError(
                f"{owner}: start and goal must have the same shape, "
                f"got {start_arr.shape} and {goal_arr.shape}"
            )
        self.dim = int(start_arr.size)
        self.space = _space(owner, space, self.dim)
        self.start = start_arr
        self.goal = goal_arr
        self.move_duration = finite_float(owner, "duration", duration, positive=True, unit="s")
        self.t0 = finite_float(owner, "t0", t0)
        self._t_end = self.t0 + self.move_duration
        self._h = goal_arr - start_arr
        self._inv_T = 1.0 / self.move_duration
        self._inv_T2 = self._inv_T * self._inv_T
        self.start.setflags(write=False)
        self.goal.setflags(write=False)

    @property
    def duration(self) -> float:
        """t0 + duration (s): the reference equals ``goal`` from then on."""
        return self._t_end

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = self._check_t(t)
        if t <= self.t0:
            return self.start.copy(), np.zeros(self.dim), np.zeros(self.dim)
        if t >= self._t_end:
            return self.goal.copy(), np.zeros(self.dim), np.zeros(self.dim)
        p, dp, ddp = type(self)._profile((t - self.t0) * self._inv_T)
        pos = np.multiply(self._h, p)
        pos += self.start
        return pos, np.multiply(self._h, dp * self._inv_T), np.multiply(self._h, ddp * self._inv_T2)

    def sample_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = _times(type(self).__name__, t)
        s = np.clip((t - self.t0) * self._inv_T, 0.0, 1.0)
        p, dp, ddp = type(self)._profile_many(s)
        inside = ((t > self.t0) & (t < self._t_end))[:, None]
        pos = self.start + p[:, None] * self._h
        pos = np.where(t[:, None] >= self._t_end, self.goal, np.where(inside, pos, self.start))
        vel = np.where(inside, (dp * self._inv_T)[:, None] * self._h, 0.0)
        acc = np.where(inside, (ddp * self._inv_T2)[:, None] * self._h, 0.0)
        return pos, vel, acc


class QuinticReference(_ProfileReference):
    """Minimum-jerk (quintic) point-to-point motion.  # Li/Ge eq. (43)

    x(t) = x0 + (x_f − x0)(6s⁵ − 15s⁴ + 10s³),  s = (t − t0)/T clipped to [0, 1]
    ẋ(t) = (x_f − x0) 30 s² (1 − s)² / T
    ẍ(t) = (x_f − x0) 60 s (1 − s)(1 − 2s) / T²

    Velocity and acceleration are zero at both ends.

    Args:
        start: x0, shape (dim,) (rad / m).
        goal: x_f, shape (dim,) (rad / m).
        duration: T > 0 (s), length of the motion.
        t0: start time (s).
        space: ``"joint"`` (default) or ``"cartesian"``.

    ``duration`` (the property) is ``t0 + T``; the length T is kept in ``move_duration``.
    """

    _profile = staticmethod(_quintic_profile)
    _profile_many = staticmethod(_quintic_profile_many)

    def __init__(self, start: Any, goal: Any, duration: float, t0: float = 0.0, space: str = "joint") -> None:
        super().__init__(start, goal, duration, t0, space)


class CycloidalReference(_ProfileReference):
    """Cycloidal point-to-point motion.  # Roveda section V-A

    x(t) = x0 + h (c − sin(2πc)/(2π)),  c = (t − t0)/T clipped to [0, 1],  h = x_f − x0
    ẋ(t) = h (1 − cos(2πc)) / T
    ẍ(t) = h 2π sin(2πc) / T²

    Velocity and acceleration are zero at both ends.

    Args:
        start: x0, shape (dim,) (m in Cartesian space, rad / m in joint space).
        goal: x_f, shape (dim,).
        duration: T > 0 (s), length of the motion.
        t0: start time (s).
        space: ``"cartesian"`` (default, dim must be 3) or ``"joint"``.

    ``duration`` (the property) is ``t0 + T``; the length T is kept in ``move_duration``.
    """

    _profile = staticmethod(_cycloidal_profile)
    _profile_many = staticmethod(_cycloidal_profile_many)

    def __init__(
        self, start: Any, goal: Any, duration: float, t0: float = 0.0, space: str = "cartesian"
    ) -> None:
        super().__init__(start, goal, duration, t0, space)


# --------------------------------------------------------------------------------------------------
# sum of cosines (Roveda excitation)
# --------------------------------------------------------------------------------------------------


class SumOfCosinesReference(Reference):
    """Frequency-modulated cosine per joint.  # Roveda eq. (27)

    q(t) = q0 + A cos θ(t),  θ(t) = 2π f1 (1 + cos(2π f2 t)/20) t + φ
         = ω1 t + (ω1/20) t cos(ω2 t) + φ,           ω1 = 2π f1, ω2 = 2π f2
    θ̇(t) = ω1 + (ω1/20)(cos(ω2 t) − ω2 t sin(ω2 t))
    θ̈(t) = −(ω1/20)(2 ω2 sin(ω2 t) + ω2² t cos(ω2 t))
    q̇(t) = −A sin θ θ̇
    q̈(t) = −A (cos θ θ̇² + sin θ θ̈)

    Every operation is per joint (element-wise).  The reference never becomes constant
    (``duration == np.inf``).

    Args:
        q0: offset, shape (dim,) (rad / m).
        amplitude: A, shape (dim,) or scalar (rad / m).
        f1: carrier frequency, shape (dim,) or scalar, >= 0 (Hz).
        f2: modulation frequency, shape (dim,) or scalar, >= 0 (Hz).
        phase: φ, shape (dim,) or scalar (rad).
        space: ``"joint"`` (default) or ``"cartesian"``.

    See :meth:`roveda` for the Table III / Table V parameter sets.
    """

    def __init__(
        self,
        q0: Any,
        amplitude: Any,
        f1: Any,
        f2: Any,
        phase: Any = 0.0,
        space: str = "joint",
    ) -> None:
        owner = type(self).__name__
        self.q0 = _vector(owner, "q0", q0)
        self.dim = int(self.q0.size)
        self.space = _space(owner, space, self.dim)
        self.amplitude = self._per_joint(owner, "amplitude", amplitude)
        self.f1 = self._per_joint(owner, "f1", f1)
        self.f2 = self._per_joint(owner, "f2", f2)
        self.phase = self._per_joint(owner, "phase", phase)
        for name in ("f1", "f2"):
            freq = getattr(self, name)
            if np.any(freq < 0.0):
                raise ImpctlError(f"{owner}: {name} must be >= 0 Hz, got {freq.tolist()}")
        for arr in (self.q0, self.amplitude, self.f1, self.f2, self.phase):
            arr.setflags(write=False)
        self._w1 = _TWO_PI * self.f1
        self._k = self._w1 / 20.0
        self._w2 = _TWO_PI * self.f2
        self._w2_sq = self._w2 * self._w2
        self._neg_amp = -self.amplitude

    def _per_joint(self, owner: str, name: str, value: Any) -> np.ndarray:
        try:
            arr = np.array(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ImpctlError(
                f"{owner}: {name} must be a number or an array of numbers, got {value!r}"
            ) from exc
        if arr.ndim == 0:
            arr = np.full(self.dim, float(arr))
        if arr.shape != (self.dim,):
            raise ImpctlError(
                f"{owner}: {name} must be a scalar or have the shape of q0 {(self.dim,)}, got {arr.shape}"
            )
        if not np.all(np.isfinite(arr)):
            raise ImpctlError(f"{owner}: {name} must be finite, got {arr.tolist()}")
        return arr

    @classmethod
    def roveda(cls, table: str, q0: Any, phase: Any = 0.0, space: str = "joint") -> SumOfCosinesReference:
        """Reference with f1, f2 and A from Roveda Table III (``table="III"``) or Table V (``"V"``).

        ``q0`` (shape (6,), rad) and ``phase`` (rad) are the caller's.  # Roveda eq. (27)
        """
        key = str(table).upper()
        if key not in _ROVEDA_TABLES:
            raise ImpctlError(f"SumOfCosinesReference.roveda: table must be 'III' or 'V', got {table!r}")
        params = _ROVEDA_TABLES[key]
        return cls(
            q0=q0, amplitude=params["amplitude"], f1=params["f1"], f2=params["f2"], phase=phase, space=space
        )

    @property
    def duration(self) -> float:
        """``np.inf``: the sum of cosines never settles."""
        return math.inf

    def _evaluate(self, t):
        """Roveda eq. (27) and its analytic derivatives at t (a scalar, or a column (N, 1))."""
        w2t = self._w2 * t
        cos_w2t = np.cos(w2t)
        sin_w2t = np.sin(w2t)
        theta = self._w1 * t + self._k * t * cos_w2t + self.phase
        theta_d = self._w1 + self._k * (cos_w2t - w2t * sin_w2t)
        theta_dd = -self._k * (2.0 * self._w2 * sin_w2t + self._w2_sq * t * cos_w2t)
        cos_th = np.cos(theta)
        sin_th = np.sin(theta)
        pos = self.q0 + self.amplitude * cos_th
        vel = self._neg_amp * sin_th * theta_d
        acc = self._neg_amp * (cos_th * theta_d * theta_d + sin_th * theta_dd)
        return pos, vel, acc

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self._evaluate(self._check_t(t))

    def sample_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self._evaluate(_times(type(self).__name__, t)[:, None])


# --------------------------------------------------------------------------------------------------
# waypoints
# --------------------------------------------------------------------------------------------------


class WaypointReference(Reference):
    """Piecewise-quintic motion through waypoints, at rest at every waypoint.  # Li/Ge eq. (43) per segment

    For t_k <= t <= t_{k+1}, with T_k = t_{k+1} − t_k and s = (t − t_k)/T_k:
        x(t) = x_k + (x_{k+1} − x_k)(6s⁵ − 15s⁴ + 10s³)
    so x, ẋ and ẍ are continuous and ẋ = ẍ = 0 at every waypoint.  Before t_0 the reference holds
    x_0, after t_{M−1} it holds x_{M−1}.

    Args:
        times: t_k, shape (M,), M >= 2, strictly increasing (s).
        positions: x_k, shape (M, dim) (rad / m).
        space: ``"joint"`` (default) or ``"cartesian"``.

    ``duration`` is t_{M−1}.
    """

    def __init__(self, times: Any, positions: Any, space: str = "joint") -> None:
        owner = type(self).__name__
        times_arr = _vector(owner, "times", times)
        if times_arr.size < 2:
            raise ImpctlError(f"{owner}: need at least 2 waypoints, got {times_arr.size}")
        steps = np.diff(times_arr)
        if np.any(steps <= 0.0):
            k = int(np.argmax(steps <= 0.0))
            raise ImpctlError(
                f"{owner}: times must be strictly increasing, got times[{k}]={times_arr[k]} "
                f"and times[{k + 1}]={times_arr[k + 1]}"
            )
        try:
            pos_arr = np.array(positions, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ImpctlError(f"{owner}: positions must be an array of numbers, got {positions!r}") from exc
        if pos_arr.ndim != 2 or pos_arr.shape[0] != times_arr.size or pos_arr.shape[1] == 0:
            raise ImpctlError(
                f"{owner}: positions must have shape (len(times), dim) = ({times_arr.size}, dim), "
                f"got {pos_arr.shape}"
            )
        if not np.all(np.isfinite(pos_arr)):
            raise ImpctlError(f"{owner}: positions must be finite")
        self.dim = int(pos_arr.shape[1])
        self.space = _space(owner, space, self.dim)
        self.times = times_arr
        self.positions = pos_arr
        self.times.setflags(write=False)
        self.positions.setflags(write=False)
        self._times_list = times_arr.tolist()
        self._h = np.diff(pos_arr, axis=0)  # (M-1, dim)
        self._inv_T = 1.0 / steps  # (M-1,)
        self._inv_T_list = self._inv_T.tolist()
        self._n_seg = times_arr.size - 1

    @property
    def duration(self) -> float:
        """Time of the last waypoint (s)."""
        return self._times_list[-1]

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = self._check_t(t)
        times = self._times_list
        if t <= times[0]:
            return self.positions[0].copy(), np.zeros(self.dim), np.zeros(self.dim)
        if t >= times[-1]:
            return self.positions[-1].copy(), np.zeros(self.dim), np.zeros(self.dim)
        k = bisect.bisect_right(times, t) - 1
        inv_T = self._inv_T_list[k]
        p, dp, ddp = _quintic_profile((t - times[k]) * inv_T)
        h = self._h[k]
        pos = np.multiply(h, p)
        pos += self.positions[k]
        return pos, np.multiply(h, dp * inv_T), np.multiply(h, ddp * inv_T * inv_T)

    def sample_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = _times(type(self).__name__, t)
        k = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, self._n_seg - 1)
        inv_T = self._inv_T[k]
        s = np.clip((t - self.times[k]) * inv_T, 0.0, 1.0)
        p, dp, ddp = _quintic_profile_many(s)
        h = self._h[k]
        inside = ((t > self.times[0]) & (t < self.times[-1]))[:, None]
        pos = self.positions[k] + p[:, None] * h
        pos = np.where(
            t[:, None] >= self.times[-1], self.positions[-1], np.where(inside, pos, self.positions[0])
        )
        vel = np.where(inside, (dp * inv_T)[:, None] * h, 0.0)
        acc = np.where(inside, (ddp * inv_T * inv_T)[:, None] * h, 0.0)
        return pos, vel, acc


# --------------------------------------------------------------------------------------------------
# constant
# --------------------------------------------------------------------------------------------------


class ConstantReference(Reference):
    """x(t) = x_c, ẋ = ẍ = 0 for all t (a set-point regulation task).

    Args:
        position: x_c, shape (dim,) (rad / m).
        space: ``"joint"`` (default) or ``"cartesian"``.

    ``duration`` is 0.0.
    """

    def __init__(self, position: Any, space: str = "joint") -> None:
        owner = type(self).__name__
        self.position = _vector(owner, "position", position)
        self.position.setflags(write=False)
        self.dim = int(self.position.size)
        self.space = _space(owner, space, self.dim)

    @property
    def duration(self) -> float:
        """0.0 s: the reference is constant at all times."""
        return 0.0

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        self._check_t(t)
        return self.position.copy(), np.zeros(self.dim), np.zeros(self.dim)

    def sample_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        n = _times(type(self).__name__, t).size
        return np.tile(self.position, (n, 1)), np.zeros((n, self.dim)), np.zeros((n, self.dim))


# --------------------------------------------------------------------------------------------------
# circle
# --------------------------------------------------------------------------------------------------


class CircleReference(Reference):
    """A circle in a plane, speed ramped up smoothly, with an optional smooth shift.

    x(t) = x_s + Δ p(t/T_a) + r [(cos θ − 1) û + sin θ ŵ]
    θ(t) = ω Θ(t),  ω = 2π / period,  Θ̇ = p(t/T_r)   (p the quintic 6s⁵ − 15s⁴ + 10s³, s clipped to [0, 1])
    Θ(t) = T_r (s⁶ − 3s⁵ + 5s⁴/2) for t < T_r,  T_r/2 + (t − T_r) after
    ẋ = Δ p'(s_a)/T_a + r θ̇ (−sin θ û + cos θ ŵ)
    ẍ = Δ p''(s_a)/T_a² + r θ̈ (−sin θ û + cos θ ŵ) − r θ̇² (cos θ û + sin θ ŵ)

    The circle starts at x_s (θ = 0) with centre x_s − r û and turns from û towards ŵ. Δ moves
    the whole circle (e.g. into a wall, Jung & Hsia's Fig. 9 task, the desired path behind
    the surface) over T_a. T_r = 0 starts at full speed; T_a = 0 applies Δ at once.

    Args:
        start: x_s (m, world), shape (3,).
        radius: r > 0 (m). period: 2π/ω > 0 (s).
        axis_u, axis_w: the plane (unit-normalised; ŵ is made orthogonal to û).
        ramp: T_r ≥ 0 (s). shift: Δ (m), shape (3,). shift_duration: T_a ≥ 0 (s).
        space: ``"cartesian"`` (the only one accepted).
    """

    def __init__(self, start: Any, radius: float, period: float, axis_u: Any = (0.0, 1.0, 0.0),
                 axis_w: Any = (0.0, 0.0, 1.0), ramp: float = 0.0, shift: Any = (0.0, 0.0, 0.0),
                 shift_duration: float = 0.0, space: str = "cartesian") -> None:
        owner = type(self).__name__
        self.start = _vector(owner, "start", start)
        self.dim = int(self.start.size)
        if space != "cartesian":
            raise ImpctlError(f"{owner}: space must be 'cartesian', got {space!r}")
        self.space = _space(owner, space, self.dim)
        self.radius = finite_float(owner, "radius", radius, positive=True, unit="m")
        self.period = finite_float(owner, "period", period, positive=True, unit="s")
        self.ramp = finite_float(owner, "ramp", ramp, unit="s")
        self.shift_duration = finite_float(owner, "shift_duration", shift_duration, unit="s")
        if self.ramp < 0 or self.shift_duration < 0:
            raise ImpctlError(f"{owner}: ramp and shift_duration must be >= 0 s, "
                              f"got {self.ramp} and {self.shift_duration}")
        u = _vector(owner, "axis_u", axis_u)
        w = _vector(owner, "axis_w", axis_w)
        shift_arr = _vector(owner, "shift", shift)
        for name, arr in (("axis_u", u), ("axis_w", w), ("shift", shift_arr)):
            if arr.shape != (3,):
                raise ImpctlError(f"{owner}: {name} must have 3 values, got {arr.size}")
        if not np.linalg.norm(u) > 0:
            raise ImpctlError(f"{owner}: axis_u must be a non-zero vector")
        u = u / np.linalg.norm(u)
        w = w - (w @ u) * u
        if not np.linalg.norm(w) > 1e-9:
            raise ImpctlError(f"{owner}: axis_w must not be parallel to axis_u")
        self.u, self.w = u, w / np.linalg.norm(w)
        self.shift = shift_arr
        self.omega = _TWO_PI / self.period

    @property
    def duration(self) -> float:
        """``np.inf``: the circle goes on."""
        return math.inf

    def _evaluate(self, t: np.ndarray):
        """Positions, velocities, accelerations for t of shape (N,): arrays (N, 3)."""
        if self.ramp > 0:
            s = np.clip(t / self.ramp, 0.0, 1.0)
            p, dp, _ = _quintic_profile_many(s)
            big = s * s * s * s * (s * (s - 3.0) + 2.5) * self.ramp
            theta_u = np.where(t < self.ramp, big, 0.5 * self.ramp + (t - self.ramp))
            theta_d = self.omega * p
            theta_dd = np.where((t > 0) & (t < self.ramp), self.omega * dp / self.ramp, 0.0)
        else:
            theta_u, theta_d, theta_dd = t, np.full_like(t, self.omega), np.zeros_like(t)
        theta = self.omega * theta_u
        c, s_ = np.cos(theta)[:, None], np.sin(theta)[:, None]
        r, u, w = self.radius, self.u, self.w
        radial = c * u + s_ * w
        tangent = -s_ * u + c * w
        pos = self.start + r * (radial - u)
        vel = r * theta_d[:, None] * tangent
        acc = r * theta_dd[:, None] * tangent - r * (theta_d * theta_d)[:, None] * radial
        if np.any(self.shift):
            if self.shift_duration > 0:
                sa = np.clip(t / self.shift_duration, 0.0, 1.0)
                pa, dpa, ddpa = _quintic_profile_many(sa)
                inside = ((t > 0) & (t < self.shift_duration))[:, None]
                pos = pos + pa[:, None] * self.shift
                vel = vel + np.where(inside, (dpa / self.shift_duration)[:, None] * self.shift, 0.0)
                acc = acc + np.where(inside, (ddpa / self.shift_duration**2)[:, None] * self.shift, 0.0)
            else:
                pos = pos + self.shift
        return pos, vel, acc

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        pos, vel, acc = self._evaluate(np.array([self._check_t(t)]))
        return pos[0], vel[0], acc[0]

    def sample_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self._evaluate(_times(type(self).__name__, t))


# --------------------------------------------------------------------------------------------------
# factory
# --------------------------------------------------------------------------------------------------

REFERENCE_KINDS: dict[str, type[Reference]] = {
    "quintic": QuinticReference,
    "cycloidal": CycloidalReference,
    "sum_of_cosines": SumOfCosinesReference,
    "waypoints": WaypointReference,
    "constant": ConstantReference,
    "circle": CircleReference,
}
"""``kind`` name -> class, as accepted by :func:`reference_from_config`."""


def reference_from_config(kind: str, **params: Any) -> Reference:
    """Build a reference from a scenario-file entry.

    ``kind`` is one of ``"quintic"``, ``"cycloidal"``, ``"sum_of_cosines"``, ``"waypoints"``,
    ``"constant"``; ``params`` are the keyword arguments of the matching class.  For
    ``"sum_of_cosines"``, ``table="III"`` or ``table="V"`` takes ``amplitude``, ``f1`` and ``f2`` from
    Roveda Table III / V (then only ``q0``, ``phase`` and ``space`` may be given).

    Raises:
        ImpctlError: unknown kind, unknown or missing parameters, or invalid values.
    """
    accepted = ", ".join(repr(k) for k in REFERENCE_KINDS)
    if kind not in REFERENCE_KINDS:
        raise ImpctlError(
            f"reference_from_config: unknown reference kind {kind!r}; accepted kinds: {accepted}"
        )
    cls = REFERENCE_KINDS[kind]
    factory: Callable[..., Reference] = cls
    if kind == "sum_of_cosines" and "table" in params:
        factory = SumOfCosinesReference.roveda
    signature = inspect.signature(factory)
    names = list(signature.parameters)
    unknown = sorted(set(params) - set(names))
    if unknown:
        raise ImpctlError(
            f"reference_from_config: {kind!r} does not accept parameter(s) {', '.join(unknown)}; "
            f"accepted: {', '.join(names)}"
        )
    missing = [
        name
        for name, par in signature.parameters.items()
        if par.default is inspect.Parameter.empty and name not in params
    ]
    if missing:
        raise ImpctlError(
            f"reference_from_config: {kind!r} is missing required parameter(s) {', '.join(missing)}"
        )
    return factory(**params)
