// pd.hpp: GravityCompensatedPD.step line by line.
#include "pd.hpp"

#include <stdexcept>

#include "pin_calls.hpp"

namespace impk {

struct PDWork {
  pin::Data data;
  explicit PDWork(const pin::Model &m) : data(m) {}
};

GravityPD::GravityPD(const pin::Model *m, int nq, int nv_, const Eigen::MatrixXd &p, const Eigen::MatrixXd &d)
    : model(m), kp(p), kd(d), w(m != nullptr ? new PDWork(*m) : nullptr) {
  if (nq != nv_) throw std::invalid_argument("the compiled PD needs nq = nv");
  if (m != nullptr && (m->nq != nq || m->nv != nv_)) throw std::invalid_argument("model and sizes differ");
  if (kp.rows() != nv_ || kp.cols() != nv_ || kd.rows() != nv_ || kd.cols() != nv_)
    throw std::invalid_argument("PD gains: expected nv x nv");
  ref_position_size = nq;
  ref_velocity_size = info_size = nv = nv_;
}

GravityPD::~GravityPD() = default;

void GravityPD::step(const Vec &q, const Vec &v, const double *pd, const double *vd, const double *, const Vec6 &,
                     Vec &tau, double *info) {
  const Eigen::Map<const Vec> qd(pd, nv), vdes(vd, nv);
  const Vec e = qd - q;
  tau = kp * e + kd * (vdes - v);
  if (model != nullptr) tau += pin::computeGeneralizedGravity(*model, w->data, q);
  for (int i = 0; i < nv; ++i) info[i] = e[i];
}

}  // namespace impk
