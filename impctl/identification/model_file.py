"""Identified-model files: what a scenario grants a controller with ``model: identified:PATH``.

Base parameters alone do not define a rigid-body model, so the file carries a FULL standard
parameter vector that reproduces the identified base parameters (K π = β̂):

* ``physically_consistent_fit`` / ``roveda_mass_com_fit``: the standard vector of that fit
  (its own base parameters are K π exactly);
* ``min_norm_correction`` (after OLS / WLS / exponential fits): π = π_nom + K⁺(β̂ − K π_nom), the
  nominal model plus the smallest correction (Euclidean norm, SI units) that reproduces β̂;
  directions the data cannot see keep their nominal values. The file says per body whether the
  result is physically consistent (m > 0, pseudo-inertia positive definite).

Loading checks physical consistency (Wensing, Kim, Slotine 2017: the 4×4 pseudo-inertia
J = [[½tr(I)·1 − I, m c], [m cᵀ, m]] must be positive definite for a body to exist): a file with an
inconsistent body is refused, because a controller granted it may get an indefinite M(q), unless
the file says ``accept_physically_inconsistent: true`` (or the caller passes
``on_inconsistent="warn"``); then it loads with an :class:`InconsistentModelWarning`.

Format (YAML, version 1)::

    format: impctl-identified-model
    version: 1
    robot: ur10                       # RobotModel.name of the kinematics
    joint_names: [...]
    parameter_order: [m, mx, my, mz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]
    parameter_units: [kg, kg·m, kg·m, kg·m, kg·m², ...]
    inertia_reference: <text>         # about the joint-frame origin, joint-frame axes
    standard_parameters_method: min_norm_correction | physically_consistent_fit | roveda_mass_com_fit
    bodies:                           # one per joint, in joint order
      - {joint: shoulder_pan_joint, parameters: [10 numbers], mass_kg: .., com_m: [..],
         physically_consistent: true}
    physically_consistent: true       # every body's pseudo-inertia positive definite
    accept_physically_inconsistent: false   # set true by hand to grant an inconsistent model anyway
    armature_kgm2: [n numbers]        # reflected rotor inertia (Pinocchio model.armature)
    friction: {kind: viscous_coulomb, viscous: [..], coulomb: [..], offset: [..],
               smoothing_velocity: 0.01} | {kind: exponential, eta1..eta4, ...} | null
    base_parameters: [{name, value, unit}, ...]           # informational
    base_parameters_max_deviation: <float>                # max |K π − β̂| of the file's π
    identification: {method, rank, condition_number, residual_rms_nm, n_samples, source}
    end: impctl-identified-model      # the last key: a truncated file lacks it

Loading is strict: every key above must be present (``friction: null`` for none) and the ``end``
key last, so a cut-off file is refused instead of silently losing its armature or friction; every
mass must be positive and the model's mass matrix positive definite over the joint range (a
negative inertia that makes it indefinite is refused; see :func:`_check_mass_matrix`).
"""

from __future__ import annotations

import dataclasses
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import yaml

from ..exceptions import ModelError
from ..friction import FrictionModel, friction_from_config
from ..model import RobotModel
from ..trajectory import atomic_write_text
from .least_squares import is_physically_consistent, pseudo_inertia
from .regressor import INERTIAL_FIELDS, INERTIAL_UNITS
from .result import IdentificationResult, friction_to_dict

__all__ = [
    "FORMAT",
    "VERSION",
    "full_standard_parameters",
    "write_model_file",
    "load_identified_model",
    "model_from_result",
    "InconsistentModelWarning",
    "inconsistent_bodies",
]

FORMAT = "impctl-identified-model"
VERSION = 1
_REQUIRED_KEYS = ("robot", "joint_names", "bodies", "armature_kgm2", "friction", "identification", "end")
_KNOWN_KEYS = (
    "format", "version", "robot", "joint_names", "parameter_order", "parameter_units", "inertia_reference",
    "standard_parameters_method", "physically_consistent", "accept_physically_inconsistent", "bodies",
    "armature_kgm2", "friction", "base_parameters",
    "base_parameters_max_deviation", "identification", "end",
)
_BODY_KEYS = ("joint", "parameters", "mass_kg", "com_m", "physically_consistent")
_METHOD_NAMES = {
    "physically_consistent": "physically_consistent_fit",
    "roveda_mass_com": "roveda_mass_com_fit",
}


