#include "tsr_rt/tension_tracker.hpp"

#include "tsr_rt/equilibrium.hpp"

namespace tsr_rt {

void TensionTracker::reset(const Vec3& arm, const Vec3& T, const Vec3& sigma_eq,
                           double slack_tension, bool follow) noexcept {
  arm_ = arm;
  T_ = T;
  sigma_eq_ = sigma_eq;
  direction_ = T.normalized();
  slack_tension_ = slack_tension;
  follow_ = follow;
  slack_ = T.norm() < slack_tension;
}

bool TensionTracker::update(const Vec3& T) noexcept {
  if (!T.allFinite()) return false;
  slack_ = T.norm() < slack_tension_;
  // Compared with the direction sigma_eq belongs to, not with the last measurement: after a
  // slack spell the last measurement has no meaningful direction.
  if (follow_ && !slack_ && (T.normalized() - direction_).norm() > 1e-12) {
    Vec3 s;
    if (equilibrium(arm_, T, sigma_eq_, 0.0, s)) {
      sigma_eq_ = s;
      direction_ = T.normalized();
    }
  }
  T_ = T;
  return true;
}

}  // namespace tsr_rt
