// The OCP's QP kept stagewise and solved by the Riccati interior point (StagewiseQp): the QP
// path for long horizons (ocp_qp.hpp has the interface both paths share).
//
// The QP is posed in deviations from the plan: x_0 = dx_0 (set by each solve), p_0 = 0 (u_prev
// is exact), no defects (the plan's trajectory is the model's); the stage data are the state
// gradients W_k xbar_k and the terms of ocp_qp.hpp's stage_terms. Buffers grow as N and are
// laid out only when this path is chosen.
#pragma once

#include <cstddef>

#include "tsr_rt/arena.hpp"
#include "tsr_rt/ocp_qp.hpp"
#include "tsr_rt/span.hpp"
#include "tsr_rt/stagewise_qp.hpp"
#include "tsr_rt/types.hpp"

namespace tsr_rt {

class StagewiseOcpQp {
 public:
  // The interface of ocp_qp.hpp.
  void layout(int N, int rows, Arena& arena) noexcept;
  void set_max_iter(int qp_max_iter) noexcept;
  void build(const OcpView& ocp) noexcept;
  void shift_warm_start(const OcpView&, bool) noexcept {}  // the warm start is the shifted plan itself
  QpStatus solve(const OcpView& ocp, const Vec6& dx0, bool warm, Real* dz) noexcept;
  int iterations() const noexcept { return qp_.iterations(); }
  void clear_warm_start() noexcept {}  // nothing is kept between solves but the plan
  void relocate(std::ptrdiff_t delta) noexcept;

  // The QP of the last solve (its data point into the controller's buffers), valid until the
  // next build; its solution is the correction the controller used. For replaying a step's QP
  // (tsr_rt._core.Controller.stagewise_qp) and checks.
  const StagewiseQpData& data() const noexcept { return d_; }

 private:
  StagewiseQp qp_;
  StagewiseQpData d_;
  Span<Real> lbA_, ubA_;     // rows: the rate rows' bounds
  Span<Vec6> q_;               // N+1 state gradients W_k xbar_k (q_0 = 0: x_0 is fixed)
  Span<Vec4> r_, lb_, ub_;     // N control gradients and box bounds
};

}  // namespace tsr_rt
