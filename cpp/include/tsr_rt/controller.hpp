// SQP real-time-iteration NMPC for the towed-debris error model (paper Section 3).
//
// Each sample: feedback(measurement) solves one QP on a linearisation prepared in advance and
// returns the control; prepare() then linearises along the shifted solution for the next
// sample. step() does both. Nothing on this path allocates or throws.
//
// The QP comes in two forms of the same OCP (Params::qp_path; ocp_qp.hpp): condensed and dense
// below N = kStagewiseFromN under auto, stagewise above. The controller is the SQP-RTI loop; it
// reaches the chosen form only through with_qp(), and only that form's buffers are laid out.
//
// The target is sigma_eq (Eq. 3), moved by each new tension direction (TensionTracker). With
// Params::track_equilibrium_set it is instead the point of the equilibrium circle (any twist
// about the tether line) nearest to the attitude, re-chosen in every prepare() from the
// predicted attitude (and in a feedback() that linearises afresh, from the measured one): the
// twist costs no thrust to hold, and Q weighs it by set_twist_weight only.
//
// With Params::adaptive, prepare() first gives the estimator (inertia_estimator.hpp) the
// sample interval the last feedback closed, and when the estimate of J and C changes, the
// model takes it and sigma_eq moves to the nearest equilibrium of its lever arm
// (TensionTracker::set_arm); with terminal_riccati the terminal weight is solved again for
// the new model (kept as it was if that fails). The numerical envelope of validate() is
// checked on each new estimate before it is taken (inertia_estimator.hpp).
#pragma once

#include <cstddef>
#include <cstdint>

#include "tsr_rt/arena.hpp"
#include "tsr_rt/condensed_ocp_qp.hpp"
#include "tsr_rt/config.hpp"
#include "tsr_rt/heap_block.hpp"
#include "tsr_rt/inertia_estimator.hpp"
#include "tsr_rt/model.hpp"
#include "tsr_rt/ocp_qp.hpp"
#include "tsr_rt/qp.hpp"
#include "tsr_rt/span.hpp"
#include "tsr_rt/stagewise_ocp_qp.hpp"
#include "tsr_rt/tension_tracker.hpp"
#include "tsr_rt/types.hpp"
#include "tsr_rt/validate.hpp"

