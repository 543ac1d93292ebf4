#include "tsr_rt/condensed_ocp_qp.hpp"

namespace tsr_rt {

using MatX = Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic>;
using VecX = Eigen::Matrix<Real, Eigen::Dynamic, 1>;

void CondensedOcpQp::layout(int N, int rows, Arena& arena) noexcept {
  const std::size_t Ns = static_cast<std::size_t>(N), n = static_cast<std::size_t>(kNu * N);
  const std::size_t r = static_cast<std::size_t>(rows);
  qp_ = DenseQp(kNu * N, N, arena);
  Phi_ = Span<Mat66>::make(arena, Ns + 1, Mat66::Zero());
  Lam_ = Span<Mat66>::make(arena, Ns + 1, Mat66::Zero());
  Gam_ = Span<Mat64>::make(arena, Ns + 1, Mat64::Zero());
  Y_ = Span<Mat64>::make(arena, Ns + 1, Mat64::Zero());
  H_ = Span<Real>::make(arena, n * n, 0.0);
  g0_ = Span<Real>::make(arena, n, 0.0);
  M_ = Span<Real>::make(arena, n * kNx, 0.0);
  g_ = Span<Real>::make(arena, n, 0.0);
  lb_ = Span<Real>::make(arena, n, 0.0);
  ub_ = Span<Real>::make(arena, n, 0.0);
  Arows_ = Span<Real>::make(arena, r * n, 0.0);
  lbA_ = Span<Real>::make(arena, r, 0.0);
  ubA_ = Span<Real>::make(arena, r, 0.0);
  if (arena.sizing() || arena.exhausted()) return;
  // Row k: dl(k) - dl(k-1) (row 0 against the applied u_prev, which sits in the bounds).
  for (int k = 0; k < rows; ++k) {
    Arows_[static_cast<std::size_t>(k) + static_cast<std::size_t>(kNu * k) * r] = 1.0;
    if (k > 0) Arows_[static_cast<std::size_t>(k) + static_cast<std::size_t>(kNu * (k - 1)) * r] = -1.0;
  }
}

void CondensedOcpQp::build(const OcpView& ocp) noexcept {
  const int N = ocp.N;
  const int n = kNu * N;
  const Mat66& Q = *ocp.Q;
  const Mat44& R = *ocp.R;
  const Mat44& S = *ocp.S;
  auto W = [&](int k) -> const Mat66& { return k == N ? *ocp.QN : Q; };
  const Vec6* xbar = ocp.xbar;
  const Mat66* A = ocp.A;
  const Mat64* B = ocp.B;
  // Phi forward; adjoints of the state gradient and of its dx_0 sensitivity backward.
  Phi_[0].setIdentity();
  for (int k = 0; k < N; ++k) Phi_[k + 1].noalias() = A[k] * Phi_[k];
  Vec6 lam = W(N) * xbar[N];
  Lam_[N].noalias() = W(N) * Phi_[N];
  for (int k = N - 1; k >= 0; --k) {
    const int i = k;  // gradient of control block i comes from the adjoint at i+1
    Eigen::Map<Vec4> gi(g0_.data() + kNu * i);
    gi.noalias() = B[i].transpose() * lam;
    Eigen::Matrix<Real, kNu, kNx> Mb = B[i].transpose() * Lam_[k + 1];
    for (int c = 0; c < kNx; ++c)
      for (int r = 0; r < kNu; ++r) M_[static_cast<std::size_t>(kNu * i + r) + static_cast<std::size_t>(c) * n] = Mb(r, c);
    if (k >= 1) {
      lam = W(k) * xbar[k] + A[k].transpose() * lam;
      Lam_[k].noalias() = W(k) * Phi_[k];
      Lam_[k].noalias() += A[k].transpose() * Lam_[k + 1];
    }
  }
  // Hessian block column j: Gam_{k,j} forward, then Y backward, H_ij = B_i' Y_{i+1}.
  Eigen::Map<MatX> H(H_.data(), n, n);
  for (int j = 0; j < N; ++j) {
    Gam_[j + 1] = B[j];
    for (int k = j + 1; k < N; ++k) Gam_[k + 1].noalias() = A[k] * Gam_[k];
    Y_[N].noalias() = W(N) * Gam_[N];
    for (int k = N - 1; k >= j + 1; --k) {
      Y_[k].noalias() = W(k) * Gam_[k];
      Y_[k].noalias() += A[k].transpose() * Y_[k + 1];
    }
    for (int i = j; i < N; ++i) {
      const Mat44 Hij = B[i].transpose() * Y_[i + 1];
      H.block<kNu, kNu>(kNu * i, kNu * j) = Hij;
      H.block<kNu, kNu>(kNu * j, kNu * i) = Hij.transpose();
    }
  }
  // Increment penalty: sum_k (u_k - u_{k-1})' R (u_k - u_{k-1}), u_{-1} = u_prev, and the
  // deviation from the equilibrium control (Delta-l = 0, tau_F = 0): u_k' S u_k.
  for (int k = 0; k < N; ++k) {
    H.block<kNu, kNu>(kNu * k, kNu * k) += (k < N - 1 ? 2.0 : 1.0) * R + S;
    if (k + 1 < N) {
      H.block<kNu, kNu>(kNu * k, kNu * (k + 1)) -= R;
      H.block<kNu, kNu>(kNu * (k + 1), kNu * k) -= R;
    }
  }
  for (int k = 0; k < N; ++k) {
    const StageTerms t = stage_terms(ocp, k);
    Eigen::Map<Vec4>(g0_.data() + kNu * k) += t.r;
    Eigen::Map<Vec4>(lb_.data() + kNu * k) = t.lo;
    Eigen::Map<Vec4>(ub_.data() + kNu * k) = t.hi;
    if (ocp.rows > 0) {
      lbA_[static_cast<std::size_t>(k)] = t.rate_lo;
      ubA_[static_cast<std::size_t>(k)] = t.rate_hi;
    }
  }
  qp_.factorize(n, H_.data());
}

void CondensedOcpQp::shift_warm_start(const OcpView& ocp, bool warm) noexcept {
  // The plan moved one stage since the last solve: so does its active set.
  if (ocp.planned && warm) qp_.shift_warm_start(kNu, ocp.rows > 0 ? 1 : 0);
}

QpStatus CondensedOcpQp::solve(const OcpView& ocp, const Vec6& dx0, bool warm, Real* dz) noexcept {
  const int n = kNu * ocp.N, rows = ocp.rows;
  Eigen::Map<const MatX> M(M_.data(), n, kNx);
  Eigen::Map<VecX> g(g_.data(), n);
  g = Eigen::Map<const VecX>(g0_.data(), n);
  g.noalias() += M * dx0;
  return rows > 0 ? qp_.solve(rows, g_.data(), lb_.data(), ub_.data(), Arows_.data(), lbA_.data(), ubA_.data(), dz,
                               warm)
                   : qp_.solve(0, g_.data(), lb_.data(), ub_.data(), nullptr, nullptr, nullptr, dz, warm);
}

void CondensedOcpQp::relocate(std::ptrdiff_t delta) noexcept {
  qp_.relocate(delta);
  for (Span<Mat66>* s : {&Phi_, &Lam_}) s->relocate(delta);
  for (Span<Mat64>* s : {&Gam_, &Y_}) s->relocate(delta);
  for (Span<Real>* s : {&H_, &g0_, &M_, &g_, &lb_, &ub_, &Arows_, &lbA_, &ubA_}) s->relocate(delta);
}

}  // namespace tsr_rt
