// pybind11 bindings: tsr_rt._core, the product's, and tsr_rt._core_f32, the same bindings on the
// float controller (TSR_RT_REAL_FLOAT; its classes are module-local, so both load side by side).
// What crosses to Python is double: the per-step paths convert here, once each way. Parameters are validated here, by
// tsr_rt::validate. What only the tests and the bench use is tsr_rt._testing (testing_module.cpp).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <cstddef>
#include <limits>
#include <memory>
#include <optional>
#include <vector>
#include <stdexcept>
#include <string>
#include <string_view>

#include "tsr_rt/closed_loop.hpp"
#include "tsr_rt/controller.hpp"
#include "tsr_rt/equilibrium.hpp"
#include "tsr_rt/model.hpp"
#include "tsr_rt/mrp.hpp"
#include "tsr_rt/plant.hpp"
#include "tsr_rt/qp.hpp"
#include "tsr_rt/real_bounds.hpp"
#include "tsr_rt/tension_tracker.hpp"
#include "tsr_rt/tsr_rt.h"
#include "tsr_rt/validate.hpp"

namespace py = pybind11;
using namespace tsr_rt;

namespace {

ParamVec to_params(const Eigen::VectorXd& p) {
  if (p.size() != kNp) throw std::invalid_argument("p must have " + std::to_string(kNp) + " entries");
  return p.cast<Real>();
}

// A vector argument of n from Python: a float64 array of shape (n,) (native byte order, any
// stride) is read as it is, the per-step fast path with no conversion; anything
// else goes through numpy.asarray once, here, with the Python API's messages naming the argument
// (shape first, then a non-real dtype: bool, complex, strings, objects, timedelta). finite: a
// non-finite entry raises too (the Python API's default; off, the C++ safe path takes it).
template <int n>
Eigen::Matrix<double, n, 1> vector_arg(const char* name, const py::handle& h, bool finite = true) {
  Eigen::Matrix<double, n, 1> v;
  auto& api = py::detail::npy_api::get();
  bool read = false;
  if (api.PyArray_Check_(h.ptr())) {
    const auto* a = py::detail::array_proxy(h.ptr());
    const auto* d = py::detail::array_descriptor_proxy(a->descr);
    if (a->nd == 1 && a->dimensions[0] == n && d->type_num == py::detail::npy_api::NPY_DOUBLE_ && d->byteorder != '>') {
      for (int i = 0; i < n; ++i) std::memcpy(&v(i), a->data + i * a->strides[0], sizeof(double));
      read = true;
    }
  }
  if (!read) {
    const py::array a = py::module_::import("numpy").attr("asarray")(h);
    if (a.ndim() != 1 || a.shape(0) != n)
      throw py::value_error(std::string(name) + " must have shape (" + std::to_string(n) + ",), got " +
                            std::string(py::str(a.attr("shape"))));
    const char kind = a.dtype().kind();
    if (kind != 'f' && kind != 'i' && kind != 'u')
      throw py::value_error(std::string(name) + " must be real numbers, got dtype " +
                            std::string(py::str(a.attr("dtype"))));
    const auto f = py::array_t<double, py::array::forcecast>::ensure(a);
    for (int i = 0; i < n; ++i) v(i) = f.at(i);
  }
  if (finite && !v.allFinite())
    throw py::value_error(std::string(name) + " must be finite, got " +
                          std::string(py::str(py::cast(Eigen::VectorXd(v)).attr("tolist")())));
  return v;
}

// A vector argument as the controller's scalar (the one conversion of a float build).
template <int n>
Eigen::Matrix<Real, n, 1> real_arg(const char* name, const py::handle& h, bool finite = true) {
  return vector_arg<n>(name, h, finite).template cast<Real>();
}

// A control out to Python: a new float64 array of 4.
py::array_t<double> control_out(const Vec4& uv) {
  py::array_t<double> u(kNu);
  for (int i = 0; i < kNu; ++i) u.mutable_data()[i] = static_cast<double>(uv(i));
  return u;
}

using ControlCall = Status (Controller::*)(const Vec3&, const Vec3&, Vec4&, StepInfo&) noexcept;

// Controller::step or feedback from Python. sigma, omega (in): float64 arrays of shape (3,)
// (else TypeError: tsr_rt.Controller converts and checks other inputs); non-finite raises
// ValueError naming the argument (the Python API raises instead of the C++ safe path).
// Returns (u, StepInfo): a new array of 4 and a copy of the step's StepInfo.
py::tuple control_call(Controller& c, ControlCall f, const py::handle& sh, const py::handle& wh,
                       bool check_finite) {
  // check_finite: the Python API raises on a non-finite measurement; off, the C++ safe path.
  const Vec3 s = real_arg<3>("sigma", sh, check_finite), w = real_arg<3>("omega", wh, check_finite);
  Vec4 uv;
  StepInfo info;
  (c.*f)(s, w, uv, info);
  return py::make_tuple(control_out(uv), py::cast(std::move(info)));
}

// Controller::step_predicted or feedback_predicted from Python: (u, StepInfo) as control_call.
py::tuple predicted_call(Controller& c, Status (Controller::*f)(Vec4&, StepInfo&) noexcept) {
  Vec4 uv;
  StepInfo info;
  (c.*f)(uv, info);
  return py::make_tuple(control_out(uv), py::cast(std::move(info)));
}

// An optional C-contiguous float64 array of `rows` x `cols` from Python (None: empty).
py::array_t<double, py::array::c_style | py::array::forcecast> rows_of(const py::object& o, const char* name,
                                                                         py::ssize_t rows, py::ssize_t cols) {
  using A = py::array_t<double, py::array::c_style | py::array::forcecast>;
  if (o.is_none()) return A();
  A a = A::ensure(o);
  if (!a || a.size() != rows * cols)
    throw py::value_error(std::string(name) + " must have " + std::to_string(rows) + " x " +
                          std::to_string(cols) + " entries");
  if (!std::all_of(a.data(), a.data() + a.size(), [](double v) { return std::isfinite(v); }))
    throw py::value_error(std::string(name) + " must be finite");
  return a;
}

}  // namespace

