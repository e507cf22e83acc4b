"""Demonstrations for Duan et al.: simulated teachers and recorded files.

A demonstration is the tool position x(t) (m, world) and the teacher's force F(t) (N, world)
sampled at 500 Hz (Duan 3.1). Forces pass a 3rd-order Butterworth low-pass at 10 Hz (Duan 3.1);
the filter here is causal (``scipy.signal.sosfilt``), as it would run during teaching.

Simulated teachers (stand-ins for the human of sections 5.1 and 5.3; the numbers below are
this module's choices, the timeline is the paper's):

- :func:`doll_box_teacher` — section 5.3, "put a doll into a box": start → right top of the
  obstacle (0–4.1 s, no force), over the obstacle (4.1–9.1 s, force perturbations along z),
  on to the point above the box (9.1–17.1 s, no force), held above the box while the doll is
  dropped (17.1–27.2 s, perturbations in x and y). Cross-talk of 10 % into the other axes
  ("the force applied in one direction also causes slight changes in other directions"),
  Gaussian sensor noise, then the filter. The teacher "backs up the arm": the perturbations
  do not move the recorded path. Perturbation amplitudes rise and fall over ``ramp_s``
  (a human does not switch a push on in a millisecond); a steeper teacher is a parameter.
- :func:`placement_teacher` — section 5.1, placing a tennis ball: 4 demonstrations from
  different starts to (nearly) the same target (each final point offset by the teacher's
  imprecision), and :func:`placement_unseen_starts` for the 12 reproductions.

Recorded demonstrations: :func:`load_demonstrations` reads CSV (header t|time, x, y, z,
fx, fy, fz, optional demo) or NPZ (t|time, position (N, 3), force (N, 3), optional demo (N,)).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..exceptions import ImpctlError, LogFormatError, ModelError

PAPER_SAMPLE_RATE_HZ = 500.0
PAPER_FILTER_ORDER = 3
PAPER_FILTER_CUTOFF_HZ = 10.0

#: doll-box geometry (m, WAM base frame = shoulder centre, z up); this module's choice
DOLL_BOX_WAYPOINTS_M = {
    "start": (0.45, 0.35, -0.20),
    "obstacle_right_top": (0.55, 0.15, 0.00),
    "obstacle_left_top": (0.55, -0.12, 0.00),
    "box_target": (0.45, -0.32, -0.12),
}
#: Duan 5.3.2 timeline (s)
DOLL_BOX_TIMES_S = {"obstacle_right_top": 4.1, "obstacle_left_top": 9.1, "box_target": 17.1, "end": 27.2}

#: placement geometry (m): target and the 4 demonstrated starts; this module's choice
PLACEMENT_TARGET_M = (0.55, 0.0, -0.20)
PLACEMENT_STARTS_M = ((0.38, 0.28, 0.02), (0.40, -0.30, 0.05), (0.70, 0.24, 0.08), (0.68, -0.26, 0.03))
#: box of the unseen starts (m): [low, high] per axis
PLACEMENT_START_BOX_M = ((0.38, 0.70), (-0.28, 0.28), (0.0, 0.10))


@dataclass
class Demonstration:
    """One demonstration: t (N,) s, position (N, 3) m, force (N, 3) N (filtered), world axes.

    velocity: ẋⁿ = (xⁿ⁺¹ − xⁿ)/Δt (Duan section 2). phases: named time intervals (s) of a
    simulated teacher (empty for recorded files).
    """

    t: np.ndarray
    position: np.ndarray
    force: np.ndarray
    phases: dict = field(default_factory=dict)
    source: str = ""

    def __post_init__(self):
        self.t = np.asarray(self.t, dtype=float)
        self.position = np.asarray(self.position, dtype=float)
        self.force = np.asarray(self.force, dtype=float)
        n = len(self.t)
        if self.t.ndim != 1 or self.position.shape != (n, 3) or self.force.shape != (n, 3):
            raise LogFormatError(f"demonstration {self.source!r}: expected t (N,), position (N, 3), force (N, 3), "
                                 f"got {self.t.shape}, {self.position.shape}, {self.force.shape}")
        if n < 2:
            raise LogFormatError(f"demonstration {self.source!r}: needs at least 2 samples, got {n}")
        if not (np.all(np.isfinite(self.t)) and np.all(np.isfinite(self.position)) and np.all(np.isfinite(self.force))):
            raise LogFormatError(f"demonstration {self.source!r}: non-finite values")
        if np.any(np.diff(self.t) <= 0):
            k = int(np.argmax(np.diff(self.t) <= 0))
            raise LogFormatError(f"demonstration {self.source!r}: time must increase strictly; "
                                 f"t[{k + 1}] = {self.t[k + 1]:.6g} s after t[{k}] = {self.t[k]:.6g} s")

    @property
    def dt_s(self) -> float:
        return float(np.median(np.diff(self.t)))

    @property
    def velocity(self) -> np.ndarray:
        """(N, 3) m/s by forward differences on the (possibly irregular) time stamps."""
        vel = np.empty_like(self.position)
        vel[:-1] = np.diff(self.position, axis=0) / np.diff(self.t)[:, None]
        vel[-1] = vel[-2]
        return vel

    def __len__(self) -> int:
        return len(self.t)


def butterworth_lowpass(signal, sample_rate_hz: float = PAPER_SAMPLE_RATE_HZ,
                        cutoff_hz: float = PAPER_FILTER_CUTOFF_HZ, order: int = PAPER_FILTER_ORDER) -> np.ndarray:
    """Causal Butterworth low-pass (Duan 3.1: 3rd order, 10 Hz) along axis 0, started at rest on the first sample."""
    from scipy.signal import butter, sosfilt, sosfilt_zi  # deferred: heavy SciPy import

    x = np.asarray(signal, dtype=float)
    if not (0 < cutoff_hz < 0.5 * sample_rate_hz):
        raise ImpctlError(f"filter cutoff must be in (0, {0.5 * sample_rate_hz:g}) Hz for {sample_rate_hz:g} Hz "
                          f"samples, got {cutoff_hz}")
    if order < 1:
        raise ImpctlError(f"filter order must be >= 1, got {order}")
    sos = butter(order, cutoff_hz, btype="low", fs=sample_rate_hz, output="sos")
    zi = sosfilt_zi(sos)
    zi = zi[..., None] * x[0][None, None, :] if x.ndim == 2 else zi * x[0]
    y, _ = sosfilt(sos, x, axis=0, zi=zi)
    return y


def _smooth_window(t, t_on, t_off, ramp_s):
    """0 outside [t_on, t_off], 1 inside, raised-cosine ramps of ramp_s at both ends."""
    env = np.zeros_like(t)
    inside = (t >= t_on) & (t <= t_off)
    env[inside] = 1.0
    if ramp_s > 0:
        up = (t >= t_on) & (t < t_on + ramp_s)
        env[up] = 0.5 - 0.5 * np.cos(np.pi * (t[up] - t_on) / ramp_s)
        down = (t > t_off - ramp_s) & (t <= t_off)
        env[down] = 0.5 - 0.5 * np.cos(np.pi * (t_off - t[down]) / ramp_s)
    return env


def _perturbation(t, rng, amplitude_n, freqs_hz):
    """Σ of sines with random phases, amplitudes amplitude·(1, 0.5, ...) (N)."""
    out = np.zeros_like(t)
    for i, f in enumerate(freqs_hz):
        out += amplitude_n * (0.5 ** i) * np.sin(2 * np.pi * f * t + rng.uniform(0, 2 * np.pi))
    return out


def doll_box_teacher(rng: np.random.Generator, *, sample_rate_hz: float = PAPER_SAMPLE_RATE_HZ,
                     force_amplitude_n: float = 4.0, ramp_s: float = 1.5, crosstalk: float = 0.1,
                     noise_n: float = 0.15, filter_cutoff_hz: float | None = PAPER_FILTER_CUTOFF_HZ,
                     filter_order: int = PAPER_FILTER_ORDER, position_noise_m: float = 0.0,
                     waypoints: dict | None = None) -> Demonstration:
    """Simulated teacher of Duan 5.3 (see module doc); all randomness from ``rng``.

    force_amplitude_n: amplitude of the main perturbation (N) in z over the obstacle and in x, y at
    the box; ramp_s: rise/fall time of the perturbation envelopes (s); crosstalk: fraction leaking
    into the other axes; noise_n: sensor noise σ (N) before the filter; filter_cutoff_hz: None to
    skip the Butterworth filter.
    """
    from scipy.interpolate import CubicSpline  # deferred: heavy SciPy import
    if not sample_rate_hz > 0:
        raise ImpctlError(f"sample rate must be > 0 Hz, got {sample_rate_hz}")
    if force_amplitude_n < 0 or noise_n < 0 or ramp_s < 0 or position_noise_m < 0:
        raise ImpctlError("doll_box_teacher: amplitudes, noise and ramp must be >= 0")
    wp = {**DOLL_BOX_WAYPOINTS_M, **(waypoints or {})}
    unknown = set(wp) - set(DOLL_BOX_WAYPOINTS_M)
    if unknown:
        raise ImpctlError(f"doll_box_teacher waypoints: unknown {sorted(unknown)}; valid: {list(DOLL_BOX_WAYPOINTS_M)}")
    T = DOLL_BOX_TIMES_S
    dt = 1.0 / sample_rate_hz
    t = np.arange(int(round(T["end"] * sample_rate_hz)) + 1) * dt
    knots_t = [0.0, T["obstacle_right_top"], T["obstacle_left_top"], T["box_target"]]
    knots_x = np.array([wp["start"], wp["obstacle_right_top"], wp["obstacle_left_top"], wp["box_target"]], float)
    spline = CubicSpline(knots_t, knots_x, bc_type="clamped")
    pos = np.where(t[:, None] <= T["box_target"], spline(np.minimum(t, T["box_target"])), knots_x[-1])
    if position_noise_m > 0:
        pos = pos + rng.normal(0.0, position_noise_m, pos.shape)
    force = np.zeros((len(t), 3))
    # over the obstacle: pushes along z
    env_z = _smooth_window(t, T["obstacle_right_top"], T["obstacle_left_top"], ramp_s)
    fz = env_z * _perturbation(t, rng, force_amplitude_n, (1.1, 2.3))
    # at the box: pushes in x and y
    env_xy = _smooth_window(t, T["box_target"], T["end"] - 0.5, ramp_s)
    fx = env_xy * _perturbation(t, rng, force_amplitude_n, (0.9, 1.9))
    fy = env_xy * _perturbation(t, rng, force_amplitude_n, (1.3, 2.1))
    c = crosstalk
    force[:, 0] = fx + c * fz * rng.uniform(-1, 1) + c * fy * rng.uniform(-1, 1)
    force[:, 1] = fy + c * fz * rng.uniform(-1, 1) + c * fx * rng.uniform(-1, 1)
    force[:, 2] = fz + c * (fx + fy) * rng.uniform(-1, 1)
    if noise_n > 0:
        force = force + rng.normal(0.0, noise_n, force.shape)
    if filter_cutoff_hz is not None:
        force = butterworth_lowpass(force, sample_rate_hz, filter_cutoff_hz, filter_order)
    phases = {
        "approach": (0.0, T["obstacle_right_top"]),
        "over_obstacle": (T["obstacle_right_top"], T["obstacle_left_top"]),
        "to_box": (T["obstacle_left_top"], T["box_target"]),
        "at_box": (T["box_target"], T["end"]),
    }
    return Demonstration(t=t, position=pos, force=force, phases=phases, source="doll_box_teacher")


def placement_teacher(rng: np.random.Generator, *, n_demos: int = 4, sample_rate_hz: float = PAPER_SAMPLE_RATE_HZ,
                      duration_s: float = 4.0, rest_s: float = 1.0, lift_m: float = 0.06,
                      target_spread_m: float = 1e-3, timing_spread: float = 0.1,
                      target_m=PLACEMENT_TARGET_M, starts_m=PLACEMENT_STARTS_M) -> list[Demonstration]:
    """Simulated teacher of Duan 5.1: ``n_demos`` kinesthetic placements (no force).

    Each path: start → a lifted midpoint → a point ``lift_m`` above the target → the target
    (a cubic spline at rest at both ends), then ``rest_s`` at rest. The teacher's final point is
    target + N(0, target_spread_m²) per axis; the duration varies by ±timing_spread (fraction).
    """
    from scipy.interpolate import CubicSpline  # deferred: heavy SciPy import
    starts = np.asarray(starts_m, dtype=float)
    if n_demos < 1 or n_demos > len(starts):
        raise ImpctlError(f"placement_teacher: n_demos must be in 1..{len(starts)}, got {n_demos}")
    target = np.asarray(target_m, dtype=float)
    demos = []
    for i in range(n_demos):
        dur = duration_s * (1.0 + rng.uniform(-timing_spread, timing_spread))
        end = target + rng.normal(0.0, target_spread_m, 3)
        s = starts[i]
        mid = 0.5 * (s + end) + np.array([0.0, 0.0, lift_m])
        above = end + np.array([0.0, 0.0, lift_m])
        spline = CubicSpline([0.0, 0.45 * dur, 0.8 * dur, dur], np.array([s, mid, above, end]), bc_type="clamped")
        dt = 1.0 / sample_rate_hz
        t = np.arange(int(round((dur + rest_s) * sample_rate_hz)) + 1) * dt
        pos = np.where(t[:, None] <= dur, spline(np.minimum(t, dur)), end)
        demos.append(Demonstration(t=t, position=pos, force=np.zeros_like(pos),
                                   phases={"move": (0.0, dur), "rest": (dur, t[-1])},
                                   source=f"placement_teacher[{i}]"))
    return demos


def placement_unseen_starts(rng: np.random.Generator, n: int = 12, box_m=PLACEMENT_START_BOX_M) -> np.ndarray:
    """``n`` start points (n, 3) m drawn uniformly in ``box_m`` (different from the demonstrated starts)."""
    box = np.asarray(box_m, dtype=float)
    return rng.uniform(box[:, 0], box[:, 1], (n, 3))


# --- recorded demonstrations ---------------------------------------------------------------------

_TIME_NAMES = ("t", "time")
_POS_NAMES = ("x", "y", "z")
_FORCE_NAMES = ("fx", "fy", "fz")


def _split(t, pos, force, demo_ids, source) -> list[Demonstration]:
    if demo_ids is None:
        return [Demonstration(t=t, position=pos, force=force, source=source)]
    demo_ids = np.asarray(demo_ids)
    out = []
    for d in list(dict.fromkeys(demo_ids.tolist())):
        sel = demo_ids == d
        out.append(Demonstration(t=t[sel], position=pos[sel], force=force[sel], source=f"{source}[demo {d}]"))
    return out


def load_demonstrations(path, *, filter_cutoff_hz: float | None = None,
                        filter_order: int = PAPER_FILTER_ORDER) -> list[Demonstration]:
    """Recorded demonstrations from ``.csv`` or ``.npz`` (time s, position m, force N; see module doc).

    ``filter_cutoff_hz``: apply the causal Butterworth low-pass to the forces (None: the file's
    forces are used as recorded, e.g. already filtered at acquisition).
    """
    path = Path(path)
    if not path.is_file():
        raise LogFormatError(f"demonstration file {str(path)!r} does not exist")
    suffix = path.suffix.lower()
    demo_ids = None
    if suffix == ".csv":
        with path.open(newline="") as fh:
            reader = csv.reader(fh)
            try:
                header = [h.strip().lower() for h in next(reader)]
            except StopIteration:
                raise LogFormatError(f"{path}: empty CSV file; expected a header t, x, y, z, fx, fy, fz") from None
            rows = [r for r in reader if r and any(c.strip() for c in r)]
        time_col = next((h for h in _TIME_NAMES if h in header), None)
        missing = [h for h in _POS_NAMES + _FORCE_NAMES if h not in header]
        if time_col is None or missing:
            need = (["t (or time)"] if time_col is None else []) + missing
            raise LogFormatError(f"{path}: missing column(s) {need}; expected header t, x, y, z, fx, fy, fz "
                                 f"[, demo], got {header}")
        try:
            data = np.array([[float(c) for c in r] for r in rows], dtype=float)
        except ValueError as exc:
            raise LogFormatError(f"{path}: non-numeric value ({exc})") from None
        if data.ndim != 2 or data.shape[1] != len(header):
            raise LogFormatError(f"{path}: every row needs {len(header)} values")
        col = {h: i for i, h in enumerate(header)}
        t = data[:, col[time_col]]
        pos = data[:, [col[h] for h in _POS_NAMES]]
        force = data[:, [col[h] for h in _FORCE_NAMES]]
        if "demo" in col:
            demo_ids = data[:, col["demo"]].astype(int)
    elif suffix == ".npz":
        try:
            npz = np.load(path, allow_pickle=False)
        except Exception as exc:  # noqa: BLE001 - a corrupt file is a format error
            raise LogFormatError(f"{path}: not a readable .npz file ({exc})") from None
        with npz:
            keys = list(npz.keys())
            time_key = next((k for k in _TIME_NAMES if k in keys), None)
            missing = ["t (or time)"] if time_key is None else []
            missing += [k for k in ("position", "force") if k not in keys]
            if missing:
                raise LogFormatError(f"{path}: missing array(s) {missing}; expected t, position (N, 3), force (N, 3) "
                                     f"[, demo (N,)], got {keys}")
            t, pos, force = npz[time_key], npz["position"], npz["force"]
            demo_ids = npz["demo"] if "demo" in keys else None
    else:
        raise LogFormatError(f"{path}: unknown demonstration format {suffix!r}; expected .csv or .npz")
    demos = _split(np.asarray(t, float), np.asarray(pos, float), np.asarray(force, float), demo_ids, str(path))
    if filter_cutoff_hz is not None:
        for d in demos:
            d.force = butterworth_lowpass(d.force, 1.0 / d.dt_s, filter_cutoff_hz, filter_order)
    return demos


def save_demonstrations(path, demos: list[Demonstration]) -> None:
    """Write demonstrations as ``.csv`` or ``.npz`` in the format :func:`load_demonstrations` reads."""
    path = Path(path)
    t = np.concatenate([d.t for d in demos])
    pos = np.vstack([d.position for d in demos])
    force = np.vstack([d.force for d in demos])
    ids = np.concatenate([np.full(len(d), i) for i, d in enumerate(demos)])
    if path.suffix.lower() == ".npz":
        np.savez(path, t=t, position=pos, force=force, demo=ids)
    elif path.suffix.lower() == ".csv":
        with path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["t", "x", "y", "z", "fx", "fy", "fz", "demo"])
            for row in zip(t, *pos.T, *force.T, ids):
                w.writerow([repr(float(v)) for v in row[:-1]] + [int(row[-1])])
    else:
        raise LogFormatError(f"{path}: unknown demonstration format {path.suffix!r}; expected .csv or .npz")


# --- inverse kinematics for start configurations -----------------------------------------------


def position_ik(robot, target_m, q_init, *, frame: str | None = None, tol_m: float = 1e-9, max_iter: int = 200,
                damping: float = 1e-6, posture_gain: float = 0.1) -> np.ndarray:
    """Joint angles (rad) placing ``frame``'s origin at ``target_m`` (damped Newton, null-space pull to q_init).

    Raises :class:`ModelError` if the point is not reached within ``tol_m`` or leaves the joint limits.
    """
    import pinocchio as pin

    model = robot.model
    data = robot.create_data()
    fid = robot.frame_id(frame or robot.tool_frame)
    target = np.asarray(target_m, dtype=float)
    q0 = np.asarray(q_init, dtype=float)
    q = q0.copy()
    lo, hi = robot.position_limits
    err = np.inf
    for _ in range(max_iter):
        pin.forwardKinematics(model, data, q)
        p = pin.updateFramePlacement(model, data, fid).translation
        e = target - p
        err = float(np.linalg.norm(e))
        if err < tol_m:
            break
        J = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
        Jp = J.T @ np.linalg.inv(J @ J.T + damping * np.eye(3))
        dq = Jp @ e
        if err > 1e-6:  # pull towards q_init in the null space, then plain Newton steps to converge
            dq += posture_gain * (np.eye(model.nv) - Jp @ J) @ (q0 - q)
        q = pin.integrate(model, q, dq)
    if err >= tol_m:
        raise ModelError(f"position IK did not reach {target.tolist()} m (error {err:.3g} m after {max_iter} "
                         f"iterations from q = {q0.tolist()})")
    if np.any(q < lo - 1e-9) or np.any(q > hi + 1e-9):
        raise ModelError(f"position IK for {target.tolist()} m left the joint limits: q = {q.tolist()} rad")
    return q
