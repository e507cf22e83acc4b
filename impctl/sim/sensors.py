"""Sensors with seeded noise and an optional first-order low-pass filter.

All randomness comes from the ``np.random.Generator`` handed to :meth:`reset` (drawn from
the scenario seed); nothing here creates its own generator.
"""

from __future__ import annotations

import numpy as np

from ..exceptions import ImpctlError


class LowPass:
    """First-order low-pass y⁺ = y + α (u − y), α = 1 − exp(−2π f_c dt) (cut-off f_c in Hz)."""

    def __init__(self, cutoff_hz: float | None, dt_s: float, size: int):
        if cutoff_hz is not None and not cutoff_hz > 0:
            raise ImpctlError(f"low-pass cutoff must be > 0 Hz or null, got {cutoff_hz}")
        self.alpha = 1.0 if cutoff_hz is None else 1.0 - float(np.exp(-2.0 * np.pi * cutoff_hz * dt_s))
        # α in every slot: alpha_vec * x is alpha * x bit for bit, without numpy's per-call scalar conversion
        self.alpha_vec = np.full(size, self.alpha)
        self.y = np.zeros(size)
        self._primed = False

    def reset(self):
        self.y[:] = 0.0
        self._primed = False

    def __call__(self, u: np.ndarray) -> np.ndarray:
        if self.alpha >= 1.0:
            return u
        if not self._primed:
            self.y[:] = u
            self._primed = True
        else:
            self.y += self.alpha_vec * (u - self.y)
        return self.y


class JointStateSensor:
    """Measured (q, v) = true + N(0, σ²) per component; σ_q in rad, σ_v in rad/s.

    The noise of a whole trial is drawn at :meth:`reset` (one vectorised draw from the
    trial's generator, so a trial's noise depends only on the seed), then read per sample;
    a trial longer than announced draws the next block from the same generator.

    ``velocity="differentiated"`` reports what a UR or Franka controller reports instead of a
    velocity measurement: the backward difference of the MEASURED position over the control
    period, v_k = (q_k − q_{k−1}) / T, through the first-order :class:`LowPass` at
    ``velocity_cutoff_hz`` (None: unfiltered). For a sinusoid of angular frequency ω the
    difference has gain 2 sin(ωT/2)/(ωT) and lags by ωT/2 (half a sample); the filter adds its
    own lag. The first sample (no previous position) reports the true velocity (+ noise).
    Needs nq = nv (revolute/prismatic joints).
    """

    def __init__(
        self,
        nq: int,
        nv: int,
        position_noise_rad: float = 0.0,
        velocity_noise_radps: float = 0.0,
        *,
        velocity: str = "measured",
        dt_s: float | None = None,
        velocity_cutoff_hz: float | None = None,
    ):
        if position_noise_rad < 0 or velocity_noise_radps < 0:
            raise ImpctlError("joint sensor noise standard deviations must be >= 0")
        if velocity not in ("measured", "differentiated"):
            raise ImpctlError(f"joint velocity source must be 'measured' or 'differentiated', got {velocity!r}")
        self.nq, self.nv = nq, nv
        self.sq, self.sv = float(position_noise_rad), float(velocity_noise_radps)
        self.differentiated = velocity == "differentiated"
        if self.differentiated:
            if nq != nv:
                raise ImpctlError(f"velocity from differentiated positions needs nq = nv, got nq={nq}, nv={nv}")
            if dt_s is None or not dt_s > 0:
                raise ImpctlError(f"velocity from differentiated positions needs the control period, got {dt_s}")
            if self.sv > 0:
                raise ImpctlError(
                    "joint_velocity_noise_radps has no effect when the velocity is differentiated from the "
                    "position (its noise comes from joint_position_noise_rad); set it to 0"
                )
            self.dt = float(dt_s)
            self.velocity_filter = LowPass(velocity_cutoff_hz, self.dt, nv)
        elif velocity_cutoff_hz is not None:
            raise ImpctlError("velocity_cutoff_hz applies only to velocity: differentiated")
        self.exact = self.sq == 0.0 and self.sv == 0.0 and not self.differentiated
        self._nq_noise = self._nv_noise = None
        self._k, self._n_block = 0, -1  # no noise until reset() hands over a generator
        self._q_prev: np.ndarray | None = None

    def reset(self, rng: np.random.Generator, n_samples: int = 1):
        """Draw the noise of ``n_samples`` samples from ``rng`` (the next block is drawn from the
        same generator when a trial runs longer)."""
        self._k = 0
        self._rng, self._n_block = rng, max(1, int(n_samples))
        self._q_prev = None
        if self.differentiated:
            self.velocity_filter.reset()
        self._draw()

    def _draw(self):
        n, rng = self._n_block, self._rng
        self._nq_noise = rng.normal(0.0, self.sq, (n, self.nq)) if self.sq > 0 else None
        self._nv_noise = rng.normal(0.0, self.sv, (n, self.nv)) if self.sv > 0 else None

    def measure(self, q: np.ndarray, v: np.ndarray):
        """One sample per control step: (measured q rad, measured or differentiated v rad/s)."""
        k = self._k
        if k == self._n_block:
            self._draw()
            k = 0
        self._k = k + 1
        if self._nq_noise is not None:
            q = q + self._nq_noise[k]
        if self._nv_noise is not None:
            v = v + self._nv_noise[k]
        if self.differentiated:
            prev = self._q_prev
            self._q_prev = q = np.array(q, dtype=float)
            v = self.velocity_filter(v if prev is None else (q - prev) / self.dt).copy()
        return q, v


