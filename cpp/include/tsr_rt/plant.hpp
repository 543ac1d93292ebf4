// The simulated debris in C++: the paper's attitude dynamics (Eqs. 1-2) integrated with a
// fixed-step RK4 of its own, for closed-loop simulation (the controller's generated model is
// not used: the plant is an independent integration of sigma (LVLH -> body) and omega, not of
// the error state). The numpy plant (python/tsr_rt/sim/plant.py) is its test reference.
#pragma once

#include "tsr_rt/types.hpp"

namespace tsr_rt {

// The plant's share of the parameters: what the debris really is (it may differ from the
// controller's Params: model mismatch). Default: the paper's debris (Params{}).
struct PlantParams {
  Mat3d J = Params{}.J.cast<double>();            // [kg m^2] inertia about the CoM, body frame (symmetric PD)
  Vec3d C = Params{}.C.cast<double>();            // [m] capture point, body frame
  double alpha = static_cast<double>(Params{}.alpha);  // [rad] TM axis angle alpha
  double beta = static_cast<double>(Params{}.beta);    // [rad] TM axis angle beta
  double l0 = static_cast<double>(Params{}.l0);        // [m] TM length at dl = 0
  Vec3d T = Params{}.T.cast<double>();            // [N] tension (LVLH) when no per-substep tension is given
  double dT = static_cast<double>(Params{}.dT);        // [s] sample time: the interval advance() integrates
  int substeps = 20;              // RK4 substeps per sample (>= 1)
};

class Plant {
 public:
  // p (in): the debris. Throws std::invalid_argument if J is not invertible or not finite,
  // substeps < 1, or dT is not finite and > 0. Nothing is allocated, here or later.
  explicit Plant(const PlantParams& p);

  // Eq. 2 with the tension torque of Eq. 1. sigma (in): MRP LVLH -> body; omega (in): body
  // rate [rad/s]; u (in): [dl, tau_F] held; T (in): tension, LVLH [N]. sigma_dot (out),
  // omega_dot (out): the time derivatives.
  void rates(const Vec3d& sigma, const Vec3d& omega, const Vec4d& u, const Vec3d& T, Vec3d& sigma_dot,
             Vec3d& omega_dot) const noexcept;

  // One sample with u held (zero-order hold). sigma, omega (in/out): the state, advanced by
  // dT (or by `duration` [s] when it is > 0), in `substeps` RK4 substeps; after each substep
  // sigma switches to its shadow set when |sigma| > 1 (counted by switches()). u (in): the
  // control. T_sub (in): nullptr for the constant PlantParams::T, else substeps x 3 doubles
  // (row-major), the LVLH tension held over each substep [N].
  void advance(Vec3d& sigma, Vec3d& omega, const Vec4d& u, const double* T_sub = nullptr,
               double duration = 0.0) noexcept;

  // Tension torque of Eq. 1 at the state: (BN0 + dl a) x R(sigma) T [N m]. sigma (in), dl (in,
  // [m]), T (in, LVLH [N]).
  Vec3d tension_torque(const Vec3d& sigma, double dl, const Vec3d& T) const noexcept;

  const PlantParams& params() const noexcept { return p_; }
  int switches() const noexcept { return switches_; }  // shadow-set switches so far
  void reset_switches() noexcept { switches_ = 0; }

 private:
  void substep(Vec3d& sigma, Vec3d& omega, const Vec4d& u, const Vec3d& T, double h) const noexcept;

  PlantParams p_;
  Mat3d Jinv_;
  Vec3d axis_;  // TM axis a
  Vec3d arm0_;  // BN0 = C + l0 a
  int switches_ = 0;
};

}  // namespace tsr_rt
