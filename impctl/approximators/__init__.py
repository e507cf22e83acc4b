"""Function approximators shared by controllers and learners (no robot or simulator imports)."""

from __future__ import annotations

from .elm import ELM, OSELM, sigmoid
from .mlp import TwoLayerMLP
from .rbf import GaussianRBF, GLMatrixRBF, gl_dot, gl_scale

__all__ = ["ELM", "GLMatrixRBF", "GaussianRBF", "OSELM", "TwoLayerMLP", "gl_dot", "gl_scale", "sigmoid"]
