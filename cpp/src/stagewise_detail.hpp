// What the stagewise QP's translation units share (cpp/src only, not installed): the
// constraint layout's indices and the small kernels of the Riccati recursion.
#pragma once

#include <limits>

#include "tsr_rt/small_dense.hpp"
#include "tsr_rt/stagewise_qp.hpp"

namespace tsr_rt::stagewise_detail {

inline constexpr int kC = StagewiseQp::kCons;
inline constexpr Real kPolishWeight = Precision::kIpPolishWeight;  // a polish penalty over the gradient scale (polish())
// The gradient scale above which solve() starts from the multipliers centred on it rather than
// from unit ones (the unit ones are then under 0.1 % of the gradient).
inline constexpr Real kScaledStartGradient = 1e3;
// The lowest centring target of a Newton step, over tol_comp (1 + the gradient scale).
inline constexpr Real kCentringFloor = 0.1;
// polish(): an active bound's wrong-signed multiplier up to this times tol (1 + the gradient
// scale) is rounding on a degenerate bound, and zeroed.
inline constexpr Real kDegenerateMultiplier = 0.1;
inline constexpr int kRefinements = 4;  // polish(): solves with a shifted target per factorisation
// A component of the stationarity residual below this times the magnitudes it is computed from
// (|R|(|u| + |p|), |S||u|, |r|, |multipliers|, and |B|' times the largest magnitude summed into
// the adjoint from that stage on, |Q||x| + |A|'|pi|) is rounding, and counts as met: 16 units
// of roundoff, the bound on a sum of 16 such terms (a stage's adjoint sums 12, a control's
// gradient up to 18). Weights over 10 to 14 decades sum terms of 1e4 to 1e7 into gradients of
// 1e-3 to 1e2 (envelope sets #231 and #878 of seed 1016), where no float iterate's computed
// stationarity meets tol_accept. The largest magnitude is carried rather than |A|' applied
// stage after stage: that product grows as |A|^N (1.3^60 on random problem 972 of
// test_float32_qp, which it would have passed at a stationarity of 2e-4).
inline constexpr Real kRoundingFloor = 8 * std::numeric_limits<Real>::epsilon();
// factor(): a stage's u-block that fails its Cholesky is shifted by this times its largest
// diagonal entry and factored again (the pivots' rounding is a few units of roundoff of it).
inline constexpr Real kFactorShift = 8 * std::numeric_limits<Real>::epsilon();
// factor()'s fallback (semidefinite_part()): sweeps of Jacobi rotations over P, at most. Each
// sweep squares the off-diagonal part's size once it is small; 10 end any 10 x 10 in float or double.
inline constexpr int kJacobiSweeps = 10;
// tol_accept's test of an iterate's primal residual and complementarity: with stationarity
// (Kkt::st_terms) <= tol_accept, what makes a stalled or capped iterate count as optimal.
inline bool rest_acceptable(const StagewiseQpSettings& s, Real rp, Real comp, Real gscale, Real bscale) noexcept {
  return rp <= s.tol_accept * (1.0 + bscale) && comp <= s.tol_accept_comp * (1.0 + gscale);
}
inline constexpr Real kInf = std::numeric_limits<Real>::infinity();
inline constexpr int kRateLo = 8, kRateHi = 9;
// Constraint i's other side: the other bound of the same component, or of the same rate row.
inline std::size_t other_side(std::size_t i) noexcept {
  const std::size_t j = i % kC;
  return j < kNu ? i + kNu : j < 2 * kNu ? i - kNu : j == kRateLo ? i + 1 : i - 1;
}

// Cholesky of a 4x4 symmetric matrix (lower triangle written into L, the upper zero). False
// unless positive definite.
inline bool cholesky4(const Mat44& H, Mat44& L) noexcept {
  L = H;
  if (!cholesky_in_place(L)) return false;
  L.triangularView<Eigen::StrictlyUpper>().setZero();
  return true;
}

// Solve L y = b in place (forward substitution); works on every column of b.
template <class M>
inline void lower_solve(const Mat44& L, M& b) noexcept {
  for (int c = 0; c < b.cols(); ++c)
    for (int i = 0; i < kNu; ++i) {
      Real v = b(i, c);
      for (int k = 0; k < i; ++k) v -= L(i, k) * b(k, c);
      b(i, c) = v / L(i, i);
    }
}
// Solve L' y = b in place (back substitution), one vector.
inline void upper_solve_t(const Mat44& L, Vec4& b) noexcept {
  for (int i = kNu - 1; i >= 0; --i) {
    Real v = b(i);
    for (int k = i + 1; k < kNu; ++k) v -= L(k, i) * b(k);
    b(i) = v / L(i, i);
  }
}

template <class V>
inline bool finite_vec(const V* v, int n) noexcept {
  if (v == nullptr) return true;
  for (int i = 0; i < n; ++i)
    if (!v[i].allFinite()) return false;
  return true;
}
template <class V>
inline bool no_nan(const V* v, int n) noexcept {
  if (v == nullptr) return true;
  for (int i = 0; i < n; ++i)
    if (v[i].hasNaN()) return false;
  return true;
}

}  // namespace tsr_rt::stagewise_detail
