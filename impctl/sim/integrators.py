"""Time integrators on the configuration manifold (``pin.integrate``).

``semi_implicit_euler``: v⁺ = v + a(q, v) h, q⁺ = q ⊕ v⁺ h, first order. It is symplectic
only for a separable Hamiltonian (constant mass matrix, e.g. a point mass in a potential);
written in (q, q̇) with a configuration-dependent M(q) it is NOT symplectic, and energy drifts
steadily in free motion: measured on the 4-DoF WAM swinging freely for 5 s from
q_home + (0.3, 0.8, 0.2, 0.5) rad, |ΔE| reaches 4.7 J at h = 1 ms and 2.7 J at 0.25 ms for
a peak kinetic energy of ~23 J. Its strength is elsewhere: with the plant's implicit friction
and damping (:meth:`impctl.sim.plant.Plant.velocity_update`) it stays stable under stiff
friction, and it is the cheapest step (one forward-dynamics pass). ``rk4``: classical
fourth-order Runge–Kutta of (q, v) with the input held over the step (zero-order hold),
q-increments composed on the manifold; four passes per step, |ΔE| ≈ 1.5e-7 J on the same swing
at 1 ms; friction is explicit in its stages. Both take ``accel(q, v) -> a`` (nv,).

Which to use (the scenario files state their choice; a scenario that names none gets ``rk4``,
:class:`impctl.schema.sections.Rates`): ``rk4`` for accuracy (against RK4 at h/8 on the
bundled rigid-plant scenarios, ``benchmarks/integrator_choice.py``: the largest tool-path
deviation 1.4× to 10¹⁰× smaller than semi-implicit Euler's, except under force pulses, where
both are first order), ``semi_implicit_euler`` with implicit friction for stiff joint friction
(stability at a 1 ms step: the Roveda scenarios, where RK4's explicit friction diverges).
:class:`~impctl.sim.simulator.Simulator` itself keeps ``semi_implicit_euler`` as its
constructor default (the Python API's low-level default is unchanged).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

AccelFn = Callable[[np.ndarray, np.ndarray], np.ndarray]


def semi_implicit_euler(model: pin.Model, q: np.ndarray, v: np.ndarray, a: np.ndarray, h: float):
    """One semi-implicit Euler step given the acceleration ``a`` at (q, v). Returns (q⁺, v⁺)."""
    v_next = v + a * h
    return pin.integrate(model, q, v_next * h), v_next


def rk4(
    model: pin.Model, q: np.ndarray, v: np.ndarray, accel: AccelFn, h: float, a1: np.ndarray | None = None
):
    """One RK4 step of q̇ = v, v̇ = accel(q, v). ``a1`` may pass accel(q, v) if already known."""
    k1v = accel(q, v) if a1 is None else a1
    k1q = v
    q2 = pin.integrate(model, q, k1q * (0.5 * h))
    v2 = v + k1v * (0.5 * h)
    k2v = accel(q2, v2)
    k2q = v2
    q3 = pin.integrate(model, q, k2q * (0.5 * h))
    v3 = v + k2v * (0.5 * h)
    k3v = accel(q3, v3)
    k3q = v3
    q4 = pin.integrate(model, q, k3q * h)
    v4 = v + k3v * h
    k4v = accel(q4, v4)
    k4q = v4
    dq = (k1q + 2.0 * k2q + 2.0 * k3q + k4q) * (h / 6.0)
    return pin.integrate(model, q, dq), v + (k1v + 2.0 * k2v + 2.0 * k3v + k4v) * (h / 6.0)


INTEGRATORS = ("semi_implicit_euler", "rk4")
