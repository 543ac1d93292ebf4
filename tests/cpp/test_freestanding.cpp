// The non-throwing C++ API that a build without exceptions or RTTI (TSR_RT_FREESTANDING) has:
// Controller::create_in, build_error() and the messages' formatter. This suite compiles in
// both builds; tests/test_cpp.py runs it in the hosted one, and tests/test_targets.py's
// freestanding host build runs it with -fno-exceptions -fno-rtti.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <new>
#include <random>
#include <string_view>

#include "tsr_rt/arena.hpp"
#include "tsr_rt/clock.hpp"
#include "tsr_rt/controller.hpp"
#include "tsr_rt/equilibrium.hpp"
#include "tsr_rt/format.hpp"
#include "tsr_rt/mrp.hpp"
#include "tsr_rt/validate.hpp"

using namespace tsr_rt;

namespace {

alignas(Arena::kAlignment) unsigned char g_block[1 << 20];

Params paper(int N) {
  Params p;
  p.N = N;
  return p;
}

}  // namespace

TEST_CASE("create_in lays out the object and its buffers in create_bytes and runs a closed loop") {
  for (int N : {2, 10}) {
    const Params p = paper(N);
    const std::size_t need = Controller::create_bytes(p);
    REQUIRE(need > 0);
    REQUIRE(need <= sizeof g_block);
    Arena short_by_one(g_block, need - 1);
    char msg[256];
    CHECK(Controller::create_in(p, short_by_one, msg, sizeof msg) == nullptr);
    CHECK(std::strstr(msg, "arena too small") != nullptr);
    Arena arena(g_block, need);
    Controller* c = Controller::create_in(p, arena, msg, sizeof msg);
    REQUIRE(c != nullptr);
    CHECK(msg[0] == '\0');
    CHECK(arena.used() == need);
    CHECK(c->build_error() == BuildError::kNone);
    // From rest at LVLH, the model as plant: settled (|x| < 1e-2, the paper's criterion) by
    // 150 s, as the paper's scenario settles at about 126 s.
    Model plant;
    plant.set_params(model_params(p));
    Vec6 x = c->error_state(Vec3::Zero(), Vec3::Zero()), xn;
    for (int k = 0; k < 1500; ++k) {
      Vec4 u;
      StepInfo info;
      CHECK(c->step(mrp::compose(x.head<3>(), c->sigma_eq()), x.tail<3>(), u, info) == Status::kOk);
      plant.step(x, u, xn);
      x = xn;
    }
    CHECK(x.norm() < 1e-2);
    c->~Controller();
  }
}

TEST_CASE("create_in refuses what the validator refuses, with its message and kind") {
  Params p = paper(2);
  p.dT = -1.0;
  char msg[256], expected[256];
  Refusal kind = Refusal::kNone, expected_kind = Refusal::kNone;
  CHECK_FALSE(validate(p, expected, sizeof expected, true, &expected_kind));
  Arena arena(g_block, sizeof g_block);
  CHECK(Controller::create_in(p, arena, msg, sizeof msg, &kind) == nullptr);
  CHECK(std::strcmp(msg, expected) == 0);
  CHECK(kind == expected_kind);
  CHECK(kind == Refusal::kField);
  CHECK(arena.used() == 0);  // refused before anything is laid out
  CHECK(Controller::create_bytes(p) == 0);
}

TEST_CASE("terminal_riccati builds through create_in, its weight solved by the heap-free loops") {
  Params p = paper(2);
  p.terminal_riccati = true;
  const std::size_t need = Controller::create_bytes(p);
  REQUIRE(need > 0);
  Arena arena(g_block, need);
  char msg[256];
  Controller* c = Controller::create_in(p, arena, msg, sizeof msg);
  REQUIRE(c != nullptr);
  CHECK(c->riccati_weight().trace() > 0.0);
  c->~Controller();
  // A huge tension torque against the paper's R_l (test_controller.cpp's set): valid, sized
  // like its twin, and refused by the build, with the reason and no exception.
  p.J = Mat3::Identity() * 1e9;
  p.T = Vec3(0.0, 1e9, 0.0);
  REQUIRE(equilibrium(p.C + p.l0 * tm_axis(p.alpha, p.beta), p.T, Vec3::Zero(), 0.0, p.sigma_eq));
  REQUIRE(validate(p, nullptr, 0));
  Arena again(g_block, sizeof g_block);
  CHECK(Controller::create_in(p, again, msg, sizeof msg) == nullptr);
  CHECK(std::string_view(msg) == to_string(BuildError::kRiccati));
}

