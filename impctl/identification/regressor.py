"""The identification regressor and its base-parameter reduction.

Joint-torque model, linear in the parameters (Roveda eq. (1) plus friction eq. (26)):

    τ_j(t) = Y_j(q, q̇, q̈) π_I  +  I_a,j q̈_j  +  h_f,j(q̇_j)
           = W_j(q, q̇, q̈) π,        π = [π_I; I_a; φ_f]

* π_I: the 10 standard inertial parameters of every body, Pinocchio's order
  (``toDynamicParameters``): m, m·c_x, m·c_y, m·c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz, with the
  inertia about the JOINT frame origin in joint-frame axes. Columns from
  ``pin.computeJointTorqueRegressor``.
* I_a (optional, ``armature=True``): reflected rotor inertia of joint j [kg·m²]; column q̈_j in
  row j (Pinocchio's ``model.armature``, which rnea/aba/crba include but the regressor does not).
* φ_f (optional): friction columns built by the friction model itself
  (:meth:`impctl.friction.ViscousCoulomb.regressor`): viscous [N·m·s/rad], Coulomb [N·m] and,
  optionally, a constant offset [N·m] per joint.

Layout of a built regressor: an array ``W`` of shape (N, n, P) with τ[k, j] = W[k, j] @ π for
sample k and joint j; ``W.reshape(N*n, P)`` stacks rows sample-major (row k·n + j).

Parameter names are ``<field>[j]`` with the 0-based body/joint index j (as
:meth:`impctl.friction.FrictionModel.param_names`): ``m[1]``, ``Izz[0]``, ``armature[5]``,
``viscous[2]``, ...

Base parameters
---------------
Not every standard parameter affects the torques, and some only in fixed linear combinations.
:func:`base_structure` finds them from the regressor on random (q, q̇, q̈) samples (a structural
property of the kinematics): the rank r by QR with column pivoting, then a set of r independent
columns chosen in the natural column order (the first columns that add rank, so that
parameters of later bodies regroup onto earlier ones, as Gautier's "double QR"), and the
regrouping matrix K (r, P) with β = K π (β_i = π_{b_i} + Σ_d K_{i,d} π_d) and W π = W_b β,
W_b = W[..., independent]. Each β_i is reported as a named linear combination.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
import scipy.linalg as sla

from ..exceptions import IdentificationError
from ..friction import FrictionModel, NoFriction, ViscousCoulomb
from ..model import RobotModel

__all__ = [
    "INERTIAL_FIELDS",
    "INERTIAL_UNITS",
    "RegressorLayout",
    "BaseStructure",
    "build_regressor",
    "inertial_regressor",
    "base_structure",
    "check_robot",
]

INERTIAL_FIELDS = ("m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
"""Per-body standard inertial parameters, Pinocchio's ``toDynamicParameters`` order."""
INERTIAL_UNITS = ("kg", "kg·m", "kg·m", "kg·m", "kg·m²", "kg·m²", "kg·m²", "kg·m²", "kg·m²", "kg·m²")
_FRICTION_KINDS = ("none", "viscous_coulomb")
_STRUCTURAL_SEED = 20240601  # fixed: the base structure is a property of the kinematics, not of the draw


def check_robot(robot: RobotModel) -> int:
    """Number of joints n; IdentificationError unless every joint has one DoF (nq = nv = bodies)."""
    nb = robot.model.njoints - 1
    if not (robot.nq == robot.nv == nb):
        raise IdentificationError(
            f"identification needs one 1-DoF joint per body; robot {robot.name!r} has nq={robot.nq}, "
            f"nv={robot.nv} and {nb} joint bodies"
        )
    return nb


