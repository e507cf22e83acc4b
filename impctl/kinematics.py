"""The robot's kinematics without its dynamics: what a model-free controller is granted.

A controller granted ``model: none`` (and every controller, as ``ControllerContext.kinematics``)
receives a :class:`KinematicsOnlyModel`: frames, joint names, sizes, limits, forward kinematics
and Jacobians. Asking it for inertias, masses or dynamics raises :class:`ModelError`, and the
Pinocchio model it hands out for kinematic calls has every body inertia replaced by NaN, so a
dynamics call on it (``pin.rnea``, ``pin.crba``, ...) returns NaN instead of the true values.
"Model-free" is thereby enforced by construction, not left to convention.
"""

from __future__ import annotations

from typing import Any, NoReturn

import numpy as np
import pinocchio as pin

from .exceptions import ModelError
from .model import RobotModel


class KinematicsOnlyModel:
    """Kinematics of ``robot`` (frames, joints, sizes, limits); no inertias, no dynamics."""

    __slots__ = ("_name", "_kinematic_model", "tool_frame", "q_home", "_effort")

    def __init__(self, robot: RobotModel):
        m = pin.Model(robot.model)
        poison = pin.Inertia.FromDynamicParameters(np.full(10, np.nan))
        for i in range(1, m.njoints):
            m.inertias[i] = poison
        m.armature[:] = np.nan
        self._name = robot.name
        self._kinematic_model = m
        self.tool_frame = robot.tool_frame
        self.q_home = robot.q_home
        self._effort = np.array(robot.model.effortLimit)

    # --- kinematics ------------------------------------------------------------------------------
    @property
    def name(self) -> str:
        return self._name

    @property
    def kinematic_model(self) -> pin.Model:
        """A ``pin.Model`` for kinematic calls (forwardKinematics, Jacobians); its inertias are NaN."""
        return self._kinematic_model

    @property
    def nq(self) -> int:
        return int(self._kinematic_model.nq)

    @property
    def nv(self) -> int:
        return int(self._kinematic_model.nv)

    @property
    def joint_names(self) -> list[str]:
        m = self._kinematic_model
        return [m.names[i] for i in range(1, m.njoints)]

    @property
    def frame_names(self) -> list[str]:
        return [f.name for f in self._kinematic_model.frames]

    def create_data(self) -> pin.Data:
        return self._kinematic_model.createData()

    def frame_id(self, name: str) -> int:
        m = self._kinematic_model
        if not m.existFrame(name):
            raise ModelError(f"robot {self._name!r} has no frame {name!r}; valid frames: {', '.join(self.frame_names)}")
        return int(m.getFrameId(name))

    @property
    def position_limits(self) -> tuple[np.ndarray, np.ndarray]:
        m = self._kinematic_model
        return np.array(m.lowerPositionLimit), np.array(m.upperPositionLimit)

    @property
    def velocity_limit(self) -> np.ndarray:
        return np.array(self._kinematic_model.velocityLimit)

    @property
    def effort_limit(self) -> np.ndarray:
        """Joint torque limits (N·m): an actuator rating, not a dynamic parameter."""
        return self._effort.copy()

    def frame_position(self, q: Any, frame: str | None = None) -> np.ndarray:
        """Position of ``frame`` (default the tool frame) in the world (m) at configuration q (rad)."""
        m = self._kinematic_model
        d = m.createData()
        pin.framesForwardKinematics(m, d, np.asarray(q, dtype=float))
        return np.array(d.oMf[self.frame_id(frame or self.tool_frame)].translation)

    # --- refused ---------------------------------------------------------------------------------
    def _refuse(self, what: str) -> NoReturn:
        raise ModelError(
            f"{what}: this controller was granted the kinematics of {self._name!r} only (controller.model: none); "
            "grant a model (nominal, perturbed or identified:PATH) to use inertias or dynamics"
        )

    @property
    def model(self) -> NoReturn:
        """Refused: the full ``pin.Model`` carries the inertias (use :attr:`kinematic_model`)."""
        self._refuse("the full Pinocchio model")

    @property
    def gravity(self) -> NoReturn:
        self._refuse("gravity")

    def inertial_parameters(self) -> NoReturn:
        self._refuse("inertial parameters")

    def mass_matrix(self, *args: Any, **kwargs: Any) -> NoReturn:
        self._refuse("the mass matrix")

    def perturbed(self, *args: Any, **kwargs: Any) -> NoReturn:
        self._refuse("a perturbed model")

    def with_payload(self, *args: Any, **kwargs: Any) -> NoReturn:
        self._refuse("a model with a payload")

    def __repr__(self) -> str:
        return f"KinematicsOnlyModel({self._name!r}, nq={self.nq}, tool_frame={self.tool_frame!r})"
