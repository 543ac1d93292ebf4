// The QP of one SQP-RTI iteration, and the interface of the two forms that solve it.
//
// The controller holds the OCP linearised along its plan (OcpView) and asks its QP path for the
// correction dz = du (4N, stacked u(0..N-1)) of the plan at a deviation dx0 of the state from
// the plan's x(0): Eq. 9's second-order model in deviations, with the box and the TM rate rows.
// Two paths (Params::qp_path), each laying out its own solver and buffers:
//   CondensedOcpQp (condensed_ocp_qp.hpp): condensed onto the controls (single shooting) and
//     solved by the dense dual active set DenseQp; O(N^3), the cheapest at short horizons;
//   StagewiseOcpQp (stagewise_ocp_qp.hpp): kept stagewise and solved by the Riccati interior
//     point StagewiseQp; O(N).
// Both have the same member functions, so the controller calls them through one generic lambda
// (Controller::with_qp), the one place that picks the path; no virtual call, so a snapshot is
// the object's bytes. The interface, in the order the controller uses it:
//   layout(N, rows, arena)      the solver and buffers for horizon N and `rows` TM rate rows (0
//                               or N), in arena (a sizing arena only counts); once
//   set_max_iter(qp_max_iter)   the path's iteration cap from Params::qp_max_iter
//   build(ocp)                  the QP at the linearisation ocp (prepare(), and after a
//                               relinearisation): the condensing or the stage data
//   shift_warm_start(ocp, warm) the plan moved one stage since the last solve
//   solve(ocp, dx0, warm, dz)   dz (out, 4N) the correction at dx0; the QP's status. dz is
//                               written when optimal or at the iteration limit
//   iterations()                of the last solve (the stagewise path: its factorisations)
//   clear_warm_start()          the plan starts afresh (reset, a dropped plan)
//   relocate(delta)             every pointer into the buffers moved by delta bytes (restore)
// None allocates or throws.
#pragma once

#include "tsr_rt/types.hpp"

namespace tsr_rt {

// The linearised OCP as the controller holds it, borrowed for one call (every pointer is into
// the controller's buffers; a view is made afresh for each call, so a restore moves nothing).
struct OcpView {
  int N = 0;
  int rows = 0;               // TM rate rows: N when dl_rate_max is finite, else 0
  const Vec6* xbar = nullptr;  // N+1: the plan's states (deviations from the equilibrium)
  const Vec4* ubar = nullptr;  // N: the plan's controls
  const Mat66* A = nullptr;    // N: d x(k+1) / d x(k) along the plan
  const Mat64* B = nullptr;    // N: d x(k+1) / d u(k)
  const Mat66* Q = nullptr;    // the stage weight in use, on x(1..N-1)
  const Mat66* QN = nullptr;   // everything weighting x(N)
  const Mat44* R = nullptr;    // the increment weight, on u(k) - u(k-1)
  const Mat44* S = nullptr;    // the control weight, on u(k)
  Vec4 u_prev = Vec4::Zero();  // the control applied last (u(-1)); exact, in the bounds
  Vec4 u_min = Vec4::Zero(), u_max = Vec4::Zero();  // the bounds in use
  Real rate_step = 0.0;      // dl_rate_max dT [m]: the TM's reach in one sample
  bool planned = false;        // the plan comes from a previous solve (a warm start exists)
};

// Stage k's terms of the QP in deviations from the plan, the same numbers on both paths: the
// gradient r of the increment and control weights at the plan, the box [lo, hi] of the
// correction, and the bounds of its rate row (when ocp.rows > 0).
struct StageTerms {
  Vec4 r, lo, hi;
  Real rate_lo = 0.0, rate_hi = 0.0;
};
StageTerms stage_terms(const OcpView& ocp, int k) noexcept;

}  // namespace tsr_rt
