"""Contact environments in physical units.

Each model returns the force (N, world frame) that the environment applies to the robot
at the contact point (the tool frame's origin). The force sensor and the logs see the
same force; forward dynamics applies it through the tool frame.

Pure models: :meth:`ContactModel.force` is a function of the contact point's state (and of
the environment's own state, which it does not change), so an integrator may evaluate it at
any stage in any order; :meth:`ContactModel.advance` moves the environment's own state by one
step from the force it is GIVEN (the force it applies to the robot over that step), not from
whatever the last :meth:`force` call computed.

Conventions: a plane is given by a point on its rest surface ``point_m`` and its unit
``normal`` pointing out of the surface into free space (towards the robot). The signed
distance of a point x is d = (x − point)·n; penetration δ = −d when positive.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from ..exceptions import ImpctlError


class ContactModel(ABC):
    """Environment seen from the robot's contact point."""

    #: True when the model never produces a force (lets the simulator skip kinematics).
    is_free_space: bool = False

    def reset(self, stiffness_scale: float = 1.0) -> None:
        """Restore the initial internal state (and optionally scale the stiffness for a trial)."""

    @abstractmethod
    def force(self, position_m: np.ndarray, velocity_mps: np.ndarray) -> np.ndarray:
        """Force on the robot (N, world frame, shape (3,)) at the contact point.

        A pure function of the arguments and the environment's current state: it changes no
        state. A zero vector means no contact (the simulator then skips the external-force pass).
        """

    def advance(self, dt_s: float, force_n: np.ndarray) -> None:
        """Advance internal dynamics by ``dt_s`` under ``force_n`` (N, world), the force the
        environment applies to the robot over the step (the robot applies −force_n to it)."""

    def state(self) -> np.ndarray:
        """Internal state to log (shape (k,)); empty for static environments."""
        return _EMPTY


_array = np.array
_EMPTY = np.zeros(0)
_ZERO3 = np.zeros(3)
_ZERO3.flags.writeable = False


class FreeSpace(ContactModel):
    """No environment: zero force everywhere."""

    is_free_space = True

    def force(self, position_m, velocity_mps):
        return _ZERO3


def _unit(normal, label="normal") -> np.ndarray:
    n = np.asarray(normal, dtype=float)
    norm = np.linalg.norm(n)
    if n.shape != (3,) or not norm > 1e-12:
        raise ImpctlError(f"{label}: expected a non-zero 3-vector, got {normal!r}")
    return n / norm


class _StaticPlane(ContactModel):
    """A fixed unilateral plane through ``point_m`` with outward ``normal``; subclasses give the
    normal-force law ``_normal_force(δ, δ̇)`` (N) for a penetration δ > 0 (m) and its rate δ̇ (m/s,
    > 0 while pressing in). The force on the robot is f_n n, clipped at 0 (pushes, never pulls)."""

    def _init_plane(self, stiffness: float, damping: float, point_m, normal) -> None:
        self.stiffness_nominal = float(stiffness)
        self.stiffness = float(stiffness)
        self.damping = float(damping)
        self.point = np.asarray(point_m, dtype=float).reshape(3)
        self.normal = _unit(normal)
        self._normal_xyz = tuple(self.normal.tolist())
        self._offset = float(self.point @ self.normal)

    def reset(self, stiffness_scale: float = 1.0) -> None:
        self.stiffness = self.stiffness_nominal * stiffness_scale

    def _normal_force(self, penetration: float, rate: float) -> float:
        raise NotImplementedError

    def force(self, position_m, velocity_mps):
        n = self.normal
        penetration = self._offset - float(n.dot(position_m))
        if penetration <= 0.0:
            return _ZERO3
        fn = self._normal_force(penetration, -float(n.dot(velocity_mps)))
        if fn <= 0.0:
            return _ZERO3
        return n * fn


class SpringDamperPlane(_StaticPlane):
    """Unilateral spring-damper plane (Kelvin–Voigt contact).

    f_n = K δ + D δ̇ for δ > 0, clipped at 0 so the surface pushes and never pulls;
    force on the robot = f_n n. Stiffness K in N/m, damping D in N·s/m.
    """

    def __init__(self, stiffness_npm: float, damping_nspm: float, point_m, normal):
        if not stiffness_npm > 0:
            raise ImpctlError(f"contact stiffness must be > 0 N/m, got {stiffness_npm}")
        if damping_nspm < 0:
            raise ImpctlError(f"contact damping must be >= 0 N·s/m, got {damping_nspm}")
        self._init_plane(stiffness_npm, damping_nspm, point_m, normal)

    def _normal_force(self, penetration: float, rate: float) -> float:
        return self.stiffness * penetration + self.damping * rate

    def force(self, position_m, velocity_mps):
        # _StaticPlane.force with the Kelvin–Voigt law written in (one call fewer per physics step): the
        # same arithmetic
        n = self.normal
        penetration = self._offset - float(n.dot(position_m))
        if penetration <= 0.0:
            return _ZERO3
        fn = self.stiffness * penetration + self.damping * -float(n.dot(velocity_mps))
        if fn <= 0.0:
            return _ZERO3
        # f_n n from Python floats: the same three products as n * fn, without numpy's scalar conversion
        nx, ny, nz = self._normal_xyz
        return _array((nx * fn, ny * fn, nz * fn))


