"""impctl — Pinocchio-backed model-based robot control toolkit."""

__version__ = "0.1.0"