#if defined(TSR_RT_REAL_FLOAT)
#define TSR_RT_LOCAL py::module_local(),
#else
#define TSR_RT_LOCAL
#endif

PYBIND11_MODULE(TSR_RT_MODULE, mod) {
  mod.doc() = "tsr_rt compiled core: generated model, dense QP, SQP-RTI controller";
  mod.attr("__version__") = TSR_RT_VERSION;
  mod.attr("__commit__") = TSR_RT_GIT_COMMIT;  // "" when not built from a git checkout
  mod.attr("NX") = kNx;
  mod.attr("NU") = kNu;
  mod.attr("NP") = kNp;
  mod.attr("MAX_HORIZON") = kMaxHorizon;
  mod.attr("MAX_SUBSTEPS") = kMaxSubsteps;
  mod.attr("SIGMA_EQ_RESIDUAL_TOL") = kSigmaEqResidualTol;
  mod.attr("PARAM_LAYOUT") = TSR_P_NAMES;
  mod.attr("REAL_BYTES") = tsr_rt_real_bytes();
  {  // real.hpp's tolerances of this build's precision, for the tests to hold the solvers to
    py::dict tol;
    tol["qp_primal"] = Precision::kQpPrimalTol;
    tol["ip"] = Precision::kIpTol;
    tol["ip_comp"] = Precision::kIpTolComp;
    tol["ip_accept"] = Precision::kIpTolAccept;
    tol["ip_accept_comp"] = Precision::kIpTolAcceptComp;
    tol["ip_polish_active"] = Precision::kIpPolishActive;
    tol["clip"] = Precision::kClipTol;
    mod.attr("TOLERANCES") = tol;
  }

  // --- model -------------------------------------------------------------------------
  mod.def("ode", [](const Vec6& x, const Vec4& u, const Eigen::VectorXd& p) {
    Model m; m.set_param_vector(to_params(p)); Vec6 xd; m.ode(x, u, xd); return xd;
  }, py::arg("x"), py::arg("u"), py::arg("p"), "Continuous error dynamics f(x, u, p).");
  mod.def("step", [](const Vec6& x, const Vec4& u, const Eigen::VectorXd& p) {
    Model m; m.set_param_vector(to_params(p)); Vec6 xn; m.step(x, u, xn); return xn;
  }, py::arg("x"), py::arg("u"), py::arg("p"), "Discrete step F(x, u, p): m RK4 substeps of dT/m.");
  mod.def("step_jac", [](const Vec6& x, const Vec4& u, const Eigen::VectorXd& p) {
    Model m; m.set_param_vector(to_params(p)); Vec6 xn; Mat66 A; Mat64 B;
    m.step_jac(x, u, xn, A, B);
    return py::make_tuple(xn, A, B);
  }, py::arg("x"), py::arg("u"), py::arg("p"), "F(x, u, p) and its Jacobians A = dF/dx, B = dF/du.");

  mod.def("equilibrium", [](const Vec3& arm, const Vec3& T, const Vec3& reference, double twist) {
    Vec3 s;
    if (!equilibrium(arm, T, reference, twist, s))
      throw std::invalid_argument("equilibrium undefined: zero or non-finite lever arm or tension");
    return s;
  }, py::arg("arm"), py::arg("T"), py::arg("reference"), py::arg("twist"),
     "Smallest-rotation equilibrium of Eq. 3 from `reference`, turned by `twist` (C++).");

  mod.def("read_vector", [](const char* name, const py::handle& value, int n, bool finite) -> py::object {
    if (n == 3) return py::cast(vector_arg<3>(name, value, finite));
    if (n == 4) return py::cast(vector_arg<4>(name, value, finite));
    throw py::value_error("read_vector: n must be 3 or 4");
  }, py::arg("name"), py::arg("value"), py::arg("n"), py::arg("finite") = true,
     "The binding's reader of a vector argument (the controller's, for the Python-side baselines): a "
     "float64 array of n, or ValueError naming `name` (shape, dtype, and finiteness if finite).");
  mod.def("error_state", [](const Vec3& sigma, const Vec3& omega, const Vec3& sigma_eq) {
    return error_state(sigma, omega, sigma_eq);
  }, py::arg("sigma"), py::arg("omega"), py::arg("sigma_eq"),
     "Eq. 4's error state [sigma_e (|sigma_e| <= 1), omega] (C++, as the controller computes it).");

  py::class_<TensionTracker>(mod, "TensionTracker", TSR_RT_LOCAL
                             "The controller's tension rule (C++ TensionTracker): equilibrium and slack.")
      .def(py::init([](const Vec3& arm, const Vec3& T, const Vec3& sigma_eq, double slack_tension,
                       bool follow) {
             auto t = std::make_unique<TensionTracker>();
             t->reset(arm, T, sigma_eq, slack_tension, follow);
             return t;
           }),
           py::arg("arm"), py::arg("T"), py::arg("sigma_eq"), py::arg("slack_tension") = Params{}.slack_tension,
           py::arg("follow") = true)
      .def("update", [](TensionTracker& t, const Vec3& T) {
             if (!t.update(T)) throw py::value_error("tension must be finite");
             return t.sigma_eq();
           }, py::arg("T"), "New tension measurement (LVLH, N); returns sigma_eq.")
      .def("set_arm", [](TensionTracker& t, const Vec3& arm) {
             if (!t.set_arm(arm)) throw py::value_error("arm must be finite and nonzero");
             return t.sigma_eq();
           }, py::arg("arm"), "New lever arm BN0 (body, m): sigma_eq moves to the nearest equilibrium of it; "
                              "returns sigma_eq.")
      .def_property_readonly("arm", [](const TensionTracker& t) { return Vec3(t.arm()); })
      .def_property_readonly("sigma_eq", [](const TensionTracker& t) { return Vec3(t.sigma_eq()); })
      .def_property_readonly("tension", [](const TensionTracker& t) { return Vec3(t.tension()); })
      .def_property_readonly("slack", &TensionTracker::slack);

  mod.def("qp_status_text", [](int s) { return to_string(static_cast<QpStatus>(s)); });

  // --- what one step did: tsr_rt::StepInfo as it is (no tuple, no dataclass per step) ---
  py::class_<StepInfo>(mod, "StepInfo", TSR_RT_LOCAL
                       "What one control step did (C++ tsr_rt::StepInfo). Times are seconds, measured in "
                       "C++ (steady clock); status 0 is ok (status_text says what else).")
      .def_property_readonly("status", [](const StepInfo& i) { return static_cast<int>(i.status); })
      .def_property_readonly("status_text", [](const StepInfo& i) { return std::string(to_string(i.status)); })
      .def_property_readonly("qp_status", [](const StepInfo& i) { return static_cast<int>(i.qp_status); })
      .def_readonly("qp_iterations", &StepInfo::qp_iterations)
      .def_readonly("sqp_iterations", &StepInfo::sqp_iterations)
      .def_readonly("cost", &StepInfo::cost, "Eq. 9 (+ terminal terms) along the predicted trajectory")
      .def_readonly("prepare_time", &StepInfo::prepare_time, "[s] of the preparation run by this call (0 if none)")
      .def_readonly("feedback_time", &StepInfo::feedback_time, "[s]")
      .def_readonly("relinearized", &StepInfo::relinearized, "the feedback had to linearise at the measurement")
      .def_readonly("clipped", &StepInfo::clipped, "the output was clipped to the bounds or the TM rate limit")
      .def_readonly("slack", &StepInfo::slack, "the last tension is below the slack threshold: thrusters only")
      .def_readonly("predicted", &StepInfo::predicted,
                    "samples in a row without a measurement, this one included (0 with one)")
      .def_readonly("tension_age", &StepInfo::tension_age, "[s] since the last tension measurement")
      .def_readonly("tension_stale", &StepInfo::tension_stale, "the tension is older than tension_timeout")
      .def_property_readonly("x", [](const StepInfo& i) { return Vec6(i.x); },
                             "the error state [sigma_e, omega_e] used (a new array at each access)")
      .def_property_readonly("ok", [](const StepInfo& i) { return i.status == Status::kOk; })
      .def("__repr__", [](const StepInfo& i) {
        return "StepInfo(status=" + std::to_string(static_cast<int>(i.status)) + " '" + to_string(i.status) +
               "', qp_iterations=" + std::to_string(i.qp_iterations) + ", feedback_time=" +
               std::to_string(i.feedback_time) + ")";
      });

  // --- the C++ plant and the batch closed loop ----------------------------------------
  py::class_<Plant>(mod, "Plant", TSR_RT_LOCAL "The debris (Eqs. 1-2) with its own fixed-step RK4 (C++ tsr_rt::Plant).")
      .def(py::init([](const Mat3d& J, const Vec3d& C, double alpha, double beta, double l0, const Vec3d& T,
                       double dT, int substeps) {
             PlantParams p;
             p.J = J;
             p.C = C;
             p.alpha = alpha;
             p.beta = beta;
             p.l0 = l0;
             p.T = T;
             p.dT = dT;
             p.substeps = substeps;
             return std::make_unique<Plant>(p);
           }),
           py::arg("J"), py::arg("C"), py::arg("alpha"), py::arg("beta"), py::arg("l0"), py::arg("T"),
           py::arg("dT"), py::arg("substeps"))
      .def("advance", [](Plant& p, Vec3d s, Vec3d w, const Vec4d& u, const py::object& T, double duration) {
        const int n = p.params().substeps;
        std::vector<double> Ts;
        if (!T.is_none()) {  // one vector held throughout, or one per substep
          const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(T);
          const auto rows = (a && a.ndim() == 1) ? py::ssize_t{1} : static_cast<py::ssize_t>(n);
          const auto v = rows_of(T, "T", rows, 3);
          for (int i = 0; i < n; ++i) Ts.insert(Ts.end(), v.data() + (rows == 1 ? 0 : 3 * i), v.data() + (rows == 1 ? 3 : 3 * i + 3));
        }
        p.advance(s, w, u, Ts.empty() ? nullptr : Ts.data(), duration);
        return py::make_tuple(s, w);
      }, py::arg("sigma"), py::arg("omega"), py::arg("u"), py::arg("T") = py::none(), py::arg("duration") = 0.0,
         "One sample (or `duration` s) with u held: (sigma, omega). T: None (the plant's T) or "
         "(substeps, 3) tensions held over each substep, LVLH [N].")
      .def("tension_torque", &Plant::tension_torque, py::arg("sigma"), py::arg("dl"), py::arg("T"),
           "(BN0 + dl a) x R(sigma) T [N m] (Eq. 1).")
      .def_property_readonly("substeps", [](const Plant& p) { return p.params().substeps; })
      .def_property_readonly("switches", &Plant::switches, "shadow-set switches so far");

  mod.def("closed_loop", [](Controller& c, Plant& plant, int K, const Vec3d& sigma0, const Vec3d& omega0,
                            const py::object& plant_tension, const py::object& measured_tension,
                            const py::object& sigma_noise, const py::object& omega_noise) {
    if (K < 0) throw py::value_error("K must be >= 0");
    const int n = plant.params().substeps;
    const auto pt = rows_of(plant_tension, "plant_tension", static_cast<py::ssize_t>(K) * n, 3);
    const auto mt = rows_of(measured_tension, "measured_tension", K, 3);
    const auto sn = rows_of(sigma_noise, "sigma_noise", K, 3);
    const auto wn = rows_of(omega_noise, "omega_noise", K, 3);
    ClosedLoopInput in;
    in.samples = K;
    in.sigma0 = sigma0;
    in.omega0 = omega0;
    in.plant_tension = plant_tension.is_none() ? nullptr : pt.data();
    in.measured_tension = measured_tension.is_none() ? nullptr : mt.data();
    in.sigma_noise = sigma_noise.is_none() ? nullptr : sn.data();
    in.omega_noise = omega_noise.is_none() ? nullptr : wn.data();
    const py::ssize_t k = K;
    py::array_t<double> sigma({k, py::ssize_t{3}}), omega({k, py::ssize_t{3}}), u({k, py::ssize_t{kNu}}),
        seq({k, py::ssize_t{3}}), tp(k), tf(k), cost(k);
    py::array_t<int> status(k), iters(k);
    py::array_t<bool> slack(k);
    ClosedLoopRecord out;
    out.sigma = sigma.mutable_data();
    out.omega = omega.mutable_data();
    out.u = u.mutable_data();
    out.sigma_eq = seq.mutable_data();
    out.prepare_time = tp.mutable_data();
    out.feedback_time = tf.mutable_data();
    out.cost = cost.mutable_data();
    out.status = status.mutable_data();
    out.qp_iterations = iters.mutable_data();
    out.slack = slack.mutable_data();
    Vec6d end_state;
    out.end_state = end_state.data();
    int done;
    {
      py::gil_scoped_release release;
      done = run_closed_loop(c, plant, in, out);
    }
    py::dict d;
    d["samples"] = done;
    d["sigma"] = sigma;
    d["omega"] = omega;
    d["u"] = u;
    d["sigma_eq"] = seq;
    d["prepare_time"] = tp;
    d["feedback_time"] = tf;
    d["cost"] = cost;
    d["status"] = status;
    d["qp_iterations"] = iters;
    d["slack"] = slack;
    d["end_state"] = end_state;
    return d;
  }, py::arg("controller"), py::arg("plant"), py::arg("K"), py::arg("sigma0"), py::arg("omega0"),
     py::arg("plant_tension") = py::none(), py::arg("measured_tension") = py::none(),
     py::arg("sigma_noise") = py::none(), py::arg("omega_noise") = py::none(),
     "tsr_rt::run_closed_loop over K samples: a dict of the recorded arrays (K rows; 'samples' < K "
     "when a measurement turned non-finite and the run stopped there) and 'end_state', the true "
     "[sigma, omega] where it ended (a next chunk's start). plant_tension: (K*substeps, 3); "
     "measured_tension, sigma_noise, omega_noise: (K, 3); None: off (closed_loop.hpp).");

  // --- controller --------------------------------------------------------------------
  // One class per parameter set, its fields bound by name from the schema's field list.
  py::class_<Params> params(mod, "Params", TSR_RT_LOCAL "tsr_rt::Params: every parameter (docs/parameters.md); "
                                          "default-constructed it is the paper's scenario.");
  params.def(py::init<>());
#define TSR_RT_BIND_FIELD(name, index) params.def_readwrite(#name, &Params::name);
  TSR_RT_PARAMS_FIELDS(TSR_RT_BIND_FIELD)
#undef TSR_RT_BIND_FIELD
  py::list names;
#define TSR_RT_FIELD_NAME(name, index) names.append(#name);
  TSR_RT_PARAMS_FIELDS(TSR_RT_FIELD_NAME)
#undef TSR_RT_FIELD_NAME
  mod.attr("PARAM_FIELDS") = py::tuple(names);
  mod.def("hold_box", [](Params& p, const Vec4d& lower, const Vec4d& upper, double rate) {
    hold_box(p, lower.data(), upper.data(), rate);
  }, py::arg("params"), py::arg("lower"), py::arg("upper"), py::arg("dl_rate_max"),
     "tsr_rt::hold_box: params' box [dl m, tau N m x3] and dl_rate_max [m/s] from doubles, rounded inward "
     "in the float build (every control within them is within these doubles); the values themselves in double.");
  mod.attr("PARAMS_LAYOUT") = TSR_RT_PARAMS_LAYOUT;

  py::enum_<Refusal>(mod, "Refusal", TSR_RT_LOCAL "tsr_rt::Refusal: the kind of rule validate() refused a parameter "
                                     "set by (the C API's tsr_rt_refusal).")
      .value("NONE", Refusal::kNone, "accepted")
      .value("FIELD", Refusal::kField, "one field's own rule (docs/parameters.md)")
      .value("CROSS_FIELD", Refusal::kCrossField, "a rule across fields: nonzero T and lever arm, dl_min <= dl_max, tau_min <= tau_max")
      .value("EQUILIBRIUM", Refusal::kEquilibrium, "sigma_eq is not an equilibrium of the geometry")
      .value("NUMERICAL", Refusal::kNumerical, "the numerical envelope at the equilibrium")
      .value("MODEL", Refusal::kModel, "a build's specialised model folds other parameters, or adaptive is asked");
  mod.def("validate", [](const Params& p, bool check_equilibrium) {
    char msg[512];
    Refusal kind = Refusal::kNone;
    validate(p, msg, sizeof msg, check_equilibrium, &kind);
    return py::make_tuple(kind, std::string(msg));
  }, py::arg("params"), py::arg("check_equilibrium") = true,
     "tsr_rt::validate: (Refusal.NONE, '') if a controller can be built from params, else the kind of "
     "the rule that refuses it and the reason.");
  mod.def("sigma_eq_residual", [](const Params& p) {
    return py::make_tuple(sigma_eq_residual(p), sigma_eq_residual_limit(p));
  }, py::arg("params"), "(|BN0 x R(sigma_eq) T| [N m], the largest validate() accepts).");
  mod.def("pack_params", [](const Params& p) { return Eigen::VectorXd(pack_params(model_params(p)).cast<double>()); },
          py::arg("params"), "The generated model's parameter vector (layout PARAM_LAYOUT) of params.");

  py::class_<Controller>(mod, "Controller", TSR_RT_LOCAL "tsr_rt::Controller")
      .def(py::init<const Params&>(), py::arg("params"))
      // step/feedback: (u, StepInfo); see control_call.
      .def("step", [](Controller& c, const py::handle& s, const py::handle& w, bool check_finite) {
        return control_call(c, &Controller::step, s, w, check_finite);
      }, py::arg("sigma"), py::arg("omega"), py::arg("check_finite") = true,
         "check_finite = False: a non-finite measurement takes the C++ path (status 4, safe control).")
      .def("feedback", [](Controller& c, const py::handle& s, const py::handle& w, bool check_finite) {
        return control_call(c, &Controller::feedback, s, w, check_finite);
      }, py::arg("sigma"), py::arg("omega"), py::arg("check_finite") = true)
      .def("step_predicted", [](Controller& c) { return predicted_call(c, &Controller::step_predicted); },
           "Controller::step_predicted: (u, StepInfo) of a sample with no measurement.")
      .def("feedback_predicted", [](Controller& c) { return predicted_call(c, &Controller::feedback_predicted); },
           "Controller::feedback_predicted: (u, StepInfo) of a sample with no measurement.")
      .def("prepare", [](Controller& c) {
        StepInfo info; c.prepare(&info); return info.prepare_time;
      })
      .def("reset", [](Controller& c, const py::handle& u) { c.reset(real_arg<4>("u_prev", u)); }, py::arg("u_prev"))
      .def("set_tension", [](Controller& c, const Vec3& T) { return c.set_tension(T); })
      .def("set_bounds", [](Controller& c, const py::handle& lower, const py::handle& upper) {
        char msg[512];
        Refusal kind = Refusal::kNone;
        // Non-finite bounds are the validator's to refuse (with its kind), not the reader's.
        const Vec4d lo_d = vector_arg<4>("lower", lower, false), hi_d = vector_arg<4>("upper", upper, false);
        Vec4 lo, hi;
        real_box4(lo_d.data(), hi_d.data(), lo, hi);  // inward in a float build (real_bounds.hpp)
        c.set_bounds(lo, hi, msg, sizeof msg, &kind);
        return py::make_tuple(kind, std::string(msg));
      }, py::arg("lower"), py::arg("upper"),
         "Controller::set_bounds: (Refusal.NONE, '') if applied, else the kind and the reason (nothing changed).")
      .def("snapshot", [](const Controller& c) {
        std::string buf(c.snapshot_size(), '\0');
        c.snapshot(buf.data(), buf.size());
        return py::bytes(buf);
      }, "Controller::snapshot: the instance's state as bytes (restore() takes them).")
      .def("restore", [](Controller& c, const py::bytes& data) {
        const std::string_view v(data);
        char msg[512];
        c.restore(v.data(), v.size(), msg, sizeof msg);
        return std::string(msg);
      }, py::arg("data"), "Controller::restore: '' if restored, else why it was refused (nothing changed).")
      .def_property_readonly("bounds", [](const Controller& c) {
        const Params& p = c.params();
        return py::make_tuple(Vec4(p.dl_min, p.tau_min(0), p.tau_min(1), p.tau_min(2)),
                              Vec4(p.dl_max, p.tau_max(0), p.tau_max(1), p.tau_max(2)));
      }, "(lower, upper) of u in use, from params()")
      .def("measure_tension", [](Controller& c, const py::handle& h) {
        c.measure_tension(real_arg<3>("tension", h));
      }, py::arg("T"), "A tension measurement (3 real numbers, LVLH [N]): set_tension when it differs from "
                       "the current T; malformed or non-finite raises ValueError naming it.")
      .def_property_readonly("sigma_eq", [](const Controller& c) { return Vec3d(c.sigma_eq().cast<double>()); })
      .def("error_state", [](const Controller& c, const py::handle& s, const py::handle& w) {
        return Vec6d(c.error_state(real_arg<3>("sigma", s), real_arg<3>("omega", w)).cast<double>());
      }, py::arg("sigma"), py::arg("omega"))
      .def("plan", [](const Controller& c) {
        Eigen::MatrixXd P(c.params().N, kNu);
        for (int k = 0; k < c.params().N; ++k) P.row(k) = c.plan(k).transpose().cast<double>();
        return P;
      })
      .def("predicted_states", [](Controller& c) -> py::object {
        std::vector<Vec6> x(static_cast<size_t>(c.params().N + 1));
        if (!c.predicted_states(x.data())) return py::none();
        Eigen::MatrixXd X(c.params().N + 1, kNx);
        for (int k = 0; k <= c.params().N; ++k) X.row(k) = x[static_cast<size_t>(k)].transpose().cast<double>();
        return py::cast(X);
      }, "x(0..N) of the last feedback's solution, (N+1, 6) error states; None before one.")
      .def_property_readonly("qp_path", &Controller::qp_path, "1 dense condensed, 2 stagewise")
      .def("last_qp", [](const Controller& c) {
        if (c.qp_path() != 1) throw std::runtime_error("last_qp: the condensed QP exists on the dense path only (qp_path = 1)");
        const int n = c.qp_size();
        using M = Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic>;
        using V = Eigen::Matrix<Real, Eigen::Dynamic, 1>;
        auto vec = [n](const Real* v) { return Eigen::VectorXd(Eigen::Map<const V>(v, n).cast<double>()); };
        return py::make_tuple(Eigen::MatrixXd(Eigen::Map<const M>(c.qp_hessian(), n, n).cast<double>()),
                              vec(c.qp_gradient()), vec(c.qp_lower()), vec(c.qp_upper()), vec(c.qp_solution()));
      }, "(H, g, lb, ub, z) of the QP solved by the last feedback; valid until the next prepare.")
      .def_property_readonly("inertia_estimate", [](const Controller& c) { return Mat3(c.inertia_estimate()); },
                             "J the model uses [kg m^2]: Params.J, or with adaptive the guarded estimate.")
      .def_property_readonly("capture_point_estimate", [](const Controller& c) { return Vec3(c.capture_point_estimate()); },
                             "C the model uses [m, body frame]: Params.C, or with adaptive the guarded estimate.")
      .def_property_readonly("least_squares_estimate", [](const Controller& c) {
        return py::make_tuple(c.estimator().ls_inertia(), c.estimator().ls_capture_point());
      }, "(J [kg m^2], C [m]) of the estimator's least-squares state, before its guards (diagnostics).")
      .def_property_readonly("estimator_covariance", [](const Controller& c) {
        return Eigen::Matrix<double, 9, 9>(c.estimator().covariance().cast<double>());
      }, "9 x 9 covariance of the least-squares estimate in scaled units (J entries over the nominal "
         "J's largest principal moment, then C [m]).")
      .def_property_readonly("estimator_counts", [](const Controller& c) {
        const EstimatorCounts& n = c.estimator().counts();
        py::dict d;
        d["updates"] = n.updates;
        d["not_excited"] = n.not_excited;
        d["rejected"] = n.rejected;
        d["fallbacks"] = n.fallbacks;
        return d;
      }, "Windows that updated, were not excited, were rejected, and guard fallbacks so far.")
      .def_property_readonly("memory_bytes", &Controller::memory_bytes)
      .def_property_readonly("riccati_weight", [](const Controller& c) { return Mat66(c.riccati_weight()); })
      .def_property_readonly("previous_control", [](const Controller& c) { return Vec4(c.previous_control()); });

  mod.def("status_text", [](int s) { return to_string(static_cast<Status>(s)); });
}
