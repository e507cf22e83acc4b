"""Benchmark: UR10 regressor build + least-squares solve for 50 000 samples.

    .venv/bin/python benchmarks/bench_identification.py [--samples 50000] [--repeat 3]

Columns: 60 inertial (pin.computeJointTorqueRegressor) + 12 viscous/Coulomb friction = 72,
rank 48 (36 inertial base parameters + 12 friction). Prints the best of ``--repeat`` runs for:
the regressor build (preallocated, one Pinocchio call per sample), the per-joint Gram matrices,
the OLS solve on the base columns (Cholesky on the scaled normal equations + one refinement
step on the full residual), and for reference np.linalg.lstsq on the 6N x 48 base regressor.
The base-parameter structure (QR with column pivoting on random samples) is computed once and
timed separately: it depends only on the kinematics.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from impctl.friction import ViscousCoulomb
from impctl.identification import (
    RegressorLayout,
    base_structure,
    build_regressor,
    fourier_excitation,
    simulate_inverse_dynamics,
)
from impctl.identification.least_squares import LinearProblem, _linear
from impctl.model import load_robot


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=50_000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    robot = load_robot("ur10")
    rng = np.random.default_rng(0)
    ref, _ = fourier_excitation(robot, rng, n_candidates=5, optimize=False, period_s=10.0)
    t = np.arange(args.samples) * (500.0 / args.samples)  # 50 periods
    Q, V, A = ref.sample_many(t)
    fr = ViscousCoulomb.roveda_table_iv()
    data = simulate_inverse_dynamics(robot, Q, V, A, t=t, friction=fr, rng=rng, torque_noise_nm=0.5)
    layout = RegressorLayout(6, friction="viscous_coulomb")
    t0 = time.perf_counter()
    structure = base_structure(robot, layout)
    t_struct = time.perf_counter() - t0

    best = {"build": np.inf, "gram": np.inf, "solve": np.inf, "total": np.inf, "lstsq": np.inf}
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        W = build_regressor(robot, layout, data.q, data.v, data.a)
        t1 = time.perf_counter()
        problem = LinearProblem.__new__(LinearProblem)  # reuse W: time the Gram step on its own
        problem.robot, problem.structure, problem.data = robot, structure, data
        problem.W, problem.y, problem.n, problem.N = W, data.tau, 6, data.n_samples
        P = W.shape[2]
        problem.G = np.empty((6, P, P))
        problem.b = np.empty((6, P))
        for j in range(6):
            problem.G[j] = W[:, j, :].T @ W[:, j, :]
            problem.b[j] = W[:, j, :].T @ data.tau[:, j]
        problem.ind = structure.independent
        t2 = time.perf_counter()
        beta, info, cov, _ = _linear(problem, "ols")
        t3 = time.perf_counter()
        best["build"] = min(best["build"], t1 - t0)
        best["gram"] = min(best["gram"], t2 - t1)
        best["solve"] = min(best["solve"], t3 - t2)
        best["total"] = min(best["total"], t3 - t0)
        Wb = np.ascontiguousarray(W[:, :, structure.independent]).reshape(-1, structure.rank)
        t4 = time.perf_counter()
        x_ref, *_ = np.linalg.lstsq(Wb, data.tau.ravel(), rcond=None)
        best["lstsq"] = min(best["lstsq"], time.perf_counter() - t4)
    beta_true = structure.base_parameters(layout.parameter_vector(robot, fr))
    print(
        f"UR10, {args.samples} samples, {layout.n_columns} columns, rank {structure.rank} "
        f"({structure.n_inertial_base} inertial base + {layout.n_friction} friction)"
    )
    print(f"  base structure (once per robot)      {t_struct * 1e3:8.1f} ms")
    print(f"  regressor build (preallocated)       {best['build'] * 1e3:8.1f} ms")
    print(f"  per-joint Gram matrices              {best['gram'] * 1e3:8.1f} ms")
    print(f"  OLS solve + refinement + covariance  {best['solve'] * 1e3:8.1f} ms")
    print(f"  build + solve                        {best['total'] * 1e3:8.1f} ms   (target <= 1500 ms)")
    print(f"  reference: np.linalg.lstsq {Wb.shape[0]}x{Wb.shape[1]}   {best['lstsq'] * 1e3:8.1f} ms")
    print(
        f"  max |beta - beta_lstsq| = {np.max(np.abs(beta - x_ref)):.2e}; "
        f"friction rel. error vs truth (noise 0.5 N·m): "
        f"{np.max(np.abs(beta[-12:] - beta_true[-12:]) / beta_true[-12:]):.2e}; cond = {info['cond']:.4g}"
    )


if __name__ == "__main__":
    main()
