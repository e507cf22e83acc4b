"""Identification data: simulated plants and logs of real robots.

:class:`IdentificationData` holds N samples of time t [s], joint positions q [rad], velocities
q̇ [rad/s], accelerations q̈ [rad/s²] and measured joint torques τ [N·m], each (N, n).

Sources
-------
* :func:`simulate_inverse_dynamics`: τ = ID_true(q, q̇, q̈) + h_f(q̇) + noise along an analytic
  reference (exact q, q̇, q̈). The torque the motors deliver is ID + h_f because the plant applies
  τ − h_f (see :mod:`impctl.friction`). Noise is torque noise [N·m] and/or current noise [A]
  times k_t [N·m/A] (Roveda eq. (28): τ_msr = k_t i_msr).
* :func:`from_trajectory`: a closed-loop :class:`~impctl.trajectory.Trajectory` (the applied
  motor torque and the joint state), with measurement noise added and q̈ (and optionally q̇)
  obtained by zero-phase filtering, as for a real log.
* :func:`load_log`: a CSV or NPZ log of a real robot (columns below).

Log format
----------
CSV: optional leading comment lines ``# key: value`` (``robot: ur10``, ``k_t: 12.7`` or
``k_t: 12.7, 12.7, ...`` one per joint [N·m/A]), then one header line and one row per sample::

    t, q_1..q_n, [qd_1..qd_n], [qdd_1..qdd_n], tau_1..tau_n | current_1..current_n

t [s] strictly increasing; q_j [rad]; qd_j [rad/s] (optional); qdd_j [rad/s²] (optional);
tau_j [N·m] or current_j [A] (then k_t is required). Joints are numbered from 1 as on the robot's
teach pendant. Column order is free; unknown columns are an error.

NPZ: arrays ``t`` (N,), ``q`` (N, n), optional ``qd``, ``qdd`` (N, n), ``tau`` or ``current``
(N, n), optional ``k_t`` (scalar or (n,)) and ``robot`` (a string).

Missing derivatives are estimated by :func:`estimate_derivatives`: a zero-phase Butterworth
low-pass (``scipy.signal.filtfilt``) of q (and of q̇, τ) then central differences
(``np.gradient``); every signal goes through the same filter so that the regression stays
consistent, and the filter's edge transients are trimmed.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
import scipy.signal as sps

from ..exceptions import IdentificationError, LogFormatError
from ..friction import FrictionModel
from ..model import RobotModel

__all__ = [
    "IdentificationData",
    "concatenate",
    "simulate_inverse_dynamics",
    "from_trajectory",
    "estimate_derivatives",
    "load_log",
    "save_log",
    "add_torque_noise",
]


@dataclass(frozen=True)
class IdentificationData:
    """Samples for identification. Shapes: t (N,) s; q, v, a, tau (N, n) in rad, rad/s, rad/s², N·m.

    ``source`` says where the data came from; ``notes`` carries processing details (filter
    cut-off, noise levels, k_t, ...), copied into reports. ``tau_raw`` (N, n) or None: the
    measured torques of the same samples BEFORE the low-pass that ``tau`` went through (what a
    validation against raw data, as Roveda Table VI, compares with); None when not known.
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    tau: np.ndarray
    source: str = ""
    robot: str | None = None
    notes: dict = field(default_factory=dict)
    tau_raw: np.ndarray | None = None

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=float)
        if t.ndim != 1 or t.size < 1:
            raise IdentificationError(f"IdentificationData.t: expected shape (N,), got {t.shape}")
        N = t.size
        arrays = {}
        n = None
        for name in ("q", "v", "a", "tau"):
            X = np.ascontiguousarray(getattr(self, name), dtype=float)
            if X.ndim != 2 or X.shape[0] != N or (n is not None and X.shape[1] != n):
                want = f"({N}, {n if n is not None else 'n'})"
                raise IdentificationError(f"IdentificationData.{name}: expected shape {want}, got {X.shape}")
            n = X.shape[1]
            if not np.all(np.isfinite(X)):
                raise IdentificationError(f"IdentificationData.{name} contains non-finite values")
            arrays[name] = X
        object.__setattr__(self, "t", t)
        for name, X in arrays.items():
            object.__setattr__(self, name, X)
        if self.tau_raw is not None:
            raw = np.ascontiguousarray(self.tau_raw, dtype=float)
            if raw.shape != arrays["tau"].shape or not np.all(np.isfinite(raw)):
                raise IdentificationError(
                    f"IdentificationData.tau_raw: expected finite values of shape {arrays['tau'].shape}, "
                    f"got {raw.shape}"
                )
            object.__setattr__(self, "tau_raw", raw)

    @property
    def n_samples(self) -> int:
        return int(self.t.size)

    @property
    def n_joints(self) -> int:
        return int(self.q.shape[1])

    def select(self, index) -> IdentificationData:
        """A subset of the samples (slice, boolean mask or integer indices)."""
        return IdentificationData(
            self.t[index],
            self.q[index],
            self.v[index],
            self.a[index],
            self.tau[index],
            self.source,
            self.robot,
            dict(self.notes),
            None if self.tau_raw is None else self.tau_raw[index],
        )

    def with_tau(self, tau: np.ndarray, **notes) -> IdentificationData:
        return IdentificationData(self.t, self.q, self.v, self.a, tau, self.source, self.robot, {**self.notes, **notes})


