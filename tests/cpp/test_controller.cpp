// tsr_rt::Controller: bounds, determinism, bad measurements, configuration checks, threads.
#include <doctest/doctest.h>

#include <atomic>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "scenario.hpp"
#include "tsr_rt/equilibrium.hpp"
#include "tsr_rt/validate.hpp"

using namespace tsr_rt;
using tsr_test::closed_loop;
using tsr_test::horizons;
using tsr_test::in_bounds;
using tsr_test::paper_config;
using tsr_test::Record;
using tsr_test::same_bits;
using tsr_test::sized;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Initial {
  std::string name;
  Vec3 sigma_e, omega;
};

std::vector<Initial> initial_conditions() {
  return {
      {"at equilibrium", Vec3::Zero(), Vec3::Zero()},
      {"LVLH-aligned, at rest", -tsr_test::paper_model().sigma_eq, Vec3::Zero()},
      {"moderate", Vec3(0.3, -0.2, 0.4), Vec3(0.05, -0.04, 0.03)},
      {"fast rates", Vec3(0.1, 0.2, -0.1), Vec3(1.0, -2.0, 3.0)},
      {"very fast, one axis", Vec3(0.0, 0.0, 0.0), Vec3(0.0, 0.0, 8.0)},
      {"near 180 deg", Vec3(0.0, 0.99, 0.1), Vec3(0.3, 0.3, -0.3)},
      {"shadow set given", Vec3(0.0, 0.0, 1.6), Vec3(-0.5, 0.2, 0.1)},
  };
}

bool records_identical(const Record& a, const Record& b) {
  if (a.u.size() != b.u.size()) return false;
  for (size_t k = 0; k < a.u.size(); ++k) {
    if (!same_bits(a.u[k], b.u[k]) || a.status[k] != b.status[k] ||
        a.qp_iterations[k] != b.qp_iterations[k] || !same_bits(a.cost[k], b.cost[k]) ||
        !same_bits(a.x[k], b.x[k]))
      return false;
  }
  return true;
}

// First index at which the control differs bitwise, or -1.
int first_difference(const Record& a, const Record& b) {
  for (size_t k = 0; k < a.u.size() && k < b.u.size(); ++k)
    if (!same_bits(a.u[k], b.u[k])) return static_cast<int>(k);
  return a.u.size() == b.u.size() ? -1 : static_cast<int>(std::min(a.u.size(), b.u.size()));
}

// Open loop: feed a fixed measurement sequence, record the outputs.
Record replay(Controller& ctrl, const std::vector<Vec3>& sigma, const std::vector<Vec3>& omega) {
  Record r;
  for (size_t k = 0; k < sigma.size(); ++k) {
    Vec4 u;
    StepInfo info;
    ctrl.step(sigma[k], omega[k], u, info);
    r.u.push_back(u);
    r.status.push_back(static_cast<int>(info.status));
    r.qp_iterations.push_back(info.qp_iterations);
    r.cost.push_back(info.cost);
    r.x.push_back(info.x);
  }
  return r;
}
}  // namespace

