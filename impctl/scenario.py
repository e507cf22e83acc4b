"""The scenario API in one import (kept for existing code and scripts).

The pieces live in separate modules, each with one job:

- :mod:`impctl.schema` — the declaration: sections, :class:`Scenario` (a frozen, serialisable
  value), :class:`IdentificationScenario`, error messages, the JSON Schema;
- :mod:`impctl.loading` — YAML 1.2 files (limits, duplicate keys) and ``--set`` overrides →
  validated scenario values;
- :mod:`impctl.build` — :func:`build` (scenario → robot, plant, simulator, controller, learner)
  and :func:`check` (the checks that need the robot, for ``impctl validate``).
"""

from .build import Experiment, build, check, make_stop_rule
from .loading import (
    apply_override,
    is_identification_scenario,
    load_document,
    load_identification_scenario,
    load_scenario,
    resolve_scenario_path,
)
from .schema import IdentificationScenario, Scenario

__all__ = [
    "Experiment",
    "IdentificationScenario",
    "Scenario",
    "apply_override",
    "build",
    "check",
    "is_identification_scenario",
    "load_document",
    "load_identification_scenario",
    "load_scenario",
    "make_stop_rule",
    "resolve_scenario_path",
]
