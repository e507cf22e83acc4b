// The actuation path of impctl/sim/actuators.py (Actuator): the commanded torque (after the limits)
// delayed by d control periods (DelayLine: primed with the first command), then a first-order lag
// τ_a ← τ_c + (τ_a − τ_c) e^{−ω_b h} advanced exactly over each physics sub-step, the torque applied
// during a sub-step being the lag state at its start (starting at the first command).
#pragma once

#include <vector>

#include "common.hpp"

namespace impk {

struct Actuator {
  int delay = 0;        // control periods
  bool lag = false;     // first-order lag on
  double decay = 1.0;   // e^{−2π f_b h} (computed in Python as Actuator.reset does)

  bool ideal() const { return delay == 0 && !lag; }

  void reset() {
    line.clear();
    head = 0;
    has_state = false;
  }
  // Actuator.command: push this period's command, return the one acting now
  Vec command(const Vec &tau) {
    if (delay == 0) return tau;
    if (line.empty()) line.assign(delay, tau);  // primed: held since before t = 0
    Vec out = line[head];
    line[head] = tau;
    head = (head + 1) % delay;
    return out;
  }
  // Actuator.applied: the torque over the next sub-step, then the lag advances by one sub-step
  Vec applied(const Vec &tau_command) {
    if (!lag) return tau_command;
    if (!has_state) state = tau_command, has_state = true;
    Vec out = state;
    state = tau_command + (state - tau_command) * decay;
    return out;
  }

 private:
  std::vector<Vec> line;
  size_t head = 0;
  Vec state;
  bool has_state = false;
};

}  // namespace impk
