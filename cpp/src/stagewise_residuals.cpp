// The stagewise QP's KKT residuals: stationarity by the adjoint of the dynamics (with the
// polish's multipliers of u[0]), and the merit that decides convergence.
#include "tsr_rt/stagewise_qp.hpp"

#include <algorithm>
#include <cmath>

#include "stagewise_detail.hpp"

namespace tsr_rt {

using namespace stagewise_detail;

// Largest |gradient of the Lagrangian| over the controls, by the adjoint of the dynamics;
// relative to 1 + the largest of |gradient of the objective| and |multiplier| (the size of the
// terms that cancel in it, so that rounding does not count as a residual).
StagewiseQp::Stationarity StagewiseQp::stationarity(const StagewiseQpData& d, bool assign) noexcept {
  return stationarity_pass<false>(d, assign, nullptr);
}

template <bool kRounded>
StagewiseQp::Stationarity StagewiseQp::stationarity_pass(const StagewiseQpData& d, bool assign,
                                                         const Stationarity* plain) noexcept {
  gx_[N_].noalias() = d.QN * x_[N_];
  if (d.q) gx_[N_] += d.q[N_];
  Vec6 pi = gx_[N_];  // the adjoint of the dynamics (no multiplier acts on a state)
  Real res = 0.0, scale = 0.0, terms = pi.cwiseAbs().maxCoeff();
  Vec4 gp_next = Vec4::Zero(), gp_next_obj = Vec4::Zero();
  // plain: the magnitudes each component's sum is computed from (kRoundingFloor; gp_next's carried)
  Real api = 0.0;  // the largest magnitude summed into the adjoint from the stage on
  Vec4 agp_next = Vec4::Zero();
  Real rho_terms = 0.0, res_terms = 0.0;
  if constexpr (kRounded) {
    Vec6 a = d.QN.cwiseAbs() * x_[N_].cwiseAbs();
    if (d.q) a += d.q[N_].cwiseAbs();
    api = a.maxCoeff();
    rho_terms = kRoundingFloor / settings_.tol_accept;
  }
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
    const Real* w = w_.data() + b;
    for (int j = 0; j < kNu; ++j) {
      if (assign ? j > 0 && (fixed_[static_cast<size_t>(k) * kNu + j] || w[j] > 0.0 || w[kNu + j] > 0.0)
                 : fixed_[static_cast<size_t>(k) * kNu + j] != 0) {
        // The multiplier of a fixed component is whatever balances its gradient (what the
        // rate row takes included: it is subtracted below, so added back here).
        Real y = gu(j);
        if (j == 0 && rows_) y -= lam_[b + kRateLo] - lam_[b + kRateHi];
        set_pair(b + j, b + kNu + j, y);
      }
      const Real y = lam_[b + j] - lam_[b + kNu + j];
      gu(j) -= y;
      scale = std::max(scale, std::fabs(y));
    }
    if (rows_) {
      const Real yr = lam_[b + kRateLo] - lam_[b + kRateHi];
      gu(0) -= yr;
      gp(0) += yr;
      scale = std::max(scale, std::fabs(yr));
    }
    res = std::max(res, gu.cwiseAbs().maxCoeff());
    scale = std::max(scale, gobj.cwiseAbs().maxCoeff());
    gp_next = gp;
    gp_next_obj = -Rinc;
    if constexpr (kRounded) {
      const Vec4 aR = d.R.cwiseAbs() * (u.cwiseAbs() + p.cwiseAbs());
      Vec4 au = aR + d.S.cwiseAbs() * u.cwiseAbs() + d.B[k].cwiseAbs().colwise().sum().transpose() * api + agp_next;
      if (d.r) au += d.r[k].cwiseAbs();
      for (int j = 0; j < kNu; ++j) au(j) += lam_[b + j] + lam_[b + kNu + j];
      agp_next = aR;
      if (rows_) {
        const Real ar = lam_[b + kRateLo] + lam_[b + kRateHi];
        au(0) += ar;
        agp_next(0) += ar;
      }
      for (int j = 0; j < kNu; ++j) {
        const Real g = std::fabs(gu(j));
        res_terms = std::max(res_terms, g / std::max(1.0 + plain->terms, rho_terms * au(j)));
      }
    }
    if (k == 0) break;
    gx_[k].noalias() = d.Q * x_[k];
    if (d.q) gx_[k] += d.q[k];
    const Vec6 Api = d.A[k].transpose() * pi;
    terms = std::max({terms, gx_[k].cwiseAbs().maxCoeff(), Api.cwiseAbs().maxCoeff()});
    if constexpr (kRounded) {
      Vec6 a = d.Q.cwiseAbs() * x_[k].cwiseAbs() + d.A[k].cwiseAbs().transpose() * pi.cwiseAbs();
      if (d.q) a += d.q[k].cwiseAbs();
      api = std::max(api, a.maxCoeff());
    }
    pi = gx_[k] + Api;
  }
  if (assign && chain.start >= 0) resolve_u0(chain, chain.pick(), 0, scale);
  return {res / (1.0 + scale), scale, std::max(terms, scale), res_terms};
}

