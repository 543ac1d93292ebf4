// The stagewise (uncondensed) QP of the controller's OCP, solved by a primal-dual interior
// point method whose Newton systems are factored by a Riccati recursion: the cost of a solve is
// linear in the horizon N (HPIPM's approach for ocp_qp; our own code).
//
// Problem form (x_k in R^6, u_k in R^4, p_k = u_{k-1} the previous control, p_0 given):
//     minimise   sum_{k=0}^{N-1} [ 1/2 x_k'Q x_k + q_k'x_k                     (k >= 1 only)
//                                 + 1/2 (u_k - p_k)'R (u_k - p_k) + 1/2 u_k'S u_k + r_k'u_k ]
//                + 1/2 x_N'Q_N x_N + q_N'x_N
//     subject to x_{k+1} = A_k x_k + B_k u_k + c_k,  x_0 given
//                lb_k <= u_k <= ub_k                       (box; +-inf = none)
//                lo_k <= u_k[0] - p_k[0] <= hi_k           (the TM rate rows, optional)
// The Delta-u cost and the rate rows are exact: the previous control p_k is a state of the
// recursion (value function in [x_k; p_k], 10 states, with the shift p_{k+1} = u_k exploited).
// R must be positive definite (then the reduced Hessian is, whatever Q, Q_N and S >= 0 are).
//
// An interior point, because its iteration count does not grow with N and each iteration is
// one O(N) Riccati factorisation; an active set refactorises per change, and the changes grow
// with N. The measurements and the alternatives weighed are in one place:
// docs/design.md, "Why an interior point with a Riccati factorisation".
//
// Two active-set steps around the interior point (polish(), measured in
// bench/results/long-horizons.md): a warm start (StagewiseQpData::warm) first tries the constraints that the zero
// step, i.e. the controller's shifted plan, meets with equality, and the interior point, once
// mu is small, tries the constraints its iterate has settled on. Either guess is solved as an
// equality-constrained QP by the same Riccati factorisation, corrected a few times as an active
// set method would, and kept only if it meets the convergence test: then it is the solution, to
// rounding. On the controller's QPs the warm start alone solves the median step in one
// factorisation; the polish cuts the interior point's tail of linear convergence (weakly active
// bounds), about 19 -> 11 iterations at N = 50.
//
// A component whose box has no width (lb = ub, e.g. thrust bounds 0 for tether-only control)
// is fixed there and eliminated from its stage's Newton system: an interior point has no
// interior to approach it from, and needed tens of extra iterations for it.
//
// Feasibility is decided exactly before the iterations: the box is separable and the rate rows
// couple only the u[0] chain, so an interval sweep along that chain proves infeasibility.
//
// All memory is laid out by the constructor (heap block of its own, or a caller's Arena);
// solve() never allocates and never throws.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#include "tsr_rt/arena.hpp"
#include "tsr_rt/heap_block.hpp"
#include "tsr_rt/qp.hpp"
#include "tsr_rt/span.hpp"
#include "tsr_rt/types.hpp"

namespace tsr_rt {

using Mat46 = Eigen::Matrix<Real, kNu, kNx>;

// One problem, borrowed: every pointer must stay valid during solve().
struct StagewiseQpData {
  int N = 0;
  const Mat66* A = nullptr;   // N
  const Mat64* B = nullptr;   // N
  const Vec6* c = nullptr;    // N defects, null for none
  Mat66 Q = Mat66::Zero();    // weight on x_1..x_{N-1}
  Mat66 QN = Mat66::Zero();   // weight on x_N
  Mat44 R = Mat44::Identity();  // weight on u_k - p_k (positive definite)
  Mat44 S = Mat44::Zero();    // weight on u_k
  const Vec6* q = nullptr;    // N+1 linear terms on x_0..x_N (q_0 unused), null for none
  const Vec4* r = nullptr;    // N linear terms on u_k, null for none
  const Vec4* lb = nullptr;   // N, null for none
  const Vec4* ub = nullptr;   // N, null for none
  const Real* lo = nullptr;  // N rate-row bounds; both null: no rate rows
  const Real* hi = nullptr;
  Vec6 x0 = Vec6::Zero();
  Vec4 p0 = Vec4::Zero();
  // Warm start: first try the active set that the zero step (u = 0, the plan itself) meets with
  // equality, then the interior point if that guess does not polish to the solution.
  bool warm = false;
};

struct StagewiseQpSettings {
  int max_iter = 100;    // cap on interior-point (Newton) iterations per solve; the polish's
                         // factorisations come on top (at most warm_polish_rounds + 2 polish_rounds)
  Real tol = Precision::kIpTol;    // stop when the scaled stationarity and primal residual are below
                         // this, and
  Real tol_comp = Precision::kIpTolComp;  // every complementarity product s_i lam_i below this (scaled): a
                            // constraint inactive by 1e-6 then carries a multiplier < 1e-8
  Real tol_accept = Precision::kIpTolAccept;  // when rounding stalls the iteration (3 iterations without a better
                             // scaled KKT merit) or max_iter is reached, the best iterate counts
                             // as optimal if its stationarity (relative to the largest term it
                             // sums) and primal residual are below this and every s_i lam_i
                             // below tol_accept_comp; otherwise kIterationLimit
  Real tol_accept_comp = Precision::kIpTolAcceptComp;  // (scaled by 1 + the gradient scale)
  Real polish_mu = Precision::kIpPolishMu;  // the active-set polish is tried once the mean s_i lam_i is below
                            // this (times 1 + the gradient scale), once more after a 100-fold fall
  int polish_rounds = 4;    // factorisations per polish (the guess and its corrections); 0: no
                            // polish, and no warm start (StagewiseQpData::warm)
  // Factorisations of the warm start's polish (the previous plan's active set, shifted). In a
  // transient the active set moves by several bounds a sample: with 4, the paper scenario at
  // N = 20 took 12 iterations at p90 and p99 (`tsr_rt_bench 20 2000 3 0`), a failed warm polish
  // and the interior point after it.
  int warm_polish_rounds = 8;
};

class StagewiseQp {
 public:
  // Every pointer into the arena moved by delta bytes: this solver as a byte copy of one laid
  // out in another block (Controller::restore). Allocates nothing.
  void relocate(std::ptrdiff_t delta) noexcept;
  static constexpr int kCons = 10;  // per stage: 4 lower, 4 upper, rate lower, rate upper

