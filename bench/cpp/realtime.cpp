// Real-time mode: wake every dT on an absolute clock, run feedback at the wake-up and prepare
// after, pinned to one core while busy threads load the other core(s).
// Usage: tsr_rt_realtime [duration_s=60] [load_threads=1] [cpu=0] [N=2] [faults=0]
// faults = 1 (the soak, python -m bench soak): every 60 s a cycle of the FDIR calls: a kick to
// the debris at 0 s, an 8-sample navigation outage at 10 s (feedback_predicted), thruster x
// lost at 20 s and given back at 30 s (set_bounds), and at 40 s a processor reset: a second
// instance restored from the snapshot taken after every sample takes over.
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <vector>

#include "tsr_rt/controller.hpp"
#include "tsr_rt/mrp.hpp"

using namespace tsr_rt;

namespace {
std::atomic<bool> g_stop{false};

long long ns(const timespec& t) { return static_cast<long long>(t.tv_sec) * 1000000000LL + t.tv_nsec; }
timespec from_ns(long long v) {
  timespec t;
  t.tv_sec = static_cast<time_t>(v / 1000000000LL);
  t.tv_nsec = static_cast<long>(v % 1000000000LL);
  return t;
}
long long now_ns() {
  timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return ns(t);
}
bool pin(pthread_t th, int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  return pthread_setaffinity_np(th, sizeof(set), &set) == 0;
}
void hog() {
  volatile double x = 1.0;
  while (!g_stop.load(std::memory_order_relaxed)) x = x * 1.0000001 + 1e-9;
}
double pct(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(p / 100.0 * static_cast<double>(v.size())))];
}
}  // namespace