// The polish's multipliers of u[0] at stage k (stationarity(), assign). The box of u_k[0] and
// the rate row k share u_k[0]'s gradient, and rate row k also enters u_{k-1}[0]'s: the multiplier
// of a stage where both are active is not fixed there, but by the stages before it (back to one
// where neither is active) and by the signs. So it is carried backwards as y = v + c t in one
// parameter t: introduced where both are active, passed on through stages where only the rate
// row is, and fixed where neither is (the equation), where only the box is, at stage 0, or at the
// next doubly active stage (at a value its signs admit; if none is left, the merit refuses the
// polish). gu (in/out): u_k's gradient; u[0]'s multipliers are subtracted by the caller.
void StagewiseQp::assign_u0(int k, Vec4& gu, U0Chain& chain, Real& scale) noexcept {
  const size_t b = static_cast<size_t>(k) * kC;
  const Real* w = w_.data() + b;
  const bool fixed = fixed_[static_cast<size_t>(k) * kNu] != 0;
  const bool box_lo = fixed || w[0] > 0.0, box_hi = fixed || w[kNu] > 0.0;
  const bool rate_lo = rows_ && w[kRateLo] > 0.0, rate_hi = rows_ && w[kRateHi] > 0.0;
  const bool box = box_lo || box_hi, rate = rate_lo || rate_hi;
  Real v = gu(0);  // u_k[0]'s gradient with rate row k+1's v; its t coefficient is chain.c
  Real vb = 0.0, cb = 0.0, vr = 0.0, cr = 0.0;  // box: vb + cb t, rate row: vr + cr t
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
      const Real t = chain.pick();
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
void StagewiseQp::resolve_u0(U0Chain& chain, Real t, int from, Real& scale) noexcept {
  for (int k = from; k <= chain.start; ++k) {
    const size_t b = static_cast<size_t>(k) * kC;
    const Real yb = ds_aff_[b] + dlam_aff_[b] * t, yr = ds_aff_[b + kRateLo] + dlam_aff_[b + kRateLo] * t;
    set_pair(b, b + kNu, yb);
    set_pair(b + kRateLo, b + kRateHi, yr);
    scale = std::max({scale, std::fabs(yb), std::fabs(yr)});
  }
  chain = U0Chain{};
}

// The KKT residuals of the iterate and the merit that decides convergence: every product
// s_i lam_i small, not only their mean (a constraint that is clearly inactive then carries no
// multiplier, and the point is the solution, not near it); merit <= tol is convergence, each
// residual scaled to its own tolerance. assign: stationarity() assigns the polish's multipliers.
StagewiseQp::Kkt StagewiseQp::kkt(const StagewiseQpData& d, int m, Real bscale, bool assign) noexcept {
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
  const Real tol = settings_.tol;
  // Rounding's share of the stationarity residual (kRoundingFloor), looked at only when that
  // residual alone keeps the iterate from being acceptable: it never runs in the paper's and the
  // recommended presets' closed loops at N = 5, 20, 50, in either precision. Convergence (the
  // merit) keeps the plain residual: the iterations go on as long as they improve it.
  if (r.st_terms > settings_.tol_accept && rest_acceptable(settings_, r.rp, r.comp, r.gscale, bscale))
    r.st_terms = stationarity_pass<true>(d, false, &g).st_terms_rounded;
  r.merit = std::max({r.merit, r.st, r.rp / (1.0 + bscale), r.comp / (1.0 + r.gscale) * (tol / settings_.tol_comp)});
  return r;
}

}  // namespace tsr_rt