namespace tsr_rt {

enum class Status : int {
  kOk = 0,
  kQpIterationLimit = 1,    // QP stopped at its cap (stagewise path: or stalled short of its
                            // tolerances); the output is the clipped (best) iterate
  kQpInfeasible = 2,        // cannot happen with box bounds only; output is the held plan
  kQpNumericalFailure = 3,  // output is the held plan, clipped to the bounds
  kInvalidMeasurement = 4,  // non-finite sigma/omega; output is the safe control (see below)
  kNotConverged = 5,        // max_sqp_iter > 1 and the SQP step did not reach sqp_tol
  kPredicted = 6,           // no measurement (feedback_predicted): the QP's optimum at the
                            // controller's own prediction, within max_predicted_samples
  kNavigationLost = 7,      // no measurement, and more than max_predicted_samples in a row or
                            // nothing to predict from: the safe control
  kTensionStale = 8,        // the QP's optimum, on a tension older than tension_timeout (the
                            // last one is kept)
};

const char* to_string(Status s) noexcept;

struct StepInfo {
  Status status = Status::kOk;
  QpStatus qp_status = QpStatus::kOptimal;
  int qp_iterations = 0;    // summed over SQP iterations
  int sqp_iterations = 0;
  Real cost = 0.0;        // Eq. 9 (+ terminal terms) on the QP's linear prediction; NaN if the QP failed
  Real prepare_time = 0.0;   // seconds by the clock hook (clock.hpp); 0 with no clock
  Real feedback_time = 0.0;  // seconds by the clock hook; 0 with no clock
  bool relinearized = false;   // feedback had to linearise at the measurement
  bool clipped = false;        // output was clipped to the bounds (non-optimal QP only)
  bool slack = false;          // the last set tension is below slack_tension
  int predicted = 0;           // samples in a row without a measurement, this one included
  Real tension_age = 0.0;    // [s] since the last tension measurement (set/measure_tension)
  bool tension_stale = false;  // tension_age > tension_timeout
  Vec6 x = Vec6::Zero();       // error state used (sigma_e in the |sigma_e| <= 1 set)
};

// Error state of Eq. 4, the one definition every path uses. sigma (in): MRP of the body
// relative to LVLH; omega (in): body rate [rad/s]; sigma_eq (in): the equilibrium MRP.
// Returns [sigma_e, omega_e] with sigma_e the attitude relative to sigma_eq in the
// |sigma_e| <= 1 set, and omega_e = omega (the paper's omega_d = 0).
Vec6 error_state(const Vec3& sigma, const Vec3& omega, const Vec3& sigma_eq) noexcept;

// Why a controller laid out from valid parameters cannot work (Controller::build_error()).
enum class BuildError : int {
  kNone = 0,
  kArenaTooSmall = 1,  // the arena ran out (size it with required_bytes)
  kRiccati = 2,        // terminal_riccati: the terminal Riccati equation has no usable solution
};
const char* to_string(BuildError e) noexcept;

class Controller {
 public:
#if TSR_RT_EXCEPTIONS
  // Hosted builds only (C++ exceptions; TSR_RT_FREESTANDING builds have create_in).
  // p (in): every parameter (tsr_rt_params.hpp, made from the schema; Params{} is the paper's
  // scenario). Throws std::invalid_argument with validate()'s message when p is unusable,
  // std::bad_alloc if its one heap block (every buffer, see memory_bytes) cannot be allocated.
  explicit Controller(const Params& p);
  // The same controller with every buffer laid out in `arena` (in/out: advanced past them),
  // which must outlive it: no allocation. p is validated before anything is laid out. Throws
  // std::invalid_argument for unusable parameters, std::length_error if the arena is too small
  // (use required_bytes).
  Controller(const Params& p, Arena& arena);
  // Bytes Controller(p, arena) takes (see required_bytes(ValidParams)); throws
  // std::invalid_argument as the constructor does.
  static std::size_t required_bytes(const Params& p);
#endif
  // The controller from parameters validated once already (p, in), not checked again, with
  // every buffer laid out in `arena` (in/out: advanced past them), which must outlive it.
  // Allocates nothing and throws nothing: when the instance cannot work, build_error() says
  // why and the instance must not be used. In a sizing Arena it counts the bytes only, without
  // solving the terminal Riccati equation (required_bytes is built on this).
  Controller(const ValidParams& p, Arena& arena) noexcept;
  // The buffers point into one block: an instance is neither copied nor moved.
  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;

  // The non-throwing way to make a controller, for builds with or without exceptions:
  // validates p (in), then lays out the object itself and every buffer in `arena` (in/out,
  // at a multiple of Arena::kAlignment; it must outlive the instance; size it with
  // create_bytes). Returns the instance, or nullptr with the reason in msg (out, may be null,
  // NUL-terminated, at most len bytes) and, for a refused p, its kind in *kind (out, may be
  // null; Refusal::kNone when p was accepted but the arena or the Riccati equation failed).
  // Allocates nothing. End the instance with its destructor (c->~Controller()), then reuse
  // or free the arena's block.
  static Controller* create_in(const Params& p, Arena& arena, char* msg, std::size_t len,
                               Refusal* kind = nullptr) noexcept;
  // Bytes create_in takes for p (in): the object and its buffers, padding included; 0 if
  // validate() refuses p. Allocates nothing.
  static std::size_t create_bytes(const Params& p) noexcept;

  // Bytes Controller(p, arena) takes from an arena whose use so far is a multiple of
  // Arena::kAlignment, padding included (the object itself not included), for p (in) already
  // validated. The terminal Riccati equation sizes nothing and is not solved here: a
  // terminal_riccati set without a usable solution has a size, and the build refuses it.
  // Allocates nothing.
  static std::size_t required_bytes(const ValidParams& p) noexcept;

  // BuildError::kNone when this instance works; otherwise why not, and to_string() says it
  // in words.
  BuildError build_error() const noexcept { return build_error_; }

  // The parameters in use: as given, with T and sigma_eq as the last set_tension (and, with
  // adaptive, the estimator) left them. J and C stay the nominal ones given: the model's are
  // inertia_estimate() and capture_point_estimate().
  const Params& params() const noexcept { return p_; }

