// Modified Rodrigues parameter helpers on the control path (conventions: docs/paper.md).
#pragma once

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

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

// The MRP with |s| <= 1 whose dcm() is R (through the quaternion, Shepperd's method).
inline Vec3 from_dcm(const Mat3& C) noexcept {
  const double tr = C.trace();
  const double cand[4] = {tr, C(0, 0), C(1, 1), C(2, 2)};
  int i = 0;
  for (int k = 1; k < 4; ++k)
    if (cand[k] > cand[i]) i = k;
  double q0;
  Vec3 q;
  if (i == 0) {
    q0 = 0.5 * std::sqrt(1.0 + tr);
    q = Vec3(C(1, 2) - C(2, 1), C(2, 0) - C(0, 2), C(0, 1) - C(1, 0)) / (4.0 * q0);
  } else {
    const int a = i - 1, b = i % 3, c = (i + 1) % 3;
    const double qa = 0.5 * std::sqrt(std::max(1.0 + 2.0 * C(a, a) - tr, 0.0));
    q(a) = qa;
    q0 = (C(b, c) - C(c, b)) / (4.0 * qa);
    q(b) = (C(a, b) + C(b, a)) / (4.0 * qa);
    q(c) = (C(a, c) + C(c, a)) / (4.0 * qa);
  }
  if (q0 < 0.0) {
    q0 = -q0;
    q = -q;
  }
  return q / (1.0 + q0);
}

// Eq. 5: sigma (x) sigma_ref^-1, the attitude of sigma relative to sigma_ref.
inline Vec3 relative(const Vec3& s_in, const Vec3& sref) noexcept {
  Vec3 s = s_in;
  double a = sref.squaredNorm();
  double b = s.squaredNorm();
  double den = 1.0 + a * b + 2.0 * sref.dot(s);
  // The denominator vanishes when s and sref are the same attitude in opposite MRP sets
  // (|s| = |sref| = 1, s = -sref): use the shadow of s, for which it is 4.
  if (den < 1e-6 && b > 0.0) {
    s = -s / b;
    b = s.squaredNorm();
    den = 1.0 + a * b + 2.0 * sref.dot(s);
  }
  const Vec3 num = (1.0 - a) * s + (b - 1.0) * sref - 2.0 * sref.cross(s);
  return num / den;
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
