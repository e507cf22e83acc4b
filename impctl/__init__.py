"""impctl — Pinocchio-backed model-based robot control toolkit.

Public API (``import impctl`` never imports meshcat; the viewer lives in ``impctl.viz``)::

    from impctl import load_robot, RobotDynamics, load_scenario, run_scenario

The names below are resolved on first use (PEP 562 module ``__getattr__``): ``import impctl``
costs only the exception hierarchy, so ``impctl --help`` and ``impctl list`` do not pay for
Pinocchio, SciPy or matplotlib. ``from impctl import X`` and ``impctl.X`` behave as eager imports.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from ._version import __version__
from .exceptions import (
    IdentificationError,
    ImpctlError,
    InvalidGains,
    LogFormatError,
    ModelError,
    ScenarioError,
    SimulationDiverged,
)

# public name -> module that defines it (relative to this package)
_LAZY = {
    "build": ".build",
    "RobotDynamics": ".dynamics",
    "RunResult": ".experiment",
    "run_scenario": ".experiment",
    "load_scenario": ".loading",
    "Payload": ".model",
    "RobotModel": ".model",
    "available_robots": ".model",
    "load_robot": ".model",
    "Scenario": ".schema",
    "Plant": ".sim.plant",
    "Simulator": ".sim.simulator",
    "Trajectory": ".trajectory",
    "load_trajectories": ".trajectory",
    "save_trajectories": ".trajectory",
}

if TYPE_CHECKING:  # static checkers see the eager imports
    from .build import build
    from .dynamics import RobotDynamics
    from .experiment import RunResult, run_scenario
    from .loading import load_scenario
    from .model import Payload, RobotModel, available_robots, load_robot
    from .schema import Scenario
    from .sim.plant import Plant
    from .sim.simulator import Simulator
    from .trajectory import Trajectory, load_trajectories, save_trajectories


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'impctl' has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value  # resolved once
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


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
