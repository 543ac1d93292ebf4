#include "tsr_rt/qp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace tsr_rt {

namespace {
constexpr Real kInf = std::numeric_limits<Real>::infinity();

inline void givens(Real a, Real b, Real& c, Real& s, Real& h) noexcept {
  h = std::hypot(a, b);
  if (h == 0.0) {
    c = 1.0;
    s = 0.0;
  } else {
    c = a / h;
    s = b / h;
  }
}

inline bool finite_or_null(const Real* v, int k, bool allow_inf) noexcept {
  if (v == nullptr) return true;
  for (int i = 0; i < k; ++i) {
    if (std::isnan(v[i])) return false;
    if (!allow_inf && std::isinf(v[i])) return false;
  }
  return true;
}
}  // namespace

void DenseQp::shift_warm_start(int var_shift, int row_shift) noexcept {
  const int n = n_, m = m_;
  int q = 0;
  const int q_old = warm_q_;
  // Keep the shifted entries, then repeat those of the last block (the shifted plan repeats
  // its last stage). Entries are only hints: pick_violated adds one only if it is violated.
  for (int pass = 0; pass < 2; ++pass) {
    for (int k = 0; k < q_old && q < n_max_; ++k) {
      const int c = warm_c_[k];
      const bool is_var = c < n;
      const int shift = is_var ? var_shift : row_shift;
      const int idx = is_var ? c : c - n;
      const int size = is_var ? n : m;
      int moved;
      if (pass == 0) {
        moved = idx - shift;
        if (moved < 0) continue;
      } else {
        if (shift <= 0 || idx < size - shift) continue;
        moved = idx;
      }
      tmp_c_[q] = is_var ? moved : n + moved;
      tmp_side_[q] = warm_side_[k];
      ++q;
    }
  }
  for (int k = 0; k < q; ++k) {
    warm_c_[k] = tmp_c_[k];
    warm_side_[k] = tmp_side_[k];
  }
  warm_q_ = q;
}

const char* to_string(QpStatus s) noexcept {
  switch (s) {
    case QpStatus::kOptimal: return "optimal";
    case QpStatus::kIterationLimit: return "iteration limit";
    case QpStatus::kInfeasible: return "infeasible";
    case QpStatus::kNumericalFailure: return "numerical failure";
    case QpStatus::kInvalidInput: return "invalid input";
  }
  return "unknown";
}

DenseQp::DenseQp(int n_max, int m_max, Arena& arena) noexcept
    : n_max_(std::max(n_max, 1)), m_max_(std::max(m_max, 0)) {
  layout(arena);
}

#if TSR_RT_EXCEPTIONS
DenseQp::DenseQp(int n_max, int m_max)
    : n_max_(std::max(n_max, 1)), m_max_(std::max(m_max, 0)), owned_(required_bytes(n_max, m_max)) {
  Arena arena = owned_.arena();
  layout(arena);
}
#endif

std::size_t DenseQp::required_bytes(int n_max, int m_max) noexcept {
  Arena sizing;
  DenseQp probe(n_max, m_max, sizing);
  return sizing.used();
}

void DenseQp::layout(Arena& arena) noexcept {
  const std::size_t start = arena.used();
  const size_t n = static_cast<size_t>(n_max_), nm = n + static_cast<size_t>(m_max_);
  J0_ = Span<Real>::make(arena, n * n, 0.0);
  J_ = Span<Real>::make(arena, n * n, 0.0);
  R_ = Span<Real>::make(arena, n * n, 0.0);
  d_ = Span<Real>::make(arena, n, 0.0);
  zdir_ = Span<Real>::make(arena, n, 0.0);
  r_ = Span<Real>::make(arena, n, 0.0);
  u_ = Span<Real>::make(arena, n, 0.0);
  y_ = Span<Real>::make(arena, nm, 0.0);
  work_ = Span<Real>::make(arena, n, 0.0);
  act_c_ = Span<int>::make(arena, n, 0);
  act_side_ = Span<int>::make(arena, n, 0);
  warm_c_ = Span<int>::make(arena, n, 0);
  warm_side_ = Span<int>::make(arena, n, 0);
  tmp_c_ = Span<int>::make(arena, n, 0);
  tmp_side_ = Span<int>::make(arena, n, 0);
  active_ = Span<char>::make(arena, nm, 0);
  buffer_bytes_ = arena.used() - start;
  // Sizing pass or exhausted arena: no memory, so no capacity (every call is kInvalidInput).
  if (active_.data() == nullptr) n_max_ = m_max_ = 0;
}