def concatenate(datasets: Sequence[IdentificationData]) -> IdentificationData:
    """Stack several data sets (same number of joints); times are kept as they are."""
    if isinstance(datasets, IdentificationData):
        return datasets
    datasets = list(datasets)
    if not datasets:
        raise IdentificationError("no identification data given")
    if len(datasets) == 1:
        return datasets[0]
    n = {d.n_joints for d in datasets}
    if len(n) != 1:
        raise IdentificationError(f"cannot stack data sets with different joint counts {sorted(n)}")
    cat = np.concatenate
    return IdentificationData(
        cat([d.t for d in datasets]),
        cat([d.q for d in datasets]),
        cat([d.v for d in datasets]),
        cat([d.a for d in datasets]),
        cat([d.tau for d in datasets]),
        " + ".join(d.source for d in datasets),
        datasets[0].robot,
        {"parts": [d.notes for d in datasets]},
        cat([d.tau_raw for d in datasets]) if all(d.tau_raw is not None for d in datasets) else None,
    )


def _per_joint(value, n: int, label: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,) or not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise IdentificationError(f"{label}: expected one number >= 0 or {n} of them, got {value!r}")
    return arr


def add_torque_noise(
    tau: np.ndarray,
    rng: np.random.Generator | None,
    *,
    torque_noise_nm=0.0,
    current_noise_a=0.0,
    k_t_nmpa=None,
) -> np.ndarray:
    """τ + N(0, σ_τ²) + k_t·N(0, σ_i²) per joint (Roveda eq. (28): τ_msr = k_t i_msr).

    ``torque_noise_nm`` σ_τ [N·m] and ``current_noise_a`` σ_i [A]: one number or one per joint;
    ``k_t_nmpa`` [N·m/A] is required with current noise.
    """
    n = tau.shape[1]
    s_tau = _per_joint(torque_noise_nm, n, "torque_noise_nm")
    s_cur = _per_joint(current_noise_a, n, "current_noise_a")
    if np.any(s_cur > 0) and k_t_nmpa is None:
        raise IdentificationError("current noise needs the torque constant k_t_nmpa [N·m/A]")
    sigma = s_tau.copy()
    if np.any(s_cur > 0):
        kt = _per_joint(k_t_nmpa, n, "k_t_nmpa")
        sigma = np.sqrt(s_tau**2 + (kt * s_cur) ** 2)
    if not np.any(sigma > 0):
        return tau.copy()
    if rng is None:
        raise IdentificationError("torque noise needs a seeded np.random.Generator (rng)")
    return tau + rng.standard_normal(tau.shape) * sigma


