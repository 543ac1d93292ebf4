// The clock that times prepare() and feedback() (StepInfo::prepare_time, feedback_time).
//
// A bare-metal target has no std::chrono::steady_clock, so the clock is a hook: a function
// returning seconds from any fixed origin, monotonic. Hosted builds (TSR_RT_STEADY_CLOCK, the
// default off the Generic system) start with steady_clock; the others start with none, and
// then every time is 0. The hook is one process-wide pointer: set it before any controller
// runs, not while one does (it is read without synchronisation on every step).
#pragma once

#include "tsr_rt/real.hpp"

namespace tsr_rt {

// Seconds from a fixed origin, monotonic. A plain function pointer, so that C can pass one.
using ClockFn = double (*)();

// now (in): the new clock, or nullptr for none (times are 0).
void set_clock(ClockFn now) noexcept;
// The clock in use (nullptr for none).
ClockFn clock_hook() noexcept;
// Seconds by the clock in use, or 0 with none.
double clock_now() noexcept;
// Seconds since t0 (in: a clock_now() reading), as the controller's scalar. The clock's
// readings stay double, because float cannot hold a time from a fixed origin (at 1000 s its
// step is 61 us): this subtraction is the one double arithmetic a float build keeps.
Real seconds_since(double t0) noexcept;

}  // namespace tsr_rt
