"""Validation report: per-joint RMS torque error (Roveda eq. (29), Table VI layout), NRMSE, and
measured-vs-predicted torque plots.

* RMS_j = sqrt(mean_t (τ_msr,j − τ_est,j)²)                       N·m   (Roveda eq. (29))
* NRMSE_j = RMS_j / std_t(τ_msr,j)                              (FIGAROH's per-joint definition)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from ..trajectory import atomic_write_text
from .data import IdentificationData
from .result import IdentificationResult

__all__ = [
    "ROVEDA_TABLE_VI",
    "validation_metrics",
    "table_vi_markdown",
    "plot_torques",
    "write_parameters",
    "write_report",
]

ROVEDA_TABLE_VI = (1.2867, 2.2024, 1.7046, 1.5207, 1.5280, 1.6764)
"""Roveda Table VI: RMS torque error per joint along the Table V validation trajectory [N·m] (real UR10)."""


def validation_metrics(measured: np.ndarray, predicted: np.ndarray) -> dict:
    """Per-joint RMS error (eq. (29)), NRMSE, max |error|, R² and measured RMS / std, all (n,) lists."""
    measured = np.asarray(measured, float)
    err = measured - np.asarray(predicted, float)
    rms = np.sqrt(np.mean(err**2, axis=0))
    std = np.std(measured, axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        nrmse = np.where(std > 0, rms / std, np.inf)
        r2 = np.where(std > 0, 1.0 - rms**2 / std**2, -np.inf)
    return {
        "rms_nm": rms.tolist(),
        "nrmse": nrmse.tolist(),
        "max_abs_error_nm": np.max(np.abs(err), axis=0).tolist(),
        "r2": r2.tolist(),
        "measured_rms_nm": np.sqrt(np.mean(measured**2, axis=0)).tolist(),
        "measured_std_nm": std.tolist(),
        "n_samples": int(measured.shape[0]),
    }


def _row(label: str, values) -> str:
    return f"| {label} | " + " | ".join(f"{v:.4f}" for v in values) + " |"


def table_vi_markdown(rows: dict[str, list[float]], n: int, unit: str = "[N m]") -> str:
    """Markdown table in Roveda Table VI's layout: one column per joint, one row per entry of ``rows``."""
    head = "| " + unit + " | " + " | ".join(str(j + 1) for j in range(n)) + " |"
    sep = "|---|" + "---:|" * n
    return "\n".join([head, sep] + [_row(label, vals) for label, vals in rows.items()])


def plot_torques(
    data: IdentificationData,
    predicted: np.ndarray,
    path: str | Path,
    title: str,
    joint_names: list[str] | None = None,
) -> Path:
    """Measured vs predicted torque per joint, and their difference, saved as PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = data.n_joints
    fig, axes = plt.subplots(n, 1, figsize=(10, 2.0 * n), sharex=True)
    axes = np.atleast_1d(axes)
    for j, ax in enumerate(axes):
        ax.plot(data.t, data.tau[:, j], lw=0.8, label="measured")
        ax.plot(data.t, predicted[:, j], lw=0.8, ls="--", label="predicted")
        ax.plot(data.t, data.tau[:, j] - predicted[:, j], lw=0.6, color="0.5", label="error")
        name = joint_names[j] if joint_names else f"joint {j + 1}"
        ax.set_ylabel(f"τ{j + 1} [N·m]")
        ax.set_title(name, fontsize=8, loc="left")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=7, ncol=3)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_parameters(path: str | Path, result: IdentificationResult, extra: dict | None = None) -> dict:
    """The identified parameters with names, units and standard errors (YAML or JSON by suffix)."""
    doc = result.to_dict()
    if extra:
        doc.update(extra)
    path = Path(path)
    if path.suffix.lower() == ".json":
        import json

        atomic_write_text(path, json.dumps(doc, indent=2))
    else:
        atomic_write_text(path, yaml.safe_dump(doc, sort_keys=False, allow_unicode=True))
    return doc


def write_report(
    path: str | Path,
    *,
    title: str,
    result: IdentificationResult,
    validation: dict,
    training: dict,
    comparisons: dict[str, dict] | None = None,
    paper_table_vi: bool = True,
    noise_sigma_nm: list[float] | None = None,
    notes: list[str] | None = None,
) -> str:
    """Markdown validation report (Table VI layout for the RMS errors, then NRMSE)."""
    n = len(validation["rms_nm"])
    rms_rows = {f"{result.method} (validation)": validation["rms_nm"]}
    nrmse_rows = {f"{result.method} (validation)": validation["nrmse"]}
    for label, metrics in (comparisons or {}).items():
        rms_rows[label] = metrics["rms_nm"]
        nrmse_rows[label] = metrics["nrmse"]
    rms_rows[f"{result.method} (training)"] = training["rms_nm"]
    if noise_sigma_nm is not None:
        rms_rows["torque noise σ"] = noise_sigma_nm
    if paper_table_vi and n == 6:
        rms_rows["Roveda Table VI (real UR10)"] = list(ROVEDA_TABLE_VI)
    lines = [
        f"# {title}",
        "",
        "## RMS torque error per joint (Roveda eq. (29), Table VI layout)",
        "",
        table_vi_markdown(rms_rows, n),
        "",
        "## NRMSE per joint (RMS error / std of the measured torque)",
        "",
        table_vi_markdown(nrmse_rows, n, unit="NRMSE"),
        "",
        "## Identification",
        "",
        f"- method: {result.method}; base parameters: {result.structure.rank} "
        f"({result.structure.n_inertial_base} inertial); rank {result.rank}",
        f"- condition number of the base regressor: {result.condition_number:.4g} "
        f"(column-scaled {result.condition_number_scaled:.4g})",
        f"- training samples: {result.n_samples}; validation samples: {validation['n_samples']}",
        f"- training residual RMS: {result.residual_rms:.4g} N·m",
    ]
    fr = result.friction_model()
    if fr is not None:
        lines += [
            "",
            "## Friction",
            "",
            "| parameter | " + " | ".join(str(j + 1) for j in range(n)) + " |",
            "|---|" + "---:|" * n,
        ]
        vec = fr.params_vector()
        for k, name in enumerate(fr._param_fields):
            vals = vec[k * n : (k + 1) * n]
            unit = fr._param_units[k]
            lines.append(f"| {name} [{unit}] | " + " | ".join(f"{v:.4g}" for v in vals) + " |")
    all_notes = list(result.notes) + list(notes or [])
    if all_notes:
        lines += ["", "## Notes", ""] + [f"- {note}" for note in all_notes]
    text = "\n".join(lines) + "\n"
    atomic_write_text(Path(path), text)
    return text
