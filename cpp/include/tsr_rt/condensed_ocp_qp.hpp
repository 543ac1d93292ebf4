// The OCP's QP condensed onto the controls and solved by the dense dual active set (DenseQp):
// the QP path for short horizons (ocp_qp.hpp has the interface both paths share).
//
// Condensing (single shooting): dx_k = Phi_k dx_0 + sum_j Gam_kj du_j, so the QP in du alone is
// 1/2 du' H du + (g0 + M dx_0)' du, half of Eq. 9's second-order model (the same minimiser),
// with the box on du and the TM rate rows as general rows. H is factorised once per build; a
// solve only forms g = g0 + M dx_0. Buffers grow as N^2 (H, M, the rate rows) and are laid out
// only when this path is chosen.
#pragma once

#include <cstddef>

#include "tsr_rt/arena.hpp"
#include "tsr_rt/ocp_qp.hpp"
#include "tsr_rt/qp.hpp"
#include "tsr_rt/span.hpp"
#include "tsr_rt/types.hpp"

namespace tsr_rt {

class CondensedOcpQp {
 public:
  // The interface of ocp_qp.hpp.
  void layout(int N, int rows, Arena& arena) noexcept;
  void set_max_iter(int qp_max_iter) noexcept { qp_.settings().max_iter = qp_max_iter; }
  void build(const OcpView& ocp) noexcept;
  void shift_warm_start(const OcpView& ocp, bool warm) noexcept;
  QpStatus solve(const OcpView& ocp, const Vec6& dx0, bool warm, Real* dz) noexcept;
  int iterations() const noexcept { return qp_.iterations(); }
  void clear_warm_start() noexcept { qp_.clear_warm_start(); }
  void relocate(std::ptrdiff_t delta) noexcept;

  // The QP of the last solve, valid until the next build: minimise 1/2 z'Hz + g'z s.t.
  // lb <= z <= ub (and the rate rows), H column-major 4N x 4N. Null unless laid out. For
  // benchmarks and checks (tsr_rt._core.Controller.last_qp).
  const Real* hessian() const noexcept { return H_.data(); }
  const Real* gradient() const noexcept { return g_.data(); }
  const Real* lower() const noexcept { return lb_.data(); }
  const Real* upper() const noexcept { return ub_.data(); }

 private:
  DenseQp qp_;
  Span<Mat66> Phi_, Lam_;  // N+1: state transitions and the adjoints of their dx_0 sensitivity
  Span<Mat64> Gam_, Y_;    // N+1 (one column block of H at a time)
  Span<Real> H_, g0_, M_, g_, lb_, ub_;  // 4N x 4N, 4N, 4N x 6, 4N, 4N, 4N
  Span<Real> Arows_, lbA_, ubA_;          // rows x 4N (column-major), rows, rows
};

}  // namespace tsr_rt
