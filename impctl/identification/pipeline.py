"""``impctl identify SCENARIO_OR_LOG``: data → identification → validation → files.

Layering note: this module is application-level (like the CLI): it runs the closed-loop
simulator (:mod:`impctl.sim`) and a tracking controller (:mod:`impctl.controllers.joint`) to make
data, so it imports them lazily inside functions; the rest of :mod:`impctl.identification`
does not depend on them.

:func:`identify_from_source` is the one entry point (see its docstring for the contract).
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np
import yaml

from ..exceptions import IdentificationError, ImpctlError, LogFormatError, ScenarioError
from ..friction import friction_from_config
from ..model import RobotModel, load_robot
from ..trajectory import atomic_write_text
from .data import IdentificationData, from_trajectory, load_log, save_log, simulate_inverse_dynamics
from .excitation import check_excitation, fourier_excitation, roveda_excitation
from .least_squares import FRICTION_CHOICES, METHODS, identify
from .model_file import write_model_file
from .nominal import nominal_model
from .regressor import RegressorLayout
from .report import plot_torques, validation_metrics, write_parameters, write_report

__all__ = ["identify_from_source", "check_identification_scenario", "IDENTIFICATION_KEYS", "DEFAULTS"]

_TOP_KEYS = ("name", "description", "seed", "robot", "plant", "simulation", "identification", "outputs")
_ROBOT_KEYS = ("name", "urdf", "tool_frame", "gravity_mps2", "armature_kgm2", "q0", "v0")  # as scenario.py
_PLANT_KEYS = ("perturbation", "payload", "friction", "torque_limits", "sensors")
_PERTURBATION_KEYS = ("mass_scale", "mass_offset_kg", "com_offset_m", "inertia_scale")
_SIM_KEYS = ("duration_s", "physics_dt_s", "control_dt_s", "integrator")
_OUTPUT_KEYS = ("plots", "viewer")

IDENTIFICATION_KEYS = {
    "nominal": None,
    "training": ("reference", "duration_s", "log"),
    "validation": ("reference", "duration_s", "log"),
    "data": ("source", "sample_rate_hz", "derivatives", "filter_cutoff_hz", "filter_order", "tracking"),
    "measurement": (
        "torque_noise_nm",
        "current_noise_a",
        "k_t_nmpa",
        "position_noise_rad",
        "velocity_noise_radps",
    ),
    "model": (
        "friction",
        "friction_offset",
        "armature",
        "smoothing_velocity",
        "method",
        "compare",
        "regularization",
    ),
}
"""Accepted keys of the scenario's ``identification:`` section (``nominal`` is a string)."""

DEFAULTS = {
    "nominal": "urdf",
    "data": {
        "source": "closed_loop",
        "sample_rate_hz": 125.0,
        "derivatives": "filter",
        "filter_cutoff_hz": 10.0,
        "filter_order": 4,
        "tracking": {
            "kp": [4000.0, 4000.0, 2000.0, 500.0, 500.0, 500.0],
            "kd": [200.0, 200.0, 100.0, 20.0, 20.0, 20.0],
        },
    },
    "measurement": {
        "torque_noise_nm": 0.0,
        "current_noise_a": 0.0,
        "k_t_nmpa": None,
        "position_noise_rad": 0.0,
        "velocity_noise_radps": 0.0,
    },
    "model": {
        "friction": "viscous_coulomb",
        "friction_offset": False,
        "armature": False,
        "smoothing_velocity": 0.01,
        "method": "wls",
        "compare": [],
        "regularization": 1e-6,
    },
}
_REFERENCE_KEYS = {
    "sum_of_cosines": ("kind", "table", "q0", "phase"),
    "fourier": (
        "kind",
        "n_harmonics",
        "period_s",
        "q_start",
        "optimize",
        "max_excursion_rad",
        "velocity_fraction",
        "n_candidates",
        "max_iterations",
    ),
}
_LOG_SPLIT = 0.7  # a single log: the first 70 % trains, the rest validates


