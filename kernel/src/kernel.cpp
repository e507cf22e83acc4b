// impctl's compiled closed-loop kernel (issue #17): the rigid plant's semi-implicit Euler or RK4 step with
// a Kelvin–Voigt plane at the tool, the F/T sensor's noise and first-order low-pass, and the built-in
// Cartesian impedance controller (Roveda eqs. (30)–(32)), run for a whole trial in C++ against the
// pin wheel's own libpinocchio (the same compiled algorithms the Python bindings call).
//
// Every step mirrors impctl/sim/simulator.py (_advance_rigid_euler, _advance_general, _measure),
// impctl/sim/integrators.py (rk4), impctl/sim/plant.py (Plant.euler_step, Plant.acceleration), impctl/sim/contact.py (SpringDamperPlane.force), impctl/sim/sensors.py
// (ForceTorqueSensor.measure) and impctl/controllers/cartesian.py (CartesianImpedance.step) line by
// line; the Pinocchio calls are the same instantiations, so the only differences from the Python
// path are the rounding of the small dense products (Eigen here, BLAS/LAPACK there).
#include "kernel.hpp"
#include "stepper.hpp"

// One whole trial of Simulator.run (rigid plant, semi-implicit Euler or RK4, ideal actuator, exact joint
// sensors, no delays) with the compiled controller. Returns (steps completed, status: 0 ok, 1 the
// state left the velocity bound or became non-finite) and leaves the final state in the plant and
// the filter state in ``filter_y``.
static nb::tuple run_trial(Plant &p, CartesianImpedance &c, Arr q0, Arr v0, int n_steps, int substeps, double h, bool rk4,
                           Arr noise, double alpha, Arr pd, Arr vd, Arr ad, double bound2, Arr log_q, Arr log_v,
                           Arr log_tau, Arr log_wm, Arr log_wt, Arr log_pos, Arr log_rot, Arr log_err, Arr filter_y) {
  const int nv = (int)p.model->nv;
  if (c.model->nv != nv) throw std::invalid_argument("controller and plant sizes differ");
  const size_t n = (size_t)n_steps;
  p.q = as_matrix(q0, p.model->nq, 1, "q0");
  p.v = as_matrix(v0, nv, 1, "v0");
  MapRow PD = as_matrix(pd, n, 3, "pd"), VD = as_matrix(vd, n, 3, "vd"), AD = as_matrix(ad, n, 3, "ad");
  MapRow LQ = as_matrix(log_q, n, p.model->nq, "log_q"), LV = as_matrix(log_v, n, nv, "log_v");
  MapRow LT = as_matrix(log_tau, n, nv, "log_tau"), LWM = as_matrix(log_wm, n, 6, "log_wm");
  MapRow LWT = as_matrix(log_wt, n, 6, "log_wt"), LP = as_matrix(log_pos, n, 3, "log_pos");
  MapRow LR = as_matrix(log_rot, n, 9, "log_rot"), LE = as_matrix(log_err, n, 6, "log_err");
  MapRow Y = as_matrix(filter_y, 1, 6, "filter_y");
  const bool noisy = noise.size() > 0;
  MapRow NZ = noisy ? as_matrix(noise, n, 6, "noise") : MapRow(nullptr, 0, 6);
  const bool filtered = alpha < 1.0;

  Eigen::Matrix<double, 6, 1> wt = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 1> y;
  Vec wm(6), tau(nv);
  p.f.setZero();
  p.contact_state();
  p.wall_force();
  // ForceTorqueSensor.measure: noise, then the low-pass (primed with its first input)
  auto measure = [&](size_t k, bool first) {
    wt.head<3>() = p.f;
    Eigen::Matrix<double, 6, 1> u = wt;
    if (noisy) u = wt + NZ.row(k).transpose();
    if (!filtered || first) y = u;
    else y += alpha * (u - y);
    wm = y;
  };
  measure(0, true);
  int status = 0;
  size_t k = 0, done = 0;
  for (k = 0; k < n; ++k) {
    LQ.row(k) = p.q.transpose();
    LV.row(k) = p.v.transpose();
    LP.row(k) = p.pos.transpose();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) LR(k, 3 * i + j) = p.rot(i, j);
    LWM.row(k) = wm.transpose();
    LWT.row(k) = wt.transpose();
    c.step(p.q, p.v, &PD(k, 0), &VD(k, 0), &AD(k, 0), wm, tau, &LE(k, 0));
    if (p.has_lim) tau = tau.cwiseMin(p.lim).cwiseMax(-p.lim);
    LT.row(k) = tau.transpose();
    for (int s = 0; s < substeps; ++s) {
      if (rk4) p.rk4_step(tau, h);
      else p.euler_step(tau, h);
    }
    done = k + 1;
    if (!(p.v.dot(p.v) < bound2)) { status = 1; break; }
    if (k + 1 < n) measure(k + 1, false);
  }
  Y.row(0) = y.transpose();
  return nb::make_tuple((int)done, status);
}

static nb::tuple plant_state(const Plant &p) {
  auto vec = [](const Eigen::Ref<const Vec> &x) {
    double *buf = new double[x.size()];
    for (Eigen::Index i = 0; i < x.size(); ++i) buf[i] = x[i];
    nb::capsule owner(buf, [](void *b) noexcept { delete[] (double *)b; });
    return nb::ndarray<nb::numpy, double>(buf, {(size_t)x.size()}, owner);
  };
  Eigen::Matrix<double, 9, 1> r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[3 * i + j] = p.rot(i, j);
  return nb::make_tuple(vec(p.q), vec(p.v), vec(p.pos), vec(p.vel), vec(r), vec(p.f));
}

NB_MODULE(_impctl_kernel, m) {
  m.doc() = "impctl's compiled closed-loop kernel (rigid plant, plane contact, F/T sensor, Cartesian impedance)";
  nb::class_<Plant>(m, "Plant")
      .def(nb::init<nb::object, int, Arr, int, Arr, double, double, double>(), nb::arg("model"), nb::arg("frame_id"),
           nb::arg("torque_limits"), nb::arg("env_kind"), nb::arg("normal"), nb::arg("offset"),
           nb::arg("stiffness"), nb::arg("damping"));
  nb::class_<CartesianImpedance>(m, "CartesianImpedance")
      .def(nb::init<nb::object, int, Arr, Arr, double, bool>(), nb::arg("model"), nb::arg("frame_id"), nb::arg("G"),
           nb::arg("R_dT"), nb::arg("lam2"), nb::arg("force_feedback"));
  m.def("run_trial", &run_trial);
  m.def("plant_state", &plant_state, "(q, v, position, velocity, rotation (9, row-major), force) of the plant");
  bind_stepper(m);
  m.attr("pinocchio_version") = PINOCCHIO_VERSION;
}
