#include "tsr_rt/stagewise_qp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "tsr_rt/small_dense.hpp"

namespace tsr_rt {

namespace {
constexpr int kC = StagewiseQp::kCons;
constexpr double kPolishWeight = 1e12;  // a polish penalty over the gradient scale (polish())
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kRateLo = 8, kRateHi = 9;

// Cholesky of a 4x4 symmetric matrix (lower triangle written into L, the upper zero). False
// unless positive definite.
bool cholesky4(const Mat44& H, Mat44& L) noexcept {
  L = H;
  if (!cholesky_in_place(L)) return false;
  L.triangularView<Eigen::StrictlyUpper>().setZero();
  return true;
}

// Solve L y = b in place (forward substitution); works on every column of b.
template <class M>
void lower_solve(const Mat44& L, M& b) noexcept {
  for (int c = 0; c < b.cols(); ++c)
    for (int i = 0; i < kNu; ++i) {
      double v = b(i, c);
      for (int k = 0; k < i; ++k) v -= L(i, k) * b(k, c);
      b(i, c) = v / L(i, i);
    }
}
// Solve L' y = b in place (back substitution), one vector.
void upper_solve_t(const Mat44& L, Vec4& b) noexcept {
  for (int i = kNu - 1; i >= 0; --i) {
    double v = b(i);
    for (int k = i + 1; k < kNu; ++k) v -= L(k, i) * b(k);
    b(i) = v / L(i, i);
  }
}

template <class V>
bool finite_vec(const V* v, int n) noexcept {
  if (v == nullptr) return true;
  for (int i = 0; i < n; ++i)
    if (!v[i].allFinite()) return false;
  return true;
}
template <class V>
bool no_nan(const V* v, int n) noexcept {
  if (v == nullptr) return true;
  for (int i = 0; i < n; ++i)
    if (v[i].hasNaN()) return false;
  return true;
}
}  // namespace

#if TSR_RT_EXCEPTIONS
StagewiseQp::StagewiseQp(int N_max) : N_max_(std::max(N_max, 1)), owned_(required_bytes(N_max)) {
  Arena arena = owned_.arena();
  layout(arena);
}
#endif

StagewiseQp::StagewiseQp(int N_max, Arena& arena) noexcept : N_max_(std::max(N_max, 1)) { layout(arena); }

std::size_t StagewiseQp::required_bytes(int N_max) noexcept {
  Arena sizing;
  StagewiseQp probe(N_max, sizing);
  return sizing.used();
}

void StagewiseQp::layout(Arena& arena) noexcept {
  const std::size_t start = arena.used();
  const size_t N = static_cast<size_t>(N_max_), nc = N * kC;
  u_ = Span<Vec4>::make(arena, N, Vec4::Zero());
  du_ = Span<Vec4>::make(arena, N, Vec4::Zero());
  x_ = Span<Vec6>::make(arena, N + 1, Vec6::Zero());
  dx_ = Span<Vec6>::make(arena, N + 1, Vec6::Zero());
  L_ = Span<Mat44>::make(arena, N, Mat44::Zero());
  Yp_ = Span<Mat44>::make(arena, N, Mat44::Zero());
  Yx_ = Span<Mat46>::make(arena, N, Mat46::Zero());
  E_ = Span<Mat44>::make(arena, N, Mat44::Zero());
  l_ = Span<Vec4>::make(arena, N, Vec4::Zero());
  g_ = Span<double>::make(arena, nc, 0.0);
  s_ = Span<double>::make(arena, nc, 0.0);
  lam_ = Span<double>::make(arena, nc, 0.0);
  ds_ = Span<double>::make(arena, nc, 0.0);
  dlam_ = Span<double>::make(arena, nc, 0.0);
  ds_aff_ = Span<double>::make(arena, nc, 0.0);
  dlam_aff_ = Span<double>::make(arena, nc, 0.0);
  w_ = Span<double>::make(arena, nc, 0.0);
  inv_s_ = Span<double>::make(arena, nc, 0.0);
  rp_ = Span<double>::make(arena, nc, 0.0);
  t_ = Span<double>::make(arena, nc, 0.0);
  gx_ = Span<Vec6>::make(arena, N + 1, Vec6::Zero());
  hu_ = Span<Vec4>::make(arena, N, Vec4::Zero());
  gp_ = Span<Vec4>::make(arena, N, Vec4::Zero());
  ub_best_ = Span<Vec4>::make(arena, N, Vec4::Zero());
  xb_best_ = Span<Vec6>::make(arena, N + 1, Vec6::Zero());
  sb_best_ = Span<double>::make(arena, nc, 0.0);
  lb_best_ = Span<double>::make(arena, nc, 0.0);
  on_ = Span<char>::make(arena, nc, 0);
  fixed_ = Span<char>::make(arena, N * kNu, 0);
  buffer_bytes_ = arena.used() - start;
  if (on_.data() == nullptr) N_max_ = 0;  // sizing pass or exhausted arena: no capacity
}

// Copy the iterate to the best one (save) or back (restore).
void StagewiseQp::keep_best(bool save) noexcept {
  const size_t N = static_cast<size_t>(N_), nc = N * kC;
  for (size_t k = 0; k < N; ++k) save ? (ub_best_[k] = u_[k]) : (u_[k] = ub_best_[k]);
  for (size_t k = 0; k <= N; ++k) save ? (xb_best_[k] = x_[k]) : (x_[k] = xb_best_[k]);
  for (size_t i = 0; i < nc; ++i) {
    if (save) {
      sb_best_[i] = s_[i];
      lb_best_[i] = lam_[i];
    } else {
      s_[i] = sb_best_[i];
      lam_[i] = lb_best_[i];
    }
  }
}

Vec4 StagewiseQp::box_multiplier(int k) const noexcept {
  Vec4 y;
  const size_t b = static_cast<size_t>(k) * kC;
  for (int j = 0; j < kNu; ++j) y(j) = lam_[b + j] - lam_[b + kNu + j];
  return y;
}

double StagewiseQp::rate_multiplier(int k) const noexcept {
  const size_t b = static_cast<size_t>(k) * kC;
  return lam_[b + kRateLo] - lam_[b + kRateHi];
}

// Exact: the box is separable, and the rate rows only chain u_k[0] to u_{k-1}[0].
bool StagewiseQp::feasible(const StagewiseQpData& d) const noexcept {
  auto slop = [](double a, double b) { return 1e-12 * (1.0 + std::fabs(a) + std::fabs(b)); };
  for (int k = 0; k < d.N; ++k)
    for (int j = 0; j < kNu; ++j) {
      const double lo = d.lb ? d.lb[k](j) : -kInf, hi = d.ub ? d.ub[k](j) : kInf;
      if (lo > hi + slop(lo, hi)) return false;
    }
  if (!rows_) return true;
  double a = -kInf, b = kInf;  // the reachable interval of u_{k-1}[0]
  for (int k = 0; k < d.N; ++k) {
    if (d.lo[k] > d.hi[k] + slop(d.lo[k], d.hi[k])) return false;
    const double pa = k == 0 ? d.p0(0) : a, pb = k == 0 ? d.p0(0) : b;
    a = std::max(pa + d.lo[k], d.lb ? d.lb[k](0) : -kInf);
    b = std::min(pb + d.hi[k], d.ub ? d.ub[k](0) : kInf);
    if (a > b + slop(a, b)) return false;
    if (a > b) a = b = 0.5 * (a + b);
  }
  return true;
}

// x_ from x_0 and u_ by the dynamics.
void StagewiseQp::simulate(const StagewiseQpData& d) noexcept {
  x_[0] = d.x0;
  for (int k = 0; k < N_; ++k) {
    x_[k + 1].noalias() = d.A[k] * x_[k];
    x_[k + 1].noalias() += d.B[k] * u_[k];
    if (d.c) x_[k + 1] += d.c[k];
  }
}

// g_j >= 0 is constraint j of stage k, from the current u_ (p_k = u_{k-1}, p_0 given).
void StagewiseQp::constraint_values(const StagewiseQpData& d) noexcept {
  for (int k = 0; k < N_; ++k) {
    double* g = g_.data() + static_cast<size_t>(k) * kC;
    const Vec4& u = u_[k];
    for (int j = 0; j < kNu; ++j) {
      g[j] = d.lb ? u(j) - d.lb[k](j) : 0.0;
      g[kNu + j] = d.ub ? d.ub[k](j) - u(j) : 0.0;
    }
    if (rows_) {
      const double inc = u(0) - (k == 0 ? d.p0(0) : u_[k - 1](0));
      g[kRateLo] = inc - d.lo[k];
      g[kRateHi] = d.hi[k] - inc;
    }
  }
}

// M = R + (rate-row barrier weights) e0 e0' at stage k: what couples u_k to p_k.
Mat44 StagewiseQp::coupling(const StagewiseQpData& d, int k) const noexcept {
  const double* w = w_.data() + static_cast<size_t>(k) * kC;
  Mat44 M = d.R;
  M(0, 0) += w[kRateLo] + w[kRateHi];
  return M;
}

// Backward Riccati recursion of the Newton system, value function in [x_k; p_k]:
//   V = 1/2 [x;p]' [Pxx Ppx'; Ppx Ppp] [x;p]. The barrier weights w_ enter the u-block
// (box) and the (u[0], p[0]) pair (rate rows). Stores per stage L (Cholesky of H_uu),
// Yx = L^-1 H_ux, Yp = L^-1 H_up. x_0 and p_0 are fixed, so stage 0 needs no update of P.
bool StagewiseQp::factor(const StagewiseQpData& d) noexcept {
  Mat66 Pxx = d.QN;
  Mat46 Ppx = Mat46::Zero();
  Mat44 Ppp = Mat44::Zero();
  for (int k = N_ - 1; k >= 0; --k) {
    const Mat66& A = d.A[k];
    const Mat64& B = d.B[k];
    const double* w = w_.data() + static_cast<size_t>(k) * kC;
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
    if (!cholesky4(H, L)) return false;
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
  }
  return true;
}

// Newton direction for the current iterate: the Riccati factor of factor(), a backward pass
// for the gradient and a forward pass. sigma_mu: the centring target; corrector: add Mehrotra's
// second-order term ds_aff .* dlam_aff. Writes du_, dx_, ds_, dlam_.
void StagewiseQp::solve_direction(const StagewiseQpData& d, double sigma_mu, bool corrector) noexcept {
  // t_i: what constraint i adds to the gradient along its normal (0 for an absent one:
  // its w, rp and inv_s are 0).
  const size_t nc = static_cast<size_t>(N_) * kC;
  for (size_t i = 0; i < nc; ++i) {
    const double corr = corrector ? ds_aff_[i] * dlam_aff_[i] : 0.0;
    t_[i] = w_[i] * rp_[i] + (corr - sigma_mu) * inv_s_[i];
  }
  Vec6 vx = gx_[N_];
  Vec4 vp = Vec4::Zero();
  for (int k = N_ - 1; k >= 0; --k) {
    const double* t = t_.data() + static_cast<size_t>(k) * kC;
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
    const double dinc = du(0) - (k == 0 ? 0.0 : du_[k - 1](0));
    double a_dz[kC];
    for (int j = 0; j < kNu; ++j) {
      a_dz[j] = du(j);
      a_dz[kNu + j] = -du(j);
    }
    a_dz[kRateLo] = dinc;
    a_dz[kRateHi] = -dinc;
    for (int j = 0; j < kC; ++j) {
      const size_t i = b + j;
      ds_[i] = a_dz[j] + rp_[i];
      const double corr = corrector ? ds_aff_[i] * dlam_aff_[i] : 0.0;
      dlam_[i] = on_[i] ? -(s_[i] * lam_[i] - sigma_mu + corr + lam_[i] * ds_[i]) * inv_s_[i] : 0.0;
    }
  }
}

double StagewiseQp::max_step() const noexcept {
  double a = 1.0;
  const size_t nc = static_cast<size_t>(N_) * kC;
  for (size_t i = 0; i < nc; ++i) {
    if (!on_[i]) continue;
    if (ds_[i] < 0.0) a = std::min(a, -s_[i] / ds_[i]);
    if (dlam_[i] < 0.0) a = std::min(a, -lam_[i] / dlam_[i]);
  }
  return a;
}

// Largest |gradient of the Lagrangian| over the controls, by the adjoint of the dynamics;
// relative to 1 + the largest of |gradient of the objective| and |multiplier| (the size of the
// terms that cancel in it, so that rounding does not count as a residual).
StagewiseQp::Stationarity StagewiseQp::stationarity(const StagewiseQpData& d, bool assign) noexcept {
  gx_[N_].noalias() = d.QN * x_[N_];
  if (d.q) gx_[N_] += d.q[N_];
  Vec6 pi = gx_[N_];  // the adjoint of the dynamics (no multiplier acts on a state)
  double res = 0.0, scale = 0.0, terms = pi.cwiseAbs().maxCoeff();
  Vec4 gp_next = Vec4::Zero(), gp_next_obj = Vec4::Zero();
  U0Chain chain;
  for (int k = N_ - 1; k >= 0; --k) {
    const size_t b = static_cast<size_t>(k) * kC;
    const Vec4& u = u_[k];
    const Vec4 p = k == 0 ? d.p0 : u_[k - 1];
    const Vec4 Rinc = d.R * (u - p);
    gp_[k] = -Rinc;
    Vec4& hu = hu_[k];
    hu.noalias() = d.S * u;
    if (d.r) hu += d.r[k];
    const Vec4 Bpi = d.B[k].transpose() * pi;
    terms = std::max({terms, Rinc.cwiseAbs().maxCoeff(), hu.cwiseAbs().maxCoeff(), Bpi.cwiseAbs().maxCoeff()});
    Vec4 gobj = Rinc + hu + Bpi;
    Vec4 gu = gobj + gp_next;
    gobj += gp_next_obj;
    Vec4 gp = -Rinc;
    if (assign) assign_u0(k, gu, chain, scale);
    const double* w = w_.data() + b;
    for (int j = 0; j < kNu; ++j) {
      if (assign ? j > 0 && (fixed_[static_cast<size_t>(k) * kNu + j] || w[j] > 0.0 || w[kNu + j] > 0.0)
                 : fixed_[static_cast<size_t>(k) * kNu + j] != 0) {
        // The multiplier of a fixed component is whatever balances its gradient (what the
        // rate row takes included: it is subtracted below, so added back here).
        double y = gu(j);
        if (j == 0 && rows_) y -= lam_[b + kRateLo] - lam_[b + kRateHi];
        set_pair(b + j, b + kNu + j, y);
      }
      const double y = lam_[b + j] - lam_[b + kNu + j];
      gu(j) -= y;
      scale = std::max(scale, std::fabs(y));
    }
    if (rows_) {
      const double yr = lam_[b + kRateLo] - lam_[b + kRateHi];
      gu(0) -= yr;
      gp(0) += yr;
      scale = std::max(scale, std::fabs(yr));
    }
    res = std::max(res, gu.cwiseAbs().maxCoeff());
    scale = std::max(scale, gobj.cwiseAbs().maxCoeff());
    gp_next = gp;
    gp_next_obj = -Rinc;
    if (k == 0) break;
    gx_[k].noalias() = d.Q * x_[k];
    if (d.q) gx_[k] += d.q[k];
    const Vec6 Api = d.A[k].transpose() * pi;
    terms = std::max({terms, gx_[k].cwiseAbs().maxCoeff(), Api.cwiseAbs().maxCoeff()});
    pi = gx_[k] + Api;
  }
  if (assign && chain.start >= 0) resolve_u0(chain, chain.pick(), 0, scale);
  return {res / (1.0 + scale), scale, std::max(terms, scale)};
}

// The polish's multipliers of u[0] at stage k (stationarity(), assign). The box of u_k[0] and
// the rate row k share u_k[0]'s gradient, and rate row k also enters u_{k-1}[0]'s: the multiplier
// of a stage where both are active is not fixed there, but by the stages before it (back to one
// where neither is active) and by the signs. So it is carried backwards as y = v + c t in one
// parameter t: introduced where both are active, passed on through stages where only the rate
// row is, and fixed where neither is (the equation), where only the box is, at stage 0, or at the
// next doubly active stage (at a value its signs admit; if none is left, the merit refuses the
// polish). gu (in/out): u_k's gradient; u[0]'s multipliers are subtracted by the caller.
void StagewiseQp::assign_u0(int k, Vec4& gu, U0Chain& chain, double& scale) noexcept {
  const size_t b = static_cast<size_t>(k) * kC;
  const double* w = w_.data() + b;
  const bool fixed = fixed_[static_cast<size_t>(k) * kNu] != 0;
  const bool box_lo = fixed || w[0] > 0.0, box_hi = fixed || w[kNu] > 0.0;
  const bool rate_lo = rows_ && w[kRateLo] > 0.0, rate_hi = rows_ && w[kRateHi] > 0.0;
  const bool box = box_lo || box_hi, rate = rate_lo || rate_hi;
  double v = gu(0);  // u_k[0]'s gradient with rate row k+1's v; its t coefficient is chain.c
  double vb = 0.0, cb = 0.0, vr = 0.0, cr = 0.0;  // box: vb + cb t, rate row: vr + cr t
  if (!box && !rate) {
    if (chain.start >= 0) {
      resolve_u0(chain, -v / chain.c, k + 1, scale);
      gu(0) = 0.0;  // what t was chosen for
    }
  } else if (!rate) {
    vb = v;
    cb = chain.c;
  } else if (!box) {
    vr = v;
    cr = chain.c;
  } else {
    if (chain.start >= 0) {
      const double t = chain.pick();
      resolve_u0(chain, t, k + 1, scale);
      v += chain.c * t;
    }
    chain = U0Chain{};
    chain.start = k;
    vb = v;
    cb = -1.0;
    cr = 1.0;
  }
  chain.bound(vb, cb, box_lo, box_hi);
  chain.bound(vr, cr, rate_lo, rate_hi);
  ds_aff_[b] = vb;
  dlam_aff_[b] = cb;
  ds_aff_[b + kRateLo] = vr;
  dlam_aff_[b + kRateLo] = cr;
  set_pair(b, b + kNu, vb);
  set_pair(b + kRateLo, b + kRateHi, vr);
  chain.c = cr;
  if (chain.start >= 0 && !rate) resolve_u0(chain, chain.pick(), k, scale);  // the box took t over
}

// t is fixed: the multipliers of u[0] at stages from..chain.start; the chain ends.
void StagewiseQp::resolve_u0(U0Chain& chain, double t, int from, double& scale) noexcept {
  for (int k = from; k <= chain.start; ++k) {
    const size_t b = static_cast<size_t>(k) * kC;
    const double yb = ds_aff_[b] + dlam_aff_[b] * t, yr = ds_aff_[b + kRateLo] + dlam_aff_[b + kRateLo] * t;
    set_pair(b, b + kNu, yb);
    set_pair(b + kRateLo, b + kRateHi, yr);
    scale = std::max({scale, std::fabs(yb), std::fabs(yr)});
  }
  chain = U0Chain{};
}

// The starting point: u inside its box where it can be, x simulated, slacks at least a fraction
// of each constraint's width (the rate rows are narrow). Multipliers 1, or (scaled) perfectly
// centred on the objective's gradient scale G at that point, lam_i = max(1, G) / s_i: where the
// weights span many decades a unit multiplier is far too small against the gradient, the Newton
// steps overshoot the box by orders of magnitude and the step lengths collapse to ~1e-3.
// Unit multipliers are the better start on well-scaled problems (fewer iterations), so the scaled
// start is the restart after the first stall. Writes m (the number of finite constraints) and
// bscale (the largest |bound|).
void StagewiseQp::initial_point(const StagewiseQpData& d, bool scaled, int& m, double& bscale) noexcept {
  const int N = N_;
  for (int k = 0; k < N; ++k) {
    Vec4 u = Vec4::Zero();
    for (int j = 0; j < kNu; ++j) {
      const double lo = d.lb ? d.lb[k](j) : -kInf, hi = d.ub ? d.ub[k](j) : kInf;
      // A box of no width (feasible() admits a rounding crossover) fixes the component.
      const bool fixed = std::isfinite(lo) && std::isfinite(hi) && hi - lo <= 1e-12 * (1.0 + std::fabs(lo) + std::fabs(hi));
      fixed_[static_cast<size_t>(k) * kNu + j] = fixed ? 1 : 0;
      if (fixed) u(j) = 0.5 * (lo + hi);
      else if (std::isfinite(lo) && std::isfinite(hi)) u(j) = std::min(std::max(0.0, lo + 0.1 * (hi - lo)), hi - 0.1 * (hi - lo));
      else u(j) = std::min(std::max(0.0, lo), hi);
    }
    u_[k] = u;
  }
  simulate(d);
  constraint_values(d);
  m = 0;
  bscale = 0.0;
  for (int k = 0; k < N; ++k) {
    const size_t b = static_cast<size_t>(k) * kC;
    for (int j = 0; j < kC; ++j) {
      const size_t i = b + j;
      double lo, hi;
      if (j < 2 * kNu) {
        const int c = j % kNu;
        lo = d.lb ? d.lb[k](c) : -kInf;
        hi = d.ub ? d.ub[k](c) : kInf;
      } else {
        lo = rows_ ? d.lo[k] : -kInf;
        hi = rows_ ? d.hi[k] : kInf;
      }
      const bool lower = j < kNu || j == kRateLo;
      const double bound = lower ? lo : hi;
      // A fixed component's bounds are not barrier constraints: its step is 0 (factor()).
      on_[i] = std::isfinite(bound) && !fixed_box(i) ? 1 : 0;
      if (!on_[i]) {
        s_[i] = 1.0;
        lam_[i] = 0.0;
        w_[i] = 0.0;
        continue;
      }
      ++m;
      bscale = std::max(bscale, std::fabs(bound));
      const double width = hi - lo;  // +inf when the other side is open
      const double floor = std::isfinite(width) ? std::max(0.25 * width, 1e-2) : 1.0;
      s_[i] = std::max(g_[i], floor);
      lam_[i] = scaled ? 0.0 : 1.0;
    }
  }
  if (!scaled) return;
  // with lam = 0: gscale is the largest |gradient of the objective|
  const double mu0 = std::max(1.0, stationarity(d).gscale);
  const size_t nc = static_cast<size_t>(N) * kC;
  for (size_t i = 0; i < nc; ++i)
    if (on_[i]) lam_[i] = mu0 / s_[i];
}

// The KKT residuals of the iterate and the merit that decides convergence: every product
// s_i lam_i small, not only their mean (a constraint that is clearly inactive then carries no
// multiplier, and the point is the solution, not near it); merit <= tol is convergence, each
// residual scaled to its own tolerance. assign: stationarity() assigns the polish's multipliers.
StagewiseQp::Kkt StagewiseQp::kkt(const StagewiseQpData& d, int m, double bscale, bool assign) noexcept {
  Kkt r;
  const Stationarity g = stationarity(d, assign);  // first: assign writes lam_
  r.st = g.st;
  r.gscale = g.gscale;
  r.st_terms = g.st * (1.0 + g.gscale) / (1.0 + g.terms);
  const size_t nc = static_cast<size_t>(N_) * kC;
  for (size_t i = 0; i < nc; ++i) {
    if (!on_[i]) {
      // A multiplier on a constraint that does not exist (an infinite bound; the polish's
      // assignment can put one there): dual infeasible. A fixed component's are its own.
      if (lam_[i] > 0.0 && !fixed_box(i)) r.merit = kInf;
      continue;
    }
    r.mu += s_[i] * lam_[i];
    r.comp = std::max(r.comp, s_[i] * lam_[i]);
    r.rp = std::max(r.rp, std::fabs(g_[i] - s_[i]));
  }
  r.mu = m > 0 ? r.mu / m : 0.0;
  const double tol = settings_.tol;
  r.merit = std::max({r.merit, r.st, r.rp / (1.0 + bscale), r.comp / (1.0 + r.gscale) * (tol / settings_.tol_comp)});
  return r;
}

// The active-set polish: take the constraints marked active (w_ > 0) as equalities, drop the
// others, and solve that equality-constrained QP with one factorisation, each active constraint
// as a penalty of weight w_ (at least 1e12 times the gradient scale: its residual is its
// multiplier over that weight, far below the tolerance); the multipliers come from stationarity.
// A guess is corrected as an active-set method would, up to settings_.polish_rounds
// factorisations in all: a violated constraint joins, an active one whose multiplier came out
// on the other side of its component leaves. The result is accepted only if it meets the
// convergence merit, so the polished point is then a KKT point of the QP, its unique solution,
// whatever the guess was; otherwise the caller restores its iterate. Each factorisation counts
// as an iteration. Why (bench/README.md, "Long horizons"): near the solution the interior point
// reduces mu only about 7-fold an iteration (weakly active bounds, s and lam both going to 0,
// where an MPC plan rests on a bound), and the tolerance of 1e-14 on every product then costs
// 8-10 iterations after the active set is known; and the plan's own active set is most often
// the solution's, which no interior point can start from.
bool StagewiseQp::polish(const StagewiseQpData& d, int m, double bscale, double weight) noexcept {
  const size_t nc = static_cast<size_t>(N_) * kC;
  for (size_t i = 0; i < nc; ++i) inv_s_[i] = 0.0;
  for (int round = 1;; ++round) {
    ++iter_;
    for (size_t i = 0; i < nc; ++i) rp_[i] = w_[i] > 0.0 ? g_[i] : 0.0;  // the step to g_i + a_i'dz = 0
    if (!factor(d)) return false;
    solve_direction(d, 0.0, false);
    for (int k = 0; k < N_; ++k) {
      u_[k] += du_[k];
      x_[k + 1] += dx_[k + 1];
    }
    constraint_values(d);
    for (size_t i = 0; i < nc; ++i) {
      if (!on_[i]) continue;
      s_[i] = std::max(g_[i], 0.0);  // a violation stays in the primal residual
      lam_[i] = 0.0;
    }
    const Kkt r = kkt(d, m, bscale, true);
    if (r.merit <= settings_.tol) return true;
    if (round >= settings_.polish_rounds) return false;
    bool changed = false;
    for (size_t i = 0; i < nc; ++i) {
      if (on_[i] && w_[i] == 0.0 && g_[i] < -settings_.tol * (1.0 + bscale)) {
        w_[i] = weight;
        changed = true;
      }
    }
    for (size_t i = 0; i < nc; ++i) {
      if (w_[i] > 0.0 || lam_[i] <= 0.0 || fixed_box(i)) continue;
      const size_t j = i % kC;  // the other side of the same component or rate row
      const size_t other = j < kNu ? i + kNu : j < 2 * kNu ? i - kNu : j == kRateLo ? i + 1 : i - 1;
      if (w_[other] > 0.0) {
        w_[other] = 0.0;
        changed = true;
      }
    }
    if (!changed) return false;
  }
}

// The warm start (d.warm): the polish from the zero step, with the constraints that the plan
// itself meets with equality as the guess (the previous solution's active set, shifted with the
// plan). False: the iterate is back at initial_point's.
bool StagewiseQp::warm_polish(const StagewiseQpData& d, int& m, double& bscale) noexcept {
  for (int k = 0; k < N_; ++k) {
    Vec4 u = Vec4::Zero();
    for (int j = 0; j < kNu; ++j)
      if (fixed_[static_cast<size_t>(k) * kNu + j]) u(j) = u_[k](j);  // initial_point's value
    u_[k] = u;
  }
  simulate(d);
  constraint_values(d);
  // the objective's gradient pieces at the zero step
  const double weight = kPolishWeight * (1.0 + stationarity(d).gscale);
  const size_t nc = static_cast<size_t>(N_) * kC;
  for (size_t i = 0; i < nc; ++i) w_[i] = on_[i] && g_[i] <= 1e-9 * (1.0 + bscale) ? weight : 0.0;
  if (polish(d, m, bscale, weight)) return true;
  initial_point(d, false, m, bscale);
  return false;
}

QpStatus StagewiseQp::solve(const StagewiseQpData& d) noexcept {
  iter_ = 0;
  const int N = d.N;
  if (N < 1 || N > N_max_ || d.A == nullptr || d.B == nullptr) return QpStatus::kInvalidInput;
  if (!finite_vec(d.A, N) || !finite_vec(d.B, N) || !finite_vec(d.c, N) || !finite_vec(d.q, N + 1) ||
      !finite_vec(d.r, N) || !no_nan(d.lb, N) || !no_nan(d.ub, N) || !d.Q.allFinite() || !d.QN.allFinite() ||
      !d.R.allFinite() || !d.S.allFinite() || !d.x0.allFinite() || !d.p0.allFinite())
    return QpStatus::kInvalidInput;
  rows_ = d.lo != nullptr && d.hi != nullptr;
  if (rows_)
    for (int k = 0; k < N; ++k)
      if (std::isnan(d.lo[k]) || std::isnan(d.hi[k])) return QpStatus::kInvalidInput;
  N_ = N;
  if (!feasible(d)) return QpStatus::kInfeasible;

  int m = 0;
  double bscale = 0.0;
  initial_point(d, false, m, bscale);
  if (d.warm && settings_.polish_rounds > 0 && warm_polish(d, m, bscale)) return QpStatus::kOptimal;
  bool restarted = false;
  const double tol = settings_.tol;
  // Iterations without a better merit, once the best is near the solution, before it is returned.
  constexpr int kStall = 3;
  double best = std::numeric_limits<double>::infinity();
  int since_best = 0;
  constexpr int kCrawl = 10;
  double progress = std::numeric_limits<double>::infinity();
  int since_progress = 0;
  bool best_ok = false;
  bool safe = false;  // no second-order corrector, centring at least 0.1
  double polish_next = std::numeric_limits<double>::infinity();  // mu below which to polish again
  constexpr int kPolishTries = 2;
  int polish_tries = 0;
  int newton = 0;  // interior-point iterations (iter_ also counts the polish's factorisations)
  for (;;) {
    const Kkt r = kkt(d, m, bscale, false);
    const double mu = r.mu, st = r.st, rp = r.rp, comp = r.comp, gscale = r.gscale, merit = r.merit;
    if (!std::isfinite(st) || !std::isfinite(mu)) return QpStatus::kNumericalFailure;
    const size_t nc = static_cast<size_t>(N) * kC;
    if (merit <= tol) return QpStatus::kOptimal;
    // Progress of the unit-multiplier start: merit halved at least every kCrawl iterations. A
    // start whose merit crawls (weights over many decades: 29 iterations at merit 1.000 on
    // envelope set #2823 of seed 10016) is as stuck as one that stalls. kCrawl = 10 by the
    // envelope campaign: 6 restarted set #6438's slow but working start (8 capped steps), 15
    // left #2823 6 capped steps; tsr_rt_bench's iteration counts are the same with 6 and 10.
    if (merit < 0.5 * progress) {
      progress = merit;
      since_progress = 0;
    } else {
      ++since_progress;
    }
    if (!restarted && since_progress >= kCrawl && best > 1e4 * settings_.tol_accept) {
      restarted = true;
      if (merit < best) {
        best = merit;
        keep_best(true);
      }
      initial_point(d, true, m, bscale);
      since_best = 0;
      continue;
    }
    if (merit < best) {
      best = merit;
      // acceptable: stationarity (to the size of its terms: weights over 18 decades leave
      // the plain one at 1e-7 of rounding, envelope sets #7882 and #7217 of seed 10016) and the
      // primal residual to tol_accept, complementarity to 1e-2 tol_accept (a multiplier of 1e-5
      // on a constraint inactive by 1e-6)
      best_ok = r.st_terms <= settings_.tol_accept && rp <= settings_.tol_accept * (1.0 + bscale) &&
                comp <= 1e-2 * settings_.tol_accept * (1.0 + gscale);
      since_best = 0;
      keep_best(true);
    } else if (++since_best >= kStall && best > 1e4 * settings_.tol_accept) {
      if (!restarted) {
        // Far from the solution and not improving from unit multipliers: start again from the
        // point centred on the gradient's scale (initial_point), once; the cap counts both, and
        // the best iterate of either is what a capped solve returns.
        restarted = true;
        initial_point(d, true, m, bscale);
        since_best = 0;
        continue;
      }
      // Mehrotra's corrector can cycle between the two sides of a narrow rate-row slab. Go on
      // with plain centred Newton steps.
      safe = true;
    }
    if (since_best >= kStall && best <= 1e4 * settings_.tol_accept) {
      // Rounding has taken over (the barrier weights reach 1e20 near the solution and the
      // Newton steps degrade the multipliers): return the best iterate, optimal only if it
      // meets the acceptable tolerance.
      keep_best(false);
      constraint_values(d);
      return best_ok ? QpStatus::kOptimal : QpStatus::kIterationLimit;
    }
    // The polish once mu is small (the active set is then mostly settled), at the best iterate
    // (just saved: a failed polish restores it exactly), and once more after mu fell 100-fold.
    // Its rounds do not count against max_iter (the interior point's own budget is unchanged):
    // a solve makes at most max_iter + 3 polish_rounds factorisations.
    if (settings_.polish_rounds > 0 && since_best == 0 && mu <= settings_.polish_mu * (1.0 + gscale) &&
        mu <= polish_next && polish_tries < kPolishTries) {
      polish_next = 1e-2 * mu;
      ++polish_tries;
      const double weight = kPolishWeight * (1.0 + gscale);
      for (size_t i = 0; i < nc; ++i) w_[i] = on_[i] && s_[i] < lam_[i] ? weight : 0.0;
      if (polish(d, m, bscale, weight)) return QpStatus::kOptimal;
      keep_best(false);
      constraint_values(d);
      kkt(d, m, bscale, false);  // the gradient pieces of the restored iterate
    }
    if (newton >= settings_.max_iter) {
      keep_best(false);
      constraint_values(d);
      return best_ok ? QpStatus::kOptimal : QpStatus::kIterationLimit;
    }
    ++iter_;
    ++newton;
    for (size_t i = 0; i < nc; ++i) {
      inv_s_[i] = on_[i] ? 1.0 / s_[i] : 0.0;
      w_[i] = lam_[i] * inv_s_[i];
      rp_[i] = on_[i] ? g_[i] - s_[i] : 0.0;
    }
    if (!factor(d)) return QpStatus::kNumericalFailure;
    // Predictor (affine scaling), then Mehrotra's centring and second-order corrector.
    solve_direction(d, 0.0, false);
    const double a_aff = max_step();
    double mu_aff = 0.0;
    for (size_t i = 0; i < nc; ++i) {
      ds_aff_[i] = ds_[i];
      dlam_aff_[i] = dlam_[i];
      if (on_[i]) mu_aff += (s_[i] + a_aff * ds_[i]) * (lam_[i] + a_aff * dlam_[i]);
    }
    mu_aff = m > 0 ? mu_aff / m : 0.0;
    const double ratio = mu > 0.0 ? mu_aff / mu : 0.0;
    const double sigma = safe ? std::max(0.1, std::min(1.0, ratio * ratio * ratio)) : std::min(1.0, ratio * ratio * ratio);
    if (m > 0) solve_direction(d, sigma * mu, !safe);
    const double a = m > 0 ? std::min(1.0, 0.995 * max_step()) : 1.0;
    for (int k = 0; k < N; ++k) {
      u_[k] += a * du_[k];
      x_[k + 1] += a * dx_[k + 1];
    }
    for (size_t i = 0; i < nc; ++i) {
      if (!on_[i]) continue;
      s_[i] += a * ds_[i];
      lam_[i] += a * dlam_[i];
    }
    constraint_values(d);
  }
}

}  // namespace tsr_rt

namespace tsr_rt {

void StagewiseQp::relocate(std::ptrdiff_t delta) noexcept {
  for (Span<Vec4>* s : {&u_, &du_, &l_, &hu_, &gp_, &ub_best_}) s->relocate(delta);
  for (Span<Vec6>* s : {&x_, &dx_, &gx_, &xb_best_}) s->relocate(delta);
  for (Span<Mat44>* s : {&L_, &Yp_, &E_}) s->relocate(delta);
  Yx_.relocate(delta);
  for (Span<double>* s : {&g_, &s_, &lam_, &ds_, &dlam_, &ds_aff_, &dlam_aff_, &w_, &inv_s_, &rp_, &t_, &sb_best_,
                          &lb_best_})
    s->relocate(delta);
  on_.relocate(delta);
  fixed_.relocate(delta);
}

}  // namespace tsr_rt