def simulate_inverse_dynamics(
    robot_true: RobotModel,
    Q,
    V,
    A,
    *,
    t=None,
    friction: FrictionModel | None = None,
    rng: np.random.Generator | None = None,
    torque_noise_nm=0.0,
    current_noise_a=0.0,
    k_t_nmpa=None,
    source: str = "inverse dynamics",
) -> IdentificationData:
    """Measured torques of the TRUE robot along exact (q, q̇, q̈):

        τ = M(q) q̈ + C(q, q̇) q̇ + g(q) [+ armature q̈] + h_f(q̇) + noise     (N·m)

    Q (N, nq) rad, V, A (N, nv); ``t`` (N,) s (default: sample index). See :func:`add_torque_noise`.
    """
    Q = np.ascontiguousarray(Q, dtype=float)
    V = np.ascontiguousarray(V, dtype=float)
    A = np.ascontiguousarray(A, dtype=float)
    model = robot_true.model
    data = model.createData()
    tau = np.empty_like(V)
    for k in range(Q.shape[0]):
        tau[k] = pin.rnea(model, data, Q[k], V[k], A[k])
    if friction is not None:
        tau += friction.torque_many(V)
    tau = add_torque_noise(
        tau, rng, torque_noise_nm=torque_noise_nm, current_noise_a=current_noise_a, k_t_nmpa=k_t_nmpa
    )
    t = np.arange(Q.shape[0], dtype=float) if t is None else np.asarray(t, dtype=float)
    notes = {
        "torque_noise_nm": np.asarray(torque_noise_nm, float).tolist(),
        "current_noise_a": np.asarray(current_noise_a, float).tolist(),
        "k_t_nmpa": None if k_t_nmpa is None else np.asarray(k_t_nmpa, float).tolist(),
        "derivatives": "exact (analytic reference)",
    }
    return IdentificationData(t, Q, V, A, tau, source, robot_true.name, notes)


# --------------------------------------------------------------------------------------------------
# filtering and derivatives


def _lowpass(x: np.ndarray, cutoff_hz: float | None, fs_hz: float, order: int) -> np.ndarray:
    if cutoff_hz is None:
        return x
    nyq = 0.5 * fs_hz
    if not 0.0 < cutoff_hz < nyq:
        raise IdentificationError(
            f"filter cut-off must be in (0, {nyq:g}) Hz (the Nyquist frequency of {fs_hz:g} Hz data), got {cutoff_hz}"
        )
    sos = sps.butter(order, cutoff_hz / nyq, output="sos")
    # sosfiltfilt's default edge padding (scipy.signal.sosfiltfilt): the data must be longer
    n_zeros = min(int((sos[:, 2] == 0).sum()), int((sos[:, 5] == 0).sum()))
    padlen = 3 * (2 * len(sos) + 1 - n_zeros)
    if x.shape[0] <= padlen:
        raise IdentificationError(
            f"{x.shape[0]} samples are too few for the zero-phase low-pass filter (order {order}, "
            f"{cutoff_hz:g} Hz): it needs more than {padlen}; record a longer log"
        )
    return sps.sosfiltfilt(sos, x, axis=0)


def _sample_rate(t: np.ndarray, where: str) -> float:
    dt = np.diff(t)
    if dt.size == 0 or np.any(dt <= 0):
        raise LogFormatError(f"{where}: time stamps must be strictly increasing")
    mean = float(np.mean(dt))
    jitter = float(np.max(np.abs(dt - mean)) / mean)
    if jitter > 0.1:
        raise LogFormatError(
            f"{where}: expected uniformly sampled data (zero-phase filtering needs it), got sample "
            f"intervals from {dt.min():.6g} to {dt.max():.6g} s (jitter {100 * jitter:.1f} % > 10 %); "
            "resample first"
        )
    return 1.0 / mean


