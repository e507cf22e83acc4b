// The compiled plant and Cartesian impedance controller shared by the trial loop (kernel.cpp) and the
// stateful stepper (stepper.cpp); see kernel.cpp for what they mirror in the Python package.
#pragma once
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/spatial.hpp>

#include <boost/python.hpp>

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace nb = nanobind;
namespace bp = boost::python;
namespace pin = pinocchio;

using Vec = Eigen::VectorXd;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Arr = nb::ndarray<double, nb::c_contig, nb::device::cpu>;
using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MapRow = Eigen::Map<RowMat>;
static constexpr auto LWA = pin::LOCAL_WORLD_ALIGNED;

// The C++ model behind a pinocchio.Model Python object (boost.python holds it by value; the Python
// object is kept alive by the owner).
inline const pin::Model &model_of(nb::handle obj) {
  bp::object o(bp::handle<>(bp::borrowed(obj.ptr())));
  bp::extract<pin::Model &> ex(o);
  if (!ex.check()) throw nb::type_error("expected a pinocchio.Model");
  return ex();
}

inline MapRow as_matrix(Arr &a, size_t rows, size_t cols, const char *name) {
  if (a.ndim() == 0 || a.size() != rows * cols)
    throw std::invalid_argument(std::string(name) + ": expected " + std::to_string(rows) + "x" +
                                std::to_string(cols) + " values, got " + std::to_string(a.size()));
  return MapRow(a.data(), (Eigen::Index)rows, (Eigen::Index)cols);
}

// The true robot: impctl.sim.plant.Plant without friction or joint damping, explicit update.
struct Plant {
  nb::object owner;
  const pin::Model *model;
  pin::Data data;
  pin::FrameIndex fid;
  pin::JointIndex jid;
  pin::SE3 frame_in_joint;
  pin::container::aligned_vector<pin::Force> fext;
  Vec lim;
  bool has_lim;
  // environment: 0 free space, 1 Kelvin–Voigt plane (SpringDamperPlane)
  int env_kind;
  Vec3 normal;
  double offset, kw, dw;
  // state
  Vec q, v;
  Vec3 pos, vel, f;
  Mat3 rot;

  Plant(nb::object m, int frame_id, Arr limits, int env, Arr plane_normal, double plane_offset, double stiffness,
        double damping)
      : owner(m), model(&model_of(m)), data(*model), fid((pin::FrameIndex)frame_id), env_kind(env),
        offset(plane_offset), kw(stiffness), dw(damping) {
    if (fid >= model->frames.size()) throw std::invalid_argument("frame id out of range");
    jid = model->frames[fid].parentJoint;
    frame_in_joint = model->frames[fid].placement;
    fext.assign(model->njoints, pin::Force::Zero());
    has_lim = limits.size() > 0;
    if (has_lim) lim = as_matrix(limits, model->nv, 1, "torque limits");
    normal = env == 1 ? Vec3(as_matrix(plane_normal, 3, 1, "plane normal")) : Vec3::Zero();
    f.setZero();
  }

  void contact_state() {
    pin::forwardKinematics(*model, data, q, v);
    pin::updateFramePlacement(*model, data, fid);
    pos = data.oMf[fid].translation();
    rot = data.oMf[fid].rotation();
    vel = pin::getFrameVelocity(*model, data, fid, LWA).linear();
  }

  void wall_force() {  // SpringDamperPlane.force: f = (K δ + D δ̇) n for δ > 0, pushing only
    if (env_kind == 0) return;
    const double pen = offset - normal.dot(pos);
    if (pen <= 0.0) { f.setZero(); return; }
    const double fn = kw * pen + dw * -normal.dot(vel);
    if (fn <= 0.0) f.setZero(); else f = normal * fn;
  }

  // Plant.acceleration at (qq, vv) with the plane's force at that state (the simulator's RK4
  // stage function ``contact_accel``; in free space no contact state is computed)
  Vec stage_acceleration(const Vec &qq, const Vec &vv, const Vec &tau) {
    if (env_kind == 0) return pin::aba(*model, data, qq, vv, tau);
    pin::forwardKinematics(*model, data, qq, vv);
    pin::updateFramePlacement(*model, data, fid);
    const Vec3 p2 = data.oMf[fid].translation();
    const Mat3 r2 = data.oMf[fid].rotation();
    const Vec3 v2 = pin::getFrameVelocity(*model, data, fid, LWA).linear();
    Vec3 f2 = Vec3::Zero();
    const double pen = offset - normal.dot(p2);
    if (pen > 0.0) {
      const double fn = kw * pen + dw * -normal.dot(v2);
      if (fn > 0.0) f2 = normal * fn;
    }
    if (f2[0] != 0.0 || f2[1] != 0.0 || f2[2] != 0.0) {
      pin::Force local = pin::Force::Zero();
      local.linear() = r2.transpose() * f2;
      fext[jid] = frame_in_joint.act(local);
      return pin::aba(*model, data, qq, vv, tau, fext);
    }
    return pin::aba(*model, data, qq, vv, tau);
  }