# --------------------------------------------------------------------------------------------------
# small validation helpers


def _err(file: str, key: str, msg: str) -> ScenarioError:
    return ScenarioError(msg, file=file, key_path=key)


def _mapping(value, file: str, key: str, allowed) -> dict:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise _err(file, key, f"expected a mapping, got {type(value).__name__} {value!r}")
    unknown = [k for k in value if k not in allowed]
    if unknown:
        raise _err(file, key, f"unknown key(s) {', '.join(map(str, unknown))}; valid keys: {', '.join(allowed)}")
    return dict(value)


def _merged(section: dict, defaults: dict) -> dict:
    return {**defaults, **section}


def _q_value(value, robot: RobotModel, file: str, key: str) -> np.ndarray:
    if value in (None, "home"):
        return np.array(robot.q_home)
    arr = np.asarray(value, dtype=float) if isinstance(value, (list, tuple)) else None
    if arr is None or arr.shape != (robot.nq,):
        raise _err(file, key, f"expected 'home' or a list of {robot.nq} joint positions [rad], got {value!r}")
    return arr


# --------------------------------------------------------------------------------------------------
# data generation


def _reference(spec, robot, rng, file, key, default_q0="home"):
    # first against every kind's keys (a clear "unknown key"), then against the chosen kind's
    spec = _mapping(spec, file, key, tuple(dict.fromkeys(k for keys in _REFERENCE_KEYS.values() for k in keys)))
    kind = spec.get("kind", "sum_of_cosines")
    if kind not in _REFERENCE_KEYS:
        raise _err(file, f"{key}.kind", f"expected one of {', '.join(_REFERENCE_KEYS)}, got {kind!r}")
    _mapping(spec, file, key, _REFERENCE_KEYS[kind])
    if kind == "sum_of_cosines":
        table = str(spec.get("table", "III"))
        if table not in ("III", "V"):
            raise _err(file, f"{key}.table", f"expected 'III' or 'V' (Roveda Tables III / V), got {table!r}")
        q0 = _q_value(spec.get("q0", default_q0), robot, file, f"{key}.q0")
        phase = spec.get("phase", 0.0)
        if phase == "random":
            phase = rng.uniform(0.0, 2.0 * math.pi, robot.nv)
        try:
            return roveda_excitation(table, q0, phase), {
                "kind": kind,
                "table": table,
                "q0": q0.tolist(),
                "phase": np.broadcast_to(phase, (robot.nv,)).tolist(),
            }
        except ImpctlError as exc:
            raise _err(file, key, str(exc)) from None
    q_start = _q_value(spec.get("q_start", default_q0), robot, file, f"{key}.q_start")
    kw = {
        k: spec[k]
        for k in (
            "n_harmonics",
            "period_s",
            "max_excursion_rad",
            "velocity_fraction",
            "n_candidates",
            "max_iterations",
        )
        if k in spec
    }
    ref, rep = fourier_excitation(robot, rng, q_start=q_start, optimize=bool(spec.get("optimize", True)), **kw)
    return ref, {
        "kind": "fourier",
        **ref.to_dict(),
        "design": {k: v for k, v in rep.items() if k != "joints"},
    }


