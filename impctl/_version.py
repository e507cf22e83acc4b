"""The installed distribution's version (``importlib.metadata``), one source for every module."""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("impctl")
except PackageNotFoundError:  # a source tree that was never installed
    __version__ = "0+unknown"
