"""Scenario YAML → a frozen, validated :class:`Scenario` → built objects.

Strict: an unknown key, a wrong type or shape, a stiffness that is not symmetric positive
definite, dt ≤ 0, a missing robot / URDF / frame each raise ONE :class:`ScenarioError`
naming the file, the key path, what was found and what is accepted. ``--set a.b=value``
overrides go through the same validation (values parsed as YAML).

Controller and learner ``params`` are validated against the registered class's
constructor keywords (after ``context``), so a new method needs no edit here.
"""

from __future__ import annotations

import copy
import inspect
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from . import registry
from .controllers.base import ControllerContext
from .exceptions import ImpctlError, InvalidGains, ModelError, ScenarioError
from .friction import friction_from_config
from .learning.base import LearnerContext
from .learning.runner import StopRule
from .model import Payload, RobotModel, load_robot
from .references import reference_from_config
from .resources import bundled_scenarios
from .sim.contact import ForcePulses, FreeSpace, MassSpringDamperPlane, SpringDamperPlane, VaryingStiffnessPlane
from .sim.integrators import INTEGRATORS
from .sim.plant import Plant
from .sim.sensors import ForceTorqueSensor, JointStateSensor
from .sim.simulator import Simulator, check_timesteps

_MISSING = object()

# Section schemas: key -> default (``_MISSING`` = required). Nested dict sections are
# validated by their own schema below.
TOP_KEYS = {
    "name": _MISSING,
    "description": "",
    "seed": 0,
    "robot": _MISSING,
    "plant": {},
    "environment": {},
    "reference": _MISSING,
    "controller": _MISSING,
    "learner": None,
    "simulation": _MISSING,
    "outputs": {},
    "task": {},
}
ROBOT_KEYS = {
    "name": None,
    "urdf": None,
    "tool_frame": None,
    "gravity_mps2": [0.0, 0.0, -9.81],
    "armature_kgm2": None,
    "q0": "home",
    "v0": None,
}
PLANT_KEYS = {"perturbation": {}, "payload": None, "friction": None, "torque_limits": "urdf", "sensors": {}}
PERTURBATION_KEYS = {"mass_scale": 1.0, "mass_offset_kg": 0.0, "com_offset_m": 0.0, "inertia_scale": 1.0}
PAYLOAD_KEYS = {
    "frame": _MISSING,
    "mass_kg": _MISSING,
    "com_m": [0.0, 0.0, 0.0],
    "inertia_kgm2": [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
}
SENSOR_KEYS = {
    "joint_position_noise_rad": 0.0,
    "joint_velocity_noise_radps": 0.0,
    "force_noise_n": 0.0,
    "force_noise": "gaussian",
    "force_cutoff_hz": None,
}
ENV_KINDS = ("free", "plane", "moving_plane", "force_pulses", "varying_plane")
PULSE_KEYS = {"t_on_s": _MISSING, "t_off_s": _MISSING, "force_n": _MISSING}
ENV_KEYS = {
    "free": {"kind": "free"},
    "force_pulses": {"kind": "force_pulses", "pulses": _MISSING},
    "plane": {
        "kind": "plane",
        "stiffness_npm": _MISSING,
        "damping_nspm": 0.0,
        "point_m": None,
        "point_offset_m": None,
        "normal": _MISSING,
        "per_trial_stiffness_scale": [1.0, 1.0],
    },
    "varying_plane": {   # stiffness patches along the surface (impctl.sim.contact.VaryingStiffnessPlane)
        "kind": "varying_plane",
        "stiffness_npm": _MISSING,
        "boundaries_m": [],
        "along": _MISSING,
        "damping_nspm": 0.0,
        "point_m": None,
        "point_offset_m": None,
        "normal": _MISSING,
        "per_trial_stiffness_scale": [1.0, 1.0],
    },
    "moving_plane": {
        "kind": "moving_plane",
        "mass_kg": _MISSING,
        "stiffness_npm": _MISSING,
        "damping_nspm": _MISSING,
        "contact_stiffness_npm": 1e5,
        "contact_damping_nspm": 50.0,
        "point_m": None,
        "point_offset_m": None,
        "normal": _MISSING,
        "per_trial_stiffness_scale": [1.0, 1.0],
    },
}
CONTROLLER_KEYS = {
    "type": _MISSING,
    "model": "nominal",
    "model_perturbation": {},
    "friction": None,
    "params": {},
}
LEARNER_KEYS = {
    "type": _MISSING,
    "trials": _MISSING,
    "params": {},
    "stop": {},
    "keep_trials": "first_best_last",
}
STOP_KEYS = {"metric": None, "tolerance": None, "patience": None}
SIM_KEYS = {
    "duration_s": _MISSING,
    "physics_dt_s": 0.001,
    "control_dt_s": 0.001,
    "integrator": "semi_implicit_euler",
    "velocity_bound_radps": 100.0,
}
OUTPUT_KEYS = {"plots": True, "viewer": True, "trajectory": True}
TASK_KEYS = {
    "force_target_n": None,
    "force_axis": [0.0, 0.0, 1.0],
    "contact_threshold_n": 0.5,
    "settling_band": 0.05,
    "failure": {},
}
# a trial meeting one of these is ``failed`` (impctl.outcome.FailureLimits; null: not checked)
FAILURE_KEYS = {
    "force_max_n": None,
    "contact_loss_max_s": None,
    "saturation_fraction_max": 0.05,
    "position_error_max_m": None,
    "joint_error_max_rad": None,
}


class _Checker:
    """Validation helpers bound to one file; every failure is one ScenarioError."""

    def __init__(self, file: str):
        self.file = file

    def fail(self, path: str, message: str):
        raise ScenarioError(message, file=self.file, key_path=path or None)

    def section(self, value, path: str, schema: dict) -> dict:
        if value is None:
            value = {}
        if not isinstance(value, dict):
            self.fail(path, f"expected a mapping with keys {sorted(schema)}, got {_describe(value)}")
        unknown = sorted(set(value) - set(schema))
        if unknown:
            where = f"{path}.{unknown[0]}" if path else unknown[0]
            self.fail(where, f"unknown key; accepted keys here: {', '.join(sorted(schema))}")
        out = {}
        for key, default in schema.items():
            where = f"{path}.{key}" if path else key
            if key in value:
                out[key] = value[key]
            elif default is _MISSING:
                self.fail(where, "required key is missing")
            else:
                out[key] = copy.deepcopy(default)
        return out

    def number(self, value, path: str, *, positive=False, nonneg=False, integer=False, allow_none=False):
        if value is None and allow_none:
            return None
        ok_type = isinstance(value, int) if integer else isinstance(value, (int, float))
        if isinstance(value, bool) or not ok_type:
            kind = "an integer" if integer else "a number"
            self.fail(path, f"expected {kind}, got {_describe(value)}")
        if not math.isfinite(value):
            self.fail(path, f"expected a finite number, got {value}")
        if positive and not value > 0:
            self.fail(path, f"must be > 0, got {value}")
        if nonneg and value < 0:
            self.fail(path, f"must be >= 0, got {value}")
        return int(value) if integer else float(value)

    def vector(self, value, path: str, n: int | None = None, *, allow_scalar=False):
        if allow_scalar and isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
        if not isinstance(value, (list, tuple)) or not all(
            isinstance(x, (int, float)) and not isinstance(x, bool) for x in value
        ):
            want = f"a list of {n} numbers" if n else "a list of numbers"
            if allow_scalar:
                want += " or one number"
            self.fail(path, f"expected {want}, got {_describe(value)}")
        arr = np.asarray(value, dtype=float)
        if n is not None and arr.shape != (n,):
            self.fail(path, f"expected {n} values, got {len(arr)}")
        if not np.all(np.isfinite(arr)):
            self.fail(path, "values must be finite")
        return arr.tolist()

    def string(self, value, path: str, choices=None):
        if not isinstance(value, str):
            self.fail(path, f"expected a string, got {_describe(value)}")
        if choices is not None and value not in choices:
            self.fail(path, f"got {value!r}; accepted: {', '.join(choices)}")
        return value

    def boolean(self, value, path: str):
        if not isinstance(value, bool):
            self.fail(path, f"expected true or false, got {_describe(value)}")
        return value


def _describe(value) -> str:
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, (list, tuple)):
        return f"a list of {len(value)} items {list(value)!r}" if len(value) <= 8 else f"a list of {len(value)} items"
    if value is None:
        return "null"
    return f"{type(value).__name__} {value!r}"


