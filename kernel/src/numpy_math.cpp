// numpy_math.hpp: the float64 inner loops of np.tanh and np.exp, read from the ufunc objects'
// public type tables (numpy/ufuncobject.h) and called directly.
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/ndarrayobject.h>
#include <numpy/ufuncobject.h>

#include <stdexcept>

#include "numpy_math.hpp"

namespace impk {

namespace {
PyUFuncGenericFunction tanh_loop = nullptr, exp_loop = nullptr;
void *tanh_data = nullptr, *exp_data = nullptr;

bool find_double_loop(PyObject *obj, PyUFuncGenericFunction &loop, void *&data) {
  auto *uf = reinterpret_cast<PyUFuncObject *>(obj);
  if (uf == nullptr || uf->nin != 1 || uf->nout != 1 || uf->functions == nullptr) return false;
  // the first d->d entry: the loop numpy's type resolution picks for a float64 input
  for (int i = 0; i < uf->ntypes; ++i) {
    if (uf->types[2 * i] == NPY_DOUBLE && uf->types[2 * i + 1] == NPY_DOUBLE) {
      loop = uf->functions[i];
      data = uf->data != nullptr ? uf->data[i] : nullptr;
      return loop != nullptr;
    }
  }
  return false;
}

void call(PyUFuncGenericFunction loop, void *data, const double *in, double *out, std::ptrdiff_t n) {
  if (loop == nullptr) throw std::runtime_error("numpy's tanh/exp loops are not installed in the kernel");
  char *args[2] = {reinterpret_cast<char *>(const_cast<double *>(in)), reinterpret_cast<char *>(out)};
  npy_intp dims[1] = {(npy_intp)n};
  npy_intp steps[2] = {sizeof(double), sizeof(double)};
  loop(args, dims, steps, data);
}
}  // namespace

bool install_numpy_math(void *tanh_ufunc, void *exp_ufunc) {
  PyUFuncGenericFunction t = nullptr, e = nullptr;
  void *td = nullptr, *ed = nullptr;
  if (!find_double_loop(static_cast<PyObject *>(tanh_ufunc), t, td) ||
      !find_double_loop(static_cast<PyObject *>(exp_ufunc), e, ed))
    return false;
  tanh_loop = t, exp_loop = e, tanh_data = td, exp_data = ed;
  return true;
}

bool numpy_math_ready() { return tanh_loop != nullptr && exp_loop != nullptr; }
void np_tanh(const double *in, double *out, std::ptrdiff_t n) { call(tanh_loop, tanh_data, in, out, n); }
void np_exp(const double *in, double *out, std::ptrdiff_t n) { call(exp_loop, exp_data, in, out, n); }

}  // namespace impk