TEST_CASE("no clock gives zero times; a hook's clock is used") {
  const ClockFn before = clock_hook();
  set_clock(nullptr);
  const Params p = paper(2);
  Arena arena(g_block, sizeof g_block);
  Controller* c = Controller::create_in(p, arena, nullptr, 0);
  REQUIRE(c != nullptr);
  Vec4 u;
  StepInfo info;
  c->step(Vec3::Zero(), Vec3::Zero(), u, info);
  CHECK(info.feedback_time == 0.0);
  CHECK(info.prepare_time == 0.0);
  static double fake = 0.0;
  set_clock([] { return fake += 0.25; });  // each reading a quarter second later
  c->step(Vec3::Zero(), Vec3::Zero(), u, info);
  CHECK(info.feedback_time == 0.25);
  CHECK(info.prepare_time == 0.25);
  set_clock(before);
  c->~Controller();
}

#if TSR_RT_EXCEPTIONS
// The formatter against the C library's snprintf, the independent reference (hosted only).
TEST_CASE("format gives the C library's text for the conversions the messages use") {
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> mant(1.0, 10.0);
  std::uniform_int_distribution<int> expo(-30, 30);
  char a[64], b[64];
  const char* fmts[] = {"%.4g", "%.6g", "%g", "%.3g", "%.1g", "%.12g"};
  int digit_mismatch = 0, total = 0;
  for (int i = 0; i < 20000; ++i) {
    const double v = (i % 2 ? -1.0 : 1.0) * mant(rng) * std::pow(10.0, expo(rng));
    for (const char* f : fmts) {
      format(a, sizeof a, f, v);
      std::snprintf(b, sizeof b, f, v);
      ++total;
      if (std::strcmp(a, b) != 0) ++digit_mismatch;
    }
  }
  // Only ties within rounding may differ in the last digit: none at all in practice.
  CHECK(digit_mismatch * 10000 <= total);
  for (double v : {0.0, -0.0, 1.0, 0.5, 100.0, 1e-5, 123456.0, 1234567.0, 0.1, 2.4e300, 5e-320, 1e-310}) {
    for (const char* f : fmts) {
      format(a, sizeof a, f, v);
      std::snprintf(b, sizeof b, f, v);
      CHECK_MESSAGE(std::strcmp(a, b) == 0, f, " ", v, ": ", a, " vs ", b);
    }
  }
  for (double v : {3.0, 42.0, 999.0, 1000.0, 2.5, 0.0}) {
    format(a, sizeof a, "%.0f", v);
    std::snprintf(b, sizeof b, "%.0f", v);
    CHECK(std::strcmp(a, b) == 0);
  }
  format(a, sizeof a, "%s=%d %u %zu 0x%08x %.*g %%", "n", -42, 7u, static_cast<std::size_t>(12345), 0xc400c988u, 3,
         3.14159);
  std::snprintf(b, sizeof b, "%s=%d %u %zu 0x%08x %.*g %%", "n", -42, 7u, static_cast<std::size_t>(12345),
                0xc400c988u, 3, 3.14159);
  CHECK(std::strcmp(a, b) == 0);
  for (double v : {NAN, INFINITY, -INFINITY}) {
    format(a, sizeof a, "%g", v);
    std::snprintf(b, sizeof b, "%g", v);
    CHECK(std::strcmp(a, b) == 0);
  }
  // Truncation as snprintf: the length of the whole text, the buffer NUL-terminated.
  CHECK(format(a, 5, "%s", "abcdefgh") == 8);
  CHECK(std::strcmp(a, "abcd") == 0);
}
#endif
