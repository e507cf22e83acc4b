// trial.hpp: the loop of Simulator.run with the compiled plant and controller.
#include "trial.hpp"

#include <stdexcept>

namespace impk {

TrialResult run_trial(Plant &p, Controller &c, ForceSensor &sensor, Actuator &act, const Vec &q0, const Vec &v0,
                      const TrialSettings &s, const TrialBuffers &out) {
  if (c.nv != p.nv) throw std::invalid_argument("controller and plant sizes differ");
  if (sensor.noise != nullptr && sensor.noise_rows < s.n_steps)
    throw std::invalid_argument("the F/T sensor drew fewer noise samples than the trial has steps");
  const int nq = p.nq, nv = p.nv, np = c.ref_position_size, nvr = c.ref_velocity_size, ni = c.info_size;
  p.reset(q0, v0);
  act.reset();
  const bool ideal = act.ideal();
  Vec applied_sum(nv);
  Vec6 wt = Vec6::Zero();
  wt.head<3>() = p.f;
  Vec6 wm = sensor.measure(0, wt);
  Vec tau(nv);
  TrialResult r;
  for (long k = 0; k < s.n_steps; ++k) {
    Eigen::Map<Vec>(out.q + k * nq, nq) = p.q;
    Eigen::Map<Vec>(out.v + k * nv, nv) = p.v;
    Eigen::Map<Vec3>(out.pos + 3 * k) = p.pos;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) out.rot[9 * k + 3 * i + j] = p.rot(i, j);
    Eigen::Map<Vec6>(out.wm + 6 * k) = wm;
    Eigen::Map<Vec6>(out.wt + 6 * k) = wt;
    c.step(p.q, p.v, out.pd + k * np, out.vd + k * nvr, out.ad + k * nvr, wm, tau, out.info + k * ni);
    if (out.feedforward != nullptr) tau = tau + Eigen::Map<const Vec>(out.feedforward + k * nv, nv);
    p.saturate(tau);
    Eigen::Map<Vec>(out.tau + k * nv, nv) = tau;
    if (ideal) {
      for (int i = 0; i < s.substeps; ++i) {
        if (s.rk4) p.rk4_step(tau, s.h);
        else p.euler_step(tau, s.h);
      }
    } else {  // Simulator._advance_general: the delayed command, the lag state per sub-step
      const Vec tau_cmd = act.command(tau);
      applied_sum.setZero();
      for (int i = 0; i < s.substeps; ++i) {
        const Vec tau_a = act.applied(tau_cmd);
        if (act.lag) applied_sum += tau_a;
        if (s.rk4) p.rk4_step(tau_a, s.h);
        else p.euler_step(tau_a, s.h);
      }
      Eigen::Map<Vec>(out.tau_applied + k * nv, nv) = act.lag ? Vec(applied_sum / (double)s.substeps) : tau_cmd;
    }
    r.done = k + 1;
    if (!(p.v.dot(p.v) < s.bound2)) {
      r.status = 1;
      break;
    }
    if (k + 1 < s.n_steps) {
      wt.head<3>() = p.f;
      wm = sensor.measure(k + 1, wt);
    }
  }
  return r;
}

}  // namespace impk
