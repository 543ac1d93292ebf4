// The stagewise interior point's termination policy over one solve: from the history of the
// scaled KKT merit, when to restart from the point centred on the gradient's scale, when to go
// on with plain centred steps, when rounding has taken over and the best iterate is returned,
// and when the active-set polish is tried. StagewiseQp::solve consults it once per iterate and
// carries out what it says (the iterate, the restart, the polish are the solver's); it holds
// no pointer and allocates nothing.
#pragma once

#include <algorithm>
#include <limits>

#include "stagewise_detail.hpp"
#include "tsr_rt/stagewise_qp.hpp"

namespace tsr_rt {
namespace stagewise_detail {

class Termination {
 public:
  // What solve() does with the iterate just assessed (besides keeping it when it improved).
  enum class Verdict { kStep, kRestart, kReturnBest };

  explicit Termination(const StagewiseQpSettings& s) noexcept : s_(s) {}

  // The iterate's merit and residuals (StagewiseQp::Kkt's, and the largest |bound| bscale).
  // improved (out): it is the one to return so far, to be kept. Returns what to do next.
  Verdict assess(Real merit, Real st_terms, Real rp, Real comp, Real gscale, Real bscale,
                 bool& improved) noexcept {
    // The best is not yet near the solution: above 1e4 tol_accept, and above 1e-2 whatever
    // the tolerance (float's 1e4 tol_accept is 1, the merit of an iterate that has done
    // nothing yet: envelope set #17 of seed 96 stopped there after 7 iterations, status 1,
    // where double restarts and converges).
    const Real far = std::min(Real(1e4) * s_.tol_accept, Real(1e-2));
    // acceptable: stationarity (to the size of its terms: weights over 18 decades leave the
    // plain one at 1e-7 of rounding, envelope sets #7882 and #7217 of seed 10016) and the
    // primal residual to tol_accept, complementarity to tol_accept_comp
    const bool ok = st_terms <= s_.tol_accept && rest_acceptable(s_, rp, comp, gscale, bscale);
    // The iterate to return: the lowest merit, but an acceptable one before any that is not.
    // In float the barrier weights near the solution cost the factorisation its accuracy, and
    // stationarity can grow while complementarity falls, and the merit with it: random problem
    // 208 of test_float32_qp's rate rows was acceptable at iteration 9, best by the merit at 10
    // and acceptable at none after (status 1).
    improved = ok ? !kept_ok_ || merit < kept_merit_ : !kept_ok_ && merit < kept_merit_;
    if (improved) {
      kept_merit_ = merit;
      kept_ok_ = ok;
    }
    // Progress of the unit-multiplier start: merit halved at least every kCrawl iterations. A
    // start whose merit crawls (weights over many decades: 29 iterations at merit 1.000 on
    // envelope set #2823 of seed 10016) is as stuck as one that stalls. kCrawl = 10 by the
    // envelope campaign: 6 restarted set #6438's slow but working start (8 capped steps), 15
    // left #2823 6 capped steps; tsr_rt_bench's iteration counts are the same with 6 and 10.
    // (#2823 itself now starts scaled, its gradient being 1e10 against unit multipliers.)
    if (merit < 0.5 * progress_) {
      progress_ = merit;
      since_progress_ = 0;
    } else {
      ++since_progress_;
    }
    // The stall rules follow the merit itself, the best merit so far. A restart starts that
    // history again: the restarted iterates' merits are on the gradient's scale (3e3 on set
    // #2823), and against the unit start's best (1, an iterate that has done nothing) each of
    // them counted as a stall and set safe steps for the rest of the solve.
    if (!restarted_ && since_progress_ >= kCrawl && best_ > far) {
      restarted_ = true;
      best_ = std::numeric_limits<Real>::infinity();
      since_best_ = 0;
      return Verdict::kRestart;
    }
    if (merit < best_) {
      best_ = merit;
      since_best_ = 0;
      // Safe steps treat a stall and end with it: with them kept to the end, set #2823's last
      // iterations cut mu 10-fold each, where the corrector takes it to tol in 3.
      safe_ = false;
    } else if (++since_best_ >= kStall && best_ > far) {
      if (!restarted_) {
        // Far from the solution and not improving from unit multipliers: start again from the
        // point centred on the gradient's scale, once; the cap counts both, and the kept
        // iterate of either is what a capped solve returns.
        restarted_ = true;
        best_ = std::numeric_limits<Real>::infinity();
        since_best_ = 0;
        return Verdict::kRestart;
      }
      // Mehrotra's corrector can cycle between the two sides of a narrow rate-row slab. Go on
      // with plain centred Newton steps.
      safe_ = true;
    }
    // Rounding has taken over (the barrier weights reach 1e20 near the solution and the
    // Newton steps degrade the multipliers): the kept iterate, optimal only if acceptable.
    if (since_best_ >= kStall && best_ <= far) return Verdict::kReturnBest;
    just_kept_ = improved;
    return Verdict::kStep;
  }

  // The polish's turn, counted: once mu is small (the active set is then mostly settled), at
  // the iterate just kept (a failed polish restores it exactly), and once more after mu fell
  // 100-fold. Its rounds do not count against max_iter.
  bool polish_now(Real mu, Real gscale) noexcept {
    if (s_.polish_rounds <= 0 || !just_kept_ || mu > s_.polish_mu * (1.0 + gscale) || mu > polish_next_ ||
        polish_tries_ >= kPolishTries)
      return false;
    polish_next_ = 1e-2 * mu;
    ++polish_tries_;
    return true;
  }

  void started_scaled() noexcept { restarted_ = true; }  // solve() began at the scaled start: no restart
  bool capped() const noexcept { return newton_ >= s_.max_iter; }  // the interior point's budget spent
  void stepped() noexcept { ++newton_; }
  bool safe() const noexcept { return safe_; }        // no second-order corrector, centring >= 0.1
  bool best_ok() const noexcept { return kept_ok_; }  // the kept iterate counts as optimal

 private:
  static constexpr int kStall = 3;        // iterations without a better merit, near the solution
  static constexpr int kCrawl = 10;       // iterations to halve the merit from the first start
  static constexpr int kPolishTries = 2;  // polishes per solve
  const StagewiseQpSettings& s_;
  Real best_ = std::numeric_limits<Real>::infinity();  // the best merit so far
  int since_best_ = 0;
  Real progress_ = std::numeric_limits<Real>::infinity();
  int since_progress_ = 0;
  // The kept iterate (the one a stalled or capped solve returns): its merit and whether it is
  // acceptable (assess()); just_kept_: the last assessed iterate is it.
  Real kept_merit_ = std::numeric_limits<Real>::infinity();
  bool kept_ok_ = false;
  bool just_kept_ = false;
  bool restarted_ = false;
  bool safe_ = false;
  Real polish_next_ = std::numeric_limits<Real>::infinity();  // mu below which to polish again
  int polish_tries_ = 0;
  int newton_ = 0;  // interior-point iterations (iter_ also counts the polish's factorisations)
};

}  // namespace stagewise_detail
}  // namespace tsr_rt
