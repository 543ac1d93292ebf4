// The one validator of a parameter set, used by the C++ Controller, the C API and Python.
#pragma once

#include <cstddef>

#include "tsr_rt/types.hpp"

namespace tsr_rt {

// p (in): the parameters to check.
// msg (out, may be null): on failure a one-line reason naming the field and the value,
//   NUL-terminated and truncated to len bytes; on success an empty string.
// len (in): size of msg in bytes.
// check_equilibrium (in): false for a caller that has yet to compute sigma_eq from p's geometry
//   (Python's sigma_eq = None): the sigma_eq rule is skipped and the numerical rules are checked
//   at the equilibrium tsr_rt::equilibrium gives from the LVLH attitude.
// Returns true if a controller can be built from p. Checks, in order: every field's element
// rules from the schema (finite, bounds, integer ranges, matrix definiteness); the rules across
// fields (nonzero tension and lever arm, tau_min <= tau_max, sigma_eq an equilibrium of the
// geometry within kSigmaEqResidualTol); then the numerics of the model linearised once at the
// equilibrium: finite Jacobians, an RK4 substep within kRk4StepLimit of the fastest mode (the
// message gives the m needed), a finite one-sample prediction that stays finite over N samples,
// and a finite positive definite stage Hessian B'QB + R. Does not allocate, does not throw.
bool validate(const Params& p, char* msg, std::size_t len, bool check_equilibrium = true) noexcept;

// The numerical rules of validate() alone, for parameters whose fields already passed it:
// the model linearised at sigma_eq (x = 0, u = 0) with finite Jacobians, no aliasing of its
// fastest mode by dT, an RK4 substep within kRk4StepLimit of it, one sample of full control
// within max_measured_rate, a finite prediction over N samples and a finite positive definite
// stage Hessian. p (in), msg (out, may be null), len (in): as validate(). The adaptive estimator
// checks each new J and C with it (inertia_estimator.hpp). Does not allocate, does not throw.
bool validate_numerics(const Params& p, char* msg, std::size_t len) noexcept;

// Residual tension torque |BN0 x R(sigma_eq) T| [N m] at dl = 0 of p's geometry (zero at an
// equilibrium of Eq. 3), and the largest one validate() accepts, kSigmaEqResidualTol |BN0||T|.
double sigma_eq_residual(const Params& p) noexcept;
double sigma_eq_residual_limit(const Params& p) noexcept;

}  // namespace tsr_rt