@dataclass(frozen=True)
class RegressorLayout:
    """Which columns the linear regressor has.

    Args:
        n_joints: n (= number of bodies).
        armature: add one reflected-rotor-inertia column per joint (q̈_j in row j).
        friction: ``"none"`` or ``"viscous_coulomb"`` (Roveda eq. (26), sign smoothed as
            tanh(q̇/v_s), see :mod:`impctl.friction`).
        offset: with viscous_coulomb, also a constant torque offset per joint.
        smoothing_velocity: v_s [rad/s] of the friction columns.
    """

    n_joints: int
    armature: bool = False
    friction: str = "viscous_coulomb"
    offset: bool = False
    smoothing_velocity: float = 1e-2
    _template: FrictionModel = field(init=False, repr=False, compare=False)
    _friction_keep: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        n = self.n_joints
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise IdentificationError(f"RegressorLayout.n_joints must be a positive integer, got {n!r}")
        if self.friction not in _FRICTION_KINDS:
            raise IdentificationError(
                f"RegressorLayout.friction: expected one of {', '.join(_FRICTION_KINDS)}, "
                f"got {self.friction!r}"
                " (the exponential model is fitted by nonlinear least squares on top of a linear layout)"
            )
        if self.offset and self.friction == "none":
            raise IdentificationError("RegressorLayout: offset=True needs friction='viscous_coulomb'")
        if self.friction == "viscous_coulomb":
            z = np.zeros(n)
            template: FrictionModel = ViscousCoulomb(
                viscous=z, coulomb=z, offset=z, smoothing_velocity=self.smoothing_velocity
            )
            keep = np.arange((3 if self.offset else 2) * n)  # viscous, coulomb[, offset] blocks
        else:
            template = NoFriction(n)
            keep = np.arange(0)
        object.__setattr__(self, "_template", template)
        object.__setattr__(self, "_friction_keep", keep)

    # -- sizes
    @property
    def n_inertial(self) -> int:
        return 10 * self.n_joints

    @property
    def n_armature(self) -> int:
        return self.n_joints if self.armature else 0

    @property
    def n_friction(self) -> int:
        return int(self._friction_keep.size)

    @property
    def n_columns(self) -> int:
        return self.n_inertial + self.n_armature + self.n_friction

    @property
    def inertial_slice(self) -> slice:
        return slice(0, self.n_inertial)

    @property
    def armature_slice(self) -> slice:
        return slice(self.n_inertial, self.n_inertial + self.n_armature)

    @property
    def friction_slice(self) -> slice:
        start = self.n_inertial + self.n_armature
        return slice(start, start + self.n_friction)

    # -- names
    def names(self) -> list[str]:
        n = self.n_joints
        out = [f"{name}[{j}]" for j in range(n) for name in INERTIAL_FIELDS]
        out += [f"armature[{j}]" for j in range(self.n_armature)]
        out += [self._template.param_names()[i] for i in self._friction_keep]
        return out

    def units(self) -> list[str]:
        n = self.n_joints
        out = [unit for _ in range(n) for unit in INERTIAL_UNITS]
        out += ["kg·m²"] * self.n_armature
        out += [self._template.param_units()[i] for i in self._friction_keep]
        return out

    # -- parameters <-> models
    def parameter_vector(self, robot: RobotModel, friction: FrictionModel | None = None) -> np.ndarray:
        """π (P,) of a model: its inertial parameters, armature and (linear) friction parameters."""
        parts = [robot.inertial_parameters()]
        if self.armature:
            parts.append(np.array(robot.model.armature, dtype=float))
        if self.n_friction:
            if friction is None:
                phi = np.zeros(self.n_friction)
            elif isinstance(friction, ViscousCoulomb):
                if friction.n_joints != self.n_joints:
                    raise IdentificationError(
                        f"friction model has {friction.n_joints} joints, the layout {self.n_joints}"
                    )
                phi = friction.params_vector()[self._friction_keep]
            else:
                raise IdentificationError(
                    f"the layout has viscous_coulomb friction columns; cannot express a "
                    f"{type(friction).__name__} model in them"
                )
            parts.append(phi)
        return np.concatenate(parts)

    def friction_model(self, phi: np.ndarray) -> FrictionModel | None:
        """The friction model with parameters φ (n_friction,), or None without friction columns."""
        if self.friction == "none":
            return None
        n = self.n_joints
        phi = np.asarray(phi, dtype=float)
        full = np.zeros(3 * n)
        full[self._friction_keep] = phi
        # Identified values may come out slightly negative with noise; ViscousCoulomb insists on
        # >= 0, so clip there and say so in the result (IdentificationResult.notes).
        full[: 2 * n] = np.maximum(full[: 2 * n], 0.0)
        return ViscousCoulomb(
            viscous=full[:n],
            coulomb=full[n : 2 * n],
            offset=full[2 * n :],
            smoothing_velocity=self.smoothing_velocity,
        )

    def friction_columns(self, V: np.ndarray) -> np.ndarray:
        """Friction part of the regressor, (N, n, n_friction), from the friction model's own regressor."""
        if not self.n_friction:
            return np.zeros((V.shape[0], self.n_joints, 0))
        return self._template.regressor(V)[:, :, self._friction_keep]

    def to_dict(self) -> dict:
        return {
            "n_joints": int(self.n_joints),
            "armature": bool(self.armature),
            "friction": self.friction,
            "offset": bool(self.offset),
            "smoothing_velocity": float(self.smoothing_velocity),
        }


