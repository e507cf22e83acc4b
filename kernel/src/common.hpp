// Shared types of impctl's compiled kernel (issue #17). Eigen and pinocchio's forward declarations
// only: the heavy headers (pinocchio/multibody.hpp, boost.python, nanobind) are included by the
// translation units that need them, so that the units compile in parallel and each pays only for
// its own includes (kernel/CMakeLists.txt builds every kernel/src/*.cpp into one module).
#pragma once

#include <Eigen/Core>
#include <pinocchio/multibody/fwd.hpp>

namespace impk {

namespace pin = pinocchio;

using Vec = Eigen::VectorXd;
using Vec3 = Eigen::Vector3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat3 = Eigen::Matrix3d;
using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MapRow = Eigen::Map<RowMat>;  // a C-contiguous (rows, cols) float64 numpy buffer

}  // namespace impk