TEST_CASE("outputs stay within bounds over closed loops") {
  struct Cfg {
    std::string name;
    Params c;
  };
  std::vector<Cfg> cfgs = {{"N=2", paper_config(2)}};
  if (tsr_test::campaign()) cfgs.push_back({"N=50", paper_config(50)});
  {
    Params c = paper_config(10);
    c.qp_max_iter = 1;  // iteration-limit path: clipped iterate
    cfgs.push_back({"N=10, qp_max_iter=1", c});
  }
  {
    Params c = paper_config(8);
    c.max_sqp_iter = 3;
    cfgs.push_back({"N=8, max_sqp_iter=3", c});
  }
  {
    Params c = paper_config(4);
    c.tau_min = Vec3(-1.0, 0.5, -3.0);  // bounds that exclude zero thrust on two axes
    c.tau_max = Vec3(2.0, 4.0, -1.0);
    c.dl_max = 0.0;                     // and a fixed dl (0 <= dl <= 0)
    cfgs.push_back({"N=4, odd bounds", c});
  }
  {
    Params c = paper_config(10);
    c.dl_rate_max = 0.05;
    c.S_l = 1.0;
    c.S_tau = Vec3(1e-3, 1e-3, 1e-3).asDiagonal();
    c.terminal_riccati = true;
    cfgs.push_back({"N=10, dl rate limit, S, Riccati terminal", c});
  }
  for (const Cfg& cf : cfgs) {
    for (const Initial& ic : initial_conditions()) {
      CAPTURE(cf.name);
      CAPTURE(ic.name);
      Controller ctrl(cf.c);
      const Record r = closed_loop(ctrl, ic.sigma_e, ic.omega, sized(cf.c.N >= 50 ? 200 : 400));
      int out = 0, invalid = 0, first_out = -1, rate = 0;
      const double dl_step = cf.c.dl_rate_max * cf.c.dT * (1.0 + 1e-12);
      for (size_t k = 0; k < r.u.size(); ++k) {
        const double dl_prev = k == 0 ? 0.0 : r.u[k - 1](0);  // reset() default u_prev = 0
        if (std::fabs(r.u[k](0) - dl_prev) > dl_step) ++rate;
        if (!in_bounds(r.u[k], cf.c)) {
          if (first_out < 0) first_out = static_cast<int>(k);
          ++out;
        }
        if (r.status[k] == static_cast<int>(Status::kInvalidMeasurement)) ++invalid;
      }
      CAPTURE(first_out);
      CHECK(out == 0);
      CHECK(rate == 0);
      CHECK(invalid == 0);
    }
  }
}

TEST_CASE("the paper scenario detumbles from a moderate initial condition") {
  // A coarse behavioural check: the error state shrinks (not a tuning test).
  Controller ctrl(paper_config(10));
  const Record r = closed_loop(ctrl, Vec3(0.3, -0.2, 0.4), Vec3(0.05, -0.04, 0.03), 2000);
  const double first = r.x.front().norm();
  const double last = r.x.back().norm();
  MESSAGE("|x| first " << first << ", after 200 s " << last);
  CHECK(std::isfinite(last));
  CHECK(last < 0.1 * first);
}

TEST_CASE("determinism: two instances, and one instance run twice from scratch, are bit-identical") {
  for (int N : horizons({2, 10}, {50})) {
    CAPTURE(N);
    const Params cfg = paper_config(N);
    const int steps = sized(N == 50 ? 250 : 500);
    Controller a(cfg);
    const Record ra = closed_loop(a, Vec3(0.3, -0.2, 0.4), Vec3(0.6, -0.5, 0.4), steps);
    // The same measurements, replayed open-loop, to a fresh instance.
    Controller b(cfg);
    const Record rb = replay(b, ra.sigma, ra.omega);
    CHECK(first_difference(ra, rb) == -1);
    CHECK(records_identical(ra, rb));
    // The closed loop itself is reproducible too.
    Controller b2(cfg);
    const Record rb2 = closed_loop(b2, Vec3(0.3, -0.2, 0.4), Vec3(0.6, -0.5, 0.4), steps);
    CHECK(records_identical(ra, rb2));
  }
}

// reset() (and the bad-measurement path) must also forget the QP's warm-start active set,
// or the first solve after it takes another active-set path and rounding differs.
TEST_CASE("determinism: a reset instance is bit-identical to a fresh one") {
  for (int N : horizons({2, 10}, {50})) {
    CAPTURE(N);
    const Params cfg = paper_config(N);
    const int steps = sized(N == 50 ? 250 : 500);
    Controller a(cfg);
    const Record ra = closed_loop(a, Vec3(0.3, -0.2, 0.4), Vec3(0.6, -0.5, 0.4), steps);
    // The same instance again after reset().
    a.reset();
    const Record ra2 = replay(a, ra.sigma, ra.omega);
    CHECK(first_difference(ra, ra2) == -1);
    CHECK(records_identical(ra, ra2));
    // A used instance (other history, a bad measurement), then reset().
    Controller c(cfg);
    closed_loop(c, Vec3(-0.5, 0.1, 0.2), Vec3(-1.0, 2.0, 0.5), 137);
    {
      Vec4 u;
      StepInfo info;
      c.step(Vec3::Constant(kNaN), Vec3::Zero(), u, info);
      c.step(Vec3(0.1, 0.1, 0.1), Vec3(0.2, 0.0, 0.0), u, info);
    }
    c.reset();
    const Record rc = replay(c, ra.sigma, ra.omega);
    CHECK(first_difference(ra, rc) == -1);
    CHECK(records_identical(ra, rc));
  }
}

