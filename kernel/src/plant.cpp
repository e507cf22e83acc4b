// plant.hpp: the compiled plant, mirroring impctl/sim/plant.py, impctl/sim/integrators.py (rk4) and
// the simulator's per-period advance line by line.
#include "plant.hpp"

#include "model_handover.hpp"

#include <stdexcept>
#include <string>

#include "pin_calls.hpp"

namespace impk {

struct PlantWork {
  pin::Data data;
  pin::JointIndex joint_id;
  pin::SE3 frame_in_joint;
  ForceVec fext;
  // implicit friction / damping: a private copy of the model whose armature carries h·D
  pin::Model model_implicit;
  std::unique_ptr<pin::Data> data_implicit;
  Vec armature;

  explicit PlantWork(const pin::Model &m) : data(m) {}

  // the contact force (N, world) at the frame origin → the frame's axes → the parent joint's frame
  const ForceVec &external(const Vec3 &f_world, const Mat3 &r) {
    pin::Force local = pin::Force::Zero();
    local.linear() = r.transpose() * f_world;
    fext[joint_id] = frame_in_joint.act(local);
    return fext;
  }
};

namespace {
bool nonzero(const Vec3 &x) { return x[0] != 0.0 || x[1] != 0.0 || x[2] != 0.0; }
}  // namespace

Plant::Plant(const pin::Model &m, pin::FrameIndex fid, const Vec &limits, const Environment &environment)
    : model(&m), frame_id(fid), nq((int)m.nq), nv((int)m.nv), torque_limit(limits), env(environment),
      damping(Vec::Zero(m.nv)), w(new PlantWork(m)) {
  if (fid >= m.frames.size()) throw std::invalid_argument("frame id out of range");
  if (limits.size() != 0 && limits.size() != m.nv)
    throw std::invalid_argument("torque limits: expected " + std::to_string(m.nv) + " values");
  w->joint_id = m.frames[fid].parentJoint;
  w->frame_in_joint = m.frames[fid].placement;
  w->fext.assign(m.njoints, pin::Force::Zero());
  q = m.referenceConfigurations.count("neutral") ? Vec(m.referenceConfigurations.at("neutral")) : Vec::Zero(m.nq);
  v = Vec::Zero(m.nv);
  pos.setZero(), vel.setZero(), f.setZero(), rot.setIdentity();
}

Plant::~Plant() = default;

void Plant::set_dissipation(const Friction &fr, const Vec &b, bool implicit_integration) {
  if (b.size() != nv) throw std::invalid_argument("joint damping: expected " + std::to_string(nv) + " values");
  friction = fr;
  damping = b;
  has_damping = (b.array() != 0.0).any();
  implicit = implicit_integration && (friction.active() || has_damping);
  if (implicit) {
    w->model_implicit = *model;
    w->data_implicit.reset(new pin::Data(w->model_implicit));
    w->armature = model->armature;
  }
}

void Plant::reset(const Vec &q0, const Vec &v0) {
  if (q0.size() != nq || v0.size() != nv) throw std::invalid_argument("initial state: wrong q0/v0 sizes");
  q = q0, v = v0;
  f.setZero();
  contact_state();
  f = env.force(pos, vel);
}

void Plant::saturate(Vec &tau) const {
  if (torque_limit.size() == 0) return;
  tau = tau.cwiseMin(torque_limit).cwiseMax(-torque_limit);
}

void Plant::contact_state() {
  pin::forwardKinematics(*model, w->data, q, v);
  const pin::SE3 &oMf = pin::updateFramePlacement(*model, w->data, frame_id);
  pos = oMf.translation();
  rot = oMf.rotation();
  vel = pin::getFrameVelocity(*model, w->data, frame_id, LWA).linear();
}

Vec Plant::acceleration(const Vec &qq, const Vec &vv, const Vec &tau_in, const Vec3 *f_world, const Mat3 &r) {
  Vec tau = tau_in;
  if (friction.active()) tau = tau - friction.torque(vv);
  if (has_damping) tau = tau - damping.cwiseProduct(vv);
  if (f_world == nullptr) return lib_aba(*model, w->data, qq, vv, tau);
  return lib_aba(*model, w->data, qq, vv, tau, w->external(*f_world, r));
}

// the simulator's RK4 stage function contact_accel: Plant.acceleration at (qq, vv) with the
// environment's force at that state (free space: no contact state computed)
Vec Plant::stage_acceleration(const Vec &qq, const Vec &vv, const Vec &tau) {
  if (env.kind == Environment::FREE) return acceleration(qq, vv, tau, nullptr, rot);
  pin::forwardKinematics(*model, w->data, qq, vv);
  const pin::SE3 &oMf = pin::updateFramePlacement(*model, w->data, frame_id);
  const Vec3 p2 = oMf.translation();
  const Mat3 r2 = oMf.rotation();
  const Vec3 v2 = pin::getFrameVelocity(*model, w->data, frame_id, LWA).linear();
  const Vec3 f2 = env.force(p2, v2);
  return acceleration(qq, vv, tau, nonzero(f2) ? &f2 : nullptr, r2);
}

// Plant.velocity_update: q̇⁺ of one semi-implicit Euler step (friction and damping implicit when
// enabled: the articulated-body pass on the model copy with the armature raised by h·D)
Vec Plant::velocity_update(const Vec &tau_in, double h, bool touching) {
  if (!implicit) {
    if (plain()) {
      if (!touching) return v + lib_aba(*model, w->data, q, v, tau_in) * h;
      return v + lib_aba(*model, w->data, q, v, tau_in, w->external(f, rot)) * h;
    }
    return v + acceleration(q, v, tau_in, touching ? &f : nullptr, rot) * h;
  }
  Vec slope = damping;
  Vec tau = tau_in;
  if (friction.active()) {
    tau = tau - friction.torque(v);
    slope += friction.velocity_slope(v).cwiseMax(0.0);
  }
  if (has_damping) tau = tau - damping.cwiseProduct(v);
  pin::Model &mi = w->model_implicit;
  mi.armature = w->armature + h * slope;
  if (!touching) return v + lib_aba(mi, *w->data_implicit, q, v, tau) * h;
  return v + lib_aba(mi, *w->data_implicit, q, v, tau, w->external(f, rot)) * h;
}

void Plant::euler_step(const Vec &tau, double h) {
  v = velocity_update(tau, h, nonzero(f));
  q = lib_integrate(*model, q, Vec(v * h));
  contact_state();
  f = env.force(pos, vel);
}

// impctl.sim.integrators.rk4 (q-increments composed on the manifold), tau held over the step
void Plant::rk4_step(const Vec &tau, double h) {
  const Vec k1v = stage_acceleration(q, v, tau);
  const Vec q2 = lib_integrate(*model, q, Vec(v * (0.5 * h)));
  const Vec v2 = v + k1v * (0.5 * h);
  const Vec k2v = stage_acceleration(q2, v2, tau);
  const Vec q3 = lib_integrate(*model, q, Vec(v2 * (0.5 * h)));
  const Vec v3 = v + k2v * (0.5 * h);
  const Vec k3v = stage_acceleration(q3, v3, tau);
  const Vec q4 = lib_integrate(*model, q, Vec(v3 * h));
  const Vec v4 = v + k3v * h;
  const Vec k4v = stage_acceleration(q4, v4, tau);
  const Vec dq = (v + 2.0 * v2 + 2.0 * v3 + v4) * (h / 6.0);
  const Vec q_next = lib_integrate(*model, q, dq);
  v = v + (k1v + 2.0 * k2v + 2.0 * k3v + k4v) * (h / 6.0);
  q = q_next;
  contact_state();
  f = env.force(pos, vel);
}

}  // namespace impk

namespace impk {
const std::type_info &model_type() { return typeid(pin::Model); }
int model_nq(const pin::Model &m) { return (int)m.nq; }
int model_nv(const pin::Model &m) { return (int)m.nv; }
}  // namespace impk