# --- overrides ----------------------------------------------------------------------------------
def apply_override(raw: dict, assignment: str, file: str) -> None:
    """Apply ``dotted.key=value`` (value parsed as YAML) to the raw scenario mapping in place."""
    if "=" not in assignment:
        raise ScenarioError(f"--set expects KEY=VALUE, got {assignment!r}", file=file)
    key, _, text = assignment.partition("=")
    parts = key.strip().split(".")
    if not all(parts):
        raise ScenarioError(f"--set: malformed key {key!r}", file=file)
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ScenarioError(f"--set {key}: value {text!r} is not valid YAML ({exc})", file=file) from None
    node = raw
    for i, part in enumerate(parts[:-1]):
        if part not in node or node[part] is None:
            node[part] = {}
        if not isinstance(node[part], dict):
            raise ScenarioError(
                f"--set {key}: {'.'.join(parts[: i + 1])} is not a mapping, cannot set a key inside it",
                file=file,
            )
        node = node[part]
    node[parts[-1]] = value


# --- the scenario ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Scenario:
    """A validated scenario: ``resolved`` holds every key with defaults filled in."""

    file: str
    resolved: dict
    base_dir: Path = field(default=Path("."))

    @property
    def name(self) -> str:
        return self.resolved["name"]

    @property
    def seed(self) -> int:
        return self.resolved["seed"]

    @property
    def is_learning(self) -> bool:
        return self.resolved["learner"] is not None