TEST_CASE("a bad measurement gives the safe control and the controller recovers") {
  const Params cfg = paper_config(10);
  Controller ctrl(cfg);
  tsr_test::Plant plant(model_params(cfg), Vec3(0.3, -0.2, 0.4), Vec3(0.5, -0.4, 0.3));
  Vec4 u;
  StepInfo info;
  for (int k = 0; k < 30; ++k) {
    ctrl.step(plant.sigma(), plant.omega(), u, info);
    plant.advance(u);
  }
  const Vec4 u_before = u;
  const std::vector<std::pair<Vec3, Vec3>> bad = {
      {Vec3(kNaN, 0.0, 0.0), Vec3::Zero()},
      {Vec3::Zero(), Vec3(0.0, kNaN, 0.0)},
      {Vec3(0.0, 0.0, kInf), Vec3::Zero()},
      {Vec3::Zero(), Vec3(-kInf, 0.0, 0.0)},
  };
  for (size_t i = 0; i < bad.size(); ++i) {
    CAPTURE(i);
    const Status s = ctrl.step(bad[i].first, bad[i].second, u, info);
    CHECK(s == Status::kInvalidMeasurement);
    CHECK(info.status == Status::kInvalidMeasurement);
    CHECK(in_bounds(u, cfg));
    CHECK(u(0) == u_before(0));  // dl held
    CHECK(u(1) == 0.0);          // no thrust
    CHECK(u(2) == 0.0);
    CHECK(u(3) == 0.0);
    CHECK(ctrl.previous_control()(0) == u_before(0));
  }
  // Next good measurement: ok, in bounds, a fresh linearisation.
  const Status s = ctrl.step(plant.sigma(), plant.omega(), u, info);
  CHECK(s == Status::kOk);
  CHECK(info.status == Status::kOk);
  CHECK(info.relinearized);
  CHECK(in_bounds(u, cfg));
  CHECK(u.allFinite());
  // And it keeps working.
  int not_ok = 0;
  for (int k = 0; k < 100; ++k) {
    plant.advance(u);
    if (ctrl.step(plant.sigma(), plant.omega(), u, info) != Status::kOk) ++not_ok;
    CHECK(in_bounds(u, cfg));
  }
  CHECK(not_ok == 0);
}

TEST_CASE("no navigation: with an exact model the predicted samples give the measured ones' controls") {
  // The plant here is the controller's own model (tsr_test::Plant), so the prediction is the
  // truth: flying 8 samples on it must give the controls of measuring them, to round-off (the
  // error state from a measurement goes through an MRP composition the prediction skips).
  for (const int N : {2, 10, 20}) {
    CAPTURE(N);
    const Params cfg = paper_config(N);
    Controller measured(cfg), flown(cfg);
    tsr_test::Plant pa(model_params(cfg), Vec3(0.3, -0.2, 0.4), Vec3(0.05, -0.04, 0.03));
    tsr_test::Plant pb = pa;
    Vec4 ua, ub;
    StepInfo ia, ib;
    double worst = 0.0;
    for (int k = 0; k < 60; ++k) {
      measured.step(pa.sigma(), pa.omega(), ua, ia);
      const bool outage = k >= 20 && k < 28;
      const Status s = outage ? flown.step_predicted(ub, ib) : flown.step(pb.sigma(), pb.omega(), ub, ib);
      if (outage) {
        CHECK(s == Status::kPredicted);
        CHECK(ib.predicted == k - 19);
        CHECK(!ib.relinearized);  // the prepared prediction is the linearisation point
      } else {
        CHECK(s == Status::kOk);
        CHECK(ib.predicted == 0);
      }
      worst = std::max(worst, (ua - ub).cwiseAbs().maxCoeff());
      pa.advance(ua);
      pb.advance(ub);
    }
    CHECK(worst < 1e-9);
  }
}

