// Bounds that arrive in double (the C API, Python) held in the controller's Real.
//
// A float build clips its controls to float bounds; a bound rounded to the nearest float can
// lie outside the caller's double bound by half a float step, and a control on it would then
// break the caller's box. So bounds are rounded inward: every Real within them is within the
// caller's doubles. In a double build they are the values themselves.
#pragma once

#include <Eigen/Core>

#include "tsr_rt/real.hpp"
#include "tsr_rt_params.hpp"

namespace tsr_rt {

// lo, hi (in): a box's ends [any unit], lo <= hi expected (the validator judges what it is
// given: a crossed or non-finite pair passes through as the nearest Reals). rlo, rhi (out):
// the ends rounded inward; a box with no Real inside it (narrower than float's step, e.g. a
// stuck actuator at a value float cannot hold) is held as the Real nearest to lo at both
// ends, so the control is that Real, within half a float step of the stuck value.
void real_box(double lo, double hi, Real& rlo, Real& rhi) noexcept;

// v (in): a one-sided upper limit (dl_rate_max); returns it rounded down in a float build.
Real real_upper(double v) noexcept;

// real_box on each of u's four components: lower, upper (in) [dl m, tau N m x3]; lo, hi (out).
void real_box4(const double lower[4], const double upper[4], Eigen::Matrix<Real, 4, 1>& lo,
               Eigen::Matrix<Real, 4, 1>& hi) noexcept;

// p (in/out): its dl_min, dl_max, tau_min, tau_max and dl_rate_max set from the caller's
// doubles (lower, upper [dl m, tau N m x3]; rate [m/s]) by real_box4 and real_upper: what a
// float build's faces (the C API's create, Python's Params) do after converting the rest.
void hold_box(Params& p, const double lower[4], const double upper[4], double rate) noexcept;

}  // namespace tsr_rt
