// The stagewise QP's layout and its interior-point driver (the starting point, the Mehrotra
// iteration, acting on the termination policy of stagewise_termination.hpp); the Riccati KKT
// factor and solve are in stagewise_kkt.cpp, the residuals in stagewise_residuals.cpp, the
// polish in stagewise_polish.cpp.
#include "tsr_rt/stagewise_qp.hpp"

#include <algorithm>
#include <cmath>

#include "stagewise_detail.hpp"
#include "stagewise_termination.hpp"

namespace tsr_rt {

using namespace stagewise_detail;

#if TSR_RT_EXCEPTIONS
StagewiseQp::StagewiseQp(int N_max) : N_max_(std::max(N_max, 1)), owned_(required_bytes(N_max)) {
  Arena arena = owned_.arena();
  layout(arena);
}
#endif

StagewiseQp::StagewiseQp(int N_max, Arena& arena) noexcept : N_max_(std::max(N_max, 1)) { layout(arena); }

std::size_t StagewiseQp::required_bytes(int N_max) noexcept {
  Arena sizing;
  StagewiseQp probe(N_max, sizing);
  return sizing.used();
}

void StagewiseQp::layout(Arena& arena) noexcept {
  const std::size_t start = arena.used();
  const size_t N = static_cast<size_t>(N_max_), nc = N * kC;
  u_ = Span<Vec4>::make(arena, N, Vec4::Zero());
  du_ = Span<Vec4>::make(arena, N, Vec4::Zero());
  x_ = Span<Vec6>::make(arena, N + 1, Vec6::Zero());
  dx_ = Span<Vec6>::make(arena, N + 1, Vec6::Zero());
  L_ = Span<Mat44>::make(arena, N, Mat44::Zero());
  Yp_ = Span<Mat44>::make(arena, N, Mat44::Zero());
  Yx_ = Span<Mat46>::make(arena, N, Mat46::Zero());
  E_ = Span<Mat44>::make(arena, N, Mat44::Zero());
  l_ = Span<Vec4>::make(arena, N, Vec4::Zero());
  g_ = Span<Real>::make(arena, nc, 0.0);
  s_ = Span<Real>::make(arena, nc, 0.0);
  lam_ = Span<Real>::make(arena, nc, 0.0);
  ds_ = Span<Real>::make(arena, nc, 0.0);
  dlam_ = Span<Real>::make(arena, nc, 0.0);
  ds_aff_ = Span<Real>::make(arena, nc, 0.0);
  dlam_aff_ = Span<Real>::make(arena, nc, 0.0);
  w_ = Span<Real>::make(arena, nc, 0.0);
  inv_s_ = Span<Real>::make(arena, nc, 0.0);
  rp_ = Span<Real>::make(arena, nc, 0.0);
  t_ = Span<Real>::make(arena, nc, 0.0);
  gx_ = Span<Vec6>::make(arena, N + 1, Vec6::Zero());
  hu_ = Span<Vec4>::make(arena, N, Vec4::Zero());
  gp_ = Span<Vec4>::make(arena, N, Vec4::Zero());
  ub_best_ = Span<Vec4>::make(arena, N, Vec4::Zero());
  xb_best_ = Span<Vec6>::make(arena, N + 1, Vec6::Zero());
  sb_best_ = Span<Real>::make(arena, nc, 0.0);
  lb_best_ = Span<Real>::make(arena, nc, 0.0);
  on_ = Span<char>::make(arena, nc, 0);
  fixed_ = Span<char>::make(arena, N * kNu, 0);
  buffer_bytes_ = arena.used() - start;
  if (on_.data() == nullptr) N_max_ = 0;  // sizing pass or exhausted arena: no capacity
}

// Copy the iterate to the best one (save) or back (restore).
void StagewiseQp::keep_best(bool save) noexcept {
  const size_t N = static_cast<size_t>(N_), nc = N * kC;
  for (size_t k = 0; k < N; ++k) save ? (ub_best_[k] = u_[k]) : (u_[k] = ub_best_[k]);
  for (size_t k = 0; k <= N; ++k) save ? (xb_best_[k] = x_[k]) : (x_[k] = xb_best_[k]);
  for (size_t i = 0; i < nc; ++i) {
    if (save) {
      sb_best_[i] = s_[i];
      lb_best_[i] = lam_[i];
    } else {
      s_[i] = sb_best_[i];
      lam_[i] = lb_best_[i];
    }
  }
}

Vec4 StagewiseQp::box_multiplier(int k) const noexcept {
  Vec4 y;
  const size_t b = static_cast<size_t>(k) * kC;
  for (int j = 0; j < kNu; ++j) y(j) = lam_[b + j] - lam_[b + kNu + j];
  return y;
}

Real StagewiseQp::rate_multiplier(int k) const noexcept {
  const size_t b = static_cast<size_t>(k) * kC;
  return lam_[b + kRateLo] - lam_[b + kRateHi];
}

// Exact: the box is separable, and the rate rows only chain u_k[0] to u_{k-1}[0].
bool StagewiseQp::feasible(const StagewiseQpData& d) const noexcept {
  auto slop = [](Real a, Real b) { return Precision::kBoxSlop * (1.0 + std::fabs(a) + std::fabs(b)); };
  for (int k = 0; k < d.N; ++k)
    for (int j = 0; j < kNu; ++j) {
      const Real lo = d.lb ? d.lb[k](j) : -kInf, hi = d.ub ? d.ub[k](j) : kInf;
      if (lo > hi + slop(lo, hi)) return false;
    }
  if (!rows_) return true;
  Real a = -kInf, b = kInf;  // the reachable interval of u_{k-1}[0]
  for (int k = 0; k < d.N; ++k) {
    if (d.lo[k] > d.hi[k] + slop(d.lo[k], d.hi[k])) return false;
    const Real pa = k == 0 ? d.p0(0) : a, pb = k == 0 ? d.p0(0) : b;
    a = std::max(pa + d.lo[k], d.lb ? d.lb[k](0) : -kInf);
    b = std::min(pb + d.hi[k], d.ub ? d.ub[k](0) : kInf);
    if (a > b + slop(a, b)) return false;
    if (a > b) a = b = 0.5 * (a + b);
  }
  return true;
}

// x_ from x_0 and u_ by the dynamics.
void StagewiseQp::simulate(const StagewiseQpData& d) noexcept {
  x_[0] = d.x0;
  for (int k = 0; k < N_; ++k) {
    x_[k + 1].noalias() = d.A[k] * x_[k];
    x_[k + 1].noalias() += d.B[k] * u_[k];
    if (d.c) x_[k + 1] += d.c[k];
  }
}

// g_j >= 0 is constraint j of stage k, from the current u_ (p_k = u_{k-1}, p_0 given).
void StagewiseQp::constraint_values(const StagewiseQpData& d) noexcept {
  for (int k = 0; k < N_; ++k) {
    Real* g = g_.data() + static_cast<size_t>(k) * kC;
    const Vec4& u = u_[k];
    for (int j = 0; j < kNu; ++j) {
      g[j] = d.lb ? u(j) - d.lb[k](j) : 0.0;
      g[kNu + j] = d.ub ? d.ub[k](j) - u(j) : 0.0;
    }
    if (rows_) {
      const Real inc = u(0) - (k == 0 ? d.p0(0) : u_[k - 1](0));
      g[kRateLo] = inc - d.lo[k];
      g[kRateHi] = d.hi[k] - inc;
    }
  }
}

// The starting point: u inside its box where it can be, x simulated, slacks at least a fraction
// of each constraint's width (the rate rows are narrow). Multipliers 1, or (scaled) perfectly
// centred on the objective's gradient scale G at that point, lam_i = max(1, G) / s_i: where the
// weights span many decades a unit multiplier is far too small against the gradient, the Newton
// steps overshoot the box by orders of magnitude and the step lengths collapse to ~1e-3.
// Unit multipliers are the better start on well-scaled problems (fewer iterations), so the scaled
// start is the restart after the first stall. Writes m (the number of finite constraints) and
// bscale (the largest |bound|).
void StagewiseQp::initial_point(const StagewiseQpData& d, bool scaled, int& m, Real& bscale) noexcept {
  const int N = N_;
  for (int k = 0; k < N; ++k) {
    Vec4 u = Vec4::Zero();
    for (int j = 0; j < kNu; ++j) {
      const Real lo = d.lb ? d.lb[k](j) : -kInf, hi = d.ub ? d.ub[k](j) : kInf;
      // A box of no width (feasible() admits a rounding crossover) fixes the component.
      const bool fixed = std::isfinite(lo) && std::isfinite(hi) && hi - lo <= Precision::kBoxSlop * (1.0 + std::fabs(lo) + std::fabs(hi));
      fixed_[static_cast<size_t>(k) * kNu + j] = fixed ? 1 : 0;
      if (fixed) u(j) = 0.5 * (lo + hi);
      else if (std::isfinite(lo) && std::isfinite(hi)) u(j) = std::min(std::max(0.0, lo + 0.1 * (hi - lo)), hi - 0.1 * (hi - lo));
      else u(j) = std::min(std::max(0.0, lo), hi);
    }
    u_[k] = u;
  }
  simulate(d);
  constraint_values(d);
  m = 0;
  bscale = 0.0;
  for (int k = 0; k < N; ++k) {
    const size_t b = static_cast<size_t>(k) * kC;
    for (int j = 0; j < kC; ++j) {
      const size_t i = b + j;
      Real lo, hi;
      if (j < 2 * kNu) {
        const int c = j % kNu;
        lo = d.lb ? d.lb[k](c) : -kInf;
        hi = d.ub ? d.ub[k](c) : kInf;
      } else {
        lo = rows_ ? d.lo[k] : -kInf;
        hi = rows_ ? d.hi[k] : kInf;
      }
      const bool lower = j < kNu || j == kRateLo;
      const Real bound = lower ? lo : hi;
      // A fixed component's bounds are not barrier constraints: its step is 0 (factor()).
      on_[i] = std::isfinite(bound) && !fixed_box(i) ? 1 : 0;
      if (!on_[i]) {
        s_[i] = 1.0;
        lam_[i] = 0.0;
        w_[i] = 0.0;
        continue;
      }
      ++m;
      bscale = std::max(bscale, std::fabs(bound));
      const Real width = hi - lo;  // +inf when the other side is open
      const Real floor = std::isfinite(width) ? std::max(0.25 * width, 1e-2) : 1.0;
      s_[i] = std::max(g_[i], floor);
      lam_[i] = scaled ? 0.0 : 1.0;
    }
  }
  if (!scaled) return;
  // with lam = 0: gscale is the largest |gradient of the objective|
  const Real mu0 = std::max(1.0, stationarity(d).gscale);
  const size_t nc = static_cast<size_t>(N) * kC;
  for (size_t i = 0; i < nc; ++i)
    if (on_[i]) lam_[i] = mu0 / s_[i];
}

QpStatus StagewiseQp::solve(const StagewiseQpData& d) noexcept {
  iter_ = 0;
  const int N = d.N;
  if (!valid_input(d)) return QpStatus::kInvalidInput;
  rows_ = d.lo != nullptr && d.hi != nullptr;
  N_ = N;
  if (!feasible(d)) return QpStatus::kInfeasible;

  int m = 0;
  Real bscale = 0.0;
  initial_point(d, false, m, bscale);
  if (d.warm && settings_.polish_rounds > 0 && warm_polish(d, m, bscale)) return QpStatus::kOptimal;
  const Real tol = settings_.tol;
  Termination term(settings_);
  bool unit_start = true;
  for (;;) {
    const Kkt r = kkt(d, m, bscale, false);
    // Unit multipliers that are nothing against the gradient (weights over many decades) only
    // crawl until the restart rule gives up on them (envelope set #2823). The paper's and the
    // recommended presets' gradients at the unit start are far below the threshold (at most 412
    // in their closed loops at N = 5 to 50). Judged on the first iterate's own residuals.
    if (unit_start) {
      unit_start = false;
      if (r.gscale > kScaledStartGradient) {
        initial_point(d, true, m, bscale);
        term.started_scaled();
        continue;
      }
    }
    if (!std::isfinite(r.st) || !std::isfinite(r.mu)) return QpStatus::kNumericalFailure;
    if (r.merit <= tol) return QpStatus::kOptimal;
    bool improved = false;
    const Termination::Verdict v = term.assess(r.merit, r.st_terms, r.rp, r.comp, r.gscale, bscale, improved);
    if (improved) keep_best(true);
    if (v == Termination::Verdict::kRestart) {
      initial_point(d, true, m, bscale);
      continue;
    }
    if (v == Termination::Verdict::kReturnBest) {
      keep_best(false);
      constraint_values(d);
      return term.best_ok() ? QpStatus::kOptimal : QpStatus::kIterationLimit;
    }
    // The polish at the best iterate (just saved: a failed polish restores it exactly).
    if (term.polish_now(r.mu, r.gscale)) {
      const Real weight = kPolishWeight * (1.0 + r.gscale);
      const size_t nc = static_cast<size_t>(N) * kC;
      for (size_t i = 0; i < nc; ++i) w_[i] = on_[i] && s_[i] < lam_[i] ? weight : 0.0;
      if (polish(d, m, bscale, weight, settings_.polish_rounds)) return QpStatus::kOptimal;
      keep_best(false);
      constraint_values(d);
      kkt(d, m, bscale, false);  // the gradient pieces of the restored iterate
    }
    if (term.capped()) {
      keep_best(false);
      constraint_values(d);
      return term.best_ok() ? QpStatus::kOptimal : QpStatus::kIterationLimit;
    }
    ++iter_;
    term.stepped();
    if (!mehrotra_step(d, m, r.mu, r.gscale, term.safe())) return QpStatus::kNumericalFailure;
  }
}

// The data's own checks: sizes, pointers, and no NaN (bounds may be infinite).
bool StagewiseQp::valid_input(const StagewiseQpData& d) const noexcept {
  const int N = d.N;
  if (N < 1 || N > N_max_ || d.A == nullptr || d.B == nullptr) return false;
  if (!finite_vec(d.A, N) || !finite_vec(d.B, N) || !finite_vec(d.c, N) || !finite_vec(d.q, N + 1) ||
      !finite_vec(d.r, N) || !no_nan(d.lb, N) || !no_nan(d.ub, N) || !d.Q.allFinite() || !d.QN.allFinite() ||
      !d.R.allFinite() || !d.S.allFinite() || !d.x0.allFinite() || !d.p0.allFinite())
    return false;
  if (d.lo != nullptr && d.hi != nullptr)
    for (int k = 0; k < N; ++k)
      if (std::isnan(d.lo[k]) || std::isnan(d.hi[k])) return false;
  return true;
}

// One interior-point iteration from the current iterate (m finite constraints, barrier mu):
// the barrier weights, the Riccati factorisation, the affine predictor, Mehrotra's centring
// and (unless safe: plain centred steps, centring at least 0.1) second-order corrector, and
// the step to 0.995 of the boundary. False if the factorisation fails.
bool StagewiseQp::mehrotra_step(const StagewiseQpData& d, int m, Real mu, Real gscale, bool safe) noexcept {
  const int N = d.N;
  const size_t nc = static_cast<size_t>(N) * kC;
  for (size_t i = 0; i < nc; ++i) {
    inv_s_[i] = on_[i] ? 1.0 / s_[i] : 0.0;
    w_[i] = lam_[i] * inv_s_[i];
    rp_[i] = on_[i] ? g_[i] - s_[i] : 0.0;
  }
  if (!factor(d)) return false;
  // Predictor (affine scaling), then Mehrotra's centring and second-order corrector.
  solve_direction(d, 0.0, false);
  const Real a_aff = max_step();
  Real mu_aff = 0.0;
  for (size_t i = 0; i < nc; ++i) {
    ds_aff_[i] = ds_[i];
    dlam_aff_[i] = dlam_[i];
    if (on_[i]) mu_aff += (s_[i] + a_aff * ds_[i]) * (lam_[i] + a_aff * dlam_[i]);
  }
  mu_aff = m > 0 ? mu_aff / m : 0.0;
  const Real ratio = mu > 0.0 ? mu_aff / mu : 0.0;
  const Real sigma = safe ? std::max(0.1, std::min(1.0, ratio * ratio * ratio)) : std::min(1.0, ratio * ratio * ratio);
  // The centring target stops at a tenth of the complementarity tolerance: smaller products buy
  // nothing, and their barrier weights cost the Newton step its accuracy. In float, driving mu
  // to 1e-16 let stationarity grow from 1e-6 to 2e-2 on random problem 297 of test_float32_qp's
  // rate rows (status 1). With the floor 1999 of its 2000 problems solve to the tolerance (were
  // 1994); double's presets take the same iterations.
  const Real floor = kCentringFloor * settings_.tol_comp * (1.0 + gscale);
  if (m > 0) solve_direction(d, std::max(sigma * mu, floor), !safe);
  const Real a = m > 0 ? std::min(1.0, 0.995 * max_step()) : 1.0;
  for (int k = 0; k < N; ++k) {
    u_[k] += a * du_[k];
    x_[k + 1] += a * dx_[k + 1];
  }
  for (size_t i = 0; i < nc; ++i) {
    if (!on_[i]) continue;
    s_[i] += a * ds_[i];
    lam_[i] += a * dlam_[i];
  }
  constraint_values(d);
  return true;
}

void StagewiseQp::relocate(std::ptrdiff_t delta) noexcept {
  for (Span<Vec4>* s : {&u_, &du_, &l_, &hu_, &gp_, &ub_best_}) s->relocate(delta);
  for (Span<Vec6>* s : {&x_, &dx_, &gx_, &xb_best_}) s->relocate(delta);
  for (Span<Mat44>* s : {&L_, &Yp_, &E_}) s->relocate(delta);
  Yx_.relocate(delta);
  for (Span<Real>* s : {&g_, &s_, &lam_, &ds_, &dlam_, &ds_aff_, &dlam_aff_, &w_, &inv_s_, &rp_, &t_, &sb_best_,
                          &lb_best_})
    s->relocate(delta);
  on_.relocate(delta);
  fixed_.relocate(delta);
}

}  // namespace tsr_rt
