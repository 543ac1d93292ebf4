#include "tsr_rt/model.hpp"

#include <algorithm>
#include <cmath>

// The generated code's scalar is the controller's (the model object is compiled with
// casadi_real=float in a float build: CMakeLists.txt's tsr_rt_add_core).
#define casadi_real ::tsr_rt::Real
#include "tsr_model.h"
#include "tsr_rt/mrp.hpp"

namespace tsr_rt {

Vec3 tm_axis(Real alpha, Real beta) noexcept {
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
  p(TSR_P_M) = static_cast<Real>(mp.m);
  return p;
}

void Model::set_params(const ModelParams& mp) noexcept { set_param_vector(pack_params(mp)); }

void Model::set_param_vector(const ParamVec& p) noexcept {
  p_ = p;
  const Real m = std::round(p(TSR_P_M));
  m_ = (std::isfinite(m) && m >= 1.0) ? static_cast<int>(std::min(m, 1e6)) : 1;
  p_(TSR_P_M) = static_cast<Real>(m_);
  const Real* arg[TSR_SZ_ARG] = {p_.data()};
  Real* res[TSR_SZ_RES] = {q_.data()};
  tsr_derived(arg, res, iw_.data(), w_.data(), 0);
}

void Model::ode(const Vec6& x, const Vec4& u, Vec6& xdot) noexcept {
  const Real* arg[TSR_SZ_ARG] = {x.data(), u.data(), q_.data()};
  Real* res[TSR_SZ_RES] = {xdot.data()};
  tsr_ode(arg, res, iw_.data(), w_.data(), 0);
}

void Model::ode_jac(const Vec6& x, const Vec4& u, Vec6& xdot, Mat66& fx, Mat64& fu) noexcept {
  const Real* arg[TSR_SZ_ARG] = {x.data(), u.data(), q_.data()};
  Real* res[TSR_SZ_RES] = {xdot.data(), fx.data(), fu.data()};  // dense, column-major
  tsr_ode_jac(arg, res, iw_.data(), w_.data(), 0);
}

namespace {
// |sigma|^2 = 3 (a turn of 240 deg): the kinematics' gain (1 + |sigma|^2) / 4 is twice its
// value at |sigma| = 1 there, still far from the singularity, and the attitudes the controller
// predicts over one ordinary sample never get there (so those samples keep their bits).
bool past_shadow_switch(const Vec6& y) noexcept { return y.head<3>().squaredNorm() > kSubstepShadowSwitch; }
}  // namespace

void Model::step(const Vec6& x, const Vec4& u, Vec6& xn) noexcept {
  Vec6 cur = x;
  const Real* arg[TSR_SZ_ARG] = {cur.data(), u.data(), q_.data()};
  Real* res[TSR_SZ_RES] = {xn.data()};
  for (int k = 0; k < m_; ++k) {
    tsr_substep(arg, res, iw_.data(), w_.data(), 0);
    if (past_shadow_switch(xn)) xn.head<3>() = mrp::shortest(xn.head<3>());
    cur = xn;
  }
}

// Forward sensitivities through each RK4 stage: S = d(state)/d[x0, u] (6 x 10). Stage i of a
// substep evaluates f and its Jacobians at the stage point ys and the stage's sensitivity
// D = fx Ss + [0 fu]; RK4 accumulates acc = D1 + 2 D2 + 2 D3 + D4 and S += h/6 acc.
// Column c of D needs only column c of Ss, so one pass per column computes D's column and at
// once adds it into acc and forms the next stage's Ss column (no D stored, no copies of S);
// every entry is computed by the same operations in the same order as the matrix form
// (fx Ss summed over j = 0..5, then + fu), so the result is the same bit for bit. In the first
// substep S = [I 0] and the first stage's D is [fx fu] exactly: that product is skipped.
void Model::step_jac(const Vec6& x, const Vec4& u, Vec6& xn, Mat66& A, Mat64& B) noexcept {
  using Mat6x10 = Eigen::Matrix<Real, kNx, kNx + kNu>;
  const Real h = q_[TSR_NQ - 1];  // dT / m
  const Real h2 = 0.5 * h, h6 = h / 6.0;
  Vec6 y = x, ys, k, ksum;
  Mat66 fx;
  Mat64 fu;
  Mat6x10 S, Ss, acc;
  S.setZero();
  S.leftCols<kNx>().setIdentity();
  const Real* arg[TSR_SZ_ARG] = {nullptr, u.data(), q_.data()};
  Real* res[TSR_SZ_RES] = {k.data(), fx.data(), fu.data()};
  auto jacobians_at = [&](const Vec6& at) {
    arg[0] = at.data();
    tsr_ode_jac(arg, res, iw_.data(), w_.data(), 0);
  };
  // Column c of this stage's D, from column c of `from` (Ss, or S in a first stage). Written
  // as the left fold over j that Eigen's lazy product computes (f_r0 v_0 + f_r1 v_1 + ...), in
  // a loop over rows the compiler vectorises: about a fifth fewer instructions than the Eigen
  // expression per column, the same bits.
  auto d_col = [&](const Mat6x10& from, int c) -> Vec6 {
    Vec6 d;
    const Real* v = from.data() + kNx * c;
    const Real* f = fx.data();
    for (int r = 0; r < kNx; ++r) d[r] = f[r] * v[0];
    for (int j = 1; j < kNx; ++j)
      for (int r = 0; r < kNx; ++r) d[r] = f[r + kNx * j] * v[j] + d[r];
    if (c >= kNx) d += fu.col(c - kNx);
    return d;
  };
  for (int s = 0; s < m_; ++s) {
    // Stage 1 at (y, S): acc = D, Ss = S + h/2 D.
    jacobians_at(y);
    ksum = k;
    if (s == 0) {
      acc << fx, fu;
      Ss = S + h2 * acc;
    } else {
      for (int c = 0; c < kNx + kNu; ++c) {
        const Vec6 d = d_col(S, c);
        acc.col(c) = d;
        Ss.col(c) = S.col(c) + h2 * d;
      }
    }
    // Stages 2 and 3, both at the half step: acc += 2 D, Ss = S + (h/2, then h) D.
    for (const Real h_next : {h2, h}) {
      ys = y + h2 * k;
      jacobians_at(ys);
      ksum += 2.0 * k;
      for (int c = 0; c < kNx + kNu; ++c) {
        const Vec6 d = d_col(Ss, c);
        acc.col(c) += 2.0 * d;
        Ss.col(c) = S.col(c) + h_next * d;
      }
    }
    // Stage 4: acc += D, then the substep's update of S.
    ys = y + h * k;
    jacobians_at(ys);
    ksum += k;
    for (int c = 0; c < kNx + kNu; ++c) {
      acc.col(c) += d_col(Ss, c);
      S.col(c) += h6 * acc.col(c);
    }
    y += h6 * ksum;
    if (past_shadow_switch(y)) {  // as step(), with the map's Jacobian composed into S
      const Vec3 sg = y.head<3>();
      const Real s2 = sg.squaredNorm();
      const Mat3 D = (2.0 * sg * sg.transpose() - s2 * Mat3::Identity()) / (s2 * s2);
      S.topRows<3>() = (D * S.topRows<3>()).eval();
      y.head<3>() = mrp::shortest(sg);
    }
  }
  xn = y;
  A = S.leftCols<kNx>();
  B = S.rightCols<kNu>();
}

}  // namespace tsr_rt
