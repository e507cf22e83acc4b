"""Why Roveda's friction-learning figure depends on the robot's rotor inertia: the floor of P_E.

Roveda's impedance (V-A: M = 5 kg·m² on every axis, K = [5000×3, 250×3], ξ = 0.7, 125 Hz) reacts
to an UNMODELLED joint torque d (friction left uncompensated, the 2 % mass error, the torque that
acts one period late) like a task wrench shaped by the ratio of the target inertia to the arm's
own: M Δẍ + D Δẋ + K Δx = M Λ⁻¹ J⁻ᵀ d, so the quasi-static stiffness against d is Λ M⁻¹ K
(:class:`impctl.controllers.roveda.RovedaFrictionImpedance`). The learner's signal E = −Jᵀ K Δx
carries the same factor M Λ⁻¹.

For each robot (the example-robot-data UR10 with an added per-joint armature, 0 = as loaded),
actuation delay and rotational target inertia, this prints:
- eig(Λ M⁻¹ K) over the rotational directions at q0 (N·m/rad): the stiffness against d;
- P_E(0): the learner's index without friction compensation (the paper's iteration 0);
- the floor: P_E with the TRUE Table I friction compensated (no learner can do better, its
  residual is the mass error and the delay);
- floor / P_E(0): a lower bound of any learner's P_best / P(0) (the acceptance bar is 0.5).

Run: ``.venv/bin/python benchmarks/roveda_envelope.py``. Setup as ``roveda_reproduction.py``.

Measured (issue #12), delay 1 / 0 periods, M_rot = 5 kg·m²: floor / P_E(0) = 0.714 / 0.601 on the
bare UR10 (eig Λ M⁻¹ K rot 0.026, 0.30, 0.67 N·m/rad), 0.102 / 0.076 with 0.01 kg·m² armature,
0.086 / 0.081 with 0.03, 0.193 / 0.183 with 0.1 (4.8–5.5 N·m/rad). A rotational target inertia
near the bare wrist's (M_rot = 0.05 kg·m²) lowers the floor to 0.255 P_E(0) without delay but
raises it to 2.0 P_E(0) with the 8 ms delay: on the bare robot no M_rot meets the 0.5 bar at 125 Hz
with a one-period delay. The rule itself (roveda_reproduction.py --part friction, 40 iterations):
P_best / P(0) = 0.977 (bare), 0.930 (0.01 kg·m²), 0.520 (0.1 kg·m², k_opt = 16).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent))
import roveda_reproduction as rr  # noqa: E402

from impctl.controllers.roveda import RovedaFrictionImpedance  # noqa: E402
from impctl.friction import Exponential  # noqa: E402


def rotational_stiffness(robot, q0, m_rot: float) -> np.ndarray:
    model, data = robot.model, robot.model.createData()
    M = pin.crba(model, data, q0)
    M = np.triu(M) + np.triu(M, 1).T
    J = pin.computeFrameJacobian(model, data, q0, model.getFrameId("tool0"), pin.LOCAL_WORLD_ALIGNED)
    lam = np.linalg.inv(J @ np.linalg.solve(M, J.T))
    target = np.diag([5.0, 5.0, 5.0, m_rot, m_rot, m_rot])
    stiffness = np.diag([5000.0] * 3 + [250.0] * 3)
    eig = np.sort(np.linalg.eigvals(lam @ np.linalg.inv(target) @ stiffness).real)
    return eig[:3]  # the three smallest: the rotational directions


def main() -> None:
    print(f"{'armature kg·m²':>14s} {'delay':>5s} {'M_rot kg·m²':>11s} {'eig(Λ M⁻¹ K) rot N·m/rad':>27s} "
          f"{'P_E(0) N·m':>10s} {'floor N·m':>9s} {'floor/P_E(0)':>12s} {'pos rms mm (floor)':>18s}", flush=True)
    for armature in (0.0, 0.01, 0.03, 0.1):
        for delay in (1, 0):
            for m_rot in (5.0, 0.05):
                rr.ARMATURE, rr.ACTUATION_DELAY = armature, delay
                task = rr.FrictionTask()
                task.controller = RovedaFrictionImpedance(
                    task.ctx, inertia=[5.0, 5.0, 5.0, m_rot, m_rot, m_rot])
                none = rr.tracking(task.run(None))
                floor = rr.tracking(task.run(Exponential.roveda_table_i()))
                eig = rotational_stiffness(task.nominal, task.q0, m_rot)
                ratio = floor["P_E"] / none["P_E"]
                status = "" if none["status"] == floor["status"] == "ok" else f"  {none['status']}/{floor['status']}"
                print(f"{armature:14.2f} {delay:5d} {m_rot:11.2f} {' '.join(f'{x:8.3g}' for x in eig):>27s} "
                      f"{none['P_E']:10.3f} {floor['P_E']:9.3f} {ratio:12.3f} {floor['pos_rms_mm']:18.3f}{status}",
                      flush=True)


if __name__ == "__main__":
    main()
