"""FIGAROH's UR10 identification protocol, reproduced with impctl (and with FIGAROH if available).

    .venv/bin/python benchmarks/figaroh_protocol.py [--figaroh-python PATH] [--seed 0]

Protocol (as the FIGAROH UR10 example is described in impctl issue #4): the UR10 URDF is the
truth (60 standard inertial parameters, no friction, no armature); training along a 5-harmonic
Fourier trajectory (period 10 s) sampled at 100 Hz for 10 s; Gaussian torque noise of 1 % and
5 % of each joint's effort RMS added to the training AND validation torques; validation along
a second Fourier trajectory (another seed); per-joint NRMSE = RMSE / std(measured torque).

impctl side: :func:`impctl.identification.fourier_excitation` (coefficients optimised for the
condition number of the 36-column base regressor, within position / velocity limits, starting
and ending at rest), OLS on the base parameters.

FIGAROH side (never an impctl dependency): FIGAROH is run on the SAME arrays, in a separate
interpreter that has ``figaroh`` installed (``--figaroh-python``, or ``$FIGAROH_PYTHON``, or the
current interpreter if it imports figaroh), with its own building blocks:
``build_regressor_basic``, ``get_index_eliminate`` / ``build_regressor_reduced``,
``QRDecomposer.double_decomposition`` (base parameters) and ``redistribute_min_norm`` (to predict
the validation torques). The worker part of this file imports only numpy, pinocchio and figaroh.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path


def figaroh_worker(npz_path: str, out_path: str) -> None:
    import numpy as np
    import pinocchio as pin
    from figaroh.identification.parameter import get_standard_parameters
    from figaroh.tools.qrdecomposition import QRDecomposer, redistribute_min_norm
    from figaroh.tools.regressor import build_regressor_basic, build_regressor_reduced, get_index_eliminate

    z = np.load(npz_path)
    urdf = str(z["urdf"])
    model = pin.buildModelFromUrdf(urdf)

    class _Robot:  # what build_regressor_basic needs: .model and .data
        def __init__(self, m):
            self.model, self.data = m, m.createData()

    robot = _Robot(model)
    cfg = {
        "has_friction": False,
        "has_actuator_inertia": False,
        "has_joint_offset": False,
        "is_joint_torques": True,
        "is_external_wrench": False,
        "act_idxv": list(range(model.nv)),
    }
    out = {}
    for level in z["levels"]:
        key = f"{float(level):g}"
        q, v, a, tau = (z[f"train_{k}_{key}"] for k in ("q", "v", "a", "tau"))
        N, n = q.shape
        W = build_regressor_basic(robot, q, v, a, cfg)  # rows joint-major: j*N + i
        params_std = get_standard_parameters(model, cfg)
        idx_e, params_r = get_index_eliminate(W, params_std, tol_e=1e-6)
        W_e = build_regressor_reduced(W, idx_e)
        tau_jm = tau.T.reshape(-1)
        dec = QRDecomposer()
        W_b, base_dict, names, phi_b = dec.double_decomposition(tau_jm, W_e, params_r)[:4]
        theta = redistribute_min_norm(dec.M, np.asarray(phi_b))
        qv, vv, av, tv = (z[f"val_{k}_{key}"] for k in ("q", "v", "a", "tau"))
        Wv = build_regressor_reduced(build_regressor_basic(robot, qv, vv, av, cfg), idx_e)
        pred = (Wv @ theta).reshape(n, -1).T
        rms = np.sqrt(np.mean((tv - pred) ** 2, axis=0))
        out[key] = {
            "n_base": int(len(phi_b)),
            "cond": float(np.linalg.cond(W_b)),
            "nrmse": (rms / np.std(tv, axis=0)).tolist(),
            "rms_nm": rms.tolist(),
        }
    Path(out_path).write_text(json.dumps(out))


def main() -> None:
    import numpy as np

    from impctl.identification import (
        RegressorLayout,
        fourier_excitation,
        identify,
        simulate_inverse_dynamics,
        validation_metrics,
    )
    from impctl.model import load_robot

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--figaroh-python", default=os.environ.get("FIGAROH_PYTHON"))
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    robot = load_robot("ur10")
    layout = RegressorLayout(6, friction="none")
    rng = np.random.default_rng(args.seed)
    train_ref, train_rep = fourier_excitation(robot, rng, n_harmonics=5, period_s=10.0, layout=layout)
    val_ref, val_rep = fourier_excitation(
        robot, rng, n_harmonics=5, period_s=10.0, layout=layout, optimize=False, n_candidates=1
    )
    t = np.arange(0.0, 10.0, 0.01)  # 10 s at 100 Hz
    clean_train = simulate_inverse_dynamics(robot, *train_ref.sample_many(t), t=t)
    clean_val = simulate_inverse_dynamics(robot, *val_ref.sample_many(t), t=t)
    print(
        f"UR10 (example-robot-data URDF as the truth), 5-harmonic Fourier, 10 s at 100 Hz: {t.size} samples"
    )
    print(
        f"  training trajectory: cond(W_b) = {train_rep['condition_number']:.4g} "
        f"(column-scaled {train_rep['condition_number_scaled']:.4g}), "
        f"limit violations: {train_rep['violations']}"
    )
    print(f"  validation trajectory (random, not optimised): cond(W_b) = {val_rep['condition_number']:.4g}")
    levels = (0.01, 0.05)
    arrays = {"urdf": np.array(str(robot.urdf_path)), "levels": np.array(levels)}
    ours = {}
    for level in levels:
        key = f"{level:g}"
        s_tr = level * np.sqrt(np.mean(clean_train.tau**2, axis=0))
        s_va = level * np.sqrt(np.mean(clean_val.tau**2, axis=0))
        tr = clean_train.with_tau(clean_train.tau + rng.standard_normal(clean_train.tau.shape) * s_tr)
        va = clean_val.with_tau(clean_val.tau + rng.standard_normal(clean_val.tau.shape) * s_va)
        res = identify(tr, robot, friction="none", method="ols")
        met = validation_metrics(va.tau, res.predict_data(va))
        ours[key] = {
            "n_base": res.structure.rank,
            "cond": res.condition_number,
            **met,
            "sigma": s_va.tolist(),
        }
        res_w = identify(tr, robot, friction="none", method="wls")
        ours[key]["wls"] = validation_metrics(va.tau, res_w.predict_data(va))
        for name, d in (("train", tr), ("val", va)):
            for k in ("q", "v", "a", "tau"):
                arrays[f"{name}_{k}_{key}"] = getattr(d, k)
    fig = None
    py = args.figaroh_python
    if py is None:
        try:
            import figaroh  # noqa: F401

            py = sys.executable
        except ImportError:
            py = None
    if py is None:
        print(
            "  FIGAROH: not available (pip install figaroh into another environment, "
            "pass --figaroh-python)"
        )
    else:
        with tempfile.TemporaryDirectory() as tmp:
            npz, out = Path(tmp) / "data.npz", Path(tmp) / "out.json"
            np.savez(npz, **arrays)
            proc = subprocess.run(
                [py, __file__, "--worker", str(npz), str(out)], capture_output=True, text=True
            )
            if proc.returncode != 0 or not out.is_file():
                print(f"  FIGAROH run failed (exit {proc.returncode}): {proc.stderr.strip()[-800:]}")
            else:
                fig = json.loads(out.read_text())
    for level in levels:
        key = f"{level:g}"
        o = ours[key]
        print(
            f"\nnoise {100 * level:g} % of each joint's effort RMS (sigma = "
            + ", ".join(f"{s:.3g}" for s in o["sigma"])
            + " N·m)"
        )
        print("  NRMSE per joint          " + "  ".join(f"   j{j + 1}  " for j in range(6)))
        print(f"  impctl ({o['n_base']} base, OLS)   " + "  ".join(f"{x:8.5f}" for x in o["nrmse"]))
        print("  impctl (WLS)             " + "  ".join(f"{x:8.5f}" for x in o["wls"]["nrmse"]))
        if fig is not None:
            f = fig[key]
            print(f"  FIGAROH ({f['n_base']} base)       " + "  ".join(f"{x:8.5f}" for x in f["nrmse"]))
        print("  RMS [N·m] impctl         " + "  ".join(f"{x:8.4f}" for x in o["rms_nm"]))
        print("  RMS [N·m] impctl WLS     " + "  ".join(f"{x:8.4f}" for x in o["wls"]["rms_nm"]))
        if fig is not None:
            print("  RMS [N·m] FIGAROH        " + "  ".join(f"{x:8.4f}" for x in fig[key]["rms_nm"]))
            print(f"  cond(W_b): impctl {o['cond']:.4g}, FIGAROH {fig[key]['cond']:.4g}")


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "--worker":
        figaroh_worker(sys.argv[2], sys.argv[3])
    else:
        main()
