"""The identification result: parameters with names, units, diagnostics and ``predict()``."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..exceptions import IdentificationError
from ..friction import FrictionModel
from ..model import RobotModel
from .regressor import BaseStructure, build_regressor

__all__ = ["IdentificationResult", "linear_friction_values", "friction_to_dict"]


def linear_friction_values(structure: BaseStructure, beta: np.ndarray) -> np.ndarray:
    """Values of the linear friction columns (layout order) read from base parameters β."""
    sl = structure.layout.friction_slice
    pos = {int(c): i for i, c in enumerate(structure.independent)}
    bad = [
        structure.names_standard[c]
        for c in range(sl.start, sl.stop)
        if c not in pos or np.count_nonzero(structure.K[pos[c]]) != 1
    ]
    if bad:
        raise IdentificationError(f"friction columns {bad} are not base parameters of their own")
    return np.array([beta[pos[c]] for c in range(sl.start, sl.stop)])


@dataclass
class IdentificationResult:
    """What an identification produced.

    Parameters (``params``, ``names``, ``units``, ``standard_errors``, same order):
    the r base parameters β = K π of the linear layout (``structure``; linear friction columns
    are base parameters of their own), followed by the parameters of a nonlinear friction model
    when one was fitted on top (the exponential model, Roveda eq. (25)).

    Attributes:
        robot: the model whose kinematics built the regressor (the nominal; its inertias unused).
        structure: the base-parameter structure (names as linear combinations, K).
        method: ``"ols"``, ``"wls"``, ``"exponential_nls"``, ``"physically_consistent"`` or
            ``"roveda_mass_com"``.
        base_params: β (r,). base_std_errors: their standard errors (r,) (see ``notes``).
        nonlinear_friction: the fitted nonlinear friction model, or None.
        nonlinear_friction_std_errors: standard errors of its ``params_vector()``, or None.
        standard_params: a full standard vector π (P,) of the linear layout when the method
            produces one (physically consistent fit, masses + CoMs fit), else None.
        rank: rank of the data regressor (base columns + nonlinear friction parameters).
        condition_number: 2-norm condition number of the data's base regressor W_b;
            condition_number_scaled: the same after scaling every column to unit norm.
        residual_rms_per_joint: RMS of τ_measured − τ_predicted on the training data (n,), N·m.
        n_samples: number of training samples. joint_weights: the WLS weights 1/σ_j² (n,) or None.
        covariance: covariance of ``params`` (len(params), len(params)).
        notes: free-form remarks (clipped friction, standard-error approximations, ...).
        extra: diagnostics: ``regularized`` (bool), ``unidentifiable`` (base parameter names),
            ``optimizer`` ({converged, evaluations, message}) of a nonlinear fit.
    """

    robot: RobotModel
    structure: BaseStructure
    method: str
    base_params: np.ndarray
    base_std_errors: np.ndarray
    rank: int
    condition_number: float
    condition_number_scaled: float
    residual_rms_per_joint: np.ndarray
    n_samples: int
    covariance: np.ndarray
    nonlinear_friction: FrictionModel | None = None
    nonlinear_friction_std_errors: np.ndarray | None = None
    standard_params: np.ndarray | None = None
    joint_weights: np.ndarray | None = None
    notes: list[str] = field(default_factory=list)
    extra: dict = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    """Problems a user must know about (ill-conditioned data and the regularised fallback, a
    nonlinear fit that did not converge); empty for a clean identification."""

    # -- parameters
    @property
    def params(self) -> np.ndarray:
        if self.nonlinear_friction is None:
            return self.base_params.copy()
        return np.concatenate([self.base_params, self.nonlinear_friction.params_vector()])

    @property
    def names(self) -> list[str]:
        out = list(self.structure.names)
        if self.nonlinear_friction is not None:
            out += self.nonlinear_friction.param_names()
        return out

    @property
    def units(self) -> list[str]:
        out = list(self.structure.units)
        if self.nonlinear_friction is not None:
            out += self.nonlinear_friction.param_units()
        return out

    @property
    def standard_errors(self) -> np.ndarray:
        if self.nonlinear_friction is None:
            return self.base_std_errors.copy()
        se = self.nonlinear_friction_std_errors
        if se is None:
            se = np.full(self.nonlinear_friction.params_vector().size, np.nan)
        return np.concatenate([self.base_std_errors, se])

    @property
    def residual_rms(self) -> float:
        return float(np.sqrt(np.mean(self.residual_rms_per_joint**2)))

    @property
    def layout(self):
        return self.structure.layout

    def friction_model(self) -> FrictionModel | None:
        """The identified friction: the nonlinear model, or the linear columns' viscous + Coulomb model."""
        if self.nonlinear_friction is not None:
            return self.nonlinear_friction
        layout = self.structure.layout
        if not layout.n_friction:
            return None
        return layout.friction_model(self.linear_friction_params())

    def linear_friction_params(self) -> np.ndarray:
        """Values of the linear friction columns (layout order), read from β."""
        return linear_friction_values(self.structure, self.base_params)

    # -- prediction
    def predict(self, Q, V, A) -> np.ndarray:
        """Predicted joint torques (N, n) in N·m at (q, q̇, q̈) samples (N, n)."""
        W = build_regressor(self.robot, self.structure.layout, Q, V, A)
        x = np.zeros(self.structure.K.shape[1])
        x[self.structure.independent] = self.base_params
        tau = W @ x
        if self.nonlinear_friction is not None:
            tau += self.nonlinear_friction.torque_many(np.asarray(V, float))
        return tau

    def predict_data(self, data) -> np.ndarray:
        return self.predict(data.q, data.v, data.a)

    # -- export
    def parameter_table(self) -> list[dict]:
        se = self.standard_errors
        out = []
        for name, unit, value, s in zip(self.names, self.units, self.params, se, strict=True):
            rel = float(100.0 * s / abs(value)) if value != 0 and np.isfinite(s) else None
            out.append(
                {
                    "name": name,
                    "value": float(value),
                    "unit": unit,
                    "std_error": float(s) if np.isfinite(s) else None,
                    "relative_std_error_percent": rel,
                }
            )
        return out

    def to_dict(self) -> dict:
        fr = self.friction_model()
        return {
            "robot": self.robot.name,
            "joint_names": self.robot.joint_names,
            "method": self.method,
            "layout": self.structure.layout.to_dict(),
            "n_base_parameters": int(self.structure.rank),
            "n_inertial_base_parameters": int(self.structure.n_inertial_base),
            "rank": int(self.rank),
            "condition_number": float(self.condition_number),
            "condition_number_scaled": float(self.condition_number_scaled),
            "n_samples": int(self.n_samples),
            "residual_rms_nm": float(self.residual_rms),
            "residual_rms_per_joint_nm": [float(x) for x in self.residual_rms_per_joint],
            "joint_weights": None if self.joint_weights is None else [float(w) for w in self.joint_weights],
            "parameters": self.parameter_table(),
            "friction": None if fr is None else friction_to_dict(fr),
            "unidentifiable_standard_parameters": list(self.structure.unidentifiable),
            "notes": list(self.notes),
        }


def friction_to_dict(fr: FrictionModel) -> dict:
    """A friction model as a config mapping accepted by :func:`impctl.friction.friction_from_config`."""
    out: dict = {"kind": fr.kind}
    n = fr.n_joints
    vec = fr.params_vector()
    for k, name in enumerate(fr._param_fields):
        out[name] = [float(x) for x in vec[k * n : (k + 1) * n]]
    for name in fr._option_fields:
        value = getattr(fr, name)
        out[name] = bool(value) if isinstance(value, (bool, np.bool_)) else float(value)
    return out
