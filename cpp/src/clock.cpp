#include "tsr_rt/clock.hpp"

#ifdef TSR_RT_STEADY_CLOCK
#include <chrono>
#endif

namespace tsr_rt {

namespace {
#ifdef TSR_RT_STEADY_CLOCK
double steady_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
ClockFn g_clock = &steady_seconds;
#else
ClockFn g_clock = nullptr;
#endif
}  // namespace

void set_clock(ClockFn now) noexcept { g_clock = now; }
ClockFn clock_hook() noexcept { return g_clock; }
double clock_now() noexcept { return g_clock != nullptr ? g_clock() : double{0}; }
Real seconds_since(double t0) noexcept { return static_cast<Real>(clock_now() - t0); }

}  // namespace tsr_rt
