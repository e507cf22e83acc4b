"""pydantic's validation errors → one :class:`~impctl.exceptions.ScenarioError`.

The error names the file, the key path as written in the scenario (``environment.pulses[0].t_off_s``;
pydantic's union tags are dropped), what was found and what is accepted. The schema's own
errors (:func:`impctl.schema.types.fail`) carry a finished message; pydantic's built-in ones
are reworded here.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from pydantic import ValidationError

from ..exceptions import ScenarioError
from .types import describe

MAX_MESSAGE_CHARS = 800
"""An error message is cut to this length (a pathological value cannot flood the terminal)."""


def bounded(message: str, limit: int = MAX_MESSAGE_CHARS) -> str:
    return message if len(message) <= limit else message[: limit - 40] + f" ... ({len(message)} characters, cut)"


def key_path(loc: tuple, raw: Any) -> list[str | int]:
    """The error location as keys of the raw input (pydantic's discriminator tags dropped)."""
    parts: list[str | int] = []
    node = raw
    for i, item in enumerate(loc):
        last = i == len(loc) - 1
        if isinstance(item, int) and isinstance(node, (list, tuple)) and 0 <= item < len(node):
            parts.append(item)
            node = node[item]
        elif isinstance(item, str) and isinstance(node, Mapping) and item in node:
            parts.append(item)
            node = node[item]
        elif isinstance(node, Mapping) and node.get("kind") == item:
            continue  # the discriminated union's tag
        elif last or isinstance(node, Mapping):
            parts.append(item)  # a missing key
            node = None
    return parts


def format_path(parts: list[str | int] | tuple[str | int, ...]) -> str:
    out = ""
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


def _number_text(x: Any) -> str:
    return f"{x:g}" if isinstance(x, float) else str(x)


def message(error: Any) -> tuple[str, tuple]:
    """(message, extra key path below the error's location) of one pydantic error."""
    kind = error["type"]
    ctx = error.get("ctx") or {}
    value = error.get("input")
    if kind == "impctl":
        return ctx["message"], tuple(ctx.get("subpath", ()))
    if kind == "missing":
        return "required key is missing", ()
    if kind == "greater_than":
        return f"must be > {_number_text(ctx['gt'])}, got {value}", ()
    if kind == "greater_than_equal":
        return f"must be >= {_number_text(ctx['ge'])}, got {value}", ()
    if kind == "less_than":
        return f"must be < {_number_text(ctx['lt'])}, got {value}", ()
    if kind == "less_than_equal":
        return f"must be <= {_number_text(ctx['le'])}, got {value}", ()
    if kind == "finite_number":
        return f"expected a finite number, got {value}", ()
    if kind in ("float_type", "float_parsing"):
        return f"expected a number, got {describe(value)}", ()
    if kind in ("int_type", "int_parsing", "int_from_float"):
        return f"expected an integer, got {describe(value)}", ()
    if kind in ("bool_type", "bool_parsing"):
        return f"expected true or false, got {describe(value)}", ()
    if kind == "string_type":
        return f"expected a string, got {describe(value)}", ()
    if kind in ("tuple_type", "list_type"):
        return f"expected a list, got {describe(value)}", ()
    if kind in ("model_type", "dict_type", "model_attributes_type"):
        return f"expected a mapping, got {describe(value)}", ()
    if kind == "literal_error":
        return f"got {value!r}; accepted: {ctx.get('expected', '')}", ()
    if kind == "union_tag_invalid":
        return f"got {ctx.get('tag')!r}; accepted: {ctx.get('expected_tags', '')}", ("kind",)
    if kind == "union_tag_not_found":
        return "required key is missing", ("kind",)
    if kind == "extra_forbidden":
        return "unknown key", ()
    return f"{error['msg']} (got {describe(value)})", ()


def to_scenario_error(exc: ValidationError, raw: Any, source: str | None) -> ScenarioError:
    """The first of pydantic's errors as one ScenarioError (file, key path, found, accepted)."""
    error = exc.errors(include_url=False)[0]
    text, below = message(error)
    path = format_path([*key_path(tuple(error["loc"]), raw), *below])
    return ScenarioError(bounded(text), file=source, key_path=path or None)


def validate_document(cls: Any, data: Any, source: str | None) -> Any:
    """``cls.model_validate(data)``, errors as :class:`ScenarioError`; records ``source``."""
    try:
        doc = cls.model_validate(data)
    except ValidationError as exc:
        raise to_scenario_error(exc, data, source) from None
    doc._source = source  # provenance: neither serialised nor compared
    return doc