int main(int argc, char** argv) {
  const double duration = argc > 1 ? std::atof(argv[1]) : 60.0;
  const int load = argc > 2 ? std::atoi(argv[2]) : 1;
  const int cpu = argc > 3 ? std::atoi(argv[3]) : 0;
  const int N = argc > 4 ? std::atoi(argv[4]) : 2;
  const bool faults = argc > 5 && std::atoi(argv[5]) != 0;
  const int ncpu = static_cast<int>(std::thread::hardware_concurrency());
  Params cfg;  // the paper scenario
  cfg.N = N;
  Controller first(cfg), second(cfg);
  Controller* ctrl = &first;
  Controller* spare = &second;
  std::vector<unsigned char> snap(first.snapshot_size());  // before the loop: nothing allocates in it
  Model plant;
  plant.set_params(model_params(cfg));
  const long long period = static_cast<long long>(cfg.dT * 1e9);
  const int steps = static_cast<int>(duration / cfg.dT);
  std::vector<double> jitter, lat_fb, lat_step;
  jitter.reserve(static_cast<size_t>(steps));
  lat_fb.reserve(static_cast<size_t>(steps));
  lat_step.reserve(static_cast<size_t>(steps));

  const bool locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
  const bool pinned = pin(pthread_self(), cpu);
  sched_param sp{};
  sp.sched_priority = 80;
  const bool fifo = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
  std::vector<std::thread> hogs;
  for (int i = 0; i < load; ++i) {
    hogs.emplace_back(hog);
    // Load the other cores (all but ours), round robin.
    int c = (cpu + 1 + i) % std::max(ncpu, 1);
    if (c == cpu && ncpu > 1) c = (c + 1) % ncpu;
    pin(hogs.back().native_handle(), c);
  }

  Vec6 x = Vec6::Zero();
  x.head<3>() = mrp::relative(Vec3::Zero(), cfg.sigma_eq);  // at rest, LVLH-aligned
  int misses = 0, predicted = 0, reconfigured = 0, restored = 0, nonzero = 0, refused = 0;
  double restore_max_us = 0.0;
  const Vec4 lo0(cfg.dl_min, cfg.tau_min(0), cfg.tau_min(1), cfg.tau_min(2));
  const Vec4 hi0(cfg.dl_max, cfg.tau_max(0), cfg.tau_max(1), cfg.tau_max(2));
  Vec4 lost_lo = lo0, lost_hi = hi0;  // thruster x lost
  lost_lo(1) = lost_hi(1) = 0.0;
  long long next = now_ns() + period;
  for (int k = 0; k < steps; ++k) {
    const timespec target = from_ns(next);
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &target, nullptr);
    const long long wake = now_ns();
    const int phase = k % 600;  // the fault cycle, 60 s at 10 Hz
    if (faults && phase == 400) {
      // The reset: the spare instance takes the last snapshot and flies on (timed apart).
      const long long r0 = now_ns();
      char msg[256];
      if (spare->restore(snap.data(), snap.size(), msg, sizeof msg)) {
        std::swap(ctrl, spare);
        ++restored;
      } else {
        ++refused;
      }
      restore_max_us = std::max(restore_max_us, static_cast<double>(now_ns() - r0) * 1e-3);
    }
    if (faults && (phase == 200 || phase == 300)) {
      ctrl->set_bounds(phase == 200 ? lost_lo : lo0, phase == 200 ? lost_hi : hi0, nullptr, 0);
      ++reconfigured;
    }
    const long long t_fault = now_ns();
    Vec4 u;
    StepInfo info;
    if (faults && phase >= 100 && phase < 108) {
      ctrl->feedback_predicted(u, info);
      ++predicted;
    } else {
      ctrl->feedback(mrp::compose(x.head<3>(), cfg.sigma_eq), x.tail<3>(), u, info);
    }
    if (info.status != Status::kOk && info.status != Status::kPredicted) ++nonzero;
    const long long t_fb = now_ns();
    ctrl->prepare(&info);
    if (faults) ctrl->snapshot(snap.data(), snap.size());
    const long long t_done = now_ns();
    jitter.push_back(static_cast<double>(wake - next) * 1e-3);
    lat_fb.push_back(static_cast<double>(t_fb - t_fault) * 1e-3);
    lat_step.push_back(static_cast<double>(t_done - t_fault) * 1e-3);
    if (t_done > next + period) ++misses;  // not finished before the next wake-up
    Vec6 xn;
    plant.step(x, u, xn);  // the plant advances one sample (not timed)
    x = xn;
    if (faults && phase == 599) x.tail<3>() += Vec3(0.05, -0.04, 0.03);  // the next cycle's kick
    x.head<3>() = mrp::shortest(x.head<3>());
    next += period;
  }
  g_stop = true;
  for (auto& t : hogs) t.join();
  std::printf("realtime: %d steps at %.0f Hz, N=%d, cpu %d (pinned %s, SCHED_FIFO %s, mlockall %s), %d load thread(s) on other cores\n",
              steps, 1.0 / cfg.dT, N, cpu, pinned ? "yes" : "no", fifo ? "yes" : "no",
              locked ? "yes" : "no", load);
  std::printf("deadline misses: %d\n", misses);
  if (faults)
    std::printf("faults: %d predicted samples, %d reconfigurations, %d restores (%d refused, max %.1f us), "
                "%d samples with a status other than 0 or 6\n",
                predicted, reconfigured, restored, refused, restore_max_us, nonzero);
  std::printf("wake-up jitter [us]: median %.1f p99 %.1f max %.1f\n", pct(jitter, 50), pct(jitter, 99), pct(jitter, 100));
  std::printf("feedback latency [us]: median %.2f p99.9 %.2f max %.2f\n", pct(lat_fb, 50), pct(lat_fb, 99.9), pct(lat_fb, 100));
  std::printf("step latency [us]: median %.2f p99.9 %.2f max %.2f\n", pct(lat_step, 50), pct(lat_step, 99.9), pct(lat_step, 100));
  std::printf("step latency percentiles [us]: p50 %.2f p99 %.2f p99.9 %.2f max %.2f\n", pct(lat_step, 50),
              pct(lat_step, 99), pct(lat_step, 99.9), pct(lat_step, 100));
  std::printf("final |x|: %.3e\n", x.norm());
  return misses == 0 && refused == 0 ? 0 : 1;
}
