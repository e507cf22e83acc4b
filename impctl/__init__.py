"""impctl — Pinocchio-backed model-based robot control toolkit.

Public API (``import impctl`` never imports meshcat; the viewer lives in ``impctl.viz``)::

    from impctl import load_robot, RobotDynamics, load_scenario, run_scenario
"""

from ._version import __version__
from .build import build
from .dynamics import RobotDynamics
from .exceptions import (
    IdentificationError,
    ImpctlError,
    InvalidGains,
    LogFormatError,
    ModelError,
    ScenarioError,
    SimulationDiverged,
)
from .experiment import RunResult, run_scenario
from .loading import load_scenario
from .model import Payload, RobotModel, available_robots, load_robot
from .schema import Scenario
from .sim.plant import Plant
from .sim.simulator import Simulator
from .trajectory import Trajectory, load_trajectories, save_trajectories

__all__ = [
    "__version__",
    "IdentificationError",
    "ImpctlError",
    "InvalidGains",
    "LogFormatError",
    "ModelError",
    "Payload",
    "Plant",
    "RobotDynamics",
    "RobotModel",
    "RunResult",
    "Scenario",
    "ScenarioError",
    "SimulationDiverged",
    "Simulator",
    "Trajectory",
    "available_robots",
    "build",
    "load_robot",
    "load_scenario",
    "load_trajectories",
    "run_scenario",
    "save_trajectories",
]
