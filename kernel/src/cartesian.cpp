// cartesian.hpp: CartesianImpedance.step line by line (Roveda eqs. (30)–(32)).
#include "cartesian.hpp"

#include <Eigen/Cholesky>
#include <stdexcept>

#include "pin_calls.hpp"

namespace impk {

struct CartesianWork {
  pin::Data data;
  Matrix6x J;
  Eigen::Matrix<double, 21, 1> z;
  Vec zero;
  explicit CartesianWork(const pin::Model &m) : data(m), J(Matrix6x::Zero(6, m.nv)), z(decltype(z)::Zero()),
                                                zero(Vec::Zero(m.nv)) {}
};

CartesianImpedance::CartesianImpedance(const pin::Model &m, pin::FrameIndex fid, const Eigen::Matrix<double, 6, 21> &g,
                                       const Mat3 &rdt, double l2, bool ff, const Eigen::VectorXi &r, const Vec &post,
                                       double kn_, double dn_, const Friction &fr)
    : model(&m), frame_id(fid), G(g), R_dT(rdt), lam2(l2), force_feedback(ff), rows(r), posture(post), kn(kn_),
      dn(dn_), friction(fr), w(new CartesianWork(m)) {
  if (fid >= m.frames.size()) throw std::invalid_argument("frame id out of range");
  if (rows.size() < 1 || rows.size() > 6 || rows.minCoeff() < 0 || rows.maxCoeff() > 5)
    throw std::invalid_argument("task rows: expected 1 to 6 indices in 0..5");
  if (m.nv > rows.size() && (posture.size() != m.nq || m.nq != m.nv))
    throw std::invalid_argument("a redundant arm needs nq = nv and a posture of nq values");
  ref_position_size = ref_velocity_size = 3;
  info_size = 6;
  nv = (int)m.nv;
}

CartesianImpedance::~CartesianImpedance() = default;

void CartesianImpedance::step(const Vec &q, const Vec &v, const double *pd, const double *vd, const double *ad,
                              const Vec6 &wrench, Vec &tau, double *info) {
  pin::Data &data = w->data;
  Matrix6x &J = w->J;
  auto &z = w->z;
  // one forward pass with q̈ = 0: the placement, and the frame's classical acceleration is J̇ q̇
  pin::forwardKinematics(*model, data, q, v, w->zero);
  const pin::SE3 &oMf = pin::updateFramePlacement(*model, data, frame_id);
  pin::computeJointJacobians(*model, data);
  J.setZero();
  pin::getFrameJacobian(*model, data, frame_id, LWA, J);
  const Vec6 jdot_v = pin::getFrameClassicalAcceleration(*model, data, frame_id, LWA).toVector();
  // z = [ẋ − ẋ_d (6); Δx (6); h (6); ẍ_d (3)]
  z.segment<6>(0) = J * v;
  for (int i = 0; i < 3; ++i) {
    z[i] -= vd[i];
    z[6 + i] = oMf.translation()[i] - pd[i];
    z[18 + i] = ad[i];
  }
  z.segment<3>(9) = pin::log3(Mat3(oMf.rotation() * R_dT));  // e_R = log₃(R R_dᵀ)
  if (force_feedback) z.segment<6>(12) = wrench;
  Vec6 xdd = G * z;  // Roveda eq. (32), all rows
  xdd -= jdot_v;
  const Eigen::Index m = rows.size();
  Vec gamma;
  if (m == 6 && model->nv == 6) {  // all axes of a non-redundant arm (the quickstart): fixed sizes
    Eigen::Matrix<double, 6, 6> A = J.lazyProduct(J.transpose());
    A.diagonal().array() += lam2;
    Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(A);
    Vec6 y;
    if (llt.info() == Eigen::Success) y = llt.solve(xdd);
    else y = A.ldlt().solve(xdd);  // not positive definite in floating point (λ > 0 is required, see kernel.py)
    gamma = J.transpose() * y;
    tau = pin::rnea(*model, data, q, v, gamma) - J.transpose() * z.segment<6>(12);
  } else {
    // the selected rows J_s, ẍ*_s, h_s (Roveda eq. (31) on the task axes)
    Eigen::MatrixXd Js(m, model->nv);
    Vec xs(m), hs(m);
    for (Eigen::Index i = 0; i < m; ++i) {
      Js.row(i) = J.row(rows[i]);
      xs[i] = xdd[rows[i]];
      hs[i] = z[12 + rows[i]];
    }
    Eigen::MatrixXd A = Js.lazyProduct(Js.transpose());
    A.diagonal().array() += lam2;
    Eigen::LLT<Eigen::MatrixXd> llt(A);
    const bool ok = llt.info() == Eigen::Success;
    Vec y = ok ? Vec(llt.solve(xs)) : Vec(A.ldlt().solve(xs));
    gamma = Js.transpose() * y;
    if (model->nv > m) {  // null-space posture (I − J⁺J) γ_null
      const Vec g_null = kn * (posture - q) - dn * v;
      const Vec b = Js * g_null;
      const Vec y2 = ok ? Vec(llt.solve(b)) : Vec(A.ldlt().solve(b));
      gamma += g_null - Js.transpose() * y2;
    }
    tau = pin::rnea(*model, data, q, v, gamma) - Js.transpose() * hs;
  }
  if (friction.active()) tau += friction.torque(v);
  for (int i = 0; i < 6; ++i) info[i] = z[6 + i];
}

}  // namespace impk