  StagewiseQp() noexcept = default;
#if TSR_RT_EXCEPTIONS
  // Capacity N_max stages, in a heap block of its own (throws std::bad_alloc). Hosted builds only.
  explicit StagewiseQp(int N_max);
#endif
  // The same in `arena` (which must outlive the solver); allocates nothing. A sizing Arena only
  // counts the bytes (the solver is then not usable).
  StagewiseQp(int N_max, Arena& arena) noexcept;
  static std::size_t required_bytes(int N_max) noexcept;

  int N_max() const noexcept { return N_max_; }
  StagewiseQpSettings& settings() noexcept { return settings_; }

  // Solve d. iterations() counts every factorisation (interior-point steps and polish rounds).
  // Returns kOptimal, kIterationLimit (u, x: the best iterate), kInfeasible (proved
  // before any iteration; u, x untouched), kNumericalFailure (a non-positive-definite Riccati
  // block or a non-finite iterate) or kInvalidInput (N out of capacity, missing A/B, non-finite
  // data, NaN bounds).
  QpStatus solve(const StagewiseQpData& d) noexcept;

  // After solve(): the solution (u: N, x: N+1), interior-point iterations, and multipliers
  // with the DenseQp sign convention: y > 0 at a lower bound, y < 0 at an upper bound.
  const Vec4& u(int k) const noexcept { return u_[static_cast<size_t>(k)]; }
  const Vec6& x(int k) const noexcept { return x_[static_cast<size_t>(k)]; }
  Vec4 box_multiplier(int k) const noexcept;
  Real rate_multiplier(int k) const noexcept;
  int iterations() const noexcept { return iter_; }
  std::size_t buffer_bytes() const noexcept { return buffer_bytes_; }

