// DenseQp on small QPs whose solutions are worked out by hand (comments give the working).
//   min 1/2 z'Hz + g'z  s.t.  lb <= z <= ub,  lbA <= A z <= ubA
// Multiplier convention (qp.hpp): H z + g = sum_i y_i a_i, y_i > 0 at a lower bound,
// y_i < 0 at an upper bound, 0 if inactive.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "tsr_rt/qp.hpp"

using namespace tsr_rt;

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kTol = 1e-12;

// One problem, column-major H (n x n) and A (m x n).
struct Qp {
  int n, m;
  std::vector<double> H, g, lb, ub, A, lbA, ubA;
};

Qp make(int n, int m) {
  Qp q{n, m, std::vector<double>(n * n, 0.0), std::vector<double>(n, 0.0),
       std::vector<double>(n, -kInf), std::vector<double>(n, kInf),
       std::vector<double>(m * n, 0.0), std::vector<double>(m, -kInf),
       std::vector<double>(m, kInf)};
  for (int i = 0; i < n; ++i) q.H[i + i * n] = 1.0;
  return q;
}

struct Result {
  QpStatus status;
  std::vector<double> z, y;
  int iterations, active;
};

Result run(DenseQp& s, const Qp& q, bool warm = false) {
  Result r{QpStatus::kInvalidInput, std::vector<double>(q.n, kNaN), {}, 0, 0};
  r.status = s.solve(q.n, q.m, q.H.data(), q.g.data(), q.lb.data(), q.ub.data(),
                     q.m ? q.A.data() : nullptr, q.m ? q.lbA.data() : nullptr,
                     q.m ? q.ubA.data() : nullptr, r.z.data(), warm);
  r.y.assign(s.multipliers(), s.multipliers() + q.n + q.m);
  r.iterations = s.iterations();
  r.active = s.active_count();
  return r;
}

Result run(const Qp& q) {
  DenseQp s(8, 8);
  return run(s, q);
}

void check_vec(const std::vector<double>& got, const std::vector<double>& want) {
  REQUIRE(got.size() == want.size());
  for (size_t i = 0; i < want.size(); ++i) {
    CAPTURE(i);
    CHECK(got[i] == doctest::Approx(want[i]).epsilon(kTol).scale(1.0));
  }
}

// H z + g - sum_i y_i a_i == 0 (stationarity) from the data, independently of the solver.
double stationarity(const Qp& q, const Result& r) {
  double worst = 0.0;
  for (int i = 0; i < q.n; ++i) {
    double v = q.g[i];
    for (int j = 0; j < q.n; ++j) v += q.H[i + j * q.n] * r.z[j];
    v -= r.y[i];
    for (int k = 0; k < q.m; ++k) v -= r.y[q.n + k] * q.A[k + i * q.m];
    worst = std::max(worst, std::fabs(v));
  }
  return worst;
}
}  // namespace

TEST_CASE("unconstrained minimiser when no bound is active") {
  // H = I, g = -(2, 3): z* = (2, 3), inside the box [-5, 5]^2.
  Qp q = make(2, 0);
  q.g = {-2.0, -3.0};
  q.lb = {-5.0, -5.0};
  q.ub = {5.0, 5.0};
  const Result r = run(q);
  CHECK(r.status == QpStatus::kOptimal);
  check_vec(r.z, {2.0, 3.0});
  check_vec(r.y, {0.0, 0.0});
  CHECK(r.iterations == 0);
  CHECK(r.active == 0);
}

TEST_CASE("projection of a point onto a box (corner)") {
  // H = I, g = -p with p = (2, 3): projection onto [0, 1]^2 is (1, 1).
  // y = z - p = (-1, -2): both upper bounds, negative multipliers.
  Qp q = make(2, 0);
  q.g = {-2.0, -3.0};
  q.lb = {0.0, 0.0};
  q.ub = {1.0, 1.0};
  const Result r = run(q);
  CHECK(r.status == QpStatus::kOptimal);
  check_vec(r.z, {1.0, 1.0});
  check_vec(r.y, {-1.0, -2.0});
  CHECK(r.active == 2);
}