class InconsistentModelWarning(UserWarning):
    """A physically inconsistent identified model was granted on request."""


def inconsistent_bodies(pi: np.ndarray, n: int) -> list[tuple[int, float]]:
    """[(body index, smallest pseudo-inertia eigenvalue (kg·m²)), ...] of the bodies of π (10 n,)
    whose mass is not positive or whose pseudo-inertia is not positive definite."""
    bad = []
    for j in range(n):
        p = np.asarray(pi[10 * j : 10 * j + 10], dtype=float)
        if not is_physically_consistent(p):
            bad.append((j, float(np.linalg.eigvalsh(pseudo_inertia(p))[0])))
    return bad


def full_standard_parameters(result: IdentificationResult, nominal: RobotModel) -> tuple[np.ndarray, str]:
    """(π (P,), method name): a full standard vector of the result's layout with K π = β̂."""
    layout = result.structure.layout
    K = result.structure.K
    if result.standard_params is not None:
        return np.array(result.standard_params), _METHOD_NAMES.get(result.method, result.method + "_fit")
    pi_nom = layout.parameter_vector(nominal, None)
    delta, *_ = np.linalg.lstsq(K, result.base_params - K @ pi_nom, rcond=None)
    return pi_nom + delta, "min_norm_correction"


def model_from_result(result: IdentificationResult, nominal: RobotModel) -> tuple[RobotModel, FrictionModel | None]:
    """The identified model (nominal kinematics, identified inertias and armature) and friction."""
    pi, _ = full_standard_parameters(result, nominal)
    layout = result.structure.layout
    n = layout.n_joints
    robot = nominal.with_inertial_parameters(pi[: 10 * n])
    armature = pi[layout.armature_slice] if layout.armature else np.zeros(n)
    robot = _with_armature(robot, armature)
    return robot, result.friction_model()


def _with_armature(robot: RobotModel, armature: np.ndarray) -> RobotModel:
    m = pin.Model(robot.model)
    m.armature = np.asarray(armature, dtype=float)
    return dataclasses.replace(robot, model=m)


