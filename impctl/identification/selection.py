"""Automatic choice of the friction model: fit every candidate, keep the one that predicts
SEPARATE validation data best; the Bayesian information criterion on the training data is
reported beside it.

Candidates (``CANDIDATES``): no friction; viscous + Coulomb (Roveda eq. (26)); viscous +
Coulomb + a constant offset per joint; the exponential (Stribeck) model of Roveda eq. (25)
(nonlinear least squares on top of the linear fit). Each is fitted on the training data with
the same inertial layout and method, and scored by

* validation RMS (N·m): sqrt(mean over samples and joints of (τ_val − τ̂)²) on the validation
  data — the selection criterion: the candidate with the FEWEST parameters whose validation RMS
  is within ``tolerance`` (default 1 %) of the lowest (nested models tie on data they both
  fit, and the simpler one is kept);
* BIC = N n ln(RSS / (N n)) + p ln(N n) on the training data (p = number of identified
  parameters, RSS the residual sum of squares over all N samples and n joints) — reported
  only: with correlated (filtered) residuals the effective sample count is far below N n and
  BIC favours the larger model.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..exceptions import IdentificationError
from ..model import RobotModel
from .data import IdentificationData
from .least_squares import identify
from .result import IdentificationResult

__all__ = ["CANDIDATES", "FrictionSelection", "select_friction_model"]

#: (label, identify() friction, offset)
CANDIDATES = (
    ("none", "none", False),
    ("viscous_coulomb", "viscous_coulomb", False),
    ("viscous_coulomb_offset", "viscous_coulomb", True),
    ("exponential", "exponential", False),
)


@dataclass
class FrictionSelection:
    """The candidates' scores and the choice. ``scores[label]`` = {n_parameters, train_rms_nm,
    bic, validation_rms_nm, validation_rms_per_joint_nm}; ``results[label]`` the fits."""

    chosen: str
    chosen_by_bic: str
    scores: dict = field(default_factory=dict)
    results: dict = field(default_factory=dict)

    @property
    def result(self) -> IdentificationResult:
        return self.results[self.chosen]

    def table(self) -> str:
        """Plain-text table, one candidate per line, the choice marked."""
        lines = [f"{'friction model':24s} {'params':>6s} {'train RMS':>10s} {'BIC':>12s} {'valid. RMS':>10s}"]
        for label, s in self.scores.items():
            mark = " <- chosen (validation)" if label == self.chosen else ""
            mark += " <- BIC" if label == self.chosen_by_bic else ""
            lines.append(f"{label:24s} {s['n_parameters']:6d} {s['train_rms_nm']:10.4f} {s['bic']:12.1f} "
                         f"{s['validation_rms_nm']:10.4f}{mark}")
        return "\n".join(lines)


def select_friction_model(
    train: IdentificationData,
    validation: IdentificationData,
    nominal: RobotModel,
    *,
    armature: bool = False,
    method: str = "wls",
    candidates=CANDIDATES,
    validation_tau: np.ndarray | None = None,
    tolerance: float = 0.01,
    **identify_kwargs,
) -> FrictionSelection:
    """Fit each candidate on ``train``, score it on ``validation`` (against ``validation_tau`` if
    given, e.g. the raw torques, else ``validation.tau``) and choose the fewest-parameter
    candidate within ``tolerance`` (relative) of the lowest validation RMS."""
    if not candidates:
        raise IdentificationError("select_friction_model: no candidates")
    y_val = validation.tau if validation_tau is None else np.asarray(validation_tau, dtype=float)
    if y_val.shape != validation.tau.shape:
        raise IdentificationError(f"validation_tau: expected shape {validation.tau.shape}, got {y_val.shape}")
    scores, results = {}, {}
    for label, fr, offset in candidates:
        m = method if fr != "exponential" or method in ("ols", "wls") else "wls"
        res = identify(train, nominal, friction=fr, offset=offset, armature=armature, method=m, **identify_kwargs)
        r_train = train.tau - res.predict_data(train)
        r_val = y_val - res.predict_data(validation)
        N, n = r_train.shape
        p = int(len(res.params))
        rss = float(np.sum(r_train**2))
        scores[label] = {
            "n_parameters": p,
            "train_rms_nm": float(np.sqrt(rss / (N * n))),
            "bic": float(N * n * np.log(rss / (N * n)) + p * np.log(N * n)),
            "validation_rms_nm": float(np.sqrt(np.mean(r_val**2))),
            "validation_rms_per_joint_nm": np.sqrt(np.mean(r_val**2, axis=0)).tolist(),
        }
        results[label] = res
    best = min(s["validation_rms_nm"] for s in scores.values())
    near = [k for k in scores if scores[k]["validation_rms_nm"] <= (1.0 + tolerance) * best]
    chosen = min(near, key=lambda k: (scores[k]["n_parameters"], scores[k]["validation_rms_nm"]))
    by_bic = min(scores, key=lambda k: scores[k]["bic"])
    return FrictionSelection(chosen, by_bic, scores, results)
