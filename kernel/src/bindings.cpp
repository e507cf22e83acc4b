// The nanobind module _impctl_kernel: the compiled plant, controllers, friction models and the
// whole-trial loop, as impctl/sim/kernel.py calls them. Python objects that own what the C++ side
// points to (the pin.Model) are kept alive by the objects that use them (nb::keep_alive).
#include "bindings.hpp"

#include <pinocchio/config.hpp>

#include <new>
#include <utility>

#include "cartesian.hpp"
#include "joint.hpp"
#include "numpy_math.hpp"
#include "pd.hpp"
#include "plant.hpp"
#include "trial.hpp"

using namespace impk;

namespace {

Friction make_friction(int kind, double inv_vs, const CArr &p1, const CArr &p2, const CArr &p3, const CArr &p4,
                       bool flag) {
  Friction f;
  f.kind = kind;
  f.inv_vs = inv_vs;
  const size_t n = p1.size();
  if (kind == Friction::VISCOUS_COULOMB) {
    f.viscous = as_vector(p1, n, "viscous");
    f.coulomb = as_vector(p2, n, "coulomb");
    f.has_offset = p3.size() > 0;
    if (f.has_offset) f.offset = as_vector(p3, n, "offset");
  } else if (kind == Friction::EXPONENTIAL) {
    f.eta1 = as_vector(p1, n, "eta1");
    f.eta3 = as_vector(p2, n, "eta3");
    f.excess = as_vector(p3, n, "eta2 - eta3");
    f.neg_eta4 = as_vector(p4, n, "-eta4");
    f.literal = flag;
  } else if (kind != Friction::NONE) {
    throw std::invalid_argument("friction kind: 0 none, 1 viscous_coulomb, 2 exponential");
  }
  if (f.active() && !numpy_math_ready())
    throw std::runtime_error("friction needs numpy's tanh/exp loops (install_numpy_math)");
  return f;
}

// The bound classes keep the Python object that owns their pin.Model alive.
struct PyPlant : Plant {
  nb::object owner;
  PyPlant(nb::handle m, const Vec &lim, int frame_id, const Environment &env)
      : Plant(model_of(m), (pinocchio::FrameIndex)frame_id, lim, env), owner(nb::borrow(m)) {}
};
struct PyCartesian : CartesianImpedance {
  nb::object owner;
  template <class... A>
  PyCartesian(nb::handle m, A &&...a) : CartesianImpedance(model_of(m), std::forward<A>(a)...), owner(nb::borrow(m)) {}
};
struct PyPD : GravityPD {
  nb::object owner;
  PyPD(nb::handle m, int nq, int nv, const Eigen::MatrixXd &kp, const Eigen::MatrixXd &kd)
      : GravityPD(m.is_none() ? nullptr : &model_of(m), nq, nv, kp, kd), owner(nb::borrow(m)) {}
};
struct PyJoint : JointImpedance {
  nb::object owner;
  template <class... A>
  PyJoint(nb::handle m, A &&...a) : JointImpedance(model_of(m), std::forward<A>(a)...), owner(nb::borrow(m)) {}
};

void init_plant(PyPlant *self, nb::handle m, int frame_id, const CArr &limits, int env_kind, const CArr &normal,
                double offset, double stiffness, double damping) {
  const int nv = model_nv(model_of(m));
  Environment env;
  env.kind = env_kind;
  if (env_kind == Environment::PLANE) env.normal = as_vector(normal, 3, "plane normal");
  else if (env_kind != Environment::FREE) throw std::invalid_argument("environment kind: 0 free space, 1 plane");
  env.offset = offset, env.stiffness = stiffness, env.damping = damping;
  const Vec lim = limits.size() > 0 ? as_vector(limits, nv, "torque limits") : Vec();
  new (self) PyPlant(m, lim, frame_id, env);
}

void init_cartesian(PyCartesian *self, nb::handle model, int frame_id, const CArr &g, const CArr &rdt, double lam2,
                    bool ff, const CArr &rows, const CArr &posture, double kn, double dn, const Friction &friction) {
  const pinocchio::Model &mo = model_of(model);
  Eigen::VectorXi r(rows.size());
  for (size_t i = 0; i < rows.size(); ++i) r[(Eigen::Index)i] = (int)rows.data()[i];
  const Eigen::Matrix<double, 6, 21> G = as_matrix(g, 6, 21, "G");
  new (self) PyCartesian(model, (pinocchio::FrameIndex)frame_id, G, Mat3(as_matrix(rdt, 3, 3, "R_dT")), lam2, ff, r,
                         posture.size() ? as_vector(posture, model_nq(mo), "posture") : Vec(), kn, dn, friction);
}

void init_joint(PyJoint *self, nb::handle model, int frame_id, const CArr &mi, const CArr &mid, const CArr &mik, bool ff,
                const Friction &friction) {
  const size_t n = model_nv(model_of(model));
  const Eigen::MatrixXd a = as_matrix(mi, n, n, "Md_inv"), b = as_matrix(mid, n, n, "Md_inv_Dd"),
                        c = as_matrix(mik, n, n, "Md_inv_Kd");
  new (self) PyJoint(model, (pinocchio::FrameIndex)frame_id, a, b, c, ff, friction);
}

void init_pd(PyPD *self, nb::handle model, int nq, int nv, const CArr &kp, const CArr &kd) {
  const Eigen::MatrixXd p = as_matrix(kp, nv, nv, "kp"), d = as_matrix(kd, nv, nv, "kd");
  new (self) PyPD(model, nq, nv, p, d);
}

nb::tuple trial(Plant &p, Controller &c, const CArr &q0, const CArr &v0, long n_steps, int substeps, double h, bool rk4,
                const CArr &noise, double alpha, int delay, bool lag, double decay, const CArr &feedforward,
                const CArr &pd, const CArr &vd, const CArr &ad, double bound2, Arr log_q, Arr log_v, Arr log_tau,
                Arr log_wm, Arr log_wt, Arr log_pos, Arr log_rot, Arr log_info, Arr log_tau_applied, Arr filter_y) {
  const size_t n = (size_t)n_steps, nq = p.nq, nv = p.nv;
  TrialSettings s;
  s.n_steps = n_steps, s.substeps = substeps, s.h = h, s.rk4 = rk4, s.bound2 = bound2;
  TrialBuffers b;
  b.pd = as_matrix(pd, n, c.ref_position_size, "pd").data();
  b.vd = as_matrix(vd, n, c.ref_velocity_size, "vd").data();
  b.ad = as_matrix(ad, n, c.ref_velocity_size, "ad").data();
  b.q = as_matrix(log_q, n, nq, "log_q").data();
  b.v = as_matrix(log_v, n, nv, "log_v").data();
  b.tau = as_matrix(log_tau, n, nv, "log_tau").data();
  b.wm = as_matrix(log_wm, n, 6, "log_wm").data();
  b.wt = as_matrix(log_wt, n, 6, "log_wt").data();
  b.pos = as_matrix(log_pos, n, 3, "log_pos").data();
  b.rot = as_matrix(log_rot, n, 9, "log_rot").data();
  b.info = as_matrix(log_info, n, c.info_size, "log_info").data();
  if (feedforward.size() > 0) b.feedforward = as_matrix(feedforward, n, nv, "feedforward").data();
  Actuator act;
  act.delay = delay, act.lag = lag, act.decay = decay;
  if (delay < 0) throw std::invalid_argument("actuation delay: expected >= 0 control periods");
  if (!act.ideal()) b.tau_applied = as_matrix(log_tau_applied, n, nv, "log_tau_applied").data();
  MapRow y = as_matrix(filter_y, 1, 6, "filter_y");
  ForceSensor sensor;
  if (noise.size() > 0) {
    sensor.noise = noise.data();
    sensor.noise_rows = (long)(noise.size() / 6);
    as_matrix(noise, sensor.noise_rows, 6, "noise");
  }
  sensor.alpha = alpha;
  TrialResult r;
  {
    nb::gil_scoped_release release;  // the trial touches no Python object
    r = run_trial(p, c, sensor, act, as_vector(q0, nq, "q0"), as_vector(v0, nv, "v0"), s, b);
  }
  y.row(0) = sensor.y.transpose();
  return nb::make_tuple(r.done, r.status);
}

nb::tuple plant_state(const Plant &p) {
  Eigen::Matrix<double, 9, 1> r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[3 * i + j] = p.rot(i, j);
  return nb::make_tuple(to_numpy(p.q), to_numpy(p.v), to_numpy(p.pos), to_numpy(p.vel), to_numpy(r), to_numpy(p.f));
}

}  // namespace