def _check_samples(robot: RobotModel, Q, V, A) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    out = []
    for label, X, width in (("q", Q, robot.nq), ("v", V, robot.nv), ("a", A, robot.nv)):
        X = np.ascontiguousarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != width:
            raise IdentificationError(f"regressor: expected {label} of shape (N, {width}), got {X.shape}")
        out.append(X)
    if not (out[0].shape[0] == out[1].shape[0] == out[2].shape[0]):
        raise IdentificationError(
            f"regressor: q, v, a must have the same number of samples, got "
            f"{out[0].shape[0]}, {out[1].shape[0]}, {out[2].shape[0]}"
        )
    for label, X in zip("qva", out, strict=True):
        if not np.all(np.isfinite(X)):
            raise IdentificationError(f"regressor: {label} contains non-finite values")
    return out[0], out[1], out[2]


def inertial_regressor(robot: RobotModel, Q, V, A, data: pin.Data | None = None) -> np.ndarray:
    """Y (N, n, 10n) with τ_rigid[k] = Y[k] @ robot.inertial_parameters() (armature excluded).

    One ``pin.computeJointTorqueRegressor`` call per sample into a preallocated array.
    """
    Q, V, A = _check_samples(robot, Q, V, A)
    model = robot.model
    data = data if data is not None else model.createData()
    n = robot.nv
    Y = np.empty((Q.shape[0], n, 10 * (model.njoints - 1)))
    f = pin.computeJointTorqueRegressor
    for k in range(Q.shape[0]):
        Y[k] = f(model, data, Q[k], V[k], A[k])
    return Y


def build_regressor(robot: RobotModel, layout: RegressorLayout, Q, V, A, data: pin.Data | None = None) -> np.ndarray:
    """W (N, n, P) with τ[k, j] = W[k, j] @ π, π = layout.parameter_vector(model, friction).

    Only the kinematics of ``robot`` matter (its inertias are not used). Units: q rad, v rad/s,
    a rad/s²; τ N·m.
    """
    n = check_robot(robot)
    if n != layout.n_joints:
        raise IdentificationError(f"layout is for {layout.n_joints} joints, robot {robot.name!r} has {n}")
    Q, V, A = _check_samples(robot, Q, V, A)
    parts = [inertial_regressor(robot, Q, V, A, data)]
    if layout.armature:
        parts.append(A[:, :, None] * np.eye(n)[None, :, :])
    if layout.n_friction:
        parts.append(layout.friction_columns(V))
    if len(parts) == 1:
        return parts[0]
    return np.concatenate(parts, axis=2)


