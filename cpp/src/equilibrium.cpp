#include "tsr_rt/equilibrium.hpp"

#include <cmath>

#include "tsr_rt/mrp.hpp"

namespace tsr_rt {

namespace {
// Active rotation (rotates vectors) by `angle` about the unit `axis`.
Mat3 rotation(const Vec3& axis, Real angle) noexcept {
  const Mat3 K = mrp::skew(axis);
  return Mat3::Identity() + std::sin(angle) * K + (1.0 - std::cos(angle)) * (K * K);
}
}  // namespace

bool equilibrium(const Vec3& arm, const Vec3& T, const Vec3& reference, Real twist,
                 Vec3& sigma) noexcept {
  if (!arm.allFinite() || !T.allFinite() || !reference.allFinite() || !std::isfinite(twist)) return false;
  // Directions taken scaled: a finite vector whose norm overflows (|T| ~ 1e308) has one too.
  if (magnitude(arm) < 1e-12 || magnitude(T) < 1e-12) return false;
  const Vec3 b = unit_direction(arm);
  const Mat3 R_ref = mrp::dcm(reference);
  const Vec3 v = R_ref * unit_direction(T);  // tether direction in body axes at the reference attitude
  const Vec3 axis = v.cross(b);
  const Real s = axis.norm();
  const Real c = std::min(1.0, std::max(-1.0, v.dot(b)));
  Mat3 R_d;
  if (s < 1e-12) {
    if (c > 0.0) {
      R_d.setIdentity();
    } else {  // antiparallel: a half turn about any axis normal to b
      Eigen::Index i;
      b.cwiseAbs().minCoeff(&i);
      const Vec3 n = b.cross(Vec3::Unit(i));
      R_d = rotation(n.normalized(), std::acos(-1.0));
    }
  } else {
    R_d = rotation(axis / s, std::atan2(s, c));
  }
  Mat3 R = R_d * R_ref;
  if (twist != 0.0) R = rotation(b, twist) * R;
  sigma = mrp::from_dcm(R);
  return true;
}

}  // namespace tsr_rt
