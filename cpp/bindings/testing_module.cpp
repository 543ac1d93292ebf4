// pybind11 bindings for the tests and the bench only: tsr_rt._testing, built with
// -DTSR_RT_PYTHON_TESTING=ON (the README's test command), never in the product wheel. It holds
// the C API driven from Python (so tests compare it with tsr_rt._core), the QP solvers on
// given data, and the replay of a controller's last stagewise QP. Built once per precision:
// tsr_rt._testing_f32 is the same source on the float core (TSR_RT_MODULE names the module,
// TSR_RT_CORE_MODULE the core module whose types it shares); its solvers take and return the
// controller's scalar, and its C API is double at the boundary as in every build.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cstddef>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "tsr_rt/c_params.hpp"
#include "tsr_rt/controller.hpp"
#include "tsr_rt/qp.hpp"
#include "tsr_rt/stagewise_qp.hpp"
#include "tsr_rt/tsr_rt.h"

namespace py = pybind11;
using namespace tsr_rt;

namespace {

// The solvers' arrays hold the controller's scalar (numpy float64 in is converted).
using RowMat = Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using ColMat = Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor>;
using VecX = Eigen::Matrix<Real, Eigen::Dynamic, 1>;

// One tsr_rt_params field from a Python value: a number, or a flat (row-major) list.
void assign_c(const char*, const py::handle& v, double& dst) { dst = v.cast<double>(); }
void assign_c(const char*, const py::handle& v, int& dst) { dst = v.cast<int>(); }
template <std::size_t n>
void assign_c(const char* name, const py::handle& v, double (&dst)[n]) {
  const auto values = v.cast<std::vector<double>>();
  if (values.size() != n) throw std::invalid_argument(std::string(name) + ": wrong size");
  std::copy(values.begin(), values.end(), dst);
}

// tsr_rt_params from Python: straight into the C struct by field name (row-major lists),
// not through Params, so a slip in either conversion shows against the Python binding.
// Missing fields keep their tsr_rt_params_init values.
tsr_rt_params capi_params(const py::dict& fields) {
  tsr_rt_params p;
  tsr_rt_params_init(&p);
  std::size_t used = 0;
#define TSR_RT_C_FIELD(name, index)         \
  if (fields.contains(#name)) {             \
    assign_c(#name, fields[#name], p.name); \
    ++used;                                 \
  }
  TSR_RT_PARAMS_FIELDS(TSR_RT_C_FIELD)
#undef TSR_RT_C_FIELD
  if (used != fields.size()) throw std::invalid_argument("unknown tsr_rt_params field(s)");
  return p;
}

}  // namespace

#if defined(TSR_RT_REAL_FLOAT)
#define TSR_RT_LOCAL py::module_local(),
#else
#define TSR_RT_LOCAL
#endif
#define TSR_RT_STR2(x) #x
#define TSR_RT_STR(x) TSR_RT_STR2(x)

PYBIND11_MODULE(TSR_RT_MODULE, mod) {
  // The Controller, Params and StepInfo types come from the core module of the same precision.
  py::module_::import("tsr_rt." TSR_RT_STR(TSR_RT_CORE_MODULE));
  mod.attr("REAL_BYTES") = static_cast<int>(sizeof(Real));

  // --- QP ----------------------------------------------------------------------------
  py::class_<DenseQp>(mod, "DenseQp", TSR_RT_LOCAL "The dense active-set QP (qp.hpp).")
      .def(py::init<int, int>(), py::arg("n_max"), py::arg("m_max"))
      .def("solve", [](DenseQp& s, const ColMat& H, const VecX& g, const VecX& lb, const VecX& ub,
                       const ColMat& A, const VecX& lbA, const VecX& ubA, bool warm, int max_iter) {
        const int n = static_cast<int>(g.size());
        const int m = static_cast<int>(A.rows());
        if (H.rows() != n || H.cols() != n || lb.size() != n || ub.size() != n ||
            (m > 0 && A.cols() != n) || lbA.size() != m || ubA.size() != m)
          throw std::invalid_argument("DenseQp.solve: inconsistent sizes");
        if (n > s.n_max() || m > s.m_max()) throw std::invalid_argument("DenseQp.solve: over capacity");
        s.settings().max_iter = max_iter;
        VecX z(n);
        const QpStatus st = s.solve(n, m, H.data(), g.data(), lb.data(), ub.data(),
                                    m ? A.data() : nullptr, m ? lbA.data() : nullptr,
                                    m ? ubA.data() : nullptr, z.data(), warm);
        VecX y = Eigen::Map<const VecX>(s.multipliers(), n + m);
        return py::make_tuple(static_cast<int>(st), z, y, s.iterations());
      }, py::arg("H"), py::arg("g"), py::arg("lb"), py::arg("ub"), py::arg("A"), py::arg("lbA"),
         py::arg("ubA"), py::arg("warm_start") = false, py::arg("max_iter") = 1000,
         "Solve min 1/2 z'Hz + g'z s.t. lb<=z<=ub, lbA<=Az<=ubA. Returns (status, z, y, iterations).");
  // The stagewise QP (stagewise_qp.hpp), one problem per call: A (N,6,6), B (N,6,4) and the
  // other per-stage arrays stacked along the first axis (row-major numpy arrays).
  mod.def("stagewise_qp_solve", [](const RowMat& A, const RowMat& B, const RowMat& Q, const RowMat& QN,
                                   const RowMat& R, const RowMat& S, const RowMat& q, const RowMat& r,
                                   const RowMat& lb, const RowMat& ub, const Vec6& x0, const Vec4& p0,
                                   std::optional<VecX> lo, std::optional<VecX> hi,
                                   std::optional<RowMat> c, int max_iter, Real tol, bool warm, int polish_rounds) {
        const int N = static_cast<int>(A.rows() / kNx);
        auto need = [](bool ok) { if (!ok) throw std::invalid_argument("stagewise_qp_solve: inconsistent sizes"); };
        need(N >= 1 && A.rows() == N * kNx && A.cols() == kNx && B.rows() == N * kNx && B.cols() == kNu);
        need(Q.rows() == kNx && Q.cols() == kNx && QN.rows() == kNx && QN.cols() == kNx);
        need(R.rows() == kNu && R.cols() == kNu && S.rows() == kNu && S.cols() == kNu);
        need(q.rows() == N + 1 && q.cols() == kNx && r.rows() == N && r.cols() == kNu);
        need(lb.rows() == N && lb.cols() == kNu && ub.rows() == N && ub.cols() == kNu);
        need(lo.has_value() == hi.has_value() && (!lo || (lo->size() == N && hi->size() == N)));
        need(!c || (c->rows() == N && c->cols() == kNx));
        std::vector<Mat66> Av(N);
        std::vector<Mat64> Bv(N);
        std::vector<Vec6> qv(N + 1), cv(N);
        std::vector<Vec4> rv(N), lbv(N), ubv(N);
        for (int k = 0; k < N; ++k) {
          Av[k] = A.block(k * kNx, 0, kNx, kNx);
          Bv[k] = B.block(k * kNx, 0, kNx, kNu);
          rv[k] = r.row(k).transpose();
          lbv[k] = lb.row(k).transpose();
          ubv[k] = ub.row(k).transpose();
          if (c) cv[k] = c->row(k).transpose();
        }
        for (int k = 0; k <= N; ++k) qv[k] = q.row(k).transpose();
        StagewiseQpData d;
        d.N = N;
        d.A = Av.data();
        d.B = Bv.data();
        d.c = c ? cv.data() : nullptr;
        d.Q = Q;
        d.QN = QN;
        d.R = R;
        d.S = S;
        d.q = qv.data();
        d.r = rv.data();
        d.lb = lbv.data();
        d.ub = ubv.data();
        d.lo = lo ? lo->data() : nullptr;
        d.hi = hi ? hi->data() : nullptr;
        d.x0 = x0;
        d.p0 = p0;
        d.warm = warm;
        StagewiseQp s(N);
        s.settings().max_iter = max_iter;
        s.settings().tol = tol;
        s.settings().polish_rounds = polish_rounds;
        const QpStatus st = s.solve(d);
        RowMat u(N, kNu), x(N + 1, kNx), yb(N, kNu);
        VecX yr(N);
        for (int k = 0; k < N; ++k) {
          u.row(k) = s.u(k).transpose();
          yb.row(k) = s.box_multiplier(k).transpose();
          yr(k) = s.rate_multiplier(k);
        }
        for (int k = 0; k <= N; ++k) x.row(k) = s.x(k).transpose();
        py::dict out;
        out["status"] = static_cast<int>(st);
        out["iterations"] = s.iterations();
        out["u"] = u;
        out["x"] = x;
        out["y_box"] = yb;
        out["y_rate"] = yr;
        return out;
      }, py::arg("A"), py::arg("B"), py::arg("Q"), py::arg("QN"), py::arg("R"), py::arg("S"), py::arg("q"),
         py::arg("r"), py::arg("lb"), py::arg("ub"), py::arg("x0"), py::arg("p0"), py::arg("lo") = py::none(),
         py::arg("hi") = py::none(), py::arg("c") = py::none(), py::arg("max_iter") = 100,
         py::arg("tol") = Precision::kIpTol, py::arg("warm") = false, py::arg("polish_rounds") = StagewiseQpSettings{}.polish_rounds,
         "The stagewise QP of stagewise_qp.hpp (A, B stacked (6N, 6), (6N, 4); q (N+1, 6); r, lb, ub "
         "(N, 4); lo, hi (N) or None); warm: try the zero step's active set first; polish_rounds: "
         "0 turns the active-set polish off. Returns a dict: status, iterations, u, x, y_box, y_rate.");
#if !defined(TSR_RT_REAL_FLOAT)  // the float core's Controller is local to _core_f32, out of reach here
  mod.def("stagewise_qp", [](const Controller& c) {
    // The last feedback()'s stagewise QP as stagewise_qp_solve's keyword arguments.
    if (c.qp_path() != 2) throw std::invalid_argument("stagewise_qp: the controller is on the dense path");
    const StagewiseQpData& d = c.stagewise_qp();
    const int N = d.N;
    RowMat A(N * kNx, kNx), B(N * kNx, kNu), q = RowMat::Zero(N + 1, kNx), r = RowMat::Zero(N, kNu);
    RowMat lb(N, kNu), ub(N, kNu), cm = RowMat::Zero(N, kNx);
    const Real inf = std::numeric_limits<Real>::infinity();
    for (int k = 0; k < N; ++k) {
      A.block(k * kNx, 0, kNx, kNx) = d.A[k];
      B.block(k * kNx, 0, kNx, kNu) = d.B[k];
      if (d.r) r.row(k) = d.r[k].transpose();
      const Vec4 lo_k = d.lb ? d.lb[k] : Vec4::Constant(-inf), hi_k = d.ub ? d.ub[k] : Vec4::Constant(inf);
      lb.row(k) = lo_k.transpose();
      ub.row(k) = hi_k.transpose();
      if (d.c) cm.row(k) = d.c[k].transpose();
    }
    if (d.q)
      for (int k = 0; k <= N; ++k) q.row(k) = d.q[k].transpose();
    py::dict out;
    out["A"] = A; out["B"] = B; out["Q"] = RowMat(d.Q); out["QN"] = RowMat(d.QN); out["R"] = RowMat(d.R);
    out["S"] = RowMat(d.S); out["q"] = q; out["r"] = r; out["lb"] = lb; out["ub"] = ub;
    out["x0"] = Vec6(d.x0); out["p0"] = Vec4(d.p0); out["warm"] = d.warm;
    if (d.lo) {
      out["lo"] = VecX(Eigen::Map<const VecX>(d.lo, N));
      out["hi"] = VecX(Eigen::Map<const VecX>(d.hi, N));
    }
    if (d.c) out["c"] = cm;
    return out;
  }, py::arg("controller"),
      "The last feedback()'s stagewise QP of a _core.Controller, as stagewise_qp_solve's keyword arguments.");
#endif

  // --- the C API, driven from Python so tests can compare it with tsr_rt._core ----------
  struct CApi {
    tsr_rt_controller* c = nullptr;
    std::unique_ptr<std::max_align_t[]> buffer;  // caller_buffer=True: the memory create_in used
    std::size_t buffer_bytes = 0;
    ~CApi() { tsr_rt_destroy(c); }  // runs before `buffer` is released
  };
  py::class_<CApi>(mod, "CApiController", TSR_RT_LOCAL "A controller made through the C API.")
      .def(py::init([](const py::dict& fields, bool caller_buffer) {
             const tsr_rt_params p = capi_params(fields);
             auto h = std::make_unique<CApi>();
             char msg[512];  // the longest refusals (sigma_eq, control authority) pass 256
             tsr_rt_status st;
             if (caller_buffer) {
               const std::size_t need = tsr_rt_memsize(&p);
               const std::size_t units = (need + sizeof(std::max_align_t) - 1) / sizeof(std::max_align_t);
               h->buffer.reset(new std::max_align_t[units > 0 ? units : 1]);
               h->buffer_bytes = need;
               st = tsr_rt_create_in(&p, h->buffer.get(), need, &h->c, msg, static_cast<int>(sizeof msg));
             } else {
               st = tsr_rt_create(&p, &h->c, msg, static_cast<int>(sizeof msg));
             }
             if (st != TSR_RT_OK) throw std::invalid_argument(std::string(tsr_rt_status_string(st)) + ": " + msg);
             return h;
           }), py::arg("fields") = py::dict(), py::arg("caller_buffer") = false,
           "A controller made through the C API from tsr_rt_params fields (row-major matrices); "
           "missing fields keep their tsr_rt_params_init values. caller_buffer: made by "
           "tsr_rt_create_in in a buffer of tsr_rt_memsize bytes held here, else by tsr_rt_create.")
      .def("step", [](CApi& h, const Vec3d& s, const Vec3d& w) {
        double u[4];
        tsr_rt_info info;
        const int st = tsr_rt_step(h.c, s.data(), w.data(), u, &info);
        return py::make_tuple(Vec4d(Eigen::Map<const Vec4d>(u)), st);
      })
      .def_property_readonly("footprint", [](const CApi& h) { return tsr_rt_footprint(h.c); })
      .def_property_readonly("in_caller_buffer", [](const CApi& h) {
        return h.buffer != nullptr && static_cast<const void*>(h.c) == static_cast<const void*>(h.buffer.get());
      }, "True if the instance starts the buffer held here (tsr_rt_create_in).");

  mod.def("capi_memsize", [](const py::dict& fields) {
    const tsr_rt_params p = capi_params(fields);
    return tsr_rt_memsize(&p);
  }, py::arg("fields") = py::dict(), "tsr_rt_memsize of tsr_rt_params fields (0: invalid).");
  mod.def("capi_validate", [](const py::dict& fields) {
    const tsr_rt_params p = capi_params(fields);
    char msg[512];
    const int kind = tsr_rt_validate(&p, msg, static_cast<int>(sizeof msg));
    return py::make_tuple(kind, std::string(msg));
  }, py::arg("fields") = py::dict(), "tsr_rt_validate of tsr_rt_params fields: (tsr_rt_refusal code, message).");
  mod.def("capi_create_in", [](const py::dict& fields, std::size_t offset, std::size_t size, int msg_len) {
    // tsr_rt_create_in at buffer + offset with `size` bytes; the instance, if made, is destroyed
    // again. Returns (status, out is NULL after the call, message).
    const tsr_rt_params p = capi_params(fields);
    const std::size_t need = tsr_rt_memsize(&p);
    const std::size_t units = (std::max(need, size) + offset) / sizeof(std::max_align_t) + 2;
    std::unique_ptr<std::max_align_t[]> buf(new std::max_align_t[units]);
    auto* c = reinterpret_cast<tsr_rt_controller*>(buf.get());  // not NULL: create_in must overwrite it
    std::vector<char> msg(static_cast<std::size_t>(std::max(msg_len, 1)), 'x');
    const int st = tsr_rt_create_in(&p, reinterpret_cast<unsigned char*>(buf.get()) + offset, size, &c,
                                    msg.data(), msg_len);
    const bool out_null = c == nullptr;
    if (st == TSR_RT_OK) tsr_rt_destroy(c);
    return py::make_tuple(st, out_null, msg_len > 0 ? std::string(msg.data()) : std::string());
  }, py::arg("fields"), py::arg("offset"), py::arg("size"), py::arg("msg_len") = 256);
  mod.def("capi_equilibrium", [](const Vec3d& C, double alpha, double beta, double l0, const Vec3d& T,
                                 std::optional<Vec3d> reference) {
    Vec3d out = Vec3d::Constant(std::numeric_limits<double>::quiet_NaN());
    const int st = tsr_rt_equilibrium(C.data(), alpha, beta, l0, T.data(),
                                      reference ? reference->data() : nullptr, out.data());
    return py::make_tuple(st, out);
  }, py::arg("C"), py::arg("alpha"), py::arg("beta"), py::arg("l0"), py::arg("T"),
     py::arg("reference") = py::none(), "tsr_rt_equilibrium: (status, sigma_eq; NaN where not written).");
  mod.def("capi_status_string", [](int s) { return std::string(tsr_rt_status_string(s)); });

}