def estimate_derivatives(
    t,
    q,
    v=None,
    a=None,
    tau=None,
    *,
    cutoff_hz: float | None = 10.0,
    order: int = 4,
    trim_s: float | None = None,
):
    """Zero-phase low-pass + central differences. Returns (t, q, v, a, tau, info), trimmed.

    q (N, n) rad filtered by a Butterworth of ``order`` at ``cutoff_hz`` run forward and backward
    (zero phase, effective order 2·order); v = filtered v if given, else dq/dt of the filtered q;
    a = filtered a if given, else dv/dt (``np.gradient``, second order in the interior); τ filtered
    the same way. ``trim_s`` (default 3 / cut-off) is cut from both ends to drop the edge
    transients of the filter and of the one-sided differences. ``cutoff_hz=None``: no filtering.
    """
    t = np.asarray(t, dtype=float)
    fs = _sample_rate(t, "estimate_derivatives")
    q_f = _lowpass(np.asarray(q, float), cutoff_hz, fs, order)
    v_f = _lowpass(np.asarray(v, float), cutoff_hz, fs, order) if v is not None else np.gradient(q_f, t, axis=0)
    a_f = _lowpass(np.asarray(a, float), cutoff_hz, fs, order) if a is not None else np.gradient(v_f, t, axis=0)
    tau_f = _lowpass(np.asarray(tau, float), cutoff_hz, fs, order) if tau is not None else None
    if trim_s is None:
        trim_s = 3.0 / cutoff_hz if cutoff_hz is not None else 2.0 / fs
    k = int(np.ceil(trim_s * fs))
    if 2 * k >= t.size - 1:
        raise IdentificationError(
            f"estimate_derivatives: {t.size} samples are too few to trim {k} at each end ({trim_s:g} s)"
        )
    sl = slice(k, t.size - k)
    info = {
        "derivatives": ("filtered" if v is not None else "differentiated")
        + " velocity, "
        + ("filtered" if a is not None else "differentiated")
        + " acceleration",
        "filter": "none" if cutoff_hz is None else f"zero-phase Butterworth order {order} (x2), {cutoff_hz:g} Hz",
        "sample_rate_hz": fs,
        "trimmed_samples_each_end": k,
    }
    return t[sl], q_f[sl], v_f[sl], a_f[sl], (tau_f[sl] if tau_f is not None else None), info