class HuntCrossleyPlane(_StaticPlane):
    """Unilateral plane with Hunt–Crossley contact: no force jump at impact.

        f_n = k δⁿ (1 + λ δ̇)  for δ > 0, clipped at 0;  force on the robot = f_n n

    (Hunt & Crossley 1975; the form of Marhefka & Orin 1999, f = k δⁿ + λ k δⁿ δ̇). The damping
    term scales with δⁿ, so the force is continuous in time through the impact (it is 0 at
    δ = 0 whatever the approach speed), unlike Kelvin–Voigt's K δ + D δ̇, which jumps to D δ̇₀.
    Units: k in N/mⁿ, exponent n (1 linear, 1.5 Hertzian), λ in s/m (λ ≈ 3(1 − e)/(2 v₀) for a
    coefficient of restitution e at impact speed v₀, Hunt & Crossley).
    """

    def __init__(self, stiffness: float, damping_spm: float, point_m, normal, exponent: float = 1.5):
        if not stiffness > 0:
            raise ImpctlError(f"Hunt–Crossley stiffness must be > 0 N/m^n, got {stiffness}")
        if not damping_spm >= 0:
            raise ImpctlError(f"Hunt–Crossley damping λ must be >= 0 s/m, got {damping_spm}")
        if not exponent >= 1:
            raise ImpctlError(f"Hunt–Crossley exponent must be >= 1, got {exponent}")
        self._init_plane(stiffness, damping_spm, point_m, normal)
        self.exponent = float(exponent)

    def _normal_force(self, penetration: float, rate: float) -> float:
        return self.stiffness * penetration**self.exponent * (1.0 + self.damping * rate)


class MassSpringDamperPlane(ContactModel):
    """A plane carried by its own mass-spring-damper: under-damped, compliant contact.

    Models a compliant part such as the car door of Roveda section V-B. The surface
    is displaced by s (m, positive along −n, into the part) from its rest position; its dynamics

        m_p s̈ = f_n − k_p s − d_p ṡ

    with f_n = K_c δ + D_c δ̇ ≥ 0 the contact force, δ = −((x − point)·n) − s the
    penetration of the tool into the moving surface. The robot feels f_n n.
    Units: m_p kg, k_p and K_c N/m, d_p and D_c N·s/m. The plane's state is integrated
    with semi-implicit Euler at the physics step.
    """

    def __init__(
        self,
        mass_kg: float,
        stiffness_npm: float,
        damping_nspm: float,
        point_m,
        normal,
        contact_stiffness_npm: float = 1e5,
        contact_damping_nspm: float = 50.0,
    ):
        for label, value in (
            ("mass_kg", mass_kg),
            ("stiffness_npm", stiffness_npm),
            ("contact_stiffness_npm", contact_stiffness_npm),
        ):
            if not value > 0:
                raise ImpctlError(f"moving plane {label} must be > 0, got {value}")
        if damping_nspm < 0 or contact_damping_nspm < 0:
            raise ImpctlError("moving plane damping values must be >= 0 N·s/m")
        self.mass = float(mass_kg)
        self.stiffness_nominal = float(stiffness_npm)
        self.stiffness = float(stiffness_npm)
        self.damping = float(damping_nspm)
        self.contact_stiffness = float(contact_stiffness_npm)
        self.contact_damping = float(contact_damping_nspm)
        self.point = np.asarray(point_m, dtype=float).reshape(3)
        self.normal = _unit(normal)
        self._offset = float(self.point @ self.normal)
        self.s = 0.0
        self.s_dot = 0.0

    @property
    def damping_ratio(self) -> float:
        """ξ of the plane alone, d_p / (2 √(k_p m_p))."""
        return self.damping / (2.0 * np.sqrt(self.stiffness * self.mass))

    def reset(self, stiffness_scale: float = 1.0) -> None:
        self.stiffness = self.stiffness_nominal * stiffness_scale
        self.s = 0.0
        self.s_dot = 0.0

    def force(self, position_m, velocity_mps):
        n = self.normal
        penetration = self._offset - float(n.dot(position_m)) - self.s
        if penetration <= 0.0:
            return _ZERO3
        fn = self.contact_stiffness * penetration - self.contact_damping * (float(n.dot(velocity_mps)) + self.s_dot)
        if fn <= 0.0:
            return _ZERO3
        return n * fn

    def advance(self, dt_s: float, force_n: np.ndarray) -> None:
        """m_p s̈ = f_n − k_p s − d_p ṡ with f_n = force_n · n (the tool pushes the part along −n)."""
        fn = float(self.normal.dot(force_n))
        acc = (fn - self.stiffness * self.s - self.damping * self.s_dot) / self.mass
        self.s_dot += acc * dt_s
        self.s += self.s_dot * dt_s

    def state(self) -> np.ndarray:
        return np.array([self.s, self.s_dot])


