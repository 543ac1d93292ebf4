#include "tsr_rt/stagewise_ocp_qp.hpp"

#include <algorithm>
#include <type_traits>

namespace tsr_rt {

void StagewiseOcpQp::layout(int N, int rows, Arena& arena) noexcept {
  const std::size_t Ns = static_cast<std::size_t>(N), r = static_cast<std::size_t>(rows);
  qp_ = StagewiseQp(N, arena);
  lbA_ = Span<Real>::make(arena, r, 0.0);
  ubA_ = Span<Real>::make(arena, r, 0.0);
  q_ = Span<Vec6>::make(arena, Ns + 1, Vec6::Zero());
  r_ = Span<Vec4>::make(arena, Ns, Vec4::Zero());
  lb_ = Span<Vec4>::make(arena, Ns, Vec4::Zero());
  ub_ = Span<Vec4>::make(arena, Ns, Vec4::Zero());
  d_.N = N;
  d_.q = q_.data();
  d_.r = r_.data();
  d_.lb = lb_.data();
  d_.ub = ub_.data();
  d_.lo = rows > 0 ? lbA_.data() : nullptr;
  d_.hi = rows > 0 ? ubA_.data() : nullptr;
}

void StagewiseOcpQp::set_max_iter(int qp_max_iter) noexcept {
  // The interior point converges in tens of iterations or not at all: a cap of its own.
  qp_.settings().max_iter = std::min(qp_max_iter, kStagewiseMaxIter);
}

void StagewiseOcpQp::build(const OcpView& ocp) noexcept {
  const int N = ocp.N;
  // The dynamics and the weights as they are now: set tracking and the adaptive estimate move
  // them only before a build (prepare(), or a feedback that linearises afresh), never between
  // a build and its solves, so a solve copies nothing but x_0.
  d_.A = ocp.A;
  d_.B = ocp.B;
  d_.Q = *ocp.Q;
  d_.QN = *ocp.QN;
  d_.R = *ocp.R;
  d_.S = *ocp.S;
  q_[0].setZero();  // x_0 is fixed
  for (int k = 1; k < N; ++k) q_[k].noalias() = *ocp.Q * ocp.xbar[k];
  q_[N].noalias() = *ocp.QN * ocp.xbar[N];
  for (int k = 0; k < N; ++k) {
    const StageTerms t = stage_terms(ocp, k);
    r_[k] = t.r;
    lb_[k] = t.lo;
    ub_[k] = t.hi;
    if (ocp.rows > 0) {
      lbA_[static_cast<std::size_t>(k)] = t.rate_lo;
      ubA_[static_cast<std::size_t>(k)] = t.rate_hi;
    }
  }
}

QpStatus StagewiseOcpQp::solve(const OcpView& ocp, const Vec6& dx0, bool warm, Real* dz) noexcept {
  d_.x0 = dx0;
  d_.warm = warm && ocp.planned;  // a plan to take the active set from
  const QpStatus qs = qp_.solve(d_);
  if (qs == QpStatus::kOptimal || qs == QpStatus::kIterationLimit)
    for (int k = 0; k < ocp.N; ++k) Eigen::Map<Vec4>(dz + kNu * k) = qp_.u(k);
  return qs;
}

void StagewiseOcpQp::relocate(std::ptrdiff_t delta) noexcept {
  qp_.relocate(delta);
  lbA_.relocate(delta);
  ubA_.relocate(delta);
  q_.relocate(delta);
  for (Span<Vec4>* s : {&r_, &lb_, &ub_}) s->relocate(delta);
  // The description points into those buffers, and at the controller's A and B (set by each
  // build), so that a restored instance solves its prepared QP.
  auto move = [delta](auto*& p) {
    using T = std::remove_pointer_t<std::remove_reference_t<decltype(p)>>;
    if (p != nullptr) p = reinterpret_cast<T*>(reinterpret_cast<const unsigned char*>(p) + delta);
  };
  move(d_.A);
  move(d_.B);
  move(d_.c);
  move(d_.q);
  move(d_.r);
  move(d_.lb);
  move(d_.ub);
  move(d_.lo);
  move(d_.hi);
}

}  // namespace tsr_rt
