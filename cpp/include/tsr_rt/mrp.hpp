// Modified Rodrigues parameter helpers on the control path (conventions: docs/paper.md).
//
// Templates on the scalar: the controller calls them in its Real (real.hpp), the simulated
// plant's measurement in double, from the one definition.
#pragma once

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

#include "tsr_rt/types.hpp"

namespace tsr_rt::mrp {

template <class S>
using V3 = Eigen::Matrix<S, 3, 1>;
template <class S>
using M3 = Eigen::Matrix<S, 3, 3>;

template <class S>
inline M3<S> skew(const V3<S>& v) noexcept {
  M3<S> s;
  s << S(0), -v.z(), v.y(), v.z(), S(0), -v.x(), -v.y(), v.x(), S(0);
  return s;
}

// R(sigma) of Section 2.1: DCM from LVLH to body.
template <class S>
inline M3<S> dcm(const V3<S>& s) noexcept {
  const S s2 = s.squaredNorm();
  const S d = (S(1) + s2) * (S(1) + s2);
  const M3<S> K = skew(s);
  return M3<S>::Identity() - (S(4) * (S(1) - s2) / d) * K + (S(8) / d) * (K * K);
}

// The MRP with |s| <= 1 whose dcm() is R (through the quaternion, Shepperd's method).
template <class S>
inline V3<S> from_dcm(const M3<S>& C) noexcept {
  const S tr = C.trace();
  const S cand[4] = {tr, C(0, 0), C(1, 1), C(2, 2)};
  int i = 0;
  for (int k = 1; k < 4; ++k)
    if (cand[k] > cand[i]) i = k;
  S q0;
  V3<S> q;
  if (i == 0) {
    q0 = S(0.5) * std::sqrt(S(1) + tr);
    q = V3<S>(C(1, 2) - C(2, 1), C(2, 0) - C(0, 2), C(0, 1) - C(1, 0)) / (S(4) * q0);
  } else {
    const int a = i - 1, b = i % 3, c = (i + 1) % 3;
    const S qa = S(0.5) * std::sqrt(std::max(S(1) + S(2) * C(a, a) - tr, S(0)));
    q(a) = qa;
    q0 = (C(b, c) - C(c, b)) / (S(4) * qa);
    q(b) = (C(a, b) + C(b, a)) / (S(4) * qa);
    q(c) = (C(a, c) + C(c, a)) / (S(4) * qa);
  }
  if (q0 < S(0)) {
    q0 = -q0;
    q = -q;
  }
  return q / (S(1) + q0);
}

// Eq. 5: sigma (x) sigma_ref^-1, the attitude of sigma relative to sigma_ref.
template <class S>
inline V3<S> relative(const V3<S>& s_in, const V3<S>& sref) noexcept {
  V3<S> s = s_in;
  S a = sref.squaredNorm();
  S b = s.squaredNorm();
  S den = S(1) + a * b + S(2) * sref.dot(s);
  // The denominator vanishes when s and sref are the same attitude in opposite MRP sets
  // (|s| = |sref| = 1, s = -sref): use the shadow of s, for which it is 4.
  if (den < S(1e-6) && b > S(0)) {
    s = -s / b;
    b = s.squaredNorm();
    den = S(1) + a * b + S(2) * sref.dot(s);
  }
  const V3<S> num = (S(1) - a) * s + (b - S(1)) * sref - S(2) * sref.cross(s);
  return num / den;
}

// a (+) b: the MRP with dcm(compose(a, b)) = dcm(a) dcm(b).
template <class S>
inline V3<S> compose(const V3<S>& a, const V3<S>& b) noexcept {
  const S a2 = a.squaredNorm(), b2 = b.squaredNorm();
  return ((S(1) - b2) * a + (S(1) - a2) * b - S(2) * a.cross(b)) / (S(1) + a2 * b2 - S(2) * a.dot(b));
}

// Shadow set: the same attitude with |s| <= 1 (the shorter rotation).
template <class S>
inline V3<S> shortest(const V3<S>& s) noexcept {
  const S s2 = s.squaredNorm();
  return s2 > S(1) ? V3<S>(-s / s2) : s;
}

// The controller's own: in Real, for any Eigen expression of it (a segment, a product), which
// the templates above cannot deduce from.
inline Mat3 skew(const Vec3& v) noexcept { return skew<Real>(v); }
inline Mat3 dcm(const Vec3& s) noexcept { return dcm<Real>(s); }
inline Vec3 from_dcm(const Mat3& C) noexcept { return from_dcm<Real>(C); }
inline Vec3 relative(const Vec3& s, const Vec3& sref) noexcept { return relative<Real>(s, sref); }
inline Vec3 compose(const Vec3& a, const Vec3& b) noexcept { return compose<Real>(a, b); }
inline Vec3 shortest(const Vec3& s) noexcept { return shortest<Real>(s); }

}  // namespace tsr_rt::mrp