 private:
  void layout(Arena& arena) noexcept;
  bool feasible(const StagewiseQpData& d) const noexcept;
  // The starting iterate (u_, x_, s_, lam_, on_); scaled: multipliers centred on the gradient's
  // scale (the restart). m (out): finite constraints; bscale (out): largest |bound|.
  void initial_point(const StagewiseQpData& d, bool scaled, int& m, Real& bscale) noexcept;
  void simulate(const StagewiseQpData& d) noexcept;           // x_ from u_
  void constraint_values(const StagewiseQpData& d) noexcept;  // g_ from u_
  void keep_best(bool save) noexcept;
  Mat44 coupling(const StagewiseQpData& d, int k) const noexcept;  // R + rate weights e0 e0'
  bool factor(const StagewiseQpData& d) noexcept;              // backward Riccati with weights w_
  bool riccati(const StagewiseQpData& d, bool clamp) noexcept;  // factor()'s recursion; clamp: P kept >= 0
  void solve_direction(const StagewiseQpData& d, Real sigma_mu, bool corrector) noexcept;
  Real max_step() const noexcept;
  // assign: the polish's multipliers, those of the constraints with w_ > 0, from the gradient
  // also writes gx_, hu_, gp_
  struct Stationarity {
    Real st = 0.0;      // the residual over 1 + gscale
    Real gscale = 0.0;  // the largest |gradient of the objective| and |multiplier|
    Real terms = 0.0;   // the largest term the gradient sums, gscale included
    // stationarity_pass<true> only: the residual over 1 + terms (Kkt's st_terms), each
    // component's over the larger of that and its rounding floor (kRoundingFloor).
    Real st_terms_rounded = 0.0;
  };
  Stationarity stationarity(const StagewiseQpData& d, bool assign = false) noexcept;
  // The pass itself; kRounded: also the rounded residuals, on the scales of plain (this
  // iterate's stationarity(), not null then; assign false). A template so that the plain pass,
  // which runs on every iterate, carries none of the rounded one's code.
  template <bool kRounded>
  Stationarity stationarity_pass(const StagewiseQpData& d, bool assign, const Stationarity* plain) noexcept;
  struct Kkt {
    Real mu = 0.0, st = 0.0, rp = 0.0, comp = 0.0, gscale = 0.0, merit = 0.0;
    // Stationarity over the largest of the terms it sums (R (u - p), S u + r, B' pi, the
    // multipliers) rather than their sum: rounding leaves about 1e-16 of that; a component
    // under its rounding floor (stagewise_detail.hpp's kRoundingFloor) counts as met. It only
    // decides whether a returned best iterate counts as optimal, never the iteration's course.
    Real st_terms = 0.0;
  };
  Kkt kkt(const StagewiseQpData& d, int m, Real bscale, bool assign) noexcept;
  bool polish(const StagewiseQpData& d, int m, Real bscale, Real weight, int rounds) noexcept;
  // The polish's u[0] multipliers, y = v + c t in one parameter t (stationarity(), assign).
  struct U0Chain {
    int start = -1;  // the stage that introduced t; -1: no t
    Real c = 0.0;  // t's coefficient in the rate row k+1's multiplier
    Real lo = -std::numeric_limits<Real>::infinity(), hi = std::numeric_limits<Real>::infinity();
    // y = v + c t must be >= 0 (a lower side only active) or <= 0 (an upper side only).
    void bound(Real v, Real coef, bool lower, bool upper) noexcept {
      if (start < 0 || coef == Real(0.0) || lower == upper) return;
      const Real t0 = -v / coef;
      if (lower == (coef > Real(0.0))) lo = std::max(lo, t0);
      else hi = std::min(hi, t0);
    }
    Real pick() const noexcept {  // a value the signs admit (the middle, or the one finite end)
      if (std::isfinite(lo) && std::isfinite(hi)) return Real(0.5) * (lo + hi);
      return std::isfinite(lo) ? lo : std::isfinite(hi) ? hi : Real(0.0);
    }
  };
  void assign_u0(int k, Vec4& gu, U0Chain& chain, Real& scale) noexcept;
  void resolve_u0(U0Chain& chain, Real t, int from, Real& scale) noexcept;
  bool warm_polish(const StagewiseQpData& d, int& m, Real& bscale) noexcept;
  // d (in): sizes, pointers and values solve() can take (no NaN; bounds may be infinite).
  bool valid_input(const StagewiseQpData& d) const noexcept;
  // One interior-point iteration on d (in) from the iterate (in/out): m (in) finite
  // constraints, mu (in) the barrier, gscale (in) the gradient scale (the centring target's
  // floor), safe (in) plain centred steps. False: factor() failed.
  bool mehrotra_step(const StagewiseQpData& d, int m, Real mu, Real gscale, bool safe) noexcept;

  int N_max_ = 0;
#if TSR_RT_EXCEPTIONS
  HeapBlock owned_;
#endif
  std::size_t buffer_bytes_ = 0;
  StagewiseQpSettings settings_;
  int iter_ = 0;
  int N_ = 0;
  bool rows_ = false;
  Span<Vec4> u_, du_;         // N
  Span<Vec6> x_, dx_;         // N+1
  Span<Mat44> L_, Yp_, E_;    // N: Cholesky of the u-block H_uu = M + E, L^-1 H_up, E
  Span<Mat46> Yx_;            // N: L^-1 H_ux
  Span<Vec4> l_;              // N: L^-1 times the reduced gradient
  // Per stage, kCons entries each: constraint values g (>= 0 at a feasible point), slacks s,
  // multipliers lam, their steps, the affine steps (corrector), the barrier weights, and a mask.
  Span<Real> g_, s_, lam_, ds_, dlam_, ds_aff_, dlam_aff_, w_;
  Span<Real> inv_s_, rp_, t_;  // per iteration: 1/s, g - s, the gradient terms (0 if absent)
  // Per iteration (stationarity() writes them): the objective's gradient pieces at the
  // iterate, W x + q on the states, S u + r on the controls, -R (u - p) on the previous control.
  Span<Vec6> gx_;
  Span<Vec4> hu_, gp_;
  // The best iterate so far (by the scaled KKT merit), returned when rounding stalls.
  Span<Vec4> ub_best_;
  Span<Vec6> xb_best_;
  Span<Real> sb_best_, lb_best_;
  Span<char> on_;
  Span<char> fixed_;  // N x kNu: the component's box has no width (lb = ub), its step is 0
  // Constraint i (stage i / kCons) is a side of a fixed component's box: not a barrier term.
  bool fixed_box(std::size_t i) const noexcept {
    const std::size_t j = i % kCons;
    return j < 2 * kNu && fixed_[i / kCons * kNu + j % kNu];
  }
  // The multiplier y of a two-sided pair: y > 0 on the lower side (index lo), y < 0 the upper.
  void set_pair(std::size_t lo, std::size_t hi, Real y) noexcept {
    lam_[lo] = std::max(y, Real(0.0));
    lam_[hi] = std::max(-y, Real(0.0));
  }
  bool has_fixed(int k) const noexcept {
    const char* f = fixed_.data() + static_cast<size_t>(k) * kNu;
    return f[0] || f[1] || f[2] || f[3];
  }
};

}  // namespace tsr_rt