def from_trajectory(
    traj,
    *,
    rng: np.random.Generator | None = None,
    torque_noise_nm=0.0,
    current_noise_a=0.0,
    k_t_nmpa=None,
    position_noise_rad=0.0,
    velocity_noise_radps=0.0,
    derivatives: str = "filter",
    cutoff_hz: float | None = 10.0,
    order: int = 4,
    sample_rate_hz: float | None = None,
    source: str = "closed loop",
) -> IdentificationData:
    """Identification data from a recorded closed-loop trial (:class:`impctl.trajectory.Trajectory`).

    Measured: q + N(0, σ_q²), q̇ + N(0, σ_v²) (the robot's reported velocity), τ = the applied
    motor torque + torque/current noise (:func:`add_torque_noise`). ``derivatives``:

    * ``"filter"``: q̈ by zero-phase filtering and differentiation of the measured q̇; q, q̇, τ
      pass through the same filter (:func:`estimate_derivatives`), then the data are decimated
      to ``sample_rate_hz`` (the filter cut-off must lie below its Nyquist frequency);
    * ``"difference"``: q̈_k = (q̇_{k+1} − q̇_k)/Δt, exact for the simulator's semi-implicit Euler
      when the physics step equals the control step (noise-free checks only).
    """
    t = np.asarray(traj.t, dtype=float)
    n = traj.q.shape[1]
    sq = _per_joint(position_noise_rad, n, "position_noise_rad")
    sv = _per_joint(velocity_noise_radps, n, "velocity_noise_radps")
    if (np.any(sq > 0) or np.any(sv > 0)) and rng is None:
        raise IdentificationError("measurement noise needs a seeded np.random.Generator (rng)")
    q = traj.q + (rng.standard_normal(traj.q.shape) * sq if np.any(sq > 0) else 0.0)  # type: ignore[union-attr]
    v = traj.v + (rng.standard_normal(traj.v.shape) * sv if np.any(sv > 0) else 0.0)  # type: ignore[union-attr]
    tau = add_torque_noise(
        np.asarray(traj.tau, float),
        rng,
        torque_noise_nm=torque_noise_nm,
        current_noise_a=current_noise_a,
        k_t_nmpa=k_t_nmpa,
    )
    notes = {
        "torque_noise_nm": np.asarray(torque_noise_nm, float).tolist(),
        "current_noise_a": np.asarray(current_noise_a, float).tolist(),
        "k_t_nmpa": None if k_t_nmpa is None else np.asarray(k_t_nmpa, float).tolist(),
        "position_noise_rad": sq.tolist(),
        "velocity_noise_radps": sv.tolist(),
    }
    if derivatives == "difference":
        dt = np.diff(t)
        a = np.diff(v, axis=0) / dt[:, None]
        notes["derivatives"] = "forward difference of the logged velocity"
        data = IdentificationData(t[:-1], q[:-1], v[:-1], a, tau[:-1], source, None, notes)
    elif derivatives == "filter":
        tt, qf, vf, af, tauf, info = estimate_derivatives(t, q, v, None, tau, cutoff_hz=cutoff_hz, order=order)
        notes.update(info)
        k = info["trimmed_samples_each_end"]
        data = IdentificationData(tt, qf, vf, af, tauf, source, None, notes, tau[k : t.size - k])
    else:
        raise IdentificationError(f"derivatives: expected 'filter' or 'difference', got {derivatives!r}")
    if sample_rate_hz is not None:
        data = decimate(data, sample_rate_hz)
    return data


def decimate(data: IdentificationData, sample_rate_hz: float) -> IdentificationData:
    """Keep every k-th sample so that the rate is ``sample_rate_hz`` (an integer divisor of the data rate)."""
    fs = _sample_rate(data.t, "decimate")
    ratio = fs / float(sample_rate_hz)
    k = int(round(ratio))
    if k < 1 or abs(ratio - k) > 1e-6 * ratio:
        raise IdentificationError(
            f"sample_rate_hz {sample_rate_hz} must divide the data rate {fs:.6g} Hz by an integer (ratio {ratio:.6g})"
        )
    out = data.select(slice(0, None, k))
    return IdentificationData(
        out.t,
        out.q,
        out.v,
        out.a,
        out.tau,
        out.source,
        out.robot,
        {**out.notes, "decimated_to_hz": float(sample_rate_hz)},
        out.tau_raw,
    )


# --------------------------------------------------------------------------------------------------
# logs


def _parse_kt(value, where: str):
    try:
        parts = [float(x) for x in str(value).replace(",", " ").split()]
    except ValueError:
        raise LogFormatError(f"{where}: k_t must be one number or one per joint [N·m/A], got {value!r}") from None
    if not parts or not all(np.isfinite(parts)) or any(p <= 0 for p in parts):
        raise LogFormatError(f"{where}: k_t must be positive numbers [N·m/A], got {value!r}")
    return parts[0] if len(parts) == 1 else np.array(parts)


