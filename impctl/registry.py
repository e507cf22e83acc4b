"""Registration tables: ``@register("controller", "cartesian_impedance")``.

Scenario files name controllers, learners and references by these names. A built-in method
lands as a new module under ``impctl/controllers/`` or ``impctl/learning/`` that registers
itself (:func:`load_plugins` imports every module of those packages). A third-party package
registers its components through ``importlib.metadata`` entry points, one group per kind::

    [project.entry-points."impctl.controllers"]
    my_controller = "my_package.controllers:MyController"

    [project.entry-points."impctl.learners"]
    my_learner = "my_package.learners:MyLearner"

    [project.entry-points."impctl.references"]
    my_reference = "my_package.references:MyReference"

The entry point's name is the name scenarios use; its object is the class (a controller or
learner subclass, a :class:`~impctl.references.Reference` subclass for references). No table
is edited by hand.
"""

from __future__ import annotations

import importlib
import pkgutil
from importlib.metadata import entry_points
from typing import Any

from .exceptions import ImpctlError

KINDS = ("controller", "learner", "reference")
ENTRY_POINT_GROUPS = {
    "controller": "impctl.controllers",
    "learner": "impctl.learners",
    "reference": "impctl.references",
}
"""Entry-point group of each kind (third-party components)."""
_TABLES: dict[str, dict[str, type]] = {kind: {} for kind in KINDS}
_PLUGIN_PACKAGES = ("impctl.controllers", "impctl.learning")
_FROM_ENTRY_POINTS: set[tuple[str, str]] = set()
_loaded = False


def register(kind: str, name: str) -> Any:
    """Class decorator adding the class to table ``kind`` under ``name``."""
    if kind not in _TABLES:
        raise ImpctlError(f"unknown registry kind {kind!r}; accepted: {', '.join(KINDS)}")

    def deco(cls: type) -> type:
        existing = _TABLES[kind].get(name)
        if existing is not None and existing is not cls:
            raise ImpctlError(
                f"{kind} {name!r} is registered twice: {existing.__qualname__} and {cls.__qualname__}"
            )
        _TABLES[kind][name] = cls
        if kind != "reference":
            cls.registered_name = name  # type: ignore[attr-defined]
        return cls

    return deco


def _load_entry_points() -> None:
    for kind, group in ENTRY_POINT_GROUPS.items():
        for ep in entry_points(group=group):
            try:
                obj = ep.load()
            except Exception as exc:  # a broken third-party package: say which, do not hide it
                raise ImpctlError(
                    f"entry point {ep.name!r} of group {group!r} ({ep.value}) failed to load: "
                    f"{type(exc).__name__}: {exc}"
                ) from exc
            if not isinstance(obj, type):
                raise ImpctlError(
                    f"entry point {ep.name!r} of group {group!r} ({ep.value}) must name a class, got "
                    f"{type(obj).__name__}"
                )
            register(kind, ep.name)(obj)
            _FROM_ENTRY_POINTS.add((kind, ep.name))


def load_plugins() -> None:
    """Import the built-in controller and learner modules and load the entry points (idempotent)."""
    global _loaded
    if _loaded:
        return
    from .references import REFERENCE_KINDS

    for name, cls in REFERENCE_KINDS.items():
        register("reference", name)(cls)
    for package_name in _PLUGIN_PACKAGES:
        package = importlib.import_module(package_name)
        for info in pkgutil.iter_modules(package.__path__):
            if not info.name.startswith("_"):
                importlib.import_module(f"{package_name}.{info.name}")
    _loaded = True  # before the entry points: a plugin module may import impctl.registry
    _load_entry_points()


def reload_plugins() -> None:
    """Forget the entry-point components and load the entry points again (after installing or
    removing a package in a running interpreter; tests)."""
    global _loaded
    for kind, name in _FROM_ENTRY_POINTS:
        _TABLES[kind].pop(name, None)
    _FROM_ENTRY_POINTS.clear()
    _loaded = False
    load_plugins()


def names(kind: str) -> list[str]:
    load_plugins()
    return sorted(_TABLES[kind])


def lookup(kind: str, name: str) -> Any:
    load_plugins()
    table = _TABLES[kind]
    if name not in table:
        raise KeyError(name)
    return table[name]
