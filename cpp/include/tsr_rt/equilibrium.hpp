// Equilibria of Eq. 3 (the tether pulls through the CoM): a circle of attitudes about the
// tether line. Used at construction and whenever a new tension direction is measured.
#pragma once

#include "tsr_rt/types.hpp"

namespace tsr_rt {

// The equilibrium on the stable branch (lever arm BN0 along +R(sigma) T) reached from
// `reference` (an MRP) by the smallest rotation, then turned by `twist` rad about the tether
// line. Writes an MRP with |sigma| <= 1. Returns false (sigma untouched) if |arm| or |T| is
// below 1e-12 or an input is not finite: the equilibrium is then undefined.
bool equilibrium(const Vec3& arm, const Vec3& T, const Vec3& reference, double twist,
                 Vec3& sigma) noexcept;

}  // namespace tsr_rt
