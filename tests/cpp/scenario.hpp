// Shared test fixtures: the paper scenario, MRP composition and a simple closed loop.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <initializer_list>
#include <vector>

#include "tsr_rt/controller.hpp"
#include "tsr_rt/model.hpp"
#include "tsr_rt/mrp.hpp"
#include "tsr_rt/controller.hpp"
#include "tsr_rt/types.hpp"

namespace tsr_test {

using namespace tsr_rt;

// Test tiers. The campaign tier (`python -m pytest -m campaign`, tests/test_cpp.py) runs these
// binaries with TSR_RT_CAMPAIGN_SIZE > 0: the long cases run, N = 50 closed loops included,
// with their step counts multiplied by it. Unset or 0: the default tier's short runs.
inline double campaign_size() {
  const char* s = std::getenv("TSR_RT_CAMPAIGN_SIZE");
  const double v = s ? std::atof(s) : 0.0;
  return std::isfinite(v) && v > 0.0 ? v : 0.0;
}
inline bool campaign() { return campaign_size() > 0.0; }
// Steps of a long case: `base` in the default tier, base * size in the campaign (at least 1).
inline int sized(int base) {
  return campaign() ? std::max(1, static_cast<int>(std::lround(base * campaign_size()))) : base;
}
// Horizons of a sweep: `always`, plus `campaign_only` in the campaign tier.
inline std::vector<int> horizons(std::initializer_list<int> always,
                                 std::initializer_list<int> campaign_only) {
  std::vector<int> out(always);
  if (campaign()) out.insert(out.end(), campaign_only);
  return out;
}

// The paper scenario is the library's default parameters, tsr_rt::Params{} (from the schema).
inline Params paper_config(int N = 2) {
  Params p;
  p.N = N;
  return p;
}
inline ModelParams paper_model() { return model_params(Params{}); }
inline Vec4 lower_bounds(const Params& p) { return Vec4(p.dl_min, p.tau_min(0), p.tau_min(1), p.tau_min(2)); }
inline Vec4 upper_bounds(const Params& p) { return Vec4(p.dl_max, p.tau_max(0), p.tau_max(1), p.tau_max(2)); }
using mrp::compose;

// Plant: the error model itself, integrated with Model::step on the applied control.
// The measurement is the body attitude sigma (LVLH -> body) and the body rate.
struct Plant {
  Model model;
  Vec6 x = Vec6::Zero();  // [sigma_e, omega]
  Vec3 sigma_eq = Vec3::Zero();

  Plant(const ModelParams& mp, const Vec3& sigma_e0, const Vec3& omega0) : sigma_eq(mp.sigma_eq) {
    model.set_params(mp);
    x.head<3>() = mrp::shortest(sigma_e0);
    x.tail<3>() = omega0;
  }
  void set_params(const ModelParams& mp) { model.set_params(mp); }
  Vec3 sigma() const { return mrp::shortest(compose(x.head<3>(), sigma_eq)); }
  Vec3 omega() const { return x.tail<3>(); }
  void advance(const Vec4& u) {
    Vec6 xn;
    model.step(x, u, xn);
    xn.head<3>() = mrp::shortest(xn.head<3>());
    x = xn;
  }
};

// What a closed-loop run produced, step by step (timings excluded: they are not deterministic).
struct Record {
  std::vector<Vec4> u;
  std::vector<int> status;
  std::vector<int> qp_iterations;
  std::vector<double> cost;
  std::vector<Vec6> x;
  std::vector<Vec3> sigma, omega;  // the measurements fed in
};

// Bitwise equality of doubles (NaN-safe: compares representations).
inline bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof(double)) == 0;
}
template <int R>
bool same_bits(const Eigen::Matrix<double, R, 1>& a, const Eigen::Matrix<double, R, 1>& b) {
  for (int i = 0; i < R; ++i)
    if (!same_bits(a(i), b(i))) return false;
  return true;
}

inline bool in_bounds(const Vec4& u, const Params& c) {
  for (int i = 0; i < kNu; ++i)
    if (!(u(i) >= lower_bounds(c)(i) && u(i) <= upper_bounds(c)(i))) return false;  // false for NaN too
  return true;
}

// Closed loop of `steps` samples from (sigma_e0, omega0). Deterministic for a given input.
inline Record closed_loop(Controller& ctrl, const Vec3& sigma_e0, const Vec3& omega0, int steps) {
  Plant plant(model_params(ctrl.params()), sigma_e0, omega0);
  Record r;
  r.u.reserve(static_cast<size_t>(steps));
  for (int k = 0; k < steps; ++k) {
    const Vec3 s = plant.sigma(), w = plant.omega();
    Vec4 u;
    StepInfo info;
    ctrl.step(s, w, u, info);
    r.u.push_back(u);
    r.status.push_back(static_cast<int>(info.status));
    r.qp_iterations.push_back(info.qp_iterations);
    r.cost.push_back(info.cost);
    r.x.push_back(info.x);
    r.sigma.push_back(s);
    r.omega.push_back(w);
    plant.advance(u);
  }
  return r;
}

}  // namespace tsr_test
