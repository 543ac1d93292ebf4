// The C API (tsr_rt.h) over tsr_rt::Controller.
#include "tsr_rt/tsr_rt.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <new>
#include <stdexcept>

#include "tsr_rt/arena.hpp"
#include "tsr_rt/controller.hpp"
#include "tsr_rt/equilibrium.hpp"
#include "tsr_rt/model.hpp"
#include "tsr_rt/paper.hpp"

// One instance: this object at the start of its block, then every buffer of the controller
// (tsr_rt::Controller laid out in the same Arena).
struct tsr_rt_controller {
  tsr_rt_controller(const tsr_rt::ControllerConfig& cfg, tsr_rt::Arena& arena) : ctrl(cfg, arena) {}
  tsr_rt::Controller ctrl;
  bool owns_block = false;  // made by tsr_rt_create: tsr_rt_destroy frees the block (this object)
};

// The C status codes are the C++ ones, cast across the boundary: they must stay equal.
static_assert(TSR_RT_OK == static_cast<int>(tsr_rt::Status::kOk), "status code");
static_assert(TSR_RT_QP_ITERATION_LIMIT == static_cast<int>(tsr_rt::Status::kQpIterationLimit), "status code");
static_assert(TSR_RT_QP_INFEASIBLE == static_cast<int>(tsr_rt::Status::kQpInfeasible), "status code");
static_assert(TSR_RT_QP_NUMERICAL_FAILURE == static_cast<int>(tsr_rt::Status::kQpNumericalFailure), "status code");
static_assert(TSR_RT_INVALID_MEASUREMENT == static_cast<int>(tsr_rt::Status::kInvalidMeasurement), "status code");
static_assert(TSR_RT_NOT_CONVERGED == static_cast<int>(tsr_rt::Status::kNotConverged), "status code");
// tsr_rt_info.qp_status codes as tsr_rt.h documents them.
static_assert(static_cast<int>(tsr_rt::QpStatus::kOptimal) == 0, "qp_status 0 optimal");
static_assert(static_cast<int>(tsr_rt::QpStatus::kIterationLimit) == 1, "qp_status 1 iteration limit");
static_assert(static_cast<int>(tsr_rt::QpStatus::kInfeasible) == 2, "qp_status 2 infeasible");
static_assert(static_cast<int>(tsr_rt::QpStatus::kNumericalFailure) == 3, "qp_status 3 numerical");
static_assert(static_cast<int>(tsr_rt::QpStatus::kInvalidInput) == 4, "qp_status 4 invalid input");
// The buffer alignment the header promises is the one the layout needs, and malloc gives it.
static_assert(TSR_RT_BUFFER_ALIGNMENT == tsr_rt::Arena::kAlignment, "buffer alignment");
static_assert(alignof(tsr_rt_controller) <= tsr_rt::Arena::kAlignment, "instance alignment");
static_assert(alignof(std::max_align_t) >= tsr_rt::Arena::kAlignment, "malloc alignment");

