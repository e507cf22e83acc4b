"""``ImpedanceEnv``: a scenario as a Gymnasium environment whose actions are impedance parameters.

The environment is a loop over the simulator's step API (:meth:`Simulator.reset` /
:meth:`Simulator.step`), like :meth:`Simulator.run`, with the scenario's controller in it; the
agent chooses the controller's impedance at every control step (robosuite's ``variable`` /
``variable_kp`` operational-space modes) instead of keeping the scenario's constant one.

**Action** (``gym_env.action``; bounds from the ``gym_env`` section, see
:mod:`impctl.schema.gym_env`), a float64 vector named by :attr:`ImpedanceEnv.action_names`:

- ``variable``: ``[damping_ratio (m); stiffness (m)]`` (robosuite's order), one value per
  impedance axis of the controller (Cartesian task axes ``x … rz``, N/m and N·m/rad; or joints,
  N·m/rad); the damping is D = damping_from_ratio(M, diag K, ξ) with the controller's target
  inertia M (for diagonal M: D_ii = 2 ξ_i √(K_ii M_ii));
- ``variable_kp``: ``[stiffness (m)]``, the damping ratio stays the scenario's;
- with ``setpoint_offset: true``, then ``[offset (k)]``: added to the reference position (the
  Cartesian x/y/z task axes, m, or every joint, rad).

An action outside the bounds is clipped (``gym_env.out_of_bounds: clip``, robosuite's behaviour;
``info["action_clipped"]`` is True) or refused with an :class:`~impctl.exceptions.ImpctlError`
naming the element (``refuse``). A non-finite action or one of the wrong shape is always refused.
:meth:`ImpedanceEnv.default_action` is the scenario's own impedance with zero offset: holding it
reproduces ``impctl run`` of the scenario (``examples/impedance_env_schedule.py``).

**Observation**: a float64 vector; :attr:`ImpedanceEnv.observation_fields` lists its blocks
(name, size, unit, meaning) in order, :attr:`ImpedanceEnv.observation_names` names each element:
``time_s``; ``q`` and ``v`` (measured joints, rad, rad/s); ``wrench`` (measured, world axes,
[N; N·m]); ``position_error`` (reference − measured tool position through the robot's kinematics,
m, or q_d − q, rad); ``damping_ratio`` and ``stiffness`` (the impedance in force); ``setpoint_offset``
(when in the action); ``in_contact`` (0/1). Everything is what the controller sees (sensor noise,
delays); a non-finite entry (a diverged state) is replaced by ±1e300 / 0.

**Reward** (``gym_env.reward``), from the TRUE state after the step, as the run's metrics are:
``force``: −((f − f_d)/s)², f the true contact force along ``task.force_axis`` (N), at every step
(before contact f = 0: the error is f_d). Over the samples from the first contact on, the RMS of
``info["force_error_n"]`` is the run's ``force_rms_error_n``. ``position``: −(‖e‖/s)², e the true
tool position error against the reference (m; joint references: rad); the RMS of
``info["position_error_m"]`` (``joint_error_rad``) over the episode is ``position_error_rms_m``
(``joint_error_rms_rad``). s is ``gym_env.reward_scale`` (default |f_d|, 0.01 m or 0.01 rad).

**Episode**: from the scenario's initial state; ``truncated`` after ``simulation.duration_s``
(``horizon`` steps), ``terminated`` when the step API reports a divergence (the reward of that
step is ``gym_env.divergence_reward``; the controller failing numerically counts the same).

**Seeding**: ``reset(seed=s)`` runs the episode ``impctl run`` runs for a scenario with ``seed: s``
(sensor noise from ``default_rng(s)``, the per-trial environment stiffness from
``default_rng([s, 1])``). The first ``reset()`` without a seed uses the scenario's seed; later
ones draw the episode seed from the environment's ``np_random``.

**Speed**: when the compiled kernel is installed and covers the scenario (:func:`impctl.sim.kernel.env_stepper`:
the compiled plant, exact joint sensors, no sensing delay, the built-in Cartesian impedance controller over
all six task axes with a diagonal target inertia, ``record=False``), :meth:`ImpedanceEnv.step` is one call into
it (about 5 µs per step on the quickstart) with the same observations, rewards, info and random stream as
the Python path (tests/test_kernel_stepper.py); anything else, and ``IMPCTL_KERNEL=0``, runs the step API.

A scenario's ``learner`` is not used: the agent takes its place. The controller must have a
variable impedance (:class:`~impctl.controllers.base.VariableImpedance`: ``cartesian_impedance``,
``joint_impedance``, the Roveda impedance controllers).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np
import pinocchio as pin
from gymnasium import spaces

from .. import logged as logged_mod
from .. import registry
from ..build import build
from ..controllers.base import VariableImpedance
from ..dynamics import RobotDynamics
from ..exceptions import ImpctlError, InvalidGains, ScenarioError, SimulationDiverged
from ..experiment import trial_metrics
from ..loading import load_scenario
from ..schema import Scenario
from ..sim import kernel
from ..trajectory import Trajectory

_HUGE = 1e300
DEFAULT_OFFSET_MAX = {"cartesian": 0.05, "joint": 0.1}
"""|set-point offset| bound when ``gym_env.setpoint_offset_max`` is null: m (Cartesian), rad (joint)."""
DEFAULT_POSITION_SCALE = {"cartesian": 0.01, "joint": 0.01}
"""The position reward's scale when ``gym_env.reward_scale`` is null: m (Cartesian), rad (joint)."""


