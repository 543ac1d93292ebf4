// The adaptive estimator (inertia_estimator.hpp) on intervals of the simulator's plant
// (tsr_rt::Plant, Eqs. 1-2 with its own RK4): the truth is the plant's J and C, not anything
// the estimator computes.
#include <doctest/doctest.h>

#include <Eigen/Cholesky>

#include <cmath>
#include <limits>
#include <vector>

#include "scenario.hpp"
#include "tsr_rt/inertia_estimator.hpp"
#include "tsr_rt/plant.hpp"

using namespace tsr_rt;

namespace {

// A deterministic, exciting control sequence within the paper's bounds.
Vec4 control(int k) {
  return Vec4(0.5 + 0.45 * std::sin(0.37 * k), 12.0 * std::sin(0.11 * k + 0.3), 12.0 * std::sin(0.07 * k + 1.1),
              12.0 * std::cos(0.05 * k + 0.2));
}

// Intervals of the plant pp from (sigma0, omega0) under control(k), with the plant's tension.
std::vector<IntervalData> plant_intervals(const PlantParams& pp, Vec3 sigma, Vec3 omega, int n) {
  Plant plant(pp);
  std::vector<IntervalData> out;
  for (int k = 0; k < n; ++k) {
    IntervalData d;
    d.sigma_a = sigma;
    d.omega_a = omega;
    d.T_a = pp.T;
    d.u = control(k);
    plant.advance(sigma, omega, d.u);
    d.sigma_b = sigma;
    d.omega_b = omega;
    d.T_b = pp.T;
    out.push_back(d);
  }
  return out;
}

Params noise_free() {
  Params p;                 // the paper's nominal debris
  p.adaptive = true;
  p.adapt_rate_noise = 0.0;  // noise-free data: no rate-noise weighting, no excitation gate
  return p;
}

PlantParams mismatched_plant() {
  PlantParams pp;
  pp.J = 1.3 * Params{}.J;
  pp.J(0, 1) = pp.J(1, 0) = 150.0;
  pp.J(0, 2) = pp.J(2, 0) = -90.0;
  pp.J(1, 2) = pp.J(2, 1) = 60.0;
  pp.C = Params{}.C + Vec3(0.15, -0.1, 0.12);
  return pp;
}

bool positive_definite(const Mat3& J) { return J.allFinite() && Eigen::LLT<Mat3>(J).info() == Eigen::Success; }

}  // namespace

TEST_CASE("estimator converges to the plant's J and C on noise-free intervals; steps and covariance bounded") {
  const Params p = noise_free();
  const PlantParams pp = mismatched_plant();
  const auto data = plant_intervals(pp, Vec3(0.1, -0.2, 0.3), Vec3(0.02, -0.03, 0.01), 400);
  InertiaEstimator est;
  est.reset(p);
  const double tr0 = est.covariance().trace();
  const double j_range = p.adapt_J_range * 3000.0, c_range = p.adapt_C_range;  // 3000: nominal I_max
  Mat3 J_prev = est.inertia();
  Vec3 C_prev = est.capture_point();
  int updates = 0;
  for (const IntervalData& d : data) {
    const EstimatorEvent e = est.add_interval(d, p);
    CHECK(e != EstimatorEvent::kFallback);
    if (e == EstimatorEvent::kUpdated) ++updates;
    // Bounded change per update, inside the trust region, trace never above the prior's.
    CHECK((est.inertia() - J_prev).cwiseAbs().maxCoeff() <= p.adapt_max_step * j_range * (1.0 + 1e-12));
    CHECK((est.capture_point() - C_prev).cwiseAbs().maxCoeff() <= p.adapt_max_step * c_range * (1.0 + 1e-12));
    CHECK((est.inertia() - Params{}.J).cwiseAbs().maxCoeff() <= j_range * (1.0 + 1e-12));
    CHECK(est.covariance().trace() <= tr0 * (1.0 + 1e-12));
    J_prev = est.inertia();
    C_prev = est.capture_point();
  }
  const double dJ = (est.inertia() - pp.J).cwiseAbs().maxCoeff();
  const double dC = (est.capture_point() - pp.C).norm();
  MESSAGE("after " << updates << " updates: max |J - J_plant| = " << dJ << " kg m^2, |C - C_plant| = " << dC << " m");
  CHECK(updates == 40);
  CHECK(dJ < 2.0);    // of entries up to 3900 kg m^2
  CHECK(dC < 1e-3);
}

