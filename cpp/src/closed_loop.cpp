// The batch closed loop (closed_loop.hpp).
#include "tsr_rt/closed_loop.hpp"

#include "tsr_rt/mrp.hpp"

namespace tsr_rt {

namespace {

Vec3d row3(const double* a, int k) noexcept { return Vec3d(a[3 * k], a[3 * k + 1], a[3 * k + 2]); }

template <class V>
void put(double* a, int k, const V& v) noexcept {
  for (int i = 0; i < 3; ++i) a[3 * k + i] = static_cast<double>(v(i));
}

}  // namespace

ClosedLoopStorage::ClosedLoopStorage(int samples) {
  const auto k = static_cast<std::size_t>(samples > 0 ? samples : 0);
  sigma.resize(3 * k);
  omega.resize(3 * k);
  u.resize(kNu * k);
  sigma_eq.resize(3 * k);
  prepare_time.resize(k);
  feedback_time.resize(k);
  cost.resize(k);
  status.resize(k);
  qp_iterations.resize(k);
  slack.reset(new bool[k > 0 ? k : 1]);
}

ClosedLoopRecord ClosedLoopStorage::record() noexcept {
  return {sigma.data(),        omega.data(), u.data(),      sigma_eq.data(),      prepare_time.data(),
          feedback_time.data(), cost.data(),  status.data(), qp_iterations.data(), slack.get()};
}

int run_closed_loop(Controller& controller, Plant& plant, const ClosedLoopInput& in,
                    const ClosedLoopRecord& out) noexcept {
  const int n = plant.params().substeps;
  // The plant and the measurement are double; the controller's Real is converted at its calls.
  Vec3d sigma = in.sigma0, omega = in.omega0;
  Vec4d u = Vec4d::Zero();
  Vec4 uc;
  StepInfo info;
  auto ended = [&](int samples) noexcept {
    if (out.end_state != nullptr) {
      put(out.end_state, 0, sigma);
      put(out.end_state, 1, omega);
    }
    return samples;
  };
  for (int k = 0; k < in.samples; ++k) {
    // The measurement: the truth through the navigation noise.
    const Vec3d sm = in.sigma_noise ? mrp::shortest(mrp::compose(row3(in.sigma_noise, k), sigma)) : sigma;
    const Vec3d wm = in.omega_noise ? Vec3d(omega + row3(in.omega_noise, k)) : omega;
    if (!sm.allFinite() || !wm.allFinite()) return ended(k);
    if (in.measured_tension) {
      const Vec3d Tm = row3(in.measured_tension, k);
      if (!Tm.allFinite()) return ended(k);
      controller.measure_tension(Tm.cast<Real>());
    }
    controller.step(sm.cast<Real>(), wm.cast<Real>(), uc, info);
    u = uc.cast<double>();
    put(out.sigma, k, sigma);
    put(out.omega, k, omega);
    put(out.sigma_eq, k, controller.sigma_eq());
    for (int i = 0; i < kNu; ++i) out.u[kNu * k + i] = u(i);
    out.prepare_time[k] = static_cast<double>(info.prepare_time);
    out.feedback_time[k] = static_cast<double>(info.feedback_time);
    out.cost[k] = static_cast<double>(info.cost);
    out.status[k] = static_cast<int>(info.status);
    out.qp_iterations[k] = info.qp_iterations;
    out.slack[k] = info.slack;
    plant.advance(sigma, omega, u, in.plant_tension ? in.plant_tension + 3 * n * k : nullptr);
  }
  return ended(in.samples);
}

}  // namespace tsr_rt