def resolve_scenario_path(name_or_path: str) -> Path:
    """A file path, or the name of a bundled scenario (``quickstart``)."""
    path = Path(name_or_path)
    if path.is_file():
        return path
    bundled = bundled_scenarios()
    stem = path.stem if path.suffix in (".yaml", ".yml") else str(path)
    if stem in bundled and (len(path.parts) == 1 or not path.exists()):
        if len(path.parts) == 1 or path.parent.name == "scenarios":
            return bundled[stem]
    raise ScenarioError(f"scenario file not found: {name_or_path}; bundled scenarios: {', '.join(bundled) or 'none'}")


def load_scenario(name_or_path: str | Path, overrides: list[str] = (), seed: int | None = None) -> Scenario:
    """Read, override and validate a scenario. Raises :class:`ScenarioError`."""
    path = resolve_scenario_path(str(name_or_path))
    file = str(name_or_path)
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        raise ScenarioError(f"not valid YAML{where}: {getattr(exc, 'problem', exc)}", file=file) from None
    except OSError as exc:
        raise ScenarioError(f"cannot read the file: {exc.strerror}", file=file) from None
    if not isinstance(raw, dict):
        raise ScenarioError(f"expected a mapping at the top level, got {_describe(raw)}", file=file)
    if "identification" in raw:
        raise ScenarioError(
            "this is an identification scenario (it has an 'identification' section): "
            f"run it with: impctl identify {file}",
            file=file,
        )
    for assignment in overrides:
        apply_override(raw, assignment, file)
    if seed is not None:
        raw["seed"] = seed
    return validate(raw, file=file, base_dir=path.parent)


def is_identification_scenario(name_or_path: str | Path) -> bool:
    """True for a scenario with an ``identification`` section (run by ``impctl identify``)."""
    try:
        raw = yaml.safe_load(resolve_scenario_path(str(name_or_path)).read_text())
    except (yaml.YAMLError, OSError, ScenarioError):
        return False
    return isinstance(raw, dict) and "identification" in raw


