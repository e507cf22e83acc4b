// GravityCompensatedPD.step (impctl/controllers/joint.py) in C++:
//   τ = K_p (q_d − q) + K_d (q̇_d − q̇) + ĝ(q)   (ĝ only with a granted model)
#pragma once

#include <memory>

#include "controller.hpp"

namespace impk {

struct PDWork;  // pinocchio::Data of the granted model (pd.cpp)

struct GravityPD : Controller {
  const pin::Model *model;  // the granted model, nullptr: no gravity compensation
  Eigen::MatrixXd kp, kd;   // N·m/rad, N·m·s/rad (nv × nv)

  GravityPD(const pin::Model *model, int nq, int nv, const Eigen::MatrixXd &kp, const Eigen::MatrixXd &kd);
  ~GravityPD() override;
  void step(const Vec &q, const Vec &v, const double *pd, const double *vd, const double *ad, const Vec6 &wrench,
            Vec &tau, double *info) override;

 private:
  std::unique_ptr<PDWork> w;
};

}  // namespace impk
