// The stateful compiled stepper (issue #17). It advances the compiled Plant (plant.hpp) by ONE control
// period per call, reading and writing the simulator's own state arrays in place (bound once per
// trial, so nothing is allocated per call):
//
// - step_torque(tau): the torque (after the limits, from Python) held over the physics sub-steps,
//   semi-implicit Euler or RK4 with the plane's force, exactly Simulator._advance_rigid_euler /
//   _advance_general for the plants impctl.sim.kernel.covers_plant admits. Python keeps the limits,
//   the divergence bound, the sensors (noise drawn in numpy) and the Observation, so a Python
//   controller runs on the compiled plant through the unchanged step API.
// - step_controller(action, obs): one whole ImpedanceEnv.step with the compiled Cartesian impedance
//   controller: the action's checks and clipping, the variable impedance (CartesianImpedance.set_impedance
//   with a diagonal target inertia), the set-point offset, the controller (Roveda eqs. (30)–(32)), the
//   torque limits, the plant, the divergence bound, the F/T sensor (the noise rows the Python sensor drew,
//   its low-pass state in place), the observation vector and the reward's errors, mirroring
//   impctl/envs/impedance.py (ImpedanceEnv.step, _observation, _errors, _reward) and
//   impctl/sim/simulator.py (_apply, _measure) line by line. Whatever needs a message or a random draw
//   (a bad action, a divergence's status, the sensor's next noise block) is returned to Python as a code.
#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "bindings.hpp"
#include "cartesian.hpp"
#include "pin_calls.hpp"
#include "plant.hpp"

using namespace impk;

namespace {

using RowMat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
using AnyArr = nb::ndarray<const double, nb::device::cpu>;  // any strides (the agent's action)

// CartesianImpedance.set_impedance for a diagonal target inertia M, on the compiled controller's G
// (eq. (32)): D_ii = 2 ξ_i √(K_ii M_ii) (Roveda V-A), G[:, 0:6] = −M⁻¹D, G[:, 6:12] = −M⁻¹K. M⁻¹ is the
// diagonal the Python controller put in G's force block (G[:, 12:18] = M⁻¹), so the products round
// as numpy's do. Persistent over episodes, as the Python controller's gains are.
struct VariableGains {
  nb::object owner;
  CartesianImpedance *c;
  Vec6 m_diag, minv_diag, k, xi;

  VariableGains(nb::handle ctrl, Arr inertia_diag, Arr k0, Arr xi0)
      : owner(nb::borrow(ctrl)), c(dynamic_cast<CartesianImpedance *>(nb::cast<Controller *>(ctrl))) {
    if (c == nullptr) throw std::invalid_argument("VariableGains: expected the compiled CartesianImpedance");
    m_diag = as_matrix(inertia_diag, 6, 1, "inertia diagonal");
    k = as_matrix(k0, 6, 1, "stiffness");
    xi = as_matrix(xi0, 6, 1, "damping ratio");
    for (int i = 0; i < 6; ++i) minv_diag[i] = c->G(i, 12 + i);
  }

  void set(const double *kk, const double *ratio) {
    c->G.block<6, 12>(0, 0).setZero();
    for (int i = 0; i < 6; ++i) {
      const double d = 2.0 * ratio[i] * std::sqrt(kk[i] * m_diag[i]);
      c->G(i, i) = -(minv_diag[i] * d);
      c->G(i, 6 + i) = -(minv_diag[i] * kk[i]);
      k[i] = kk[i];
      xi[i] = ratio[i];
    }
  }
};

struct Stepper {
  nb::object plant_owner;
  Plant *p;
  int substeps;
  double h, bound2;
  bool rk4;
  // the simulator's state arrays (q, v, tool position, velocity, rotation (3×3 row-major), contact force,
  // the applied torque), written in place
  Arr bq, bv, bpos, bvel, brot, bf, btau;
  bool bound = false;
  Vec tau;

  // --- the Gymnasium environment's configuration (configure_env) ---
  VariableGains *g = nullptr;
  nb::object g_owner, kin_owner;
  const pin::Model *kin_model = nullptr;
  std::unique_ptr<pin::Data> kin_data;
  pin::FrameIndex kin_fid = 0;
  Arr apd, avd, aad;
  int n_ref = 0, na = 0, m = 6, n_off = 0, horizon = 0;
  bool variable_damping = true, refuse = false, reward_force = false, has_force = false;
  Vec low, high;
  Vec6 xi0;
  int off_coords[3] = {0, 1, 2};
  int n_obs = 0, o_q = 0, o_v = 0, o_w = 0, o_e = 0, o_xi = 0, o_k = 0, o_off = 0;
  double scale = 1.0, target = 0.0, div_reward = 0.0, dt = 0.0;
  Vec3 axis = Vec3::Zero();
  // --- the episode (begin_episode) ---
  int k = 0;
  Vec6 wm = Vec6::Zero();
  Vec3 offset = Vec3::Zero();
  Arr noise, filter_y;
  bool sensor_exact = true, noisy = false, free_space = true;
  size_t n_block = 0, row = 0;
  double alpha = 1.0;
  // borrowed (no reference: the simulator owns this stepper, a reference would make a cycle the
  // garbage collector cannot see through); the sensor is the simulator's own
  nb::handle sim, sensor;
  nb::str k_name{"_k"};
  Vec6 pose_err, act;