  // The inertia [kg m^2, body frame, about the CoM] and the capture point [m, body frame] the
  // model uses: Params::J and C, or with adaptive the estimator's guarded estimate.
  const Mat3& inertia_estimate() const noexcept { return p_.adaptive ? estimator_.inertia() : p_.J; }
  const Vec3& capture_point_estimate() const noexcept { return p_.adaptive ? estimator_.capture_point() : p_.C; }
  // The estimator itself (counts, covariance, the unguarded least-squares estimate); it stays
  // at the nominal values unless adaptive.
  const InertiaEstimator& estimator() const noexcept { return estimator_; }

  // Forget the plan; u_prev is the control applied before the first step (clipped to bounds).
  // With adaptive, the estimate returns to the nominal J and C (and sigma_eq to the nearest
  // equilibrium of the nominal lever arm).
  void reset(const Vec4& u_prev = Vec4::Zero()) noexcept;

  // Linearise along the shifted plan and build the QP path's QP. Needs no measurement. With adaptive, first
  // the estimator update of the interval the last feedback closed (its time is counted in
  // info->prepare_time); an interval whose prepare() is skipped is not used.
  Status prepare(StepInfo* info = nullptr) noexcept;

  // sigma: MRP of the body relative to LVLH; omega: body rate [rad/s]. Writes u (in bounds).
  Status feedback(const Vec3& sigma, const Vec3& omega, Vec4& u, StepInfo& info) noexcept;

  // feedback() then prepare() for the next sample.
  Status step(const Vec3& sigma, const Vec3& omega, Vec4& u, StepInfo& info) noexcept;

  // A sample with no navigation: the controller flies its own prediction, the state the
  // model gives from the last sample under the control applied since (prepare()'s), as if it
  // had been measured: Status::kPredicted when the QP is optimal (else that QP's status), for
  // up to max_predicted_samples in a row; past them, or with nothing to predict from (no
  // good measurement since construction, reset() or an invalid one), the safe control and
  // kNavigationLost, and the plan starts afresh at the next measurement. info.predicted counts
  // the samples in a row. A predicted sample gives the estimator no interval. Writes u (in
  // bounds and the TM rate limit). Allocates nothing.
  Status feedback_predicted(Vec4& u, StepInfo& info) noexcept;
  // feedback_predicted() then prepare() for the next sample.
  Status step_predicted(Vec4& u, StepInfo& info) noexcept;

  // New tension measurement (LVLH). The next feedback re-linearises with it; see
  // Params::follow_tension and slack_tension. Non-finite T is ignored (returns false).
  bool set_tension(const Vec3& T) noexcept;
  // A tension measurement (LVLH [N]) as a sampled loop gives one every sample: set_tension
  // when it differs from params().T, nothing otherwise (so an unchanged tension costs no
  // re-linearisation). Returns false, changing nothing, if T is not finite.
  bool measure_tension(const Vec3& T) noexcept;
  // New bounds on u = [dl, tau_x, tau_y, tau_z], from the next feedback on (it re-linearises):
  // an actuator lost (lower = upper = 0 on a thrust axis), derated, or stuck (lower = upper).
  // Validated as create validates dl_min, dl_max, tau_min and tau_max: the parameters as given
  // at construction with these bounds, the same rules and refusal kinds; params() then carries
  // them. The last applied control moves into the new box (an actuator is where its bounds
  // say it is), so the TM rate rows stay feasible. The plan, the warm start, the tension state
  // and the estimate are kept.
  // lower, upper (in): the bounds [m, N m x3]. msg (out, may be null), len (in): the refusal's
  // message, as validate(). kind (out, may be null): Refusal::kNone on success.
  // Returns false and changes nothing if refused. Allocates nothing.
  bool set_bounds(const Vec4& lower, const Vec4& upper, char* msg, std::size_t len,
                  Refusal* kind = nullptr) noexcept;
  const Vec3& sigma_eq() const noexcept { return p_.sigma_eq; }
  bool slack() const noexcept { return tension_.slack(); }

  // Error state of Eq. 4 in the |sigma_e| <= 1 set.
  Vec6 error_state(const Vec3& sigma, const Vec3& omega) const noexcept;

  // The plan for the coming samples: after feedback() it is already shifted, so plan(0) is
  // the move planned for the next sample (u(1) of the last solution; the last move repeats).
  const Vec4& plan(int k) const noexcept { return ubar_[static_cast<size_t>(k)]; }
  const Vec4& previous_control() const noexcept { return u_prev_; }