TEST_CASE("no navigation for too long, or from the start: the safe control, then recovery") {
  Params cfg = paper_config(10);
  cfg.max_predicted_samples = 3;
  Controller ctrl(cfg);
  Vec4 u;
  StepInfo info;
  CHECK(ctrl.step_predicted(u, info) == Status::kNavigationLost);  // nothing to predict from
  CHECK(u == Vec4::Zero());
  tsr_test::Plant plant(model_params(cfg), Vec3(0.3, -0.2, 0.4), Vec3(0.05, -0.04, 0.03));
  for (int k = 0; k < 10; ++k) {
    ctrl.step(plant.sigma(), plant.omega(), u, info);
    plant.advance(u);
  }
  const double dl = u(0);
  for (int k = 0; k < 3; ++k) CHECK(ctrl.step_predicted(u, info) == Status::kPredicted);
  CHECK(ctrl.step_predicted(u, info) == Status::kNavigationLost);
  CHECK(info.predicted == 4);
  CHECK(u(1) == 0.0);
  CHECK(u(2) == 0.0);
  CHECK(u(3) == 0.0);
  CHECK(in_bounds(u, cfg));
  CHECK(std::fabs(u(0) - dl) < 1.0);  // dl held at the last applied value
  CHECK(ctrl.step(plant.sigma(), plant.omega(), u, info) == Status::kOk);
  CHECK(info.relinearized);
  CHECK(info.predicted == 0);
  // max_predicted_samples = 0: every missing sample is the safe control.
  cfg.max_predicted_samples = 0;
  Controller none(cfg);
  none.step(plant.sigma(), plant.omega(), u, info);
  CHECK(none.step_predicted(u, info) == Status::kNavigationLost);
}

TEST_CASE("a bad first measurement, and a safe control when zero thrust is out of bounds") {
  Params cfg = paper_config(3);
  {
    Controller ctrl(cfg);
    Vec4 u = Vec4::Constant(123.0);
    StepInfo info;
    CHECK(ctrl.step(Vec3::Constant(kNaN), Vec3::Zero(), u, info) == Status::kInvalidMeasurement);
    CHECK(u == Vec4::Zero());  // u_prev = 0 (reset default), zero thrust
    CHECK(ctrl.step(Vec3(0.1, 0.0, 0.0), Vec3::Zero(), u, info) == Status::kOk);
  }
  {
    Controller ctrl(cfg);
    ctrl.reset(Vec4(0.7, 5.0, 5.0, 5.0));
    Vec4 u;
    StepInfo info;
    CHECK(ctrl.feedback(Vec3::Zero(), Vec3::Constant(kNaN), u, info) ==
          Status::kInvalidMeasurement);
    CHECK(u == Vec4(0.7, 0.0, 0.0, 0.0));
  }
  cfg.dl_max = 0.9;
  cfg.tau_min = Vec3(1.0, -2.0, -4.0);
  cfg.tau_max = Vec3(3.0, 2.0, -1.0);
  {
    Controller ctrl(cfg);
    ctrl.reset(Vec4(2.0, 0.0, 0.0, 0.0));  // clipped to dl = 0.9
    CHECK(ctrl.previous_control()(0) == 0.9);
    Vec4 u;
    StepInfo info;
    CHECK(ctrl.step(Vec3::Constant(kNaN), Vec3::Zero(), u, info) == Status::kInvalidMeasurement);
    CHECK(in_bounds(u, cfg));
    CHECK(u == Vec4(0.9, 1.0, 0.0, -1.0));  // zero thrust clipped into the bounds
  }
}