TEST_CASE("projection onto a box face, lower bound, one side unbounded") {
  // p = (-3, 0.5), box z0 >= -1 (no upper), z1 in [0, 1]: z = (-1, 0.5), y0 = -1 + 3 = 2 > 0.
  Qp q = make(2, 0);
  q.g = {3.0, -0.5};
  q.lb = {-1.0, 0.0};
  q.ub = {kInf, 1.0};
  const Result r = run(q);
  CHECK(r.status == QpStatus::kOptimal);
  check_vec(r.z, {-1.0, 0.5});
  check_vec(r.y, {2.0, 0.0});
}

TEST_CASE("separable non-identity Hessian with a bound") {
  // H = diag(2, 8), g = (-4, -8): unconstrained (2, 1). With z0 <= 1 the problem separates:
  // z = (1, 1), y0 = 2*1 - 4 = -2.
  Qp q = make(2, 0);
  q.H = {2.0, 0.0, 0.0, 8.0};
  q.g = {-4.0, -8.0};
  q.ub = {1.0, kInf};
  const Result r = run(q);
  CHECK(r.status == QpStatus::kOptimal);
  check_vec(r.z, {1.0, 1.0});
  check_vec(r.y, {-2.0, 0.0});
}

TEST_CASE("projection onto a half-plane") {
  // p = (2, 2), z0 + z1 <= 1: z = p - ((a.p - 1)/|a|^2) a = (2, 2) - 1.5 (1, 1) = (0.5, 0.5).
  // y_row = -1.5 (upper side).
  Qp q = make(2, 1);
  q.g = {-2.0, -2.0};
  q.A = {1.0, 1.0};
  q.ubA = {1.0};
  const Result r = run(q);
  CHECK(r.status == QpStatus::kOptimal);
  check_vec(r.z, {0.5, 0.5});
  check_vec(r.y, {0.0, 0.0, -1.5});
  CHECK(stationarity(q, r) < 1e-12);
}

TEST_CASE("half-plane that is already satisfied is inactive") {
  // p = (-1, 0.5), z0 + z1 <= 1: p satisfies it, z = p.
  Qp q = make(2, 1);
  q.g = {1.0, -0.5};
  q.A = {1.0, 1.0};
  q.ubA = {1.0};
  const Result r = run(q);
  CHECK(r.status == QpStatus::kOptimal);
  check_vec(r.z, {-1.0, 0.5});
  check_vec(r.y, {0.0, 0.0, 0.0});
}

TEST_CASE("coupled Hessian with a lower row bound") {
  // H = [[2, 1], [1, 2]], g = 0, z0 + z1 >= 2. z = 2 H^-1 a / (a' H^-1 a) with
  // H^-1 a = (1/3)(1, 1), a' H^-1 a = 2/3: z = (1, 1). H z = (3, 3) = y a: y = 3 > 0.
  Qp q = make(2, 1);
  q.H = {2.0, 1.0, 1.0, 2.0};
  q.A = {1.0, 1.0};
  q.lbA = {2.0};
  const Result r = run(q);
  CHECK(r.status == QpStatus::kOptimal);
  check_vec(r.z, {1.0, 1.0});
  check_vec(r.y, {0.0, 0.0, 3.0});
}

TEST_CASE("equality row") {
  // H = I, g = 0, z0 - z1 = 1: z = a / |a|^2 = (0.5, -0.5), y = 0.5.
  Qp q = make(2, 1);
  q.A = {1.0, -1.0};
  q.lbA = {1.0};
  q.ubA = {1.0};
  const Result r = run(q);
  CHECK(r.status == QpStatus::kOptimal);
  check_vec(r.z, {0.5, -0.5});
  check_vec(r.y, {0.0, 0.0, 0.5});
}

TEST_CASE("equality bound lb == ub fixes the variable") {
  // H = I, p = (3, 4), z1 = 2 exactly: z = (3, 2), y1 = 2 - 4 = -2.
  Qp q = make(2, 0);
  q.g = {-3.0, -4.0};
  q.lb = {-kInf, 2.0};
  q.ub = {kInf, 2.0};
  const Result r = run(q);
  CHECK(r.status == QpStatus::kOptimal);
  check_vec(r.z, {3.0, 2.0});
  check_vec(r.y, {0.0, -2.0});
}

