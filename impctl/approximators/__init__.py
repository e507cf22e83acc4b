"""Function approximators shared by controllers and learners (no robot or simulator imports)."""

from __future__ import annotations

from .rbf import GaussianRBF, GLMatrixRBF, gl_dot, gl_scale

__all__ = ["GLMatrixRBF", "GaussianRBF", "gl_dot", "gl_scale"]