def _check_mass_matrix(path: Path, robot: RobotModel, pi: np.ndarray, names: list[str], n_samples: int = 256) -> None:
    """Refuse a model whose joint-space mass matrix is not positive definite somewhere in the joint
    range (checked at q_home and ``n_samples`` Halton points; revolute joints without finite
    limits span ±π). Single bodies may be physically inconsistent (a minimum-norm correction of
    OLS base parameters distributes them so) as long as the model's dynamics stay usable."""
    from scipy.stats import qmc

    m = robot.model
    lo, hi = np.array(m.lowerPositionLimit, float), np.array(m.upperPositionLimit, float)
    bad_range = ~np.isfinite(lo) | ~np.isfinite(hi) | (hi - lo > 4 * np.pi) | (hi <= lo)
    lo, hi = np.where(bad_range, -np.pi, lo), np.where(bad_range, np.pi, hi)
    qs = np.vstack([robot.q_home, lo + (hi - lo) * qmc.Halton(d=m.nq, scramble=False).random(n_samples + 1)[1:]])
    data = robot.create_data()
    for q in qs:
        M = pin.crba(m, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        lam = np.linalg.eigvalsh(M)
        if not lam[0] > 1e-12 * max(lam[-1], 1e-300):
            inconsistent = [
                names[j] for j in range(len(names)) if not is_physically_consistent(pi[10 * j : 10 * j + 10])
            ]
            raise ModelError(
                f"{path}: the model's mass matrix is not positive definite at q = {np.round(q, 4).tolist()} rad "
                f"(smallest eigenvalue {lam[0]:.3g} kg·m²), so a controller cannot use it"
                + (f"; physically inconsistent bodies: {', '.join(inconsistent)}" if inconsistent else "")
                + ". Identify with method: physically_consistent"
            )


def _armature(pi: np.ndarray, layout, n: int) -> np.ndarray:
    """The armature (kg·m²) to write: round-off below zero (|a| < 1e-9, an unexcited or absent
    armature fitted as ±1e-14) is written as 0 so the file loads; a clearly negative value stays
    (and is refused on loading)."""
    arm = np.array(pi[layout.armature_slice], float) if layout.armature else np.zeros(n)
    return np.where((arm < 0) & (arm > -1e-9), 0.0, arm)


def write_model_file(path: str | Path, result: IdentificationResult, nominal: RobotModel, *, source: str = "") -> dict:
    """Write the model file (YAML) and return its content as a dict."""
    layout = result.structure.layout
    n = layout.n_joints
    pi, method = full_standard_parameters(result, nominal)
    deviation = float(np.max(np.abs(result.structure.K @ pi - result.base_params))) if result.base_params.size else 0.0
    bodies = []
    for j, name in enumerate(nominal.joint_names):
        p = pi[10 * j : 10 * j + 10]
        m = float(p[0])
        bodies.append(
            {
                "joint": name,
                "parameters": [float(x) for x in p],
                "mass_kg": m,
                "com_m": [float(x / m) for x in p[1:4]] if m > 0 else None,
                "physically_consistent": is_physically_consistent(p),
            }
        )
    fr = result.friction_model()
    doc = {
        "format": FORMAT,
        "version": VERSION,
        "robot": nominal.name,
        "joint_names": list(nominal.joint_names),
        "parameter_order": list(INERTIAL_FIELDS),
        "parameter_units": list(INERTIAL_UNITS),
        "inertia_reference": "inertia about the joint-frame origin in joint-frame axes "
        "(Pinocchio Inertia.toDynamicParameters); m·c is the first moment",
        "standard_parameters_method": method,
        "physically_consistent": all(b["physically_consistent"] for b in bodies),
        "accept_physically_inconsistent": False,
        "bodies": bodies,
        "armature_kgm2": [float(x) for x in _armature(pi, layout, n)],
        "friction": None if fr is None else friction_to_dict(fr),
        "base_parameters": [
            {"name": nm, "value": float(v), "unit": u}
            for nm, v, u in zip(result.structure.names, result.base_params, result.structure.units, strict=True)
        ],
        "base_parameters_max_deviation": deviation,
        "identification": {
            "method": result.method,
            "rank": int(result.rank),
            "condition_number": float(result.condition_number),
            "residual_rms_nm": float(result.residual_rms),
            "n_samples": int(result.n_samples),
            "source": source,
        },
        "end": FORMAT,
    }
    atomic_write_text(Path(path), yaml.safe_dump(doc, sort_keys=False, allow_unicode=True))
    return doc


def load_identified_model(
    path: str | Path, nominal_robot: RobotModel, *, on_inconsistent: str = "refuse"
) -> tuple[RobotModel, FrictionModel | None]:
    """Read a model file: (the nominal robot with the file's inertias and armature, friction or None).

    Raises ModelError when the file is missing, malformed, or made for another robot (name, joint
    names or joint count differ from ``nominal_robot``), and when a body is physically
    inconsistent (pseudo-inertia not positive definite), unless ``on_inconsistent="warn"`` or the
    file's ``accept_physically_inconsistent: true``: then an :class:`InconsistentModelWarning`.
    """
    if on_inconsistent not in ("refuse", "warn"):
        raise ModelError(f"on_inconsistent: expected 'refuse' or 'warn', got {on_inconsistent!r}")
    path = Path(path)
    if not path.is_file():
        raise ModelError(f"identified model file {str(path)!r} does not exist")
    # the scenario loader's YAML reader: UTF-8 only, size and alias-expansion caps, duplicate keys
    # refused (a damaged file is one clear error, never a traceback or a silently wrong model)
    from ..exceptions import ScenarioError
    from ..loading import read_yaml

    try:
        doc = read_yaml(path, file=str(path))
    except ScenarioError as exc:
        raise ModelError(f"{path}: {exc.bare_message}") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ModelError(
            f"{path}: expected an impctl identified-model file (format: {FORMAT}), "
            f"got format {doc.get('format') if isinstance(doc, dict) else type(doc).__name__!r}"
        )
    if doc.get("version") != VERSION:
        raise ModelError(f"{path}: expected version {VERSION}, got {doc.get('version')!r}")
    unknown = [str(k) for k in doc if k not in _KNOWN_KEYS]
    if unknown:
        raise ModelError(f"{path}: unknown key(s) {', '.join(unknown)}; accepted: {', '.join(_KNOWN_KEYS)}")
    missing = [k for k in _REQUIRED_KEYS if k not in doc]
    if missing or doc.get("end") != FORMAT:
        what = f"missing key(s) {', '.join(missing)}" if missing else f"'end' is {doc.get('end')!r}, not {FORMAT!r}"
        raise ModelError(
            f"{path}: incomplete identified-model file ({what}); it may be truncated: "
            "write it again with impctl identify"
        )
    if doc.get("robot") != nominal_robot.name:
        raise ModelError(
            f"{path}: the model was identified for robot {doc.get('robot')!r}, "
            f"but the scenario's robot is {nominal_robot.name!r}"
        )
    names = doc.get("joint_names")
    if names != list(nominal_robot.joint_names):
        raise ModelError(f"{path}: joint names {names} differ from the robot's {nominal_robot.joint_names}")
    n = len(names)
    bodies = doc.get("bodies")
    if not isinstance(bodies, list) or len(bodies) != n:
        raise ModelError(f"{path}: expected 'bodies' with {n} entries (one per joint), got {bodies!r:.80}")
    params = []
    for j, body in enumerate(bodies):
        if isinstance(body, dict) and any(k not in _BODY_KEYS for k in body):
            unknown = [str(k) for k in body if k not in _BODY_KEYS]
            raise ModelError(
                f"{path}: bodies[{j}]: unknown key(s) {', '.join(unknown)}; accepted: {', '.join(_BODY_KEYS)}"
            )
        p = body.get("parameters") if isinstance(body, dict) else None
        if not isinstance(p, list) or len(p) != 10:
            raise ModelError(
                f"{path}: bodies[{j}].parameters must be 10 numbers ({', '.join(INERTIAL_FIELDS)}), got {p!r}"
            )
        try:
            params.append(np.array(p, dtype=float))
        except (TypeError, ValueError):
            raise ModelError(f"{path}: bodies[{j}].parameters must be numbers, got {p!r}") from None
    pi = np.concatenate(params)
    if not np.all(np.isfinite(pi)):
        raise ModelError(f"{path}: inertial parameters must be finite")
    for j in range(n):
        if not pi[10 * j] > 0:
            raise ModelError(f"{path}: body {j} ({names[j]}) has mass {pi[10 * j]} kg; a model needs positive masses")
    bad = inconsistent_bodies(pi, n)
    if bad:
        accept = doc.get("accept_physically_inconsistent", False)
        if not isinstance(accept, bool):
            raise ModelError(f"{path}: accept_physically_inconsistent must be true or false, got {accept!r}")
        what = ", ".join(f"bodies[{j}] ({names[j]}): smallest pseudo-inertia eigenvalue {lam:.3g} kg·m²"
                         for j, lam in bad)
        if on_inconsistent == "refuse" and not accept:
            raise ModelError(
                f"{path}: physically inconsistent inertial parameters ({what}); the pseudo-inertia must be "
                "positive definite, or the controller's M(q) may not be. Re-identify with method: "
                "physically_consistent, or set accept_physically_inconsistent: true in the file to use it anyway"
            )
        warnings.warn(f"{path}: granting a physically inconsistent model ({what})", InconsistentModelWarning,
                      stacklevel=2)
    robot = nominal_robot.with_inertial_parameters(pi)
    arm = doc["armature_kgm2"]
    if arm is not None:
        try:
            arm = np.array(arm, dtype=float)
        except (TypeError, ValueError):
            raise ModelError(f"{path}: armature_kgm2 must be {n} numbers, got {arm!r}") from None
        if arm.shape != (n,) or not np.all(np.isfinite(arm)) or np.any(arm < 0):
            raise ModelError(f"{path}: armature_kgm2 must be {n} numbers >= 0 kg·m², got {arm.tolist()}")
        robot = _with_armature(robot, arm)
    _check_mass_matrix(path, robot, pi, names)
    fr_doc = doc["friction"]
    friction = None
    if fr_doc is not None:
        if not isinstance(fr_doc, dict) or "kind" not in fr_doc:
            raise ModelError(f"{path}: friction must be null or a mapping with a 'kind', got {fr_doc!r}")
        params_fr = {k: v for k, v in fr_doc.items() if k != "kind"}
        try:
            friction = friction_from_config(fr_doc["kind"], n, params_fr)
        except Exception as exc:  # ImpctlError from the friction module
            raise ModelError(f"{path}: friction: {exc}") from None
    return robot, friction