TEST_CASE("box face and half-plane both active") {
  // p = (4, 1), z0 <= 2, z0 + z1 <= 2.5. Both active: z = (2, 0.5);
  // z - p = (-2, -0.5) = y0 (1, 0) + yr (1, 1): yr = -0.5, y0 = -1.5 (both < 0: upper, valid).
  Qp q = make(2, 1);
  q.g = {-4.0, -1.0};
  q.ub = {2.0, kInf};
  q.A = {1.0, 1.0};
  q.ubA = {2.5};
  const Result r = run(q);
  CHECK(r.status == QpStatus::kOptimal);
  check_vec(r.z, {2.0, 0.5});
  check_vec(r.y, {-1.5, 0.0, -0.5});
}

TEST_CASE("box face makes the half-plane inactive") {
  // p = (3, 0), z0 <= 2, z0 + z1 <= 3: the box alone gives (2, 0), which satisfies the row.
  Qp q = make(2, 1);
  q.g = {-3.0, 0.0};
  q.ub = {2.0, kInf};
  q.A = {1.0, 1.0};
  q.ubA = {3.0};
  const Result r = run(q);
  CHECK(r.status == QpStatus::kOptimal);
  check_vec(r.z, {2.0, 0.0});
  check_vec(r.y, {-1.0, 0.0, 0.0});
}

TEST_CASE("projection onto a scaled simplex (needs bounds added after the row)") {
  // p = (0, 1, 5) onto {z >= 0, z0 + z1 + z2 = 3}. Shift by t: (6 - 3)/3 = 1 -> (-1, 0, 4);
  // fix z0 = 0: (1, 5) - 1.5 -> (-0.5, 3.5); fix z1 = 0 too: z = (0, 0, 3).
  // z - p = (0, -1, -2) = y_eq (1, 1, 1) + y0 e0 + y1 e1: y_eq = -2, y0 = 2, y1 = 1 (> 0, lower).
  Qp q = make(3, 1);
  q.g = {0.0, -1.0, -5.0};
  q.lb = {0.0, 0.0, 0.0};
  q.A = {1.0, 1.0, 1.0};
  q.lbA = {3.0};
  q.ubA = {3.0};
  const Result r = run(q);
  CHECK(r.status == QpStatus::kOptimal);
  check_vec(r.z, {0.0, 0.0, 3.0});
  check_vec(r.y, {2.0, 1.0, 0.0, -2.0});
  CHECK(stationarity(q, r) < 1e-12);
}

TEST_CASE("redundant (parallel) rows") {
  // p = (2, 2); z0 + z1 <= 1 and 2 z0 + 2 z1 <= 3 (weaker, parallel): answer (0.5, 0.5).
  Qp q = make(2, 2);
  q.g = {-2.0, -2.0};
  q.A = {1.0, 2.0, 1.0, 2.0};  // column-major 2 x 2: rows (1, 1) and (2, 2)
  q.ubA = {1.0, 3.0};
  const Result r = run(q);
  CHECK(r.status == QpStatus::kOptimal);
  check_vec(r.z, {0.5, 0.5});
  CHECK(stationarity(q, r) < 1e-12);
}

TEST_CASE("factor once, solve with new gradients and bounds; warm start gives the same answer") {
  DenseQp s(4, 2);
  const std::vector<double> H = {2.0, 0.0, 0.0, 8.0};
  REQUIRE(s.factorize(2, H.data()) == QpStatus::kOptimal);
  std::vector<double> z(2), lb = {-kInf, -kInf}, ub = {1.0, kInf};
  // g = (-4, -8): z = (1, 1) as above.
  std::vector<double> g = {-4.0, -8.0};
  CHECK(s.solve(0, g.data(), lb.data(), ub.data(), nullptr, nullptr, nullptr, z.data(), false) ==
        QpStatus::kOptimal);
  check_vec(z, {1.0, 1.0});
  // Same problem warm: the same answer, and the known active set takes one change.
  CHECK(s.solve(0, g.data(), lb.data(), ub.data(), nullptr, nullptr, nullptr, z.data(), true) ==
        QpStatus::kOptimal);
  check_vec(z, {1.0, 1.0});
  CHECK(s.iterations() == 1);
  // g = (2, 16): unconstrained (-1, -2), inside; warm start must not keep the old bound.
  g = {2.0, 16.0};
  CHECK(s.solve(0, g.data(), lb.data(), ub.data(), nullptr, nullptr, nullptr, z.data(), true) ==
        QpStatus::kOptimal);
  check_vec(z, {-1.0, -2.0});
  CHECK(s.active_count() == 0);
  // Null bounds mean none.
  CHECK(s.solve(0, g.data(), nullptr, nullptr, nullptr, nullptr, nullptr, z.data(), true) ==
        QpStatus::kOptimal);
  check_vec(z, {-1.0, -2.0});
}

