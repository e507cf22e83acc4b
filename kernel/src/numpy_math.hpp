// Element-wise tanh and exp computed by numpy's own compiled loops (the ones np.tanh / np.exp run
// for float64), so that the kernel's friction agrees bit for bit with impctl/friction.py: numpy's
// SIMD tanh/exp round differently from the C library's in the last bit for about a quarter of the
// inputs, which the implicit friction's central-difference slope would amplify by 1/δ ≈ 1e7.
#pragma once

#include <cstddef>

namespace impk {

// Installs the float64 loops of the two ufunc objects (np.tanh, np.exp); returns false (and leaves
// the kernel without them) when either has no d->d loop.
bool install_numpy_math(void *tanh_ufunc, void *exp_ufunc);
bool numpy_math_ready();
void np_tanh(const double *in, double *out, std::ptrdiff_t n);
void np_exp(const double *in, double *out, std::ptrdiff_t n);

}  // namespace impk
