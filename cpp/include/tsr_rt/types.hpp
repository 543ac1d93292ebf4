// Fixed-size Eigen types used across tsr_rt, and the problem dimensions.
//
// Vec3 ... Mat44 hold the controller's scalar (Real, real.hpp); Vec3d, Vec4d, Vec6d and Mat3d
// are double always: the simulated plant's, and the boundary's where a float build converts.
#pragma once

#include <Eigen/Core>

#include "tsr_rt/real.hpp"
#include "tsr_rt_params.hpp"  // Params and the compiled limits (kMaxHorizon, ...)

namespace tsr_rt {

inline constexpr int kNx = 6;  // x = [sigma_e (3), omega_e (3)]
inline constexpr int kNu = 4;  // u = [dl, tau_x, tau_y, tau_z]

using Vec3 = Eigen::Matrix<Real, 3, 1>;
using Vec4 = Eigen::Matrix<Real, kNu, 1>;
using Vec6 = Eigen::Matrix<Real, kNx, 1>;
using Mat3 = Eigen::Matrix<Real, 3, 3>;
using Mat66 = Eigen::Matrix<Real, kNx, kNx>;
using Mat64 = Eigen::Matrix<Real, kNx, kNu>;
using Mat44 = Eigen::Matrix<Real, kNu, kNu>;

using Vec3d = Eigen::Matrix<double, 3, 1>;
using Vec4d = Eigen::Matrix<double, kNu, 1>;
using Vec6d = Eigen::Matrix<double, kNx, 1>;
using Mat3d = Eigen::Matrix<double, 3, 3>;

}  // namespace tsr_rt
