#include "tsr_rt/validate.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include <cmath>
#include <limits>
#include <cstdarg>
#include <cstdlib>

#include "tsr_rt/equilibrium.hpp"
#include "tsr_rt/format.hpp"
#include "tsr_rt/model.hpp"
#include "tsr_rt/mrp.hpp"
#include "tsr_rt/small_dense.hpp"
#include "tsr_model_fixed.h"

namespace tsr_rt {

namespace {

void vwrite(char* msg, std::size_t len, const char* fmt, va_list args) noexcept {
  if (msg != nullptr && len > 0) vprint_message(msg, len, fmt, args);
}

Refusal refuse_c(Refusal kind, char* msg, std::size_t len, const char* fmt, ...) noexcept {
  va_list args;
  va_start(args, fmt);
  vwrite(msg, len, fmt, args);
  va_end(args);
  return kind;
}

// refuse_c with its arguments as print_message takes them (format.hpp: a float written out).
template <class... A>
Refusal refuse(Refusal kind, char* msg, std::size_t len, const char* fmt, A... args) noexcept {
  return refuse_c(kind, msg, len, fmt, format_detail::vararg(args)...);
}

const char* bound_word(bool open) noexcept { return open ? ">" : ">="; }

// The shortest of %.15g, %.16g, %.17g that reads back as v: "-0.1", not "-0.10000000000000001".
// A freestanding build has no strtod without a heap (newlib's takes its buffers from malloc):
// there it is %.15g, which may not read back as v in the last two digits.
struct Num {
  char text[32];
  explicit Num(Real v) noexcept {
#ifdef TSR_RT_OWN_FORMAT
    print_message(text, sizeof text, "%.*g", std::numeric_limits<Real>::digits10, v);
#else
    for (int digits = std::numeric_limits<Real>::digits10; digits <= std::numeric_limits<Real>::max_digits10; ++digits) {
      print_message(text, sizeof text, "%.*g", digits, v);
      if (std::isnan(v) || static_cast<Real>(std::strtod(text, nullptr)) == v) break;
    }
#endif
  }
};

// One element against the schema's bounds; `index` < 0 for a scalar.
bool check_element(const ParamSpec& s, Real v, int index, char* msg, std::size_t len) noexcept {
  char where[32] = "";
  if (index >= 0) print_message(where, sizeof where, "[%d]", index);
  if (std::isnan(v) || (std::isinf(v) && !(s.allow_inf && v > 0.0)))
    return fail_message(msg, len, "%s%s must be finite%s, got %s%s", s.name, where, s.allow_inf ? " or +inf" : "", Num(v).text,
                        Precision::kFloat ? " (this float build reads a value beyond float's range, 3.4e38, as inf)" : "");
  if (s.lower_open ? !(v > s.lower) : !(v >= s.lower))
    return fail_message(msg, len, "%s%s must be %s %s, got %s", s.name, where, bound_word(s.lower_open), Num(s.lower).text,
                Num(v).text);
  if (!(v <= s.upper)) return fail_message(msg, len, "%s%s must be <= %s, got %s", s.name, where, Num(s.upper).text, Num(v).text);
  return true;
}

template <int R, int C>
bool check_field(const ParamSpec& s, const Eigen::Matrix<Real, R, C>& M, char* msg, std::size_t len) noexcept {
  for (int i = 0; i < R; ++i)
    for (int j = 0; j < C; ++j)
      if (!check_element(s, M(i, j), i * C + j, msg, len)) return false;  // the C (row-major) index
  if constexpr (R == C && R > 1) {
    if (s.matrix == MatrixRule::kNone) return true;
    const bool inertia = s.matrix == MatrixRule::kRigidBodyInertia;
    const bool definite = inertia || s.matrix == MatrixRule::kSymmetricPositiveDefinite;
    const char* rule = definite ? "symmetric positive definite" : "symmetric positive semidefinite";
    const Real scale = std::max(1.0, M.cwiseAbs().maxCoeff());
    const Real asymmetry = (M - M.transpose()).cwiseAbs().maxCoeff();
    if (asymmetry > kSymmetryTol * scale)
      return fail_message(msg, len, "%s must be %s: max |%s - %s'| = %s", s.name, rule, s.name, s.name, Num(asymmetry).text);
    // Above 3 x 3 Eigen's solver tridiagonalises on dynamic blocks, which links malloc:
    // small_dense.hpp's Jacobi sweeps instead (3 x 3 keeps Eigen's, allocation-free).
    Eigen::Matrix<Real, R, 1> ev;
    if constexpr (R == 3)
      ev = Eigen::SelfAdjointEigenSolver<Mat3>(M, Eigen::EigenvaluesOnly).eigenvalues();
    else
      ev = symmetric_eigenvalues<R>(M);
    // Definite: the Cholesky factorisation the controller relies on must exist.
    if (definite ? Eigen::LLT<Eigen::Matrix<Real, R, R>>(M).info() != Eigen::Success : ev(0) < -kSymmetryTol * scale)
      return fail_message(msg, len, "%s must be %s: smallest eigenvalue %s", s.name, rule, Num(ev(0)).text);
    if constexpr (R == 3) {
      // No mass distribution has a largest principal moment above the sum of the other two.
      // Such a J makes Euler's equation spin up faster than the rate itself: a measured rate
      // within max_measured_rate then overflows the prediction (the envelope campaign's sets).
      if (inertia && !principal_moments_physical(ev))
        return fail_message(msg, len,
                    "%s is not a rigid body's inertia: its principal moments %.6g, %.6g, %.6g %s break the "
                    "triangle inequality (the largest must be at most the sum of the other two)",
                    s.name, ev(0), ev(1), ev(2), s.unit);
    }
  }
  return true;
}

bool check_field(const ParamSpec& s, Real v, char* msg, std::size_t len) noexcept {
  return check_element(s, v, -1, msg, len);
}
bool check_field(const ParamSpec& s, int v, char* msg, std::size_t len) noexcept {
  return check_element(s, static_cast<Real>(v), -1, msg, len);
}
bool check_field(const ParamSpec&, bool, char*, std::size_t) noexcept { return true; }

Vec3 lever_arm(const Params& p) noexcept { return p.C + p.l0 * tm_axis(p.alpha, p.beta); }

}  // namespace

bool principal_moments_physical(const Vec3& moments) noexcept {
  return moments(2) <= (moments(0) + moments(1)) * (1.0 + kInertiaTriangleTol);
}

bool rigid_body_inertia(const Mat3& J) noexcept {
  if (Eigen::LLT<Mat3>(J).info() != Eigen::Success) return false;
  return principal_moments_physical(Eigen::SelfAdjointEigenSolver<Mat3>(J, Eigen::EigenvaluesOnly).eigenvalues());
}

// The rules no single field shows: the model linearised once at the equilibrium (x = 0,
// u = 0) must give finite Jacobians, a substep RK4 integrates stably up to the valid rate, a
// finite one-sample prediction that stays finite over the horizon, and a finite positive
// definite stage Hessian.
bool validate_numerics(const Params& p, char* msg, std::size_t len) noexcept {
  Model model;
  model.set_params(model_params(p));
  const Vec6 x0 = Vec6::Zero();
  const Vec4 u0 = Vec4::Zero();
  Vec6 f;
  Mat66 fx;
  Mat64 fu;
  model.ode_jac(x0, u0, f, fx, fu);
  if (!fx.allFinite() || !fu.allFinite())
    return fail_message(msg, len, "the model's Jacobian at the equilibrium is not finite: J, T and l0 are out of "
                          "the range the model can represent (scale the units)");
  const Real rate = Eigen::EigenSolver<Mat66>(fx, false).eigenvalues().cwiseAbs().maxCoeff();
  if (!(p.dT * rate <= kSampleModeLimit))
    return fail_message(msg, len,
                "dT = %s s is too long for this inertia and tension: the fastest mode at the equilibrium, "
                "|lambda| = %.4g 1/s (a period of %.4g s), aliases unless dT |lambda| <= %.4g: dT <= %.4g s",
                Num(p.dT).text, rate, 2.0 * std::acos(-1.0) / rate, kSampleModeLimit, kSampleModeLimit / rate);
  // The substep must integrate every state the controller accepts: at a measured rate w the
  // attitude and Euler's gyroscopic term move at up to |w| (a rigid body's inertia, checked
  // above), on top of the tether's swing, so the fastest at a valid measurement is
  // |lambda| + max_measured_rate.
  const Real h = p.dT / p.m, fastest = rate + p.max_measured_rate;
  if (!(h * fastest <= kRk4StepLimit)) {
    const Real need = std::ceil(p.dT * fastest / kRk4StepLimit);
    // The largest max_measured_rate this m allows, rounded down to 4 digits so that it passes.
    const Real allowed = kRk4StepLimit / h - rate;
    char remedy[64] = "";
    if (allowed > 0.0) {
      const Real unit = std::pow(10.0, std::floor(std::log10(allowed)) - 3.0);
      print_message(remedy, sizeof remedy, ", or max_measured_rate <= %.4g rad/s", std::floor(allowed / unit) * unit);
    }
    // Beyond MAX_SUBSTEPS no m passes: only dT or max_measured_rate can change.
    const char* beyond = need > kMaxSubsteps ? ", above MAX_SUBSTEPS" : "";
    return fail_message(msg, len,
                "m = %d is too few RK4 substeps for this inertia, tension and max_measured_rate: the "
                "fastest mode at the equilibrium, |lambda| = %.4g 1/s, plus max_measured_rate = %s rad/s "
                "needs dT/m <= %g/(|lambda| + max_measured_rate): m >= %.0f%s (or a shorter dT%s)",
                p.m, rate, Num(p.max_measured_rate).text, kRk4StepLimit, need, beyond, remedy);
  }
  // One sample of full control must not take the debris from rest past the rates the
  // controller accepts as measurements: the thrust bounds and the TM's tension torque
  // (at most dl_max |T|) over J's smallest principal moment.
  const Real j_min = Eigen::SelfAdjointEigenSolver<Mat3>(p.J, Eigen::EigenvaluesOnly).eigenvalues()(0);
  const Real thrust = p.tau_min.cwiseAbs().cwiseMax(p.tau_max.cwiseAbs()).norm();
  const Real authority = p.dT * (thrust + p.dl_max * p.T.norm()) / j_min;
  if (!(authority <= p.max_measured_rate))
    return fail_message(msg, len,
                "one sample of full control can change |omega| by %.4g rad/s (thrust bounds %.4g N m and "
                "dl_max |T| = %.4g N m over J's smallest principal moment %.4g kg m^2, for dT = %s s), "
                "more than max_measured_rate = %s rad/s: lower the bounds or dT, or raise max_measured_rate",
                authority, thrust, p.dl_max * p.T.norm(), j_min, Num(p.dT).text, Num(p.max_measured_rate).text);
  Vec6 xn;
  Mat66 A;
  Mat64 B;
  model.step_jac(x0, u0, xn, A, B);
  if (!xn.allFinite() || !A.allFinite() || !B.allFinite())
    return fail_message(msg, len, "the one-sample prediction at the equilibrium is not finite (scale the units)");
  Mat66 power = Mat66::Identity();
  for (int k = 0; k < p.N; ++k) {
    power = A * power;
    if (!power.allFinite())
      return fail_message(msg, len, "the prediction over N = %d samples overflows at sample %d (a shorter N or dT)", p.N, k + 1);
  }
  Mat44 H = B.transpose() * p.Q * B;
  H(0, 0) += p.R_l;
  H.bottomRightCorner<3, 3>() += p.R_tau;
  if (!H.allFinite() || Eigen::LLT<Mat44>(H).info() != Eigen::Success)
    return fail_message(msg, len, "the QP Hessian of one stage, B'QB + R, is not finite and positive definite "
                          "(Q, R_l, R_tau and the model's scale are too far apart)");
  return true;
}

Real sigma_eq_residual(const Params& p) noexcept {
  return lever_arm(p).cross(mrp::dcm(p.sigma_eq) * p.T).norm();
}

Real sigma_eq_residual_limit(const Params& p) noexcept {
  return kSigmaEqResidualTol * lever_arm(p).norm() * p.T.norm();
}

namespace {

// A model specialised for one mission (codegen/fixed.py) computes with the folded values
// whatever p says: p must carry the same ones, or the controller would predict another
// body. Equal to one rounding of Real, since a float build rounds the folded decimal once and
// p's double twice. The adaptive estimator changes J and C in flight: it needs the run-time model.
Refusal check_fixed_model([[maybe_unused]] const Params& p, [[maybe_unused]] char* msg,
                          [[maybe_unused]] std::size_t len) noexcept {
#if TSR_MODEL_FIXED
  const ParamVec v = pack_params(model_params(p));
#define TSR_RT_FIXED_ENTRY(index, name, value)                                                                  \
  if (!(std::abs(v(index) - Real(value)) <= std::numeric_limits<Real>::epsilon() * std::abs(Real(value))))     \
    return refuse(Refusal::kModel, msg, len,                                                                   \
                  "%s = %s, but this build's model is specialised for %s = %s (python -m codegen --fixed %s); "  \
                  "build with the generic model or regenerate it for this mission",                            \
                  name, Num(v(index)).text, name, Num(Real(value)).text, TSR_MODEL_FIXED_SOURCE);
  TSR_MODEL_FIXED_ENTRIES(TSR_RT_FIXED_ENTRY)
#undef TSR_RT_FIXED_ENTRY
  if (p.adaptive)
    return refuse(Refusal::kModel, msg, len,
                  "adaptive = true needs the run-time model, and this build's is specialised for one mission "
                  "(python -m codegen --fixed %s)", TSR_MODEL_FIXED_SOURCE);
#endif
  return Refusal::kNone;
}

// validate() without the out-parameter: every rule, in order; the kind of the first broken.
Refusal check(const Params& p, char* msg, std::size_t len, bool check_equilibrium) noexcept {
  if (msg != nullptr && len > 0) msg[0] = '\0';
#define TSR_RT_CHECK_FIELD(name, index) \
  if (!check_field(kParamSpecs[index], p.name, msg, len)) return Refusal::kField;
  TSR_RT_PARAMS_FIELDS(TSR_RT_CHECK_FIELD)
#undef TSR_RT_CHECK_FIELD
  if (!(p.T.norm() > 0.0))
    return refuse(Refusal::kCrossField, msg, len, "T must be nonzero (its direction defines the equilibrium)");
  if (!(lever_arm(p).norm() > 1e-9))
    return refuse(Refusal::kCrossField, msg, len, "the lever arm BN0 = C + l0 a is zero");
  if (!(p.dl_min <= p.dl_max))
    return refuse(Refusal::kCrossField, msg, len, "dl_min = %s must be <= dl_max = %s", Num(p.dl_min).text,
                  Num(p.dl_max).text);
  for (int i = 0; i < 3; ++i)
    if (!(p.tau_min(i) <= p.tau_max(i)))
      return refuse(Refusal::kCrossField, msg, len, "tau_min[%d] = %s must be <= tau_max[%d] = %s", i,
                    Num(p.tau_min(i)).text, i, Num(p.tau_max(i)).text);
  if (const Refusal r = check_fixed_model(p, msg, len); r != Refusal::kNone) return r;
  if (check_equilibrium) {
    // A finite MRP so long that its rotation overflows (1 + |sigma|^2)^2 is an attitude near
    // the identity that no Real can carry: the residual below would be NaN.
    const Real s2 = p.sigma_eq.squaredNorm();
    if (!std::isfinite((1.0 + s2) * (1.0 + s2)))
      return refuse(Refusal::kEquilibrium, msg, len,
                    "sigma_eq [%s, %s, %s] is not a finite MRP once normalised: its rotation's (1 + |sigma_eq|^2)^2 "
                    "overflows a %s; give the same attitude with |sigma_eq| <= 1 (its shadow, -sigma/|sigma|^2), "
                    "or the computed equilibrium (sigma_eq = \"computed\", or tsr_rt_equilibrium in C)",
                    Num(p.sigma_eq(0)).text, Num(p.sigma_eq(1)).text, Num(p.sigma_eq(2)).text, Precision::kName);
    const Real residual = sigma_eq_residual(p), limit = sigma_eq_residual_limit(p);
    if (!(residual <= limit))
      // The way out is named with the rule, so that every face (C, C++, Python, TOML) gives
      // the same one: "computed" is the Scenario's and the TOML file's word for it.
      return refuse(Refusal::kEquilibrium, msg, len,
                    "sigma_eq [%s, %s, %s] is not an equilibrium of this geometry: residual tension "
                    "torque |BN0 x R(sigma_eq) T| = %.4g N m, above %.3g N m (%g |BN0||T|); use the computed "
                    "equilibrium (sigma_eq = \"computed\", or tsr_rt_equilibrium in C)",
                    Num(p.sigma_eq(0)).text, Num(p.sigma_eq(1)).text, Num(p.sigma_eq(2)).text, residual, limit,
                    kSigmaEqResidualTol);
    return validate_numerics(p, msg, len) ? Refusal::kNone : Refusal::kNumerical;
  }
  Params computed = p;  // the numerics at the equilibrium the caller is going to compute
  if (!equilibrium(lever_arm(p), p.T, Vec3::Zero(), 0.0, computed.sigma_eq))
    return refuse(Refusal::kEquilibrium, msg, len,
                  "the equilibrium of this geometry is undefined (lever arm or tension too small)");
  return validate_numerics(computed, msg, len) ? Refusal::kNone : Refusal::kNumerical;
}

}  // namespace

bool validate(const Params& p, char* msg, std::size_t len, bool check_equilibrium, Refusal* kind) noexcept {
  const Refusal r = check(p, msg, len, check_equilibrium);
  if (kind != nullptr) *kind = r;
  return r == Refusal::kNone;
}

std::optional<ValidParams> ValidParams::make(const Params& p, char* msg, std::size_t len, Refusal* kind) noexcept {
  if (!validate(p, msg, len, true, kind)) return std::nullopt;
  return ValidParams(p);
}

}  // namespace tsr_rt
