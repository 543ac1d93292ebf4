#include "tsr_rt/real_bounds.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace tsr_rt {

namespace {

// A key of a finite double's bits whose unsigned order is the numbers' order (-0 just below
// +0): the comparison below costs no double arithmetic, which a single-precision FPU would
// run in software.
std::uint64_t order_key(double v) noexcept {
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  return (b >> 63) != 0 ? ~b : b | (std::uint64_t{1} << 63);
}

// r = v rounded to nearest (in), moved one Real up (up) or down (!up) if that put it on the
// wrong side of v.
Real nudged(double v, Real r, bool up) noexcept {
  if (!std::isfinite(r)) return r;
  const std::uint64_t kv = order_key(v), kr = order_key(static_cast<double>(r));
  if (up && kr < kv) return std::nextafter(r, std::numeric_limits<Real>::infinity());
  if (!up && kr > kv) return std::nextafter(r, -std::numeric_limits<Real>::infinity());
  return r;
}

}  // namespace

void real_box(double lo, double hi, Real& rlo, Real& rhi) noexcept {
  const Real nlo = static_cast<Real>(lo), nhi = static_cast<Real>(hi);
  if (Precision::kFloat && std::isfinite(nlo) && std::isfinite(nhi)) {
    const Real ilo = nudged(lo, nlo, true), ihi = nudged(hi, nhi, false);
    if (ilo <= ihi || !(nlo <= nhi)) {  // inward, unless that empties a box that was not crossed
      rlo = ilo;
      rhi = ihi;
      return;
    }
    rlo = rhi = nlo;
    return;
  }
  rlo = nlo;
  rhi = nhi;
}

Real real_upper(double v) noexcept {
  const Real r = static_cast<Real>(v);
  return Precision::kFloat ? nudged(v, r, false) : r;
}

void real_box4(const double lower[4], const double upper[4], Eigen::Matrix<Real, 4, 1>& lo,
               Eigen::Matrix<Real, 4, 1>& hi) noexcept {
  for (int i = 0; i < 4; ++i) real_box(lower[i], upper[i], lo(i), hi(i));
}

void hold_box(Params& p, const double lower[4], const double upper[4], double rate) noexcept {
  Eigen::Matrix<Real, 4, 1> lo, hi;
  real_box4(lower, upper, lo, hi);
  p.dl_min = lo(0);
  p.dl_max = hi(0);
  p.tau_min = lo.tail<3>();
  p.tau_max = hi.tail<3>();
  p.dl_rate_max = real_upper(rate);
}

}  // namespace tsr_rt
