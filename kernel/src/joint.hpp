// JointImpedance.step (impctl/controllers/joint.py) in C++: inverse dynamics with the granted model,
//   a_ref = q̈_d + M_d⁻¹ (D_d (q̇_d − q̇) + K_d (q_d − q) + τ_ext),  τ = M̂ a_ref + Ĉ q̇ + ĝ − τ_ext [+ ĥ_f]
// with τ_ext = Jᵀ h from the measured wrench when force_feedback (and h ≠ 0).
#pragma once

#include <memory>

#include "controller.hpp"
#include "friction.hpp"

namespace impk {

struct JointWork;  // pinocchio::Data and the Jacobian (joint.cpp)

struct JointImpedance : Controller {
  const pin::Model *model;  // the granted model (owned by the caller)
  pin::FrameIndex frame_id;
  Eigen::MatrixXd Md_inv, Md_inv_Dd, Md_inv_Kd;  // M_d⁻¹, M_d⁻¹D_d, M_d⁻¹K_d (nv × nv)
  bool force_feedback;
  Friction friction;        // the granted estimate ĥ_f (NONE: none)

  JointImpedance(const pin::Model &model, pin::FrameIndex frame_id, const Eigen::MatrixXd &Md_inv,
                 const Eigen::MatrixXd &Md_inv_Dd, const Eigen::MatrixXd &Md_inv_Kd, bool force_feedback,
                 const Friction &friction);
  ~JointImpedance() override;
  void step(const Vec &q, const Vec &v, const double *pd, const double *vd, const double *ad, const Vec6 &wrench,
            Vec &tau, double *info) override;

 private:
  std::unique_ptr<JointWork> w;
};

}  // namespace impk
