// The batch closed loop: controller, plant and recording over a whole run in C++, with no
// call back into the caller per sample. What the simulator runs when no per-sample hook is
// given (python/tsr_rt/sim/simulate.py); the measurement noise comes in as arrays.
#pragma once

#include <memory>
#include <vector>

#include "tsr_rt/controller.hpp"
#include "tsr_rt/plant.hpp"
#include "tsr_rt/types.hpp"

namespace tsr_rt {

// What drives a run of `samples` control samples (K). Every array is caller-owned, row-major,
// and read only; nullptr switches the feature off.
struct ClosedLoopInput {
  int samples = 0;                // K >= 0
  Vec3d sigma0 = Vec3d::Zero();   // initial MRP LVLH -> body
  Vec3d omega0 = Vec3d::Zero();   // initial body rate [rad/s]
  // K * substeps * 3: the true tension held over each plant substep, LVLH [N]; nullptr: the
  // plant's constant PlantParams::T.
  const double* plant_tension = nullptr;
  // K * 3: the tension measurement of each sample, LVLH [N], given to
  // Controller::set_tension before the step whenever it differs from the controller's current
  // T; nullptr: the controller is never given a tension.
  const double* measured_tension = nullptr;
  // K * 3: navigation attitude error, an MRP: the controller sees shortest(compose(noise_k,
  // sigma_k)); nullptr: the true sigma.
  const double* sigma_noise = nullptr;
  // K * 3: navigation rate error [rad/s] added to the true omega; nullptr: the true omega.
  const double* omega_noise = nullptr;
};

// Where the run is recorded: caller-owned arrays of K rows (row-major); none may be nullptr
// but end_state.
struct ClosedLoopRecord {
  double* sigma = nullptr;          // K x 3: true MRP at each sample
  double* omega = nullptr;          // K x 3: true body rate at each sample [rad/s]
  double* u = nullptr;              // K x 4: control applied after the sample
  double* sigma_eq = nullptr;       // K x 3: the controller's equilibrium after its step
  double* prepare_time = nullptr;   // K: StepInfo::prepare_time [s]
  double* feedback_time = nullptr;  // K: StepInfo::feedback_time [s]
  double* cost = nullptr;           // K: StepInfo::cost
  int* status = nullptr;            // K: StepInfo::status
  int* qp_iterations = nullptr;     // K: StepInfo::qp_iterations
  bool* slack = nullptr;            // K: StepInfo::slack
  // 6, optional (nullptr: not written): the true [sigma, omega] where the run ended, after the
  // last sample's advance (or at the sample where it stopped): a next run's sigma0, omega0, so
  // that a run in chunks is the same run.
  double* end_state = nullptr;
};

// Arrays for a ClosedLoopRecord of K rows, owned: allocated at construction (and only there).
class ClosedLoopStorage {
 public:
  // samples (in): K >= 0, the rows of every array. Throws std::bad_alloc if memory runs out.
  explicit ClosedLoopStorage(int samples);
  // The record pointing into these arrays (valid while this object lives).
  ClosedLoopRecord record() noexcept;

  std::vector<double> sigma, omega, u, sigma_eq, prepare_time, feedback_time, cost;  // as ClosedLoopRecord
  std::vector<int> status, qp_iterations;
  std::unique_ptr<bool[]> slack;  // K (not std::vector<bool>: ClosedLoopRecord needs a bool*)
};

// Runs the loop: at each sample k the controller steps on the measurement of the true state
// (with the noise of `in`), the control is recorded and the plant advances one sample with it
// held. controller (in/out): stepped K times from its current state (the caller resets it if
// needed); plant (in/out): integrates, counting its shadow-set switches; in (in): the run;
// out (out): rows 0 .. return value - 1 are written. Returns K, or the first sample whose
// measurement (sigma, omega or tension) is not finite, where the run stops before stepping.
// Allocates nothing.
int run_closed_loop(Controller& controller, Plant& plant, const ClosedLoopInput& in,
                    const ClosedLoopRecord& out) noexcept;

}  // namespace tsr_rt
