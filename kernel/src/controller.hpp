// The compiled controllers' common interface: one control step from the measured joint state, the
// measured wrench and the reference sample, as Controller.step in impctl/controllers/base.py.
#pragma once

#include "common.hpp"

namespace impk {

struct Controller {
  virtual ~Controller() = default;
  // widths of one reference sample (p_d, ṗ_d, p̈_d): 3, 3, 3 for a Cartesian reference; nq, nv, nv
  // for a joint reference
  int ref_position_size = 0, ref_velocity_size = 0;
  // width of the logged per-step info row (pose_error 6 / joint_error nv)
  int info_size = 0;
  int nv = 0;  // the command's size
  // τ (nv, N·m) from q, q̇ (measured), the reference sample and the measured wrench [N; N·m] (world);
  // writes the info row
  virtual void step(const Vec &q, const Vec &v, const double *pd, const double *vd, const double *ad,
                    const Vec6 &wrench, Vec &tau, double *info) = 0;
};

}  // namespace impk