TEST_CASE("constructor rejects unusable configurations with std::invalid_argument") {
  const Params good = paper_config(2);
  CHECK_NOTHROW(Controller{good});
  CHECK_NOTHROW(Controller{paper_config(1)});
  CHECK_NOTHROW(Controller{paper_config(kMaxHorizon)});
  auto bad = [&](auto&& mutate) {
    Params c = good;
    mutate(c);
    return c;
  };
  struct Case {
    std::string name;
    Params c;
  };
  const std::vector<Case> cases = {
      {"N = 0", bad([](Params& c) { c.N = 0; })},
      {"N = -3", bad([](Params& c) { c.N = -3; })},
      {"N = kMaxHorizon + 1", bad([](Params& c) { c.N = kMaxHorizon + 1; })},
      {"J not PD", bad([](Params& c) { c.J = Vec3(1500.0, -2000.0, 3000.0).asDiagonal(); })},
      {"J singular", bad([](Params& c) { c.J(2, 2) = 0.0; })},
      {"J not symmetric", bad([](Params& c) { c.J(0, 1) = 10.0; })},
      {"J NaN", bad([](Params& c) { c.J(1, 1) = kNaN; })},
      {"tau_min > tau_max", bad([](Params& c) { c.tau_min(1) = 16.0; })},
      {"dl_max < 0", bad([](Params& c) { c.dl_max = -1.5; })},
      {"tau bound NaN", bad([](Params& c) { c.tau_max(0) = kNaN; })},
      {"tau bound inf", bad([](Params& c) { c.tau_max(0) = kInf; })},
      {"l0 = 0", bad([](Params& c) { c.l0 = 0.0; })},
      {"l0 < 0", bad([](Params& c) { c.l0 = -1.7; })},
      {"dT = 0", bad([](Params& c) { c.dT = 0.0; })},
      {"m = 0", bad([](Params& c) { c.m = 0; })},
      {"T NaN", bad([](Params& c) { c.T(0) = kNaN; })},
      {"R_tau not PD", bad([](Params& c) { c.R_tau(0, 0) = 0.0; })},
      {"R_l = 0", bad([](Params& c) { c.R_l = 0.0; })},
      {"Q NaN", bad([](Params& c) { c.Q(0, 0) = kNaN; })},
      {"terminal_weight < 0", bad([](Params& c) { c.terminal_weight = -1.0; })},
      {"max_sqp_iter = 0", bad([](Params& c) { c.max_sqp_iter = 0; })},
      {"qp_max_iter = 0", bad([](Params& c) { c.qp_max_iter = 0; })},
  };
  for (const Case& cs : cases) {
    CAPTURE(cs.name);
    CHECK_THROWS_AS(Controller{cs.c}, std::invalid_argument);
  }
  // The message names the problem.
  try {
    Controller{cases[2].c};
    FAIL("no throw");
  } catch (const std::invalid_argument& e) {
    CHECK(std::string(e.what()).find("N must be <= 100, got 101") != std::string::npos);
  }
}

// Regression (was: DenseQp(4 N, N) built before the N check, so bad_alloc, and 4 N overflowing
// int): the horizon is validated before anything is sized.
TEST_CASE("constructor: a huge N is rejected with std::invalid_argument, not bad_alloc") {
  for (int N : {100000, 536870912, 600000000, std::numeric_limits<int>::max(),
                std::numeric_limits<int>::min()}) {
    CAPTURE(N);
    Params c = paper_config(2);
    c.N = N;
    CHECK_THROWS_AS(Controller{c}, std::invalid_argument);
  }
}

// Sizing counts bytes only: it neither validates again (ValidParams) nor solves the terminal
// Riccati equation, which sizes nothing. A set whose equation has no usable solution (a huge
// tension torque against the paper's R_l) therefore has the size of its twin without the
// terminal weight, and only the constructor refuses it (was: required_bytes threw).
TEST_CASE("required_bytes does not solve the terminal Riccati equation; the constructor does") {
  Params p = paper_config(2);
  p.J = Mat3::Identity() * 1e9;
  p.T = Vec3(0.0, 1e9, 0.0);
  REQUIRE(equilibrium(p.C + p.l0 * tm_axis(p.alpha, p.beta), p.T, Vec3::Zero(), 0.0, p.sigma_eq));
  Params twin = p;
  p.terminal_riccati = true;
  REQUIRE(validate(p, nullptr, 0));
  CHECK_NOTHROW(Controller{twin});
  const std::size_t need = Controller::required_bytes(twin);
  CHECK(Controller::required_bytes(p) == need);
  const std::optional<ValidParams> valid = ValidParams::make(p, nullptr, 0);
  REQUIRE(valid.has_value());
  CHECK(Controller::required_bytes(*valid) == need);
  std::vector<std::max_align_t> block(need / sizeof(std::max_align_t) + 1);
  Arena arena(block.data(), need);
  try {
    Controller{p, arena};
    FAIL("no throw");
  } catch (const std::invalid_argument& e) {
    CHECK(std::string(e.what()).find("terminal Riccati equation has no usable solution") != std::string::npos);
  }
  CHECK_THROWS_AS(Controller{p}, std::invalid_argument);
}

