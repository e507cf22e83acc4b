"""Registration tables: ``@register("controller", "cartesian_impedance")``.

Scenario files name controllers and learners by these names; a paper's method lands as a
new module under ``impctl/controllers/`` or ``impctl/learning/`` that registers itself —
:func:`load_plugins` imports every module of those packages, so no table is edited by hand.
"""

from __future__ import annotations

import importlib
import pkgutil

from .exceptions import ImpctlError

KINDS = ("controller", "learner")
_TABLES: dict[str, dict[str, type]] = {kind: {} for kind in KINDS}
_PLUGIN_PACKAGES = ("impctl.controllers", "impctl.learning")
_loaded = False


def register(kind: str, name: str):
    """Class decorator adding the class to table ``kind`` under ``name``."""
    if kind not in _TABLES:
        raise ImpctlError(f"unknown registry kind {kind!r}; accepted: {', '.join(KINDS)}")

    def deco(cls):
        existing = _TABLES[kind].get(name)
        if existing is not None and existing is not cls:
            raise ImpctlError(
                f"{kind} {name!r} is registered twice: {existing.__qualname__} and {cls.__qualname__}"
            )
        _TABLES[kind][name] = cls
        cls.registered_name = name
        return cls

    return deco


def load_plugins() -> None:
    """Import every module of the controller and learner packages (idempotent)."""
    global _loaded
    if _loaded:
        return
    for package_name in _PLUGIN_PACKAGES:
        package = importlib.import_module(package_name)
        for info in pkgutil.iter_modules(package.__path__):
            if not info.name.startswith("_"):
                importlib.import_module(f"{package_name}.{info.name}")
    _loaded = True


def names(kind: str) -> list[str]:
    load_plugins()
    return sorted(_TABLES[kind])


def lookup(kind: str, name: str) -> type:
    load_plugins()
    table = _TABLES[kind]
    if name not in table:
        raise KeyError(name)
    return table[name]
