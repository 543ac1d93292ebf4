// The C API (tsr_rt.h) over tsr_rt::Controller.
#include "tsr_rt/tsr_rt.h"

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <new>
#include <optional>

#include "tsr_rt/arena.hpp"
#include "tsr_rt/clock.hpp"
#include "tsr_rt/controller.hpp"
#include "tsr_rt/equilibrium.hpp"
#include "tsr_rt/format.hpp"
#include "tsr_rt/model.hpp"
#include "tsr_rt/c_params.hpp"
#include "tsr_rt/real_bounds.hpp"
#include "tsr_rt/validate.hpp"

// One instance: this object at the start of its block, then every buffer of the controller
// (tsr_rt::Controller laid out in the same Arena).
struct tsr_rt_controller {
  tsr_rt_controller(const tsr_rt::ValidParams& p, tsr_rt::Arena& arena) noexcept : ctrl(p, arena) {}
  tsr_rt::Controller ctrl;
  void* block = nullptr;  // made by tsr_rt_create: the malloc'd block tsr_rt_destroy frees
};

// The C status codes are the C++ ones, cast across the boundary: they must stay equal.
static_assert(TSR_RT_OK == static_cast<int>(tsr_rt::Status::kOk), "status code");
static_assert(TSR_RT_QP_ITERATION_LIMIT == static_cast<int>(tsr_rt::Status::kQpIterationLimit), "status code");
static_assert(TSR_RT_QP_INFEASIBLE == static_cast<int>(tsr_rt::Status::kQpInfeasible), "status code");
static_assert(TSR_RT_QP_NUMERICAL_FAILURE == static_cast<int>(tsr_rt::Status::kQpNumericalFailure), "status code");
static_assert(TSR_RT_INVALID_MEASUREMENT == static_cast<int>(tsr_rt::Status::kInvalidMeasurement), "status code");
static_assert(TSR_RT_NOT_CONVERGED == static_cast<int>(tsr_rt::Status::kNotConverged), "status code");
static_assert(TSR_RT_PREDICTED == static_cast<int>(tsr_rt::Status::kPredicted), "status code");
static_assert(TSR_RT_NAVIGATION_LOST == static_cast<int>(tsr_rt::Status::kNavigationLost), "status code");
static_assert(TSR_RT_TENSION_STALE == static_cast<int>(tsr_rt::Status::kTensionStale), "status code");
// tsr_rt_info.qp_status codes as tsr_rt.h documents them.
static_assert(static_cast<int>(tsr_rt::QpStatus::kOptimal) == 0, "qp_status 0 optimal");
static_assert(static_cast<int>(tsr_rt::QpStatus::kIterationLimit) == 1, "qp_status 1 iteration limit");
static_assert(static_cast<int>(tsr_rt::QpStatus::kInfeasible) == 2, "qp_status 2 infeasible");
static_assert(static_cast<int>(tsr_rt::QpStatus::kNumericalFailure) == 3, "qp_status 3 numerical");
static_assert(static_cast<int>(tsr_rt::QpStatus::kInvalidInput) == 4, "qp_status 4 invalid input");
// tsr_rt_refusal codes are the C++ validator's, cast across the boundary (STRUCT is the C API's own).
static_assert(TSR_RT_REFUSAL_NONE == static_cast<int>(tsr_rt::Refusal::kNone), "refusal code");
static_assert(TSR_RT_REFUSAL_FIELD == static_cast<int>(tsr_rt::Refusal::kField), "refusal code");
static_assert(TSR_RT_REFUSAL_CROSS_FIELD == static_cast<int>(tsr_rt::Refusal::kCrossField), "refusal code");
static_assert(TSR_RT_REFUSAL_EQUILIBRIUM == static_cast<int>(tsr_rt::Refusal::kEquilibrium), "refusal code");
static_assert(TSR_RT_REFUSAL_NUMERICAL == static_cast<int>(tsr_rt::Refusal::kNumerical), "refusal code");
static_assert(TSR_RT_REFUSAL_MODEL == static_cast<int>(tsr_rt::Refusal::kModel), "refusal code");
// The buffer alignment the header promises is the one the layout needs (on every target:
// tsr_rt_create aligns within its malloc'd block where malloc aligns to less).
static_assert(TSR_RT_BUFFER_ALIGNMENT == tsr_rt::Arena::kAlignment, "buffer alignment");
static_assert(alignof(tsr_rt_controller) <= tsr_rt::Arena::kAlignment, "instance alignment");

