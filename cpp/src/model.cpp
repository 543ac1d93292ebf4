#include "tsr_rt/model.hpp"

#include <algorithm>
#include <cmath>

#include "tsr_model.h"

namespace tsr_rt {

Vec3 tm_axis(double alpha, double beta) noexcept {
  return Vec3(std::cos(beta) * std::sin(alpha), std::cos(beta) * std::cos(alpha), std::sin(beta));
}

ParamVec pack_params(const ModelParams& mp) noexcept {
  ParamVec p;
  p(TSR_P_J + 0) = mp.J(0, 0);
  p(TSR_P_J + 1) = mp.J(1, 1);
  p(TSR_P_J + 2) = mp.J(2, 2);
  p(TSR_P_J + 3) = mp.J(0, 1);
  p(TSR_P_J + 4) = mp.J(0, 2);
  p(TSR_P_J + 5) = mp.J(1, 2);
  p.segment<3>(TSR_P_C) = mp.C;
  p(TSR_P_ALPHA) = mp.alpha;
  p(TSR_P_BETA) = mp.beta;
  p(TSR_P_L0) = mp.l0;
  p.segment<3>(TSR_P_T) = mp.T;
  p.segment<3>(TSR_P_SIGMA_EQ) = mp.sigma_eq;
  p(TSR_P_DT) = mp.dT;
  p(TSR_P_M) = static_cast<double>(mp.m);
  return p;
}

void Model::set_params(const ModelParams& mp) noexcept { set_param_vector(pack_params(mp)); }

void Model::set_param_vector(const ParamVec& p) noexcept {
  p_ = p;
  const double m = std::round(p(TSR_P_M));
  m_ = (std::isfinite(m) && m >= 1.0) ? static_cast<int>(std::min(m, 1e6)) : 1;
  p_(TSR_P_M) = static_cast<double>(m_);
}

void Model::ode(const Vec6& x, const Vec4& u, Vec6& xdot) noexcept {
  const double* arg[TSR_SZ_ARG] = {x.data(), u.data(), p_.data()};
  double* res[TSR_SZ_RES] = {xdot.data()};
  tsr_ode(arg, res, iw_.data(), w_.data(), 0);
}

void Model::step(const Vec6& x, const Vec4& u, Vec6& xn) noexcept {
  Vec6 cur = x;
  const double* arg[TSR_SZ_ARG] = {cur.data(), u.data(), p_.data()};
  double* res[TSR_SZ_RES] = {xn.data()};
  for (int k = 0; k < m_; ++k) {
    tsr_substep(arg, res, iw_.data(), w_.data(), 0);
    cur = xn;
  }
}

void Model::step_jac(const Vec6& x, const Vec4& u, Vec6& xn, Mat66& A, Mat64& B) noexcept {
  Vec6 cur = x;
  Mat66 As;
  Mat64 Bs;
  const double* arg[TSR_SZ_ARG] = {cur.data(), u.data(), p_.data()};
  double* res[TSR_SZ_RES] = {xn.data(), As.data(), Bs.data()};
  tsr_substep_jac(arg, res, iw_.data(), w_.data(), 0);
  A = As;
  B = Bs;
  for (int k = 1; k < m_; ++k) {
    cur = xn;
    tsr_substep_jac(arg, res, iw_.data(), w_.data(), 0);
    B = (As * B + Bs).eval();
    A = (As * A).eval();
  }
}

}  // namespace tsr_rt
