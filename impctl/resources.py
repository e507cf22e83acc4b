"""One resolver for the data shipped with impctl: ``robot_models/`` and ``scenarios/``.

In a source checkout (or an editable install) they are the top-level folders of the
repository; in a wheel they are installed as ``impctl/_data/<name>`` (see
``[tool.hatch.build.targets.wheel.force-include]`` in pyproject.toml). Every lookup of
bundled data goes through :func:`data_dir` so both layouts behave the same.
"""

from __future__ import annotations

import sys
from pathlib import Path

from .exceptions import ImpctlError

_PACKAGE_DIR = Path(__file__).resolve().parent
_KINDS = ("robot_models", "scenarios")


def data_dir(kind: str) -> Path:
    """Directory of bundled ``robot_models`` or ``scenarios``, installed or not."""
    if kind not in _KINDS:
        raise ImpctlError(f"unknown data kind {kind!r}; accepted: {', '.join(_KINDS)}")
    for candidate in (_PACKAGE_DIR / "_data" / kind, _PACKAGE_DIR.parent / kind):
        if candidate.is_dir():
            return candidate
    raise ImpctlError(
        f"bundled {kind}/ not found next to the impctl package ({_PACKAGE_DIR}); reinstall impctl"
    )


def bundled_scenarios() -> dict[str, Path]:
    """Name (file stem) -> path of every bundled scenario YAML."""
    return {p.stem: p for p in sorted(data_dir("scenarios").glob("*.yaml"))}


def bundled_robot_models() -> dict[str, Path]:
    """Name -> URDF path of every robot in ``robot_models/<name>/<name>.urdf``."""
    out = {}
    for d in sorted(data_dir("robot_models").iterdir()):
        urdf = d / f"{d.name}.urdf"
        if urdf.is_file():
            out[d.name] = urdf
    return out


def example_robot_data_share() -> Path:
    """The ``share`` directory of the installed example-robot-data (cmeel layout).

    example-robot-data >= 6 ships no Python loader: its URDFs live under
    ``site-packages/cmeel.prefix/share/example-robot-data/robots``; passing this
    directory as a package dir makes ``package://`` mesh URIs resolve.
    """
    for entry in sys.path:
        share = Path(entry) / "cmeel.prefix" / "share"
        if (share / "example-robot-data" / "robots").is_dir():
            return share
    raise ImpctlError(
        "example-robot-data is not installed (no cmeel.prefix/share/example-robot-data on sys.path); "
        "install it with: pip install example-robot-data"
    )
