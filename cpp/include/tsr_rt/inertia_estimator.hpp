// Online estimate of the debris inertia J (all six entries) and the capture point C (body
// frame) for Params::adaptive: recursive least squares with forgetting on Euler's equation,
//
//   J w' + w x (J w) = tau_F + (C + (l0 + dl) a) x R(sigma) T          (Eqs. 1-2, plant.cpp)
//
// which is linear in theta = [Jxx, Jyy, Jzz, Jxy, Jxz, Jyz, Cx, Cy, Cz]. Integrated over a
// sample interval (trapezoid, u held) it needs no differentiation of the measured rate:
//
//   J (w_b - w_a) + dT/2 (w_a x J w_a + w_b x J w_b) + dT/2 (b_a + b_b) x C
//       = tau_F dT + (l0 + dl) dT/2 a x (b_a + b_b),        b = R(sigma) T (body axes),
//
// and summed over adapt_window intervals, so that the signal grows with the window while the
// rate noise enters J (w_end - w_start) once (a per-sample fit is swamped by it, and biased
// towards J = 0: the noise is in the regressor).
//
// Two estimates are kept: the least-squares one, theta_ls, and the one the model uses,
// theta_used, which follows theta_ls by at most adapt_max_step of the trust region per update
// and never leaves the trust region (clipping theta_ls itself would throw away the data the
// covariance has already counted, and it then stalls away from the truth). Guards:
//  - a window counts only if its data are finite, and updates only if it is excited
//    (adapt_excitation): no update and no forgetting while the debris is still;
//  - the covariance trace never exceeds the prior's (forgetting stops there): no wind-up;
//  - theta_used must give a rigid body's inertia J (rigid_body_inertia), and with it the numerical envelope
//    of validate_numerics (RK4 substep, sampling, control authority) must hold;
//  - a failed guard, or a non-finite result, falls back to the nominal values and the prior.
// Nothing here allocates or throws. Units: SI throughout (J kg m^2, C m).
#pragma once

#include "tsr_rt/types.hpp"

namespace tsr_rt {

using Vec9 = Eigen::Matrix<Real, 9, 1>;
using Mat9 = Eigen::Matrix<Real, 9, 9>;
using Mat39 = Eigen::Matrix<Real, 3, 9>;

// What the controller saw over one sample interval [t_a, t_b], t_b - t_a = dT.
struct IntervalData {
  Vec3 sigma_a = Vec3::Zero();  // measured MRP LVLH -> body at t_a (either MRP set)
  Vec3 omega_a = Vec3::Zero();  // measured body rate at t_a [rad/s]
  Vec3 T_a = Vec3::Zero();      // tension measurement in use at t_a, LVLH [N]
  Vec4 u = Vec4::Zero();        // control held over the interval [dl m, tau_F N m]
  Vec3 sigma_b = Vec3::Zero();  // the same at t_b
  Vec3 omega_b = Vec3::Zero();
  Vec3 T_b = Vec3::Zero();
};

// What add_interval did with an interval.
enum class EstimatorEvent : int {
  kAccumulated = 0,  // added to the current window, no update yet
  kUpdated = 1,      // window complete: theta_ls and theta_used updated
  kNotExcited = 2,   // window complete but not excited: discarded, nothing else changed
  kRejected = 3,     // non-finite data (or a window that overflowed): discarded
  kFallback = 4,     // a guard failed: back to the nominal values and the prior
};

struct EstimatorCounts {
  int updates = 0;      // kUpdated windows
  int not_excited = 0;  // kNotExcited windows
  int rejected = 0;     // kRejected intervals or windows
  int fallbacks = 0;    // kFallback events
};

class InertiaEstimator {
 public:
  // p (in): the nominal J and C, the geometry (alpha, beta, l0), dT and the adapt_* tuning
  // (docs/parameters.md). Starts at the nominal values with the prior covariance.
  void reset(const Params& p) noexcept;

  // Back to the nominal values and the prior covariance; the window restarts; counts kept.
  void restore_nominal() noexcept;

  // d (in): one sample interval. now (in): the controller's parameters at t_b (T and
  // sigma_eq as it uses them; J and C nominal), for the envelope check of a new theta_used.
  // Returns what was done; after kUpdated or kFallback the model's J and C have changed.
  EstimatorEvent add_interval(const IntervalData& d, const Params& now) noexcept;

  // The J [kg m^2] and C [m, body] the model uses: theta_used (nominal until the first update).
  const Mat3& inertia() const noexcept { return J_used_; }
  const Vec3& capture_point() const noexcept { return C_used_; }
  // The least-squares estimate theta_ls (not guarded: for diagnostics).
  Mat3 ls_inertia() const noexcept;
  Vec3 ls_capture_point() const noexcept;
  // Covariance of theta_ls in scaled units (J entries / largest nominal principal moment, C in m).
  const Mat9& covariance() const noexcept { return P_; }
  const EstimatorCounts& counts() const noexcept { return counts_; }
  // Whether theta_used differs from the nominal values.
  bool adapted() const noexcept { return adapted_; }

 private:
  // The RLS step on the completed window (Y_, z_) and the guards; now (in): as add_interval.
  EstimatorEvent update(const Params& now) noexcept;
  // restore_nominal() and count it: what every failed guard does.
  EstimatorEvent fallback() noexcept;
  void clear_window() noexcept;
  // theta (in): [Jxx, Jyy, Jzz, Jxy, Jxz, Jyz, C] in SI units. Returns the symmetric J [kg m^2].
  Mat3 inertia_of(const Vec9& theta) const noexcept;

  Vec9 theta_nom_ = Vec9::Zero();  // nominal [J entries, C]
  Vec9 scale_ = Vec9::Ones();      // theta = theta_nom + scale .* delta
  Vec9 range_ = Vec9::Ones();      // trust region half-widths of delta
  Vec9 p0_ = Vec9::Ones();         // prior covariance of delta, diagonal: (range / 2)^2
  Mat9 P_ = Mat9::Identity();      // covariance of delta_ls
  Vec9 delta_ls_ = Vec9::Zero();
  Vec9 delta_used_ = Vec9::Zero();
  Mat3 J_used_ = Mat3::Identity();
  Vec3 C_used_ = Vec3::Zero();
  Mat39 Y_ = Mat39::Zero();  // the window's regressor, unscaled
  Vec3 z_ = Vec3::Zero();    // and its right-hand side [N m s]
  int in_window_ = 0;
  Vec3 axis_ = Vec3::Zero();  // TM axis a
  Real l0_ = 1.0, dT_ = 0.1;
  int window_ = 1;
  Real forgetting_ = 1.0, residual_std_ = 1.0, rate_noise_ = 0.0, excitation_ = 0.0, max_step_ = 1.0;
  EstimatorCounts counts_;
  bool adapted_ = false;
};

}  // namespace tsr_rt
