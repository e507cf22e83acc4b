"""A third-party impctl component package, as an external project would write it.

Registered through entry points (``impctl_example_plugin-0.1.dist-info/entry_points.txt``, what
pip writes for ``[project.entry-points."impctl.controllers"]`` in a pyproject.toml); the test
``tests/test_plugins.py`` puts this directory on ``sys.path`` instead of installing it.
"""

from __future__ import annotations

from impctl.controllers.base import Command, Controller, ControllerContext
from impctl.logged import TASK_POSITION_ERROR, Logged
from impctl.references import ConstantReference


class JointSpring(Controller):
    """τ = k (q_d − q) − d q̇, no model (a joint spring-damper around the reference)."""

    reference_space = "joint"
    requires_model = False
    logged = (Logged("spring_error", ("nv",), "rad", "q_d − q", role=TASK_POSITION_ERROR),)

    def __init__(self, context: ControllerContext, stiffness_nmprad: float, damping_nmsprad: float = 1.0):
        super().__init__(context)
        if not stiffness_nmprad > 0:
            raise ValueError(f"stiffness_nmprad must be > 0, got {stiffness_nmprad}")
        self.k, self.d = float(stiffness_nmprad), float(damping_nmsprad)

    def step(self, t, q, v, setpoint, wrench):
        e = setpoint[0] - q
        return Command(self.k * e - self.d * v, {"spring_error": e})


class HoldStart(ConstantReference):
    """A constant joint reference at ``position`` (a third-party reference kind)."""
