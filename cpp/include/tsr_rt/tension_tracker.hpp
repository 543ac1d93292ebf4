// The tension rule, written once: which equilibrium the controller regulates to as the
// measured tension changes, and when the tether counts as slack. Controller::set_tension uses
// it; the Python binding exposes it to the simulator's record and to the IPOPT baseline, so
// every path follows the same equilibrium.
#pragma once

#include "tsr_rt/types.hpp"

namespace tsr_rt {

class TensionTracker {
 public:
  // arm (in): lever arm BN0 = C + l0 a, body frame [m].
  // T (in): the tension sigma_eq belongs to, LVLH [N] (its direction is what matters).
  // sigma_eq (in): the equilibrium MRP regulated to for T.
  // slack_tension (in): threshold [N]; |T| below it is slack (sigma_eq is held).
  // follow (in): whether a new tension direction moves sigma_eq (false: sigma_eq is fixed).
  void reset(const Vec3& arm, const Vec3& T, const Vec3& sigma_eq, Real slack_tension,
             bool follow) noexcept;

  // T (in): a new tension measurement, LVLH [N]. A taut tether whose direction differs from
  // the one sigma_eq belongs to (by the difference of unit vectors, so T -> -T counts) moves
  // sigma_eq to the nearest equilibrium of the new direction (smallest rotation from the
  // current one); a slack tether holds it. Returns false, changing nothing, if T is not finite.
  // The rule is path dependent: a closed loop of tension directions leaves sigma_eq turned about
  // the lever arm by the loop's solid angle (still an equilibrium; tests/test_envelope.py).
  bool update(const Vec3& T) noexcept;

  // sigma (in): an attitude, MRP LVLH -> body. Moves sigma_eq to the point of the equilibrium
  // circle of the current tension direction nearest to sigma (smallest rotation), the rule of
  // Params::track_equilibrium_set: a function of the tension direction and the attitude, so no
  // path dependence. Returns false, changing nothing, if sigma is not finite or no taut
  // direction was ever measured.
  bool nearest(const Vec3& sigma) noexcept;

  // arm (in): a new lever arm BN0, body frame [m] (the adaptive estimate of C moves it).
  // sigma_eq moves to the nearest equilibrium of the new arm for the tension direction it
  // belongs to (smallest rotation from the current sigma_eq), slack or not: the equilibrium
  // is a property of the geometry. Returns false, changing nothing, if arm is not finite or
  // the equilibrium is undefined (|arm| below 1e-12).
  bool set_arm(const Vec3& arm) noexcept;

  const Vec3& sigma_eq() const noexcept { return sigma_eq_; }
  const Vec3& arm() const noexcept { return arm_; }
  const Vec3& tension() const noexcept { return T_; }  // the last accepted measurement [N]
  bool slack() const noexcept { return slack_; }

 private:
  Vec3 arm_ = Vec3::Zero();
  Vec3 T_ = Vec3::Zero();
  Vec3 sigma_eq_ = Vec3::Zero();
  Vec3 direction_ = Vec3::Zero();  // unit tension direction sigma_eq belongs to
  Real slack_tension_ = 0.0;
  bool follow_ = true;
  bool slack_ = false;
};

}  // namespace tsr_rt
