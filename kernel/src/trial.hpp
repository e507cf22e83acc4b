// One whole trial of Simulator.run (impctl/sim/simulator.py) in C++: the compiled plant, the F/T
// sensor, torque limits, the actuation path (delay, lag) and the divergence bound around a compiled
// controller (exact joint sensors, no sensing delay).
#pragma once

#include "actuator.hpp"
#include "controller.hpp"
#include "plant.hpp"
#include "sensor.hpp"

namespace impk {

struct TrialSettings {
  long n_steps = 0;
  int substeps = 1;      // physics steps per control step
  double h = 1e-3;       // physics step (s)
  bool rk4 = false;      // else semi-implicit Euler
  double bound2 = 1e4;   // ‖q̇‖² bound (rad²/s²)
};

// caller-owned row-major (n_steps, ·) buffers; the references are read, the rest written
struct TrialBuffers {
  const double *pd, *vd, *ad;    // (n, ref_position_size), (n, ref_velocity_size) ×2
  double *q, *v, *tau;           // (n, nq), (n, nv), (n, nv)
  double *wm, *wt, *pos, *rot;   // (n, 6), (n, 6), (n, 3), (n, 9: row-major 3×3)
  double *info;                  // (n, controller.info_size)
  const double *feedforward = nullptr;  // (n, nv): τ_ff[k] added to the controller's command (the joint
                                        // controllers' learned feed-forward), nullptr: none
  double *tau_applied = nullptr;        // (n, nv): what reached the joints (written when not ideal)
};

struct TrialResult {
  long done = 0;    // control steps completed
  int status = 0;   // 0 ok, 1 the state left the velocity bound or became non-finite
};

// Runs from (q0, v0); leaves the final state in the plant and the filter state in the sensor.
TrialResult run_trial(Plant &plant, Controller &controller, ForceSensor &sensor, Actuator &actuator, const Vec &q0,
                      const Vec &v0, const TrialSettings &settings, const TrialBuffers &out);

}  // namespace impk