  Stepper(nb::handle plant, int substeps_, double h_, bool rk4_, double bound2_)
      : plant_owner(nb::borrow(plant)), p(nb::cast<Plant *>(plant)), substeps(substeps_), h(h_), bound2(bound2_),
        rk4(rk4_) {
    if (substeps < 1) throw std::invalid_argument("substeps must be >= 1");
    tau.setZero(p->nv);
  }

  void bind(Arr q, Arr v, Arr pos, Arr vel, Arr rot, Arr f, Arr tau_out) {
    as_matrix(q, p->nq, 1, "q");
    as_matrix(v, p->nv, 1, "v");
    as_matrix(pos, 3, 1, "position");
    as_matrix(vel, 3, 1, "velocity");
    as_matrix(rot, 3, 3, "rotation");
    as_matrix(f, 3, 1, "force");
    as_matrix(tau_out, p->nv, 1, "tau");
    bq = q, bv = v, bpos = pos, bvel = vel, brot = rot, bf = f, btau = tau_out;
    bound = true;
  }

  void load() {
    p->q = Eigen::Map<const Vec>(bq.data(), p->nq);
    p->v = Eigen::Map<const Vec>(bv.data(), p->nv);
    p->pos = Eigen::Map<const Vec3>(bpos.data());
    p->vel = Eigen::Map<const Vec3>(bvel.data());
    p->rot = Eigen::Map<const RowMat3>(brot.data());
    p->f = Eigen::Map<const Vec3>(bf.data());
  }

  void store() {
    Eigen::Map<Vec>(bq.data(), p->nq) = p->q;
    Eigen::Map<Vec>(bv.data(), p->nv) = p->v;
    Eigen::Map<Vec3>(bpos.data()) = p->pos;
    Eigen::Map<Vec3>(bvel.data()) = p->vel;
    Eigen::Map<RowMat3>(brot.data()) = p->rot;
    Eigen::Map<Vec3>(bf.data()) = p->f;
  }

  void advance() {
    for (int s = 0; s < substeps; ++s) {
      if (rk4) p->rk4_step(tau, h);
      else p->euler_step(tau, h);
    }
  }

  void need_bound() const {
    if (!bound) throw std::runtime_error("Stepper: bind() the simulator's state arrays first");
  }

  // one control period with the torque ``t`` (N·m, after the limits)
  void step_torque(Arr t) {
    need_bound();
    tau = as_matrix(t, p->nv, 1, "tau");
    load();
    advance();
    store();
  }

  void configure_env(nb::handle gains, nb::handle kin, int kin_frame, Arr pd, Arr vd, Arr ad, Arr lo, Arr hi,
                     Arr xi0_, bool variable_damping_, bool refuse_, Arr offset_coords, Arr obs_layout, bool reward_force_,
                     bool has_force_, double scale_, Arr axis_, double target_, double div_reward_, double dt_,
                     int horizon_, bool free_space_) {
    g_owner = nb::borrow(gains);
    g = nb::cast<VariableGains *>(gains);
    if (g->c->nv != p->nv) throw std::invalid_argument("controller and plant sizes differ");
    kin_owner = nb::borrow(kin);
    kin_model = &model_of(kin);
    kin_data = std::make_unique<pin::Data>(*kin_model);
    kin_fid = (pin::FrameIndex)kin_frame;
    if (kin_fid >= kin_model->frames.size()) throw std::invalid_argument("observation frame id out of range");
    horizon = horizon_;
    n_ref = horizon + 1;
    as_matrix(pd, n_ref, 3, "pd");
    as_matrix(vd, n_ref, 3, "vd");
    as_matrix(ad, n_ref, 3, "ad");
    apd = pd, avd = vd, aad = ad;
    na = (int)lo.size();
    variable_damping = variable_damping_;
    n_off = (int)offset_coords.size();
    if (na != (variable_damping ? 2 * m : m) + n_off || hi.size() != lo.size() || n_off > 3)
      throw std::invalid_argument("action layout: bounds and offset sizes disagree");
    low = as_matrix(lo, na, 1, "low");
    high = as_matrix(hi, na, 1, "high");
    xi0 = as_matrix(xi0_, 6, 1, "xi0");
    for (int j = 0; j < n_off; ++j) off_coords[j] = (int)offset_coords.data()[j];
    refuse = refuse_;
    MapRow L = as_matrix(obs_layout, 1, 8, "observation layout");
    n_obs = (int)L(0, 0), o_q = (int)L(0, 1), o_v = (int)L(0, 2), o_w = (int)L(0, 3), o_e = (int)L(0, 4);
    o_xi = (int)L(0, 5), o_k = (int)L(0, 6), o_off = (int)L(0, 7);
    reward_force = reward_force_;
    has_force = has_force_;
    scale = scale_;
    axis = as_matrix(axis_, 3, 1, "force axis");
    target = target_;
    div_reward = div_reward_;
    dt = dt_;
    free_space = free_space_;
  }

