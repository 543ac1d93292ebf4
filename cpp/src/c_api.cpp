// The C API (tsr_rt.h) over tsr_rt::Controller.
#include "tsr_rt/tsr_rt.h"

#include <cmath>
#include <cstring>
#include <exception>
#include <new>

#include "tsr_rt/controller.hpp"
#include "tsr_rt/paper.hpp"

struct tsr_rt_controller {
  explicit tsr_rt_controller(const tsr_rt::ControllerConfig& cfg) : ctrl(cfg) {}
  tsr_rt::Controller ctrl;
};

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

tsr_rt_status tsr_rt_create(const tsr_rt_params* p, tsr_rt_controller** out, char* msg, int msg_len) {
  if (out == nullptr) return TSR_RT_INVALID_ARGUMENT;
  *out = nullptr;
  if (p == nullptr) return TSR_RT_INVALID_ARGUMENT;
  try {
    *out = new tsr_rt_controller(to_config(*p));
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

void tsr_rt_destroy(tsr_rt_controller* c) { delete c; }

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
    default: return "unknown status";
  }
}

unsigned long tsr_rt_footprint(const tsr_rt_controller* c) {
  if (c == nullptr) return 0;
  return static_cast<unsigned long>(sizeof(tsr_rt_controller) - sizeof(Controller) + c->ctrl.memory_bytes());
}

const char* tsr_rt_version(void) { return TSR_RT_VERSION_STRING; }

}  // extern "C"