TEST_CASE("infeasible problems") {
  SUBCASE("lb > ub") {
    Qp q = make(2, 0);
    q.lb = {0.0, 2.0};
    q.ub = {1.0, 1.0};
    CHECK(run(q).status == QpStatus::kInfeasible);
  }
  SUBCASE("lb = +inf") {
    Qp q = make(2, 0);
    q.lb = {kInf, 0.0};
    CHECK(run(q).status == QpStatus::kInfeasible);
  }
  SUBCASE("lbA > ubA") {
    Qp q = make(2, 1);
    q.A = {1.0, 1.0};
    q.lbA = {2.0};
    q.ubA = {1.0};
    CHECK(run(q).status == QpStatus::kInfeasible);
  }
  SUBCASE("contradicting rows z0 + z1 >= 3 and z0 + z1 <= 1") {
    Qp q = make(2, 2);
    q.A = {1.0, 1.0, 1.0, 1.0};
    q.lbA = {3.0, -kInf};
    q.ubA = {kInf, 1.0};
    CHECK(run(q).status == QpStatus::kInfeasible);
  }
  SUBCASE("box [0, 1]^2 and z0 + z1 >= 3") {
    Qp q = make(2, 1);
    q.lb = {0.0, 0.0};
    q.ub = {1.0, 1.0};
    q.A = {1.0, 1.0};
    q.lbA = {3.0};
    CHECK(run(q).status == QpStatus::kInfeasible);
  }
  SUBCASE("box and equality row out of reach: z in [0, 1]^3, sum z = 4") {
    Qp q = make(3, 1);
    q.g = {0.3, -0.2, 0.1};
    q.lb = {0.0, 0.0, 0.0};
    q.ub = {1.0, 1.0, 1.0};
    q.A = {1.0, 1.0, 1.0};
    q.lbA = {4.0};
    q.ubA = {4.0};
    CHECK(run(q).status == QpStatus::kInfeasible);
  }
  SUBCASE("a feasible solve after an infeasible one on the same instance") {
    DenseQp s(4, 2);
    Qp bad = make(2, 1);
    bad.lb = {0.0, 0.0};
    bad.ub = {1.0, 1.0};
    bad.A = {1.0, 1.0};
    bad.lbA = {3.0};
    CHECK(run(s, bad, true).status == QpStatus::kInfeasible);
    Qp good = make(2, 0);
    good.g = {-2.0, -3.0};
    good.lb = {0.0, 0.0};
    good.ub = {1.0, 1.0};
    const Result r = run(s, good, true);
    CHECK(r.status == QpStatus::kOptimal);
    check_vec(r.z, {1.0, 1.0});
  }
}

