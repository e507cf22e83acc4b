// friction.hpp: impctl/friction.py's ViscousCoulomb and Exponential, operation by operation.
#include "friction.hpp"

#include <stdexcept>

#include "numpy_math.hpp"

namespace impk {

namespace {
Vec tanh_of(const Vec &x) {
  Vec out(x.size());
  np_tanh(x.data(), out.data(), x.size());
  return out;
}

// Exponential._eval
Vec exponential(const Friction &f, const Vec &v) {
  const Vec s = tanh_of(v * f.inv_vs);
  const Vec arg = f.neg_eta4.cwiseProduct(v.cwiseProduct(s));
  Vec e(arg.size());
  np_exp(arg.data(), e.data(), arg.size());
  Vec level = f.excess.cwiseProduct(e);
  if (!f.literal) level += f.eta3;
  Vec h = f.eta1.cwiseProduct(v);
  h += s.cwiseProduct(level);
  return h;
}
}  // namespace

Vec Friction::torque(const Vec &v) const {
  switch (kind) {
    case VISCOUS_COULOMB: {  // ViscousCoulomb._eval
      Vec h = viscous.cwiseProduct(v);
      h += coulomb.cwiseProduct(tanh_of(v * inv_vs));
      if (has_offset) h += offset;
      return h;
    }
    case EXPONENTIAL:
      return exponential(*this, v);
    default:
      return Vec::Zero(v.size());
  }
}

Vec Friction::velocity_slope(const Vec &v) const {
  switch (kind) {
    case VISCOUS_COULOMB: {  // ViscousCoulomb.velocity_slope: viscous + coulomb/v_s·(1 − tanh²)
      const Vec t = tanh_of(v * inv_vs);
      const Vec one_minus = (1.0 - t.array() * t.array()).matrix();
      return viscous + (coulomb * inv_vs).cwiseProduct(one_minus);
    }
    case EXPONENTIAL: {  // FrictionModel.velocity_slope: central difference, δ = 1e-7·max(1, |q̇|)
      const Vec d = (1e-7 * v.cwiseAbs().cwiseMax(1.0).array()).matrix();
      const Vec hp = exponential(*this, v + d), hm = exponential(*this, v - d);
      return (hp - hm).cwiseQuotient(2.0 * d);
    }
    default:
      return Vec::Zero(v.size());
  }
}

}  // namespace impk
