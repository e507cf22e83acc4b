// CartesianImpedance.step (impctl/controllers/cartesian.py, Roveda eqs. (30)–(32)) in C++: any task
// axes, the null-space posture term of a redundant arm, and the granted friction estimate.
#pragma once

#include <memory>

#include "controller.hpp"
#include "friction.hpp"

namespace impk {

struct CartesianWork;  // pinocchio::Data and the per-step buffers (cartesian.cpp)

struct CartesianImpedance : Controller {
  const pin::Model *model;      // the granted model (owned by the caller)
  pin::FrameIndex frame_id;
  Eigen::Matrix<double, 6, 21> G;  // z = [ẋ − ẋ_d; Δx; h; ẍ_d] ↦ ẍ* (eq. (32))
  Mat3 R_dT;                    // desired orientation, transposed
  double lam2;                  // λ² of the damped pseudo-inverse
  bool force_feedback;
  Eigen::VectorXi rows;         // selected task rows (0..5)
  Vec posture;                  // q_posture (redundant arms)
  double kn = 0.0, dn = 0.0;    // null-space stiffness (1/s²) and damping (1/s)
  Friction friction;            // the granted estimate ĥ_f (NONE: none)

  CartesianImpedance(const pin::Model &model, pin::FrameIndex frame_id, const Eigen::Matrix<double, 6, 21> &G,
                     const Mat3 &R_dT, double lam2, bool force_feedback, const Eigen::VectorXi &rows,
                     const Vec &posture, double kn, double dn, const Friction &friction);
  ~CartesianImpedance() override;
  void step(const Vec &q, const Vec &v, const double *pd, const double *vd, const double *ad, const Vec6 &wrench,
            Vec &tau, double *info) override;

 private:
  std::unique_ptr<CartesianWork> w;
};

}  // namespace impk
