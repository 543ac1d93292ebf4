// The stagewise QP's active-set polish: the constraints marked active as equalities, one
// factorisation a round, accepted only at a KKT point.
#include "tsr_rt/stagewise_qp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "stagewise_detail.hpp"

namespace tsr_rt {

using namespace stagewise_detail;

// The active-set polish: take the constraints marked active (w_ > 0) as equalities, drop the
// others, and solve that equality-constrained QP with one factorisation, each active constraint
// as a penalty of weight w_ (at least 1e12 times the gradient scale: its residual is its
// multiplier over that weight, far below the tolerance); the multipliers come from stationarity.
// A guess is corrected as an active-set method would, up to `rounds` factorisations in all (at
// least one): a violated constraint joins, an active one whose multiplier came out
// on the other side of its component leaves. The result is accepted only if it meets the
// convergence merit, so the polished point is then a KKT point of the QP, its unique solution,
// whatever the guess was; otherwise the caller restores its iterate. Each factorisation counts
// as an iteration. Why (bench/results/long-horizons.md): near the solution the interior point
// reduces mu only about 7-fold an iteration (weakly active bounds, s and lam both going to 0,
// where an MPC plan rests on a bound), and the tolerance of 1e-14 on every product then costs
// 8-10 iterations after the active set is known; and the plan's own active set is most often
// the solution's, which no interior point can start from.
//
// A penalty leaves each active constraint violated by its multiplier over its weight. Float's
// weight (kIpPolishWeight, 3e3) cannot make that small, so the same factorisation is used again
// with the target shifted by the multiplier just found (an augmented-Lagrangian step:
// rp_i = g_i + lam_i / w_i), which leaves the violation the multiplier's change over the weight.
// A refinement comes where the active set stands but the merit is not met; it costs one solve
// and no factorisation, and they go on while the merit halves, up to kRefinements after a
// factorisation. In double the penalty of 1e12 mostly meets the merit at once.
bool StagewiseQp::polish(const StagewiseQpData& d, int m, Real bscale, Real weight, int rounds) noexcept {
  const size_t nc = static_cast<size_t>(N_) * kC;
  for (size_t i = 0; i < nc; ++i) inv_s_[i] = 0.0;
  int factorisations = 1, refinements = 0;  // refinements: since the last factorisation
  Real last = std::numeric_limits<Real>::infinity();  // the merit before the last refinement
  for (;;) {
    ++iter_;
    const bool refine = refinements > 0;
    for (size_t i = 0; i < nc; ++i)  // the step to g_i + a_i'dz = 0, or to lam_i / w_i
      rp_[i] = w_[i] > 0.0 ? g_[i] - (refine ? lam_[i] / w_[i] : Real(0)) : Real(0);
    if (!refine && !factor(d)) return false;
    solve_direction(d, 0.0, false);
    for (int k = 0; k < N_; ++k) {
      u_[k] += du_[k];
      x_[k + 1] += dx_[k + 1];
    }
    constraint_values(d);
    for (size_t i = 0; i < nc; ++i) {
      // Every multiplier is assigned afresh, a missing bound's too: a round's assignment can
      // put one on the missing side of a component whose active side came out with the wrong
      // sign, and that active side then leaves; kept, it made the next round's merit inf
      // (random problems 229, 257, 574 and 855 of test_float32_qp's rate rows).
      lam_[i] = 0.0;
      if (!on_[i]) continue;
      // An active constraint is an equality here: its slack is 0 and its |g| the primal
      // residual (rounding leaves it either side); an inactive one keeps its violation there.
      s_[i] = w_[i] > 0.0 ? Real(0) : std::max(g_[i], Real(0));
    }
    Kkt r = kkt(d, m, bscale, true);
    // A degenerate active bound (its multiplier is 0 at the solution) can be assigned one of the
    // wrong sign by rounding, which lands on the inactive other side and fails complementarity.
    // Zeroed, the bound stays an equality with multiplier 0, and stationarity moves by a tenth of
    // tol a multiplier (u[0]'s gradient takes up to three: its box and two rate rows; the merit
    // below still decides): the paper scenario at N = 20, nearing its thrust bound, dropped such bounds
    // (multipliers of 4e-12 to 1e-11) one a round, 4 rounds a sample.
    bool zeroed = false;
    for (size_t i = 0; i < nc; ++i) {
      if (w_[i] > 0.0 || lam_[i] <= 0.0 || fixed_box(i) || w_[other_side(i)] == 0.0) continue;
      if (lam_[i] > kDegenerateMultiplier * settings_.tol * (1.0 + r.gscale)) continue;
      lam_[i] = 0.0;
      zeroed = true;
    }
    if (zeroed) r = kkt(d, m, bscale, false);
    if (r.merit <= settings_.tol) return true;
    bool changed = false;
    for (size_t i = 0; i < nc; ++i) {
      if (on_[i] && w_[i] == 0.0 && g_[i] < -settings_.tol * (1.0 + bscale)) {
        w_[i] = weight;
        changed = true;
      }
    }
    for (size_t i = 0; i < nc; ++i) {
      if (w_[i] > 0.0 || lam_[i] <= 0.0 || fixed_box(i)) continue;
      const size_t other = other_side(i);
      if (w_[other] > 0.0) {
        w_[other] = 0.0;
        changed = true;
      }
    }
    if (!changed) {  // the active set stands: refine while that pays
      if (!std::isfinite(r.merit) || r.merit > 0.5 * last || refinements >= kRefinements) return false;
      last = r.merit;
      ++refinements;
      continue;
    }
    if (factorisations >= rounds) return false;
    ++factorisations;
    last = std::numeric_limits<Real>::infinity();
    refinements = 0;
  }
}

// The warm start (d.warm): the polish from the zero step, with the constraints that the plan
// itself meets with equality as the guess (the previous solution's active set, shifted with the
// plan). False: the iterate is back at initial_point's.
bool StagewiseQp::warm_polish(const StagewiseQpData& d, int& m, Real& bscale) noexcept {
  for (int k = 0; k < N_; ++k) {
    Vec4 u = Vec4::Zero();
    for (int j = 0; j < kNu; ++j)
      if (fixed_[static_cast<size_t>(k) * kNu + j]) u(j) = u_[k](j);  // initial_point's value
    u_[k] = u;
  }
  simulate(d);
  constraint_values(d);
  // the objective's gradient pieces at the zero step
  const Real weight = kPolishWeight * (1.0 + stationarity(d).gscale);
  const size_t nc = static_cast<size_t>(N_) * kC;
  for (size_t i = 0; i < nc; ++i) w_[i] = on_[i] && g_[i] <= Precision::kIpPolishActive * (1.0 + bscale) ? weight : 0.0;
  if (polish(d, m, bscale, weight, settings_.warm_polish_rounds)) return true;
  initial_point(d, false, m, bscale);
  return false;
}

}  // namespace tsr_rt
