"""Nominal (CAD) models used as the starting point and prior of an identification.

Roveda et al., Table II, gives the UR10's CAD link masses [kg] and principal inertias
[kg·m²] but no centres of mass. :func:`roveda_table_ii_nominal` combines Table II's masses and
inertias (taken as the diagonal inertia about each link's CoM, in the link-frame axes) with the
CoMs of example-robot-data's UR10 URDF. Deviation: the CoMs are not the paper's (it gives none).
Table II's link 6 inertia (1e-4, 2e-4, 1e-4) lies exactly on the triangle-inequality boundary
(I_yy = I_xx + I_zz: a flat body), so its pseudo-inertia is only positive semi-definite.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..exceptions import IdentificationError
from ..model import RobotModel

__all__ = ["ROVEDA_TABLE_II", "roveda_table_ii_nominal", "nominal_model"]

ROVEDA_TABLE_II = {
    "mass_kg": (7.78, 10.0, 2.2, 1.96, 1.96, 0.2),
    "inertia_x_kgm2": (0.006, 0.2, 0.09, 0.001, 0.001, 0.0001),
    "inertia_y_kgm2": (0.005, 0.2, 0.09, 0.0009, 0.0007, 0.0002),
    "inertia_z_kgm2": (0.006, 0.02, 0.004, 0.0007, 0.0009, 0.0001),
}
"""Roveda Table II: CAD link masses and principal inertias of the UR10, links 1..6."""


def roveda_table_ii_nominal(robot: RobotModel) -> RobotModel:
    """The UR10 with Table II's masses and inertias and the URDF's CoMs (see the module docstring)."""
    if robot.nv != 6 or robot.model.njoints != 7:
        raise IdentificationError(
            f"Roveda Table II is for the 6-joint UR10; robot {robot.name!r} has {robot.nv} joints"
        )
    m = pin.Model(robot.model)
    t = ROVEDA_TABLE_II
    for j in range(6):
        old = m.inertias[j + 1]
        inertia = np.diag([t["inertia_x_kgm2"][j], t["inertia_y_kgm2"][j], t["inertia_z_kgm2"][j]])
        m.inertias[j + 1] = pin.Inertia(t["mass_kg"][j], np.array(old.lever), inertia)
    params = np.concatenate([m.inertias[i].toDynamicParameters() for i in range(1, 7)])
    return robot.with_inertial_parameters(params)


def nominal_model(robot: RobotModel, kind: str) -> RobotModel:
    """``kind``: ``"urdf"`` (the robot as loaded) or ``"roveda_table_ii"`` (UR10 only)."""
    if kind == "urdf":
        return robot
    if kind == "roveda_table_ii":
        return roveda_table_ii_nominal(robot)
    raise IdentificationError(f"unknown nominal model {kind!r}; accepted: urdf, roveda_table_ii")