namespace {

using namespace tsr_rt;

// n doubles of the caller's as the controller's scalar: the one conversion on the way in. A
// float build checks finiteness after it, so a double beyond float's range reads as inf and
// is refused like one, and no double arithmetic is left on a single-precision FPU.
template <int n>
Eigen::Matrix<Real, n, 1> real_in(const double* a) noexcept {
  Eigen::Matrix<Real, n, 1> v;
  for (int i = 0; i < n; ++i) v(i) = static_cast<Real>(a[i]);
  return v;
}

template <int n>
bool finite(const double* a) noexcept {
  return real_in<n>(a).allFinite();
}

void write_msg(char* msg, int len, const char* text) noexcept {
  if (len > 0) copy_message(msg, static_cast<std::size_t>(len), text);
}

// C fields to C++ and back, one overload per kind; matrices are row-major in C.
template <int R, int C>
void from_c(const double* a, Eigen::Matrix<Real, R, C>& m) noexcept {
  for (int i = 0; i < R; ++i)
    for (int j = 0; j < C; ++j) m(i, j) = static_cast<Real>(a[i * C + j]);
}
void from_c(double a, Real& v) noexcept { v = static_cast<Real>(a); }
void from_c(int a, int& v) noexcept { v = a; }
void from_c(int a, bool& v) noexcept { v = a != 0; }

template <int R, int C>
void to_c(const Eigen::Matrix<Real, R, C>& m, double* a) noexcept {
  for (int i = 0; i < R; ++i)
    for (int j = 0; j < C; ++j) a[i * C + j] = static_cast<double>(m(i, j));
}
void to_c(Real v, double& a) noexcept { a = static_cast<double>(v); }
void to_c(int v, int& a) noexcept { a = v; }
void to_c(bool v, int& a) noexcept { a = v ? 1 : 0; }

}  // namespace

namespace tsr_rt {

Params from_c_params(const tsr_rt_params& c) noexcept {
  Params p;
#define TSR_RT_FROM_C(name, index) from_c(c.name, p.name);
  TSR_RT_PARAMS_FIELDS(TSR_RT_FROM_C)
#undef TSR_RT_FROM_C
  const double lower[4] = {c.dl_min, c.tau_min[0], c.tau_min[1], c.tau_min[2]};
  const double upper[4] = {c.dl_max, c.tau_max[0], c.tau_max[1], c.tau_max[2]};
  hold_box(p, lower, upper, c.dl_rate_max);
  return p;
}

void to_c_params(const Params& p, tsr_rt_params* c) noexcept {
  std::memset(c, 0, sizeof(*c));
  c->struct_size = static_cast<unsigned int>(sizeof(tsr_rt_params));
  c->layout = TSR_RT_PARAMS_LAYOUT;
#define TSR_RT_TO_C(name, index) to_c(p.name, c->name);
  TSR_RT_PARAMS_FIELDS(TSR_RT_TO_C)
#undef TSR_RT_TO_C
}

}  // namespace tsr_rt

