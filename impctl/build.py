"""A scenario value → the objects that run it: robot, plant, environment, simulator, reference,
controller (with only the model it is granted) and learner.

:func:`build` is the explicit step; :func:`check` performs the checks that need the robot
(joint counts, frames, masses staying positive, reference sizes, the components' own
parameter checks) without the expensive parts (a controller that learns from demonstrations in
its constructor checks its parameters only, see ``Controller.check_params``). ``impctl
validate`` is :func:`impctl.loading.load_scenario` + :func:`check`.

Every failure is one :class:`ScenarioError` naming the scenario's file and the key path.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from . import registry
from .actuators import ActuatorParameters, actuators_from_config
from .controllers.base import ControllerContext, KinematicsOnlyModel
from .exceptions import ImpctlError, InvalidGains, ModelError, ScenarioError
from .friction import FrictionModel, friction_from_config
from .learning.base import LearnerContext
from .learning.runner import StopRule
from .model import Payload, RobotModel, load_robot
from .references import REFERENCE_KINDS, Reference, reference_from_config
from .schema import Scenario
from .schema.components import reference_keywords
from .schema.sections import CURRENT_KEYS, ENVIRONMENT_KINDS, Perturbation, Plant, Robot
from .schema.types import FrozenDict, describe, thaw
from .sim.actuators import Actuator
from .sim.contact import (
    ForcePulses,
    FreeSpace,
    HuntCrossleyPlane,
    MassSpringDamperPlane,
    SpringDamperPlane,
    VaryingStiffnessPlane,
)
from .sim.flexible import FlexibleJointPlant
from .sim.plant import Plant as PlantModel
from .sim.sensors import ForceTorqueSensor, JointStateSensor
from .sim.simulator import Simulator


class _Where:
    """Failures of one scenario file as ScenarioErrors."""

    def __init__(self, file: str | None):
        self.file = file

    def fail(self, path: str, message: str) -> NoReturn:
        raise ScenarioError(message, file=self.file, key_path=path or None)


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


# --- robot and plant ------------------------------------------------------------------------------
def robot_model(w: _Where, cfg: Robot) -> RobotModel:
    """The robot of ``cfg`` (name or URDF, gravity, armature, tool frame), checked."""
    if cfg.urdf is not None:
        path = Path(cfg.urdf)
        if not path.is_file():
            w.fail("robot.urdf", f"URDF file not found: {path}")
        source, where = str(path), "robot.urdf"
    else:
        source, where = str(cfg.name), "robot.name"
    try:
        robot = load_robot(source, gravity_mps2=list(cfg.gravity_mps2))
    except ModelError as exc:
        w.fail(where, str(exc))
    if cfg.armature_kgm2 is not None:
        # reflected rotor inertia: part of the robot, so the nominal model and the plant share it
        arm = cfg.armature_kgm2
        if isinstance(arm, tuple) and len(arm) != robot.nv:
            w.fail("robot.armature_kgm2", f"expected {robot.nv} values, got {len(arm)}")
        try:
            robot = robot.with_armature(list(arm) if isinstance(arm, tuple) else arm)
        except ModelError as exc:
            w.fail("robot.armature_kgm2", str(exc))
    if cfg.tool_frame is not None:
        try:
            robot.frame_id(cfg.tool_frame)
        except ModelError as exc:
            w.fail("robot.tool_frame", str(exc))
        object.__setattr__(robot, "tool_frame", cfg.tool_frame)
    return robot


def initial_state(w: _Where, cfg: Robot, robot: RobotModel) -> tuple[np.ndarray, np.ndarray | None]:
    if cfg.q0 == "home":
        q0 = np.array(robot.q_home, dtype=float)
    else:
        if len(cfg.q0) != robot.nq:
            w.fail("robot.q0", f"expected {robot.nq} values, got {len(cfg.q0)}")
        q0 = np.asarray(cfg.q0, dtype=float)
    v0 = None
    if cfg.v0 is not None:
        if len(cfg.v0) != robot.nv:
            w.fail("robot.v0", f"expected {robot.nv} values, got {len(cfg.v0)}")
        v0 = np.asarray(cfg.v0, dtype=float)
    return q0, v0


def _per_body(w: _Where, value: Any, path: str, nb: int) -> np.ndarray:
    if isinstance(value, tuple) and len(value) != nb:
        w.fail(path, f"expected {nb} values, got {len(value)}")
    return np.asarray(value, dtype=float)


def perturbed(w: _Where, robot: RobotModel, p: Perturbation, path: str, name: str) -> RobotModel:
    """``robot`` with the perturbation ``p`` of its inertial parameters (the plant's truth, or a
    controller's wrong model)."""
    nb = robot.model.njoints - 1
    com = p.com_offset_m
    if isinstance(com, tuple) and com and isinstance(com[0], tuple) and len(com) != nb:
        w.fail(f"{path}.com_offset_m", f"expected a number, 3 values, or {nb} rows of 3 values")
    try:
        return robot.perturbed(
            mass_scale=_per_body(w, p.mass_scale, f"{path}.mass_scale", nb),
            mass_offset_kg=_per_body(w, p.mass_offset_kg, f"{path}.mass_offset_kg", nb),
            com_offset_m=np.asarray(com, dtype=float),
            inertia_scale=_per_body(w, p.inertia_scale, f"{path}.inertia_scale", nb),
            name=name,
        )
    except ModelError as exc:
        w.fail(path, str(exc))


def check_mass_matrix(w: _Where, robot: RobotModel, q: np.ndarray, path: str, where: str = "robot.q0") -> None:
    """Refuse a model whose joint-space mass matrix M(q) is not positive definite at ``q`` (a
    perturbation that scales an inertia to almost nothing: NaN or a blow-up at the first step).
    Criterion: smallest eigenvalue > 1e-12 × largest (the relative precision left to a solve)."""
    import pinocchio as pin

    M = pin.crba(robot.model, robot.create_data(), np.asarray(q, dtype=float))
    M = np.triu(M) + np.triu(M, 1).T
    lam = np.linalg.eigvalsh(M)
    if not (np.all(np.isfinite(lam)) and lam[0] > 1e-12 * max(lam[-1], 1e-300)):
        w.fail(path, f"the mass matrix of {robot.name} at {where} is not positive definite (eigenvalues "
                     f"{lam[0]:.3g} .. {lam[-1]:.3g} kg·m²); check the inertia scales, masses and payload")


def friction_model(w: _Where, cfg: FrozenDict | None, path: str, nv: int) -> FrictionModel | None:
    if cfg is None:
        return None
    params = {k: v for k, v in thaw(cfg).items() if k != "kind"}
    try:
        return friction_from_config(cfg["kind"], nv, params)
    except ImpctlError as exc:
        w.fail(path, str(exc))


def plant_parts(
    w: _Where, cfg: Plant, robot: RobotModel
) -> tuple[RobotModel, FrictionModel | None, np.ndarray | None]:
    """The plant's true robot (perturbation, payload), its friction and torque limits (N·m)."""
    truth = perturbed(w, robot, cfg.perturbation, "plant.perturbation", f"{robot.name} (plant)")
    if cfg.payload is not None:
        pay = cfg.payload
        try:
            robot.frame_id(pay.frame)
        except ModelError as exc:
            w.fail("plant.payload.frame", str(exc))
        try:
            truth = truth.with_payload(Payload(pay.frame, pay.mass_kg, tuple(pay.com_m), pay.inertia_kgm2))
        except ModelError as exc:
            w.fail("plant.payload", str(exc))
    friction = friction_model(w, cfg.friction, "plant.friction", robot.nv)
    if cfg.sensors.joint_velocity == "differentiated" and robot.nq != robot.nv:
        w.fail("plant.sensors.joint_velocity",
               f"differentiated needs nq = nv; {robot.name} has nq={robot.nq}, nv={robot.nv}")
    limits: np.ndarray | None = None
    if cfg.torque_limits == "urdf":
        limits = robot.effort_limit
        if not np.all(limits > 0):
            limits = None
    elif cfg.torque_limits != "none":
        if len(cfg.torque_limits) != robot.nv:
            w.fail("plant.torque_limits", f"expected {robot.nv} values, got {len(cfg.torque_limits)}")
        limits = np.asarray(cfg.torque_limits, dtype=float)
    return truth, friction, limits


def actuator_parameters(w: _Where, cfg: Plant, robot: RobotModel) -> ActuatorParameters | None:
    """``plant.transmission`` / ``plant.motor`` per joint (None: rigid joints); errors name the key."""
    if cfg.transmission is None:
        return None
    if robot.nq != robot.nv:
        w.fail("plant.transmission", f"{robot.name} has nq != nv: only revolute/prismatic joints can be elastic")
    trans = {k: v for k, v in cfg.transmission.model_dump().items() if v is not None}
    motor = None if cfg.motor is None else {k: v for k, v in cfg.motor.model_dump().items() if v is not None}
    try:
        return actuators_from_config(trans, motor, robot.nv)
    except ImpctlError as exc:
        head, sep, rest = str(exc).partition(": ")
        w.fail(head if sep and head.startswith("plant.") else "plant", rest if sep else str(exc))


# --- environment and reference --------------------------------------------------------------------
def environment_model(env: Any, tool0: np.ndarray) -> Any:
    kind = env.kind
    assert kind in ENVIRONMENT_KINDS
    if kind == "free":
        return FreeSpace()
    if kind == "force_pulses":
        return ForcePulses([(p.t_on_s, p.t_off_s, list(p.force_n)) for p in env.pulses])
    point = np.asarray(env.point_m) if env.point_m is not None else tool0 + np.asarray(env.point_offset_m)
    normal = list(env.normal)
    if kind == "plane":
        if env.contact_model == "hunt_crossley":
            return HuntCrossleyPlane(env.stiffness_npm, env.hc_damping_spm, point, normal, exponent=env.exponent)
        return SpringDamperPlane(env.stiffness_npm, env.damping_nspm, point, normal)
    if kind == "varying_plane":
        return VaryingStiffnessPlane(list(env.stiffness_npm), list(env.boundaries_m), list(env.along),
                                     env.damping_nspm, point, normal)
    return MassSpringDamperPlane(
        env.mass_kg,
        env.stiffness_npm,
        env.damping_nspm,
        point,
        normal,
        env.contact_stiffness_npm,
        env.contact_damping_nspm,
    )


def reference_model(w: _Where, cfg: Mapping[str, Any], q0: np.ndarray, tool0: np.ndarray) -> Reference:
    params = {k: v for k, v in thaw(cfg).items() if k != "kind"}
    defaults = {k.name: k.default for k in reference_keywords(cfg["kind"], cfg)}
    space = params.get("space", defaults.get("space", "joint"))  # a circle is cartesian by default
    current = tool0 if space == "cartesian" else q0
    for key in CURRENT_KEYS:
        if key in params and isinstance(params[key], str) and params[key] == "current":
            params[key] = current.copy()
        elif isinstance(params.get(key), list) and len(params[key]) != current.size:
            what = "tool coordinates (m)" if space == "cartesian" else "joint positions (rad)"
            w.fail(f"reference.{key}",
                   f"a {space} reference needs {current.size} {what}, got {len(params[key])} values")
    if "offset" in params:
        offset = params.pop("offset")
        start = np.asarray(params["start"], dtype=float)
        try:
            offset_arr = np.asarray(offset, dtype=float)
        except (TypeError, ValueError):
            w.fail("reference.offset", f"expected {start.size} numbers, got {describe(offset)}")
        if offset_arr.shape != start.shape:
            w.fail("reference.offset", f"expected {start.size} values like reference.start, got {offset_arr.size}")
        params["goal"] = start + offset_arr
    try:
        if cfg["kind"] in REFERENCE_KINDS:
            return reference_from_config(cfg["kind"], **params)
        return registry.lookup("reference", cfg["kind"])(**params)  # a third-party kind (entry point)
    except (ImpctlError, TypeError, ValueError) as exc:
        w.fail("reference", str(exc))


def _load_identified(w: _Where, path_text: str, robot: RobotModel) -> tuple[RobotModel, Any]:
    path = Path(path_text)
    if not path.is_file():
        w.fail("controller.model", f"identified model file not found: {path_text}")
    from .identification.model_file import load_identified_model

    try:
        return load_identified_model(path, robot)
    except ImpctlError as exc:
        w.fail("controller.model", str(exc))


# --- the whole experiment -------------------------------------------------------------------------
@dataclass
class _Parts:
    robot: RobotModel
    q0: np.ndarray
    v0: np.ndarray | None
    tool0: np.ndarray
    plant_robot: RobotModel
    plant_friction: FrictionModel | None
    torque_limits: np.ndarray | None
    reference: Reference
    controller_cls: Any
    controller_context: ControllerContext
    controller_model: RobotModel | None
    actuators: ActuatorParameters | None
    learner_cls: Any
    learner_context: LearnerContext | None


def _parts(scenario: Scenario) -> _Parts:
    w = _Where(scenario.source)
    robot = robot_model(w, scenario.robot)
    q0, v0 = initial_state(w, scenario.robot, robot)
    try:
        from .dynamics import RobotDynamics

        tool0 = RobotDynamics(robot).frame_placement(q0, robot.tool_frame).translation_m
    except ImpctlError as exc:
        w.fail("robot.q0", str(exc))
    plant_robot, plant_friction, limits = plant_parts(w, scenario.plant, robot)
    check_mass_matrix(w, plant_robot, q0, "plant")
    actuators = actuator_parameters(w, scenario.plant, robot)
    reference = reference_model(w, scenario.reference, q0, tool0)

    # controller: only the granted model
    ctrl = scenario.controller
    cls = registry.lookup("controller", ctrl.type)
    src = ctrl.model
    ctrl_friction = None
    ctrl_model: RobotModel | None
    if src == "nominal":
        ctrl_model = robot
    elif src == "perturbed":
        ctrl_model = perturbed(w, robot, ctrl.model_perturbation, "controller.model_perturbation",
                               f"{robot.name} (controller)")
        check_mass_matrix(w, ctrl_model, q0, "controller.model_perturbation")
    elif src == "none":
        ctrl_model = None
    else:
        ctrl_model, ctrl_friction = _load_identified(w, src[len("identified:") :], robot)
    if ctrl_model is None and cls.requires_model:
        w.fail("controller.model", f"controller {ctrl.type!r} needs a model; got 'none'")
    if ctrl.friction is not None:
        ctrl_friction = friction_model(w, ctrl.friction, "controller.friction", robot.nv)
    if reference.space != cls.reference_space:
        w.fail(
            "reference.space",
            f"controller {ctrl.type!r} expects a {cls.reference_space} reference, got {reference.space}",
        )
    expected_dim = robot.nq if reference.space == "joint" else 3
    if reference.dim != expected_dim:
        what = f"{robot.nq} joint positions (rad)" if reference.space == "joint" else "3 tool coordinates (m)"
        w.fail(
            "reference", f"a {reference.space} reference for {robot.name} needs {what}, got dimension {reference.dim}"
        )
    sim = scenario.simulation
    n_steps = int(round(sim.duration_s / sim.control_dt_s))
    context = ControllerContext(
        model=ctrl_model,
        friction=ctrl_friction,
        control_dt_s=sim.control_dt_s,
        tool_frame=robot.tool_frame,
        reference=reference,
        duration_s=sim.duration_s,
        n_steps=n_steps,
        nq=robot.nq,
        nv=robot.nv,
        q0=q0,
        kinematics=KinematicsOnlyModel(robot),
        rng=np.random.default_rng([scenario.seed, 0xC7A1]),
        actuators=actuators,  # the datasheet values (Huang & Chien assume J, B, K, H known)
    )
    lcls = None
    lctx = None
    if scenario.learner is not None:
        lcls = registry.lookup("learner", scenario.learner.type)
        _check_contract(w, lcls, scenario.learner.type, cls, ctrl.type)
        lctx = LearnerContext(
            model=ctrl_model,
            control_dt_s=sim.control_dt_s,
            n_steps=n_steps,
            nq=robot.nq,
            nv=robot.nv,
            reference=reference,
            tool_frame=robot.tool_frame,
            duration_s=sim.duration_s,
            rng=np.random.default_rng([scenario.seed, 0xC0FFEE]),
        )
    return _Parts(robot, q0, v0, tool0, plant_robot, plant_friction, limits, reference, cls, context, ctrl_model,
                  actuators, lcls, lctx)


def _check_contract(w: _Where, lcls: type, lname: str, ccls: type, cname: str) -> None:
    """The learner's contract with the controller (``Learner.requires``, ``Learner.needs_logged``)."""
    missing = [p.__name__ for p in getattr(lcls, "requires", ()) if not issubclass(ccls, p)]
    if missing:
        w.fail("learner.type", f"learner {lname!r} needs a controller that is {', '.join(missing)} "
                               f"(impctl.controllers.base); controller {cname!r} is not")
    roles = {entry.role for entry in getattr(ccls, "logged", ())}
    absent = [r for r in getattr(lcls, "needs_logged", ()) if r not in roles]
    if absent:
        w.fail("learner.type", f"learner {lname!r} needs a controller that logs {', '.join(absent)} "
                               f"(impctl.logged); controller {cname!r} does not")


def _component_errors(w: _Where, cls: type, path: str, call: Any) -> Any:
    try:
        return call()
    except ScenarioError as exc:
        # a component's own ScenarioError names its key path; it lacks only the file
        raise ScenarioError(exc.bare_message, file=w.file, key_path=exc.key_path or path) from None
    except InvalidGains as exc:
        # gain messages start with their key path ("controller.params.stiffness: ...")
        msg = str(exc)
        head, sep, rest = msg.partition(": ")
        if msg.startswith(path) and sep and " " not in head:
            w.fail(head, rest)
        w.fail(path, msg)
    except (ImpctlError, TypeError, ValueError) as exc:
        w.fail(path, f"{getattr(cls, 'registered_name', cls.__name__)!r} rejected its parameters: {exc}")


def check(scenario: Scenario) -> None:
    """The checks that need the robot, without building the expensive parts; ScenarioError otherwise."""
    w = _Where(scenario.source)
    p = _parts(scenario)
    params = thaw(scenario.controller.params)
    _component_errors(w, p.controller_cls, "controller.params",
                      lambda: p.controller_cls.check_params(p.controller_context, **params))
    if p.learner_cls is not None and scenario.learner is not None:
        lparams = thaw(scenario.learner.params)
        lcls = p.learner_cls
        _component_errors(w, lcls, "learner.params", lambda: lcls.check_params(p.learner_context, **lparams))


def build(scenario: Scenario) -> Experiment:
    """Build robot, plant, environment, simulator, reference, controller and learner."""
    w = _Where(scenario.source)
    p = _parts(scenario)
    plant: PlantModel | FlexibleJointPlant
    if p.actuators is None:
        plant = PlantModel(p.plant_robot, friction=p.plant_friction, torque_limit_nm=p.torque_limits,
                           contact_frame=p.robot.tool_frame, joint_damping=scenario.plant.joint_damping == "urdf",
                           friction_integration=scenario.simulation.friction_integration)
    else:
        plant = flexible = FlexibleJointPlant(p.plant_robot, p.actuators, friction=p.plant_friction,
                                              torque_limit_nm=p.torque_limits, contact_frame=p.robot.tool_frame)
        h_max = flexible.max_stable_step_s(p.q0)
        if scenario.simulation.physics_dt_s > h_max:
            w.fail(
                "simulation.physics_dt_s",
                f"{scenario.simulation.physics_dt_s} s is beyond RK4's stability bound {h_max:.3g} s for the "
                f"stiffest transmission/motor mode at q0; use <= {flexible.recommended_step_s(p.q0):.3g} s "
                "for accuracy",
            )
    env = environment_model(scenario.environment, p.tool0)
    sim_cfg = scenario.simulation
    pl = scenario.plant
    s = pl.sensors
    simulator = Simulator(
        plant,
        env,
        physics_dt_s=sim_cfg.physics_dt_s,
        control_dt_s=sim_cfg.control_dt_s,
        integrator=sim_cfg.integrator,
        joint_sensor=JointStateSensor(
            p.robot.nq, p.robot.nv, s.joint_position_noise_rad, s.joint_velocity_noise_radps,
            velocity=s.joint_velocity, dt_s=sim_cfg.control_dt_s, velocity_cutoff_hz=s.joint_velocity_cutoff_hz,
        ),
        force_sensor=ForceTorqueSensor(s.force_noise_n, s.force_noise, s.force_cutoff_hz, sim_cfg.control_dt_s),
        velocity_bound_radps=sim_cfg.velocity_bound_radps,
        actuator=Actuator(p.robot.nv, pl.actuation_delay_steps, pl.actuator_bandwidth_hz),
        sensing_delay_steps=pl.sensing_delay_steps,
    )
    params = thaw(scenario.controller.params)
    controller = _component_errors(w, p.controller_cls, "controller.params",
                                   lambda: p.controller_cls(p.controller_context, **params))
    learner = None
    if p.learner_cls is not None and scenario.learner is not None:
        lparams = thaw(scenario.learner.params)
        lcls = p.learner_cls
        learner = _component_errors(w, lcls, "learner.params", lambda: lcls(p.learner_context, **lparams))
    env_cfg = scenario.environment
    scale = tuple(getattr(env_cfg, "per_trial_stiffness_scale", (1.0, 1.0)))
    return Experiment(
        scenario,
        p.robot,
        p.plant_robot,
        p.controller_model,
        simulator,
        p.reference,
        controller,
        learner,
        p.q0,
        p.v0,
        p.tool0,
        (float(scale[0]), float(scale[1])),
    )


def make_stop_rule(scenario: Scenario) -> StopRule:
    lrn = scenario.learner
    assert lrn is not None
    return StopRule(
        max_trials=lrn.trials,
        metric=lrn.stop.metric,
        tolerance=lrn.stop.tolerance,
        patience=lrn.stop.patience,
    )
