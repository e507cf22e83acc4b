"""Gymnasium environments on the simulator's step API (optional extra: ``pip install 'impctl[rl]'``).

Importing this package registers ``impctl/Impedance-v0`` with Gymnasium::

    import gymnasium as gym
    import impctl.envs  # noqa: F401  (registers the id)

    env = gym.make("impctl/Impedance-v0", scenario="quickstart")

``gym.make("impctl.envs:impctl/Impedance-v0", scenario=...)`` imports the package itself.
See :class:`impctl.envs.impedance.ImpedanceEnv` for the action, observation, reward and seeding.
"""

from __future__ import annotations

try:
    import gymnasium
except ImportError as exc:  # pragma: no cover - the dev extra installs it
    raise ImportError(
        "impctl.envs needs the optional dependency gymnasium: pip install 'impctl[rl]'"
    ) from exc

from .impedance import Field, ImpedanceEnv, variable_impedance_controllers

ENV_ID = "impctl/Impedance-v0"
"""The Gymnasium id of :class:`ImpedanceEnv` (``gym.make(ENV_ID, scenario=...)``)."""

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="impctl.envs.impedance:ImpedanceEnv")

__all__ = ["ENV_ID", "Field", "ImpedanceEnv", "variable_impedance_controllers"]