def _closed_loop(
    controller_model: RobotModel,
    plant_robot: RobotModel,
    plant_friction,
    reference,
    duration_s,
    sim_cfg: dict,
    torque_limit,
    tracking: dict,
    sensor_noise: tuple[float, float],
    rng,
):
    """Run the simulator with PD + nominal-model feed-forward tracking along ``reference``."""
    from ..controllers.base import ControllerContext
    from ..controllers.joint import GravityCompensatedPD
    from ..sim.plant import Plant
    from ..sim.sensors import JointStateSensor
    from ..sim.simulator import Simulator

    control_dt = float(sim_cfg.get("control_dt_s", 1e-3))
    physics_dt = float(sim_cfg.get("physics_dt_s", 5e-4))
    plant = Plant(plant_robot, friction=plant_friction, torque_limit_nm=torque_limit)
    sensor = JointStateSensor(plant_robot.nq, plant_robot.nv, *sensor_noise)
    sim = Simulator(
        plant,
        physics_dt_s=physics_dt,
        control_dt_s=control_dt,
        integrator=sim_cfg.get("integrator", "semi_implicit_euler"),
        joint_sensor=sensor,
    )
    n_steps = int(round(duration_s / control_dt))
    q_d, v_d, _ = reference.sample(0.0)
    ctx = ControllerContext(
        model=controller_model,
        friction=None,
        control_dt_s=control_dt,
        tool_frame=controller_model.tool_frame,
        reference=reference,
        duration_s=duration_s,
        n_steps=n_steps,
        nq=controller_model.nq,
        nv=controller_model.nv,
        q0=q_d,
    )
    ctrl = GravityCompensatedPD(ctx, tracking["kp"], tracking["kd"])
    # feed-forward M̂ q̈_d + Ĉ q̇_d from the controller's (nominal) model; gravity is added by the PD law
    import pinocchio as pin

    t = np.arange(n_steps) * control_dt
    Qd, Vd, Ad = reference.sample_many(t)
    m, d = controller_model.model, controller_model.create_data()
    ff = np.empty_like(Vd)
    for k in range(n_steps):
        ff[k] = pin.rnea(m, d, Qd[k], Vd[k], Ad[k]) - pin.computeGeneralizedGravity(m, d, Qd[k])
    ctrl.set_feedforward(ff)
    traj = sim.run(ctrl, reference, q_d, v_d, duration_s=duration_s, rng=rng)
    if traj.status != "ok":
        raise IdentificationError(f"the closed-loop excitation run diverged: {traj.message}")
    err = np.abs(traj.desired_position - traj.q).max(axis=0)
    sat = None
    if torque_limit is not None:
        sat = (np.abs(traj.tau) >= np.asarray(torque_limit) * (1 - 1e-9)).mean(axis=0).tolist()
    return traj, {"max_tracking_error_rad": err.tolist(), "saturated_fraction": sat}


def _build_plant(plant_cfg: dict, robot: RobotModel, file: str):
    from ..model import Payload

    pert = _mapping(plant_cfg.get("perturbation"), file, "plant.perturbation", _PERTURBATION_KEYS)
    try:
        true = robot.perturbed(**pert) if pert else robot
        payload = plant_cfg.get("payload")
        if payload is not None:
            p = _mapping(payload, file, "plant.payload", ("frame", "mass_kg", "com_m", "inertia_kgm2"))
            true = true.with_payload(
                Payload(
                    p["frame"],
                    float(p["mass_kg"]),
                    tuple(p.get("com_m", (0, 0, 0))),
                    tuple(map(tuple, p.get("inertia_kgm2", np.zeros((3, 3))))),
                )
            )
        fr_cfg = plant_cfg.get("friction")
        friction = None
        if fr_cfg is not None:
            if not isinstance(fr_cfg, dict) or "kind" not in fr_cfg:
                raise _err(file, "plant.friction", f"expected a mapping with 'kind', got {fr_cfg!r}")
            friction = friction_from_config(fr_cfg["kind"], robot.nv, {k: v for k, v in fr_cfg.items() if k != "kind"})
    except ScenarioError:
        raise
    except ImpctlError as exc:
        raise _err(file, "plant", str(exc)) from None
    lim = plant_cfg.get("torque_limits", "urdf")
    if lim == "urdf":
        torque_limit = robot.effort_limit
    elif lim in ("none", None):
        torque_limit = None
    else:
        torque_limit = np.asarray(lim, dtype=float)
        if torque_limit.shape != (robot.nv,):
            raise _err(file, "plant.torque_limits", f"expected 'urdf', 'none' or {robot.nv} values, got {lim!r}")
    sensors = plant_cfg.get("sensors") or {}
    if not isinstance(sensors, dict):
        raise _err(file, "plant.sensors", f"expected a mapping, got {sensors!r}")
    noise = (
        float(sensors.get("joint_position_noise_rad", 0.0)),
        float(sensors.get("joint_velocity_noise_radps", 0.0)),
    )
    return true, friction, torque_limit, noise