def validate(raw: dict, *, file: str, base_dir: Path) -> Scenario:
    c = _Checker(file)
    top = c.section(raw, "", TOP_KEYS)
    c.string(top["name"], "name")
    c.string(top["description"], "description")
    top["seed"] = c.number(top["seed"], "seed", integer=True, nonneg=True)

    # robot — loaded here so that frames, sizes and the tool frame are checked now
    robot_cfg = c.section(top["robot"], "robot", ROBOT_KEYS)
    robot = _load_robot(c, robot_cfg, base_dir)
    nq, nv, nb = robot.nq, robot.nv, robot.model.njoints - 1
    robot_cfg["tool_frame"] = robot.tool_frame
    if robot_cfg["q0"] == "home":
        robot_cfg["q0"] = robot.q_home.tolist()
    else:
        robot_cfg["q0"] = c.vector(robot_cfg["q0"], "robot.q0", nq)
    if robot_cfg["v0"] is not None:
        robot_cfg["v0"] = c.vector(robot_cfg["v0"], "robot.v0", nv)
    top["robot"] = robot_cfg

    top["plant"] = _validate_plant(c, top["plant"], robot, nb)
    top["environment"] = _validate_environment(c, top["environment"])
    sim = c.section(top["simulation"], "simulation", SIM_KEYS)
    for key in ("duration_s", "physics_dt_s", "control_dt_s", "velocity_bound_radps"):
        sim[key] = c.number(sim[key], f"simulation.{key}", positive=True)
    c.string(sim["integrator"], "simulation.integrator", INTEGRATORS)
    try:
        check_timesteps(sim["physics_dt_s"], sim["control_dt_s"])
    except ImpctlError as exc:
        c.fail("simulation.control_dt_s", str(exc))
    if sim["duration_s"] < sim["control_dt_s"]:
        c.fail(
            "simulation.duration_s",
            f"must be at least one control step ({sim['control_dt_s']} s), got {sim['duration_s']}",
        )
    top["simulation"] = sim

    ref = top["reference"]
    if not isinstance(ref, dict) or "kind" not in ref:
        c.fail(
            "reference",
            "expected a mapping with a 'kind' key (quintic, cycloidal, sum_of_cosines, waypoints, constant)",
        )
    top["reference"] = dict(ref)

    ctrl = c.section(top["controller"], "controller", CONTROLLER_KEYS)
    c.string(ctrl["type"], "controller.type")
    if ctrl["type"] not in registry.names("controller"):
        c.fail(
            "controller.type",
            f"unknown controller {ctrl['type']!r}; accepted: {', '.join(registry.names('controller'))}",
        )
    model_src = c.string(ctrl["model"], "controller.model")
    if model_src not in ("nominal", "perturbed", "none") and not model_src.startswith("identified:"):
        c.fail("controller.model", f"got {model_src!r}; accepted: nominal, perturbed, identified:PATH, none")
    ctrl["model_perturbation"] = _validate_perturbation(
        c, ctrl["model_perturbation"], "controller.model_perturbation", nb
    )
    if ctrl["friction"] is not None:
        ctrl["friction"] = _validate_friction(c, ctrl["friction"], "controller.friction", nv)
    if not isinstance(ctrl["params"], dict):
        c.fail("controller.params", f"expected a mapping, got {_describe(ctrl['params'])}")
    _check_params(c, registry.lookup("controller", ctrl["type"]), ctrl["params"], "controller.params")
    top["controller"] = ctrl

    if top["learner"] is not None:
        lrn = c.section(top["learner"], "learner", LEARNER_KEYS)
        c.string(lrn["type"], "learner.type")
        if lrn["type"] not in registry.names("learner"):
            c.fail(
                "learner.type",
                f"unknown learner {lrn['type']!r}; accepted: {', '.join(registry.names('learner'))}",
            )
        lrn["trials"] = c.number(lrn["trials"], "learner.trials", integer=True, positive=True)
        stop = c.section(lrn["stop"], "learner.stop", STOP_KEYS)
        if stop["metric"] is not None:
            c.string(stop["metric"], "learner.stop.metric")
        stop["tolerance"] = c.number(stop["tolerance"], "learner.stop.tolerance", allow_none=True)
        stop["patience"] = c.number(
            stop["patience"], "learner.stop.patience", integer=True, positive=True, allow_none=True
        )
        if (stop["tolerance"] is not None or stop["patience"] is not None) and stop["metric"] is None:
            c.fail("learner.stop.metric", "a tolerance or patience needs the metric it applies to")
        lrn["stop"] = stop
        c.string(lrn["keep_trials"], "learner.keep_trials", ("all", "first_best_last"))
        if not isinstance(lrn["params"], dict):
            c.fail("learner.params", f"expected a mapping, got {_describe(lrn['params'])}")
        _check_params(c, registry.lookup("learner", lrn["type"]), lrn["params"], "learner.params")
        top["learner"] = lrn

    out = c.section(top["outputs"], "outputs", OUTPUT_KEYS)
    for key in OUTPUT_KEYS:
        c.boolean(out[key], f"outputs.{key}")
    top["outputs"] = out
    task = c.section(top["task"], "task", TASK_KEYS)
    task["force_target_n"] = c.number(task["force_target_n"], "task.force_target_n", allow_none=True)
    task["force_axis"] = c.vector(task["force_axis"], "task.force_axis", 3)
    if not np.linalg.norm(task["force_axis"]) > 0:
        c.fail("task.force_axis", "must be a non-zero vector")
    task["contact_threshold_n"] = c.number(task["contact_threshold_n"], "task.contact_threshold_n", nonneg=True)
    task["settling_band"] = c.number(task["settling_band"], "task.settling_band", positive=True)
    fail = c.section(task["failure"], "task.failure", FAILURE_KEYS)
    for key in FAILURE_KEYS:
        fail[key] = c.number(fail[key], f"task.failure.{key}", nonneg=True, allow_none=True)
    if fail["saturation_fraction_max"] is not None and fail["saturation_fraction_max"] > 1:
        frac = fail["saturation_fraction_max"]
        c.fail("task.failure.saturation_fraction_max", f"expected a fraction in [0, 1], got {frac}")
    task["failure"] = fail
    top["task"] = task

    scenario = Scenario(file=file, resolved=top, base_dir=base_dir)
    # Build once now: constructor-level checks (gains SPD, reference shapes, frames) surface here.
    # The (never run) result is kept for the first run_scenario, so expensive constructors
    # (a controller that learns from demonstrations) do not run twice.
    object.__setattr__(scenario, "_prebuilt", build(scenario, _robot=robot))
    return scenario


def _load_robot(c: _Checker, cfg: dict, base_dir: Path) -> RobotModel:
    if (cfg["name"] is None) == (cfg["urdf"] is None):
        c.fail("robot", "give exactly one of robot.name (a known robot) or robot.urdf (a file path)")
    if cfg["tool_frame"] is not None:
        c.string(cfg["tool_frame"], "robot.tool_frame")
    gravity = c.vector(cfg["gravity_mps2"], "robot.gravity_mps2", 3)
    cfg["gravity_mps2"] = gravity
    if cfg["urdf"] is not None:
        c.string(cfg["urdf"], "robot.urdf")
        path = Path(cfg["urdf"])
        if not path.is_absolute():
            path = (base_dir / path).resolve()
        if not path.is_file():
            c.fail("robot.urdf", f"URDF file not found: {path}")
        source, where = str(path), "robot.urdf"
        cfg["urdf"] = str(path)  # resolved: summary.json stays usable from any directory
    else:
        source, where = c.string(cfg["name"], "robot.name"), "robot.name"
    try:
        robot = load_robot(source, gravity_mps2=gravity)
    except ModelError as exc:
        c.fail(where, str(exc))
    if cfg["armature_kgm2"] is not None:
        # reflected rotor inertia: part of the robot, so the nominal model and the plant share it
        cfg["armature_kgm2"] = c.vector(cfg["armature_kgm2"], "robot.armature_kgm2", robot.nv, allow_scalar=True)
        try:
            robot = robot.with_armature(cfg["armature_kgm2"])
        except ModelError as exc:
            c.fail("robot.armature_kgm2", str(exc))
    if cfg["tool_frame"] is not None:
        try:
            robot.frame_id(cfg["tool_frame"])
        except ModelError as exc:
            c.fail("robot.tool_frame", str(exc))
        object.__setattr__(robot, "tool_frame", cfg["tool_frame"])
    return robot


