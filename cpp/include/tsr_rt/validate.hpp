// The one validator of a parameter set, used by the C++ Controller, the C API and Python.
#pragma once

#include <cstddef>
#include <optional>

#include "tsr_rt/types.hpp"

namespace tsr_rt {

// The kind of rule a refused parameter set breaks, reported beside validate()'s message so
// that a caller can act on the kind without reading the text (which says what to change).
// The values are the C API's tsr_rt_refusal (tsr_rt.h), cast across the boundary.
enum class Refusal : int {
  kNone = 0,         // accepted
  kField = 1,        // one field's own rule from the schema: finite, bounds, integer range, definiteness
  kCrossField = 2,   // a rule across fields: nonzero tension and lever arm, dl_min <= dl_max, tau_min <= tau_max
  kEquilibrium = 3,  // sigma_eq is not an equilibrium of the geometry, or the geometry has none
  kNumerical = 4,    // the numerical envelope: the model linearised once at the equilibrium
  kModel = 6,        // a build whose model is specialised for one mission (TSR_RT_MODEL_DIR): p differs
                     // from the folded parameters, or asks for the adaptive estimator
};

// p (in): the parameters to check.
// msg (out, may be null): on failure a one-line reason naming the field and the value,
//   NUL-terminated and truncated to len bytes; on success an empty string.
// len (in): size of msg in bytes.
// check_equilibrium (in): false for a caller that has yet to compute sigma_eq from p's geometry
//   (Python's sigma_eq = None): the sigma_eq rule is skipped and the numerical rules are checked
//   at the equilibrium tsr_rt::equilibrium gives from the LVLH attitude.
// kind (out, may be null): the kind of the rule that refused p, Refusal::kNone if none did.
// Returns true if a controller can be built from p. Checks, in order: every field's element
// rules from the schema (finite, bounds, integer ranges, matrix definiteness, J a rigid body's
// inertia; kField); the rules across fields (nonzero tension and lever arm, dl_min <= dl_max,
// tau_min <= tau_max;
// kCrossField); in a build with a specialised model, J, C, alpha, beta, l0, dT and m equal to
// those it folds, each to one rounding of Real, and adaptive off (kModel); sigma_eq an equilibrium of the geometry within kSigmaEqResidualTol
// (kEquilibrium); then the numerics of the model linearised once at the equilibrium
// (kNumerical): finite Jacobians, an RK4 substep within kRk4StepLimit of the fastest mode plus
// max_measured_rate (the message gives the m needed), one sample of full control within
// max_measured_rate, a finite one-sample prediction that stays finite over N samples, and a
// finite positive definite stage Hessian B'QB + R. The first rule broken is the one reported.
// Does not allocate, does not throw.
bool validate(const Params& p, char* msg, std::size_t len, bool check_equilibrium = true,
              Refusal* kind = nullptr) noexcept;

// A rigid body's principal moments obey the triangle inequality: moments (in, ascending, kg m^2)
// has its largest at most the sum of the other two, within kInertiaTriangleTol. Allocates nothing.
bool principal_moments_physical(const Vec3& moments) noexcept;

// J (in, symmetric, kg m^2) is a rigid body's inertia: positive definite (its Cholesky factor
// exists) and its principal moments as principal_moments_physical. Allocates nothing.
bool rigid_body_inertia(const Mat3& J) noexcept;

// The numerical rules of validate() alone, for parameters whose fields already passed it:
// the model linearised at sigma_eq (x = 0, u = 0) with finite Jacobians, no aliasing of its
// fastest mode by dT, an RK4 substep within kRk4StepLimit of it plus max_measured_rate, one
// sample of full control
// within max_measured_rate, a finite prediction over N samples and a finite positive definite
// stage Hessian. p (in), msg (out, may be null), len (in): as validate(). The adaptive estimator
// checks each new J and C with it (inertia_estimator.hpp). Does not allocate, does not throw.
bool validate_numerics(const Params& p, char* msg, std::size_t len) noexcept;

// Residual tension torque |BN0 x R(sigma_eq) T| [N m] at dl = 0 of p's geometry (zero at an
// equilibrium of Eq. 3), and the largest one validate() accepts, kSigmaEqResidualTol |BN0||T|.
Real sigma_eq_residual(const Params& p) noexcept;
Real sigma_eq_residual_limit(const Params& p) noexcept;

// Parameters validate() accepted (with check_equilibrium), as a type: made only by
// ValidParams::make, so that whoever holds one builds from it without checking again (the
// C API validates once, then sizes and lays out a Controller from the same ValidParams).
class ValidParams {
 public:
  // p (in), msg (out), len (in), kind (out, may be null): as for validate(). Returns p, copied,
  // if validate() accepts it, else nothing. Does not allocate, does not throw.
  static std::optional<ValidParams> make(const Params& p, char* msg, std::size_t len,
                                         Refusal* kind = nullptr) noexcept;
  const Params& params() const noexcept { return p_; }

 private:
  explicit ValidParams(const Params& p) noexcept : p_(p) {}
  Params p_;
};

}  // namespace tsr_rt
