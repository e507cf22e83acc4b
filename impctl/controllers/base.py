"""The controller interface.

A controller is built from its parameters and a :class:`ControllerContext` that holds only
what the scenario GRANTS it: a nominal, perturbed or identified model (or none), a
friction estimate (or none), the control period, the tool frame and the reference.
It never holds the plant or the simulator (robosuite's controllers read the simulator
state directly; impctl's get the measurements passed in).

Per control step the simulator calls :meth:`Controller.step` with the time, the MEASURED
joint state and the MEASURED wrench (world axes, the environment's action on the robot
at the tool frame, [f N; μ N·m]) and the reference setpoint; it returns a :class:`Command`:
joint torques (N·m) and a dict of quantities to log (same keys and shapes every step).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple, Protocol, runtime_checkable

import numpy as np

from ..actuators import ActuatorMeasurement, ActuatorParameters
from ..exceptions import InvalidGains
from ..kinematics import KinematicsOnlyModel
from ..logged import Logged
from ..model import RobotModel
from ..references import Reference


class Command(NamedTuple):
    tau: np.ndarray
    info: dict


@dataclass(frozen=True)
class ControllerContext:
    """What a controller may know.

    model: the granted model (never the plant's own object), or None for model-free methods.
    friction: a friction estimate with ``torque(v)`` (N·m), or None.
    control_dt_s: control period (s). tool_frame: end-effector frame name.
    reference: the task's reference (``impctl.references.Reference``), sampled by the simulator.
    duration_s: trial length (s). n_steps: control steps per trial.
    nq, nv: sizes (known even when no model is granted). q0: the initial configuration (rad).
    kinematics: the robot's kinematics, granted to every controller, also model-free ones
    (link lengths and joint axes are known to any controller that computes a tool pose): a
    :class:`~impctl.kinematics.KinematicsOnlyModel`, which refuses inertias and dynamics (a
    RobotModel given here is wrapped into one).
    rng: a generator seeded from the scenario for the controller's own random draws
    (network initialisation, exploration).
    actuators: the datasheet values of the elastic transmissions and motors
    (:class:`~impctl.actuators.ActuatorParameters`) when the plant has them, else None.
    """

    model: RobotModel | None
    friction: Any | None
    control_dt_s: float
    tool_frame: str
    reference: Reference
    duration_s: float
    n_steps: int
    nq: int
    nv: int
    q0: np.ndarray
    kinematics: KinematicsOnlyModel | None = None
    rng: np.random.Generator | None = None
    actuators: ActuatorParameters | None = None

    def granted_model(self) -> RobotModel:
        """The granted model; InvalidGains when none was granted (``controller.model: none``)."""
        if self.model is None:
            raise InvalidGains("this controller needs a granted model (controller.model: nominal, perturbed or "
                               "identified:PATH); it was granted none")
        return self.model

    def __post_init__(self) -> None:
        if isinstance(self.kinematics, RobotModel):
            # grants by construction: the kinematics never carry the inertias
            object.__setattr__(self, "kinematics", KinematicsOnlyModel(self.kinematics))


class Controller(ABC):
    """Base class. Subclasses set ``reference_space`` ("joint" or "cartesian"), ``requires_model``
    and ``logged``: every key of the ``info`` dict (and of :meth:`constant_info`) declared once
    with its shape, unit and role (:class:`~impctl.logged.Logged`); the metrics, plots, viewer and
    learners read quantities by their role, never by a controller's key names."""

    reference_space: ClassVar[str] = "joint"
    requires_model: ClassVar[bool] = True
    logged: ClassVar[tuple[Logged, ...]] = ()
    registered_name: ClassVar[str]  # set by impctl.registry.register
    #: what ``Command.tau`` holds: joint/rotor torques (N·m) or motor voltages (V, ``"voltage"``)
    command_kind: str = "torque"

    def __init__(self, context: ControllerContext):
        self.context = context

    @classmethod
    def check_params(cls, context: ControllerContext, **params: Any) -> None:
        """Check ``params`` for ``context`` without running the controller (``impctl validate``).

        The default builds the controller and drops it; a controller whose constructor is
        expensive (learning from demonstrations) overrides this with its cheap checks.
        """
        cls(context, **params)

    def reset(self) -> None:
        """Called before every trial (internal filters, integrators, counters)."""

    @abstractmethod
    def step(self, t: float, q: np.ndarray, v: np.ndarray, setpoint, wrench: np.ndarray) -> Command:
        """Torques for measured (q rad, v rad/s), setpoint (position, velocity, acceleration), wrench.

        The arrays are the caller's, lent for this call: read them, never write into them, and copy
        one to keep it past the call (``Simulator.run`` passes the sensors' own buffers without
        copying them, and the F/T sensor's buffer is rewritten in place at the next sample).
        """

    def observe_actuators(self, measurement: ActuatorMeasurement) -> None:
        """Motor-side measurements (flexible-joint plants only), passed before each :meth:`step`.

        Controllers designed for rigid joints ignore them.
        """

    def compiled_form(self) -> dict | None:
        """This controller's law as the simulator's compiled kernel can run it (:mod:`impctl.sim.kernel`),
        or None (the default: the simulator calls :meth:`step` from Python).

        A controller that returns a form guarantees that the kernel's law equals its :meth:`step` to
        1e-12; it is read after :meth:`reset`, once per trial.
        """
        return None

    def constant_info(self) -> dict:
        """Logged quantities that stay constant over a trial (e.g. fixed stiffness matrices).

        Read once after :meth:`reset` and recorded like ``info`` (one row per sample), without
        a per-step copy in the hot loop.
        """
        return {}

    def trial_parameters(self) -> dict:
        """Parameters a learner may read between trials (logged in summary.json)."""
        return {}


# --- contracts between controllers and learners ---------------------------------------------------
# A learner names the protocols its controller must satisfy (``Learner.requires``); the scenario
# builder checks them before anything runs, and the learner calls the hooks without hasattr.


@runtime_checkable
class AcceptsFeedforward(Protocol):
    """A controller that adds a learned joint-torque feed-forward profile (the ILC learners)."""

    def set_feedforward(self, tau_ff: np.ndarray | None) -> None:
        """τ_ff for the next trial, shape (n_steps, nv) N·m on the control grid; None removes it."""
        ...


@runtime_checkable
class AcceptsFriction(Protocol):
    """A controller that compensates a friction model given between trials (Roveda's friction learners)."""

    def set_friction(self, friction: Any) -> None:
        """The friction model to compensate from the next trial on (``torque(v)`` N·m), or None."""
        ...


@runtime_checkable
class TracksForce(Protocol):
    """A controller whose force-tracking gains a learner tunes (Roveda's force-tracking learner)."""

    def set_force_tracking_gains(self, force_gain: float, additional_damping_ratio: float) -> None:
        """G_p (dimensionless) and ξ (dimensionless) for the next trial."""
        ...

    def target_force_n(self) -> float:
        """The force set-point f^d (N) the controller tracks."""
        ...


@runtime_checkable
class VariableImpedance(Protocol):
    """A controller whose impedance may change at every control step (the Gymnasium environment,
    :mod:`impctl.envs`, robosuite's ``variable`` / ``variable_kp`` modes).

    The impedance is diagonal over the controller's axes: one stiffness and one damping ratio per
    axis; the damping follows from the ratio and the controller's target inertia
    (:func:`impctl.controllers.gains.damping_from_ratio`).
    """

    def impedance_axes(self) -> tuple[str, ...]:
        """Names of the axes the stiffness and damping ratio act on (e.g. ``("x", "y", "z")``)."""
        ...

    def impedance(self) -> tuple[np.ndarray, np.ndarray]:
        """The impedance in force: (stiffness (m,) N/m, N·m/rad; damping ratio (m,), dimensionless)."""
        ...

    def set_impedance(self, stiffness: np.ndarray, damping_ratio: np.ndarray) -> None:
        """Stiffness (m,) (>= 0) and damping ratio (m,) (>= 0) from the next step on."""
        ...


@runtime_checkable
class ReportsTrialParameters(Protocol):
    """A controller whose per-trial parameters are recorded (summary.json ``controller``)."""

    def trial_parameters(self) -> dict:
        """JSON-serialisable parameters of the trial just run."""
        ...