NB_MODULE(_impctl_kernel, m) {
  m.doc() = "impctl's compiled closed-loop kernel (plant with friction and contact, F/T sensor, joint and "
            "Cartesian impedance)";
  m.def("install_numpy_math", [](nb::handle tanh, nb::handle exp) { return install_numpy_math(tanh.ptr(), exp.ptr()); },
        "use numpy's own float64 tanh/exp loops (bit-identical friction); False when not found");

  nb::class_<Friction>(m, "Friction")
      .def(nb::new_(&make_friction), nb::arg("kind"), nb::arg("inv_vs"), nb::arg("p1"), nb::arg("p2"), nb::arg("p3"),
           nb::arg("p4"), nb::arg("flag"))
      .def("torque", [](const Friction &f, const CArr &v) { return to_numpy(f.torque(as_vector(v, v.size(), "v"))); })
      .def("velocity_slope",
           [](const Friction &f, const CArr &v) { return to_numpy(f.velocity_slope(as_vector(v, v.size(), "v"))); });

  nb::class_<Plant>(m, "PlantBase");
  nb::class_<PyPlant, Plant>(m, "Plant")
      .def("__init__", &init_plant, nb::arg("model"), nb::arg("frame_id"), nb::arg("torque_limits"),
           nb::arg("env_kind"), nb::arg("normal"), nb::arg("offset"), nb::arg("stiffness"), nb::arg("damping"))
      .def("set_dissipation",
           [](Plant &p, const Friction &f, const CArr &b, bool implicit) {
             p.set_dissipation(f, as_vector(b, p.nv, "joint damping"), implicit);
           },
           nb::arg("friction"), nb::arg("joint_damping"), nb::arg("implicit"))
      .def_ro("implicit", &Plant::implicit);

  nb::class_<Controller>(m, "Controller");
  nb::class_<PyCartesian, Controller>(m, "CartesianImpedance")
      .def("__init__", &init_cartesian, nb::arg("model"), nb::arg("frame_id"), nb::arg("G"), nb::arg("R_dT"),
           nb::arg("lam2"), nb::arg("force_feedback"), nb::arg("rows"), nb::arg("posture"), nb::arg("kn"),
           nb::arg("dn"), nb::arg("friction"));
  nb::class_<PyJoint, Controller>(m, "JointImpedance")
      .def("__init__", &init_joint, nb::arg("model"), nb::arg("frame_id"), nb::arg("Md_inv"), nb::arg("Md_inv_Dd"),
           nb::arg("Md_inv_Kd"), nb::arg("force_feedback"), nb::arg("friction"));

  nb::class_<PyPD, Controller>(m, "GravityPD")
      .def("__init__", &init_pd, nb::arg("model").none(), nb::arg("nq"), nb::arg("nv"), nb::arg("kp"), nb::arg("kd"));

  m.def("run_trial", &trial);
  m.def("plant_state", &plant_state, "(q, v, position, velocity, rotation (9, row-major), force) of the plant");
  m.attr("pinocchio_version") = PINOCCHIO_VERSION;
  if (impk_bind_stepper != nullptr) impk_bind_stepper(m);
}
