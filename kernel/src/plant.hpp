// The compiled plant (issue #17): impctl.sim.plant.Plant (the TRUE robot: Pinocchio's
// articulated-body forward dynamics with the contact force at the tool frame, joint friction, URDF
// joint damping, torque limits) under a static environment of impctl.sim.contact, stepped with
// semi-implicit Euler (Plant.euler_step, explicit or implicit friction) or RK4
// (impctl.sim.integrators.rk4, friction explicit in the stages) exactly as the simulator's Python
// path does (impctl/sim/simulator.py _advance_rigid_euler / _advance_general).
//
// STABLE INTERFACE (other units, e.g. stepper.cpp, build on it): the public state q, v (rad, rad/s),
// pos, vel (m, m/s, the contact frame's origin, world axes), rot (frame → world) and f (N, world:
// the environment's force on the robot at the current state); contact_state(), euler_step(tau, h),
// rk4_step(tau, h), saturate(tau), reset(q0, v0). Only this header's declarations are the contract;
// the Pinocchio work data live in plant.cpp.
#pragma once

#include <memory>

#include "common.hpp"
#include "friction.hpp"

namespace impk {

// The environment at the tool: FreeSpace (FREE) or SpringDamperPlane (PLANE, Kelvin–Voigt):
// f = (K δ + D δ̇) n for a penetration δ = offset − n·p > 0, clipped at 0 (pushes, never pulls).
struct Environment {
  enum Kind { FREE = 0, PLANE = 1 };
  int kind = FREE;
  Vec3 normal = Vec3::Zero();  // unit outward normal
  double offset = 0.0;         // point·normal (m)
  double stiffness = 0.0;      // K (N/m), after the trial's stiffness scale
  double damping = 0.0;        // D (N·s/m)

  // _StaticPlane.force: the force on the robot (N, world) at the contact point's state
  Vec3 force(const Vec3 &position, const Vec3 &velocity) const {
    if (kind == FREE) return Vec3::Zero();
    const double penetration = offset - normal.dot(position);
    if (penetration <= 0.0) return Vec3::Zero();
    const double fn = stiffness * penetration + damping * -normal.dot(velocity);
    if (fn <= 0.0) return Vec3::Zero();
    return normal * fn;
  }
};

struct PlantWork;  // pinocchio::Data, the external-force buffer, the implicit model copy (plant.cpp)

struct Plant {
  // --- configuration (constant over a trial) ---
  const pin::Model *model;   // the true model (owned by the caller, e.g. the Python pin.Model)
  pin::FrameIndex frame_id;  // the contact frame (the F/T sensor's)
  int nq, nv;
  Vec torque_limit;          // |τ_j| ≤ limit_j (N·m); empty: no limits
  Environment env;
  Friction friction;         // NONE: no joint friction
  Vec damping;               // B = diag(URDF damping) (N·m·s/rad), zeros when joint damping is off
  bool has_damping = false;
  bool implicit = false;     // friction and damping implicit in the Euler velocity update

  // --- state ---
  Vec q, v;
  Vec3 pos, vel, f;
  Mat3 rot;

  Plant(const pin::Model &model, pin::FrameIndex frame_id, const Vec &torque_limit, const Environment &env);
  ~Plant();
  Plant(const Plant &) = delete;
  Plant &operator=(const Plant &) = delete;

  // friction, joint damping B and friction_integration ("implicit" → true); Plant.__init__'s rules:
  // the update is implicit only when asked for and there is friction or non-zero damping
  void set_dissipation(const Friction &friction, const Vec &damping, bool implicit_integration);
  bool plain() const { return !friction.active() && !has_damping; }

  // the trial's start (q0, v0): contact state and the environment's force there
  void reset(const Vec &q0, const Vec &v0);
  // Plant.saturate in place
  void saturate(Vec &tau) const;
  // pos, vel, rot at (q, v) (Plant.contact_point_state); f is not changed
  void contact_state();
  // one semi-implicit Euler step of h s under the force f at the step's start (Plant.euler_step),
  // then the contact state and the environment's force at the new state
  void euler_step(const Vec &tau, double h);
  // one RK4 step of h s with tau held and the contact force evaluated in every stage (the
  // simulator's contact_accel), then the contact state and force
  void rk4_step(const Vec &tau, double h);
  // Plant.acceleration at (qq, vv) (explicit friction/damping), contact force f_world (N) at a
  // frame with rotation r (nullptr: no contact)
  Vec acceleration(const Vec &qq, const Vec &vv, const Vec &tau, const Vec3 *f_world, const Mat3 &r);

 private:
  std::unique_ptr<PlantWork> w;
  Vec stage_acceleration(const Vec &qq, const Vec &vv, const Vec &tau);
  Vec velocity_update(const Vec &tau, double h, bool touching);
};

}  // namespace impk