  // impctl.sim.integrators.rk4 with the torque held, then the contact state and force at the end
  void rk4_step(const Vec &tau, double h) {
    const Vec k1v = stage_acceleration(q, v, tau);
    const Vec q2 = pin::integrate(*model, q, Vec(v * (0.5 * h)));
    const Vec v2 = v + k1v * (0.5 * h);
    const Vec k2v = stage_acceleration(q2, v2, tau);
    const Vec q3 = pin::integrate(*model, q, Vec(v2 * (0.5 * h)));
    const Vec v3 = v + k2v * (0.5 * h);
    const Vec k3v = stage_acceleration(q3, v3, tau);
    const Vec q4 = pin::integrate(*model, q, Vec(v3 * h));
    const Vec v4 = v + k3v * h;
    const Vec k4v = stage_acceleration(q4, v4, tau);
    const Vec dq = (v + 2.0 * v2 + 2.0 * v3 + v4) * (h / 6.0);
    const Vec q_next = pin::integrate(*model, q, dq);
    v = v + (k1v + 2.0 * k2v + 2.0 * k3v + k4v) * (h / 6.0);
    q = q_next;
    contact_state();
    wall_force();
  }

  void euler_step(const Vec &tau, double h) {  // Plant.euler_step with the force at the start of the step
    if (f[0] != 0.0 || f[1] != 0.0 || f[2] != 0.0) {
      pin::Force local = pin::Force::Zero();
      local.linear() = rot.transpose() * f;
      fext[jid] = frame_in_joint.act(local);
      v = v + pin::aba(*model, data, q, v, tau, fext) * h;
    } else {
      v = v + pin::aba(*model, data, q, v, tau) * h;
    }
    q = pin::integrate(*model, q, v * h);
    contact_state();
    wall_force();
  }
};

// CartesianImpedance.step over all six axes of a non-redundant arm, no friction estimate.
struct CartesianImpedance {
  nb::object owner;
  const pin::Model *model;
  pin::Data data;
  pin::FrameIndex fid;
  Eigen::Matrix<double, 6, 21> G;
  Mat3 RdT;
  Eigen::Matrix<double, 6, 6> lam2_eye;
  bool force_feedback;
  Eigen::Matrix<double, 6, Eigen::Dynamic> J;
  Eigen::Matrix<double, 21, 1> z;
  Vec zero;

  CartesianImpedance(nb::object m, int frame_id, Arr g, Arr rdt, double lam2, bool ff)
      : owner(m), model(&model_of(m)), data(*model), fid((pin::FrameIndex)frame_id), force_feedback(ff) {
    if (model->nv != 6) throw std::invalid_argument("the compiled Cartesian impedance needs nv = 6");
    G = as_matrix(g, 6, 21, "G");
    RdT = as_matrix(rdt, 3, 3, "R_dT");
    lam2_eye = lam2 * Eigen::Matrix<double, 6, 6>::Identity();
    J.setZero(6, model->nv);
    z.setZero();
    zero = Vec::Zero(model->nv);
  }

  // Roveda eqs. (30)–(32); writes τ and the pose error Δx (6)
  void step(const Vec &q, const Vec &v, const double *pd, const double *vd, const double *ad, const Vec &wrench,
            Vec &tau, double *pose_error) {
    pin::forwardKinematics(*model, data, q, v, zero);
    pin::updateFramePlacement(*model, data, fid);
    const pin::SE3 &oMf = data.oMf[fid];
    pin::computeJointJacobians(*model, data);
    J.setZero();
    pin::getFrameJacobian(*model, data, fid, LWA, J);
    const Eigen::Matrix<double, 6, 1> jdot_v = pin::getFrameClassicalAcceleration(*model, data, fid, LWA).toVector();
    z.segment<6>(0) = J * v;
    for (int i = 0; i < 3; ++i) {
      z[i] -= vd[i];
      z[6 + i] = oMf.translation()[i] - pd[i];
      z[18 + i] = ad[i];
    }
    const Mat3 Rerr = oMf.rotation() * RdT;
    z.segment<3>(9) = pin::log3(Rerr);
    if (force_feedback) z.segment<6>(12) = wrench;
    Eigen::Matrix<double, 6, 1> xdd = G * z;
    xdd -= jdot_v;
    Eigen::Matrix<double, 6, 6> A = J * J.transpose();
    A += lam2_eye;
    Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(A);
    Eigen::Matrix<double, 6, 1> y;
    if (llt.info() == Eigen::Success) y = llt.solve(xdd);
    else y = A.completeOrthogonalDecomposition().solve(xdd);  // J Jᵀ singular (λ = 0): least squares
    const Vec gamma = J.transpose() * y;
    tau = pin::rnea(*model, data, q, v, gamma) - J.transpose() * z.segment<6>(12);
    for (int i = 0; i < 6; ++i) pose_error[i] = z[6 + i];
  }
};

