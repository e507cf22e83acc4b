// Joint friction of the compiled plant (and of the controllers' friction estimates): the
// ``viscous_coulomb`` and ``exponential`` models of impctl/friction.py, evaluated operation by
// operation as there (same order of the element-wise products and sums), with numpy's own tanh and
// exp (numpy_math.hpp) so that the results are bit-identical to the Python path's.
#pragma once

#include "common.hpp"

namespace impk {

struct Friction {
  enum Kind { NONE = 0, VISCOUS_COULOMB = 1, EXPONENTIAL = 2 };
  int kind = NONE;
  double inv_vs = 0.0;            // 1 / smoothing_velocity (s/rad), the model's own _inv_vs
  // viscous_coulomb: h_f = viscous·q̇ + coulomb·tanh(q̇/v_s) [+ offset]
  Vec viscous, coulomb, offset;   // N·m·s/rad, N·m, N·m
  bool has_offset = false;
  // exponential (Roveda eq. (25), Stribeck reading unless literal):
  // h_f = η1·q̇ + s·((η2 − η3)·exp(−η4·q̇·s) [+ η3]), s = tanh(q̇/v_s)
  Vec eta1, eta3, excess, neg_eta4;  // N·m·s/rad, N·m, N·m (η2 − η3), s/rad (−η4)
  bool literal = false;

  bool active() const { return kind != NONE; }
  // h_f(q̇) (N·m), FrictionModel.torque
  Vec torque(const Vec &v) const;
  // ∂h_f,j/∂q̇_j (N·m·s/rad): ViscousCoulomb's analytic slope, the central difference of
  // FrictionModel.velocity_slope for the exponential model
  Vec velocity_slope(const Vec &v) const;
};

}  // namespace impk
