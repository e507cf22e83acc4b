"""Visualization of recorded trajectories: a meshcat browser viewer and matplotlib plots.

Importing this package imports neither meshcat nor matplotlib: the names below are loaded
on first use (``impctl.viz.write_viewer_html`` imports :mod:`impctl.viz.viewer`, which
imports meshcat inside its functions). :mod:`impctl.viz.shapes` is pure numpy.
"""

from __future__ import annotations

import importlib

__all__ = ["write_viewer_html", "serve_viewer", "build_scene", "scene_html", "write_plots"]

_LAZY = {
    "write_viewer_html": "viewer",
    "serve_viewer": "viewer",
    "build_scene": "viewer",
    "scene_html": "viewer",
    "write_plots": "plots",
}


def __getattr__(name: str):
    if name in _LAZY:
        module = importlib.import_module(f".{_LAZY[name]}", __name__)
        return getattr(module, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + __all__)