  // the episode's start: the measured wrench of the reset's observation, the F/T sensor's noise block,
  // its next row, low-pass state (in place) and coefficient; the simulator and sensor whose sample
  // counters ``_k`` follow each step
  void begin_episode(Arr wm0, bool exact, Arr noise_, int block, int row_, Arr filter_state, double alpha_,
                     nb::handle sim_, nb::handle sensor_) {
    need_bound();
    if (!g) throw std::runtime_error("Stepper: configure_env() first");
    wm = as_matrix(wm0, 6, 1, "wrench");
    sensor_exact = exact;
    noisy = false;
    n_block = (size_t)block;
    set_noise_block(noise_, row_);
    as_matrix(filter_state, 1, 6, "filter state");
    filter_y = filter_state;
    alpha = alpha_;
    sim = sim_;
    sensor = sensor_;
    k = 0;
    offset.setZero();
  }

  // the sensor's next noise block (drawn by Python when the last one is used up) and its next row;
  // without noise, the block length the sensor counts in
  void set_noise_block(Arr noise_, int row_) {
    if (noise_.size() > 0) {
      if (noise_.ndim() != 2 || noise_.shape(1) != 6) throw std::invalid_argument("noise: expected (n, 6) values");
      noise = noise_;
      n_block = noise_.shape(0);
      noisy = true;
    }
    row = (size_t)row_;
  }

  nb::tuple code(int c) const { return nb::make_tuple(c, 0.0, 0.0, 0.0, 0.0); }

