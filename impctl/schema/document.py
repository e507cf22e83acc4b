"""The two kinds of scenario documents: a run scenario and an identification scenario.

Both are frozen pydantic models built from the sections of :mod:`impctl.schema.sections`: plain
values that round-trip through JSON and YAML (``Scenario.from_dict(s.to_dict()) == s``). They
hold no built objects; :func:`impctl.build.build` makes those.

``source`` (the file a scenario was read from, for error messages) is provenance, not content:
it is not serialised and not compared.
"""

from __future__ import annotations

from typing import Any

from pydantic import PrivateAttr, model_validator

from ..limits import check_run_samples, data_set_samples_problem
from .gym_env import GymEnv
from .identification import Identification
from .sections import Controller, Environment, Free, Learner, Outputs, Plant, Rates, Reference, Robot, Simulation, Task
from .types import FrozenDict, NonNegInt, Section, Str, fail


class _Document(Section):
    NULL_IS_EMPTY = False
    _source: str | None = PrivateAttr(default=None)

    name: Str
    description: Str = ""
    seed: NonNegInt = 0
    robot: Robot
    plant: Plant = Plant()
    outputs: Outputs = Outputs()

    @property
    def source(self) -> str | None:
        """The file this scenario was loaded from (None when built in code)."""
        return self._source

    def with_source(self, source: str | None) -> Any:
        out = self.model_copy()
        out._source = source
        return out

    def to_dict(self) -> dict:
        """Plain JSON-compatible data with every default filled in (what summary.json records)."""
        return self.model_dump(mode="json")

    @classmethod
    def from_dict(cls, data: dict, *, source: str | None = None) -> Any:
        """Validate ``data`` (raises :class:`~impctl.exceptions.ScenarioError` naming ``source``)."""
        from .errors import validate_document

        return validate_document(cls, data, source)

    def __eq__(self, other: object) -> bool:
        return type(self) is type(other) and self.__dict__ == other.__dict__

    def __hash__(self) -> int:
        return hash((type(self), tuple(self.__dict__.items())))


class Scenario(_Document):
    """A run scenario (``impctl run``): robot, plant, environment, reference, controller, learner, task."""

    environment: Environment = Free()
    reference: Reference
    controller: Controller
    learner: Learner | None = None
    simulation: Simulation
    task: Task = Task()
    gym_env: GymEnv = GymEnv()  # impctl.envs only (the Gymnasium environment); impctl run ignores it

    @model_validator(mode="after")
    def _sample_limits(self) -> Scenario:
        # memory and work a run asks for, before anything is allocated (impctl.limits)
        sim = self.simulation
        held = self.learner.trials_held if self.learner is not None else 1
        problem = check_run_samples(sim.duration_s, sim.control_dt_s, sim.physics_dt_s,
                                    max_samples=sim.max_samples, trials_held=held)
        if problem:
            key, text = problem
            raise fail(text, subpath=tuple(key.split(".")))
        return self

    @property
    def is_learning(self) -> bool:
        return self.learner is not None

    @property
    def resolved(self) -> dict:
        """Every key with its default filled in, as plain data (kept for the results' summary.json)."""
        return self.to_dict()


class IdentificationScenario(_Document):
    """An identification scenario (``impctl identify``): the same robot and plant sections, the
    simulation rates, and an ``identification`` section."""

    simulation: Rates = Rates()
    identification: Identification

    @model_validator(mode="after")
    def _sample_limits(self) -> IdentificationScenario:
        # each generated phase, before anything is allocated (impctl.limits): the closed-loop run's
        # samples and physics steps, and the data set (at the data rate, and at the 100 Hz of the
        # excitation check that impctl.identification runs on every generated phase)
        sim, data = self.simulation, self.identification.data
        for name in ("training", "validation"):
            phase = getattr(self.identification, name)
            if phase.log:
                continue  # a log's size is checked when it is read (impctl identify --max-log-samples)
            if data.source == "closed_loop":
                problem = check_run_samples(phase.duration_s, sim.control_dt_s, sim.physics_dt_s,
                                            max_samples=sim.max_samples)
                if problem:
                    key, text = problem
                    path = ("identification", name, "duration_s") if key.endswith("duration_s") else key.split(".")
                    raise fail(text, subpath=tuple(path))
            too_many = data_set_samples_problem(phase.duration_s, max(data.sample_rate_hz, 100.0))
            if too_many:
                raise fail(too_many, subpath=("identification", name, "duration_s"))
        return self


__all__ = ["FrozenDict", "IdentificationScenario", "Scenario"]