def _validate_perturbation(c: _Checker, value, path: str, nb: int) -> dict:
    p = c.section(value, path, PERTURBATION_KEYS)
    for key in ("mass_scale", "mass_offset_kg", "inertia_scale"):
        p[key] = c.vector(p[key], f"{path}.{key}", nb, allow_scalar=True)
    com = p["com_offset_m"]
    if isinstance(com, list) and com and isinstance(com[0], list):
        if len(com) != nb or any(len(row) != 3 for row in com):
            c.fail(f"{path}.com_offset_m", f"expected a number, 3 values, or {nb} rows of 3 values")
        p["com_offset_m"] = [c.vector(row, f"{path}.com_offset_m", 3) for row in com]
    elif isinstance(com, list):
        p["com_offset_m"] = c.vector(com, f"{path}.com_offset_m", 3)
    else:
        p["com_offset_m"] = c.number(com, f"{path}.com_offset_m")
    return p


def _validate_friction(c: _Checker, value, path: str, nv: int) -> dict:
    if not isinstance(value, dict) or "kind" not in value:
        c.fail(path, "expected a mapping with 'kind' (none, viscous_coulomb, exponential) and its parameters")
    params = {k: v for k, v in value.items() if k != "kind"}
    try:
        friction_from_config(value["kind"], nv, params)
    except ImpctlError as exc:
        c.fail(path, str(exc))
    return dict(value)


def _validate_plant(c: _Checker, value, robot: RobotModel, nb: int) -> dict:
    p = c.section(value, "plant", PLANT_KEYS)
    p["perturbation"] = _validate_perturbation(c, p["perturbation"], "plant.perturbation", nb)
    if p["payload"] is not None:
        pay = c.section(p["payload"], "plant.payload", PAYLOAD_KEYS)
        c.string(pay["frame"], "plant.payload.frame")
        try:
            robot.frame_id(pay["frame"])
        except ModelError as exc:
            c.fail("plant.payload.frame", str(exc))
        pay["mass_kg"] = c.number(pay["mass_kg"], "plant.payload.mass_kg", nonneg=True)
        pay["com_m"] = c.vector(pay["com_m"], "plant.payload.com_m", 3)
        inertia = pay["inertia_kgm2"]
        if not isinstance(inertia, list) or len(inertia) != 3:
            c.fail("plant.payload.inertia_kgm2", "expected a 3x3 matrix (3 rows of 3 numbers)")
        pay["inertia_kgm2"] = [c.vector(row, "plant.payload.inertia_kgm2", 3) for row in inertia]
        p["payload"] = pay
    if p["friction"] is not None:
        p["friction"] = _validate_friction(c, p["friction"], "plant.friction", robot.nv)
    tl = p["torque_limits"]
    if isinstance(tl, str):
        c.string(tl, "plant.torque_limits", ("urdf", "none"))
    else:
        p["torque_limits"] = c.vector(tl, "plant.torque_limits", robot.nv)
        if min(p["torque_limits"]) <= 0:
            c.fail("plant.torque_limits", "limits must be > 0 N·m")
    s = c.section(p["sensors"], "plant.sensors", SENSOR_KEYS)
    for key in ("joint_position_noise_rad", "joint_velocity_noise_radps", "force_noise_n"):
        s[key] = c.number(s[key], f"plant.sensors.{key}", nonneg=True)
    c.string(s["force_noise"], "plant.sensors.force_noise", ("gaussian", "uniform"))
    s["force_cutoff_hz"] = c.number(
        s["force_cutoff_hz"], "plant.sensors.force_cutoff_hz", positive=True, allow_none=True
    )
    p["sensors"] = s
    return p


