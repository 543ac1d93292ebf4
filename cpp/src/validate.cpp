#include "tsr_rt/validate.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>

#include "tsr_rt/model.hpp"
#include "tsr_rt/mrp.hpp"

namespace tsr_rt {

namespace {

bool fail(char* msg, std::size_t len, const char* fmt, ...) noexcept {
  if (msg != nullptr && len > 0) {
    va_list args;
    va_start(args, fmt);
    std::vsnprintf(msg, len, fmt, args);
    va_end(args);
  }
  return false;
}

const char* bound_word(bool open) noexcept { return open ? ">" : ">="; }

// The shortest of %.15g / %.17g that reads back as v: "-0.1", not "-0.10000000000000001".
struct Num {
  char text[32];
  explicit Num(double v) noexcept {
    std::snprintf(text, sizeof text, "%.15g", v);
    if (std::strtod(text, nullptr) != v && !std::isnan(v)) std::snprintf(text, sizeof text, "%.17g", v);
  }
};

// One element against the schema's bounds; `index` < 0 for a scalar.
bool check_element(const ParamSpec& s, double v, int index, char* msg, std::size_t len) noexcept {
  char where[32] = "";
  if (index >= 0) std::snprintf(where, sizeof where, "[%d]", index);
  if (std::isnan(v) || (std::isinf(v) && !(s.allow_inf && v > 0.0)))
    return fail(msg, len, "%s%s must be finite%s, got %s", s.name, where, s.allow_inf ? " or +inf" : "", Num(v).text);
  if (s.lower_open ? !(v > s.lower) : !(v >= s.lower))
    return fail(msg, len, "%s%s must be %s %s, got %s", s.name, where, bound_word(s.lower_open), Num(s.lower).text,
                Num(v).text);
  if (!(v <= s.upper)) return fail(msg, len, "%s%s must be <= %s, got %s", s.name, where, Num(s.upper).text, Num(v).text);
  return true;
}

template <int R, int C>
bool check_field(const ParamSpec& s, const Eigen::Matrix<double, R, C>& M, char* msg, std::size_t len) noexcept {
  for (int i = 0; i < R; ++i)
    for (int j = 0; j < C; ++j)
      if (!check_element(s, M(i, j), i * C + j, msg, len)) return false;  // the C (row-major) index
  if constexpr (R == C && R > 1) {
    if (s.matrix == MatrixRule::kNone) return true;
    const bool definite = s.matrix == MatrixRule::kSymmetricPositiveDefinite;
    const char* rule = definite ? "symmetric positive definite" : "symmetric positive semidefinite";
    const double scale = std::max(1.0, M.cwiseAbs().maxCoeff());
    const double asymmetry = (M - M.transpose()).cwiseAbs().maxCoeff();
    if (asymmetry > kSymmetryTol * scale)
      return fail(msg, len, "%s must be %s: max |%s - %s'| = %s", s.name, rule, s.name, s.name, Num(asymmetry).text);
    const double lo = Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, R, R>>(M, Eigen::EigenvaluesOnly)
                          .eigenvalues()
                          .minCoeff();
    // Definite: the Cholesky factorisation the controller relies on must exist.
    if (definite ? Eigen::LLT<Eigen::Matrix<double, R, R>>(M).info() != Eigen::Success : lo < -kSymmetryTol * scale)
      return fail(msg, len, "%s must be %s: smallest eigenvalue %s", s.name, rule, Num(lo).text);
  }
  return true;
}

bool check_field(const ParamSpec& s, double v, char* msg, std::size_t len) noexcept {
  return check_element(s, v, -1, msg, len);
}
bool check_field(const ParamSpec& s, int v, char* msg, std::size_t len) noexcept {
  return check_element(s, static_cast<double>(v), -1, msg, len);
}
bool check_field(const ParamSpec&, bool, char*, std::size_t) noexcept { return true; }

Vec3 lever_arm(const Params& p) noexcept { return p.C + p.l0 * tm_axis(p.alpha, p.beta); }

}  // namespace

double sigma_eq_residual(const Params& p) noexcept {
  return lever_arm(p).cross(mrp::dcm(p.sigma_eq) * p.T).norm();
}

double sigma_eq_residual_limit(const Params& p) noexcept {
  return kSigmaEqResidualTol * lever_arm(p).norm() * p.T.norm();
}

bool validate(const Params& p, char* msg, std::size_t len, bool check_equilibrium) noexcept {
  if (msg != nullptr && len > 0) msg[0] = '\0';
#define TSR_RT_CHECK_FIELD(name, index) \
  if (!check_field(kParamSpecs[index], p.name, msg, len)) return false;
  TSR_RT_PARAMS_FIELDS(TSR_RT_CHECK_FIELD)
#undef TSR_RT_CHECK_FIELD
  if (!(p.T.norm() > 0.0)) return fail(msg, len, "T must be nonzero (its direction defines the equilibrium)");
  if (!(lever_arm(p).norm() > 1e-9)) return fail(msg, len, "the lever arm BN0 = C + l0 a is zero");
  for (int i = 0; i < 3; ++i)
    if (!(p.tau_min(i) <= p.tau_max(i)))
      return fail(msg, len, "tau_min[%d] = %s must be <= tau_max[%d] = %s", i, Num(p.tau_min(i)).text, i,
                  Num(p.tau_max(i)).text);
  if (!check_equilibrium) return true;
  const double residual = sigma_eq_residual(p), limit = sigma_eq_residual_limit(p);
  if (!(residual <= limit))
    return fail(msg, len,
                "sigma_eq [%s, %s, %s] is not an equilibrium of this geometry: residual tension "
                "torque |BN0 x R(sigma_eq) T| = %.4g N m, above %.3g N m (%g |BN0||T|)",
                Num(p.sigma_eq(0)).text, Num(p.sigma_eq(1)).text, Num(p.sigma_eq(2)).text, residual, limit,
                kSigmaEqResidualTol);
  return true;
}

}  // namespace tsr_rt
