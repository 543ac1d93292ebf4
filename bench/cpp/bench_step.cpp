// Pure C++ latency bench: closed loop on the paper scenario, prepare / feedback / step times.
// Usage: tsr_rt_bench [N] [steps_per_case] [cases] [qp_path] [preset] [cold]
//   qp_path: 0 auto, 1 dense, 2 stagewise; preset: paper (default) or recommended (the schema's
//   recommended column: TM speed limit 0.1 m/s, S_l = 1000, S_tau = 0.1 I, Riccati terminal weight,
//   computed equilibrium; N as given); cold: qp_warm_start = false (every QP solved from scratch).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "tsr_rt/controller.hpp"
#include "tsr_rt/equilibrium.hpp"
#include "tsr_rt/mrp.hpp"

using namespace tsr_rt;
using Clock = std::chrono::steady_clock;

static double pct(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(p / 100.0 * static_cast<double>(v.size())));
  return v[i];
}

int main(int argc, char** argv) {
  const int N = argc > 1 ? std::atoi(argv[1]) : 2;
  const int steps = argc > 2 ? std::atoi(argv[2]) : 2000;
  const int cases = argc > 3 ? std::atoi(argv[3]) : 5;
  const int qp_path = argc > 4 ? std::atoi(argv[4]) : 0;  // 0 auto, 1 dense, 2 stagewise
  const bool recommended = argc > 5 && std::strcmp(argv[5], "recommended") == 0;
  const bool cold = argc > 6 && std::strcmp(argv[6], "cold") == 0;  // qp_warm_start = false
  if (argc > 5 && !recommended && std::strcmp(argv[5], "paper") != 0) {
    std::fprintf(stderr, "tsr_rt_bench: preset must be paper or recommended\n");
    return 2;
  }
  Params cfg;  // the paper scenario
  cfg.N = N;
  cfg.qp_path = qp_path;
  cfg.qp_warm_start = !cold;
  if (recommended) {  // Scenario.recommended() (python/tsr_rt/schema.py, "recommended")
    cfg.dl_rate_max = 0.1;
    cfg.S_l = 1000.0;
    cfg.S_tau = 0.1 * Mat3::Identity();
    cfg.terminal_riccati = true;
    const Vec3 arm = cfg.C + cfg.l0 * tm_axis(cfg.alpha, cfg.beta);
    if (!equilibrium(arm, cfg.T, Vec3::Zero(), 0.0, cfg.sigma_eq)) return 2;
  }
  Controller ctrl(cfg);
  Model plant;  // the controller's own discrete model as plant: this bench times, it does not validate
  plant.set_params(model_params(cfg));
  std::vector<double> tp, tf, ts;
  std::vector<int> it;
  tp.reserve(static_cast<size_t>(steps * cases));
  tf.reserve(tp.capacity());
  ts.reserve(tp.capacity());
  it.reserve(tp.capacity());
  for (int c = 0; c < cases; ++c) {
    // Initial conditions: rest at LVLH (sigma = 0) and tumbles of a few deg/s.
    Vec6 x = Vec6::Zero();
    x.head<3>() = mrp::relative(Vec3::Zero(), cfg.sigma_eq);
    x.tail<3>() = Vec3(0.03 * (c % 3), -0.02 * (c % 2), 0.05 * (c > 2)) ;
    ctrl.reset();
    const Vec3 seq = cfg.sigma_eq;
    for (int k = 0; k < steps; ++k) {
        const Vec3 sigma = mrp::compose(x.head<3>(), seq);
      Vec4 u;
      StepInfo info;
      const auto t0 = Clock::now();
      ctrl.feedback(sigma, x.tail<3>(), u, info);
      const auto t1 = Clock::now();
      ctrl.prepare(&info);
      const auto t2 = Clock::now();
      tf.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      tp.push_back(std::chrono::duration<double, std::micro>(t2 - t1).count());
      ts.push_back(std::chrono::duration<double, std::micro>(t2 - t0).count());
      it.push_back(info.qp_iterations);
      Vec6 xn;
      plant.step(x, u, xn);
      x = xn;
      x.head<3>() = mrp::shortest(x.head<3>());
    }
  }
  std::vector<double> itd(it.begin(), it.end());
  std::printf("N=%d samples=%zu qp_path=%d preset=%s\n", N, ts.size(), ctrl.qp_path(),
              recommended ? "recommended" : "paper");
  std::printf("%-10s %9s %9s %9s %9s\n", "[us]", "median", "p99", "p99.9", "max");
  for (auto [name, v] : {std::pair{"prepare", &tp}, {"feedback", &tf}, {"step", &ts}}) {
    std::printf("%-10s %9.2f %9.2f %9.2f %9.2f\n", name, pct(*v, 50), pct(*v, 99), pct(*v, 99.9), pct(*v, 100));
  }
  std::printf("qp_iterations median %.0f max %.0f p90 %.0f p99 %.0f\n", pct(itd, 50), pct(itd, 100), pct(itd, 90),
              pct(itd, 99));
  return 0;
}
