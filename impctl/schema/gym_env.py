"""The ``gym_env:`` section: how :class:`impctl.envs.ImpedanceEnv` turns a scenario into a
Gymnasium environment (its action, bounds, reward). ``impctl run`` does not read it.

Action modes (robosuite's operational-space controller names):

- ``variable``: per impedance axis a damping ratio and a stiffness, ``[ξ (m); K (m)]``;
- ``variable_kp``: per axis a stiffness ``[K (m)]``; the damping ratio stays the scenario's.

With ``setpoint_offset: true`` a set-point offset follows (the Cartesian x/y/z axes of the
controller's task, m, or every joint, rad): robosuite's ``delta``, added to the reference
position (not to its velocity or acceleration).

Defaults come from the scenario's controller: stiffness bounds 0.1× and 10× its stiffness per
axis (an axis with zero stiffness stays at zero), damping ratio 0.1 to 2 (widened to hold the
controller's own ratio), offsets ±0.05 m (Cartesian) or ±0.1 rad (joint). The scenario's own
impedance with zero offset (``ImpedanceEnv.default_action()``) must lie within the bounds.
"""

from __future__ import annotations

from pydantic import model_validator

from .types import Bool, Float, NonNegFloat, PositiveFloat, ScalarOrVector, Section, choice, fail

ACTION_MODES = ("variable", "variable_kp")
REWARDS = ("auto", "force", "position")


def _nonneg(value: float | tuple[float, ...] | None, name: str) -> None:
    values = value if isinstance(value, tuple) else (value,)
    if value is not None and any(v < 0 for v in values):  # type: ignore[operator]
        raise fail(f"a stiffness bound must be >= 0, got {list(values)}", subpath=(name,))


class GymEnv(Section):
    """Action, bounds and reward of the Gymnasium environment (:mod:`impctl.envs`).

    - ``action``: ``variable`` (damping ratio and stiffness per axis) or ``variable_kp`` (stiffness).
    - ``setpoint_offset``: append a set-point offset to the action (m Cartesian, rad joint).
    - ``stiffness_min`` / ``stiffness_max``: one number or one per axis (N/m, N·m/rad); null: 0.1× / 10×
      the controller's stiffness.
    - ``damping_ratio_min`` / ``damping_ratio_max``: dimensionless.
    - ``setpoint_offset_max``: |offset| bound per axis (m or rad); null: 0.05 m / 0.1 rad.
    - ``out_of_bounds``: ``clip`` an action to the bounds (robosuite's behaviour; ``info["action_clipped"]``
      says so) or ``refuse`` it (ImpctlError naming the element). A non-finite action is always refused.
    - ``reward``: ``force`` −((f − f_d)/scale)² along the task's force axis (true contact force, N);
      ``position`` −(‖e‖/scale)², e the true tool position error (m) or joint error (rad) against the
      reference; ``auto``: force when the task has ``force_target_n``, else position.
    - ``reward_scale``: the error that costs 1 per step; null: |f_d| (force), 0.01 m or 0.01 rad (position).
    - ``divergence_reward``: the reward of the step at which the simulation diverges (the episode
      then terminates).
    """

    action: choice(ACTION_MODES) = "variable"  # type: ignore[valid-type]
    setpoint_offset: Bool = False
    stiffness_min: ScalarOrVector | None = None
    stiffness_max: ScalarOrVector | None = None
    damping_ratio_min: NonNegFloat = 0.1
    damping_ratio_max: NonNegFloat = 2.0
    setpoint_offset_max: PositiveFloat | None = None
    out_of_bounds: choice(("clip", "refuse")) = "clip"  # type: ignore[valid-type]
    reward: choice(REWARDS) = "auto"  # type: ignore[valid-type]
    reward_scale: PositiveFloat | None = None
    divergence_reward: Float = -100.0

    @model_validator(mode="after")
    def _bounds(self) -> GymEnv:
        _nonneg(self.stiffness_min, "stiffness_min")
        _nonneg(self.stiffness_max, "stiffness_max")
        if self.damping_ratio_min > self.damping_ratio_max:
            raise fail(
                f"must be <= damping_ratio_max ({self.damping_ratio_max}), got {self.damping_ratio_min}",
                subpath=("damping_ratio_min",),
            )
        return self


__all__ = ["ACTION_MODES", "REWARDS", "GymEnv"]