  // The state trajectory of the last feedback()'s solution, like acados' get(stage, "x"):
  // x[0] the measured error state [sigma_e, omega_e] of Eq. 4, x[k+1] the model's step (m RK4
  // substeps, the current parameters) from x[k] under the applied control (k = 0) and the rest
  // of that solution (k >= 1), each attitude in the |sigma_e| <= 1 set.
  // x (out): N + 1 states. Returns false and writes nothing before the first good feedback
  // (after construction, reset() or an invalid measurement). Allocates nothing. Uses the
  // model's workspace (hence not const): call it between control steps, not during one.
  bool predicted_states(Vec6* x) noexcept;

  // The QP path in use: 1 dense condensed, 2 stagewise (qp_path resolved for this N).
  int qp_path() const noexcept { return qp_path_; }

  // Stagewise path only (empty on the dense path): the QP solved by the last feedback(), valid
  // until the next prepare(); its solution is what the controller used. For replaying a
  // step's QP (tsr_rt._core.Controller.stagewise_qp) and checks.
  const StagewiseQpData& stagewise_qp() const noexcept { return stagewise_qp_.data(); }

  // Dense path only (null on the stagewise path):
  // the QP solved by the last feedback(), valid until the next prepare(): minimise
  // 1/2 z'Hz + g'z s.t. lb <= z <= ub, z = control corrections (4N, stacked u(0..N-1)),
  // H column-major 4N x 4N. z is the solution the controller used. For benchmarks and checks.
  int qp_size() const noexcept { return n_; }
  const Real* qp_hessian() const noexcept { return condensed_qp_.hessian(); }
  const Real* qp_gradient() const noexcept { return condensed_qp_.gradient(); }
  const Real* qp_lower() const noexcept { return condensed_qp_.lower(); }
  const Real* qp_upper() const noexcept { return condensed_qp_.upper(); }
  const Real* qp_solution() const noexcept { return dz_.data(); }

  // Terminal weight from the discrete Riccati equation (zero unless terminal_riccati).
  const Mat66& riccati_weight() const noexcept { return P_riccati_; }

  // Snapshot and restore (snapshot.cpp), for a processor reset: everything the next controls
  // depend on (the plan, the warm starts, the prepared QP, the tension state, the estimator,
  // the bounds in use), as the instance's own bytes with a header and a CRC-32. A snapshot is
  // tied to the format version, the library version, the parameter layout, the parameters the
  // instance was created with, and its size. Restored into an instance created with the same
  // parameters (anywhere in memory), it gives bit-identical controls to the uninterrupted one
  // from the next call on. None allocates.
  // Bytes snapshot() writes.
  std::size_t snapshot_size() const noexcept;
  // out (out): snapshot_size() bytes or more at any alignment; size (in): bytes at out.
  // Returns false, writing nothing, if size is too small.
  bool snapshot(void* out, std::size_t size) const noexcept;
  // in (in): a snapshot of size bytes. msg (out, may be null), len (in): why it is refused.
  // Returns false and changes nothing if the snapshot is truncated, corrupt (CRC), of another
  // format or library version, another parameter layout, other parameters or another size.
  bool restore(const void* in, std::size_t size, char* msg, std::size_t len) noexcept;

  // Bytes this instance occupies: the object plus every buffer it laid out at construction
  // (in its own heap block or the caller's arena), alignment padding included.
  std::size_t memory_bytes() const noexcept;

