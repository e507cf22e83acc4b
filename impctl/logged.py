"""What a controller logs, declared once: name, shape, unit and an optional role.

Each controller class lists its logged quantities in ``Controller.logged`` (a tuple of
:class:`Logged`); the run records the declarations in the trajectory's metadata
(``metadata["logged"]``), and the metrics, plots and viewer find a quantity by its ROLE
(``desired_tool_position``, ``stiffness``, ...) through :func:`find`, never by a controller's
key name. A learner that needs a quantity names the role too (see
:mod:`impctl.learning.base`).

Shapes are per sample; a string entry is a size known when the controller is built
(``"nv"`` joints, ``"task"`` task axes, ``"xyz"`` translational task axes).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

# roles: quantities that code outside the controller reads
DESIRED_TOOL_POSITION = "desired_tool_position"
"""(3,) m, world: the controller's own desired tool path when it generates one (Duan's DS)."""
STIFFNESS = "stiffness"
"""(k, k) N/m: the translational stiffness the controller renders (viewer ellipsoid, plots)."""
JOINT_STIFFNESS = "joint_stiffness"
"""(nv, nv) N·m/rad: a joint-space target stiffness (Li & Ge's G_d, eq. (7)); the viewer draws it
at the tool as K = (J K_q⁻¹ Jᵀ)⁻¹ (N/m)."""
DAMPING = "damping"
"""(k, k) N·s/m: the translational damping the controller renders."""
IMPEDANCE_ERROR = "impedance_error"
"""(n,) N·m or N: the target-impedance residual w (Li/Ge eq. (8))."""
TASK_POSITION_ERROR = "task_position_error"
"""(n,) m or rad: desired minus actual task position."""
CONTACT_FORCE = "contact_force"
"""() N: the measured contact force along the controller's force axis."""
IN_CONTACT = "in_contact"
"""() 1/0: whether the controller detects contact."""
FRICTION_ERROR_TORQUE = "friction_error_torque"
"""(nv,) N·m: Roveda's error function E (eqs. (3)-(5)), the friction learners' signal."""
FRICTION_RESIDUAL_TORQUE = "friction_residual_torque"
"""(nv,) N·m: E mapped back through the inertia shaping (the friction residual estimate)."""
GAMMA_EIGENVALUES = "gamma_eigenvalues"
"""(3,) N/(m·s): every eigenvalue of Duan's Γ (eq. (28)), ascending; all < 0: the condition holds."""
GAMMA_MAX_EIG = "gamma_max_eig"
"""() N/(m·s): the largest eigenvalue of Duan's Γ (eq. (28)); < 0: the stability condition holds."""
TRAINING_SIGNAL = "training_signal"
"""(3,) m/s²: the error signal a network is trained on (Jung & Hsia's v, eq. (9))."""
NN_OUTPUT = "nn_output"
"""(3,) m/s²: a network's compensation output (Jung & Hsia's Φ)."""
ENVIRONMENT_STIFFNESS_ESTIMATE = "environment_stiffness_estimate"
"""() N/m: the controller's on-line estimate of the environment stiffness k̂_e."""
SLIDING_VARIABLE = "sliding_variable"
"""(nv,) rad/s: Li/Ge's z̄ (eq. (20)), read by the Li/Ge learner's metrics."""
SWITCHING_TORQUE = "switching_torque"
"""(nv,) N·m: the switching (robust) torque term of a sliding-mode law."""

ROLES = (
    DESIRED_TOOL_POSITION,
    STIFFNESS,
    JOINT_STIFFNESS,
    DAMPING,
    IMPEDANCE_ERROR,
    TASK_POSITION_ERROR,
    CONTACT_FORCE,
    IN_CONTACT,
    FRICTION_ERROR_TORQUE,
    FRICTION_RESIDUAL_TORQUE,
    GAMMA_MAX_EIG,
    GAMMA_EIGENVALUES,
    SLIDING_VARIABLE,
    SWITCHING_TORQUE,
    TRAINING_SIGNAL,
    NN_OUTPUT,
    ENVIRONMENT_STIFFNESS_ESTIMATE,
)


@dataclass(frozen=True)
class Logged:
    """One logged quantity: its ``info`` key, per-sample shape, SI unit, what it is, its role."""

    name: str
    shape: tuple[int | str, ...]
    unit: str
    description: str = ""
    role: str | None = None
    constant: bool = False  # recorded once per trial (``Controller.constant_info``)

    def __post_init__(self) -> None:
        if self.role is not None and self.role not in ROLES:
            raise ValueError(f"Logged {self.name!r}: unknown role {self.role!r}; known: {', '.join(ROLES)}")

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["shape"] = list(self.shape)
        return out


SENSOR_LOGGED = (
    Logged("q_measured", ("nq",), "rad", "the joint position sensor's output (when it adds noise)"),
    Logged("v_measured", ("nv",), "rad/s", "the joint velocity sensor's output (when it adds noise)"),
    Logged("tau_applied", ("nv",), "N·m",
           "torque that reached the joints (after delay and lag; mean over the physics sub-steps), "
           "when the actuator is not ideal"),
)
"""What the simulator itself records in ``info`` beside the controller's quantities."""


def declarations(logged: Iterable[Logged]) -> list[dict[str, Any]]:
    """The declarations as plain data (what ``metadata["logged"]`` holds)."""
    return [entry.to_dict() for entry in logged]


def key_of(metadata: Mapping[str, Any], role: str) -> str | None:
    """The ``info`` key that plays ``role`` according to the recorded declarations, or None."""
    for entry in metadata.get("logged") or ():
        if entry.get("role") == role:
            return str(entry["name"])
    return None


def find(traj: Any, role: str) -> np.ndarray | None:
    """The logged array (N, ...) playing ``role`` in a trajectory, or None when not logged."""
    key = key_of(getattr(traj, "metadata", None) or {}, role)
    if key is None or key not in traj.info:
        return None
    return np.asarray(traj.info[key])


def unit_of(metadata: Mapping[str, Any], role: str) -> str | None:
    for entry in metadata.get("logged") or ():
        if entry.get("role") == role:
            return str(entry["unit"])
    return None