QpStatus DenseQp::factorize(int n, const Real* H) noexcept {
  factored_ = false;
  if (n < 1 || n > n_max_ || H == nullptr || !finite_or_null(H, n * n, false)) {
    return QpStatus::kInvalidInput;
  }
  if (n != n_) warm_q_ = 0;
  n_ = n;
  // Cholesky H = L L' into J_ (lower triangle), then J0 = L^-T.
  Real* L = J_.data();
  for (int j = 0; j < n; ++j) {
    for (int i = j; i < n; ++i) {
      Real v = 0.5 * (H[i + j * n] + H[j + i * n]);
      for (int k = 0; k < j; ++k) v -= L[i + k * n] * L[j + k * n];
      if (i == j) {
        if (!(v > 0.0)) return QpStatus::kNumericalFailure;
        L[j + j * n] = std::sqrt(v);
      } else {
        L[i + j * n] = v / L[j + j * n];
      }
    }
  }
  // Solve L' X = I column by column: X = L^-T is upper triangular.
  Real* X = J0_.data();
  std::fill(X, X + n * n, 0.0);
  for (int c = 0; c < n; ++c) {
    for (int i = c; i >= 0; --i) {
      Real v = (i == c) ? 1.0 : 0.0;
      for (int k = i + 1; k <= c; ++k) v -= L[k + i * n] * X[k + c * n];
      X[i + c * n] = v / L[i + i * n];
    }
  }
  factored_ = true;
  return QpStatus::kOptimal;
}

// (J' n_c)_col where n_c = side * a_c.
Real DenseQp::normal_dot_J(int c, int side, int col) const noexcept {
  const int n = n_;
  const Real* Jc = J_.data() + static_cast<size_t>(col) * n;
  Real v;
  if (c < n) {
    v = Jc[c];
  } else {
    const int row = c - n;
    v = 0.0;
    for (int l = 0; l < n; ++l) v += A_[row + l * m_] * Jc[l];
  }
  return side * v;
}

Real DenseQp::bound(int c, int side) const noexcept {
  if (c < n_) return side > 0 ? (lb_ ? lb_[c] : -kInf) : (ub_ ? ub_[c] : kInf);
  return side > 0 ? lbA_[c - n_] : ubA_[c - n_];
}

// side * (a_c' z - bound); >= 0 when the constraint side is satisfied.
Real DenseQp::slack(int c, int side, const Real* z) const noexcept {
  const int n = n_;
  Real az;
  if (c < n) {
    az = z[c];
  } else {
    const int row = c - n;
    az = 0.0;
    for (int l = 0; l < n; ++l) az += A_[row + l * m_] * z[l];
  }
  return side * (az - bound(c, side));
}

bool DenseQp::pick_violated(const Real* z, int& c, int& side, Real& s) const noexcept {
  const int n = n_;
  auto is_active = [&](int ci) { return active_[static_cast<size_t>(ci)] != 0; };
  // Looks at constraint ci (side sd, or both if sd == 0). A side counts as violated when its
  // slack is below -tol_primal * max(1, |bound|, sum_l |a_l z_l|): the rounding error of a'z
  // grows with the size of its terms, not with the bound (a row that is a combination of
  // active ones, with a bound near zero, must not be taken as violated by rounding noise; a
  // dependent row counts as proof of infeasibility). Candidates are ranked by distance,
  // slack / |a|.
  Real best = 0.0;
  bool found = false;
  auto consider = [&](int ci, int sd_only) {
    Real az = 0.0, mag = 0.0, inv_norm = 1.0, lo, hi;
    if (ci < n) {
      az = z[ci];
      mag = std::fabs(az);
      lo = lb_ ? lb_[ci] : -kInf;
      hi = ub_ ? ub_[ci] : kInf;
    } else {
      const int row = ci - n;
      Real a2 = 0.0;
      for (int l = 0; l < n; ++l) {
        const Real a = A_[row + static_cast<size_t>(l) * m_];
        az += a * z[l];
        mag += std::fabs(a * z[l]);
        a2 += a * a;
      }
      inv_norm = a2 > 0.0 ? 1.0 / std::sqrt(a2) : 1.0;
      lo = lbA_[row];
      hi = ubA_[row];
    }
    for (int sd = 1; sd >= -1; sd -= 2) {
      if (sd_only != 0 && sd != sd_only) continue;
      const Real b = sd > 0 ? lo : hi;
      if (std::isinf(b)) continue;  // no bound on this side
      const Real sv = sd > 0 ? az - b : b - az;
      const Real thr = -settings_.tol_primal * std::max({1.0, std::fabs(b), mag});
      if (sv < thr && sv * inv_norm < best) {
        best = sv * inv_norm;
        c = ci;
        side = sd;
        s = sv;
        found = true;
      }
    }
  };
  // Constraints active in the previous solve first: when the active set does not change
  // between MPC steps, each is added in one step.
  for (int k = 0; k < warm_q_; ++k) {
    if (!is_active(warm_c_[k])) consider(warm_c_[k], warm_side_[k]);
  }
  if (found) return true;
  const int total = n + m_;
  for (int ci = 0; ci < total; ++ci) {
    if (!is_active(ci)) consider(ci, 0);
  }
  return found;
}

