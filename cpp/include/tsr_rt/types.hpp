// Fixed-size Eigen types used across tsr_rt, and the problem dimensions.
#pragma once

#include <Eigen/Core>

#include "tsr_rt_params.hpp"  // Params and the compiled limits (kMaxHorizon, ...)

namespace tsr_rt {

inline constexpr int kNx = 6;  // x = [sigma_e (3), omega_e (3)]
inline constexpr int kNu = 4;  // u = [dl, tau_x, tau_y, tau_z]

using Vec3 = Eigen::Matrix<double, 3, 1>;
using Vec4 = Eigen::Matrix<double, kNu, 1>;
using Vec6 = Eigen::Matrix<double, kNx, 1>;
using Mat3 = Eigen::Matrix<double, 3, 3>;
using Mat66 = Eigen::Matrix<double, kNx, kNx>;
using Mat64 = Eigen::Matrix<double, kNx, kNu>;
using Mat44 = Eigen::Matrix<double, kNu, kNu>;

}  // namespace tsr_rt
