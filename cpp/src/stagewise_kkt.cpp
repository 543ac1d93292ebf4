// The stagewise QP's Newton system: the backward Riccati factorisation with the barrier
// weights, the direction's backward and forward passes, and the fraction-to-boundary step.
#include "tsr_rt/stagewise_qp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "stagewise_detail.hpp"

namespace tsr_rt {

using namespace stagewise_detail;

// M = R + (rate-row barrier weights) e0 e0' at stage k: what couples u_k to p_k.
Mat44 StagewiseQp::coupling(const StagewiseQpData& d, int k) const noexcept {
  const Real* w = w_.data() + static_cast<size_t>(k) * kC;
  Mat44 M = d.R;
  M(0, 0) += w[kRateLo] + w[kRateHi];
  return M;
}

// Backward Riccati recursion of the Newton system, value function in [x_k; p_k]:
//   V = 1/2 [x;p]' [Pxx Ppx'; Ppx Ppp] [x;p]. The barrier weights w_ enter the u-block
// (box) and the (u[0], p[0]) pair (rate rows). Stores per stage L (Cholesky of H_uu),
// Yx = L^-1 H_ux, Yp = L^-1 H_up. x_0 and p_0 are fixed, so stage 0 needs no update of P.
bool StagewiseQp::factor(const StagewiseQpData& d) noexcept { return riccati(d, false) || riccati(d, true); }

namespace {
// P = [Pxx Ppx'; Ppx Ppp] (in/out) projected onto the positive semidefinite matrices: its
// eigenvalues below 0 set to 0, by cyclic Jacobi rotations (at most kJacobiSweeps sweeps of the
// 45 pairs, until the off-diagonal part is rounding). Our own, in fixed loops: Eigen's
// SelfAdjointEigenSolver references malloc, which the bare-metal images do not link.
[[gnu::noinline]] void semidefinite_part(Mat66& Pxx, Mat46& Ppx, Mat44& Ppp) noexcept {
  constexpr int n = kNx + kNu;
  using Mat10 = Eigen::Matrix<Real, n, n>;
  Mat10 A, V = Mat10::Identity();  // the stack of a fallback: two 10 x 10, nothing more
  // the lower triangle, as the recursion's factors read P
  for (int j = 0; j < n; ++j)
    for (int i = j; i < n; ++i) {
      const Real v = j < kNx ? (i < kNx ? Pxx(i, j) : Ppx(i - kNx, j)) : Ppp(i - kNx, j - kNx);
      A(i, j) = v;
      A(j, i) = v;
    }
  const Real tiny = std::numeric_limits<Real>::epsilon() * A.norm();
  for (int sweep = 0; sweep < kJacobiSweeps; ++sweep) {
    Real off = 0.0;
    for (int p = 0; p < n; ++p)
      for (int q = p + 1; q < n; ++q) off = std::max(off, std::fabs(A(p, q)));
    if (!(off > tiny)) break;
    for (int p = 0; p < n; ++p) {
      for (int q = p + 1; q < n; ++q) {
        if (std::fabs(A(p, q)) <= tiny) continue;
        // the rotation in (p, q) that zeroes A(p, q): t = tan of its angle, the smaller root
        const Real theta = (A(q, q) - A(p, p)) / (2.0 * A(p, q));
        const Real t = std::copysign(Real(1), theta) / (std::fabs(theta) + std::sqrt(theta * theta + 1.0));
        const Real c = 1.0 / std::sqrt(t * t + 1.0), sn = t * c;
        for (int k = 0; k < n; ++k) {  // A J, V J
          const Real akp = A(k, p), akq = A(k, q);
          A(k, p) = c * akp - sn * akq;
          A(k, q) = sn * akp + c * akq;
          const Real vkp = V(k, p), vkq = V(k, q);
          V(k, p) = c * vkp - sn * vkq;
          V(k, q) = sn * vkp + c * vkq;
        }
        for (int k = 0; k < n; ++k) {  // J' (A J)
          const Real apk = A(p, k), aqk = A(q, k);
          A(p, k) = c * apk - sn * aqk;
          A(q, k) = sn * apk + c * aqk;
        }
      }
    }
  }
  Eigen::Matrix<Real, n, 1> ev;
  for (int i = 0; i < n; ++i) ev(i) = std::max(A(i, i), Real(0));
  // V diag(ev) V', coefficient by coefficient (Eigen's blocked product can allocate)
  for (int j = 0; j < n; ++j)
    for (int i = j; i < n; ++i) {
      Real v = 0.0;
      for (int k = 0; k < n; ++k) v += V(i, k) * ev(k) * V(j, k);
      if (j < kNx) {
        if (i < kNx) Pxx(i, j) = Pxx(j, i) = v;
        else Ppx(i - kNx, j) = v;
      } else {
        Ppp(i - kNx, j - kNx) = Ppp(j - kNx, i - kNx) = v;
      }
    }
}
}  // namespace

// clamp: P made positive semidefinite after every stage's update (semidefinite_part()),
// factor()'s second try. The value function of a convex QP is positive semidefinite, but in
// float the update's difference A'PA - Yx'Yx can leave a direction of it negative that the
// following stages amplify: over envelope set #7659 of seed 10016 (N = 50) the u-block's
// diagonal reached -2.8e6 at stage 19, and every QP of its loop from the equilibrium failed
// (status 3). A fallback only: a 10 x 10 eigendecomposition a stage.
bool StagewiseQp::riccati(const StagewiseQpData& d, bool clamp) noexcept {
  Mat66 Pxx = d.QN;
  Mat46 Ppx = Mat46::Zero();
  Mat44 Ppp = Mat44::Zero();
  for (int k = N_ - 1; k >= 0; --k) {
    const Mat66& A = d.A[k];
    const Mat64& B = d.B[k];
    const Real* w = w_.data() + static_cast<size_t>(k) * kC;
    // H_uu = M + E with M = R + wr e0 e0' (what couples u to p: H_up = -M, H_pp = M) and
    // E = S + box weights + [B; I]' P_{k+1} [B; I], both positive semidefinite.
    const Mat46 F = B.transpose() * Pxx + Ppx;
    Mat44& E = E_[k];
    E = d.S + Ppp;
    E.noalias() += F * B;
    E.noalias() += (Ppx * B).transpose();
    for (int j = 0; j < kNu; ++j) E(j, j) += w[j] + w[kNu + j];
    const Mat44 M = coupling(d, k);
    Mat44& L = L_[k];
    Mat46& Yx = Yx_[k];
    Yx.noalias() = F * A;
    Mat44& Yp = Yp_[k];
    Yp = -M;
    const bool any_fixed = has_fixed(k);
    Mat44 H = M + E;
    if (any_fixed) {
      // Fixed components take no step: their rows and columns of the u-block become the
      // identity and their rows of H_ux and H_up zero, so the recursion runs over the rest.
      for (int j = 0; j < kNu; ++j) {
        if (!fixed_[static_cast<size_t>(k) * kNu + j]) continue;
        H.row(j).setZero();
        H.col(j).setZero();
        H(j, j) = 1.0;
        Yx.row(j).setZero();
        Yp.row(j).setZero();
      }
    }
    if (!cholesky4(H, L)) {
      // Positive definite but for rounding (a Delta l weight of 1e-5 beside B'PB of 1e6 in
      // float): the free diagonal shifted by kFactorShift of its largest entry, once, a
      // proximal weight on this stage's step that the merit then judges. E takes it too, so
      // that H = M + E stays the identity the rest of the recursion relies on.
      const Real shift = kFactorShift * H.diagonal().cwiseAbs().maxCoeff();
      for (int j = 0; j < kNu; ++j) {
        if (fixed_[static_cast<size_t>(k) * kNu + j]) continue;
        H(j, j) += shift;
        E(j, j) += shift;
      }
      if (!cholesky4(H, L)) return false;
    }
    lower_solve(L, Yx);
    lower_solve(L, Yp);
    if (k == 0) break;
    const Mat66 PA = Pxx * A;
    Pxx = d.Q;
    Pxx.noalias() += A.transpose() * PA;
    Pxx.noalias() -= Yx.transpose() * Yx;
    Ppx.noalias() = -Yp.transpose() * Yx;
    // P_pp = M - M H_uu^-1 M = M H_uu^-1 E: no cancellation when a rate row's weight is large.
    // With fixed components (F free, X fixed, H_f = M_FF + E_FF) the same identity on the free
    // rows, E_FF H_f^-1 M_F., and M_X. - M_XF H_f^-1 M_F. on the fixed ones.
    Mat44 P;
    if (any_fixed) {
      Mat44 Pf = Mat44::Zero();
      for (int j = 0; j < kNu; ++j) Pf(j, j) = fixed_[static_cast<size_t>(k) * kNu + j] ? 0.0 : 1.0;
      const Mat44 Px = Mat44::Identity() - Pf;
      Mat44 Z = Pf * M;  // H_f^-1 M_F. (zero rows X), column by column
      for (int c = 0; c < kNu; ++c) {
        Vec4 z = Z.col(c);
        lower_solve(L, z);
        upper_solve_t(L, z);
        Z.col(c) = Pf * z;
      }
      P = (Pf * E * Pf - Px * M * Pf) * Z + Px * M;
    } else {
      Mat44 Z = E;
      lower_solve(L, Z);
      P = -Yp.transpose() * Z;
    }
    Ppp = 0.5 * (P + P.transpose());
    if (clamp) semidefinite_part(Pxx, Ppx, Ppp);
  }
  return true;
}

// Newton direction for the current iterate: the Riccati factor of factor(), a backward pass
// for the gradient and a forward pass. sigma_mu: the centring target; corrector: add Mehrotra's
// second-order term ds_aff .* dlam_aff. Writes du_, dx_, ds_, dlam_.
void StagewiseQp::solve_direction(const StagewiseQpData& d, Real sigma_mu, bool corrector) noexcept {
  // t_i: what constraint i adds to the gradient along its normal (0 for an absent one:
  // its w, rp and inv_s are 0).
  const size_t nc = static_cast<size_t>(N_) * kC;
  for (size_t i = 0; i < nc; ++i) {
    const Real corr = corrector ? ds_aff_[i] * dlam_aff_[i] : 0.0;
    t_[i] = w_[i] * rp_[i] + (corr - sigma_mu) * inv_s_[i];
  }
  Vec6 vx = gx_[N_];
  Vec4 vp = Vec4::Zero();
  for (int k = N_ - 1; k >= 0; --k) {
    const Real* t = t_.data() + static_cast<size_t>(k) * kC;
    // The u-gradient is h - gp, with gp the p-gradient (the part M couples: R (u - p) and the
    // rate rows) and h the rest; kept apart so that no large rate term cancels.
    Vec4 gp = gp_[k];
    gp(0) -= t[kRateLo] - t[kRateHi];
    Vec4 h = hu_[k] + vp;
    for (int j = 0; j < kNu; ++j) h(j) += t[j] - t[kNu + j];
    h.noalias() += d.B[k].transpose() * vx;
    Vec4& l = l_[k];
    l = h - gp;
    const bool any_fixed = has_fixed(k);
    if (any_fixed)
      for (int j = 0; j < kNu; ++j)
        if (fixed_[static_cast<size_t>(k) * kNu + j]) l(j) = 0.0;
    lower_solve(L_[k], l);
    if (k == 0) break;
    Vec6 gx = gx_[k];
    gx.noalias() += d.A[k].transpose() * vx;
    gx.noalias() -= Yx_[k].transpose() * l;
    vx = gx;
    if (any_fixed) {
      // v_p = gp + M H_f^-1 (h - gp) over the free components (l holds L^-1 of it).
      Vec4 a = l;
      upper_solve_t(L_[k], a);
      vp = gp;
      vp.noalias() += coupling(d, k) * a;
      continue;
    }
    // v_p = gp + M H_uu^-1 (h - gp) = E H_uu^-1 gp + M H_uu^-1 h (no cancellation either).
    Vec4 a = gp, c = h;
    lower_solve(L_[k], a);
    upper_solve_t(L_[k], a);
    lower_solve(L_[k], c);
    vp.noalias() = E_[k] * a;
    vp.noalias() -= Yp_[k].transpose() * c;
  }
  dx_[0].setZero();
  Vec4 dp = Vec4::Zero();
  for (int k = 0; k < N_; ++k) {
    Vec4 v = l_[k];
    v.noalias() += Yx_[k] * dx_[k];
    v.noalias() += Yp_[k] * dp;
    upper_solve_t(L_[k], v);
    du_[k] = -v;
    dx_[k + 1].noalias() = d.A[k] * dx_[k];
    dx_[k + 1].noalias() += d.B[k] * du_[k];
    dp = du_[k];
  }
  for (int k = 0; k < N_; ++k) {
    const size_t b = static_cast<size_t>(k) * kC;
    const Vec4& du = du_[k];
    const Real dinc = du(0) - (k == 0 ? 0.0 : du_[k - 1](0));
    Real a_dz[kC];
    for (int j = 0; j < kNu; ++j) {
      a_dz[j] = du(j);
      a_dz[kNu + j] = -du(j);
    }
    a_dz[kRateLo] = dinc;
    a_dz[kRateHi] = -dinc;
    for (int j = 0; j < kC; ++j) {
      const size_t i = b + j;
      ds_[i] = a_dz[j] + rp_[i];
      const Real corr = corrector ? ds_aff_[i] * dlam_aff_[i] : 0.0;
      dlam_[i] = on_[i] ? -(s_[i] * lam_[i] - sigma_mu + corr + lam_[i] * ds_[i]) * inv_s_[i] : 0.0;
    }
  }
}

Real StagewiseQp::max_step() const noexcept {
  Real a = 1.0;
  const size_t nc = static_cast<size_t>(N_) * kC;
  for (size_t i = 0; i < nc; ++i) {
    if (!on_[i]) continue;
    if (ds_[i] < 0.0) a = std::min(a, -s_[i] / ds_[i]);
    if (dlam_[i] < 0.0) a = std::min(a, -lam_[i] / dlam_[i]);
  }
  return a;
}

}  // namespace tsr_rt