TEST_CASE("invalid input and numerical failure") {
  DenseQp s(2, 1);
  std::vector<double> H = {1.0, 0.0, 0.0, 1.0}, g = {0.0, 0.0}, z(2);
  SUBCASE("solve before factorize") {
    CHECK(s.solve(0, g.data(), nullptr, nullptr, nullptr, nullptr, nullptr, z.data(), false) ==
          QpStatus::kInvalidInput);
  }
  SUBCASE("n out of range") {
    CHECK(s.factorize(0, H.data()) == QpStatus::kInvalidInput);
    std::vector<double> H3(9, 0.0);
    H3[0] = H3[4] = H3[8] = 1.0;
    CHECK(s.factorize(3, H3.data()) == QpStatus::kInvalidInput);
  }
  SUBCASE("non-finite H") {
    H[3] = kNaN;
    CHECK(s.factorize(2, H.data()) == QpStatus::kInvalidInput);
    H[3] = kInf;
    CHECK(s.factorize(2, H.data()) == QpStatus::kInvalidInput);
  }
  SUBCASE("H not positive definite") {
    const std::vector<double> Hi = {1.0, 0.0, 0.0, -1.0};
    CHECK(s.factorize(2, Hi.data()) == QpStatus::kNumericalFailure);
    const std::vector<double> Hs = {1.0, 2.0, 2.0, 1.0};  // eigenvalues 3, -1
    CHECK(s.factorize(2, Hs.data()) == QpStatus::kNumericalFailure);
    // A failed factorize leaves the solver unusable until a good one.
    CHECK(s.solve(0, g.data(), nullptr, nullptr, nullptr, nullptr, nullptr, z.data(), false) ==
          QpStatus::kInvalidInput);
  }
  SUBCASE("bad gradient, bounds, rows") {
    REQUIRE(s.factorize(2, H.data()) == QpStatus::kOptimal);
    std::vector<double> gn = {kNaN, 0.0};
    CHECK(s.solve(0, gn.data(), nullptr, nullptr, nullptr, nullptr, nullptr, z.data(), false) ==
          QpStatus::kInvalidInput);
    std::vector<double> gi = {kInf, 0.0};
    CHECK(s.solve(0, gi.data(), nullptr, nullptr, nullptr, nullptr, nullptr, z.data(), false) ==
          QpStatus::kInvalidInput);
    std::vector<double> lbn = {kNaN, 0.0};
    CHECK(s.solve(0, g.data(), lbn.data(), nullptr, nullptr, nullptr, nullptr, z.data(), false) ==
          QpStatus::kInvalidInput);
    std::vector<double> A = {1.0, 1.0}, lo = {0.0}, hi = {1.0};
    CHECK(s.solve(1, g.data(), nullptr, nullptr, nullptr, lo.data(), hi.data(), z.data(), false) ==
          QpStatus::kInvalidInput);  // m > 0 with A null
    CHECK(s.solve(2, g.data(), nullptr, nullptr, A.data(), lo.data(), hi.data(), z.data(), false) ==
          QpStatus::kInvalidInput);  // m > m_max
    CHECK(s.solve(-1, g.data(), nullptr, nullptr, nullptr, nullptr, nullptr, z.data(), false) ==
          QpStatus::kInvalidInput);
    CHECK(s.solve(0, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, z.data(), false) ==
          QpStatus::kInvalidInput);
    CHECK(s.solve(0, g.data(), nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, false) ==
          QpStatus::kInvalidInput);
    // Still usable afterwards.
    CHECK(s.solve(1, g.data(), nullptr, nullptr, A.data(), lo.data(), hi.data(), z.data(), false) ==
          QpStatus::kOptimal);
  }
}

TEST_CASE("iteration limit") {
  // The box-corner problem needs two active-set changes; allow one.
  DenseQp s(2, 0);
  s.settings().max_iter = 1;
  Qp q = make(2, 0);
  q.g = {-2.0, -3.0};
  q.lb = {0.0, 0.0};
  q.ub = {1.0, 1.0};
  const Result r = run(s, q);
  CHECK(r.status == QpStatus::kIterationLimit);
  CHECK(std::isfinite(r.z[0]));
  CHECK(std::isfinite(r.z[1]));
  s.settings().max_iter = 2;
  CHECK(run(s, q).status == QpStatus::kOptimal);
}

TEST_CASE("status strings") {
  CHECK(std::string(to_string(QpStatus::kOptimal)) == "optimal");
  CHECK(std::string(to_string(QpStatus::kIterationLimit)) == "iteration limit");
  CHECK(std::string(to_string(QpStatus::kInfeasible)) == "infeasible");
  CHECK(std::string(to_string(QpStatus::kNumericalFailure)) == "numerical failure");
  CHECK(std::string(to_string(QpStatus::kInvalidInput)) == "invalid input");
  CHECK(std::string(to_string(static_cast<QpStatus>(99))) == "unknown");
}
