// The stateful compiled stepper (issue #17): one control period per call on the compiled plant, with a
// torque from Python (the step API, Python controllers) or with the compiled Cartesian impedance
// controller and the Gymnasium environment's per-step work (impctl.envs.ImpedanceEnv's fast path).
#pragma once
#include <nanobind/nanobind.h>

// Adds the classes Stepper and VariableGains to the extension module.
void bind_stepper(nanobind::module_ &m);
