// A dense, strictly convex QP solver: the dual active-set method of Goldfarb and Idnani.
//
// Problem form:
//     minimise    1/2 z' H z + g' z
//     subject to  lb  <= z   <= ub     (n simple bounds)
//                 lbA <= A z <= ubA    (m general rows)
// H must be symmetric positive definite. Infinite bounds (+-inf) mean "no bound".
// lb == ub (or lbA == ubA) is an equality.
//
// Why a dual method: it starts from the unconstrained minimiser, so the QP of an MPC step
// needs no feasible starting point, and each added constraint raises the dual objective,
// so an early stop still leaves a useful (bounded) iterate. The factor of H can be computed
// once per Hessian (factorize) and reused across solves with new g and bounds (the RTI
// feedback phase changes only those).
//
// All memory is laid out by the constructor, in a heap block it owns or in a caller's Arena;
// factorize() and solve() never allocate and never throw.
#pragma once

#include <cstddef>

#include "tsr_rt/arena.hpp"
#include "tsr_rt/heap_block.hpp"
#include "tsr_rt/real.hpp"
#include "tsr_rt/span.hpp"

namespace tsr_rt {

enum class QpStatus : int {
  kOptimal = 0,           // KKT conditions hold to the tolerances below
  kIterationLimit = 1,    // max_iter active-set changes reached; z is not optimal (may be infeasible)
  kInfeasible = 2,        // the constraints admit no point (proved by the dual being unbounded)
  kNumericalFailure = 3,  // H not positive definite, or a degenerate/cycling active set
  kInvalidInput = 4,      // sizes out of capacity, non-finite data, or factorize() not called
};

const char* to_string(QpStatus s) noexcept;

struct QpSettings {
  int max_iter = 1000;        // cap on active-set changes (adds + drops) per solve
  Real tol_primal = Precision::kQpPrimalTol;  // a constraint counts as violated below
                              // -tol_primal * max(1, |bound|, sum_l |a_l z_l|)
  Real tol_dependent = Precision::kQpDependentTol;  // relative size under which a new constraint is linearly dependent
  int max_degenerate = 0;     // zero-length steps in a row before declaring cycling; 0 = 2*(n+m)+10
};

class DenseQp {
 public:
  // No capacity: usable only as the target of a move (solve() then reports kInvalidInput).
  DenseQp() noexcept : n_max_(0), m_max_(0) {}
#if TSR_RT_EXCEPTIONS
  // Capacity: at most n_max variables and m_max general rows, in one heap block it owns
  // (throws std::bad_alloc). Hosted builds only.
  DenseQp(int n_max, int m_max);
#endif
  // The same capacity laid out in `arena` (which must outlive the solver); allocates nothing.
  // In a sizing Arena it only counts the bytes (the solver is then not usable).
  DenseQp(int n_max, int m_max, Arena& arena) noexcept;
  // Bytes DenseQp(n_max, m_max, arena) takes from an arena whose use so far is a multiple of
  // Arena::kAlignment (padding included).
  static std::size_t required_bytes(int n_max, int m_max) noexcept;

  int n_max() const noexcept { return n_max_; }
  int m_max() const noexcept { return m_max_; }
  QpSettings& settings() noexcept { return settings_; }

  // Factor H (n x n, column-major, leading dimension n; both triangles read as symmetric).
  // Returns kOptimal on success, kNumericalFailure if H is not positive definite,
  // kInvalidInput if n is out of range or H is not finite.
  QpStatus factorize(int n, const Real* H) noexcept;

  // Solve with the factor of the last factorize().
  //   m:            number of general rows (0..m_max); A, lbA, ubA may be null when m == 0
  //   g:            in, gradient (n)
  //   lb, ub:       in, simple bounds (n), may be null for "none"
  //   A:            in, m x n, column-major, leading dimension m
  //   lbA, ubA:     in, row bounds (m)
  //   z:            out, the solution (n); on a non-optimal status, the last iterate
  //   warm_start:   in, if true, the active set of the previous solve is tried first
  QpStatus solve(int m, const Real* g, const Real* lb, const Real* ub, const Real* A,
                 const Real* lbA, const Real* ubA, Real* z, bool warm_start) noexcept;

  // Receding horizon: re-index the stored active set (the warm start) after the variables
  // moved var_shift places and the rows row_shift places toward the front; entries moved
  // out are dropped and those of the last block are repeated.
  void shift_warm_start(int var_shift, int row_shift) noexcept;
  // Forget the stored active set: the next warm-started solve behaves like a cold one.
  void clear_warm_start() noexcept { warm_q_ = 0; }
  // Every pointer into the arena moved by delta bytes: this solver as a byte copy of one laid
  // out in another block (Controller::restore). Allocates nothing.
  void relocate(std::ptrdiff_t delta) noexcept;

  // factorize() then solve().
  QpStatus solve(int n, int m, const Real* H, const Real* g, const Real* lb,
                 const Real* ub, const Real* A, const Real* lbA, const Real* ubA,
                 Real* z, bool warm_start) noexcept;

  // After solve(): active-set changes used, and the multipliers y (n + m entries) with
  // H z + g = sum_i y_i a_i; y_i > 0 at a lower bound, y_i < 0 at an upper bound, 0 if inactive.
  int iterations() const noexcept { return iter_; }
  int active_count() const noexcept { return q_; }
  // Bytes of the buffers laid out by the constructor, alignment padding included (not
  // counting the object itself).
  std::size_t buffer_bytes() const noexcept { return buffer_bytes_; }
  const Real* multipliers() const noexcept { return y_.data(); }

 private:
  Real normal_dot_J(int c, int side, int col) const noexcept;
  Real slack(int c, int side, const Real* z) const noexcept;
  // The bound of constraint c on its side (> 0 lower, < 0 upper; +-inf where it has none).
  Real bound(int c, int side) const noexcept;
  void add_constraint(int c, int side, Real mult) noexcept;
  // z (out, n): the minimiser of the QP with the active constraints as equalities, from the
  // factors (J, R) and g (in, n), not from the sum of the steps that led there.
  void active_set_primal(const Real* g, Real* z) noexcept;
  void drop_constraint(int k) noexcept;
  bool pick_violated(const Real* z, int& c, int& side, Real& s) const noexcept;
  void layout(Arena& arena) noexcept;

  int n_max_, m_max_;
#if TSR_RT_EXCEPTIONS
  HeapBlock owned_;  // empty unless this solver owns its memory
#endif
  std::size_t buffer_bytes_ = 0;
  QpSettings settings_;
  int n_ = 0, m_ = 0, q_ = 0, iter_ = 0;
  bool factored_ = false;
  // Problem data of the current solve (borrowed, not owned).
  const Real *lb_ = nullptr, *ub_ = nullptr, *A_ = nullptr, *lbA_ = nullptr, *ubA_ = nullptr;
  Span<Real> J0_;   // L^-T from factorize (n x n, upper triangular)
  Span<Real> J_;    // L^-T Q, updated by the active-set changes
  Span<Real> R_;    // upper triangular factor of the active normals
  Span<Real> d_, zdir_, r_, u_, y_, work_;
  Span<int> act_c_, act_side_;        // active constraints (index, +1 lower / -1 upper)
  Span<int> warm_c_, warm_side_;      // active set of the previous solve
  Span<int> tmp_c_, tmp_side_;
  Span<char> active_;                 // per constraint: in the active set now
  int warm_q_ = 0;
};

}  // namespace tsr_rt
