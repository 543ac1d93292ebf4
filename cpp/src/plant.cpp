// The C++ plant: Eqs. 1-2 on sigma (LVLH -> body) and omega, fixed-step RK4.
#include "tsr_rt/plant.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <cmath>
#include <stdexcept>

namespace tsr_rt {

Plant::Plant(const PlantParams& p) : p_(p) {
  if (p.substeps < 1) throw std::invalid_argument("Plant: substeps must be >= 1");
  if (!(std::isfinite(p.dT) && p.dT > 0.0)) throw std::invalid_argument("Plant: dT must be finite and > 0");
  if (!p.J.allFinite() || !(std::abs(p.J.determinant()) > 0.0))
    throw std::invalid_argument("Plant: J must be finite and invertible");
  Jinv_ = p.J.inverse();
  // TM axis a = [cos b sin a, cos b cos a, sin b] (docs/paper.md) and the arm BN0 = C + l0 a.
  axis_ = Vec3d(std::cos(p.beta) * std::sin(p.alpha), std::cos(p.beta) * std::cos(p.alpha), std::sin(p.beta));
  arm0_ = p.C + p.l0 * axis_;
}

namespace {

// R(s) v = v - a (s x v) + b s x (s x v), a = 4 (1 - |s|^2) / (1 + |s|^2)^2, b = 8 / (1 + |s|^2)^2.
Vec3d lvlh_to_body(const Vec3d& s, const Vec3d& v) noexcept {
  const double ss = s.squaredNorm();
  const double d = (1.0 + ss) * (1.0 + ss);
  const double a = 4.0 * (1.0 - ss) / d, b = 8.0 / d;
  const Vec3d c = s.cross(v);
  const Vec3d e = s.cross(c);
  return Vec3d(v.x() - a * c.x() + b * e.x(), v.y() - a * c.y() + b * e.y(), v.z() - a * c.z() + b * e.z());
}

}  // namespace

void Plant::rates(const Vec3d& s, const Vec3d& w, const Vec4d& u, const Vec3d& T, Vec3d& sigma_dot,
                  Vec3d& omega_dot) const noexcept {
  const Vec3d arm = arm0_ + u(0) * axis_;
  const Vec3d tb = lvlh_to_body(s, T);
  const Vec3d h = p_.J * w;
  // J w' = -w x J w + tau_T + tau_F (Eq. 2), tau_T = arm x R(sigma) T (Eq. 1).
  const Vec3d m = arm.cross(tb) + u.tail<3>() - w.cross(h);
  omega_dot = Jinv_ * m;
  // sigma' = G(sigma) w, G = 1/4 [(1 - s's) I + 2 s^x + 2 s s'].
  const double q = 1.0 - s.squaredNorm();
  sigma_dot = 0.25 * (q * w + 2.0 * s.cross(w) + 2.0 * s.dot(w) * s);
}

void Plant::substep(Vec3d& s, Vec3d& w, const Vec4d& u, const Vec3d& T, double h) const noexcept {
  const double hh = 0.5 * h, h6 = h / 6.0;
  Vec3d ks1, kw1, ks2, kw2, ks3, kw3, ks4, kw4;
  rates(s, w, u, T, ks1, kw1);
  rates(s + hh * ks1, w + hh * kw1, u, T, ks2, kw2);
  rates(s + hh * ks2, w + hh * kw2, u, T, ks3, kw3);
  rates(s + h * ks3, w + h * kw3, u, T, ks4, kw4);
  s += h6 * (ks1 + 2.0 * ks2 + 2.0 * ks3 + ks4);
  w += h6 * (kw1 + 2.0 * kw2 + 2.0 * kw3 + kw4);
}

void Plant::advance(Vec3d& sigma, Vec3d& omega, const Vec4d& u, const double* T_sub, double duration) noexcept {
  const int n = p_.substeps;
  const double h = (duration > 0.0 ? duration : p_.dT) / n;
  for (int i = 0; i < n; ++i) {
    const Vec3d T = T_sub ? Vec3d(T_sub[3 * i], T_sub[3 * i + 1], T_sub[3 * i + 2]) : p_.T;
    substep(sigma, omega, u, T, h);
    const double ss = sigma.squaredNorm();
    if (ss > 1.0) {  // shadow set: the same attitude with |sigma| < 1
      sigma = -sigma / ss;
      ++switches_;
    }
  }
}

Vec3d Plant::tension_torque(const Vec3d& sigma, double dl, const Vec3d& T) const noexcept {
  return (arm0_ + dl * axis_).cross(lvlh_to_body(sigma, T));
}

}  // namespace tsr_rt