TEST_CASE("a J that is not positive definite is never used: the guard falls back to the nominal values") {
  Params p = noise_free();
  p.adapt_J_range = 0.9;  // the trust region reaches Jxx = 1500 - 2700 < 0: only the guard stops it
  PlantParams fake;       // data consistent with a J whose Jxx is negative (not a physical body)
  fake.J = Params{}.J;
  fake.J(0, 0) = -800.0;
  const auto data = plant_intervals(fake, Vec3(0.1, 0.0, 0.2), Vec3(0.01, 0.0, 0.0), 300);
  InertiaEstimator est;
  est.reset(p);
  const Mat9 P0 = est.covariance();
  int fallbacks = 0;
  for (const IntervalData& d : data) {
    REQUIRE(d.omega_b.allFinite());
    const EstimatorEvent e = est.add_interval(d, p);
    CHECK(positive_definite(est.inertia()));
    if (e == EstimatorEvent::kFallback) {
      ++fallbacks;
      CHECK(est.inertia() == Params{}.J);  // the nominal values, exactly
      CHECK(est.capture_point() == Params{}.C);
      CHECK(est.covariance() == P0);
      CHECK(!est.adapted());
    }
  }
  MESSAGE(fallbacks << " fallbacks, " << est.counts().updates << " updates");
  CHECK(fallbacks >= 1);
  CHECK(est.counts().fallbacks == fallbacks);
}

TEST_CASE("non-finite and overflowing intervals store nothing non-finite") {
  const Params p = noise_free();
  const auto data = plant_intervals(mismatched_plant(), Vec3(0.1, -0.2, 0.3), Vec3(0.02, -0.03, 0.01), 60);
  InertiaEstimator est;
  est.reset(p);
  for (int k = 0; k < 30; ++k) est.add_interval(data[static_cast<size_t>(k)], p);
  const Mat3 J = est.inertia();
  const Mat9 P = est.covariance();
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  IntervalData bad = data[30];
  bad.omega_b(1) = nan;
  CHECK(est.add_interval(bad, p) == EstimatorEvent::kRejected);
  bad = data[30];
  bad.T_a = Vec3(0.0, inf, 0.0);
  CHECK(est.add_interval(bad, p) == EstimatorEvent::kRejected);
  CHECK(est.inertia() == J);
  CHECK(est.covariance() == P);
  // Finite but huge: the window overflows, or its update does; either way nothing is stored.
  for (double scale : {1e150, 1e200, 1e300}) {
    for (int k = 30; k < 60; ++k) {
      IntervalData d = data[static_cast<size_t>(k)];
      d.T_a *= scale;
      d.T_b *= scale;
      d.omega_b *= (k % 2 ? scale : 1.0);
      est.add_interval(d, p);
      CHECK(positive_definite(est.inertia()));
      CHECK(est.capture_point().allFinite());
      CHECK(est.covariance().allFinite());
      CHECK(est.ls_inertia().allFinite());
    }
  }
  MESSAGE("rejected " << est.counts().rejected << ", fallbacks " << est.counts().fallbacks);
  CHECK(est.counts().rejected + est.counts().fallbacks >= 3);
}

TEST_CASE("a still debris: no update and no forgetting under the excitation gate; no wind-up without it") {
  // At rest at the equilibrium with no control: the intervals carry no information on J.
  IntervalData still;
  still.sigma_a = still.sigma_b = Params{}.sigma_eq;
  still.T_a = still.T_b = Params{}.T;
  Params gated;
  gated.adaptive = true;  // default adapt_rate_noise > 0: the gate is on
  InertiaEstimator est;
  est.reset(gated);
  const Mat9 P0 = est.covariance();
  for (int k = 0; k < 1000; ++k) est.add_interval(still, gated);
  CHECK(est.counts().not_excited == 1000 / gated.adapt_window);
  CHECK(est.counts().updates == 0);
  CHECK(est.covariance() == P0);
  // Gate off: every window updates and forgets, but the trace stays at most the prior's.
  Params open = noise_free();
  const auto data = plant_intervals(mismatched_plant(), Vec3(0.1, -0.2, 0.3), Vec3(0.02, -0.03, 0.01), 200);
  est.reset(open);
  for (const IntervalData& d : data) est.add_interval(d, open);
  const double tr_excited = est.covariance().trace();
  for (int k = 0; k < 5000; ++k) est.add_interval(still, open);
  MESSAGE("covariance trace: prior " << P0.trace() << ", after excitation " << tr_excited << ", after 500 still windows "
                                     << est.covariance().trace());
  CHECK(tr_excited < 1e-3 * P0.trace());
  CHECK(est.covariance().allFinite());
  CHECK(est.covariance().trace() <= P0.trace() * (1.0 + 1e-12));
  CHECK(est.covariance().trace() > tr_excited);  // it did forget
}
