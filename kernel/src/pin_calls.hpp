// The Pinocchio calls of the kernel, written so that template deduction lands on the explicit
// instantiations compiled into the pin wheel's libpinocchio_default (PINOCCHIO_ENABLE_TEMPLATE_
// INSTANTIATION declares them extern): the same machine code the Python bindings run, and nothing
// of Pinocchio's algorithm templates instantiated (compiled) here. aba takes Eigen::Ref<const
// VectorXd> arguments and a std::vector<Force> (any other argument type would instantiate the whole
// algorithm in this unit: most of the former single unit's 92 s build); integrate takes plain VectorXd.
#pragma once

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include <vector>

#include "common.hpp"

namespace impk {

using CRef = Eigen::Ref<const Vec>;
using ForceVec = std::vector<pin::Force>;  // the allocator of libpinocchio's aba instantiation
using Matrix6x = Eigen::Matrix<double, 6, Eigen::Dynamic>;  // pin::context::Matrix6xs
static constexpr auto LWA = pin::LOCAL_WORLD_ALIGNED;

inline const Vec &lib_aba(const pin::Model &m, pin::Data &d, const CRef &q, const CRef &v, const CRef &tau) {
  return pin::aba(m, d, q, v, tau, pin::Convention::LOCAL);
}
inline const Vec &lib_aba(const pin::Model &m, pin::Data &d, const CRef &q, const CRef &v, const CRef &tau,
                      const ForceVec &fext) {
  return pin::aba(m, d, q, v, tau, fext, pin::Convention::LOCAL);
}
inline Vec lib_integrate(const pin::Model &m, const Vec &q, const Vec &dq) { return pin::integrate(m, q, dq); }

}  // namespace impk
