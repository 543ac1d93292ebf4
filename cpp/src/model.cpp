#include "tsr_rt/model.hpp"

#include <algorithm>
#include <cmath>

#include "tsr_model.h"

namespace tsr_rt {

Vec3 tm_axis(double alpha, double beta) noexcept {
  return Vec3(std::cos(beta) * std::sin(alpha), std::cos(beta) * std::cos(alpha), std::sin(beta));
}

ModelParams model_params(const Params& p) noexcept {
  ModelParams mp;
  mp.J = p.J;
  mp.C = p.C;
  mp.alpha = p.alpha;
  mp.beta = p.beta;
  mp.l0 = p.l0;
  mp.T = p.T;
  mp.sigma_eq = p.sigma_eq;
  mp.dT = p.dT;
  mp.m = p.m;
  return mp;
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
  const double* arg[TSR_SZ_ARG] = {p_.data()};
  double* res[TSR_SZ_RES] = {q_.data()};
  tsr_derived(arg, res, iw_.data(), w_.data(), 0);
}

void Model::ode(const Vec6& x, const Vec4& u, Vec6& xdot) noexcept {
  const double* arg[TSR_SZ_ARG] = {x.data(), u.data(), q_.data()};
  double* res[TSR_SZ_RES] = {xdot.data()};
  tsr_ode(arg, res, iw_.data(), w_.data(), 0);
}

void Model::ode_jac(const Vec6& x, const Vec4& u, Vec6& xdot, Mat66& fx, Mat64& fu) noexcept {
  const double* arg[TSR_SZ_ARG] = {x.data(), u.data(), q_.data()};
  double* res[TSR_SZ_RES] = {xdot.data(), fx.data(), fu.data()};  // dense, column-major
  tsr_ode_jac(arg, res, iw_.data(), w_.data(), 0);
}

void Model::step(const Vec6& x, const Vec4& u, Vec6& xn) noexcept {
  Vec6 cur = x;
  const double* arg[TSR_SZ_ARG] = {cur.data(), u.data(), q_.data()};
  double* res[TSR_SZ_RES] = {xn.data()};
  for (int k = 0; k < m_; ++k) {
    tsr_substep(arg, res, iw_.data(), w_.data(), 0);
    cur = xn;
  }
}

// Forward sensitivities through each RK4 stage: S = d(state)/d[x0, u] (6 x 10).
void Model::step_jac(const Vec6& x, const Vec4& u, Vec6& xn, Mat66& A, Mat64& B) noexcept {
  using Mat6x10 = Eigen::Matrix<double, kNx, kNx + kNu>;
  const double h = q_[TSR_NQ - 1];  // dT / m
  Vec6 y = x, ys, k;
  Mat66 fx;
  Mat64 fu;
  Mat6x10 S, Ss, D, acc;
  S.setZero();
  S.leftCols<kNx>().setIdentity();
  const double* arg[TSR_SZ_ARG] = {ys.data(), u.data(), q_.data()};
  double* res[TSR_SZ_RES] = {k.data(), fx.data(), fu.data()};
  // One stage: k = f(ys), D = fx Ss + [0 fu].
  auto stage = [&]() {
    tsr_ode_jac(arg, res, iw_.data(), w_.data(), 0);
    D.noalias() = fx * Ss;
    D.rightCols<kNu>() += fu;
  };
  for (int s = 0; s < m_; ++s) {
    ys = y;
    Ss = S;
    stage();
    Vec6 ksum = k;
    acc = D;
    ys = y + 0.5 * h * k;
    Ss = S + 0.5 * h * D;
    stage();
    ksum += 2.0 * k;
    acc += 2.0 * D;
    ys = y + 0.5 * h * k;
    Ss = S + 0.5 * h * D;
    stage();
    ksum += 2.0 * k;
    acc += 2.0 * D;
    ys = y + h * k;
    Ss = S + h * D;
    stage();
    ksum += k;
    acc += D;
    y += (h / 6.0) * ksum;
    S += (h / 6.0) * acc;
  }
  xn = y;
  A = S.leftCols<kNx>();
  B = S.rightCols<kNu>();
}

}  // namespace tsr_rt
