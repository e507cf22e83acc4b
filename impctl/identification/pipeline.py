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

from ..exceptions import IdentificationError, ImpctlError, LogFormatError, ScenarioError
from ..model import RobotModel, load_robot
from ..trajectory import atomic_write_text
from .data import IdentificationData, from_trajectory, load_log, save_log, simulate_inverse_dynamics
from .excitation import check_excitation, fourier_excitation, roveda_excitation
from .least_squares import identify
from .model_file import write_model_file
from .nominal import nominal_model
from .regressor import RegressorLayout
from .report import plot_torques, validation_metrics, write_parameters, write_report

__all__ = ["identify_from_source", "check_identification_scenario", "DEFAULTS"]

_LOG_SPLIT = 0.7  # a single log: the first 70 % trains, the rest validates


def _defaults() -> dict:
    """Defaults of the ``identification`` sections, from the one schema (:mod:`impctl.schema.identification`)."""
    from ..schema.identification import Data, IdentifiedModel, Measurement

    return {
        "nominal": "urdf",
        "data": Data().model_dump(),
        "measurement": Measurement().model_dump(),
        "model": IdentifiedModel().model_dump(),
    }


DEFAULTS = _defaults()
"""Defaults of the scenario's ``identification:`` sections (declared in :mod:`impctl.schema.identification`)."""


def _err(file: str | None, key: str, msg: str) -> ScenarioError:
    return ScenarioError(msg, file=file, key_path=key)


def _q_value(value, robot: RobotModel, file: str | None, key: str) -> np.ndarray:
    if value in (None, "home"):
        return np.array(robot.q_home)
    arr = np.asarray(value, dtype=float)
    if arr.shape != (robot.nq,):
        raise _err(file, key, f"expected 'home' or a list of {robot.nq} joint positions [rad], got {list(value)!r}")
    return arr


# --------------------------------------------------------------------------------------------------
# data generation