# --------------------------------------------------------------------------------------------------
# base parameters


def _format_coefficient(c: float) -> str:
    return f"{c:.6g}"


@dataclass(frozen=True)
class BaseStructure:
    """Base parameters β = K π of a regressor layout on one robot's kinematics.

    Attributes:
        layout: the column layout.
        names_standard, units_standard: of the P standard columns.
        rank: r, number of base parameters.
        independent: (r,) indices of the columns that carry the base parameters (ascending).
        dependent: indices of the other columns (regrouped onto the independent ones or, with an
            all-zero K column, without any effect on the torques).
        K: (r, P) regrouping matrix, K[:, independent] = I.
        names: (r,) each β_i as a named linear combination, e.g. ``"Izz[0] + armature[0] + ..."``.
        units: (r,) unit of each β_i (that of its independent column).
        unidentifiable: names of the standard parameters that do not affect the torques at all.
        pivoted_rank: rank found by QR with column pivoting (equals ``rank``; kept as a check).
    """

    layout: RegressorLayout
    names_standard: list[str]
    units_standard: list[str]
    rank: int
    independent: np.ndarray
    dependent: np.ndarray
    K: np.ndarray
    names: list[str]
    units: list[str]
    unidentifiable: list[str]
    pivoted_rank: int

    @property
    def n_inertial_base(self) -> int:
        """Base parameters that involve inertial (or armature) columns only."""
        return int(np.sum(self.independent < self.layout.friction_slice.start))

    def base_parameters(self, pi: np.ndarray) -> np.ndarray:
        """β = K π for a standard vector π (P,)."""
        pi = np.asarray(pi, dtype=float)
        if pi.shape != (self.K.shape[1],):
            raise IdentificationError(f"expected {self.K.shape[1]} standard parameters, got shape {pi.shape}")
        return self.K @ pi

    def base_regressor(self, W: np.ndarray) -> np.ndarray:
        """W_b = W[..., independent] (same leading axes as W)."""
        return W[..., self.independent]

    def to_dict(self) -> dict:
        return {
            "rank": int(self.rank),
            "names": list(self.names),
            "units": list(self.units),
            "independent": [self.names_standard[i] for i in self.independent],
            "unidentifiable": list(self.unidentifiable),
        }


_STRUCTURE_CACHE: dict[tuple, BaseStructure] = {}
_STRUCTURE_CACHE_SIZE = 32


def _kinematic_key(robot: RobotModel) -> bytes:
    """Bytes that identify the kinematics (joint types, placements, axes) and gravity."""
    m = robot.model
    parts = [np.array(m.gravity.linear, dtype=float).tobytes()]
    for i in range(1, m.njoints):
        parts.append(m.joints[i].shortname().encode())
        parts.append(np.asarray(m.jointPlacements[i].homogeneous, dtype=float).tobytes())
    return b"|".join(parts)


