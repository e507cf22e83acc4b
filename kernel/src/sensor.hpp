// The F/T sensor of impctl/sim/sensors.py (ForceTorqueSensor.measure): the true wrench plus the
// trial's pre-drawn noise row (drawn in numpy from the scenario's generator, so the random stream is
// the Python path's), then the first-order low-pass y ← y + α (u − y), primed with its first input.
#pragma once

#include "common.hpp"

namespace impk {

struct ForceSensor {
  const double *noise = nullptr;  // (rows, 6) row-major, nullptr: no noise
  long noise_rows = 0;
  double alpha = 1.0;             // 1: no filter
  Vec6 y = Vec6::Zero();          // the filter's state
  bool primed = false;

  // the measured wrench for the true wrench wt at control sample k
  Vec6 measure(long k, const Vec6 &wt) {
    Vec6 u = wt;
    if (noise != nullptr) u = wt + Eigen::Map<const Vec6>(noise + 6 * k);
    if (alpha >= 1.0 || !primed) {
      y = u;
      primed = true;
    } else {
      y += alpha * (u - y);
    }
    return y;
  }
};

}  // namespace impk
