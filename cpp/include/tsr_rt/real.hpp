// The controller's scalar type, chosen at build time (CMake: TSR_RT_REAL=double|float), and
// the tolerances that depend on it.
//
// A single-precision FPU (Cortex-M4F, many Cortex-R and DSP cores) runs double in software,
// many times slower: there the controller computes in float. Its interfaces keep double at
// the boundary (tsr_rt.h, the simulator, Python): a value is converted once on the way in and
// once on the way out, and a caller sees the internal type only through tsr_rt_real_bytes().
#pragma once

namespace tsr_rt {

#if defined(TSR_RT_REAL_FLOAT)
using Real = float;
#else
using Real = double;
#endif

// The tolerances of the computation, each once per precision. Those that are relative to the
// data scale with the unit roundoff: float's is 2^-24 = 6.0e-8 against double's 1.1e-16, so
// a test that double passes at 1e-12 would never pass in float.
struct Precision {
#if defined(TSR_RT_REAL_FLOAT)
  static constexpr bool kFloat = true;
  static constexpr const char* kName = "float";  // in messages: "overflows a float"
  // The terminal Riccati equation (Controller::solve_riccati): the doubling iteration stops
  // when an iterate moves by less than kRiccatiStep of its largest entry, and the solution is
  // accepted when the equation's residual is below kRiccatiResidual max(1, |P|) and P is
  // positive semidefinite to the same accuracy.
  static constexpr float kRiccatiStep = 1e-6f;
  static constexpr float kRiccatiResidual = 1e-3f;
  // StepInfo::clipped: the output moved off the plan by more than rounding [m, N m].
  static constexpr float kClipTol = 1e-5f;
  // The dense QP's defaults (QpSettings): violation and linear dependence, relative; and the
  // ratio test's smallest multiplier step, relative to the largest.
  static constexpr float kQpPrimalTol = 1e-5f;
  static constexpr float kQpDependentTol = 1e-6f;
  static constexpr float kQpRatioTol = 1e-6f;
  // The stagewise QP's defaults (StagewiseQpSettings) and its box tests, relative.
  static constexpr float kIpTol = 1e-5f;
  static constexpr float kIpTolComp = 1e-9f;
  static constexpr float kIpTolAccept = 1e-4f;
  // Complementarity of an accepted iterate: a multiplier of 1e-4 on a constraint inactive by
  // 1e-4 (1e-2 kIpTolAccept, double's rule, let one of 6e-3 stand on a constraint inactive by
  // 1e-3, and the solution off by 6e-4: random problem 885 of test_float32_qp's rate rows).
  static constexpr float kIpTolAcceptComp = 1e-8f;
  static constexpr float kIpPolishMu = 1e-4f;
  static constexpr float kIpPolishActive = 1e-5f;  // a bound counts as active in the polish
  static constexpr float kBoxSlop = 1e-6f;         // a box crossed by rounding, or of no width
  // The polish's penalty on the active bounds, over the gradient scale: large enough to hold
  // them, small enough that the rest of its matrix survives float's 24 bits beside it.
  static constexpr float kIpPolishWeight = 3e3f;
#else
  static constexpr bool kFloat = false;
  static constexpr const char* kName = "double";
  static constexpr double kRiccatiStep = 1e-13;
  static constexpr double kRiccatiResidual = 1e-8;
  static constexpr double kClipTol = 1e-9;
  static constexpr double kQpPrimalTol = 1e-11;
  static constexpr double kQpDependentTol = 1e-12;
  static constexpr double kQpRatioTol = 1e-14;
  static constexpr double kIpTol = 1e-10;
  static constexpr double kIpTolComp = 1e-14;
  static constexpr double kIpTolAccept = 1e-9;
  static constexpr double kIpTolAcceptComp = 1e-11;  // a multiplier of 1e-5 on a constraint inactive by 1e-6
  static constexpr double kIpPolishMu = 1e-7;
  static constexpr double kIpPolishActive = 1e-9;
  static constexpr double kBoxSlop = 1e-12;
  static constexpr double kIpPolishWeight = 1e12;
#endif
};

}  // namespace tsr_rt
