#include "tsr_rt/ocp_qp.hpp"

namespace tsr_rt {

StageTerms stage_terms(const OcpView& ocp, int k) noexcept {
  const Vec4* ubar = ocp.ubar;
  const Mat44& R = *ocp.R;
  StageTerms t;
  const Vec4 dk = ubar[k] - (k == 0 ? ocp.u_prev : ubar[k - 1]);
  t.r = R * dk + *ocp.S * ubar[k];
  if (k + 1 < ocp.N) t.r.noalias() -= R * (ubar[k + 1] - ubar[k]);
  if (ocp.rows > 0) {
    const Real prev = k == 0 ? ocp.u_prev(0) : ubar[k - 1](0);
    t.rate_lo = -ocp.rate_step - (ubar[k](0) - prev);
    t.rate_hi = ocp.rate_step - (ubar[k](0) - prev);
  }
  t.lo = ocp.u_min - ubar[k];
  t.hi = ocp.u_max - ubar[k];
  return t;
}

}  // namespace tsr_rt