def _columns(header: list[str], where: str) -> tuple[int, dict[str, dict[int, int]], int]:
    groups: dict[str, dict[int, int]] = {"q": {}, "qd": {}, "qdd": {}, "tau": {}, "current": {}}
    t_col = None
    for i, raw in enumerate(header):
        name = raw.strip()
        if name in ("t", "time"):
            t_col = i
            continue
        prefix, _, idx = name.rpartition("_")
        if prefix in groups and idx.isdigit() and int(idx) >= 1:
            groups[prefix][int(idx)] = i
            continue
        raise LogFormatError(
            f"{where}: unknown column {name!r}; expected t, q_1..q_n, optional qd_j and qdd_j, and "
            f"tau_1..tau_n or current_1..current_n (joints numbered from 1)"
        )
    if t_col is None:
        raise LogFormatError(f"{where}: no time column 't'; got columns {', '.join(h.strip() for h in header)}")
    n = len(groups["q"])
    if n == 0:
        raise LogFormatError(f"{where}: no joint position columns q_1..q_n")
    for prefix, cols in groups.items():
        if cols and sorted(cols) != list(range(1, n + 1)):
            raise LogFormatError(
                f"{where}: columns {prefix}_j must be {prefix}_1..{prefix}_{n} (as q_1..q_{n}), got "
                f"{', '.join(f'{prefix}_{j}' for j in sorted(cols))}"
            )
    return t_col, groups, n