def base_structure(
    robot: RobotModel,
    layout: RegressorLayout,
    *,
    n_samples: int = 100,
    rng: np.random.Generator | None = None,
    tol: float = 1e-8,
) -> BaseStructure:
    """Base parameters of ``layout`` on ``robot``'s kinematics (see the module docstring).

    Samples: q uniform in the position limits (clipped to ±π), q̇ and q̈ standard normal. ``rng``
    defaults to a generator with a fixed seed: the structure does not depend on the draw (with
    probability one), and the fixed seed keeps the numerical coefficients reproducible.
    ``tol``: a column is independent when it adds more than ``tol`` × its own norm to the span of
    the previous ones.
    """
    n = check_robot(robot)
    key = None
    if rng is None:  # the default draw is deterministic: cache by kinematics and layout
        key = (_kinematic_key(robot), layout, int(n_samples), float(tol))
        cached = _STRUCTURE_CACHE.get(key)
        if cached is not None:
            return cached
    rng = rng if rng is not None else np.random.default_rng(_STRUCTURAL_SEED)
    lo, hi = robot.position_limits
    lo = np.maximum(np.where(np.isfinite(lo), lo, -np.pi), -np.pi)
    hi = np.minimum(np.where(np.isfinite(hi), hi, np.pi), np.pi)
    Q = rng.uniform(lo, hi, size=(n_samples, n))
    V = rng.standard_normal((n_samples, n))
    A = rng.standard_normal((n_samples, n))
    W = build_regressor(robot, layout, Q, V, A).reshape(n_samples * n, layout.n_columns)
    P = W.shape[1]
    names, units = layout.names(), layout.units()
    norms = np.linalg.norm(W, axis=0)
    scale = norms.max()
    if scale == 0.0:
        raise IdentificationError("the regressor is identically zero: no parameter affects the torques")

    # rank by QR with column pivoting
    _, Rp, _ = sla.qr(W, mode="economic", pivoting=True)
    dp = np.abs(np.diag(Rp))
    pivoted_rank = int(np.sum(dp > tol * dp[0]))

    # natural-order selection: column j is independent if it adds to the span of the earlier ones
    _, R = sla.qr(W, mode="economic")
    diag = np.abs(np.diag(R))
    independent = np.flatnonzero((norms > tol * scale) & (diag > tol * np.maximum(norms, 1e-300)))
    rank = int(independent.size)
    if rank != pivoted_rank:
        raise IdentificationError(
            f"base structure: the natural-order selection found {rank} independent columns, QR with "
            f"column pivoting a rank of {pivoted_rank}; the tolerance {tol} does not separate them"
        )
    dependent = np.setdiff1d(np.arange(P), independent)
    # second QR on [W_b, W_d]: W_d = W_b R1⁻¹ R2
    Wb, Wd = W[:, independent], W[:, dependent]
    Qb, R1 = np.linalg.qr(Wb)
    R2 = Qb.T @ Wd
    K = np.zeros((rank, P))
    K[np.arange(rank), independent] = 1.0
    if dependent.size:
        Kd = sla.solve_triangular(R1, R2)
        # exact zeros for coefficients at round-off level (relative to the column's scale)
        Kd[np.abs(Kd) < 1e-10] = 0.0
        K[:, dependent] = Kd
        fit = np.linalg.norm(Wd - Wb @ Kd) / max(np.linalg.norm(Wd), 1e-300)
        if fit > 1e-7:
            raise IdentificationError(f"base structure: dependent columns not reproduced (relative error {fit:.2e})")
    base_names = []
    for i, col in enumerate(independent):
        terms = [names[col]]
        for d in dependent:
            c = K[i, d]
            if c == 0.0:
                continue
            if abs(c - 1.0) < 1e-9:
                terms.append(f"+ {names[d]}")
            elif abs(c + 1.0) < 1e-9:
                terms.append(f"- {names[d]}")
            elif c > 0:
                terms.append(f"+ {_format_coefficient(c)}*{names[d]}")
            else:
                terms.append(f"- {_format_coefficient(-c)}*{names[d]}")
        base_names.append(" ".join(terms))
    unidentifiable = [names[d] for d in dependent if not np.any(K[:, d])]
    structure = BaseStructure(
        layout=layout,
        names_standard=names,
        units_standard=units,
        rank=rank,
        independent=independent,
        dependent=dependent,
        K=K,
        names=base_names,
        units=[units[c] for c in independent],
        unidentifiable=unidentifiable,
        pivoted_rank=pivoted_rank,
    )
    for arr in (independent, dependent, K):
        arr.flags.writeable = False  # shared through the cache
    if key is not None:
        if len(_STRUCTURE_CACHE) >= _STRUCTURE_CACHE_SIZE:
            _STRUCTURE_CACHE.pop(next(iter(_STRUCTURE_CACHE)))
        _STRUCTURE_CACHE[key] = structure
    return structure
