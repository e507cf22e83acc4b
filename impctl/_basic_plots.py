"""Minimal plots used only until :mod:`impctl.viz.plots` is available."""

from __future__ import annotations

from pathlib import Path


def write_basic_plots(out_dir: Path, summary: dict, trajectories: dict) -> list[Path]:
    return []