class VaryingStiffnessPlane(ContactModel):
    """A spring-damper plane whose stiffness changes along the surface (stiffness patches).

    The surface is cut by planes across a tangent direction ``along`` (unit, projected onto
    the surface): with a = (x − point)·along and boundaries b_1 < … < b_{n−1} (m), the
    stiffness is K_i for b_i ≤ a < b_{i+1} (b_0 = −∞, b_n = +∞). Contact as
    :class:`SpringDamperPlane`: f_n = K(a) δ + D δ̇ ≥ 0 for δ > 0. A tool sliding across a
    boundary while pressing meets a step in stiffness (and in force, K_{i+1}/K_i at constant δ).
    Pure (no state): the true k_e along a logged tool path is :meth:`stiffness_along`.
    Units: K N/m, D N·s/m, positions m.
    """

    def __init__(self, stiffness_npm, boundaries_m, along, damping_nspm: float, point_m, normal):
        k = np.asarray(stiffness_npm, dtype=float).reshape(-1)
        b = np.asarray(boundaries_m, dtype=float).reshape(-1)
        if k.size < 1 or not np.all(np.isfinite(k)) or not np.all(k > 0):
            raise ImpctlError(f"stiffness patches: stiffness_npm must be values > 0 N/m, got {k.tolist()}")
        if b.size != k.size - 1:
            raise ImpctlError(f"stiffness patches: {k.size} stiffness values need {k.size - 1} boundaries, "
                              f"got {b.size}")
        if b.size and (not np.all(np.isfinite(b)) or np.any(np.diff(b) <= 0)):
            raise ImpctlError(f"stiffness patches: boundaries_m must increase, got {b.tolist()}")
        if damping_nspm < 0:
            raise ImpctlError(f"contact damping must be >= 0 N·s/m, got {damping_nspm}")
        self.normal = _unit(normal)
        a = _unit(along, "along")
        a = a - (a @ self.normal) * self.normal
        if not np.linalg.norm(a) > 1e-9:
            raise ImpctlError("stiffness patches: 'along' must not be parallel to the normal")
        self.along = a / np.linalg.norm(a)
        self.stiffness_nominal = k
        self.stiffness_values = k.copy()
        self.boundaries = b
        self.damping = float(damping_nspm)
        self.point = np.asarray(point_m, dtype=float).reshape(3)
        self._offset = float(self.point @ self.normal)
        self._along_offset = float(self.point @ self.along)

    def reset(self, stiffness_scale: float = 1.0) -> None:
        self.stiffness_values = self.stiffness_nominal * stiffness_scale

    def stiffness_at(self, position_m) -> float:
        """K (N/m) of the patch under ``position_m``."""
        a = float(self.along.dot(position_m)) - self._along_offset
        return float(self.stiffness_values[int(np.searchsorted(self.boundaries, a, side="right"))])

    def force(self, position_m, velocity_mps):
        n = self.normal
        penetration = self._offset - float(n.dot(position_m))
        if penetration <= 0.0:
            return _ZERO3
        fn = self.stiffness_at(position_m) * penetration - self.damping * float(n.dot(velocity_mps))
        if fn <= 0.0:
            return _ZERO3
        return n * fn

    def stiffness_along(self, positions_m: np.ndarray) -> np.ndarray:
        """K (N/m) under each row of ``positions_m`` (N, 3): the true k_e along a logged path."""
        a = np.asarray(positions_m, dtype=float) @ self.along - self._along_offset
        return self.stiffness_values[np.searchsorted(self.boundaries, a, side="right")]


class ForcePulses(ContactModel):
    """External pushes on the tool: force ``force_n`` (N, world) during [t_on_s, t_off_s) (s).

    A disturbance for showing compliance (e.g. a person pushing the arm during a
    reproduction, Duan et al. 5.3). Time runs with :meth:`advance` from 0 at :meth:`reset`.
    """

    def __init__(self, pulses):
        parsed = []
        for i, (t_on, t_off, force) in enumerate(pulses):
            f = np.asarray(force, dtype=float)
            if f.shape != (3,) or not np.all(np.isfinite(f)):
                raise ImpctlError(f"pulse {i}: force_n must be 3 finite numbers (N), got {force!r}")
            if not 0 <= t_on < t_off:
                raise ImpctlError(f"pulse {i}: expected 0 <= t_on_s < t_off_s, got {t_on}, {t_off}")
            parsed.append((float(t_on), float(t_off), f))
        for _, _, f in parsed:
            f.flags.writeable = False
        self.pulses = parsed
        self.t = 0.0

    def reset(self, stiffness_scale: float = 1.0) -> None:
        self.t = 0.0

    def advance(self, dt_s: float, force_n=None) -> None:
        self.t += dt_s

    def force(self, position_m, velocity_mps):
        t = self.t
        for t_on, t_off, f in self.pulses:
            if t_on <= t < t_off:
                return f
        return _ZERO3