def load_log(
    path: str | Path,
    *,
    k_t_nmpa=None,
    cutoff_hz: float | None = 10.0,
    order: int = 4,
    max_samples: int | None = None,
) -> IdentificationData:
    """Read a CSV or NPZ log (see the module docstring) and fill in missing derivatives.

    ``k_t_nmpa`` overrides the file's k_t. When q̈ (or q̇) is missing, all signals are low-passed
    (zero phase) and differentiated (:func:`estimate_derivatives`); when both are present the
    data are used as they are. ``max_samples`` (default :data:`impctl.limits.DEFAULT_MAX_LOG_SAMPLES`)
    bounds the rows read (checked on the file size before reading, and on the rows). Raises
    LogFormatError naming what was expected and what was found.
    """
    from ..limits import DEFAULT_MAX_LOG_SAMPLES, check_log_samples

    max_samples = DEFAULT_MAX_LOG_SAMPLES if max_samples is None else int(max_samples)
    path = Path(path)
    where = str(path)
    if not path.is_file():
        raise LogFormatError(f"{where}: no such file")
    byte_limit = max_samples * _MAX_BYTES_PER_SAMPLE
    meta: dict[str, str] = {}
    if path.suffix.lower() == ".csv":
        size = path.stat().st_size
        if size > byte_limit:
            raise LogFormatError(
                f"{where}: {size:,} bytes, above the {byte_limit:,} bytes read for a log of at most "
                f"{max_samples:,} samples; decimate the log or pass --max-log-samples N"
            )
        try:
            with path.open(newline="", encoding="utf-8") as fh:
                lines = fh.read().splitlines()
        except UnicodeDecodeError as exc:
            raise LogFormatError(f"{where}: not a UTF-8 text file ({exc.reason} at byte {exc.start})") from None
        body_start = 0
        for body_start, line in enumerate(lines):  # noqa: B007
            s = line.strip()
            if not s:
                continue
            if not s.startswith("#"):
                break
            key, sep, value = s[1:].partition(":")
            if sep:
                meta[key.strip()] = value.strip()
        try:
            rows = list(csv.reader(lines[body_start:]))
        except csv.Error as exc:
            raise LogFormatError(f"{where}: not a valid CSV table ({exc})") from None
        rows = [r for r in rows if r and any(c.strip() for c in r)]
        if len(rows) < 2:
            raise LogFormatError(f"{where}: expected a header line and at least one data row")
        check_log_samples(len(rows) - 1, where, max_samples=max_samples)
        t_col, groups, n = _columns(rows[0], where)
        widths = {len(r) for r in rows[1:]}
        if widths != {len(rows[0])}:
            bad = next(i for i, r in enumerate(rows[1:]) if len(r) != len(rows[0]))
            raise LogFormatError(
                f"{where}: data row {bad + 1} has {len(rows[bad + 1])} values, the header names {len(rows[0])}"
            )
        try:
            table = np.array([[float(c) for c in r] for r in rows[1:]], dtype=float)
        except ValueError as exc:
            raise LogFormatError(f"{where}: non-numeric value in the data rows ({exc})") from None

        def grab(prefix):
            cols = groups[prefix]
            return table[:, [cols[j] for j in range(1, n + 1)]] if cols else None

        t = table[:, t_col]
        q, qd, qdd, tau, cur = grab("q"), grab("qd"), grab("qdd"), grab("tau"), grab("current")
        robot = meta.get("robot")
        kt_file = _parse_kt(meta["k_t"], where) if "k_t" in meta else None
    elif path.suffix.lower() == ".npz":
        t, q, qd, qdd, tau, cur, robot, kt_file = _read_npz(path, where, byte_limit, max_samples)
        if q.ndim != 2:
            raise LogFormatError(f"{where}: q must have shape (N, n), got {q.shape}")
        n = q.shape[1]
        for name, X in (("qd", qd), ("qdd", qdd), ("tau", tau), ("current", cur)):
            if X is not None and X.shape != q.shape:
                raise LogFormatError(f"{where}: {name} must have the shape of q {q.shape}, got {X.shape}")
        if t.shape != (q.shape[0],):
            raise LogFormatError(f"{where}: t must have shape ({q.shape[0]},), got {t.shape}")
    else:
        raise LogFormatError(f"{where}: expected a .csv or .npz log, got suffix {path.suffix!r}")

    if (tau is None) == (cur is None):
        raise LogFormatError(f"{where}: expected exactly one of tau_j [N·m] or current_j [A] columns")
    notes: dict = {"log": where}
    if cur is not None:
        kt = k_t_nmpa if k_t_nmpa is not None else kt_file
        if kt is None:
            raise LogFormatError(
                f"{where}: the log has currents but no torque constant; add a '# k_t: <N·m/A>' line "
                "(one number or one per joint) or pass k_t_nmpa"
            )
        kt = np.asarray(kt, float)
        kt = np.full(n, float(kt)) if kt.ndim == 0 else kt
        if kt.shape != (n,) or not np.all(kt > 0):
            raise LogFormatError(f"{where}: k_t must be one positive number or {n} of them [N·m/A], got {kt.tolist()}")
        tau = cur * kt  # Roveda eq. (28): τ_msr = k_t i_msr
        notes["k_t_nmpa"] = kt.tolist()
    for name, X in (("t", t), ("q", q), ("qd", qd), ("qdd", qdd), ("tau", tau)):
        if X is not None and not np.all(np.isfinite(X)):
            raise LogFormatError(f"{where}: column group {name} contains non-finite values")
    if qd is not None and qdd is not None:
        _sample_rate(t, where)  # strictly increasing
        notes["derivatives"] = "from the log"
        return IdentificationData(t, q, qd, qdd, tau, f"log {path.name}", robot, notes)
    try:
        tt, qf, vf, af, tauf, info = estimate_derivatives(t, q, qd, qdd, tau, cutoff_hz=cutoff_hz, order=order)
    except IdentificationError as exc:
        raise LogFormatError(f"{where}: {exc}") from None
    notes.update(info)
    k = info["trimmed_samples_each_end"]
    return IdentificationData(tt, qf, vf, af, tauf, f"log {path.name}", robot, notes, tau[k : t.size - k])


_MAX_BYTES_PER_SAMPLE = 2048  # a CSV row of 19 numbers at 17 digits is ≈ 500 B; an NPZ sample ≈ 300 B