def _reference(spec, robot, rng, file, key, default_q0="home"):
    """The excitation of one phase (``spec``: a validated excitation section of the schema)."""
    if spec.kind == "sum_of_cosines":
        q0 = _q_value(spec.q0 if spec.q0 is not None else default_q0, robot, file, f"{key}.q0")
        phase = spec.phase
        if phase == "random":
            phase = rng.uniform(0.0, 2.0 * math.pi, robot.nv)
        elif isinstance(phase, tuple):
            if len(phase) != robot.nv:
                raise _err(file, f"{key}.phase", f"expected one phase or {robot.nv} values (rad), got {len(phase)}")
            phase = list(phase)
        try:
            return roveda_excitation(spec.table, q0, phase), {
                "kind": spec.kind,
                "table": spec.table,
                "q0": q0.tolist(),
                "phase": np.broadcast_to(phase, (robot.nv,)).tolist(),
            }
        except ImpctlError as exc:
            raise _err(file, key, str(exc)) from None
    q_start = _q_value(spec.q_start if spec.q_start is not None else default_q0, robot, file, f"{key}.q_start")
    kw = {
        k: (list(v) if isinstance(v, tuple) else v)
        for k in (
            "n_harmonics",
            "period_s",
            "max_excursion_rad",
            "velocity_fraction",
            "n_candidates",
            "max_iterations",
        )
        if (v := getattr(spec, k)) is not None
    }
    try:
        ref, rep = fourier_excitation(robot, rng, q_start=q_start, optimize=spec.optimize, **kw)
    except ImpctlError as exc:
        raise _err(file, key, str(exc)) from None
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
                         progress=None, max_log_samples: int | None = None) -> dict:
    """Identify a robot from a scenario YAML or a CSV/NPZ log and write every output to ``out_dir``.

    ``overrides``: ``KEY=VALUE`` assignments applied to a scenario before it is checked (as
    ``impctl run --set``). ``progress``: called with a one-line description at the start of
    each phase (data generation, fit, validation, report), e.g. by the CLI to print them.

    ``source``: a scenario (``.yaml``/``.yml``, with an ``identification:`` section; see
    :mod:`impctl.schema.identification` and docs/identification.md) or a log (``.csv``/``.npz``, see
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
    from ..rundir import IDENTIFY_OUTPUTS, RunDirectory

    t_start = time.perf_counter()
    source = Path(source)
    out_dir = Path(out_dir)
    progress = progress or _quiet
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63):
        raise ImpctlError(f"seed: expected an integer in 0 .. 2**63 - 1, got {seed!r}")
    suffix = source.suffix.lower()
    sc = None
    if suffix in (".yaml", ".yml"):
        from ..loading import load_identification_scenario

        sc = load_identification_scenario(source, overrides, seed=seed)
        phases = (sc.identification.training, sc.identification.validation)
        inputs = [source, *(Path(ph.log) for ph in phases if ph.log)]
    elif suffix in (".csv", ".npz"):
        if overrides:
            raise ImpctlError(f"{source}: --set applies to scenarios, not to a log")
        inputs = [source]
    else:
        raise ImpctlError(f"impctl identify: expected a scenario (.yaml) or a log (.csv, .npz), got {str(source)!r}")
    # the results folder is owned by this run (impctl.rundir): locked, cleared of the previous
    # run's outputs, and never one of the inputs (DIR/training_data.npz --out DIR is refused)
    with RunDirectory(out_dir, outputs=IDENTIFY_OUTPUTS, inputs=inputs) as rundir:
        if sc is not None:
            summary = _from_scenario(source, out_dir, seed, overrides=overrides, progress=progress, scenario=sc)
        else:
            summary = _from_log(source, out_dir, progress, max_log_samples)
        summary["elapsed_s"] = time.perf_counter() - t_start
        summary_path = out_dir / "summary.json"
        atomic_write_text(summary_path, json.dumps(summary, indent=2, default=_json_default))
        rundir.record(summary_path, *summary["files"].values())
    return summary


def _json_default(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer, np.bool_)):
        return obj.item()
    return str(obj)


def _from_log(source: Path, out_dir: Path, progress, max_log_samples: int | None = None) -> dict:
    progress(f"data: reading the log {source}")
    data = load_log(source, max_samples=max_log_samples)  # bounded: impctl.limits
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
                   progress=_quiet, check_only: bool = False, scenario=None) -> dict:
    # the one scenario schema (impctl.schema) and the run scenarios' robot and plant building
    from ..build import _Where, plant_parts, robot_model
    from ..loading import load_identification_scenario

    sc = scenario if scenario is not None else load_identification_scenario(source, overrides, seed=seed_override)
    file = sc.source
    seed = sc.seed
    where = _Where(file)
    robot = robot_model(where, sc.robot)
    idc = sc.identification
    nominal_kind = idc.nominal
    try:
        nominal = nominal_model(robot, nominal_kind)
    except ImpctlError as exc:
        raise _err(file, "identification.nominal", str(exc)) from None
    dcfg = idc.data.model_dump()
    mcfg = idc.measurement.model_dump()
    model_cfg = idc.model.model_dump()
    tracking = dcfg["tracking"]
    for gain in ("kp", "kd"):
        if len(tracking[gain]) != robot.nv:
            raise _err(file, f"identification.data.tracking.{gain}",
                       f"expected {robot.nv} values, got {len(tracking[gain])}")
    sim_cfg = sc.simulation.model_dump()
    outputs = sc.outputs.model_dump()
    rcfg = {"q0": sc.robot.q0}
    sections = {"training": idc.training, "validation": idc.validation}

    ss = np.random.SeedSequence(seed)
    rng_ref, rng_train, rng_val = (np.random.default_rng(s) for s in ss.spawn(3))
    true, plant_friction, torque_limit = plant_parts(where, sc.plant, robot)
    # the excitation run's simulator is the ideal loop: refuse plant effects it would ignore
    for key, ideal in (("actuation_delay_steps", 0), ("sensing_delay_steps", 0), ("actuator_bandwidth_hz", None),
                       ("joint_damping", "urdf")):
        if getattr(sc.plant, key) != ideal:
            raise _err(file, f"plant.{key}", f"not supported by impctl identify (got {getattr(sc.plant, key)}); "
                       f"accepted: {ideal}")
    if sc.plant.sensors.joint_velocity != "measured":
        raise _err(file, "plant.sensors.joint_velocity", "not supported by impctl identify; accepted: measured")
    sensors = sc.plant.sensors
    sensor_noise = (sensors.joint_position_noise_rad, sensors.joint_velocity_noise_radps)

    phases = {}
    excitation = {}
    closed_loop_info = {}
    for phase_name, rng_noise in (("training", rng_train), ("validation", rng_val)):
        pcfg = sections[phase_name]
        if pcfg.log:
            log_path = Path(pcfg.log)  # relative to the scenario file (resolved when loaded)
            phases[phase_name] = load_log(log_path, cutoff_hz=dcfg["filter_cutoff_hz"], order=int(dcfg["filter_order"]))
            excitation[phase_name] = {"log": str(log_path)}
            continue
        duration = pcfg.duration_s
        ref, ref_info = _reference(
            pcfg.reference,
            robot,
            rng_ref,
            file,
            f"identification.{phase_name}.reference",
            default_q0=rcfg["q0"],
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
        return {"name": sc.name, "robot": robot.name}
    assert out_dir is not None  # only a check runs without an output directory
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
    selection = None
    if kwargs["friction"] == "auto":
        # automatic friction model: every candidate is fitted on the first 70 % of the training
        # data and scored on the last 30 % (the validation data stay unseen by the choice)
        from .selection import CANDIDATES, select_friction_model

        cut = int(0.7 * train.n_samples)
        # the family is chosen with the linear (W)LS fit; a structured final fit only refines it
        sel_method = model_cfg["method"] if model_cfg["method"] in ("ols", "wls") else "wls"
        cands = [c for c in CANDIDATES if c[1] != "exponential" or model_cfg["method"] in ("ols", "wls")]
        progress(f"friction selection: {len(cands)} candidate models on a 70/30 split of the training data")
        sel = select_friction_model(train.select(slice(0, cut)), train.select(slice(cut, None)), nominal,
                                    armature=kwargs["armature"], method=sel_method, candidates=cands,
                                    smoothing_velocity=kwargs["smoothing_velocity"])
        label = next(c for c in cands if c[0] == sel.chosen)
        kwargs["friction"], kwargs["offset"] = label[1], label[2]
        selection = {"chosen": sel.chosen, "chosen_by_bic": sel.chosen_by_bic, "rule":
                     "fewest parameters within 1 % of the lowest hold-out RMS (last 30 % of the training data)",
                     "scores": sel.scores}
        progress(f"friction selection: {sel.chosen} (BIC would pick {sel.chosen_by_bic})")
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
    vmet_raw = None
    if val.tau_raw is not None and not np.array_equal(val.tau_raw, val.tau):
        # the torques above passed the same low-pass as the positions; Roveda Table VI is raw data
        vmet_raw = validation_metrics(val.tau_raw, pred_val)
        comparisons[f"{result.method} vs RAW (unfiltered) torques (validation; like Table VI)"] = vmet_raw
    for other in model_cfg.get("compare") or []:
        if other == model_cfg["method"]:
            continue
        kw = dict(kwargs)
        if kwargs["friction"] == "exponential" and other not in ("ols", "wls"):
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
        "validation_raw_torques": vmet_raw,
        "friction_selection": selection,
        "comparisons": comparisons,
        "friction": None if fr is None else friction_to_dict(fr),
        "noise_sigma_nm": noise_sigma,
        "excitation": meta.get("excitation"),
        "closed_loop": meta.get("closed_loop"),
        "nominal": meta.get("nominal"),
        "notes": list(result.notes),
        "warnings": list(result.warnings),  # printed by the CLI (ill-conditioned data, optimiser not converged)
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
