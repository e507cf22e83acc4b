"""P-type (and PD-type) iterative learning control of a joint feed-forward torque.

The classical baseline later methods compare with (Arimoto-style ILC):

    τ_ff^{k+1}(t_i) = Q[ τ_ff^k(t_i) + L_p e^k(t_{i+ℓ}) + L_d ė^k(t_{i+ℓ}) ],   e = q_d − q

applied pointwise in time along the trial (the value at sample i of trial k+1 comes from
sample i (+ lead ℓ) of trial k). The lead ℓ ≥ 1 sample compensates the one-step delay of
a sampled loop; Q is an optional zero-phase Butterworth low-pass (``filtfilt``), the usual
robustness filter of discrete-time ILC. The controller must offer ``set_feedforward``
(``pd_gravity`` and ``joint_impedance`` do).
"""

from __future__ import annotations

import numpy as np

from ..controllers.base import AcceptsFeedforward
from ..controllers.gains import gain_matrix
from ..exceptions import ImpctlError
from ..registry import register
from .base import Learner, LearnerContext
from .qfilter import QFilter, shift_lead


@register("learner", "p_ilc")
class PTypeILC(Learner):
    """Params: gain_p (N·m/rad), gain_d (N·m·s/rad), lead_steps (samples), q_filter_cutoff_hz
    (Hz or None), q_filter_order. A diverged trial restores the last profile that did not
    diverge and halves both gains (the update overshot)."""
    metric_names = ("ilc_update_norm_nm", "ilc_gain_scale_halved")

    requires = (AcceptsFeedforward,)

    def __init__(
        self,
        context: LearnerContext,
        gain_p=10.0,
        gain_d=0.0,
        lead_steps: int = 1,
        q_filter_cutoff_hz: float | None = None,
        q_filter_order: int = 2,
    ):
        super().__init__(context)
        n = context.nv
        self.Lp = gain_matrix(gain_p, n, "learner.params.gain_p", allow_zero=True)
        self.Ld = gain_matrix(gain_d, n, "learner.params.gain_d", allow_zero=True)
        if lead_steps < 0:
            raise ImpctlError(f"learner.params.lead_steps must be >= 0, got {lead_steps}")
        self.lead = int(lead_steps)
        self.tau_ff = np.zeros((context.n_steps, n))
        self._last_good = self.tau_ff.copy()
        self.q_filter = QFilter(q_filter_cutoff_hz, q_filter_order, context.control_dt_s)

    def prepare(self, controller, k: int) -> None:
        if not isinstance(controller, AcceptsFeedforward):
            raise ImpctlError(
                f"learner 'p_ilc' needs a controller with set_feedforward; got {type(controller).__name__}"
            )
        controller.set_feedforward(self.tau_ff)

    def update(self, k: int, trajectory) -> dict:
        n = self.context.n_steps
        if trajectory.status != "ok":
            # keep the last profile that did not diverge and halve the step (the update overshot)
            self.tau_ff = self._last_good.copy()
            self.Lp, self.Ld = 0.5 * self.Lp, 0.5 * self.Ld
            return {"ilc_update_norm_nm": 0.0, "ilc_gain_scale_halved": True}
        e = trajectory.desired_position - trajectory.q_measured
        ed = trajectory.desired_velocity - trajectory.v_measured
        update = shift_lead(e, self.lead)[:n] @ self.Lp.T + shift_lead(ed, self.lead)[:n] @ self.Ld.T
        new = self.q_filter(self.tau_ff + update)
        self._last_good = self.tau_ff.copy()
        self.tau_ff = new
        return {"ilc_update_norm_nm": float(np.sqrt(np.mean(np.sum(update**2, axis=1))))}

    def result(self) -> dict:
        return {"feedforward_rms_nm": float(np.sqrt(np.mean(self.tau_ff**2)))}