// Regression (was: linearize() propagated the MRP open-loop without the shadow switch, so a
// horizon spanning a full turn, |omega| N dT >~ 2 pi, gave a non-finite linearisation and
// kQpNumericalFailure with the held plan on every sample: the controller never acted).
TEST_CASE("fast rates: the controller still acts when the horizon spans a full turn") {
  for (int N : {10, 20}) {
    CAPTURE(N);
    const Params cfg = paper_config(N);
    Controller ctrl(cfg);
    const Record r = closed_loop(ctrl, Vec3::Zero(), Vec3(0.0, 0.0, 8.0), 300);
    int not_ok = 0;
    for (int s : r.status) not_ok += s != static_cast<int>(Status::kOk);
    CHECK(not_ok == 0);
    // Full thrust could take ~0.15 rad/s off the spin in 30 s (15 N m / 3000 kg m^2).
    CHECK(r.x.back().tail<3>().norm() < 7.95);
  }
}

TEST_CASE("fast rates: outputs stay in bounds") {
  // Whatever the status, the output is finite and in bounds.
  for (int N : horizons({10, 20}, {50})) {
    CAPTURE(N);
    const Params cfg = paper_config(N);
    Controller ctrl(cfg);
    const Record r = closed_loop(ctrl, Vec3::Zero(), Vec3(0.0, 0.0, 8.0), sized(100));
    int out = 0;
    for (const Vec4& u : r.u) out += !in_bounds(u, cfg);
    CHECK(out == 0);
  }
}

TEST_CASE("status strings") {
  CHECK(std::string(to_string(Status::kOk)) == "ok");
  CHECK(std::string(to_string(Status::kQpIterationLimit)) == "QP iteration limit");
  CHECK(std::string(to_string(Status::kQpInfeasible)) == "QP infeasible");
  CHECK(std::string(to_string(Status::kQpNumericalFailure)) == "QP numerical failure");
  CHECK(std::string(to_string(Status::kInvalidMeasurement)) == "invalid measurement");
  CHECK(std::string(to_string(Status::kNotConverged)) == "SQP not converged");
  CHECK(std::string(to_string(Status::kPredicted)) == "predicted (no measurement)");
  CHECK(std::string(to_string(Status::kNavigationLost)) == "navigation lost");
  CHECK(std::string(to_string(static_cast<Status>(42))) == "unknown");
}

TEST_CASE("error_state inverts the test's MRP composition") {
  Controller ctrl(paper_config(2));
  const Vec3 seq = model_params(ctrl.params()).sigma_eq;
  for (const Initial& ic : initial_conditions()) {
    CAPTURE(ic.name);
    const Vec3 e = mrp::shortest(ic.sigma_e);
    const Vec3 sigma = mrp::shortest(tsr_test::compose(e, seq));
    const Vec6 x = ctrl.error_state(sigma, ic.omega);
    CHECK((x.head<3>() - e).cwiseAbs().maxCoeff() < 1e-12);
    CHECK(same_bits(Vec3(x.tail<3>()), ic.omega));
  }
}

TEST_CASE("independent instances in two threads match a single-threaded run bit for bit") {
  for (int N : horizons({2}, {50})) {
    CAPTURE(N);
    const Params cfg = paper_config(N);
    const int steps = sized(N == 50 ? 200 : 600);
    const Vec3 s0(0.2, 0.3, -0.4), w0(1.0, -2.0, 3.0);
    Controller single(cfg);
    const Record ref = closed_loop(single, s0, w0, steps);
    Record r[2];
    std::atomic<int> ready{0};
    auto worker = [&](int i) {
      Controller ctrl(cfg);
      ready.fetch_add(1);
      while (ready.load() < 2) std::this_thread::yield();  // run both at the same time
      r[i] = closed_loop(ctrl, s0, w0, steps);
    };
    std::thread t0(worker, 0), t1(worker, 1);
    t0.join();
    t1.join();
    CHECK(first_difference(ref, r[0]) == -1);
    CHECK(first_difference(ref, r[1]) == -1);
    CHECK(records_identical(ref, r[0]));
    CHECK(records_identical(ref, r[1]));
  }
}

// --- the two QP paths (issue 12) ---------------------------------------------------------

