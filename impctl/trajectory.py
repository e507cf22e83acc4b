"""A recorded trial: arrays over time plus metadata; save/load as ``.npz``.

Arrays (N control samples): t (s); q (N, nq) rad; v (N, nv) rad/s; tau (N, nv) N·m
(the torque applied after limits); tool_position (N, 3) m and tool_rotation (N, 3, 3)
of the tool frame in the world; desired_* from the reference (joint: rad, Cartesian: m);
wrench_measured / wrench_true (N, 6) [f N; μ N·m], world axes, the environment's
action on the robot at the tool frame; env_state (N, k); info: the controller's logged
quantities by name. ``status`` is ``"ok"`` or ``"diverged"``.
"""

from __future__ import annotations

import io
import json
import os
import tempfile
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ARRAY_FIELDS = (
    "t",
    "q",
    "v",
    "tau",
    "tool_position",
    "tool_rotation",
    "desired_position",
    "desired_velocity",
    "desired_acceleration",
    "wrench_measured",
    "wrench_true",
    "env_state",
)


@dataclass
class Trajectory:
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    desired_position: np.ndarray
    desired_velocity: np.ndarray
    desired_acceleration: np.ndarray
    wrench_measured: np.ndarray
    wrench_true: np.ndarray
    tool_position: np.ndarray
    tool_rotation: np.ndarray
    env_state: np.ndarray
    info: dict[str, np.ndarray] = field(default_factory=dict)
    status: str = "ok"
    message: str = ""
    metadata: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.t)

    @property
    def q_measured(self) -> np.ndarray:
        """Joint positions as the sensors reported them (rad); the true ``q`` when exact."""
        return self.info.get("q_measured", self.q)

    @property
    def v_measured(self) -> np.ndarray:
        """Joint velocities as the sensors reported them (rad/s); the true ``v`` when exact."""
        return self.info.get("v_measured", self.v)

    @property
    def reference_space(self) -> str:
        return self.metadata.get("reference_space", "joint")

    def to_arrays(self, prefix: str = "") -> dict[str, np.ndarray]:
        out = {prefix + name: getattr(self, name) for name in ARRAY_FIELDS}
        for key, value in self.info.items():
            out[f"{prefix}info/{key}"] = value
        out[prefix + "meta"] = np.array(
            json.dumps(
                {"status": self.status, "message": self.message, **self.metadata}, default=_json_default
            )
        )
        return out

    @classmethod
    def from_arrays(cls, arrays, prefix: str = "") -> Trajectory:
        meta = json.loads(str(arrays[prefix + "meta"]))
        info = {
            key[len(prefix) + 5 :]: np.asarray(arrays[key])
            for key in arrays
            if key.startswith(prefix + "info/")
        }
        status = meta.pop("status", "ok")
        message = meta.pop("message", "")
        return cls(
            **{name: np.asarray(arrays[prefix + name]) for name in ARRAY_FIELDS},
            info=info,
            status=status,
            message=message,
            metadata=meta,
        )


def _json_default(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"cannot serialise {type(obj).__name__}")


def atomic_write_bytes(path: Path, data: bytes, *, durable: bool = True) -> None:
    """Write ``data`` to ``path`` atomically (temporary file in the same folder, then rename).

    ``durable`` False skips the fsync: the file is still replaced whole (a crashed process never
    leaves a partial file), but a power loss may lose it; for checkpoints rewritten often, such as
    a learning run's summary.json after every trial."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp creates 0600; results are ordinary files
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            if durable:
                os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_text(path: Path, text: str, *, durable: bool = True) -> None:
    atomic_write_bytes(path, text.encode("utf-8"), durable=durable)


def save_trajectories(path: Path, trajectories: dict[str, Trajectory] | Trajectory) -> None:
    """Save one trajectory, or several keyed by name (e.g. ``"trial_001"``), to one .npz atomically."""
    if isinstance(trajectories, Trajectory):
        arrays = trajectories.to_arrays()
    else:
        arrays = {}
        for name, traj in trajectories.items():
            arrays.update(traj.to_arrays(prefix=f"{name}/"))
        arrays["trials"] = np.array(list(trajectories))
    atomic_write_bytes(path, _npz_bytes(arrays))


def _npz_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    """The bytes of an .npz file (what ``np.savez_compressed`` writes, read by ``np.load``), at
    zlib level 1: on a 100-trial Li & Ge run (40.6 MB of arrays) 0.45 s instead of numpy's
    default level's 0.91 s, for 17.9 MB instead of 17.6 MB (benchmarks/bench_outputs.py)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as zf:
        for name, value in arrays.items():
            with zf.open(f"{name}.npy", "w", force_zip64=True) as fh:
                np.lib.format.write_array(fh, np.asanyarray(value), allow_pickle=False)
    return buf.getvalue()


def load_trajectories(path: Path) -> dict[str, Trajectory]:
    """Load a file written by :func:`save_trajectories`; a single trajectory comes back as ``{"": traj}``."""
    with np.load(path, allow_pickle=False) as data:
        arrays = {key: data[key] for key in data.files}
    if "trials" in arrays:
        return {str(name): Trajectory.from_arrays(arrays, prefix=f"{name}/") for name in arrays["trials"]}
    return {"": Trajectory.from_arrays(arrays)}
