"""The scenario schema, declared once (pydantic v2): sections, documents, errors, JSON Schema.

- :mod:`.types`: the strict section base class, value types with their error messages;
- :mod:`.sections`: robot, plant, environment, reference, controller, learner, simulation,
  task, outputs — the only place keys, defaults and limits are written;
- :mod:`.identification`: the ``identification:`` section;
- :mod:`.gym_env`: the ``gym_env:`` section (the Gymnasium environment's action, bounds, reward);
- :mod:`.document`: :class:`Scenario` (run) and :class:`IdentificationScenario`;
- :mod:`.errors`: pydantic errors → one ScenarioError (file, key path, found, accepted);
- :mod:`.export`: the JSON Schema (``impctl schema``).

Declaration only: reading YAML is :mod:`impctl.loading`, building objects :mod:`impctl.build`.
"""

from .document import IdentificationScenario, Scenario
from .errors import validate_document
from .export import json_schema

__all__ = ["IdentificationScenario", "Scenario", "json_schema", "validate_document"]
