"""The learner interface: updated between trials of an iterative-learning run.

A learner sees what the controller is granted (never the plant): the context below, the
controller object it tunes, and each finished trial's recorded :class:`Trajectory`. It must
learn from what a real robot would measure: ``q_measured`` / ``v_measured`` (the joint
sensors' output), ``wrench_measured``, the applied torque and the controller's own logged
``info`` — never ``wrench_true`` or other ground-truth logs, which are for evaluation.

Life cycle per run: ``prepare(controller, 1)`` → trial 1 → ``update(1, traj)`` →
``prepare(controller, 2)`` → … A diverged trial is passed to ``update`` like any other
(``traj.status == "diverged"``, data kept up to the divergence); the learner decides
what to do with it (Roveda: shrink the gains). ``update`` returns the trial's metrics
(numbers or lists, JSON-serialisable); the key ``"stop"`` (bool) with ``"stop_reason"``
(str) asks the runner to end the run after this trial (a method's own exit strategy).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..model import RobotModel


@dataclass(frozen=True)
class LearnerContext:
    """model: the granted model or None; control_dt_s (s); n_steps per trial; nq, nv; the
    reference; tool_frame; duration_s; rng: a generator seeded from the scenario for the
    learner's own random draws (initial weights, exploration)."""

    model: RobotModel | None
    control_dt_s: float
    n_steps: int
    nq: int
    nv: int
    reference: object
    tool_frame: str
    duration_s: float
    rng: np.random.Generator


class Learner(ABC):
    """Base class of iterative learners; subclasses register with ``@register("learner", name)``.

    ``requires``: the protocols (or classes) its controller must satisfy, e.g.
    :class:`~impctl.controllers.base.AcceptsFeedforward`; ``needs_logged``: the roles
    (:mod:`impctl.logged`) the controller must log. Both are checked when the scenario is
    built or validated, before anything runs.
    """

    requires: ClassVar[tuple[type, ...]] = ()
    registered_name: ClassVar[str]  # set by impctl.registry.register
    needs_logged: ClassVar[tuple[str, ...]] = ()

    metric_names: tuple[str, ...] | None = None
    """Names of the per-trial metrics :meth:`update` may return (a ``learner.stop.metric`` is
    checked against them and the runner's standard metrics at validation); None: not declared,
    the name is then checked after the first trial."""

    def __init__(self, context: LearnerContext):
        self.context = context

    @classmethod
    def check_params(cls, context: LearnerContext, **params: Any) -> None:
        """Check ``params`` without learning (``impctl validate``); the default builds and drops."""
        cls(context, **params)

    @abstractmethod
    def prepare(self, controller, k: int) -> None:
        """Configure ``controller`` for trial ``k`` (1-based) from what was learned so far."""

    @abstractmethod
    def update(self, k: int, trajectory) -> dict:
        """Learn from finished trial ``k``; return its metrics (see module docstring)."""

    def result(self) -> dict:
        """The learned result (e.g. the best trial's parameters) for summary.json."""
        return {}
