// Equilibria of Eq. 3 (the tether pulls through the CoM): a circle of attitudes about the
// tether line. Used at construction and whenever a new tension direction is measured.
#pragma once

#include "tsr_rt/types.hpp"

namespace tsr_rt {

// v (in): any finite vector. Returns v / |v|, scaled first by its largest component so that
// a vector whose norm overflows (|v| ~ 1e308) or underflows keeps its direction; zero for 0.
inline Vec3 unit_direction(const Vec3& v) noexcept {
  const Real m = v.cwiseAbs().maxCoeff();
  return m > Real(0.0) ? Vec3((v / m).normalized()) : Vec3::Zero();
}

// v (in): any finite vector. Returns |v|, +inf when it overflows (but never NaN).
inline Real magnitude(const Vec3& v) noexcept {
  const Real m = v.cwiseAbs().maxCoeff();
  return m > Real(0.0) ? m * (v / m).norm() : Real(0.0);
}

// The equilibrium on the stable branch (lever arm BN0 along +R(sigma) T) reached from
// `reference` (an MRP) by the smallest rotation, then turned by `twist` rad about the tether
// line. Writes an MRP with |sigma| <= 1. Returns false (sigma untouched) if |arm| or |T| is
// below 1e-12 or an input is not finite: the equilibrium is then undefined.
bool equilibrium(const Vec3& arm, const Vec3& T, const Vec3& reference, Real twist,
                 Vec3& sigma) noexcept;

}  // namespace tsr_rt