# --------------------------------------------------------------------------------------------------
# the entry point


def _quiet(phase: str) -> None:
    pass


def check_identification_scenario(source: Path, overrides=(), *, seed: int | None = None) -> dict:
    """Check an identification scenario without generating data (``impctl validate``).

    Runs every check :func:`identify_from_source` makes before its first simulation (keys,
    robot, plant, references, methods); returns ``{"name", "robot"}``. Raises ScenarioError.
    """
    return _from_scenario(Path(source), None, seed, overrides=overrides, check_only=True)


def identify_from_source(source: Path, out_dir: Path, *, seed: int | None = None, overrides=(),
                         progress=None) -> dict:
    """Identify a robot from a scenario YAML or a CSV/NPZ log and write every output to ``out_dir``.

    ``overrides``: ``KEY=VALUE`` assignments applied to a scenario before it is checked (as
    ``impctl run --set``). ``progress``: called with a one-line description at the start of
    each phase (data generation, fit, validation, report), e.g. by the CLI to print them.

    ``source``: a scenario (``.yaml``/``.yml``, with an ``identification:`` section; see
    :data:`IDENTIFICATION_KEYS` and docs/identification.md) or a log (``.csv``/``.npz``, see
    :mod:`impctl.identification.data`; it must name its robot, the first 70 % of its samples
    train and the rest validate). ``seed`` overrides the scenario's ``seed`` (the log path uses
    no randomness).

    Files written to ``out_dir`` (created): ``identified_parameters.yaml`` (base parameters with
    names, units, standard errors, friction), ``model.yaml`` (the model file for
    ``controller.model: identified:PATH``), ``validation.md`` (Table VI layout) and
    ``validation.json``, ``validation_torques.png`` and ``training_torques.png`` (unless
    ``outputs.plots: false``), ``training_data.npz`` / ``validation_data.npz`` (the data used, in
    the log format), ``summary.json`` (= the returned dict).

    Returns a JSON-serialisable dict: ``source``, ``kind`` ("scenario" | "log"), ``robot``,
    ``method``, ``n_base_parameters``, ``n_inertial_base_parameters``, ``rank``,
    ``condition_number``, ``condition_number_scaled``, ``training`` and ``validation`` (per-joint
    ``rms_nm``, ``nrmse``, ...), ``comparisons`` (validation metrics of the other methods),
    ``friction``, ``excitation``, ``files`` (name → path), ``seed``, ``elapsed_s``.
    Raises ScenarioError / LogFormatError / IdentificationError with the reason.
    """
    t_start = time.perf_counter()
    source = Path(source)
    out_dir = Path(out_dir)
    progress = progress or _quiet
    suffix = source.suffix.lower()
    if suffix in (".yaml", ".yml"):
        summary = _from_scenario(source, out_dir, seed, overrides=overrides, progress=progress)
    elif suffix in (".csv", ".npz"):
        if overrides:
            raise ImpctlError(f"{source}: --set applies to scenarios, not to a log")
        summary = _from_log(source, out_dir, progress)
    else:
        raise ImpctlError(f"impctl identify: expected a scenario (.yaml) or a log (.csv, .npz), got {str(source)!r}")
    summary["elapsed_s"] = time.perf_counter() - t_start
    atomic_write_text(out_dir / "summary.json", json.dumps(summary, indent=2, default=_json_default))
    return summary