def _validate_environment(c: _Checker, value) -> dict:
    if value is None or value == {}:
        value = {"kind": "free"}
    if not isinstance(value, dict):
        c.fail("environment", f"expected a mapping, got {_describe(value)}")
    if "kind" not in value and value:
        c.fail("environment.kind", f"required key is missing; accepted: {', '.join(ENV_KINDS)}")
    kind = value.get("kind", "free")
    c.string(kind, "environment.kind", ENV_KINDS)
    env = c.section(value, "environment", ENV_KEYS[kind])
    if kind == "force_pulses":
        if not isinstance(env["pulses"], list) or not env["pulses"]:
            c.fail(
                "environment.pulses",
                f"expected a list of pulses {{t_on_s, t_off_s, force_n}}, got {_describe(env['pulses'])}",
            )
        pulses = []
        for i, pulse in enumerate(env["pulses"]):
            where = f"environment.pulses[{i}]"
            p = c.section(pulse, where, PULSE_KEYS)
            p["t_on_s"] = c.number(p["t_on_s"], f"{where}.t_on_s", nonneg=True)
            p["t_off_s"] = c.number(p["t_off_s"], f"{where}.t_off_s", positive=True)
            if not p["t_off_s"] > p["t_on_s"]:
                c.fail(f"{where}.t_off_s", f"must be after t_on_s ({p['t_on_s']} s), got {p['t_off_s']}")
            p["force_n"] = c.vector(p["force_n"], f"{where}.force_n", 3)
            pulses.append(p)
        env["pulses"] = pulses
        return env
    if kind == "varying_plane":
        env["stiffness_npm"] = c.vector(env["stiffness_npm"], "environment.stiffness_npm")
        if not env["stiffness_npm"] or min(env["stiffness_npm"]) <= 0:
            c.fail("environment.stiffness_npm", "expected one or more stiffness values > 0 N/m")
        n_b = len(env["stiffness_npm"]) - 1
        env["boundaries_m"] = c.vector(env["boundaries_m"], "environment.boundaries_m", n_b)
        if any(b1 <= b0 for b0, b1 in zip(env["boundaries_m"], env["boundaries_m"][1:])):
            c.fail("environment.boundaries_m", f"boundaries must increase, got {env['boundaries_m']}")
        env["along"] = c.vector(env["along"], "environment.along", 3)
    for key in ("stiffness_npm", "mass_kg", "contact_stiffness_npm"):
        if key in env and kind != "varying_plane":
            env[key] = c.number(env[key], f"environment.{key}", positive=True)
    for key in ("damping_nspm", "contact_damping_nspm"):
        if key in env:
            env[key] = c.number(env[key], f"environment.{key}", nonneg=True)
    if kind != "free":
        env["normal"] = c.vector(env["normal"], "environment.normal", 3)
        if not np.linalg.norm(env["normal"]) > 0:
            c.fail("environment.normal", "must be a non-zero vector")
        if (env["point_m"] is None) == (env["point_offset_m"] is None):
            c.fail(
                "environment",
                "give exactly one of point_m (world, m) or point_offset_m (from the initial tool position, m)",
            )
        for key in ("point_m", "point_offset_m"):
            if env[key] is not None:
                env[key] = c.vector(env[key], f"environment.{key}", 3)
        scale = c.vector(env["per_trial_stiffness_scale"], "environment.per_trial_stiffness_scale", 2)
        if not 0 < scale[0] <= scale[1]:
            c.fail(
                "environment.per_trial_stiffness_scale",
                f"expected [low, high] with 0 < low <= high, got {scale}",
            )
        env["per_trial_stiffness_scale"] = scale
    return env


def _check_params(c: _Checker, cls, params: dict, path: str) -> None:
    """Keys of ``params`` against the constructor keywords of ``cls`` (after ``context``)."""
    sig = inspect.signature(cls.__init__)
    accepted = [n for n, p in list(sig.parameters.items())[2:] if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]
    unknown = sorted(set(params) - set(accepted))
    if unknown:
        c.fail(
            f"{path}.{unknown[0]}",
            f"unknown parameter of {cls.registered_name!r}; accepted: {', '.join(accepted)}",
        )
    for name in accepted:
        p = sig.parameters[name]
        if p.default is inspect.Parameter.empty and name not in params:
            c.fail(f"{path}.{name}", f"required parameter of {cls.registered_name!r} is missing")


# --- building objects -----------------------------------------------------------------------------
@dataclass
class Experiment:
    """Everything built from a scenario, ready to run."""

    scenario: Scenario
    robot: RobotModel  # the nominal model (as loaded)
    plant_robot: RobotModel  # the plant's true model
    controller_model: RobotModel | None
    simulator: Simulator
    reference: Any
    controller: Any
    learner: Any
    q0: np.ndarray
    v0: np.ndarray | None
    tool_position0_m: np.ndarray
    stiffness_scale_range: tuple[float, float]


def _perturb(robot: RobotModel, p: dict, name: str) -> RobotModel:
    com = p["com_offset_m"]
    com = np.asarray(com, dtype=float)
    return robot.perturbed(
        mass_scale=np.asarray(p["mass_scale"]),
        mass_offset_kg=np.asarray(p["mass_offset_kg"]),
        com_offset_m=com,
        inertia_scale=np.asarray(p["inertia_scale"]),
        name=name,
    )