 private:
  Controller(const ValidParams& p, Arena* arena) noexcept(!TSR_RT_EXCEPTIONS);
  void layout(Arena& arena) noexcept;
  void linearize(const Vec6& x0) noexcept;
  // The QP path in use (the one place that picks it): f(condensed_qp_) or f(stagewise_qp_).
  template <class F>
  decltype(auto) with_qp(F&& f) noexcept {
    return qp_path_ == 2 ? f(stagewise_qp_) : f(condensed_qp_);
  }
  OcpView ocp() const noexcept;  // the linearised OCP as it is now, for the QP path
  void build_qp() noexcept;      // the path's QP from the linearisation
  Vec4 clip(const Vec4& u) const noexcept;
  Vec4 clip_output(const Vec4& u) const noexcept;  // bounds and the TM rate limit vs u_prev
  // track_equilibrium_set: move sigma_eq to the point of the circle nearest to the attitude
  // sigma (MRP LVLH -> body), and the model with it. The error model is the same at every
  // point of the circle (it sees the tension only through R(sigma_eq) T, which they share), so
  // a prepared linearisation stays valid once its states are re-expressed.
  void retarget(const Vec3& sigma) noexcept;
  bool solve_riccati(Mat66& P) noexcept;  // the terminal Riccati equation on the model as it is
  void stage_weight() noexcept;           // Q_ (set tracking: the twist scaled)
  void terminal_weights() noexcept;       // P_, PN_ and x_last_free_ from the options
  ModelParams model_params_now() const noexcept;  // p_ with the estimate's J and C
  void apply_estimate() noexcept;  // the model, the tracker's arm and sigma_eq follow the estimate
  Vec4 safe_control() const noexcept;
  void drop_plan(Vec4& u) noexcept;  // u = safe control; the plan and warm start start afresh
  void age_tension(StepInfo& info) noexcept;  // info's tension age and staleness; one sample older
  void relocate(std::ptrdiff_t delta) noexcept;  // every pointer into the buffers, moved by delta
  Status control_at(const Vec6& x0, Vec4& u, StepInfo& info) noexcept;  // QP(s) at x0 and the output
  Real predicted_cost(const Vec6& x0) noexcept;

  Params p_;
  Mat44 R_, S_;         // blockdiag(R_l, R_tau) and blockdiag(S_l, S_tau)
  Vec4 u_min_, u_max_;  // [dl_min, tau_min] and [dl_max, tau_max]
  Vec3 T_given_, sigma_eq_given_;  // as constructed: set_bounds validates against them
  std::uint32_t params_hash_ = 0;  // of the parameters as constructed: a snapshot must match it
  Model model_;
  int n_;  // QP size 4N
  Mat66 Q_;   // the stage weight in use: Q, or with track_equilibrium_set Q with its twist
              // direction scaled by set_twist_weight
  Mat66 P_;   // terminal weight on x(N) (terminal options)
  Mat66 PN_;  // everything weighting x(N): P_, plus Q when stage_from_one
  Mat66 P_riccati_ = Mat66::Zero();
  bool x_last_free_ = false;  // no weight on x(N): its linearisation is not needed
  int rows_ = 0;  // general QP rows: the TM rate limit, one per stage, when enabled
  int qp_path_ = 1;  // the QP path: 1 condensed, 2 stagewise (Params::qp_path resolved for N)
#if TSR_RT_EXCEPTIONS
  HeapBlock owned_;              // every buffer below, unless they live in a caller's arena
#endif
  BuildError build_error_ = BuildError::kNone;
  std::size_t buffer_bytes_ = 0;  // bytes of the layout below (the QP's included)
  unsigned char* buffers_ = nullptr;  // where that layout starts: [buffers_, + buffer_bytes_)
  CondensedOcpQp condensed_qp_;  // the QP paths: only the one in use is laid out
  StagewiseOcpQp stagewise_qp_;
  // Trajectory and linearisation (laid out at construction).
  Span<Vec6> xbar_;   // N+1
  Span<Vec4> ubar_;   // N
  Span<Mat66> A_;     // N
  Span<Mat64> B_;     // N
  Span<Real> dz_;   // 4N: the last QP's correction of the plan
  Vec4 u_prev_ = Vec4::Zero();
  Vec6 x_last_ = Vec6::Zero();
  bool have_last_ = false;
  TensionTracker tension_;   // the equilibrium and slack state as the tension changes
  InertiaEstimator estimator_;  // adaptive: the estimate of J and C
  IntervalData interval_;       // adaptive: the interval the last feedback closed
  bool interval_pending_ = false;
  Vec3 meas_sigma_ = Vec3::Zero(), meas_omega_ = Vec3::Zero(), meas_T_ = Vec3::Zero();  // last good measurement
  bool prepared_ = false;
  int predicted_run_ = 0;  // samples in a row without a measurement (capped at kMaxPredictedRun)
  int tension_age_ = 0;    // samples since the last tension measurement (capped likewise)
  static constexpr int kMaxPredictedRun = 1 << 30;
};

}  // namespace tsr_rt