namespace {

using namespace tsr_rt;

bool finite(const double* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

void write_msg(char* msg, int len, const char* text) {
  if (msg == nullptr || len <= 0) return;
  std::strncpy(msg, text, static_cast<size_t>(len) - 1);
  msg[len - 1] = '\0';
}

ControllerConfig to_config(const tsr_rt_params& p) {
  ControllerConfig c;
  c.model.J = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(p.J);
  c.model.C = Eigen::Map<const Vec3>(p.C);
  c.model.alpha = p.alpha;
  c.model.beta = p.beta;
  c.model.l0 = p.l0;
  c.model.T = Eigen::Map<const Vec3>(p.T);
  c.model.sigma_eq = Eigen::Map<const Vec3>(p.sigma_eq);
  c.model.dT = p.dT;
  c.model.m = p.m;
  c.N = p.N;
  c.Q = Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(p.Q);
  c.R.setZero();
  c.R(0, 0) = p.R_l;
  c.R.bottomRightCorner<3, 3>() = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(p.R_tau);
  c.u_min << 0.0, p.tau_min[0], p.tau_min[1], p.tau_min[2];
  c.u_max << p.dl_max, p.tau_max[0], p.tau_max[1], p.tau_max[2];
  c.terminal_weight = p.terminal_weight;
  c.terminal_soft = p.terminal_soft;
  c.S.setZero();
  c.S(0, 0) = p.S_l;
  c.S.bottomRightCorner<3, 3>() = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(p.S_tau);
  c.terminal_riccati = p.terminal_riccati != 0;
  c.stage_from_one = p.stage_from_one != 0;
  c.dl_rate_max = p.dl_rate_max;
  c.max_sqp_iter = p.max_sqp_iter;
  c.qp_max_iter = p.qp_max_iter;
  return c;
}

// Bytes of one instance for a configuration: the tsr_rt_controller, then the controller's
// buffers, in the order tsr_rt_create_in lays them out. Validates cfg (throws
// std::invalid_argument); allocates nothing.
std::size_t instance_bytes(const ControllerConfig& cfg) {
  Arena sizing;
  sizing.take(sizeof(tsr_rt_controller), alignof(tsr_rt_controller));
  const std::size_t own = sizing.used();
  return own + Controller::required_bytes(cfg);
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
  out->cost = s.cost;
  out->prepare_time = s.prepare_time;
  out->feedback_time = s.feedback_time;
  for (int i = 0; i < 6; ++i) out->x[i] = s.x(i);
}

}  // namespace

extern "C" {

void tsr_rt_params_paper(tsr_rt_params* p) {
  if (p == nullptr) return;
  std::memset(p, 0, sizeof(*p));
  const ControllerConfig c = paper_config(2);
  Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(p->J) = c.model.J;
  Eigen::Map<Vec3>(p->C) = c.model.C;
  p->alpha = c.model.alpha;
  p->beta = c.model.beta;
  p->l0 = c.model.l0;
  Eigen::Map<Vec3>(p->T) = c.model.T;
  Eigen::Map<Vec3>(p->sigma_eq) = c.model.sigma_eq;
  p->dT = c.model.dT;
  p->m = c.model.m;
  p->N = c.N;
  Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(p->Q) = c.Q;
  p->R_l = c.R(0, 0);
  Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(p->R_tau) = c.R.bottomRightCorner<3, 3>();
  p->dl_max = c.u_max(0);
  Eigen::Map<Vec3>(p->tau_min) = c.u_min.tail<3>();
  Eigen::Map<Vec3>(p->tau_max) = c.u_max.tail<3>();
  p->terminal_weight = c.terminal_weight;
  p->terminal_soft = c.terminal_soft;
  p->S_l = c.S(0, 0);
  Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(p->S_tau) = c.S.bottomRightCorner<3, 3>();
  p->terminal_riccati = c.terminal_riccati ? 1 : 0;
  p->stage_from_one = c.stage_from_one ? 1 : 0;
  p->dl_rate_max = c.dl_rate_max;
  p->max_sqp_iter = c.max_sqp_iter;
  p->qp_max_iter = c.qp_max_iter;
}

size_t tsr_rt_memsize(const tsr_rt_params* p) {
  if (p == nullptr) return 0;
  try {
    return instance_bytes(to_config(*p));
  } catch (...) {
    return 0;
  }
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
    std::snprintf(text, sizeof text, "buffer is not aligned to %d bytes (TSR_RT_BUFFER_ALIGNMENT)",
                  TSR_RT_BUFFER_ALIGNMENT);
    write_msg(msg, msg_len, text);
    return TSR_RT_BUFFER_MISALIGNED;
  }
  try {
    const ControllerConfig cfg = to_config(*p);
    const std::size_t need = instance_bytes(cfg);  // validates before anything is laid out
    if (size < need) {
      char text[128];
      std::snprintf(text, sizeof text, "buffer too small: %zu bytes needed (tsr_rt_memsize), %zu given",
                    need, size);
      write_msg(msg, msg_len, text);
      return TSR_RT_BUFFER_TOO_SMALL;
    }
    Arena arena(buffer, size);
    void* slot = arena.take(sizeof(tsr_rt_controller), alignof(tsr_rt_controller));
    *out = ::new (slot) tsr_rt_controller(cfg, arena);
  } catch (const std::bad_alloc&) {
    write_msg(msg, msg_len, "out of memory");
    return TSR_RT_OUT_OF_MEMORY;
  } catch (const std::exception& e) {
    write_msg(msg, msg_len, e.what());
    return TSR_RT_INVALID_PARAMS;
  } catch (...) {
    write_msg(msg, msg_len, "unknown error");
    return TSR_RT_INVALID_PARAMS;
  }
  write_msg(msg, msg_len, "");
  return TSR_RT_OK;
}

tsr_rt_status tsr_rt_create(const tsr_rt_params* p, tsr_rt_controller** out, char* msg, int msg_len) {
  if (out == nullptr) return TSR_RT_INVALID_ARGUMENT;
  *out = nullptr;
  if (p == nullptr) return TSR_RT_INVALID_ARGUMENT;
  std::size_t need = 0;
  try {
    need = instance_bytes(to_config(*p));
  } catch (const std::bad_alloc&) {
    write_msg(msg, msg_len, "out of memory");
    return TSR_RT_OUT_OF_MEMORY;
  } catch (const std::exception& e) {
    write_msg(msg, msg_len, e.what());
    return TSR_RT_INVALID_PARAMS;
  } catch (...) {
    write_msg(msg, msg_len, "unknown error");
    return TSR_RT_INVALID_PARAMS;
  }
  void* block = std::malloc(need);  // aligned for max_align_t, hence for the instance
  if (block == nullptr) {
    write_msg(msg, msg_len, "out of memory");
    return TSR_RT_OUT_OF_MEMORY;
  }
  const tsr_rt_status s = tsr_rt_create_in(p, block, need, out, msg, msg_len);
  if (s != TSR_RT_OK) {
    std::free(block);
    return s;
  }
  (*out)->owns_block = true;
  return TSR_RT_OK;
}

void tsr_rt_destroy(tsr_rt_controller* c) {
  if (c == nullptr) return;
  const bool owns = c->owns_block;
  c->~tsr_rt_controller();
  if (owns) std::free(c);  // the instance starts its block
}

tsr_rt_status tsr_rt_feedback(tsr_rt_controller* c, const double sigma[3], const double omega[3],
                              double u[4], tsr_rt_info* info) {
  if (c == nullptr || sigma == nullptr || omega == nullptr || u == nullptr) return TSR_RT_INVALID_ARGUMENT;
  Vec4 uo;
  StepInfo si;
  const Status s = c->ctrl.feedback(Eigen::Map<const Vec3>(sigma), Eigen::Map<const Vec3>(omega), uo, si);
  for (int i = 0; i < 4; ++i) u[i] = uo(i);
  to_info(si, info);
  return static_cast<tsr_rt_status>(s);
}

tsr_rt_status tsr_rt_prepare(tsr_rt_controller* c, tsr_rt_info* info) {
  if (c == nullptr) return TSR_RT_INVALID_ARGUMENT;
  StepInfo si;
  const Status s = c->ctrl.prepare(&si);
  if (info != nullptr) info->prepare_time = si.prepare_time;
  return static_cast<tsr_rt_status>(s);
}

tsr_rt_status tsr_rt_step(tsr_rt_controller* c, const double sigma[3], const double omega[3],
                          double u[4], tsr_rt_info* info) {
  if (c == nullptr || sigma == nullptr || omega == nullptr || u == nullptr) return TSR_RT_INVALID_ARGUMENT;
  Vec4 uo;
  StepInfo si;
  const Status s = c->ctrl.step(Eigen::Map<const Vec3>(sigma), Eigen::Map<const Vec3>(omega), uo, si);
  for (int i = 0; i < 4; ++i) u[i] = uo(i);
  to_info(si, info);
  return static_cast<tsr_rt_status>(s);
}

tsr_rt_status tsr_rt_reset(tsr_rt_controller* c, const double u_prev[4]) {
  if (c == nullptr) return TSR_RT_INVALID_ARGUMENT;
  if (u_prev != nullptr && !finite(u_prev, 4)) return TSR_RT_INVALID_ARGUMENT;
  c->ctrl.reset(u_prev ? Vec4(Eigen::Map<const Vec4>(u_prev)) : Vec4::Zero());
  return TSR_RT_OK;
}

tsr_rt_status tsr_rt_set_tension(tsr_rt_controller* c, const double T[3]) {
  if (c == nullptr || T == nullptr || !finite(T, 3)) return TSR_RT_INVALID_ARGUMENT;
  c->ctrl.set_tension(Eigen::Map<const Vec3>(T));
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
    case TSR_RT_NOT_CONVERGED: return to_string(static_cast<Status>(s));
    case TSR_RT_INVALID_ARGUMENT: return "invalid argument";
    case TSR_RT_INVALID_PARAMS: return "invalid parameters";
    case TSR_RT_OUT_OF_MEMORY: return "out of memory";
    case TSR_RT_BUFFER_TOO_SMALL: return "buffer too small";
    case TSR_RT_BUFFER_MISALIGNED: return "buffer misaligned";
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
  if (!finite(C, 3) || !finite(T, 3) || !std::isfinite(alpha) || !std::isfinite(beta) || !std::isfinite(l0) ||
      (reference != nullptr && !finite(reference, 3)))
    return TSR_RT_INVALID_ARGUMENT;
  const Vec3 arm = Eigen::Map<const Vec3>(C) + l0 * tm_axis(alpha, beta);
  const Vec3 ref = reference != nullptr ? Vec3(Eigen::Map<const Vec3>(reference)) : Vec3::Zero();
  const Vec3 tension = Eigen::Map<const Vec3>(T);
  Vec3 sigma;
  if (!equilibrium(arm, tension, ref, 0.0, sigma)) return TSR_RT_INVALID_ARGUMENT;
  for (int i = 0; i < 3; ++i) sigma_eq_out[i] = sigma(i);
  return TSR_RT_OK;
}

const char* tsr_rt_version(void) { return TSR_RT_VERSION_STRING; }

}  // extern "C"