class ForceTorqueSensor:
    """Wrench sensor at the tool frame: world-aligned [f (N); μ (N·m)] with noise and low-pass.

    noise: ``"gaussian"`` (σ = ``noise_n``) or ``"uniform"`` (amplitude ``noise_n``, as Li/Ge
    section 4's force noise); applied to the force components, torque components get
    ``noise_n`` × ``torque_noise_ratio`` (m).
    """

    def __init__(
        self,
        noise_n: float = 0.0,
        noise: str = "gaussian",
        cutoff_hz: float | None = None,
        dt_s: float = 1e-3,
        torque_noise_ratio: float = 0.1,
    ):
        if noise not in ("gaussian", "uniform"):
            raise ImpctlError(f"force sensor noise must be 'gaussian' or 'uniform', got {noise!r}")
        if noise_n < 0:
            raise ImpctlError(f"force sensor noise must be >= 0 N, got {noise_n}")
        self.noise_n = float(noise_n)
        self.kind = noise
        self.scale = np.array([1.0, 1.0, 1.0, torque_noise_ratio, torque_noise_ratio, torque_noise_ratio])
        self.filter = LowPass(cutoff_hz, dt_s, 6)
        self.exact = self.noise_n == 0.0 and self.filter.alpha >= 1.0
        self._noise = None
        self._k, self._n_block = 0, -1  # no noise until reset() hands over a generator

    def reset(self, rng: np.random.Generator, n_samples: int = 1):
        """Restart the filter and draw the trial's noise (n_samples × 6) from ``rng``."""
        self.filter.reset()
        self._k = 0
        self._rng, self._n_block = rng, max(1, int(n_samples))
        self._draw()

    def _draw(self):
        n, rng = self._n_block, self._rng
        self._noise = None
        if self.noise_n > 0.0:
            if self.kind == "gaussian":
                self._noise = rng.normal(0.0, self.noise_n, (n, 6)) * self.scale
            else:
                self._noise = rng.uniform(-self.noise_n, self.noise_n, (n, 6)) * self.scale

    def measure(self, wrench: np.ndarray) -> np.ndarray:
        k = self._k
        if k == self._n_block:
            self._draw()
            k = 0
        self._k = k + 1
        if self._noise is not None:
            wrench = wrench + self._noise[k]
        f = self.filter
        if f.alpha >= 1.0 or not f._primed:
            return f(wrench)
        y = f.y  # LowPass.__call__ inlined (the hot loop): the same arithmetic
        y += f.alpha_vec * (wrench - y)
        return y
