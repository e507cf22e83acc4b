"""The JSON Schema of scenario files (``impctl schema``), for editors and other tools.

pydantic generates the sections' schema; each registered controller's and learner's
``params`` and each reference kind's keys are added from the components themselves
(``if type == X then params has these properties``), so an editor completes them too.
Value checks that need the robot (joint counts, frames) are not in the schema.
"""

from __future__ import annotations

import json
from typing import Any

from pydantic import TypeAdapter

from .. import registry
from .components import REFERENCE_EXTRA_KEYS, Keyword, component_keywords, reference_keywords
from .document import IdentificationScenario, Scenario

SCHEMA_ID = "https://impctl.invalid/scenario.schema.json"


def _params_schema(accepted: list[Keyword]) -> dict:
    props: dict[str, Any] = {}
    for k in accepted:
        entry: dict[str, Any] = {}
        if k.annotation:
            entry["description"] = f"{k.annotation}" + ("" if k.required else f" (default {k.default!r})")
        props[k.name] = entry
    out: dict[str, Any] = {"type": "object", "properties": props, "additionalProperties": False}
    required = [k.name for k in accepted if k.required]
    if required:
        out["required"] = required
    return out


def _component_rules(kind: str) -> list[dict]:
    rules = []
    for name in registry.names(kind):
        rules.append(
            {
                "if": {"properties": {"type": {"const": name}}, "required": ["type"]},
                "then": {"properties": {"params": _params_schema(component_keywords(kind, name))}},
            }
        )
    return rules


def _reference_rules() -> list[dict]:
    rules = []
    for kind in registry.names("reference"):
        accepted = reference_keywords(kind)
        if kind == "sum_of_cosines":  # the Roveda-table form takes other keys
            names = {k.name for k in accepted} | {k.name for k in reference_keywords(kind, {"table": "III"})}
            accepted = [Keyword(n, False, None, "") for n in sorted(names)]
        props: dict[str, dict] = {k.name: {} for k in accepted}
        props.update({k: {} for k in REFERENCE_EXTRA_KEYS})
        props["kind"] = {"const": kind}
        rules.append(
            {
                "if": {"properties": {"kind": {"const": kind}}, "required": ["kind"]},
                "then": {"properties": props, "additionalProperties": False},
            }
        )
    return rules


def json_schema() -> dict:
    """The JSON Schema (draft 2020-12) of a run scenario or an identification scenario."""
    schema = TypeAdapter(Scenario | IdentificationScenario).json_schema(mode="validation")
    defs = schema["$defs"]
    defs["Controller"]["allOf"] = _component_rules("controller")
    defs["Learner"]["allOf"] = _component_rules("learner")
    ref_schema = defs["Scenario"]["properties"]["reference"]
    ref_schema["allOf"] = _reference_rules()
    ref_schema["properties"] = {"kind": {"enum": registry.names("reference")}}
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": SCHEMA_ID,
        "title": "impctl scenario",
        "description": "A run scenario (impctl run) or an identification scenario (impctl identify).",
        **schema,
    }


def json_schema_text() -> str:
    return json.dumps(json_schema(), indent=2, sort_keys=False) + "\n"