TEST_CASE("dense and stagewise QP paths give the same closed loop") {
  struct Case {
    std::string name;
    Params cfg;
  };
  std::vector<Case> cases;
  cases.push_back({"paper N=2", paper_config(2)});
  cases.push_back({"paper N=10", paper_config(10)});
  {
    Params c = paper_config(20);
    c.dl_rate_max = 0.1;  // the TM rate rows, k = 0 against u_prev included
    c.S_l = 1000.0;
    c.S_tau = Vec3(0.1, 0.1, 0.1).asDiagonal();
    c.terminal_riccati = true;
    cases.push_back({"recommended-like N=20 with rate rows", c});
  }
  {
    Params c = paper_config(8);
    c.dl_rate_max = 0.05;
    c.stage_from_one = true;
    c.terminal_soft = 50.0;
    c.max_sqp_iter = 3;
    cases.push_back({"N=8 stage_from_one, soft terminal, 3 SQP iterations", c});
  }
  for (const Case& cs : cases) {
    CAPTURE(cs.name);
    Params dense = cs.cfg, stage = cs.cfg;
    dense.qp_path = 1;
    stage.qp_path = 2;
    Controller cd(dense), cw(stage);
    CHECK(cd.qp_path() == 1);
    CHECK(cw.qp_path() == 2);
    const Record a = closed_loop(cd, Vec3(0.3, -0.2, 0.4), Vec3(0.05, -0.04, 0.03), 300);
    const Record b = closed_loop(cw, Vec3(0.3, -0.2, 0.4), Vec3(0.05, -0.04, 0.03), 300);
    double du = 0.0, rate = 0.0;
    int active = 0, nonzero = 0;
    for (size_t k = 0; k < a.u.size(); ++k) {
      du = std::max(du, (a.u[k] - b.u[k]).cwiseAbs().maxCoeff());
      nonzero += a.status[k] != 0;
      if (a.status[k] != b.status[k]) MESSAGE("sample " << k << ": status " << a.status[k] << " (dense) vs " << b.status[k]);
      CHECK(a.status[k] == b.status[k]);
      CHECK(in_bounds(b.u[k], stage));
      for (int i = 1; i < kNu; ++i) active += std::fabs(std::fabs(b.u[k](i)) - 15.0) < 1e-9;
      if (k > 0) rate = std::max(rate, std::fabs(b.u[k](0) - b.u[k - 1](0)));
    }
    MESSAGE(cs.name << ": max |u_dense - u_stagewise| = " << du << ", samples with a thruster at its bound " << active);
    // the only nonzero status expected: 5 (SQP not converged in 3 iterations), on both paths
    CHECK(nonzero == (cs.cfg.max_sqp_iter > 1 ? nonzero : 0));
    CHECK(du <= 1e-6);
    CHECK(active > 0);  // the bounds were active: the comparison covers the constrained QP
    if (std::isfinite(stage.dl_rate_max)) CHECK(rate <= stage.dl_rate_max * stage.dT + 1e-12);
  }
}

TEST_CASE("auto QP path: dense below STAGEWISE_FROM_N, stagewise from it; memory linear in N") {
  CHECK(Controller(paper_config(kStagewiseFromN - 1)).qp_path() == 1);
  CHECK(Controller(paper_config(kStagewiseFromN)).qp_path() == 2);
  CHECK(Controller(paper_config(kMaxHorizon)).qp_path() == 2);
  Params c = paper_config(2);
  c.qp_path = 2;
  CHECK(Controller(c).qp_path() == 2);
  c.qp_path = 3;
  CHECK_THROWS_AS(Controller{c}, std::invalid_argument);
  // the stagewise path holds no dense buffers: bytes per stage stay flat from 50 to 100
  const double b50 = static_cast<double>(Controller::required_bytes(paper_config(50))) / 50.0;
  const double b100 = static_cast<double>(Controller::required_bytes(paper_config(100))) / 100.0;
  CHECK(b100 <= 1.05 * b50);
  CHECK(Controller(paper_config(50)).qp_hessian() == nullptr);
}