def take_prebuilt(scenario: Scenario) -> Experiment:
    """The experiment built during validation (once), else a fresh :func:`build`."""
    exp = scenario.__dict__.pop("_prebuilt", None)
    return exp if exp is not None else build(scenario)


def build(scenario: Scenario, *, _robot: RobotModel | None = None) -> Experiment:
    """Build robot, plant, environment, simulator, reference, controller and learner."""
    r = scenario.resolved
    c = _Checker(scenario.file)
    robot = _robot
    if robot is None:
        robot = _load_robot(c, dict(r["robot"]), scenario.base_dir)
    q0 = np.asarray(r["robot"]["q0"], dtype=float)
    v0 = None if r["robot"]["v0"] is None else np.asarray(r["robot"]["v0"], dtype=float)
    try:
        from .dynamics import RobotDynamics

        tool0 = RobotDynamics(robot).frame_placement(q0, robot.tool_frame).translation_m
    except ImpctlError as exc:
        c.fail("robot.q0", str(exc))

    # plant: the truth
    pl = r["plant"]
    try:
        plant_robot = _perturb(robot, pl["perturbation"], f"{robot.name} (plant)")
    except ModelError as exc:
        c.fail("plant.perturbation", str(exc))
    if pl["payload"] is not None:
        pay = pl["payload"]
        try:
            plant_robot = plant_robot.with_payload(
                Payload(pay["frame"], pay["mass_kg"], tuple(pay["com_m"]), tuple(map(tuple, pay["inertia_kgm2"])))
            )
        except ModelError as exc:
            c.fail("plant.payload", str(exc))
    friction = None
    if pl["friction"] is not None:
        cfg = pl["friction"]
        friction = friction_from_config(cfg["kind"], robot.nv, {k: v for k, v in cfg.items() if k != "kind"})
    limits = None
    if pl["torque_limits"] == "urdf":
        limits = robot.effort_limit
        if not np.all(limits > 0):
            limits = None
    elif pl["torque_limits"] != "none":
        limits = np.asarray(pl["torque_limits"], dtype=float)
    plant = Plant(plant_robot, friction=friction, torque_limit_nm=limits, contact_frame=robot.tool_frame)

    env_cfg = r["environment"]
    env = _build_environment(env_cfg, tool0)
    sim_cfg = r["simulation"]
    s = pl["sensors"]
    simulator = Simulator(
        plant,
        env,
        physics_dt_s=sim_cfg["physics_dt_s"],
        control_dt_s=sim_cfg["control_dt_s"],
        integrator=sim_cfg["integrator"],
        joint_sensor=JointStateSensor(
            robot.nq, robot.nv, s["joint_position_noise_rad"], s["joint_velocity_noise_radps"]
        ),
        force_sensor=ForceTorqueSensor(
            s["force_noise_n"], s["force_noise"], s["force_cutoff_hz"], sim_cfg["control_dt_s"]
        ),
        velocity_bound_radps=sim_cfg["velocity_bound_radps"],
    )

    # reference
    reference = _build_reference(c, r["reference"], q0, tool0)

    # controller: only the granted model
    ctrl = r["controller"]
    cls = registry.lookup("controller", ctrl["type"])
    src = ctrl["model"]
    ctrl_friction = None
    if src == "nominal":
        ctrl_model = robot
    elif src == "perturbed":
        try:
            ctrl_model = _perturb(robot, ctrl["model_perturbation"], f"{robot.name} (controller)")
        except ModelError as exc:
            c.fail("controller.model_perturbation", str(exc))
    elif src == "none":
        ctrl_model = None
    else:
        ctrl_model, ctrl_friction = _load_identified(c, src[len("identified:") :], robot, scenario.base_dir)
    if ctrl_model is None and cls.requires_model:
        c.fail("controller.model", f"controller {ctrl['type']!r} needs a model; got 'none'")
    if ctrl["friction"] is not None:
        cfg = ctrl["friction"]
        ctrl_friction = friction_from_config(cfg["kind"], robot.nv, {k: v for k, v in cfg.items() if k != "kind"})
    if reference.space != cls.reference_space:
        c.fail(
            "reference.space",
            f"controller {ctrl['type']!r} expects a {cls.reference_space} reference, got {reference.space}",
        )
    expected_dim = robot.nq if reference.space == "joint" else 3
    if reference.dim != expected_dim:
        what = f"{robot.nq} joint positions (rad)" if reference.space == "joint" else "3 tool coordinates (m)"
        c.fail(
            "reference", f"a {reference.space} reference for {robot.name} needs {what}, got dimension {reference.dim}"
        )
    n_steps = int(round(sim_cfg["duration_s"] / sim_cfg["control_dt_s"]))
    context = ControllerContext(
        model=ctrl_model,
        friction=ctrl_friction,
        control_dt_s=sim_cfg["control_dt_s"],
        tool_frame=robot.tool_frame,
        reference=reference,
        duration_s=sim_cfg["duration_s"],
        n_steps=n_steps,
        nq=robot.nq,
        nv=robot.nv,
        q0=q0,
        kinematics=robot,
        rng=np.random.default_rng([scenario.seed, 0xC7A1]),
    )
    controller = _construct(c, cls, context, ctrl["params"], "controller.params")

    learner = None
    if r["learner"] is not None:
        lrn = r["learner"]
        lcls = registry.lookup("learner", lrn["type"])
        lctx = LearnerContext(
            model=ctrl_model,
            control_dt_s=sim_cfg["control_dt_s"],
            n_steps=n_steps,
            nq=robot.nq,
            nv=robot.nv,
            reference=reference,
            tool_frame=robot.tool_frame,
            duration_s=sim_cfg["duration_s"],
            rng=np.random.default_rng([scenario.seed, 0xC0FFEE]),
        )
        learner = _construct(c, lcls, lctx, lrn["params"], "learner.params")
    scale = tuple(env_cfg.get("per_trial_stiffness_scale", [1.0, 1.0]))
    return Experiment(
        scenario,
        robot,
        plant_robot,
        ctrl_model,
        simulator,
        reference,
        controller,
        learner,
        q0,
        v0,
        tool0,
        scale,
    )