def _json_default(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer, np.bool_)):
        return obj.item()
    return str(obj)


def _from_log(source: Path, out_dir: Path, progress) -> dict:
    progress(f"data: reading the log {source}")
    data = load_log(source)
    if not data.robot:
        raise LogFormatError(
            f"{source}: the log does not name its robot; add a '# robot: <name>' line (CSV) or a 'robot' array (NPZ)"
        )
    robot = load_robot(data.robot)
    k = int(_LOG_SPLIT * data.n_samples)
    train, val = data.select(slice(0, k)), data.select(slice(k, None))
    model_cfg = {**DEFAULTS["model"], "armature": True}
    return _run(
        robot,
        robot,
        train,
        val,
        model_cfg,
        out_dir,
        plots=True,
        meta={
            "source": str(source),
            "kind": "log",
            "seed": None,
            "excitation": None,
            "data_notes": data.notes,
        },
        noise_sigma=None,
        progress=progress,
    )


def _from_scenario(source: Path, out_dir: Path | None, seed_override: int | None, *, overrides=(),
                   progress=_quiet, check_only: bool = False) -> dict:
    from ..scenario import apply_override

    file = str(source)
    try:
        doc = yaml.safe_load(source.read_text())
    except OSError as exc:
        raise ScenarioError(f"cannot read the scenario: {exc}", file=file) from None
    except yaml.YAMLError as exc:
        raise ScenarioError(f"not valid YAML: {exc}", file=file) from None
    if isinstance(doc, dict):
        for assignment in overrides:
            apply_override(doc, assignment, file)
    doc = _mapping(doc, file, "(top level)", _TOP_KEYS)
    if "identification" not in doc:
        raise _err(file, "identification", "an identification scenario needs an 'identification:' section")
    seed = seed_override if seed_override is not None else doc.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool):
        raise _err(file, "seed", f"expected an integer, got {seed!r}")
    rcfg = _mapping(doc.get("robot"), file, "robot", _ROBOT_KEYS)
    if ("name" in rcfg) == ("urdf" in rcfg):
        raise _err(file, "robot", "give exactly one of robot.name (a known robot) or robot.urdf (a file path)")
    try:
        if "urdf" in rcfg:
            urdf = Path(rcfg["urdf"])
            urdf = urdf if urdf.is_absolute() else (source.parent / urdf).resolve()
            robot = load_robot(str(urdf), tool_frame=rcfg.get("tool_frame"), gravity_mps2=rcfg.get("gravity_mps2"))
        else:
            robot = load_robot(rcfg["name"], tool_frame=rcfg.get("tool_frame"), gravity_mps2=rcfg.get("gravity_mps2"))
        if rcfg.get("armature_kgm2") is not None:
            # reflected rotor inertia: part of the robot (as in scenario.py), so the nominal model,
            # the tracking controller and the plant share it; the identification estimates it anyway
            robot = robot.with_armature(rcfg["armature_kgm2"])
    except ImpctlError as exc:
        raise _err(file, "robot", str(exc)) from None
    plant_cfg = _mapping(doc.get("plant"), file, "plant", _PLANT_KEYS)
    sim_cfg = _mapping(doc.get("simulation"), file, "simulation", _SIM_KEYS)
    outputs = _mapping(doc.get("outputs"), file, "outputs", _OUTPUT_KEYS)
    idc = _mapping(doc["identification"], file, "identification", tuple(IDENTIFICATION_KEYS))
    sections = {}
    for name, keys in IDENTIFICATION_KEYS.items():
        if keys is None:
            continue
        sections[name] = _mapping(idc.get(name), file, f"identification.{name}", keys)
    nominal_kind = idc.get("nominal", DEFAULTS["nominal"])
    try:
        nominal = nominal_model(robot, nominal_kind)
    except ImpctlError as exc:
        raise _err(file, "identification.nominal", str(exc)) from None
    dcfg = _merged(sections["data"], DEFAULTS["data"])
    mcfg = _merged(sections["measurement"], DEFAULTS["measurement"])
    model_cfg = _merged(sections["model"], DEFAULTS["model"])
    if model_cfg["method"] not in METHODS:
        raise _err(
            file,
            "identification.model.method",
            f"expected one of {', '.join(METHODS)}, got {model_cfg['method']!r}",
        )
    if model_cfg["friction"] not in FRICTION_CHOICES:
        raise _err(
            file,
            "identification.model.friction",
            f"expected one of {', '.join(FRICTION_CHOICES)}, got {model_cfg['friction']!r}",
        )
    compare = model_cfg["compare"] or []
    if not isinstance(compare, list) or any(c not in METHODS for c in compare):
        raise _err(
            file,
            "identification.model.compare",
            f"expected a list of methods from {', '.join(METHODS)}, got {compare!r}",
        )
    if dcfg["source"] not in ("closed_loop", "inverse_dynamics"):
        raise _err(
            file,
            "identification.data.source",
            f"expected closed_loop or inverse_dynamics, got {dcfg['source']!r}",
        )
    tracking = _mapping(dcfg["tracking"], file, "identification.data.tracking", ("kp", "kd"))

    ss = np.random.SeedSequence(seed)
    rng_ref, rng_train, rng_val = (np.random.default_rng(s) for s in ss.spawn(3))
    true, plant_friction, torque_limit, sensor_noise = _build_plant(plant_cfg, robot, file)

    phases = {}
    excitation = {}
    closed_loop_info = {}
    for phase_name, rng_noise in (("training", rng_train), ("validation", rng_val)):
        pcfg = sections[phase_name]
        if pcfg.get("log"):
            log_path = Path(pcfg["log"])
            if not log_path.is_absolute():
                log_path = source.parent / log_path
            phases[phase_name] = load_log(log_path, cutoff_hz=dcfg["filter_cutoff_hz"], order=int(dcfg["filter_order"]))
            excitation[phase_name] = {"log": str(log_path)}
            continue
        if "reference" not in pcfg:
            raise _err(file, f"identification.{phase_name}", "needs a 'reference' (or a 'log')")
        duration = float(pcfg.get("duration_s", 60.0))
        ref, ref_info = _reference(
            pcfg["reference"],
            robot,
            rng_ref,
            file,
            f"identification.{phase_name}.reference",
            default_q0=rcfg.get("q0", "home"),
        )
        if check_only:
            continue
        how = "inverse dynamics" if dcfg["source"] == "inverse_dynamics" else "closed loop"
        progress(f"data generation: {phase_name} ({how}, {duration:g} s simulated)")
        check = check_excitation(
            robot, ref, duration, sample_rate_hz=100.0, layout=RegressorLayout(robot.nv, friction="none")
        )
        excitation[phase_name] = {**ref_info, **{k: v for k, v in check.items()}}
        if dcfg["source"] == "inverse_dynamics":
            t = np.arange(0.0, duration, 1.0 / float(dcfg["sample_rate_hz"]))
            Q, V, A = ref.sample_many(t)
            phases[phase_name] = simulate_inverse_dynamics(
                true,
                Q,
                V,
                A,
                t=t,
                friction=plant_friction,
                rng=rng_noise,
                torque_noise_nm=mcfg["torque_noise_nm"],
                current_noise_a=mcfg["current_noise_a"],
                k_t_nmpa=mcfg["k_t_nmpa"],
                source=f"inverse dynamics, {phase_name}",
            )
        else:
            traj, info = _closed_loop(
                nominal,
                true,
                plant_friction,
                ref,
                duration,
                sim_cfg,
                torque_limit,
                tracking,
                sensor_noise,
                rng_noise,
            )
            closed_loop_info[phase_name] = info
            phases[phase_name] = from_trajectory(
                traj,
                rng=rng_noise,
                torque_noise_nm=mcfg["torque_noise_nm"],
                current_noise_a=mcfg["current_noise_a"],
                k_t_nmpa=mcfg["k_t_nmpa"],
                position_noise_rad=mcfg["position_noise_rad"],
                velocity_noise_radps=mcfg["velocity_noise_radps"],
                derivatives=dcfg["derivatives"],
                cutoff_hz=dcfg["filter_cutoff_hz"],
                order=int(dcfg["filter_order"]),
                sample_rate_hz=dcfg["sample_rate_hz"],
                source=f"closed loop, {phase_name}",
            )
    if check_only:
        return {"name": doc.get("name", source.stem), "robot": robot.name}
    sigma = _noise_sigma(mcfg, robot.nv)
    extra_notes = []
    if sigma is not None and dcfg["source"] == "closed_loop" and dcfg["derivatives"] == "filter":
        extra_notes.append(
            "torque noise σ is that of the raw samples at the control rate; the measured torques then pass "
            f"the same zero-phase low-pass ({dcfg['filter_cutoff_hz']:g} Hz) as q and q̇, so the RMS errors "
            "above are against filtered torques and fall well below σ"
        )
    return _run(
        robot,
        nominal,
        phases["training"],
        phases["validation"],
        model_cfg,
        out_dir,
        plots=bool(outputs.get("plots", True)),
        meta={
            "source": str(source),
            "kind": "scenario",
            "seed": seed,
            "excitation": excitation,
            "closed_loop": closed_loop_info,
            "nominal": nominal_kind,
            "plant_true_parameters_note": "the plant's parameters are never used by the identification",
        },
        noise_sigma=sigma,
        nominal_for_prior=nominal,
        progress=progress,
    )