namespace {

// *p as validated C++ parameters (out), if it was made by this library's tsr_rt_params_init
// (its struct_size and layout) and passes the validator; else the kind of refusal, with the
// reason in msg (out is then empty). This is the one validation of a create: the sizing pass
// and the instance take `out` as it is. The caller has checked p for NULL. Allocates nothing.
tsr_rt_refusal check_params(const tsr_rt_params& c, char* msg, int msg_len, std::optional<ValidParams>& out) noexcept {
  if (c.struct_size != sizeof(tsr_rt_params) || c.layout != TSR_RT_PARAMS_LAYOUT) {
    if (msg != nullptr && msg_len > 0)
      print_message(msg, static_cast<size_t>(msg_len),
                    "tsr_rt_params was not made by this library's tsr_rt_params_init (struct_size %u, "
                    "layout 0x%08x; this library has %u, 0x%08x): rebuild against its tsr_rt_params.h",
                    c.struct_size, c.layout, static_cast<unsigned>(sizeof(tsr_rt_params)), TSR_RT_PARAMS_LAYOUT);
    return TSR_RT_REFUSAL_STRUCT;
  }
  Refusal kind = Refusal::kNone;
  out = ValidParams::make(from_c_params(c), msg, msg_len > 0 ? static_cast<size_t>(msg_len) : 0, &kind);
  return static_cast<tsr_rt_refusal>(kind);
}

// Bytes of one instance: the tsr_rt_controller, then the controller's buffers, in the order
// build_in lays them out. Allocates nothing, solves no Riccati equation.
std::size_t instance_bytes(const ValidParams& p) noexcept {
  Arena sizing;
  sizing.take(sizeof(tsr_rt_controller), alignof(tsr_rt_controller));
  const std::size_t own = sizing.used();
  return own + Controller::required_bytes(p);
}

// The instance laid out in buffer (size bytes, aligned), need = instance_bytes(p) as the
// caller computed it; *out (out) the instance, or untouched on failure, when msg says why.
tsr_rt_status build_in(const ValidParams& p, std::size_t need, void* buffer, size_t size, tsr_rt_controller** out,
                       char* msg, int msg_len) noexcept {
  if (size < need) {
    char text[128];
    print_message(text, sizeof text, "buffer too small: %zu bytes needed (tsr_rt_memsize), %zu given", need, size);
    write_msg(msg, msg_len, text);
    return TSR_RT_BUFFER_TOO_SMALL;
  }
  Arena arena(buffer, size);
  void* slot = arena.take(sizeof(tsr_rt_controller), alignof(tsr_rt_controller));
  tsr_rt_controller* c = ::new (slot) tsr_rt_controller(p, arena);
  if (c->ctrl.build_error() != BuildError::kNone) {
    // Accepted by the validator, refused by the build (a Riccati equation with no usable
    // solution; the arena cannot run out, it was sized above).
    char text[160];
    print_message(text, sizeof text, "tsr_rt::Controller: %s", to_string(c->ctrl.build_error()));
    write_msg(msg, msg_len, text);
    c->~tsr_rt_controller();
    return TSR_RT_INVALID_PARAMS;
  }
  *out = c;
  write_msg(msg, msg_len, "");
  return TSR_RT_OK;
}

void to_info(const StepInfo& s, tsr_rt_info* out) {
  if (out == nullptr) return;
  out->status = static_cast<int>(s.status);
  out->qp_status = static_cast<int>(s.qp_status);
  out->qp_iterations = s.qp_iterations;
  out->sqp_iterations = s.sqp_iterations;
  out->relinearized = s.relinearized ? 1 : 0;
  out->clipped = s.clipped ? 1 : 0;
  out->slack = s.slack ? 1 : 0;
  out->predicted = s.predicted;
  out->tension_stale = s.tension_stale ? 1 : 0;
  out->tension_age = static_cast<double>(s.tension_age);
  out->cost = static_cast<double>(s.cost);
  out->prepare_time = static_cast<double>(s.prepare_time);
  out->feedback_time = static_cast<double>(s.feedback_time);
  for (int i = 0; i < 6; ++i) out->x[i] = static_cast<double>(s.x(i));
}

// feedback_predicted or step_predicted behind the C API's checks and conversions.
tsr_rt_status predicted_call(tsr_rt_controller* c, Status (Controller::*f)(Vec4&, StepInfo&) noexcept, double u[4],
                             tsr_rt_info* info) {
  if (c == nullptr || u == nullptr) return TSR_RT_INVALID_ARGUMENT;
  Vec4 uo;
  StepInfo si;
  const Status s = (c->ctrl.*f)(uo, si);
  for (int i = 0; i < 4; ++i) u[i] = static_cast<double>(uo(i));
  to_info(si, info);
  return static_cast<tsr_rt_status>(s);
}

}  // namespace