class Field(NamedTuple):
    """One block of the observation vector: name, size, unit, meaning."""

    name: str
    size: int
    unit: str
    description: str


def variable_impedance_controllers() -> list[str]:
    """Registered controller names the environment accepts (they implement VariableImpedance)."""
    out = []
    for name in registry.names("controller"):
        cls = registry.lookup("controller", name)
        if all(callable(getattr(cls, m, None)) for m in ("impedance_axes", "impedance", "set_impedance")):
            out.append(name)
    return out


class ImpedanceEnv(gym.Env):
    """A scenario as a Gymnasium environment; actions are impedance parameters (see the module docstring).

    Args:
        scenario: a :class:`~impctl.schema.Scenario`, or a bundled scenario's name or a YAML path.
        overrides: ``--set``-style assignments (``"gym_env.action=variable_kp"``) for a name or path.
        record: keep the episode's samples for :meth:`episode_trajectory` / :meth:`episode_metrics`
            (a few copies per step; off by default).
        render_mode: none is supported (write the episode with ``record`` and view it with impctl).
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        scenario: Scenario | str | Path,
        overrides: Sequence[str] = (),
        *,
        record: bool = False,
        render_mode: str | None = None,
    ):
        super().__init__()
        if render_mode is not None:
            raise ImpctlError(f"ImpedanceEnv has no render modes, got render_mode={render_mode!r}")
        if isinstance(scenario, Scenario):
            if overrides:
                raise ImpctlError("overrides apply to a scenario name or file, not to a Scenario value")
        else:
            scenario = load_scenario(scenario, overrides)
        self.scenario = scenario
        file = scenario.source
        exp = build(scenario)
        ctrl: Any = exp.controller
        if not isinstance(ctrl, VariableImpedance):
            raise ScenarioError(
                f"controller {scenario.controller.type!r} has no variable impedance "
                f"(impctl.controllers.base.VariableImpedance); accepted: {', '.join(variable_impedance_controllers())}",
                file=file, key_path="controller.type",
            )
        if getattr(ctrl, "command_kind", "torque") != "torque":
            raise ScenarioError("the environment drives torque-commanded plants only", file=file,
                                key_path="controller.type")
        self._exp = exp
        self._sim = exp.simulator
        self._ctrl: Any = exp.controller  # a Controller that is VariableImpedance
        self.space: str = exp.controller.reference_space
        sim_cfg = scenario.simulation
        self.control_dt_s = float(sim_cfg.control_dt_s)
        self.horizon = int(round(sim_cfg.duration_s / sim_cfg.control_dt_s))
        """Steps per episode (``simulation.duration_s`` / ``control_dt_s``)."""
        self.record = bool(record)

        # --- the impedance and the action -----------------------------------------------------
        try:
            k0, xi0 = ctrl.impedance()
        except InvalidGains as exc:
            raise ScenarioError(str(exc).partition(": ")[2] or str(exc), file=file,
                                key_path="controller.params.stiffness") from None
        self.impedance_axes: tuple[str, ...] = tuple(ctrl.impedance_axes())
        m = len(k0)
        cfg = scenario.gym_env
        self._k0, self._xi0 = np.array(k0, dtype=float), np.array(xi0, dtype=float)
        kmin = self._per_axis(cfg.stiffness_min, m, "gym_env.stiffness_min", 0.1 * self._k0)
        kmax = self._per_axis(cfg.stiffness_max, m, "gym_env.stiffness_max", 10.0 * self._k0)
        explicit = cfg.model_fields_set
        rmin = cfg.damping_ratio_min if "damping_ratio_min" in explicit else min(cfg.damping_ratio_min, *xi0)
        rmax = cfg.damping_ratio_max if "damping_ratio_max" in explicit else max(cfg.damping_ratio_max, *xi0)
        if self.space == "cartesian":
            self._offset_rows = np.array([i for i, a in enumerate(self.impedance_axes) if a in ("x", "y", "z")])
            self._offset_coords = np.array(["xyz".index(self.impedance_axes[i]) for i in self._offset_rows])
            offset_names = [f"setpoint_offset_{self.impedance_axes[i]}_m" for i in self._offset_rows]
        else:
            self._offset_coords = np.arange(exp.robot.nq)
            offset_names = [f"setpoint_offset_q{i}_rad" for i in range(exp.robot.nq)]
        n_off = len(self._offset_coords) if cfg.setpoint_offset else 0
        off_max = cfg.setpoint_offset_max if cfg.setpoint_offset_max is not None else DEFAULT_OFFSET_MAX[self.space]
        k_unit = ["N/m" if a in ("x", "y", "z") else "N·m/rad" for a in self.impedance_axes]
        names: list[str] = []
        low: list[np.ndarray] = []
        high: list[np.ndarray] = []
        self.variable_damping = cfg.action == "variable"
        if self.variable_damping:
            names += [f"damping_ratio_{a}" for a in self.impedance_axes]
            low.append(np.full(m, rmin))
            high.append(np.full(m, rmax))
        names += [f"stiffness_{a}_{u.replace('·', '').replace('/', 'p')}" for a, u in zip(self.impedance_axes, k_unit)]
        low.append(kmin)
        high.append(kmax)
        if n_off:
            names += offset_names
            low.append(np.full(n_off, -off_max))
            high.append(np.full(n_off, off_max))
        lo, hi = np.concatenate(low), np.concatenate(high)
        if np.any(lo > hi):
            i = int(np.argmax(lo > hi))
            raise ScenarioError(f"the bounds of {names[i]} are empty: [{lo[i]}, {hi[i]}]", file=file,
                                key_path="gym_env")
        self.action_names: tuple[str, ...] = tuple(names)
        """Names of the action's elements, in order."""
        self.action_space = spaces.Box(lo, hi, dtype=np.float64)
        self._low, self._high = self.action_space.low.copy(), self.action_space.high.copy()
        self._m, self._n_off = m, n_off
        self._refuse = cfg.out_of_bounds == "refuse"
        default = self.default_action()
        if not (np.all(default >= lo) and np.all(default <= hi)):
            i = int(np.argmax((default < lo) | (default > hi)))
            raise ScenarioError(
                f"the scenario's own impedance must lie within the action bounds: {names[i]} = {default[i]:g} "
                f"is outside [{lo[i]:g}, {hi[i]:g}]", file=file, key_path="gym_env",
            )

        # --- the reward -----------------------------------------------------------------------
        task = scenario.task
        reward = cfg.reward
        if reward == "auto":
            reward = "force" if task.force_target_n is not None else "position"
        if reward == "force" and task.force_target_n is None:
            raise ScenarioError("a force reward needs task.force_target_n", file=file, key_path="gym_env.reward")
        self.reward_kind = reward
        if cfg.reward_scale is not None:
            self.reward_scale = float(cfg.reward_scale)
        elif reward == "force":
            self.reward_scale = abs(float(task.force_target_n)) or 1.0  # type: ignore[arg-type]
        else:
            self.reward_scale = DEFAULT_POSITION_SCALE[self.space]
        axis = np.asarray(task.force_axis, dtype=float)
        self._force_axis = axis / np.linalg.norm(axis)
        self._force_target = float(task.force_target_n) if task.force_target_n is not None else 0.0
        self._divergence_reward = float(cfg.divergence_reward)
        self._has_force = reward == "force" or task.force_target_n is not None

        # --- the reference (a function of time only): sampled once for the whole horizon, and the
        # sample after the last step (the reward's target)
        t = np.arange(self.horizon + 1) * self.control_dt_s
        self._t = t
        self._pd, self._vd, self._ad = (np.ascontiguousarray(x) for x in exp.reference.sample_many(t))

        # --- the observation --------------------------------------------------------------------
        robot = exp.robot  # the nominal model: only its kinematics are used (any controller knows them)
        self._kin = RobotDynamics(robot) if self.space == "cartesian" else None
        self._tool_id = robot.frame_id(robot.tool_frame)
        n_err = 3 if self.space == "cartesian" else robot.nq
        err_unit = "m" if self.space == "cartesian" else "rad"
        fields = [
            Field("time_s", 1, "s", "time since the episode's start"),
            Field("q", robot.nq, "rad", "measured joint positions"),
            Field("v", robot.nv, "rad/s", "measured joint velocities"),
            Field("wrench", 6, "N, N·m", "measured tool wrench [f; μ], world axes (the environment's action)"),
            Field("position_error", n_err, err_unit,
                  "reference − measured tool position (world axes)" if self.space == "cartesian"
                  else "reference − measured joint positions"),
            Field("damping_ratio", m, "1", "the damping ratio in force, per impedance axis"),
            Field("stiffness", m, "N/m, N·m/rad", "the stiffness in force, per impedance axis"),
        ]
        if n_off:
            fields.append(Field("setpoint_offset", n_off, err_unit, "the set-point offset in force"))
        fields.append(Field("in_contact", 1, "1", "1 when the tool touches the environment"))
        self.observation_fields: tuple[Field, ...] = tuple(fields)
        """The observation's blocks in order (name, size, unit, meaning)."""
        self.observation_names: tuple[str, ...] = tuple(
            f.name if f.size == 1 else f"{f.name}[{i}]" for f in fields for i in range(f.size)
        )
        """Names of the observation's elements, in order."""
        n_obs = sum(f.size for f in fields)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(n_obs,), dtype=np.float64)
        self._n_obs = n_obs
        self._slices = {}
        start = 0
        for f in fields:
            self._slices[f.name] = slice(start, start + f.size)
            start += f.size

        self._k = -1  # no episode yet
        self._episodes = 0
        self._impedance = (self._k0.copy(), self._xi0.copy())
        self._offset = np.zeros(3 if self.space == "cartesian" else robot.nq)
        self._last_obs: Any = None

        # --- the compiled fast path (impctl.sim.kernel.env_stepper, issue #17): the whole step in C++
        # when the kernel covers the plant and the controller has a compiled form (decided at each reset);
        # not with record=True (which keeps the true state of every step)
        self._fast: Any = None
        self._dt = self._sim.control_dt
        self._fast_spec: dict | None = None
        if not self.record and self.space == "cartesian" and m == 6:
            nk = 2 * m if self.variable_damping else m
            if np.all(self._low[:nk] >= 0.0):  # set_impedance refuses negative gains: the Python path says so
                s = self._slices
                self._fast_spec = {
                    "pd": self._pd, "vd": self._vd, "ad": self._ad, "kin_model": robot.model,
                    "kin_frame": self._tool_id, "low": self._low, "high": self._high, "k0": self._k0,
                    "xi0": self._xi0, "variable_damping": self.variable_damping, "refuse": self._refuse,
                    "offset_coords": self._offset_coords if n_off else np.zeros(0),
                    "obs_layout": [n_obs, s["q"].start, s["v"].start, s["wrench"].start, s["position_error"].start,
                                   s["damping_ratio"].start, s["stiffness"].start,
                                   s["setpoint_offset"].start if n_off else 0],
                    "reward_force": self.reward_kind == "force", "has_force": self._has_force,
                    "scale": self.reward_scale, "axis": self._force_axis, "target": self._force_target,
                    "divergence_reward": self._divergence_reward, "horizon": self.horizon,
                }

    # --- helpers ---------------------------------------------------------------------------------
    def _per_axis(self, value, m: int, path: str, default: np.ndarray) -> np.ndarray:
        if value is None:
            return default.copy()
        arr = np.broadcast_to(np.asarray(value, dtype=float), (m,)) if np.ndim(value) == 0 else np.asarray(value)
        if arr.shape != (m,):
            raise ScenarioError(f"expected one number or {m} values (axes {list(self.impedance_axes)}), "
                                f"got {len(value)}", file=self.scenario.source, key_path=path)
        return np.array(arr, dtype=float)

    def default_action(self) -> np.ndarray:
        """The scenario's own impedance (its stiffness and damping ratio) and zero offset."""
        parts = [self._xi0] if self.variable_damping else []
        parts.append(self._k0)
        if self._n_off:
            parts.append(np.zeros(self._n_off))
        return np.concatenate(parts).astype(np.float64)

    def _observation(self, obs) -> np.ndarray:
        out = np.empty(self._n_obs)
        s = self._slices
        k = self._k
        out[0] = obs.t
        out[s["q"]] = obs.q
        out[s["v"]] = obs.v
        out[s["wrench"]] = obs.wrench
        kin = self._kin
        if kin is not None:
            pin.forwardKinematics(kin.model, kin.data, obs.q)
            tool = pin.updateFramePlacement(kin.model, kin.data, self._tool_id).translation
            out[s["position_error"]] = self._pd[k] - tool
        else:
            out[s["position_error"]] = self._pd[k] - obs.q
        out[s["damping_ratio"]] = self._impedance[1]
        out[s["stiffness"]] = self._impedance[0]
        if self._n_off:
            out[s["setpoint_offset"]] = self._offset[self._offset_coords]
        out[-1] = 1.0 if obs.in_contact else 0.0
        if not np.isfinite(out).all():
            out = np.nan_to_num(out, nan=0.0, posinf=_HUGE, neginf=-_HUGE)
        return out

    def _errors(self, truth, k: int) -> dict[str, float]:
        """The task's errors at sample k from the true state (the run's metrics use the same)."""
        out: dict[str, float] = {}
        e = self._pd[k] - (truth.tool_position_m if self.space == "cartesian" else truth.q)
        out["position_error_m" if self.space == "cartesian" else "joint_error_rad"] = float(np.sqrt(e.dot(e)))
        if self._has_force:
            f = float(truth.wrench[:3].dot(self._force_axis))
            out["force_n"] = f
            out["force_error_n"] = f - self._force_target
        return out

    def _reward(self, errors: dict[str, float]) -> float:
        if self.reward_kind == "force":
            e = errors["force_error_n"]
        else:
            e = errors["position_error_m" if self.space == "cartesian" else "joint_error_rad"]
        r = -((e / self.reward_scale) ** 2)
        return float(r) if np.isfinite(r) else self._divergence_reward

    # --- the Gymnasium API -------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode (see the module docstring for the seeding); returns (observation, info)."""
        if options:
            raise ImpctlError(f"ImpedanceEnv.reset: no options are accepted, got {sorted(options)}")
        if seed is None and self._np_random is None:
            episode_seed = int(self.scenario.seed)  # the first episode is the scenario's own
            super().reset(seed=episode_seed)
        elif seed is not None:
            super().reset(seed=seed)
            episode_seed = int(seed)
        else:
            super().reset()
            episode_seed = int(self.np_random.integers(0, 2**32))
        self._episode_seed = episode_seed
        rng = np.random.default_rng(episode_seed)
        lo, hi = self._exp.stiffness_scale_range
        # as impctl run's trial: the environment's stiffness scale from default_rng([seed, 1])
        trial_rng = np.random.default_rng([episode_seed, 1])
        scale = float(trial_rng.uniform(lo, hi)) if hi > lo else float(lo)
        self._env_scale = scale
        # the scenario's impedance again (skipped when in force: the controller stays as built)
        k, xi = self._impedance
        if not (np.array_equal(k, self._k0) and np.array_equal(xi, self._xi0)):
            self._ctrl.set_impedance(self._k0, self._xi0)
            self._impedance = (self._k0.copy(), self._xi0.copy())
        self._offset[:] = 0.0
        obs = self._sim.reset(self._exp.q0, self._exp.v0, rng=rng, env_stiffness_scale=scale,
                              horizon_steps=self.horizon)
        self._ctrl.reset()
        spec = self._fast_spec
        self._fast = None if spec is None else kernel.env_stepper(self._sim, self._ctrl, spec, obs.wrench)
        self._k = 0
        self._episodes += 1
        self._status, self._message = "ok", ""
        self._last_obs = obs
        self._truth = self._sim.true_state()
        self._rows: list[tuple] = []
        info: dict[str, Any] = {"time_s": 0.0, "episode_seed": episode_seed, "env_stiffness_scale": scale}
        info.update(self._errors(self._truth, 0))
        return self._observation(obs), info

    def step(self, action):
        """One control period with ``action``; returns (observation, reward, terminated, truncated, info)."""
        fast = self._fast
        if fast is not None:
            # the compiled step (impctl.sim.kernel.env_stepper): action checks, impedance, controller, plant,
            # sensor, observation and the reward's errors in one call; the rare cases below in Python
            out = np.empty(self._n_obs)
            code, reward, err, f, ferr = fast(action if type(action) is np.ndarray else np.asarray(action, dtype=float),
                                              out)
            if code == 0 or code == 1:
                self._k = k = self._k + 1
                if self._has_force:
                    info = {"time_s": k * self._dt, "action_clipped": code == 1, "position_error_m": err,
                            "force_n": f, "force_error_n": ferr}
                else:
                    info = {"time_s": k * self._dt, "action_clipped": code == 1, "position_error_m": err}
                return out, reward, False, k >= self.horizon, info
            return self._fast_rare(code, action, out)
        return self._step_python(action)

    def _fast_rare(self, code: int, action, out: np.ndarray):
        """The compiled step's rare outcomes: a divergence, the sensor's next noise block, a refused action
        or an ended episode (the Python checks raise the same errors as without the kernel)."""
        if code == -4:  # the F/T sensor's noise block is used up: the sensor draws the next one, then the step
            kernel.env_next_noise_block(self._sim)
            return self.step(action)
        if code >= 2:  # diverged: the step was taken and measured, the trial ends as Simulator.step ends it
            self._k += 1
            self._fast = None
            self._status, self._message = kernel.env_diverged(self._sim)
            info = {"time_s": self._k * self._dt, "action_clipped": bool(code & 1), "status": self._status,
                    "message": self._message}
            return out, self._divergence_reward, True, False, info
        self._fast = None if code == -5 else self._fast
        self._check_episode()
        self._checked_action(action)
        raise ImpctlError(f"ImpedanceEnv.step: the compiled step refused an action the checks accept (code {code})")

    def _check_episode(self) -> None:
        if self._k < 0:
            raise ImpctlError("ImpedanceEnv.step: call reset() first")
        if self._k >= self.horizon or self._status != "ok":
            raise ImpctlError("ImpedanceEnv.step: the episode has ended; call reset()")

    def _checked_action(self, action) -> tuple[np.ndarray, bool]:
        """The action as float64 after the shape, finiteness and bound checks (clipped or refused); and
        whether it was clipped."""
        a = np.asarray(action, dtype=float)
        shape = self.action_space.shape
        if a.shape != shape:
            raise ImpctlError(f"ImpedanceEnv.step: expected an action of shape {shape} "
                              f"({', '.join(self.action_names)}), got shape {a.shape}")
        if not np.isfinite(a).all():
            i = int(np.argmax(~np.isfinite(a)))
            raise ImpctlError(f"ImpedanceEnv.step: action[{i}] ({self.action_names[i]}) is not finite: {a[i]}")
        low, high = self._low, self._high
        clipped = bool((a < low).any() or (a > high).any())
        if clipped:
            outside = (a < low) | (a > high)
            if self._refuse:
                i = int(np.argmax(outside))
                raise ImpctlError(
                    f"ImpedanceEnv.step: action[{i}] ({self.action_names[i]}) = {a[i]:g} is outside "
                    f"[{low[i]:g}, {high[i]:g}] (gym_env.out_of_bounds: refuse)"
                )
            a = np.clip(a, low, high)
        return a, clipped

    def _step_python(self, action):
        """ImpedanceEnv.step through the simulator's step API and the Python controller."""
        self._check_episode()
        a, clipped = self._checked_action(action)
        m = self._m
        if self.variable_damping:
            xi, kk = a[:m], a[m:2 * m]
        else:
            xi, kk = self._xi0, a[:m]
        k_now, xi_now = self._impedance
        if not ((kk == k_now).all() and (xi == xi_now).all()):
            self._ctrl.set_impedance(kk, xi)
            self._impedance = (kk.copy(), np.array(xi, dtype=float))
        k = self._k
        pd = self._pd[k]
        if self._n_off:
            self._offset[self._offset_coords] = a[-self._n_off:]
            pd = pd + self._offset
        obs = self._last_obs
        sim = self._sim
        ctrl = self._ctrl
        if obs.actuators is not None:
            ctrl.observe_actuators(obs.actuators)
        t_k = float(self._t[k])
        try:
            tau, cinfo = ctrl.step(t_k, obs.q, obs.v, (pd, self._vd[k], self._ad[k]), obs.wrench)
        except (SimulationDiverged, np.linalg.LinAlgError, FloatingPointError, ZeroDivisionError) as exc:
            # as Simulator.run: the controller failing numerically is the closed loop diverging
            self._status = "diverged"
            self._message = f"controller failed at t = {t_k:.4f} s: {type(exc).__name__}: {exc}"
            info = {"time_s": t_k, "status": self._status, "message": self._message, "action_clipped": clipped}
            return self._observation(obs), self._divergence_reward, True, False, info
        if self.record:
            tr = self._truth
            self._rows.append((tr, obs.wrench, sim.plant.saturate(np.asarray(tau, dtype=float)),
                               {key: np.array(val, dtype=float) for key, val in cinfo.items()}))
        obs = sim.step(tau)
        self._k = k = k + 1
        self._last_obs = obs
        truth = self._truth = sim.true_state()
        terminated = obs.status != "ok"
        info: dict[str, Any] = {"time_s": obs.t, "action_clipped": clipped}
        if terminated:
            self._status, self._message = obs.status, obs.message
            info.update(status=obs.status, message=obs.message)
            reward = self._divergence_reward
        else:
            errors = self._errors(truth, k)
            info.update(errors)
            reward = self._reward(errors)
        truncated = not terminated and k >= self.horizon
        return self._observation(obs), reward, terminated, truncated, info

    # --- the recorded episode ----------------------------------------------------------------------
    def episode_trajectory(self) -> Trajectory:
        """The episode so far as a :class:`~impctl.trajectory.Trajectory` (true state at each step's
        start, the command after the torque limits, the task's reference; needs ``record=True``)."""
        if not self.record:
            raise ImpctlError("episode_trajectory needs ImpedanceEnv(..., record=True)")
        rows = self._rows
        n = len(rows)
        if n == 0:
            raise ImpctlError("episode_trajectory: no step recorded yet (reset, then step)")
        truths = [r[0] for r in rows]
        info: dict[str, np.ndarray] = {}
        for key in rows[0][3]:
            info[key] = np.array([r[3][key] for r in rows])
        exp = self._exp
        ctrl = self._ctrl
        metadata = {
            "reference_space": exp.reference.space,
            "control_dt_s": self.control_dt_s,
            "physics_dt_s": self._sim.physics_dt,
            "integrator": self._sim.integrator,
            "tool_frame": exp.robot.tool_frame,
            "scenario": self.scenario.name,
            "seed": self._episode_seed,
            "env_stiffness_scale": self._env_scale,
            "logged": logged_mod.declarations(type(ctrl).logged),
        }
        params = ctrl.trial_parameters()
        if params:
            metadata["controller_parameters"] = params
        return Trajectory(
            t=self._t[:n].copy(),
            q=np.array([tr.q for tr in truths]),
            v=np.array([tr.v for tr in truths]),
            tau=np.array([r[2] for r in rows]),
            desired_position=self._pd[:n].copy(),
            desired_velocity=self._vd[:n].copy(),
            desired_acceleration=self._ad[:n].copy(),
            wrench_measured=np.array([r[1] for r in rows]),
            wrench_true=np.array([tr.wrench for tr in truths]),
            tool_position=np.array([tr.tool_position_m for tr in truths]),
            tool_rotation=np.array([tr.tool_rotation for tr in truths]),
            env_state=np.array([tr.env_state for tr in truths]).reshape(n, -1),
            info=info,
            status=self._status,
            message=self._message,
            metadata=metadata,
        )

    def episode_metrics(self) -> dict:
        """The recorded episode's metrics, as ``impctl run`` reports a trial's
        (:func:`impctl.experiment.trial_metrics`)."""
        return trial_metrics(self.episode_trajectory(), self.scenario.task.model_dump(),
                             self._sim.plant.torque_limit)
