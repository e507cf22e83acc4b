// joint.hpp: JointImpedance.step line by line.
#include "joint.hpp"

#include <stdexcept>

#include "pin_calls.hpp"

namespace impk {

struct JointWork {
  pin::Data data;
  Matrix6x J;
  explicit JointWork(const pin::Model &m) : data(m), J(Matrix6x::Zero(6, m.nv)) {}
};

JointImpedance::JointImpedance(const pin::Model &m, pin::FrameIndex fid, const Eigen::MatrixXd &mi,
                               const Eigen::MatrixXd &mid, const Eigen::MatrixXd &mik, bool ff, const Friction &fr)
    : model(&m), frame_id(fid), Md_inv(mi), Md_inv_Dd(mid), Md_inv_Kd(mik), force_feedback(ff), friction(fr),
      w(new JointWork(m)) {
  if (fid >= m.frames.size()) throw std::invalid_argument("frame id out of range");
  if (m.nq != m.nv) throw std::invalid_argument("the compiled joint impedance needs nq = nv");
  for (const Eigen::MatrixXd *x : {&Md_inv, &Md_inv_Dd, &Md_inv_Kd})
    if (x->rows() != m.nv || x->cols() != m.nv) throw std::invalid_argument("impedance matrices: expected nv x nv");
  ref_position_size = (int)m.nq;
  ref_velocity_size = (int)m.nv;
  info_size = (int)m.nv;
  nv = (int)m.nv;
}

JointImpedance::~JointImpedance() = default;

void JointImpedance::step(const Vec &q, const Vec &v, const double *pd, const double *vd, const double *ad,
                          const Vec6 &wrench, Vec &tau, double *info) {
  const Eigen::Index n = model->nv;
  const Eigen::Map<const Vec> qd(pd, n), vdes(vd, n), adz(ad, n);
  const Vec e = qd - q;
  Vec a_ref = adz + Md_inv_Dd * (vdes - v) + Md_inv_Kd * e;
  const bool use_ext = force_feedback && (wrench.array() != 0.0).any();
  Vec tau_ext;
  if (use_ext) {
    w->J.setZero();
    pin::computeFrameJacobian(*model, w->data, q, frame_id, LWA, w->J);
    tau_ext = w->J.transpose() * wrench;
    a_ref = a_ref + Md_inv * tau_ext;
  }
  tau = pin::rnea(*model, w->data, q, v, a_ref);
  if (use_ext) tau -= tau_ext;
  if (friction.active()) tau += friction.torque(v);
  for (Eigen::Index i = 0; i < n; ++i) info[i] = e[i];
}

}  // namespace impk