  nb::tuple step_controller(AnyArr a, Arr out) {
    if (!g || !sim.ptr()) throw std::runtime_error("Stepper: configure_env() and begin_episode() first");
    if (k >= horizon) return code(-5);                                   // the episode has ended
    if (a.ndim() != 1 || (int)a.shape(0) != na || (int)out.size() != n_obs) return code(-1);
    const int64_t st = a.stride(0);
    const double *ad_ = a.data();
    double av[16];
    bool clipped = false;
    for (int i = 0; i < na; ++i) {
      av[i] = ad_[i * st];
      if (!std::isfinite(av[i])) return code(-1);                      // refused: Python says why
      if (av[i] < low[i] || av[i] > high[i]) clipped = true;
    }
    if (clipped) {
      if (refuse) return code(-1);
      for (int i = 0; i < na; ++i) av[i] = std::min(std::max(av[i], low[i]), high[i]);  // np.clip
    }
    if (!sensor_exact && noisy && row >= n_block) return code(-4);     // Python draws the next block
    // the impedance in force (ImpedanceEnv.step: set_impedance only when it changes)
    const double *xi = variable_damping ? av : xi0.data();
    const double *kk = variable_damping ? av + m : av;
    bool same = true;
    for (int i = 0; i < m; ++i) same = same && kk[i] == g->k[i] && xi[i] == g->xi[i];
    if (!same) g->set(kk, xi);
    MapRow PD((double *)apd.data(), n_ref, 3), VD((double *)avd.data(), n_ref, 3), AD((double *)aad.data(), n_ref, 3);
    double pdk[3] = {PD(k, 0), PD(k, 1), PD(k, 2)};
    if (n_off) {
      for (int j = 0; j < n_off; ++j) offset[off_coords[j]] = av[na - n_off + j];
      for (int i = 0; i < 3; ++i) pdk[i] = pdk[i] + offset[i];
    }
    load();
    g->c->step(p->q, p->v, pdk, &VD(k, 0), &AD(k, 0), wm, tau, pose_err.data());
    p->saturate(tau);
    Eigen::Map<Vec>(btau.data(), p->nv) = tau;
    advance();
    store();
    k += 1;
    const bool diverged = !(p->v.dot(p->v) < bound2);
    // ForceTorqueSensor.measure (Simulator._measure): noise row, then the low-pass (primed at reset)
    if (sensor_exact) {
      wm.head<3>() = free_space ? Vec3::Zero() : p->f;
      wm.tail<3>().setZero();
    } else {
      if (row == n_block) row = 0;  // noise-free sensor: a new (empty) block
      Vec6 u;
      u.head<3>() = p->f;
      u.tail<3>().setZero();
      if (noisy) {
        const double *nz = noise.data() + 6 * row;
        for (int i = 0; i < 6; ++i) u[i] = u[i] + nz[i];
      }
      row += 1;
      if (alpha < 1.0) {
        double *y = filter_y.data();
        for (int i = 0; i < 6; ++i) y[i] += alpha * (u[i] - y[i]);
        wm = Eigen::Map<const Vec6>(y);
      } else {
        wm = u;
      }
      nb::setattr(sensor, k_name, nb::int_((long)row));
    }
    nb::setattr(sim, k_name, nb::int_(k));
    // ImpedanceEnv._observation
    double *o = out.data();
    o[0] = k * dt;
    for (int i = 0; i < p->nq; ++i) o[o_q + i] = p->q[i];
    for (int i = 0; i < p->nv; ++i) o[o_v + i] = p->v[i];
    for (int i = 0; i < 6; ++i) o[o_w + i] = wm[i];
    pin::forwardKinematics(*kin_model, *kin_data, CRef(p->q));  // libpinocchio's instantiation
    const Vec3 tool = pin::updateFramePlacement(*kin_model, *kin_data, kin_fid).translation();
    for (int i = 0; i < 3; ++i) o[o_e + i] = PD(k, i) - tool[i];
    for (int i = 0; i < m; ++i) {
      o[o_xi + i] = g->xi[i];
      o[o_k + i] = g->k[i];
    }
    for (int j = 0; j < n_off; ++j) o[o_off + j] = offset[off_coords[j]];
    o[n_obs - 1] = (p->f[0] != 0.0 || p->f[1] != 0.0 || p->f[2] != 0.0) ? 1.0 : 0.0;
    for (int i = 0; i < n_obs; ++i) {
      if (!std::isfinite(o[i])) o[i] = std::isnan(o[i]) ? 0.0 : (o[i] > 0 ? 1e300 : -1e300);
    }
    // ImpedanceEnv._errors and _reward, from the true state
    Vec3 e;
    for (int i = 0; i < 3; ++i) e[i] = PD(k, i) - p->pos[i];
    const double err = std::sqrt(e.dot(e));
    const double fz = has_force ? p->f.dot(axis) : 0.0;
    const double ferr = fz - target;
    const double x = (reward_force ? ferr : err) / scale;
    double r = -(x * x);
    if (!std::isfinite(r)) r = div_reward;
    return nb::make_tuple((clipped ? 1 : 0) | (diverged ? 2 : 0), r, err, fz, ferr);
  }
};

}  // namespace

void impk_bind_stepper(nb::module_ &m) {
  nb::class_<VariableGains>(m, "VariableGains")
      .def(nb::init<nb::handle, Arr, Arr, Arr>(), nb::arg("controller"), nb::arg("inertia_diag"), nb::arg("stiffness"),
           nb::arg("damping_ratio"))
      .def("set", [](VariableGains &g, Arr k, Arr xi) {
        g.set(as_matrix(k, 6, 1, "stiffness").data(), as_matrix(xi, 6, 1, "damping ratio").data());
      })
      .def("hold", [](VariableGains &g, Arr k, Arr xi) {  // set() unless (k, ξ) is already in force
        const double *kk = as_matrix(k, 6, 1, "stiffness").data(), *r = as_matrix(xi, 6, 1, "damping ratio").data();
        for (int i = 0; i < 6; ++i)
          if (kk[i] != g.k[i] || r[i] != g.xi[i]) { g.set(kk, r); return true; }
        return false;
      });
  nb::class_<Stepper>(m, "Stepper")
      .def(nb::init<nb::handle, int, double, bool, double>(), nb::arg("plant"), nb::arg("substeps"), nb::arg("h"),
           nb::arg("rk4"), nb::arg("bound2"))
      .def("bind", &Stepper::bind)
      .def("step_torque", &Stepper::step_torque)
      .def("configure_env", &Stepper::configure_env)
      .def("begin_episode", &Stepper::begin_episode)
      .def("set_noise_block", &Stepper::set_noise_block)
      .def("step_controller", &Stepper::step_controller)
      .def_ro("k", &Stepper::k);
}