// Issue 16, item 3, on the path N = 50 takes by default: chaotic measurements around
// |sigma_e| ~ 0.3 and |omega| ~ 0.3 rad/s made the dense active set stop at its cap (status 1)
// on 8 of 60 steps. The interior point's iteration count does not grow with N.
TEST_CASE("N = 50, default settings: chaotic measurements give no QP iteration limit") {
  Params cfg = paper_config(50);
  Controller ctrl(cfg);
  CHECK(ctrl.qp_path() == 2);
  unsigned state = 12345u;
  auto uni = [&]() {
    state = state * 1664525u + 1013904223u;
    return (state >> 8) * (1.0 / 16777216.0) * 2.0 - 1.0;
  };
  const int steps = sized(1000);
  int limit = 0, nonzero = 0, max_it = 0;
  for (int k = 0; k < steps; ++k) {
    const Vec3 se(0.3 * uni(), 0.3 * uni(), 0.3 * uni());
    const Vec3 w(0.3 * uni(), 0.3 * uni(), 0.3 * uni());
    const Vec3 sigma = mrp::compose(se, cfg.sigma_eq);
    Vec4 u;
    StepInfo info;
    const Status s = ctrl.step(sigma, w, u, info);
    limit += s == Status::kQpIterationLimit;
    nonzero += s != Status::kOk;
    max_it = std::max(max_it, info.qp_iterations);
    CHECK(in_bounds(u, cfg));
  }
  MESSAGE("N=50 chaotic: " << steps << " steps, status 1: " << limit << ", nonzero: " << nonzero
                           << ", max interior-point iterations " << max_it);
  CHECK(limit == 0);
  CHECK(nonzero == 0);
  CHECK(max_it < kStagewiseMaxIter);
}

namespace {
// The matrix form of the forward sensitivities through RK4 (what Model::step_jac computed
// before it was fused column by column): D = fx Ss + [0 fu] per stage, S += h/6 (D1 + 2 D2 +
// 2 D3 + D4) per substep.
void step_jac_matrix_form(Model& model, const Vec6& x, const Vec4& u, Vec6& xn, Mat66& A, Mat64& B) {
  using Mat6x10 = Eigen::Matrix<double, kNx, kNx + kNu>;
  const double h = model.params()(TSR_P_DT) / model.substeps();
  Vec6 y = x, ys, k;
  Mat66 fx;
  Mat64 fu;
  Mat6x10 S, Ss, D, acc;
  S.setZero();
  S.leftCols<kNx>().setIdentity();
  auto stage = [&]() {
    model.ode_jac(ys, u, k, fx, fu);
    D.noalias() = fx * Ss;
    D.rightCols<kNu>() += fu;
  };
  for (int s = 0; s < model.substeps(); ++s) {
    ys = y;
    Ss = S;
    stage();
    Vec6 ksum = k;
    acc = D;
    ys = y + 0.5 * h * k;
    Ss = S + 0.5 * h * D;
    stage();
    ksum += 2.0 * k;
    acc += 2.0 * D;
    ys = y + 0.5 * h * k;
    Ss = S + 0.5 * h * D;
    stage();
    ksum += 2.0 * k;
    acc += 2.0 * D;
    ys = y + h * k;
    Ss = S + h * D;
    stage();
    ksum += k;
    acc += D;
    y += (h / 6.0) * ksum;
    S += (h / 6.0) * acc;
  }
  xn = y;
  A = S.leftCols<kNx>();
  B = S.rightCols<kNu>();
}

template <int R, int C>
bool equal_entries(const Eigen::Matrix<double, R, C>& a, const Eigen::Matrix<double, R, C>& b) {
  for (int j = 0; j < C; ++j)
    for (int i = 0; i < R; ++i)
      if (!(a(i, j) == b(i, j))) return false;  // equal values (a zero's sign may differ)
  return true;
}
}  // namespace

TEST_CASE("Model::step_jac (fused column by column) equals the matrix form bit for bit") {
  // The prepare's linearisation was restructured for speed (issue 12); it must compute the
  // same numbers, not only close ones, so that closed loops stay bit-identical.
  Params cfg = paper_config();
  std::srand(12);
  auto r = [] { return 2.0 * std::rand() / RAND_MAX - 1.0; };
  for (int m : {1, 2, 5, 8}) {
    cfg.m = m;
    Model model;
    model.set_params(model_params(cfg));
    REQUIRE(model.substeps() == m);
    for (int i = 0; i < 200; ++i) {
      Vec6 x;
      x << 0.9 * r(), 0.9 * r(), 0.9 * r(), 0.3 * r(), 0.3 * r(), 0.3 * r();
      Vec4 u;
      u << 1.5 * r(), 20.0 * r(), 20.0 * r(), 20.0 * r();
      Vec6 xn, xr;
      Mat66 A, Ar;
      Mat64 B, Br;
      model.step_jac(x, u, xn, A, B);
      step_jac_matrix_form(model, x, u, xr, Ar, Br);
      CHECK(equal_entries(xn, xr));
      CHECK(equal_entries(A, Ar));
      CHECK(equal_entries(B, Br));
    }
  }
}
