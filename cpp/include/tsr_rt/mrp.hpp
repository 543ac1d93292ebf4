// Modified Rodrigues parameter helpers on the control path (conventions: NOTES.md).
#pragma once

#include <Eigen/Geometry>

#include "tsr_rt/types.hpp"

namespace tsr_rt::mrp {

inline Mat3 skew(const Vec3& v) noexcept {
  Mat3 s;
  s << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return s;
}

// R(sigma) of Section 2.1: DCM from LVLH to body.
inline Mat3 dcm(const Vec3& s) noexcept {
  const double s2 = s.squaredNorm();
  const double d = (1.0 + s2) * (1.0 + s2);
  const Mat3 S = skew(s);
  return Mat3::Identity() - (4.0 * (1.0 - s2) / d) * S + (8.0 / d) * (S * S);
}

// Eq. 5: sigma (x) sigma_ref^-1, the attitude of sigma relative to sigma_ref.
// The denominator vanishes only for a relative rotation of exactly 360 deg; callers keep
// both arguments in the |s| <= 1 set so that cannot happen for finite inputs.
inline Vec3 relative(const Vec3& s, const Vec3& sref) noexcept {
  const double a = sref.squaredNorm();
  const double b = s.squaredNorm();
  const Vec3 num = (1.0 - a) * s + (b - 1.0) * sref - 2.0 * sref.cross(s);
  return num / (1.0 + a * b + 2.0 * sref.dot(s));
}

// a (+) b: the MRP with dcm(compose(a, b)) = dcm(a) dcm(b).
inline Vec3 compose(const Vec3& a, const Vec3& b) noexcept {
  const double a2 = a.squaredNorm(), b2 = b.squaredNorm();
  return ((1.0 - b2) * a + (1.0 - a2) * b - 2.0 * a.cross(b)) / (1.0 + a2 * b2 - 2.0 * a.dot(b));
}

// Shadow set: the same attitude with |s| <= 1 (the shorter rotation).
inline Vec3 shortest(const Vec3& s) noexcept {
  const double s2 = s.squaredNorm();
  return s2 > 1.0 ? Vec3(-s / s2) : s;
}

}  // namespace tsr_rt::mrp
