"""Parameters of registered components (controllers, learners, references) checked by keys.

A component's accepted parameters are its constructor's keywords (after ``context`` for
controllers and learners), so a new method needs no edit in the schema: the registered class
IS its parameter declaration. Values are checked by the component itself when it is built
(:func:`impctl.build.check`), where the robot's sizes are known.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from .. import registry
from ..references import SumOfCosinesReference
from .types import fail


@dataclass(frozen=True)
class Keyword:
    name: str
    required: bool
    default: Any
    annotation: str


def keywords(factory: Callable[..., Any], skip: int) -> list[Keyword]:
    """Keyword parameters of ``factory`` after its first ``skip`` positional ones (self, context)."""
    target = factory.__init__ if inspect.isclass(factory) else factory  # type: ignore[misc]
    params = list(inspect.signature(target).parameters.values())[skip:]
    out = []
    for p in params:
        if p.kind not in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY):
            continue
        annotation = p.annotation if isinstance(p.annotation, str) else getattr(p.annotation, "__name__", "")
        if annotation is inspect.Parameter.empty:
            annotation = ""
        out.append(Keyword(p.name, p.default is inspect.Parameter.empty, p.default, str(annotation)))
    return out


def component_keywords(kind: str, name: str) -> list[Keyword]:
    """Accepted ``params`` of a registered controller or learner."""
    return keywords(registry.lookup(kind, name), skip=2)


def check_component_params(kind: str, name: str, params: Mapping[str, Any]) -> None:
    """Unknown or missing keys of ``params`` for the registered ``kind`` ``name`` (errors below ``params``)."""
    accepted = component_keywords(kind, name)
    names = [k.name for k in accepted]
    unknown = sorted(set(params) - set(names))
    if unknown:
        raise fail(f"unknown parameter of {name!r}; accepted: {', '.join(names)}", subpath=("params", unknown[0]))
    for k in accepted:
        if k.required and k.name not in params:
            raise fail(f"required parameter of {name!r} is missing", subpath=("params", k.name))


REFERENCE_EXTRA_KEYS = ("offset",)
"""Keys every reference accepts beside its class's keywords: ``offset`` (goal = start + offset)."""


def reference_factory(kind: str, params: Mapping[str, Any]) -> Callable[..., Any]:
    if kind == "sum_of_cosines" and "table" in params:
        return SumOfCosinesReference.roveda
    return registry.lookup("reference", kind)


def reference_keywords(kind: str, params: Mapping[str, Any] = {}) -> list[Keyword]:  # noqa: B006
    factory = reference_factory(kind, params)
    return keywords(factory, skip=1 if inspect.isclass(factory) else 0)