def _noise_sigma(mcfg, n) -> list[float] | None:
    s_tau = np.broadcast_to(np.asarray(mcfg["torque_noise_nm"], float), (n,))
    s_cur = np.broadcast_to(np.asarray(mcfg["current_noise_a"], float), (n,))
    kt = np.broadcast_to(np.asarray(mcfg["k_t_nmpa"] if mcfg["k_t_nmpa"] is not None else 0.0, float), (n,))
    sigma = np.sqrt(s_tau**2 + (kt * s_cur) ** 2)
    return sigma.tolist() if np.any(sigma > 0) else None


def _run(
    robot: RobotModel,
    nominal: RobotModel,
    train: IdentificationData,
    val: IdentificationData,
    model_cfg: dict,
    out_dir: Path,
    *,
    plots: bool,
    meta: dict,
    noise_sigma,
    nominal_for_prior: RobotModel | None = None,
    progress=_quiet,
) -> dict:
    out_dir.mkdir(parents=True, exist_ok=True)
    kwargs = dict(
        friction=model_cfg["friction"],
        offset=bool(model_cfg["friction_offset"]),
        armature=bool(model_cfg["armature"]),
        smoothing_velocity=float(model_cfg["smoothing_velocity"]),
        prior=nominal_for_prior or nominal,
        regularization=float(model_cfg["regularization"]),
    )
    # the regressor's kinematics come from the nominal model (same kinematics as the robot)
    progress(f"fit: {model_cfg['method']} on {train.n_samples} training samples")
    result = identify(train, nominal, method=model_cfg["method"], **kwargs)
    progress(f"validation: predicting {val.n_samples} validation samples"
             + (f", comparing with {', '.join(model_cfg['compare'])}" if model_cfg.get("compare") else ""))
    pred_val = result.predict_data(val)
    pred_train = result.predict_data(train)
    vmet = validation_metrics(val.tau, pred_val)
    tmet = validation_metrics(train.tau, pred_train)
    comparisons = {}
    for other in model_cfg.get("compare") or []:
        if other == model_cfg["method"]:
            continue
        kw = dict(kwargs)
        if model_cfg["friction"] == "exponential" and other not in ("ols", "wls"):
            kw["friction"] = "viscous_coulomb"
        r_other = identify(train, nominal, method=other, **kw)
        comparisons[f"{r_other.method} (validation)"] = validation_metrics(val.tau, r_other.predict_data(val))
    nominal_pred = _nominal_prediction(nominal, val)
    comparisons["nominal model, no friction (validation)"] = validation_metrics(val.tau, nominal_pred)
    progress(f"report: writing parameters, model file, validation report{' and plots' if plots else ''}")
    files = {}
    files["parameters"] = str(out_dir / "identified_parameters.yaml")
    write_parameters(files["parameters"], result, {"source": meta["source"]})
    files["model"] = str(out_dir / "model.yaml")
    model_doc = write_model_file(files["model"], result, nominal, source=meta["source"])
    if not model_doc["physically_consistent"]:
        bad = [j for j, b in enumerate(model_doc["bodies"]) if not b["physically_consistent"]]
        msg = (f"model.yaml: bodies {bad} are physically inconsistent (pseudo-inertia not positive "
               f"definite) after the {result.method} fit; 'controller.model: identified:' refuses this file "
               "unless it is re-identified with method: physically_consistent or marked "
               "accept_physically_inconsistent: true")
        progress(f"warning: {msg}")
        result.notes.append(msg)
    files["report"] = str(out_dir / "validation.md")
    write_report(
        files["report"],
        title=f"Identification of {robot.name} from {meta['source']}",
        result=result,
        validation=vmet,
        training=tmet,
        comparisons=comparisons,
        noise_sigma_nm=noise_sigma,
        notes=[
            f"training data: {train.source} ({train.notes.get('derivatives', '')})",
            f"validation data: {val.source}",
        ],
    )
    files["validation_json"] = str(out_dir / "validation.json")
    atomic_write_text(
        Path(files["validation_json"]),
        json.dumps({"validation": vmet, "training": tmet, "comparisons": comparisons}, indent=2),
    )
    if plots:
        files["validation_plot"] = str(
            plot_torques(
                val,
                pred_val,
                out_dir / "validation_torques.png",
                f"validation: measured vs predicted ({result.method})",
                robot.joint_names,
            )
        )
        files["training_plot"] = str(
            plot_torques(
                train,
                pred_train,
                out_dir / "training_torques.png",
                f"training: measured vs predicted ({result.method})",
                robot.joint_names,
            )
        )
    files["training_data"] = str(out_dir / "training_data.npz")
    save_log(files["training_data"], train, robot=robot.name)
    files["validation_data"] = str(out_dir / "validation_data.npz")
    save_log(files["validation_data"], val, robot=robot.name)
    fr = result.friction_model()
    from .result import friction_to_dict

    summary = {
        "source": meta["source"],
        "kind": meta["kind"],
        "robot": robot.name,
        "method": result.method,
        "n_base_parameters": int(result.structure.rank),
        "n_inertial_base_parameters": int(result.structure.n_inertial_base),
        "rank": int(result.rank),
        "condition_number": float(result.condition_number),
        "condition_number_scaled": float(result.condition_number_scaled),
        "training": tmet,
        "validation": vmet,
        "comparisons": comparisons,
        "friction": None if fr is None else friction_to_dict(fr),
        "noise_sigma_nm": noise_sigma,
        "excitation": meta.get("excitation"),
        "closed_loop": meta.get("closed_loop"),
        "nominal": meta.get("nominal"),
        "notes": list(result.notes),
        "files": files,
        "seed": meta.get("seed"),
    }
    return summary


def _nominal_prediction(nominal: RobotModel, data: IdentificationData) -> np.ndarray:
    import pinocchio as pin

    m, d = nominal.model, nominal.create_data()
    out = np.empty_like(data.tau)
    for k in range(data.n_samples):
        out[k] = pin.rnea(m, d, data.q[k], data.v[k], data.a[k])
    return out