def _read_npz(path: Path, where: str, byte_limit: int, max_samples: int):
    """The arrays of an NPZ log, with their sizes checked before they are decompressed."""
    import zipfile
    import zlib

    from ..limits import check_log_samples

    allowed = {"t", "q", "qd", "qdd", "tau", "current", "k_t", "robot"}
    try:
        with zipfile.ZipFile(path) as zf:
            total = sum(info.file_size for info in zf.infolist())
        if total > byte_limit:
            raise LogFormatError(
                f"{where}: its arrays hold {total:,} bytes, above the {byte_limit:,} bytes read for a log of "
                f"at most {max_samples:,} samples; decimate the log or pass --max-log-samples N"
            )
        with np.load(path, allow_pickle=False) as z:
            keys = set(z.files)
            unknown = keys - allowed
            if unknown:
                raise LogFormatError(f"{where}: unknown arrays {sorted(unknown)}; accepted: {sorted(allowed)}")
            for req in ("t", "q"):
                if req not in keys:
                    raise LogFormatError(f"{where}: missing array {req!r}; got {sorted(keys)}")

            def numeric(name):
                if name not in keys:
                    return None
                arr = z[name]
                if arr.dtype.kind not in "biuf":
                    raise LogFormatError(f"{where}: array {name!r} must be numeric, got dtype {arr.dtype}")
                return np.asarray(arr, float)

            t, q = numeric("t"), numeric("q")
            qd, qdd, tau, cur, kt_file = (numeric(k) for k in ("qd", "qdd", "tau", "current", "k_t"))
            robot = None
            if "robot" in keys:
                arr = z["robot"]
                if arr.dtype.kind not in "US" or arr.ndim != 0:
                    raise LogFormatError(f"{where}: array 'robot' must be one string, got {arr.dtype} {arr.shape}")
                robot = str(arr)
    except LogFormatError:
        raise
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError, KeyError) as exc:
        raise LogFormatError(f"{where}: not a readable .npz archive ({type(exc).__name__}: {exc})") from None
    check_log_samples(q.shape[0] if q.ndim else 0, where, max_samples=max_samples)
    return t, q, qd, qdd, tau, cur, robot, kt_file


def save_log(
    path: str | Path,
    data: IdentificationData,
    *,
    robot: str | None = None,
    include_derivatives=True,
    current_k_t=None,
) -> None:
    """Write ``data`` in the log format (CSV or NPZ by suffix). With ``current_k_t`` [N·m/A] the
    torques are written as currents τ / k_t (and k_t recorded)."""
    path = Path(path)
    n = data.n_joints
    robot = robot or data.robot
    effort, effort_name = data.tau, "tau"
    if current_k_t is not None:
        effort, effort_name = data.tau / np.asarray(current_k_t, float), "current"
    if path.suffix.lower() == ".npz":
        arrays = {"t": data.t, "q": data.q, effort_name: effort}
        if include_derivatives:
            arrays.update(qd=data.v, qdd=data.a)
        if robot:
            arrays["robot"] = np.array(robot)
        if current_k_t is not None:
            arrays["k_t"] = np.asarray(current_k_t, float)
        np.savez(path, **arrays)  # type: ignore[arg-type]  # numpy's stub types **kwds as allow_pickle
        return
    if path.suffix.lower() != ".csv":
        raise LogFormatError(f"{path}: expected a .csv or .npz suffix")
    header = ["t"] + [f"q_{j + 1}" for j in range(n)]
    cols = [data.t[:, None], data.q]
    if include_derivatives:
        header += [f"qd_{j + 1}" for j in range(n)] + [f"qdd_{j + 1}" for j in range(n)]
        cols += [data.v, data.a]
    header += [f"{effort_name}_{j + 1}" for j in range(n)]
    cols.append(effort)
    lines = []
    if robot:
        lines.append(f"# robot: {robot}")
    if current_k_t is not None:
        lines.append("# k_t: " + ", ".join(f"{k:.17g}" for k in np.atleast_1d(current_k_t)))
    lines.append(",".join(header))
    table = np.hstack(cols)
    lines += [",".join(f"{x:.17g}" for x in row) for row in table]
    path.write_text("\n".join(lines) + "\n")