// With z = J w (J'HJ = I): the active rows give R' w[0..q) = b, their bounds; the rest of w
// minimises 1/2 |w|^2 + (J'g)'w. The steps' sum holds the same point only to the rounding of
// every step taken, which in float is far from it when those steps are long (test_float32's
// dense-QP regression: steps of 1e5 to a solution of 1e-4).
void DenseQp::active_set_primal(const Real* g, Real* z) noexcept {
  const int n = n_;
  const Real* J = J_.data();
  const Real* R = R_.data();
  Real* w = work_.data();
  for (int k = 0; k < q_; ++k) {
    const int side = act_side_[k];
    Real v = side * bound(act_c_[k], side);
    for (int i = 0; i < k; ++i) v -= R[i + static_cast<size_t>(k) * n] * w[i];
    w[k] = v / R[k + static_cast<size_t>(k) * n];
  }
  for (int j = q_; j < n; ++j) {
    Real v = 0.0;
    for (int l = 0; l < n; ++l) v += J[l + static_cast<size_t>(j) * n] * g[l];
    w[j] = -v;
  }
  for (int l = 0; l < n; ++l) {
    Real v = 0.0;
    for (int j = 0; j < n; ++j) v += J[l + static_cast<size_t>(j) * n] * w[j];
    z[l] = v;
  }
}

void DenseQp::add_constraint(int c, int side, Real mult) noexcept {
  const int n = n_;
  // d = J' n_c is in d_ already. Rotate d[q+1..n-1] into d[q], applying the rotations to J.
  Real* J = J_.data();
  for (int j = n - 1; j > q_; --j) {
    Real cs, sn, h;
    givens(d_[j - 1], d_[j], cs, sn, h);
    if (sn == 0.0) continue;
    d_[j - 1] = h;
    d_[j] = 0.0;
    Real* Ja = J + static_cast<size_t>(j - 1) * n;
    Real* Jb = J + static_cast<size_t>(j) * n;
    for (int l = 0; l < n; ++l) {
      const Real a = Ja[l], b = Jb[l];
      Ja[l] = cs * a + sn * b;
      Jb[l] = -sn * a + cs * b;
    }
  }
  Real* Rq = R_.data() + static_cast<size_t>(q_) * n;
  for (int i = 0; i <= q_; ++i) Rq[i] = d_[i];
  act_c_[q_] = c;
  act_side_[q_] = side;
  active_[static_cast<size_t>(c)] = 1;
  u_[q_] = mult;
  ++q_;
}

void DenseQp::drop_constraint(int k) noexcept {
  const int n = n_;
  Real* R = R_.data();
  Real* J = J_.data();
  active_[static_cast<size_t>(act_c_[k])] = 0;
  for (int j = k; j < q_ - 1; ++j) {
    act_c_[j] = act_c_[j + 1];
    act_side_[j] = act_side_[j + 1];
    u_[j] = u_[j + 1];
    for (int i = 0; i <= j + 1; ++i) R[i + j * n] = R[i + (j + 1) * n];
  }
  --q_;
  // R is now upper Hessenberg from column k: restore triangular form with row rotations,
  // applied to the matching columns of J.
  for (int j = k; j < q_; ++j) {
    Real cs, sn, h;
    givens(R[j + j * n], R[(j + 1) + j * n], cs, sn, h);
    R[j + j * n] = h;
    R[(j + 1) + j * n] = 0.0;
    if (sn == 0.0) continue;
    for (int l = j + 1; l < q_; ++l) {
      const Real a = R[j + l * n], b = R[(j + 1) + l * n];
      R[j + l * n] = cs * a + sn * b;
      R[(j + 1) + l * n] = -sn * a + cs * b;
    }
    Real* Ja = J + static_cast<size_t>(j) * n;
    Real* Jb = J + static_cast<size_t>(j + 1) * n;
    for (int l = 0; l < n; ++l) {
      const Real a = Ja[l], b = Jb[l];
      Ja[l] = cs * a + sn * b;
      Jb[l] = -sn * a + cs * b;
    }
  }
}

