#include "tsr_rt/controller.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <new>
#include <optional>
#if TSR_RT_EXCEPTIONS
#include <stdexcept>
#include <string>
#endif

#include "tsr_rt/checksum.hpp"
#include "tsr_rt/clock.hpp"
#include "tsr_rt/equilibrium.hpp"
#include "tsr_rt/format.hpp"
#include "tsr_rt/mrp.hpp"
#include "tsr_rt/small_dense.hpp"
#include "tsr_rt/validate.hpp"

namespace tsr_rt {

namespace {
bool all_finite(const Real* v, int n) noexcept {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}
}  // namespace

const char* to_string(Status s) noexcept {
  switch (s) {
    case Status::kOk: return "ok";
    case Status::kQpIterationLimit: return "QP iteration limit";
    case Status::kQpInfeasible: return "QP infeasible";
    case Status::kQpNumericalFailure: return "QP numerical failure";
    case Status::kInvalidMeasurement: return "invalid measurement";
    case Status::kNotConverged: return "SQP not converged";
    case Status::kPredicted: return "predicted (no measurement)";
    case Status::kNavigationLost: return "navigation lost";
    case Status::kTensionStale: return "tension stale";
  }
  return "unknown";
}

const char* to_string(BuildError e) noexcept {
  switch (e) {
    case BuildError::kNone: return "";
    case BuildError::kArenaTooSmall: return "arena too small (see Controller::required_bytes)";
    case BuildError::kRiccati:
      return Precision::kFloat ? "terminal Riccati equation has no usable solution in float (is the linearised model "
                                 "stabilisable, and its solution within float's precision?)"
                               : "terminal Riccati equation has no usable solution (is the linearised model stabilisable?)";
  }
  return "unknown";
}

namespace {
#if TSR_RT_EXCEPTIONS
// Validated before anything is sized by it; the message is built only on failure.
ValidParams checked(const Params& p) {
  char msg[512];
  std::optional<ValidParams> valid = ValidParams::make(p, msg, sizeof msg);
  if (!valid) throw std::invalid_argument(std::string("tsr_rt::Controller: ") + msg);
  return *valid;
}
// A built instance that cannot work, as the exception the throwing constructors promise.
void throw_if_unusable(BuildError e) {
  if (e == BuildError::kArenaTooSmall) throw std::length_error(std::string("tsr_rt::Controller: ") + to_string(e));
  if (e != BuildError::kNone) throw std::invalid_argument(std::string("tsr_rt::Controller: ") + to_string(e));
}
#endif
Mat44 blockdiag(Real a, const Mat3& B) noexcept {
  Mat44 M = Mat44::Zero();
  M(0, 0) = a;
  M.bottomRightCorner<3, 3>() = B;
  return M;
}
}  // namespace

#if TSR_RT_EXCEPTIONS
Controller::Controller(const Params& p) : Controller(checked(p), nullptr) { throw_if_unusable(build_error_); }

Controller::Controller(const Params& p, Arena& arena) : Controller(checked(p), &arena) {
  throw_if_unusable(build_error_);
}

std::size_t Controller::required_bytes(const Params& p) { return required_bytes(checked(p)); }
#endif

Controller::Controller(const ValidParams& p, Arena& arena) noexcept : Controller(p, &arena) {}

std::size_t Controller::required_bytes(const ValidParams& p) noexcept {
  Arena sizing;
  const Controller probe(p, sizing);
  return sizing.used();
}

std::size_t Controller::create_bytes(const Params& p) noexcept {
  const std::optional<ValidParams> valid = ValidParams::make(p, nullptr, 0);
  if (!valid) return 0;
  Arena sizing;
  sizing.take(sizeof(Controller), alignof(Controller));
  return sizing.used() + required_bytes(*valid);
}

Controller* Controller::create_in(const Params& p, Arena& arena, char* msg, std::size_t len, Refusal* kind) noexcept {
  if (kind != nullptr) *kind = Refusal::kNone;
  const std::optional<ValidParams> valid = ValidParams::make(p, msg, len, kind);
  if (!valid) return nullptr;
  void* slot = arena.take(sizeof(Controller), alignof(Controller));
  if (slot == nullptr) {
    copy_message(msg, len, to_string(BuildError::kArenaTooSmall));
    return nullptr;
  }
  Controller* c = ::new (slot) Controller(*valid, arena);
  if (c->build_error() != BuildError::kNone) {
    copy_message(msg, len, to_string(c->build_error()));
    c->~Controller();
    return nullptr;
  }
  copy_message(msg, len, "");
  return c;
}

// arena == nullptr: lay out in a heap block of our own (hosted only). A sizing arena: count
// the bytes only (required_bytes); the instance is then not usable. Throws only from the heap
// block's allocation; an instance that cannot work records why in build_error_.
Controller::Controller(const ValidParams& valid, Arena* arena) noexcept(!TSR_RT_EXCEPTIONS)
    : p_(valid.params()), n_(kNu * valid.params().N) {
  const Params& p = valid.params();
  R_ = blockdiag(p.R_l, p.R_tau);
  S_ = blockdiag(p.S_l, p.S_tau);
  u_min_ << p.dl_min, p.tau_min;
  u_max_ << p.dl_max, p.tau_max;
  T_given_ = p.T;
  sigma_eq_given_ = p.sigma_eq;
  params_hash_ = params_fingerprint(p);
  const ModelParams mp = model_params(p);
  model_.set_params(mp);
  const Vec3 arm = mp.C + mp.l0 * tm_axis(mp.alpha, mp.beta);
  tension_.reset(arm, mp.T, mp.sigma_eq, p.slack_tension, p.follow_tension);
  estimator_.reset(p);
  stage_weight();
  // The Riccati weight sizes nothing (layout() depends on N, the path and the rows only): a
  // sizing pass skips the solve, and the instance built afterwards solves it (or refuses p).
  const bool sizing_pass = arena != nullptr && arena->sizing();
  if (p.terminal_riccati && !sizing_pass && !solve_riccati(P_riccati_)) build_error_ = BuildError::kRiccati;
  terminal_weights();
  // Validated: only now is anything sized by the parameters laid out.
  rows_ = std::isfinite(p.dl_rate_max) ? p.N : 0;  // the TM rate limit rows, when enabled
  qp_path_ = p.qp_path == 2 || (p.qp_path == 0 && p.N >= kStagewiseFromN) ? 2 : 1;
#if TSR_RT_EXCEPTIONS
  if (arena == nullptr) {
    Arena sizing;
    layout(sizing);
    owned_ = HeapBlock(sizing.used());
    Arena heap = owned_.arena();
    layout(heap);
  } else
#endif
  {
    layout(*arena);
    if (arena->sizing()) return;
    if (arena->exhausted()) build_error_ = BuildError::kArenaTooSmall;
  }
  if (build_error_ != BuildError::kNone) return;
  with_qp([&](auto& qp) { qp.set_max_iter(p.qp_max_iter); });
  reset();
}

// Every buffer sized by the parameters, in one pass over `arena` (a sizing pass counts): the
// plan and its linearisation, then the QP path's own.
void Controller::layout(Arena& arena) noexcept {
  const std::size_t start = arena.used();
  buffers_ = arena.cursor();
  const size_t N = static_cast<size_t>(p_.N);
  xbar_ = Span<Vec6>::make(arena, N + 1, Vec6::Zero());
  ubar_ = Span<Vec4>::make(arena, N, Vec4::Zero());
  A_ = Span<Mat66>::make(arena, N, Mat66::Zero());
  B_ = Span<Mat64>::make(arena, N, Mat64::Zero());
  dz_ = Span<Real>::make(arena, static_cast<size_t>(n_), 0.0);
  with_qp([&](auto& qp) { qp.layout(p_.N, rows_, arena); });
  buffer_bytes_ = arena.used() - start;
}

Vec4 Controller::clip(const Vec4& u) const noexcept {
  return u.cwiseMax(u_min_).cwiseMin(u_max_);
}

Vec4 Controller::clip_output(const Vec4& u) const noexcept {
  Vec4 c = clip(u);
  if (rows_ > 0) {
    const Real step = p_.dl_rate_max * p_.dT;
    c(0) = std::min(std::max(c(0), u_prev_(0) - step), u_prev_(0) + step);
    c(0) = std::min(std::max(c(0), u_min_(0)), u_max_(0));  // u_prev is in bounds
  }
  return c;
}

// P = Q + A'PA - A'PB (Rd + B'PB)^-1 B'PA for the model linearised at x = 0, u = 0, with
// Rd = R + S (at a standstill the increment weight acts on the control). Solved by the
// structured doubling algorithm (quadratic convergence, where the plain fixed-point iteration
// crawls for slow modes). P (out): the solution; returns false, P untouched, if it does not
// converge or the result does not satisfy the equation. Fixed-size: allocates nothing.
bool Controller::solve_riccati(Mat66& P_out) noexcept {
  Mat66 A;
  Mat64 B;
  Vec6 xn;
  model_.step_jac(Vec6::Zero(), Vec4::Zero(), xn, A, B);
  Mat44 Rd = R_ + S_;
  if (!cholesky_in_place(Rd)) return false;
  Mat46 RdBt = B.transpose();
  cholesky_solve(Rd, RdBt);
  Mat66 Ak = A, Gk = B * RdBt, Hk = Q_;
  bool converged = false;
  for (int it = 0; it < 100 && !converged; ++it) {
    const LuFactor<kNx> W(Mat66::Identity() + Gk * Hk);
    if (!W.ok) return false;
    const Mat66 WA = W.solve(Ak), WG = W.solve(Gk);
    const Mat66 Hn = Hk + Ak.transpose() * Hk * WA;
    Gk = (Gk + Ak * WG * Ak.transpose()).eval();
    Ak = (Ak * WA).eval();
    converged = (Hn - Hk).cwiseAbs().maxCoeff() <= Precision::kRiccatiStep * Hn.cwiseAbs().maxCoeff();
    Hk = 0.5 * (Hn + Hn.transpose());
  }
  const Mat66& P = Hk;
  Mat44 G = R_ + S_ + B.transpose() * P * B;
  if (!cholesky_in_place(G)) return false;
  Mat46 GinvBtPA = B.transpose() * P * A;
  cholesky_solve(G, GinvBtPA);
  const Mat66 res = Q_ + A.transpose() * P * A - A.transpose() * P * B * GinvBtPA - P;
  const Real scale = Precision::kRiccatiResidual * std::max(Real(1), P.cwiseAbs().maxCoeff());
  if (!(converged && P.allFinite() && res.cwiseAbs().maxCoeff() <= scale)) return false;
  // Positive semidefinite to the same accuracy: a residual relative to the largest entry hides
  // the small directions, and in float a P over more decades than float resolves passes it
  // indefinite (envelope set #17 of seed 96: eigenvalues 1.7e9 to 1.5e16 in double, one of
  // -4.2e14 in float), which no stagewise factorisation survives.
  Mat66 shifted = P;
  shifted.diagonal().array() += scale;
  if (!cholesky_in_place(shifted)) return false;
  P_out = P;
  return true;
}

// The stage weight in use: Q, or with track_equilibrium_set Q with the twist about the lever
// arm b scaled. A twist is sigma_e = tan(phi/4) b: scale Q along b on the attitude block
// (T Q T' keeps it positive semidefinite and the sigma-omega cross terms consistent). The arm
// is the tracker's: the adaptive estimate of C moves it.
void Controller::stage_weight() noexcept {
  Q_ = p_.Q;
  if (p_.track_equilibrium_set) {
    const Vec3 b = unit_direction(tension_.arm());
    Mat66 T = Mat66::Identity();
    T.topLeftCorner<3, 3>() = Mat3::Identity() - (1.0 - std::sqrt(p_.set_twist_weight)) * b * b.transpose();
    Q_ = T * p_.Q * T.transpose();
  }
}

// Everything weighting x(N), from the terminal options and P_riccati_.
void Controller::terminal_weights() noexcept {
  P_ = p_.terminal_weight * Q_ + p_.terminal_soft * Mat66::Identity() + P_riccati_;
  PN_ = P_ + (p_.stage_from_one ? Q_ : Mat66::Zero());
  x_last_free_ = PN_.isZero(0.0);
}

// Policy on a bad measurement: hold the TM length, no thrust (both clipped into the bounds).
Vec4 Controller::safe_control() const noexcept {
  Vec4 u = Vec4::Zero();
  u(0) = u_prev_(0);
  return clip(u);
}

void Controller::reset(const Vec4& u_prev) noexcept {
  if (p_.adaptive) {
    interval_pending_ = false;
    const bool adapted = estimator_.adapted();
    estimator_.restore_nominal();
    if (adapted) apply_estimate();
  }
  u_prev_ = u_prev.allFinite() ? clip(u_prev) : clip(Vec4::Zero());
  for (auto& u : ubar_) u = u_prev_;
  with_qp([](auto& qp) { qp.clear_warm_start(); });  // a reset instance must behave exactly like a fresh one
  have_last_ = false;
  prepared_ = false;
  predicted_run_ = 0;
}

void Controller::retarget(const Vec3& sigma) noexcept {
  if (!tension_.nearest(mrp::shortest(sigma))) return;
  p_.sigma_eq = tension_.sigma_eq();
  model_.set_params(model_params_now());
}

bool Controller::set_tension(const Vec3& T) noexcept {
  if (!tension_.update(T)) return false;  // non-finite: nothing changes
  tension_age_ = 0;
  p_.sigma_eq = tension_.sigma_eq();
  p_.T = T;
  model_.set_params(model_params_now());
  prepared_ = false;
  return true;
}

bool Controller::set_bounds(const Vec4& lower, const Vec4& upper, char* msg, std::size_t len,
                            Refusal* kind) noexcept {
  Params q = p_;
  // The tension and equilibrium in use may be a slack tether's: the bounds are judged on the
  // set create accepted.
  q.T = T_given_;
  q.sigma_eq = sigma_eq_given_;
  q.dl_min = lower(0);
  q.dl_max = upper(0);
  q.tau_min = lower.tail<3>();
  q.tau_max = upper.tail<3>();
  if (!validate(q, msg, len, true, kind)) return false;
  p_.dl_min = q.dl_min;
  p_.dl_max = q.dl_max;
  p_.tau_min = q.tau_min;
  p_.tau_max = q.tau_max;
  u_min_ = lower;
  u_max_ = upper;
  u_prev_ = clip(u_prev_);
  prepared_ = false;
  return true;
}

bool Controller::measure_tension(const Vec3& T) noexcept {
  if (!T.allFinite()) return false;
  if (T != p_.T) set_tension(T);
  tension_age_ = 0;
  return true;
}

void Controller::age_tension(StepInfo& info) noexcept {
  info.tension_age = tension_age_ * p_.dT;
  info.tension_stale = info.tension_age > p_.tension_timeout;
  if (tension_age_ < kMaxPredictedRun) ++tension_age_;
}

ModelParams Controller::model_params_now() const noexcept {
  ModelParams mp = model_params(p_);
  if (p_.adaptive) {
    mp.J = estimator_.inertia();
    mp.C = estimator_.capture_point();
  }
  return mp;
}

void Controller::apply_estimate() noexcept {
  tension_.set_arm(estimator_.capture_point() + p_.l0 * tm_axis(p_.alpha, p_.beta));
  p_.sigma_eq = tension_.sigma_eq();
  model_.set_params(model_params_now());
  if (p_.track_equilibrium_set) stage_weight();  // the twist direction moved with the arm
  // The terminal weight of the model as it now is (kept as it was if the equation fails).
  if (p_.terminal_riccati) solve_riccati(P_riccati_);
  terminal_weights();
  // The last measurement's error state is relative to the equilibrium, which has just moved.
  if (have_last_) x_last_ = tsr_rt::error_state(meas_sigma_, meas_omega_, p_.sigma_eq);
  prepared_ = false;
}

Vec6 error_state(const Vec3& sigma, const Vec3& omega, const Vec3& sigma_eq) noexcept {
  Vec6 x;
  // Both attitudes in the |s| <= 1 set keep Eq. 5's denominator away from zero.
  x.head<3>() = mrp::shortest(mrp::relative(mrp::shortest(sigma), mrp::shortest(sigma_eq)));
  x.tail<3>() = omega;  // omega_d = 0 (paper), so omega_e = omega
  return x;
}

Vec6 Controller::error_state(const Vec3& sigma, const Vec3& omega) const noexcept {
  return tsr_rt::error_state(sigma, omega, p_.sigma_eq);
}

void Controller::linearize(const Vec6& x0) noexcept {
  xbar_[0] = x0;
  // Without a terminal weight x(N) is in neither cost nor constraints (Eq. 9 stops at
  // x(N-1)), so the last stage's Jacobians would only be multiplied by zero: skip them.
  const int K = x_last_free_ ? p_.N - 1 : p_.N;
  for (int k = 0; k < K; ++k) {
    model_.step_jac(xbar_[k], ubar_[k], xbar_[k + 1], A_[k], B_[k]);
    // Keep the prediction in the |sigma| <= 1 set (fast spins would otherwise run off towards
    // the MRP singularity): the shadow map and its Jacobian compose exactly with the step.
    const Vec3 s = xbar_[k + 1].head<3>();
    const Real s2 = s.squaredNorm();
    if (s2 > 1.0) {
      const Mat3 D = (2.0 * s * s.transpose() - s2 * Mat3::Identity()) / (s2 * s2);
      A_[k].topRows<3>() = (D * A_[k].topRows<3>()).eval();
      B_[k].topRows<3>() = (D * B_[k].topRows<3>()).eval();
      xbar_[k + 1].head<3>() = -s / s2;
    }
  }
}

OcpView Controller::ocp() const noexcept {
  OcpView v;
  v.N = p_.N;
  v.rows = rows_;
  v.xbar = xbar_.data();
  v.ubar = ubar_.data();
  v.A = A_.data();
  v.B = B_.data();
  v.Q = &Q_;
  v.QN = &PN_;
  v.R = &R_;
  v.S = &S_;
  v.u_prev = u_prev_;
  v.u_min = u_min_;
  v.u_max = u_max_;
  v.rate_step = p_.dl_rate_max * p_.dT;
  v.planned = have_last_;
  return v;
}

void Controller::build_qp() noexcept {
  const OcpView v = ocp();
  with_qp([&](auto& qp) { qp.build(v); });
}

Status Controller::prepare(StepInfo* info) noexcept {
  const double t0 = clock_now();
  if (interval_pending_) {
    interval_pending_ = false;
    const EstimatorEvent e = estimator_.add_interval(interval_, p_);
    if (e == EstimatorEvent::kUpdated || e == EstimatorEvent::kFallback) apply_estimate();
  }
  Vec6 x0 = Vec6::Zero();
  if (have_last_) {
    model_.step(x_last_, u_prev_, x0);
    x0.head<3>() = mrp::shortest(x0.head<3>());
    if (p_.track_equilibrium_set) {
      // Re-choose the target from the predicted attitude, and re-express the prediction and
      // the last measurement (predicted_states) relative to it.
      const Vec3 old_eq = p_.sigma_eq;
      const Vec3 predicted = mrp::compose(x0.head<3>(), old_eq);  // the attitude, LVLH -> body
      retarget(predicted);
      x0 = tsr_rt::error_state(predicted, x0.tail<3>(), p_.sigma_eq);
      x_last_ = tsr_rt::error_state(mrp::compose(x_last_.head<3>(), old_eq), x_last_.tail<3>(), p_.sigma_eq);
    }
  }
  linearize(x0);
  build_qp();
  // Without a previous measurement there is no prediction: feedback linearises at the state.
  prepared_ = have_last_;
  if (info) info->prepare_time = seconds_since(t0);
  return Status::kOk;
}

// Eq. 9 (+ terminal terms) along the QP's linear prediction: cheap, and it is the
// quantity the QP minimised. Call right after a QP solve, before the plan is updated.
Real Controller::predicted_cost(const Vec6& x0) noexcept {
  const int N = p_.N;
  Real J = p_.stage_from_one ? 0.0 : x0.dot(Q_ * x0);
  Vec6 dx = x0 - xbar_[0];
  Vec4 up = u_prev_;
  for (int k = 0; k < N; ++k) {
    const Eigen::Map<const Vec4> du(dz_.data() + kNu * k);
    const Vec4 uk = ubar_[k] + du;
    const Vec4 inc = uk - up;
    J += inc.dot(R_ * inc) + uk.dot(S_ * uk);
    dx = (A_[k] * dx + B_[k] * du).eval();
    const Vec6 x = xbar_[k + 1] + dx;
    J += x.dot((k + 1 == N ? PN_ : Q_) * x);
    up = uk;
  }
  return J;
}

void Controller::drop_plan(Vec4& u) noexcept {
  u = safe_control();
  // The plan was built for a state we no longer trust: start afresh at the next good one.
  u_prev_ = u;
  for (auto& ub : ubar_) ub = u;
  with_qp([](auto& qp) { qp.clear_warm_start(); });
  have_last_ = false;
  prepared_ = false;
}

Status Controller::feedback(const Vec3& sigma, const Vec3& omega, Vec4& u, StepInfo& info) noexcept {
  const double t0 = clock_now();
  info = StepInfo{};
  info.slack = tension_.slack();
  age_tension(info);
  if (!all_finite(sigma.data(), 3) || !all_finite(omega.data(), 3) ||
      std::sqrt(omega(0) * omega(0) + omega(1) * omega(1) + omega(2) * omega(2)) > p_.max_measured_rate) {
    drop_plan(u);
    info.status = Status::kInvalidMeasurement;
    info.feedback_time = seconds_since(t0);
    return info.status;
  }
  Vec6 x0 = error_state(sigma, omega);
  // Written as !(d <= threshold) so that a non-finite prediction also re-linearises.
  if (!prepared_ || !((x0.head<3>() - xbar_[0].head<3>()).cwiseAbs().maxCoeff() <= p_.relinearize_threshold)) {
    // No usable prediction (first step, shadow-set switch, new tension): linearise here, and
    // (set tracking) about the point of the circle nearest to the measured attitude.
    if (p_.track_equilibrium_set) {
      retarget(sigma);
      x0 = error_state(sigma, omega);
    }
    linearize(x0);
    build_qp();
    info.relinearized = true;
  }
  Status status = control_at(x0, u, info);
  if (status == Status::kOk && info.tension_stale) status = Status::kTensionStale;
  info.status = status;
  if (p_.adaptive) {
    // The interval since the last good measurement, under the control applied over it: only
    // if that measurement was the last sample's (a predicted sample breaks the chain).
    if (have_last_ && predicted_run_ == 0) {
      interval_ = IntervalData{meas_sigma_, meas_omega_, meas_T_, u_prev_, sigma, omega, p_.T};
      interval_pending_ = true;
    }
    meas_sigma_ = sigma;
    meas_omega_ = omega;
    meas_T_ = p_.T;
  }
  predicted_run_ = 0;
  u_prev_ = u;
  x_last_ = x0;
  have_last_ = true;
  prepared_ = false;
  info.feedback_time = seconds_since(t0);
  return status;
}

Status Controller::feedback_predicted(Vec4& u, StepInfo& info) noexcept {
  const double t0 = clock_now();
  info = StepInfo{};
  info.slack = tension_.slack();
  age_tension(info);
  info.predicted = predicted_run_ + 1;
  if (!have_last_ || predicted_run_ >= p_.max_predicted_samples) {
    // Nothing to predict from (no good measurement since create, reset or an invalid one),
    // or predicted for as long as allowed.
    if (predicted_run_ < kMaxPredictedRun) ++predicted_run_;
    drop_plan(u);
    info.status = Status::kNavigationLost;
    info.feedback_time = seconds_since(t0);
    return info.status;
  }
  ++predicted_run_;
  // The state now, as the model predicts it from the last sample under the control applied
  // since: what prepare() linearised at (prepare it here if it was skipped).
  if (!prepared_) {
    prepare(nullptr);
    info.relinearized = true;
  }
  const Vec6 x0 = xbar_[0];
  Status status = control_at(x0, u, info);
  if (status == Status::kOk) status = Status::kPredicted;
  info.status = status;
  // No estimator interval: nothing was measured (the chain restarts at the next two samples).
  u_prev_ = u;
  x_last_ = x0;
  prepared_ = false;
  info.feedback_time = seconds_since(t0);
  return status;
}

// The SQP iterations at x0 on the prepared (or just built) linearisation, the plan's update
// and shift, and the output u (in bounds and the TM rate limit). info: QP fields, status.
Status Controller::control_at(const Vec6& x0, Vec4& u, StepInfo& info) noexcept {
  info.x = x0;
  const int n = n_;
  Status status = Status::kOk;
  // The plan moved one stage since the last solve: so does its active set.
  const bool warm = p_.qp_warm_start;
  with_qp([&](auto& qp) { qp.shift_warm_start(ocp(), warm); });
  for (int it = 0; it < p_.max_sqp_iter; ++it) {
    const Vec6 dx0 = x0 - xbar_[0];
    const QpStatus qs = with_qp([&](auto& qp) {
      const QpStatus s = qp.solve(ocp(), dx0, warm, dz_.data());
      info.qp_iterations += qp.iterations();
      return s;
    });
    info.qp_status = qs;
    info.cost = std::numeric_limits<Real>::quiet_NaN();  // no prediction unless optimal
    if (qs == QpStatus::kInvalidInput && !info.relinearized) {
      // The prepared data went non-finite (a prediction that overflowed): linearise at the
      // measurement instead, once.
      linearize(x0);
      build_qp();
      info.relinearized = true;
      --it;
      continue;
    }
    info.sqp_iterations = it + 1;
    if (qs != QpStatus::kOptimal) {
      status = qs == QpStatus::kIterationLimit ? Status::kQpIterationLimit
               : qs == QpStatus::kInfeasible   ? Status::kQpInfeasible
                                               : Status::kQpNumericalFailure;
      if (qs == QpStatus::kIterationLimit && all_finite(dz_.data(), n)) {
        for (int k = 0; k < p_.N; ++k) {
          const Vec4 cand = ubar_[k] + Eigen::Map<const Vec4>(dz_.data() + kNu * k);
          const Vec4 c = clip(cand);
          info.clipped = info.clipped || (c - cand).cwiseAbs().maxCoeff() > 0.0;
          ubar_[k] = c;
        }
      }
      break;
    }
    info.cost = predicted_cost(x0);
    Real step_max = 0.0;
    for (int k = 0; k < p_.N; ++k) {
      const Eigen::Map<const Vec4> d(dz_.data() + kNu * k);
      ubar_[k] = clip(ubar_[k] + d);  // exact in-bounds value; clip only removes rounding
      step_max = std::max(step_max, d.cwiseAbs().maxCoeff());
    }
    if (p_.max_sqp_iter == 1) break;
    if (step_max < p_.sqp_tol) break;
    if (it + 1 == p_.max_sqp_iter) {
      status = Status::kNotConverged;
      break;
    }
    linearize(x0);
    build_qp();
  }
  bool plan_ok = true;
  for (const auto& ub : ubar_) plan_ok = plan_ok && ub.allFinite();
  if (!plan_ok) {
    // Cannot happen with finite data; if it does, fall back to the safe control.
    for (auto& ub : ubar_) ub = safe_control();
    status = Status::kQpNumericalFailure;
  }
  const Vec4 planned = ubar_[0];
  u = clip_output(planned);
  info.clipped = info.clipped || (u - planned).cwiseAbs().maxCoeff() > Precision::kClipTol;
  info.status = status;
  // Shift the plan for the next sample; the last move is repeated.
  for (int k = 0; k + 1 < p_.N; ++k) ubar_[k] = ubar_[k + 1];
  return status;
}

bool Controller::predicted_states(Vec6* x) noexcept {
  if (!have_last_ || x == nullptr) return false;
  x[0] = x_last_;
  for (int k = 0; k < p_.N; ++k) {
    // After feedback the plan is shifted: plan(k - 1) is the solution's u(k).
    const Vec4& u = k == 0 ? u_prev_ : ubar_[static_cast<size_t>(k - 1)];
    model_.step(x[k], u, x[k + 1]);
    x[k + 1].head<3>() = mrp::shortest(x[k + 1].head<3>());
  }
  return true;
}

std::size_t Controller::memory_bytes() const noexcept { return sizeof(Controller) + buffer_bytes_; }

Status Controller::step(const Vec3& sigma, const Vec3& omega, Vec4& u, StepInfo& info) noexcept {
  const Status s = feedback(sigma, omega, u, info);
  prepare(&info);
  return s;
}

Status Controller::step_predicted(Vec4& u, StepInfo& info) noexcept {
  const Status s = feedback_predicted(u, info);
  prepare(&info);
  return s;
}

}  // namespace tsr_rt
