"""Robot models: URDF loading through Pinocchio, frames, and perturbed copies.

A :class:`RobotModel` is never mutated after it is built. Every consumer (the plant,
a controller, the viewer) makes its own ``pin.Data`` with :meth:`RobotModel.create_data`.
A plant that differs from what the controller knows is a *perturbed copy*
(:meth:`RobotModel.perturbed`, :meth:`RobotModel.with_payload`).

Sources, by :func:`load_robot`:
- a name from example-robot-data's installed files (``ur10``, ``ur5``, ``ur3``, ``panda``),
- a name from the bundled ``robot_models/`` (``planar_2dof``, ``wam_4dof``, ...),
- a path to a URDF file, or to an MJCF file (``.xml``/``.mjcf``, MuJoCo's format, read by
  Pinocchio's ``buildModelFromMJCF``; e.g. ``robot_models/planar_2dof/planar_2dof.xml``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from .exceptions import ModelError
from .resources import bundled_robot_models, example_robot_data_share

MJCF_SUFFIXES = (".xml", ".mjcf")


@dataclass(frozen=True)
class _ExampleRobot:
    urdf: str  # relative to <share>/example-robot-data/robots
    tool_frame: str
    locked_joints: tuple[str, ...] = ()
    q_home: tuple[float, ...] | None = None


# example-robot-data robots impctl knows by name. The Panda's finger joints are locked
# (at 0) so that the arm is the 7-DoF redundant manipulator controllers expect.
EXAMPLE_ROBOTS: dict[str, _ExampleRobot] = {
    "ur10": _ExampleRobot(
        "ur_description/urdf/ur10_robot.urdf", "tool0", q_home=(0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0)
    ),
    "ur5": _ExampleRobot(
        "ur_description/urdf/ur5_robot.urdf", "tool0", q_home=(0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0)
    ),
    "ur3": _ExampleRobot(
        "ur_description/urdf/ur3_robot.urdf", "tool0", q_home=(0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0)
    ),
    "panda": _ExampleRobot(
        "panda_description/urdf/panda.urdf",
        "panda_hand_tcp",
        locked_joints=("panda_finger_joint1", "panda_finger_joint2"),
        q_home=(0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785),
    ),
}


@dataclass(frozen=True)
class Payload:
    """A rigid payload attached to a frame.

    mass_kg: payload mass (kg); com_m: centre of mass in the frame (m), shape (3,);
    inertia_kgm2: rotational inertia about the CoM in the frame axes (kg·m²), (3, 3).
    """

    frame: str
    mass_kg: float
    com_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia_kgm2: tuple[tuple[float, ...], ...] = ((0.0, 0, 0), (0, 0.0, 0), (0, 0, 0.0))


@dataclass(frozen=True, eq=False)
class RobotModel:
    """An immutable Pinocchio model plus what impctl needs to know about it.

    Attributes:
        name: robot name (example-robot-data name, bundled name, or URDF stem).
        model: the ``pin.Model`` (do not mutate; use :meth:`perturbed`).
        urdf_path: the model file it was built from (URDF, or MJCF for an ``.xml``/``.mjcf``
            path; for visual meshes), or None.
        package_dirs: directories where ``package://`` URIs resolve.
        tool_frame: the default end-effector frame name.
        q_home: a nominal configuration (rad), shape (nq,).
        locked_joints: names of the joints removed from the URDF (held at 0 rad).
    """

    name: str
    model: pin.Model
    urdf_path: Path | None = None
    package_dirs: tuple[str, ...] = ()
    tool_frame: str = ""
    q_home: np.ndarray = field(default=None)  # type: ignore[assignment,arg-type]  # None: pin.neutral
    locked_joints: tuple[str, ...] = ()

    def __post_init__(self):
        if self.q_home is None:
            object.__setattr__(self, "q_home", pin.neutral(self.model))
        q = np.asarray(self.q_home, dtype=float).copy()
        q.setflags(write=False)
        object.__setattr__(self, "q_home", q)

    # --- sizes and names -------------------------------------------------------------------------
    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def nv(self) -> int:
        return self.model.nv

    @property
    def joint_names(self) -> list[str]:
        """Names of the actuated joints (universe excluded), in velocity order."""
        return [self.model.names[i] for i in range(1, self.model.njoints)]

    @property
    def frame_names(self) -> list[str]:
        return [f.name for f in self.model.frames]

    def create_data(self) -> pin.Data:
        """A fresh ``pin.Data``: one per consumer, never shared."""
        return self.model.createData()

    def frame_id(self, name: str) -> int:
        """Frame index of ``name``; :class:`ModelError` listing valid frames if absent."""
        if not self.model.existFrame(name):
            raise ModelError(f"robot {self.name!r} has no frame {name!r}; valid frames: {', '.join(self.frame_names)}")
        return self.model.getFrameId(name)

    def joint_id(self, name: str) -> int:
        if not self.model.existJointName(name):
            raise ModelError(f"robot {self.name!r} has no joint {name!r}; valid joints: {', '.join(self.joint_names)}")
        return self.model.getJointId(name)

    @property
    def gravity(self) -> np.ndarray:
        """Gravity vector in the world frame (m/s²)."""
        return np.array(self.model.gravity.linear)

    @property
    def effort_limit(self) -> np.ndarray:
        """Joint torque limits from the URDF (N·m), shape (nv,)."""
        return np.array(self.model.effortLimit)

    @property
    def position_limits(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array(self.model.lowerPositionLimit), np.array(self.model.upperPositionLimit)

    @property
    def velocity_limit(self) -> np.ndarray:
        return np.array(self.model.velocityLimit)

    # --- inertial parameters -----------------------------------------------------------------
    def inertial_parameters(self) -> np.ndarray:
        """Standard inertial parameters, 10 per joint body, shape (10·nv,) for 1-DoF joints.

        Order per body (Pinocchio's ``toDynamicParameters``): m, m·c_x, m·c_y, m·c_z,
        I_xx, I_xy, I_yy, I_xz, I_yz, I_zz (about the joint frame origin), units kg, kg·m, kg·m².
        """
        return np.concatenate([self.model.inertias[i].toDynamicParameters() for i in range(1, self.model.njoints)])

    def with_inertial_parameters(self, params: np.ndarray, name: str | None = None) -> RobotModel:
        """A copy whose body inertias are the 10-per-body vector ``params`` (see above)."""
        params = np.asarray(params, dtype=float)
        nb = self.model.njoints - 1
        if params.shape != (10 * nb,):
            raise ModelError(f"expected {10 * nb} inertial parameters (10 per body), got shape {params.shape}")
        m = pin.Model(self.model)
        for i in range(nb):
            m.inertias[i + 1] = pin.Inertia.FromDynamicParameters(params[10 * i : 10 * i + 10])
        return self._replace(m, name)

    # --- perturbed copies ----------------------------------------------------------------------
    def perturbed(
        self,
        *,
        mass_scale=1.0,
        mass_offset_kg=0.0,
        com_offset_m=0.0,
        inertia_scale=1.0,
        name: str | None = None,
    ) -> RobotModel:
        """A copy with perturbed body inertias, so a plant can differ from the nominal model.

        Each argument is a scalar (all bodies) or one value per joint body (shape (nv,), or
        (nv, 3) for ``com_offset_m``). New mass = m·mass_scale + mass_offset_kg (kg); the CoM
        (m, in the body frame) moves by com_offset_m; the rotational inertia about the CoM is
        scaled by inertia_scale. Raises :class:`ModelError` if a mass becomes non-positive.
        """
        nb = self.model.njoints - 1

        def per_body(value, label, tail=()):
            arr = np.asarray(value, dtype=float)
            if arr.shape == () or arr.shape == tail:
                return np.broadcast_to(arr, (nb, *tail))
            if arr.shape != (nb, *tail):
                raise ModelError(f"perturbation {label}: expected a scalar or shape {(nb, *tail)}, got {arr.shape}")
            return arr

        ms = per_body(mass_scale, "mass_scale")
        mo = per_body(mass_offset_kg, "mass_offset_kg")
        co = per_body(com_offset_m, "com_offset_m", (3,))
        ins = per_body(inertia_scale, "inertia_scale")
        if not np.all(np.isfinite(ins)) or np.any(ins < 0):
            raise ModelError(
                "perturbation inertia_scale: must be finite and >= 0, "
                f"got {np.asarray(inertia_scale).tolist()}"
            )
        m = pin.Model(self.model)
        for i in range(nb):
            old = m.inertias[i + 1]
            mass = old.mass * ms[i] + mo[i]
            if not mass > 0.0:
                raise ModelError(
                    f"perturbation gives body {i + 1} ({self.model.names[i + 1]}) a mass of {mass} kg; "
                    "masses must stay positive"
                )
            m.inertias[i + 1] = pin.Inertia(mass, old.lever + co[i], old.inertia * ins[i])
        return self._replace(m, name)

    def with_payload(self, payload: Payload, name: str | None = None) -> RobotModel:
        """A copy with ``payload`` rigidly added to the body that carries ``payload.frame``."""
        fid = self.frame_id(payload.frame)
        if payload.mass_kg < 0:
            raise ModelError(f"payload mass must be >= 0 kg, got {payload.mass_kg}")
        rot_inertia = np.asarray(payload.inertia_kgm2, float)
        if (
            rot_inertia.shape != (3, 3)
            or not np.allclose(rot_inertia, rot_inertia.T)
            or np.linalg.eigvalsh(0.5 * (rot_inertia + rot_inertia.T)).min() < -1e-12
        ):
            raise ModelError(
                "payload inertia must be a symmetric positive semi-definite 3x3 matrix (kg·m²), "
                f"got {rot_inertia.tolist()}"
            )
        frame = self.model.frames[fid]
        inertia = pin.Inertia(
            float(payload.mass_kg), np.asarray(payload.com_m, float), np.asarray(payload.inertia_kgm2, float)
        )
        m = pin.Model(self.model)
        jid = frame.parentJoint
        m.inertias[jid] = m.inertias[jid] + frame.placement.act(inertia)
        return self._replace(m, name)

    def with_gravity(self, gravity_mps2) -> RobotModel:
        """A copy with gravity vector ``gravity_mps2`` (m/s², world frame, shape (3,))."""
        g = np.asarray(gravity_mps2, dtype=float)
        if g.shape != (3,) or not np.all(np.isfinite(g)):
            raise ModelError(f"gravity must be 3 finite numbers (m/s²), got {gravity_mps2!r}")
        m = pin.Model(self.model)
        m.gravity = pin.Motion(g, np.zeros(3))
        return self._replace(m, None)

    def with_armature(self, armature_kgm2, name: str | None = None) -> RobotModel:
        """A copy with reflected rotor inertia per joint (``pin.Model.armature``, kg·m²).

        Pinocchio's rnea, crba and aba add it to the mass matrix diagonal (M(q) + diag(armature)).
        A scalar gives every joint the same value.
        """
        arr = np.asarray(armature_kgm2, dtype=float)
        if arr.shape not in ((), (self.nv,)) or not np.all(np.isfinite(arr)) or np.any(arr < 0):
            raise ModelError(f"armature: expected one or {self.nv} finite values >= 0 kg·m², got {arr.tolist()}")
        m = pin.Model(self.model)
        m.armature = np.broadcast_to(arr, (self.nv,)).copy()
        return self._replace(m, name)

    @property
    def armature(self) -> np.ndarray:
        """Reflected rotor inertia per joint (kg·m²), shape (nv,)."""
        return np.array(self.model.armature)

    def _replace(self, model: pin.Model, name: str | None) -> RobotModel:
        return RobotModel(
            name=name or self.name,
            model=model,
            urdf_path=self.urdf_path,
            package_dirs=self.package_dirs,
            tool_frame=self.tool_frame,
            q_home=self.q_home,
            locked_joints=self.locked_joints,
        )

    # --- geometry (viewer) -------------------------------------------------------------------
    def geometry_models(self) -> tuple[pin.GeometryModel, pin.GeometryModel]:
        """(collision, visual) geometry models, loaded on demand from the URDF's meshes."""
        if self.urdf_path is None:
            raise ModelError(f"robot {self.name!r} has no URDF file to load visual geometry from")
        if Path(self.urdf_path).suffix.lower() in MJCF_SUFFIXES:
            path = str(self.urdf_path)
            return (
                pin.buildGeomFromMJCF(self.model, path, pin.GeometryType.COLLISION),
                pin.buildGeomFromMJCF(self.model, path, pin.GeometryType.VISUAL),
            )
        collision = pin.buildGeomFromUrdf(
            self.model, str(self.urdf_path), pin.GeometryType.COLLISION, package_dirs=list(self.package_dirs)
        )
        visual = pin.buildGeomFromUrdf(
            self.model, str(self.urdf_path), pin.GeometryType.VISUAL, package_dirs=list(self.package_dirs)
        )
        return collision, visual


def available_robots() -> dict[str, str]:
    """Robot name -> where it comes from (``example-robot-data`` or the bundled URDF path)."""
    out = {name: "example-robot-data" for name in EXAMPLE_ROBOTS}
    out.update({name: str(path) for name, path in bundled_robot_models().items()})
    return out


def load_robot(
    name_or_path: str, *, tool_frame: str | None = None, gravity_mps2=None, armature_kgm2=None
) -> RobotModel:
    """Load a robot by example-robot-data name, bundled name, URDF path or MJCF path.

    ``tool_frame`` overrides the default end-effector frame; ``gravity_mps2`` (shape (3,))
    overrides Pinocchio's default (0, 0, −9.81) m/s²; ``armature_kgm2`` adds reflected rotor
    inertia per joint (kg·m², scalar or (nv,)). The default tool frame is the robot's known
    end effector for example-robot-data robots, else the URDF's last frame.
    """
    locked: tuple[str, ...] = ()
    q_home = None
    bundled = bundled_robot_models()
    if name_or_path in EXAMPLE_ROBOTS:
        spec = EXAMPLE_ROBOTS[name_or_path]
        share = example_robot_data_share()
        urdf = share / "example-robot-data" / "robots" / spec.urdf
        package_dirs: tuple[str, ...] = (str(share),)
        default_frame, locked, q_home, name = spec.tool_frame, spec.locked_joints, spec.q_home, name_or_path
    elif name_or_path in bundled:
        urdf = bundled[name_or_path]
        package_dirs = (str(urdf.parent),)
        default_frame, name = "", name_or_path
    else:
        urdf = Path(name_or_path)
        if urdf.suffix.lower() not in (".urdf", *MJCF_SUFFIXES) or not urdf.is_file():
            known = ", ".join(sorted(available_robots()))
            raise ModelError(
                f"unknown robot {name_or_path!r}: not a known name and not an existing .urdf file; "
                f"known robots: {known}; an MJCF robot is a path to an existing .xml or .mjcf file"
            )
        urdf = urdf.resolve()
        package_dirs = (str(urdf.parent), str(urdf.parent.parent))
        default_frame, name = "", urdf.stem
    mjcf = urdf.suffix.lower() in MJCF_SUFFIXES
    try:
        model = pin.buildModelFromMJCF(str(urdf)) if mjcf else pin.buildModelFromUrdf(str(urdf))
    except (RuntimeError, ValueError) as exc:
        kind = "MJCF" if mjcf else "URDF"
        raise ModelError(f"cannot build a Pinocchio model from the {kind} file {urdf}: {exc}") from exc
    if model.njoints <= 1:
        raise ModelError(f"{urdf} has no movable joints; impctl needs at least one")
    if locked:
        ids = [model.getJointId(j) for j in locked]
        model = pin.buildReducedModel(model, ids, pin.neutral(model))
    if not default_frame:
        default_frame = model.frames[len(model.frames) - 1].name
    robot = RobotModel(
        name=name,
        model=model,
        urdf_path=urdf,
        package_dirs=package_dirs,
        tool_frame=default_frame,
        q_home=np.array(q_home) if q_home is not None else None,  # type: ignore[arg-type]  # None: pin.neutral
        locked_joints=locked,
    )
    if tool_frame is not None:
        robot.frame_id(tool_frame)
        object.__setattr__(robot, "tool_frame", tool_frame)
    if gravity_mps2 is not None:
        robot = robot.with_gravity(gravity_mps2)
    if armature_kgm2 is not None:
        robot = robot.with_armature(armature_kgm2)
    return robot