QpStatus DenseQp::solve(int n, int m, const Real* H, const Real* g, const Real* lb,
                        const Real* ub, const Real* A, const Real* lbA, const Real* ubA,
                        Real* z, bool warm_start) noexcept {
  const QpStatus f = factorize(n, H);
  if (f != QpStatus::kOptimal) return f;
  return solve(m, g, lb, ub, A, lbA, ubA, z, warm_start);
}

QpStatus DenseQp::solve(int m, const Real* g, const Real* lb, const Real* ub,
                        const Real* A, const Real* lbA, const Real* ubA, Real* z,
                        bool warm_start) noexcept {
  iter_ = 0;
  const int n = n_;
  if (!factored_ || m < 0 || m > m_max_ || g == nullptr || z == nullptr ||
      (m > 0 && (A == nullptr || lbA == nullptr || ubA == nullptr))) {
    return QpStatus::kInvalidInput;
  }
  if (!finite_or_null(g, n, false) || !finite_or_null(lb, n, true) || !finite_or_null(ub, n, true) ||
      !finite_or_null(A, n * m, false) || !finite_or_null(lbA, m, true) ||
      !finite_or_null(ubA, m, true)) {
    return QpStatus::kInvalidInput;
  }
  if (m != m_) warm_q_ = 0;
  m_ = m;
  lb_ = lb;
  ub_ = ub;
  A_ = A;
  lbA_ = lbA;
  ubA_ = ubA;
  std::fill(active_.begin(), active_.begin() + n + m, static_cast<char>(0));
  std::fill(y_.begin(), y_.begin() + n + m, 0.0);
  q_ = 0;
  for (int i = 0; i < n; ++i) {
    if (lb && ub && lb[i] > ub[i]) { warm_q_ = 0; return QpStatus::kInfeasible; }
    if ((lb && lb[i] == kInf) || (ub && ub[i] == -kInf)) { warm_q_ = 0; return QpStatus::kInfeasible; }
  }
  for (int i = 0; i < m; ++i) {
    if (lbA[i] > ubA[i] || lbA[i] == kInf || ubA[i] == -kInf) { warm_q_ = 0; return QpStatus::kInfeasible; }
  }
  if (!warm_start) warm_q_ = 0;

  // Unconstrained minimiser z = -J0 J0' g.
  std::copy(J0_.begin(), J0_.begin() + static_cast<size_t>(n) * n, J_.begin());
  const Real* J = J_.data();
  for (int k = 0; k < n; ++k) {
    Real v = 0.0;
    for (int l = 0; l <= k; ++l) v += J[l + k * n] * g[l];
    work_[k] = v;
  }
  for (int l = 0; l < n; ++l) {
    Real v = 0.0;
    for (int k = l; k < n; ++k) v += J[l + k * n] * work_[k];
    z[l] = -v;
  }

  const int max_degenerate =
      settings_.max_degenerate > 0 ? settings_.max_degenerate : 2 * (n + m) + 10;
  int degenerate = 0;
  QpStatus status = QpStatus::kOptimal;
  int c = -1, side = 1;
  Real sp = 0.0;
  bool refreshed = false;  // z recomputed from the active set since the last constraint was added
  while (pick_violated(z, c, side, sp)) {
    Real up = 0.0;  // multiplier of the constraint being added
    for (;;) {
      if (++iter_ > settings_.max_iter) {
        status = QpStatus::kIterationLimit;
        goto done;
      }
      // d = J' n_c; primal direction in the null space of the active set; dual direction.
      Real dnorm2 = 0.0;
      for (int k = 0; k < n; ++k) {
        d_[k] = normal_dot_J(c, side, k);
        dnorm2 += d_[k] * d_[k];
      }
      Real null2 = 0.0;
      for (int k = q_; k < n; ++k) null2 += d_[k] * d_[k];
      for (int l = 0; l < n; ++l) {
        Real v = 0.0;
        for (int k = q_; k < n; ++k) v += J_[l + static_cast<size_t>(k) * n] * d_[k];
        zdir_[l] = v;
      }
      for (int i = q_ - 1; i >= 0; --i) {
        Real v = d_[i];
        for (int k = i + 1; k < q_; ++k) v -= R_[i + static_cast<size_t>(k) * n] * r_[k];
        r_[i] = v / R_[i + static_cast<size_t>(i) * n];
      }
      // Dual (partial) step: the first active multiplier to reach zero.
      Real rmax = 0.0;
      for (int k = 0; k < q_; ++k) rmax = std::max(rmax, std::fabs(r_[k]));
      Real t1 = kInf;
      int kdrop = -1;
      for (int k = 0; k < q_; ++k) {
        if (r_[k] > Precision::kQpRatioTol * std::max(1.0, rmax)) {
          // u_k can be a rounding error below zero; a negative step would undo progress.
          const Real t = std::max(u_[k], 0.0) / r_[k];
          if (t < t1) {
            t1 = t;
            kdrop = k;
          }
        }
      }
      // Primal (full) step: the length that makes the new constraint active.
      const bool dependent = null2 <= settings_.tol_dependent * settings_.tol_dependent * dnorm2;
      Real t2 = kInf;
      // n_c' zdir = |d[q:]|^2. After a partial step that tied with the full one, sp can be
      // zero or a rounding error above it: the constraint is then added with a zero step.
      if (!dependent) t2 = std::max(-sp, 0.0) / null2;
      if (t1 == kInf && t2 == kInf) {
        // Dependent and no multiplier can absorb the step: the dual is unbounded, which
        // proves infeasibility while the constraint is violated. (sp >= 0 here would need a
        // partial step to have made it dependent, which only rounding could do.) Unless the
        // violation is the steps' rounding: before any step towards this constraint, z is
        // computed afresh from the active set once, and the constraints picked again.
        if (up == 0.0 && !refreshed) {
          refreshed = true;
          active_set_primal(g, z);
          break;
        }
        status = sp < 0.0 ? QpStatus::kInfeasible : QpStatus::kNumericalFailure;
        goto done;
      }
      const Real t = std::min(t1, t2);
      if (t == 0.0) {
        if (++degenerate > max_degenerate) {
          status = QpStatus::kNumericalFailure;
          goto done;
        }
      } else {
        degenerate = 0;
      }
      if (t2 < kInf) {
        for (int l = 0; l < n; ++l) z[l] += t * zdir_[l];
      }
      for (int k = 0; k < q_; ++k) u_[k] -= t * r_[k];
      up += t;
      if (t2 <= t1) {
        add_constraint(c, side, up);
        refreshed = false;
        break;
      }
      // Partial step: drop the blocking constraint and retry the same one. It must not be
      // abandoned here even if it now looks satisfied (t1 ~ t2): it carries the multiplier up,
      // and leaving it out would break stationarity. A partial step from an independent
      // state cannot make it dependent, so the next pass adds it (t2 = 0 at worst).
      drop_constraint(kdrop);
      sp = slack(c, side, z);
    }
  }
done:
  for (int k = 0; k < q_; ++k) y_[act_c_[k]] = act_side_[k] * u_[k];
  // Remember the active set for the next warm start (only an optimal one is worth reusing).
  if (status == QpStatus::kOptimal) {
    warm_q_ = q_;
    for (int k = 0; k < q_; ++k) {
      warm_c_[k] = act_c_[k];
      warm_side_[k] = act_side_[k];
    }
  } else {
    warm_q_ = 0;
  }
  return status;
}

}  // namespace tsr_rt

namespace tsr_rt {

void DenseQp::relocate(std::ptrdiff_t delta) noexcept {
  // The borrowed problem data point into the owner's buffers, in the same block.
  auto move = [delta](const Real*& p) {
    if (p != nullptr) p = reinterpret_cast<const Real*>(reinterpret_cast<const unsigned char*>(p) + delta);
  };
  move(lb_);
  move(ub_);
  move(A_);
  move(lbA_);
  move(ubA_);
  for (Span<Real>* s : {&J0_, &J_, &R_, &d_, &zdir_, &r_, &u_, &y_, &work_}) s->relocate(delta);
  for (Span<int>* s : {&act_c_, &act_side_, &warm_c_, &warm_side_, &tmp_c_, &tmp_side_}) s->relocate(delta);
  active_.relocate(delta);
}

}  // namespace tsr_rt
