#include "tsr_rt/tension_tracker.hpp"

#include "tsr_rt/equilibrium.hpp"

namespace tsr_rt {

void TensionTracker::reset(const Vec3& arm, const Vec3& T, const Vec3& sigma_eq,
                           Real slack_tension, bool follow) noexcept {
  arm_ = arm;
  T_ = T;
  sigma_eq_ = sigma_eq;
  direction_ = unit_direction(T);
  slack_tension_ = slack_tension;
  follow_ = follow;
  slack_ = magnitude(T) < slack_tension;
}

bool TensionTracker::update(const Vec3& T) noexcept {
  if (!T.allFinite()) return false;
  slack_ = magnitude(T) < slack_tension_;  // a finite T: never NaN
  // Compared with the direction sigma_eq belongs to, not with the last measurement: after a
  // slack spell the last measurement has no meaningful direction.
  if (follow_ && !slack_ && (unit_direction(T) - direction_).norm() > 1e-12) {
    Vec3 s;
    if (equilibrium(arm_, T, sigma_eq_, 0.0, s) && s.allFinite()) {  // never store a non-finite target
      sigma_eq_ = s;
      direction_ = unit_direction(T);
    }
  }
  T_ = T;
  return true;
}

bool TensionTracker::nearest(const Vec3& sigma) noexcept {
  // direction_ (unit) keeps the last taut direction through a slack spell.
  Vec3 s;
  if (!equilibrium(arm_, direction_, sigma, 0.0, s) || !s.allFinite()) return false;
  sigma_eq_ = s;
  return true;
}

bool TensionTracker::set_arm(const Vec3& arm) noexcept {
  if (!arm.allFinite()) return false;
  if (arm == arm_) return true;
  Vec3 s;
  if (!equilibrium(arm, direction_, sigma_eq_, 0.0, s) || !s.allFinite()) return false;
  arm_ = arm;
  sigma_eq_ = s;
  return true;
}

}  // namespace tsr_rt
