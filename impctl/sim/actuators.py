"""The actuation and sensing paths between a controller and the plant: delays and actuator lag.

Real robots do not apply a torque at the instant it is computed from a measurement. Two
effects are modelled here, both outside the controller and outside the rigid-body plant:

* **Delay** (:class:`DelayLine`): a value pushed at control step k comes out at step k + d
  (d whole control periods). The actuation path delays commanded torques; the sensing path
  delays measurements (joint state and wrench together, one sensor bus). Before d values have
  been pushed, the line returns the FIRST value it received (the robot held that command, or
  reported that state, before t = 0): no artificial zero-torque drop at start-up.
* **First-order actuator lag** (:class:`Actuator`): the applied torque τ_a follows the
  (delayed) command τ_c through τ̇_a = ω_b (τ_c − τ_a), ω_b = 2π f_b (bandwidth f_b in Hz,
  the −3 dB frequency). It is advanced exactly over each physics sub-step h,
  τ_a ← τ_c + (τ_a − τ_c) e^{−ω_b h}; the torque applied DURING a sub-step is the lag state at
  its start. Starts at the first command (no start-up transient from zero).
"""

from __future__ import annotations

from collections import deque

import numpy as np

from ..exceptions import ImpctlError


def _check_delay(value, label: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise ImpctlError(f"{label} must be a whole number of control periods >= 0, got {value!r}")
    return int(value)


class DelayLine:
    """A FIFO of ``delay_steps`` control periods; ``delay_steps`` 0 passes values through."""

    def __init__(self, delay_steps: int = 0, label: str = "delay"):
        self.delay = _check_delay(delay_steps, label)
        self._buffer: deque = deque()

    def reset(self) -> None:
        self._buffer.clear()

    def __call__(self, value):
        """Push ``value`` (this step's) and return the value of ``delay_steps`` steps ago."""
        if self.delay == 0:
            return value
        buf = self._buffer
        if not buf:
            # primed with the first value: the line has carried it since before t = 0
            buf.extend([value] * self.delay)
        buf.append(value)
        return buf.popleft()


class Actuator:
    """Joint actuators between the commanded torque (after the limits) and the plant.

    Args:
        nv: number of joints.
        delay_steps: actuation delay d_a in control periods (≥ 0): the command computed at step
            k acts over [k + d_a, k + d_a + 1).
        bandwidth_hz: first-order lag bandwidth f_b (Hz, > 0), or None for an ideal actuator.
    """

    def __init__(self, nv: int, delay_steps: int = 0, bandwidth_hz: float | None = None):
        self.nv = int(nv)
        self.line = DelayLine(delay_steps, "actuation delay (plant.actuation_delay_steps)")
        if bandwidth_hz is not None and not (np.isfinite(bandwidth_hz) and bandwidth_hz > 0):
            raise ImpctlError(
                f"actuator bandwidth (plant.actuator_bandwidth_hz) must be > 0 Hz or null, got {bandwidth_hz}"
            )
        self.bandwidth_hz = None if bandwidth_hz is None else float(bandwidth_hz)
        self._state: np.ndarray | None = None
        self._decay = 1.0

    @property
    def delay_steps(self) -> int:
        return self.line.delay

    @property
    def ideal(self) -> bool:
        """No delay and no lag: the command is applied as it is."""
        return self.line.delay == 0 and self.bandwidth_hz is None

    @property
    def has_lag(self) -> bool:
        return self.bandwidth_hz is not None

    def reset(self, physics_dt_s: float) -> None:
        self.line.reset()
        self._state = None
        if self.bandwidth_hz is not None:
            self._decay = float(np.exp(-2.0 * np.pi * self.bandwidth_hz * physics_dt_s))

    def command(self, tau_nm: np.ndarray) -> np.ndarray:
        """Push this control step's command; returns the (delayed) command acting now."""
        return self.line(tau_nm)

    def applied(self, tau_command_nm: np.ndarray) -> np.ndarray:
        """Torque applied over the next physics sub-step, then the lag advances by one sub-step."""
        if self.bandwidth_hz is None:
            return tau_command_nm
        state = self._state
        if state is None:
            state = np.array(tau_command_nm, dtype=float)  # starts at the first command
        out = state
        # exact solution of τ̇_a = ω_b (τ_c − τ_a) over one sub-step with τ_c held
        self._state = tau_command_nm + (state - tau_command_nm) * self._decay
        return out
