#include "tsr_rt/inertia_estimator.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

#include "tsr_rt/equilibrium.hpp"
#include "tsr_rt/model.hpp"
#include "tsr_rt/mrp.hpp"
#include "tsr_rt/small_dense.hpp"
#include "tsr_rt/validate.hpp"

namespace tsr_rt {

namespace {

// J v = Phi(v) [Jxx, Jyy, Jzz, Jxy, Jxz, Jyz] for a symmetric J.
Eigen::Matrix<Real, 3, 6> inertia_regressor(const Vec3& v) noexcept {
  Eigen::Matrix<Real, 3, 6> F;
  F << v.x(), 0.0, 0.0, v.y(), v.z(), 0.0,
       0.0, v.y(), 0.0, v.x(), 0.0, v.z(),
       0.0, 0.0, v.z(), 0.0, v.x(), v.y();
  return F;
}

Vec9 theta_of(const Mat3& J, const Vec3& C) noexcept {
  Vec9 t;
  t << J(0, 0), J(1, 1), J(2, 2), J(0, 1), J(0, 2), J(1, 2), C;
  return t;
}

}  // namespace

Mat3 InertiaEstimator::inertia_of(const Vec9& theta) const noexcept {
  Mat3 J;
  J << theta(0), theta(3), theta(4), theta(3), theta(1), theta(5), theta(4), theta(5), theta(2);
  return J;
}

void InertiaEstimator::reset(const Params& p) noexcept {
  theta_nom_ = theta_of(p.J, p.C);
  // Scaled so that the J and C columns of the regressor are of one size: J entries in units of
  // the largest nominal principal moment, C in metres.
  const Real j_scale = Eigen::SelfAdjointEigenSolver<Mat3>(p.J, Eigen::EigenvaluesOnly).eigenvalues()(2);
  scale_ << Vec3::Constant(j_scale), Vec3::Constant(j_scale), Vec3::Ones();
  range_ << Vec3::Constant(p.adapt_J_range), Vec3::Constant(p.adapt_J_range), Vec3::Constant(p.adapt_C_range);
  p0_ = (0.5 * range_).cwiseAbs2();
  axis_ = tm_axis(p.alpha, p.beta);
  l0_ = p.l0;
  dT_ = p.dT;
  window_ = p.adapt_window;
  forgetting_ = p.adapt_forgetting;
  residual_std_ = p.adapt_residual_std;
  rate_noise_ = p.adapt_rate_noise;
  excitation_ = p.adapt_excitation;
  max_step_ = p.adapt_max_step;
  counts_ = EstimatorCounts{};
  restore_nominal();
}

void InertiaEstimator::restore_nominal() noexcept {
  P_ = p0_.asDiagonal();
  delta_ls_.setZero();
  delta_used_.setZero();
  J_used_ = inertia_of(theta_nom_);
  C_used_ = theta_nom_.tail<3>();
  adapted_ = false;
  clear_window();
}

void InertiaEstimator::clear_window() noexcept {
  Y_.setZero();
  z_.setZero();
  in_window_ = 0;
}

Mat3 InertiaEstimator::ls_inertia() const noexcept {
  return inertia_of(theta_nom_ + scale_.cwiseProduct(delta_ls_));
}

Vec3 InertiaEstimator::ls_capture_point() const noexcept {
  return theta_nom_.tail<3>() + delta_ls_.tail<3>();
}

EstimatorEvent InertiaEstimator::fallback() noexcept {
  restore_nominal();
  ++counts_.fallbacks;
  return EstimatorEvent::kFallback;
}

EstimatorEvent InertiaEstimator::add_interval(const IntervalData& d, const Params& now) noexcept {
  const bool finite = d.sigma_a.allFinite() && d.omega_a.allFinite() && d.T_a.allFinite() && d.u.allFinite() &&
                      d.sigma_b.allFinite() && d.omega_b.allFinite() && d.T_b.allFinite();
  if (!finite) {
    ++counts_.rejected;
    return EstimatorEvent::kRejected;
  }
  const Vec3 ba = mrp::dcm(d.sigma_a) * d.T_a, bb = mrp::dcm(d.sigma_b) * d.T_b;
  const Real h = 0.5 * dT_;
  Mat39 Y;
  Y.leftCols<6>() = inertia_regressor(d.omega_b - d.omega_a) +
                    h * (mrp::skew(d.omega_a) * inertia_regressor(d.omega_a) +
                         mrp::skew(d.omega_b) * inertia_regressor(d.omega_b));
  Y.rightCols<3>() = h * mrp::skew(ba + bb);  // (b_a + b_b) x C, moved to the left side
  const Vec3 z = d.u.tail<3>() * dT_ + (l0_ + d.u(0)) * h * axis_.cross(ba + bb);
  Y_ += Y;
  z_ += z;
  if (!Y_.allFinite() || !z_.allFinite()) {  // finite data whose products overflowed
    clear_window();
    ++counts_.rejected;
    return EstimatorEvent::kRejected;
  }
  if (++in_window_ < window_) return EstimatorEvent::kAccumulated;
  const EstimatorEvent e = update(now);
  clear_window();
  return e;
}

EstimatorEvent InertiaEstimator::update(const Params& now) noexcept {
  // A still debris shows nothing of J: its window would only feed the rate noise into J.
  if (!(Y_.leftCols<6>().norm() >= excitation_ * rate_noise_)) {
    ++counts_.not_excited;
    return EstimatorEvent::kNotExcited;
  }
  const Mat39 H = Y_ * scale_.asDiagonal();
  const Vec3 e = z_ - Y_ * (theta_nom_ + scale_.cwiseProduct(delta_ls_));
  // The residual's covariance: the model/measurement part and the rate noise through J,
  // J (w_end - w_start) with two independent endpoint errors.
  const Mat3 Rn = residual_std_ * residual_std_ * Mat3::Identity() +
                  2.0 * rate_noise_ * rate_noise_ * (J_used_ * J_used_.transpose());
  // lazyProduct: coefficient-based products, as Eigen picks for the smaller fixed sizes; the
  // 3 x 9 x 9 ones would otherwise go through its blocked GEMM, which links malloc.
  const Mat39 HP = H.lazyProduct(P_);
  Mat3 S = HP.lazyProduct(H.transpose()) + Rn;
  if (!cholesky_in_place(S)) return fallback();
  Mat39 PHt_t = HP;  // (P H' S^-1)' = S^-1 H P, P symmetric
  cholesky_solve(S, PHt_t);
  const Eigen::Matrix<Real, 9, 3> K = PHt_t.transpose();
  Vec9 delta_ls = delta_ls_ + K * e;
  Mat9 P = P_ - K.lazyProduct(HP);
  P = (0.5 * (P + P.transpose())).eval();
  // Forget, but never beyond the prior's trace: no wind-up when the excitation fades.
  const Real tr = P.trace(), tr0 = p0_.sum();
  if (tr > 0.0) P *= std::max(1.0, std::min(1.0 / forgetting_, tr0 / tr));
  if (!delta_ls.allFinite() || !P.allFinite() || !(P.diagonal().minCoeff() >= 0.0)) return fallback();
  // What the model uses: towards delta_ls by at most max_step of the trust region, inside it.
  Vec9 step = delta_ls - delta_used_;
  const Real ratio = step.cwiseAbs().cwiseQuotient(range_).maxCoeff() / max_step_;
  if (ratio > 1.0) step /= ratio;
  const Vec9 delta_used = (delta_used_ + step).cwiseMax(-range_).cwiseMin(range_);
  const Vec9 theta = theta_nom_ + scale_.cwiseProduct(delta_used);
  const Mat3 J = inertia_of(theta);
  if (!theta.allFinite() || !rigid_body_inertia(J)) return fallback();
  // The model with this J and C must stay inside validate()'s numerical envelope, at the
  // equilibrium of the new lever arm nearest to the one in use.
  Params cand = now;
  cand.J = J;
  cand.C = theta.tail<3>();
  if (!equilibrium(cand.C + l0_ * axis_, now.T, now.sigma_eq, 0.0, cand.sigma_eq) ||
      !validate_numerics(cand, nullptr, 0))
    return fallback();
  delta_ls_ = delta_ls;
  P_ = P;
  delta_used_ = delta_used;
  J_used_ = J;
  C_used_ = cand.C;
  adapted_ = true;
  ++counts_.updates;
  return EstimatorEvent::kUpdated;
}

}  // namespace tsr_rt
