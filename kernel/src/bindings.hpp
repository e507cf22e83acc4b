// Helpers of the nanobind units (bindings.cpp and any unit that adds Python bindings to the module):
// numpy buffers as Eigen maps with their shapes checked, Eigen vectors as new numpy arrays, and
// the pinocchio.Model behind a Python object.
//
// A unit that adds bindings defines   void impk_bind_stepper(nanobind::module_ &m);   bindings.cpp's
// module initialisation calls it when that unit is linked in (a weak declaration: absent, nothing).
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <string>

#include "common.hpp"
#include "model_handover.hpp"

namespace impk {

namespace nb = nanobind;
using Arr = nb::ndarray<double, nb::c_contig, nb::device::cpu>;         // written (logs)
using CArr = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;  // read (read-only arrays accepted)

template <class A>
inline MapRow as_matrix(const A &a, size_t rows, size_t cols, const char *name) {
  if (a.size() != rows * cols)
    throw std::invalid_argument(std::string(name) + ": expected " + std::to_string(rows) + "x" + std::to_string(cols) +
                                " values, got " + std::to_string(a.size()));
  return MapRow(const_cast<double *>(a.data()), (Eigen::Index)rows, (Eigen::Index)cols);
}

template <class A>
inline Vec as_vector(const A &a, size_t n, const char *name) {
  return as_matrix(a, n, 1, name);
}

inline nb::ndarray<nb::numpy, double> to_numpy(const Eigen::Ref<const Vec> &x) {
  double *buf = new double[x.size()];
  for (Eigen::Index i = 0; i < x.size(); ++i) buf[i] = x[i];
  nb::capsule owner(buf, [](void *b) noexcept { delete[] (double *)b; });
  return nb::ndarray<nb::numpy, double>(buf, {(size_t)x.size()}, owner);
}

inline const pinocchio::Model &model_of(nb::handle obj) { return model_from_python(obj.ptr()); }

}  // namespace impk

void impk_bind_stepper(nanobind::module_ &m) __attribute__((weak));
