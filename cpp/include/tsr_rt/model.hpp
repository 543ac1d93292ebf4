// The generated error model (codegen/) behind a typed C++ interface.
#pragma once

#include <array>

#include "tsr_rt/types.hpp"
#include "tsr_model_layout.h"

namespace tsr_rt {

inline constexpr int kNp = TSR_NP;
using ParamVec = Eigen::Matrix<Real, kNp, 1>;

// Physical and discretisation parameters of the model, in SI units and radians.
struct ModelParams {
  Mat3 J = Mat3::Identity();      // symmetric positive-definite inertia [kg m^2]
  Vec3 C = Vec3::Zero();          // capture point, body frame [m]
  Real alpha = 0.0;             // TM axis angles [rad]
  Real beta = 0.0;
  Real l0 = 1.0;                // initial TM length [m]
  Vec3 T = Vec3::Zero();          // tension, LVLH [N]
  Vec3 sigma_eq = Vec3::Zero();   // equilibrium attitude (MRP, LVLH -> body)
  Real dT = 0.1;                // sample time [s]
  int m = 5;                      // RK4 substeps per sample
};

// The model's share of the parameters.
ModelParams model_params(const Params& p) noexcept;

// Pack into the generated code's runtime parameter vector (layout in codegen/layout.py).
ParamVec pack_params(const ModelParams& mp) noexcept;

// TM axis a and the lever BN0 = C + l0 a (Eq. 1 and docs/paper.md).
Vec3 tm_axis(Real alpha, Real beta) noexcept;

// Discrete model x+ = F(x, u) over one sample (m RK4 substeps), and its Jacobians.
// A substep that ends with |sigma_e|^2 > kSubstepShadowSwitch continues from the shadow set
// (the same attitude, |sigma_e| < 1): a sample may turn the debris by more than a full turn
// (a long dT at a valid rate), and without the switch its substeps run into the MRP
// singularity at 360 deg, where the prediction overflows. Below the threshold the sample is
// Eqs. 7-8 as written, the same bits as before and as the references (reference.rk4_step and
// the CasADi model).
inline constexpr Real kSubstepShadowSwitch = 3.0;
// The work arrays of the generated code live in the object: no allocation, not re-entrant
// across threads for one instance.
class Model {
 public:
  void set_params(const ModelParams& mp) noexcept;
  // Raw parameter vector; m is read from its "m" entry (rounded, at least 1).
  void set_param_vector(const ParamVec& p) noexcept;
  const ParamVec& params() const noexcept { return p_; }
  int substeps() const noexcept { return m_; }

  void ode(const Vec6& x, const Vec4& u, Vec6& xdot) noexcept;
  // The continuous dynamics and their exact Jacobians at (x, u): fx = df/dx, fu = df/du.
  void ode_jac(const Vec6& x, const Vec4& u, Vec6& xdot, Mat66& fx, Mat64& fu) noexcept;
  void step(const Vec6& x, const Vec4& u, Vec6& xn) noexcept;
  // Exact Jacobians of step() by forward sensitivities (see codegen/model.py for why).
  void step_jac(const Vec6& x, const Vec4& u, Vec6& xn, Mat66& A, Mat64& B) noexcept;

 private:
  ParamVec p_ = ParamVec::Zero();
  std::array<Real, TSR_NQ> q_{};  // tsr_derived(p): parameter-only terms
  int m_ = 1;
  std::array<long long, TSR_SZ_IW> iw_{};
  std::array<Real, TSR_SZ_W> w_{};
};

}  // namespace tsr_rt