def _construct(c: _Checker, cls, context, params: dict, path: str):
    try:
        return cls(context, **params)
    except InvalidGains as exc:
        # gain messages start with their key path ("controller.params.stiffness: ...")
        msg = str(exc)
        head, sep, rest = msg.partition(": ")
        if msg.startswith(path) and sep and " " not in head:
            c.fail(head, rest)
        c.fail(path, msg)
    except (ImpctlError, TypeError, ValueError) as exc:
        c.fail(path, f"{cls.registered_name!r} rejected its parameters: {exc}")


def _build_environment(env: dict, tool0: np.ndarray):
    kind = env["kind"]
    if kind == "free":
        return FreeSpace()
    if kind == "force_pulses":
        return ForcePulses([(p["t_on_s"], p["t_off_s"], p["force_n"]) for p in env["pulses"]])
    point = np.asarray(env["point_m"]) if env["point_m"] is not None else tool0 + np.asarray(env["point_offset_m"])
    if kind == "plane":
        return SpringDamperPlane(env["stiffness_npm"], env["damping_nspm"], point, env["normal"])
    if kind == "varying_plane":
        return VaryingStiffnessPlane(env["stiffness_npm"], env["boundaries_m"], env["along"], env["damping_nspm"],
                                     point, env["normal"])
    return MassSpringDamperPlane(
        env["mass_kg"],
        env["stiffness_npm"],
        env["damping_nspm"],
        point,
        env["normal"],
        env["contact_stiffness_npm"],
        env["contact_damping_nspm"],
    )


def _resolve_current(value, current: np.ndarray):
    return current.copy() if isinstance(value, str) and value == "current" else value


def _build_reference(c: _Checker, cfg: dict, q0: np.ndarray, tool0: np.ndarray):
    params = {k: v for k, v in cfg.items() if k != "kind"}
    space = params.get("space", "joint")
    current = tool0 if space == "cartesian" else q0
    for key in ("start", "q0", "position"):
        if key in params:
            params[key] = _resolve_current(params[key], current)
    if "offset" in params:
        offset = params.pop("offset")
        if "goal" in params:
            c.fail("reference.offset", "give either goal or offset, not both")
        if "start" not in params:
            c.fail("reference.offset", "needs reference.start (a position or 'current')")
        start = np.asarray(params["start"], dtype=float)
        try:
            offset_arr = np.asarray(offset, dtype=float)
        except (TypeError, ValueError):
            c.fail("reference.offset", f"expected {start.size} numbers, got {_describe(offset)}")
        if offset_arr.shape != start.shape:
            c.fail("reference.offset", f"expected {start.size} values like reference.start, got {offset_arr.size}")
        params["goal"] = start + offset_arr
    try:
        return reference_from_config(cfg["kind"], **params)
    except (ImpctlError, TypeError, ValueError) as exc:
        c.fail("reference", str(exc))


def _load_identified(c: _Checker, path_text: str, robot: RobotModel, base_dir: Path):
    path = Path(path_text)
    if not path.is_absolute():
        path = (base_dir / path) if (base_dir / path).exists() else path
    if not path.is_file():
        c.fail("controller.model", f"identified model file not found: {path_text}")
    try:
        from .identification.model_file import load_identified_model
    except ImportError:
        c.fail("controller.model", "identified models need impctl.identification, which is not available")
    try:
        return load_identified_model(path, robot)
    except ImpctlError as exc:
        c.fail("controller.model", str(exc))


def make_stop_rule(scenario: Scenario) -> StopRule:
    lrn = scenario.resolved["learner"]
    stop = lrn["stop"]
    return StopRule(
        max_trials=lrn["trials"],
        metric=stop["metric"],
        tolerance=stop["tolerance"],
        patience=stop["patience"],
    )