extern "C" {

void tsr_rt_params_init(tsr_rt_params* p) {
  if (p != nullptr) to_c_params(Params{}, p);
}

tsr_rt_refusal tsr_rt_validate(const tsr_rt_params* p, char* msg, int msg_len) {
  if (p == nullptr) {
    write_msg(msg, msg_len, "p is NULL");
    return TSR_RT_REFUSAL_STRUCT;
  }
  std::optional<ValidParams> valid;
  return check_params(*p, msg, msg_len, valid);
}

size_t tsr_rt_memsize(const tsr_rt_params* p) {
  if (p == nullptr) return 0;
  std::optional<ValidParams> valid;
  if (check_params(*p, nullptr, 0, valid) != TSR_RT_REFUSAL_NONE) return 0;
  return instance_bytes(*valid);
}

tsr_rt_status tsr_rt_create_in(const tsr_rt_params* p, void* buffer, size_t size, tsr_rt_controller** out,
                               char* msg, int msg_len) {
  if (out == nullptr) return TSR_RT_INVALID_ARGUMENT;
  *out = nullptr;
  if (p == nullptr || buffer == nullptr) {
    write_msg(msg, msg_len, p == nullptr ? "p is NULL" : "buffer is NULL");
    return TSR_RT_INVALID_ARGUMENT;
  }
  if (!Arena::aligned(buffer)) {
    char text[96];
    print_message(text, sizeof text, "buffer is not aligned to %d bytes (TSR_RT_BUFFER_ALIGNMENT)",
                  TSR_RT_BUFFER_ALIGNMENT);
    write_msg(msg, msg_len, text);
    return TSR_RT_BUFFER_MISALIGNED;
  }
  std::optional<ValidParams> valid;
  if (check_params(*p, msg, msg_len, valid) != TSR_RT_REFUSAL_NONE) return TSR_RT_INVALID_PARAMS;  // before any layout
  return build_in(*valid, instance_bytes(*valid), buffer, size, out, msg, msg_len);
}

tsr_rt_status tsr_rt_create(const tsr_rt_params* p, tsr_rt_controller** out, char* msg, int msg_len) {
  if (out == nullptr) return TSR_RT_INVALID_ARGUMENT;
  *out = nullptr;
  if (p == nullptr) return TSR_RT_INVALID_ARGUMENT;
  std::optional<ValidParams> valid;
  if (check_params(*p, msg, msg_len, valid) != TSR_RT_REFUSAL_NONE) return TSR_RT_INVALID_PARAMS;
  const std::size_t need = instance_bytes(*valid);
  // malloc aligns to alignof(max_align_t), 8 on 32-bit ARM: ask for the slack to reach the
  // next TSR_RT_BUFFER_ALIGNMENT boundary inside the block.
  const std::size_t slack = Arena::kAlignment - 1;
  void* block = std::malloc(need + slack);
  if (block == nullptr) {
    write_msg(msg, msg_len, "out of memory");
    return TSR_RT_OUT_OF_MEMORY;
  }
  const std::uintptr_t at = reinterpret_cast<std::uintptr_t>(block);
  void* aligned = static_cast<unsigned char*>(block) + (Arena::kAlignment - at % Arena::kAlignment) % Arena::kAlignment;
  const tsr_rt_status s = build_in(*valid, need, aligned, need, out, msg, msg_len);
  if (s != TSR_RT_OK) {
    std::free(block);
    return s;
  }
  (*out)->block = block;
  return TSR_RT_OK;
}

void tsr_rt_destroy(tsr_rt_controller* c) {
  if (c == nullptr) return;
  void* block = c->block;
  c->~tsr_rt_controller();
  std::free(block);  // null for an instance in the caller's buffer
}

tsr_rt_status tsr_rt_feedback(tsr_rt_controller* c, const double sigma[3], const double omega[3],
                              double u[4], tsr_rt_info* info) {
  if (c == nullptr || sigma == nullptr || omega == nullptr || u == nullptr) return TSR_RT_INVALID_ARGUMENT;
  Vec4 uo;
  StepInfo si;
  const Status s = c->ctrl.feedback(real_in<3>(sigma), real_in<3>(omega), uo, si);
  for (int i = 0; i < 4; ++i) u[i] = static_cast<double>(uo(i));
  to_info(si, info);
  return static_cast<tsr_rt_status>(s);
}

tsr_rt_status tsr_rt_feedback_predicted(tsr_rt_controller* c, double u[4], tsr_rt_info* info) {
  return predicted_call(c, &Controller::feedback_predicted, u, info);
}

tsr_rt_status tsr_rt_step_predicted(tsr_rt_controller* c, double u[4], tsr_rt_info* info) {
  return predicted_call(c, &Controller::step_predicted, u, info);
}

tsr_rt_status tsr_rt_prepare(tsr_rt_controller* c, tsr_rt_info* info) {
  if (c == nullptr) return TSR_RT_INVALID_ARGUMENT;
  StepInfo si;
  const Status s = c->ctrl.prepare(&si);
  if (info != nullptr) info->prepare_time = static_cast<double>(si.prepare_time);
  return static_cast<tsr_rt_status>(s);
}

tsr_rt_status tsr_rt_step(tsr_rt_controller* c, const double sigma[3], const double omega[3],
                          double u[4], tsr_rt_info* info) {
  if (c == nullptr || sigma == nullptr || omega == nullptr || u == nullptr) return TSR_RT_INVALID_ARGUMENT;
  Vec4 uo;
  StepInfo si;
  const Status s = c->ctrl.step(real_in<3>(sigma), real_in<3>(omega), uo, si);
  for (int i = 0; i < 4; ++i) u[i] = static_cast<double>(uo(i));
  to_info(si, info);
  return static_cast<tsr_rt_status>(s);
}

tsr_rt_status tsr_rt_reset(tsr_rt_controller* c, const double u_prev[4]) {
  if (c == nullptr) return TSR_RT_INVALID_ARGUMENT;
  if (u_prev != nullptr && !finite<4>(u_prev)) return TSR_RT_INVALID_ARGUMENT;
  c->ctrl.reset(u_prev ? real_in<4>(u_prev) : Vec4::Zero());
  return TSR_RT_OK;
}

tsr_rt_status tsr_rt_set_tension(tsr_rt_controller* c, const double T[3]) {
  if (c == nullptr || T == nullptr || !finite<3>(T)) return TSR_RT_INVALID_ARGUMENT;
  c->ctrl.set_tension(real_in<3>(T));
  return TSR_RT_OK;
}

tsr_rt_status tsr_rt_set_bounds(tsr_rt_controller* c, const double lower[4], const double upper[4], char* msg,
                                int msg_len) {
  if (c == nullptr || lower == nullptr || upper == nullptr) {
    write_msg(msg, msg_len, "c, lower or upper is NULL");
    return TSR_RT_INVALID_ARGUMENT;
  }
  Vec4 lo, hi;
  real_box4(lower, upper, lo, hi);
  const bool ok = c->ctrl.set_bounds(lo, hi,
                                     msg_len > 0 ? msg : nullptr, msg_len > 0 ? static_cast<std::size_t>(msg_len) : 0);
  if (ok) write_msg(msg, msg_len, "");
  return ok ? TSR_RT_OK : TSR_RT_INVALID_PARAMS;
}

size_t tsr_rt_snapshot_size(const tsr_rt_controller* c) { return c == nullptr ? 0 : c->ctrl.snapshot_size(); }

tsr_rt_status tsr_rt_snapshot(const tsr_rt_controller* c, void* buf, size_t size) {
  if (c == nullptr || buf == nullptr) return TSR_RT_INVALID_ARGUMENT;
  return c->ctrl.snapshot(buf, size) ? TSR_RT_OK : TSR_RT_BUFFER_TOO_SMALL;
}

tsr_rt_status tsr_rt_restore(tsr_rt_controller* c, const void* buf, size_t size, char* msg, int msg_len) {
  if (c == nullptr || buf == nullptr) {
    write_msg(msg, msg_len, "c or buf is NULL");
    return TSR_RT_INVALID_ARGUMENT;
  }
  return c->ctrl.restore(buf, size, msg_len > 0 ? msg : nullptr, msg_len > 0 ? static_cast<std::size_t>(msg_len) : 0)
             ? TSR_RT_OK
             : TSR_RT_INVALID_SNAPSHOT;
}

tsr_rt_status tsr_rt_measure_tension(tsr_rt_controller* c, const double T[3]) {
  if (c == nullptr || T == nullptr) return TSR_RT_INVALID_ARGUMENT;
  return c->ctrl.measure_tension(real_in<3>(T)) ? TSR_RT_OK : TSR_RT_INVALID_ARGUMENT;
}

tsr_rt_status tsr_rt_sigma_eq(const tsr_rt_controller* c, double sigma_eq[3]) {
  if (c == nullptr || sigma_eq == nullptr) return TSR_RT_INVALID_ARGUMENT;
  const Vec3& s = c->ctrl.sigma_eq();
  for (int i = 0; i < 3; ++i) sigma_eq[i] = static_cast<double>(s(i));
  return TSR_RT_OK;
}

const char* tsr_rt_status_string(int s) {
  // An int, not the enum: a C caller may pass any value, and an out-of-range value held in
  // the C++ enum type would be undefined.
  switch (s) {
    case TSR_RT_OK:
    case TSR_RT_QP_ITERATION_LIMIT:
    case TSR_RT_QP_INFEASIBLE:
    case TSR_RT_QP_NUMERICAL_FAILURE:
    case TSR_RT_INVALID_MEASUREMENT:
    case TSR_RT_NOT_CONVERGED:
    case TSR_RT_PREDICTED:
    case TSR_RT_NAVIGATION_LOST:
    case TSR_RT_TENSION_STALE: return to_string(static_cast<Status>(s));
    case TSR_RT_INVALID_ARGUMENT: return "invalid argument";
    case TSR_RT_INVALID_PARAMS: return "invalid parameters";
    case TSR_RT_OUT_OF_MEMORY: return "out of memory";
    case TSR_RT_BUFFER_TOO_SMALL: return "buffer too small";
    case TSR_RT_BUFFER_MISALIGNED: return "buffer misaligned";
    case TSR_RT_INVALID_SNAPSHOT: return "invalid snapshot";
    default: return "unknown status";
  }
}

unsigned long tsr_rt_footprint(const tsr_rt_controller* c) {
  if (c == nullptr) return 0;
  return static_cast<unsigned long>(sizeof(tsr_rt_controller) - sizeof(Controller) + c->ctrl.memory_bytes());
}

tsr_rt_status tsr_rt_equilibrium(const double C[3], double alpha, double beta, double l0, const double T[3],
                                 const double reference[3], double sigma_eq_out[3]) {
  if (C == nullptr || T == nullptr || sigma_eq_out == nullptr) return TSR_RT_INVALID_ARGUMENT;
  const double angles[3] = {alpha, beta, l0};
  if (!finite<3>(C) || !finite<3>(T) || !finite<3>(angles) || (reference != nullptr && !finite<3>(reference)))
    return TSR_RT_INVALID_ARGUMENT;
  const Vec3 a = real_in<3>(angles);
  const Vec3 arm = real_in<3>(C) + a(2) * tm_axis(a(0), a(1));
  const Vec3 ref = reference != nullptr ? real_in<3>(reference) : Vec3::Zero();
  const Vec3 tension = real_in<3>(T);
  Vec3 sigma;
  if (!equilibrium(arm, tension, ref, 0, sigma)) return TSR_RT_INVALID_ARGUMENT;
  for (int i = 0; i < 3; ++i) sigma_eq_out[i] = static_cast<double>(sigma(i));
  return TSR_RT_OK;
}

const char* tsr_rt_version(void) { return TSR_RT_VERSION_STRING; }

size_t tsr_rt_real_bytes(void) { return sizeof(tsr_rt::Real); }

void tsr_rt_set_clock(double (*now)(void)) { tsr_rt::set_clock(now); }

}  // extern "C"
