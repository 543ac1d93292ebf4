// The real-time path allocates nothing: Controller::step/prepare/feedback/reset/set_tension
// (adaptive on and off) and DenseQp::factorize/solve are run with every heap allocation counted.
//
// Counting covers the global operator new/delete (all replaceable forms) and, on glibc
// without a sanitizer, malloc/calloc/realloc/aligned_alloc/posix_memalign/memalign too
// (Eigen's dynamic matrices use malloc, not operator new).
#include <doctest/doctest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

#include "scenario.hpp"
#include "tsr_rt/closed_loop.hpp"
#include "tsr_rt/inertia_estimator.hpp"
#include "tsr_rt/plant.hpp"
#include "tsr_rt/qp.hpp"

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define TSR_TEST_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || \
    __has_feature(memory_sanitizer)
#define TSR_TEST_SANITIZED 1
#endif
#endif
#if defined(__GLIBC__) && !defined(TSR_TEST_SANITIZED)
#define TSR_TEST_HOOK_MALLOC 1
#endif

namespace {
std::atomic<long> g_new_count{0};     // operator new (any form) while counting
std::atomic<long> g_delete_count{0};  // operator delete (any form, non-null) while counting
std::atomic<long> g_malloc_count{0};  // malloc family while counting (glibc only)
thread_local bool t_counting = false;

void* counted_new(std::size_t n) {
  if (t_counting) g_new_count.fetch_add(1, std::memory_order_relaxed);
  if (n == 0) n = 1;
  for (;;) {
    if (void* p = std::malloc(n)) return p;
    std::new_handler h = std::get_new_handler();
    if (!h) throw std::bad_alloc();
    h();
  }
}
void* counted_new_aligned(std::size_t n, std::align_val_t al) {
  if (t_counting) g_new_count.fetch_add(1, std::memory_order_relaxed);
  std::size_t a = static_cast<std::size_t>(al);
  if (a < sizeof(void*)) a = sizeof(void*);
  if (n == 0) n = 1;
  for (;;) {
    void* p = nullptr;
    if (posix_memalign(&p, a, n) == 0 && p) return p;
    std::new_handler h = std::get_new_handler();
    if (!h) throw std::bad_alloc();
    h();
  }
}
void counted_delete(void* p) noexcept {
  if (!p) return;
  if (t_counting) g_delete_count.fetch_add(1, std::memory_order_relaxed);
  std::free(p);
}

// Counting on for this thread while alive; resets the counters on entry.
struct Counting {
  Counting() {
    g_new_count = 0;
    g_delete_count = 0;
    g_malloc_count = 0;
    t_counting = true;
  }
  ~Counting() { t_counting = false; }
  Counting(const Counting&) = delete;
  Counting& operator=(const Counting&) = delete;
};
struct Counts {
  long news, deletes, mallocs;
  long total() const { return news + deletes + mallocs; }
};
Counts counts() { return {g_new_count.load(), g_delete_count.load(), g_malloc_count.load()}; }
}  // namespace

// ---- replaceable global allocation functions ------------------------------------------------
void* operator new(std::size_t n) { return counted_new(n); }
void* operator new[](std::size_t n) { return counted_new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return counted_new(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return counted_new(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new(std::size_t n, std::align_val_t al) { return counted_new_aligned(n, al); }
void* operator new[](std::size_t n, std::align_val_t al) { return counted_new_aligned(n, al); }
void* operator new(std::size_t n, std::align_val_t al, const std::nothrow_t&) noexcept {
  try {
    return counted_new_aligned(n, al);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, std::align_val_t al, const std::nothrow_t&) noexcept {
  try {
    return counted_new_aligned(n, al);
  } catch (...) {
    return nullptr;
  }
}
void operator delete(void* p) noexcept { counted_delete(p); }
void operator delete[](void* p) noexcept { counted_delete(p); }
void operator delete(void* p, std::size_t) noexcept { counted_delete(p); }
void operator delete[](void* p, std::size_t) noexcept { counted_delete(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { counted_delete(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { counted_delete(p); }
void operator delete(void* p, std::align_val_t) noexcept { counted_delete(p); }
void operator delete[](void* p, std::align_val_t) noexcept { counted_delete(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { counted_delete(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { counted_delete(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { counted_delete(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { counted_delete(p); }

#ifdef TSR_TEST_HOOK_MALLOC
// ---- glibc malloc interposition (forwarding to glibc's own allocator) ------------------------
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

static inline void note_malloc() {
  if (t_counting) g_malloc_count.fetch_add(1, std::memory_order_relaxed);
}
void* malloc(std::size_t n) {
  note_malloc();
  return __libc_malloc(n);
}
void* calloc(std::size_t k, std::size_t n) {
  note_malloc();
  return __libc_calloc(k, n);
}
void* realloc(void* p, std::size_t n) {
  note_malloc();
  return __libc_realloc(p, n);
}
void free(void* p) { __libc_free(p); }
void* memalign(std::size_t a, std::size_t n) {
  note_malloc();
  return __libc_memalign(a, n);
}
void* aligned_alloc(std::size_t a, std::size_t n) {
  note_malloc();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, std::size_t a, std::size_t n) {
  note_malloc();
  if (a < sizeof(void*) || (a & (a - 1)) != 0) return EINVAL;
  void* p = __libc_memalign(a, n);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}
}  // extern "C"
#endif

using namespace tsr_rt;
using tsr_test::paper_config;

TEST_CASE("allocation hook: counts what it should (so the zero-count tests can fail)") {
  long vec_news = 0, vec_deletes = 0, arr = 0, aligned = 0, nothrow_ = 0;
  {
    Counting c;
    {
      std::vector<double> v(100);
      v[3] = 1.0;
      vec_news = g_new_count.load();
    }
    vec_deletes = g_delete_count.load();
    const long before = g_new_count.load();
    // Through volatile pointers: clang may elide a new/delete pair it sees whole (C++14 lets
    // it), which would count nothing here.
    int* volatile a = new int[7];
    delete[] a;
    arr = g_new_count.load() - before;
    struct alignas(64) Big {
      double d[8];
    };
    Big* volatile b = new Big;
    delete b;
    aligned = g_new_count.load() - before - arr;
    int* volatile n = new (std::nothrow) int(3);
    delete n;
    nothrow_ = g_new_count.load() - before - arr - aligned;
  }
  CHECK(vec_news == 1);
  CHECK(vec_deletes == 1);
  CHECK(arr == 1);
  CHECK(aligned == 1);
  CHECK(nothrow_ == 1);
#ifdef TSR_TEST_HOOK_MALLOC
  long eigen_mallocs = 0;
  {
    Counting c;
    Eigen::VectorXd x = Eigen::VectorXd::Ones(64);
    x *= 2.0;
    eigen_mallocs = g_malloc_count.load();
  }
  CHECK(eigen_mallocs >= 1);
  MESSAGE("malloc hook active (glibc)");
#else
  MESSAGE("malloc hook inactive (sanitizer or non-glibc): only operator new/delete counted");
#endif
}

TEST_CASE("allocation hook: building a Controller allocates (the library is counted)") {
  long total = 0;
  {
    Counting c;
    Controller ctrl(paper_config(2));
    total = counts().total();
  }
  CHECK(total > 0);
}

TEST_CASE("Controller in a caller's Arena: sizing, construction and destruction allocate nothing") {
  struct Case {
    const char* name;
    Params cfg;
  };
  Params options = paper_config(10);
  options.dl_rate_max = 0.05;
  options.terminal_riccati = true;
  options.S_l = 1.0;
  options.S_tau = Vec3(1e-3, 1e-3, 1e-3).asDiagonal();
  Params stagewise_options = options;
  stagewise_options.qp_path = 2;
  Params dense50 = paper_config(50);
  dense50.qp_path = 1;
  const Case cases[] = {{"N=2", paper_config(2)},
                        {"N=50 (auto: stagewise)", paper_config(50)},
                        {"N=50 dense", dense50},
                        {"N=100 (auto: stagewise)", paper_config(100)},
                        {"N=10 options", options},
                        {"N=10 options, stagewise", stagewise_options}};
  for (const Case& cs : cases) {
    CAPTURE(cs.name);
    // The block comes from the heap outside the counted region, as a static array would.
    const std::size_t need = Controller::required_bytes(cs.cfg);
    std::vector<std::max_align_t> block(need / sizeof(std::max_align_t) + 1);
    Counts n{};
    std::size_t bytes = 0, used = 0;
    Vec4 u = Vec4::Zero();
    {
      Counting c;
      const std::size_t again = Controller::required_bytes(cs.cfg);
      {
        Arena arena(block.data(), need);
        Controller ctrl(cs.cfg, arena);
        StepInfo info;
        for (int k = 0; k < 20; ++k) ctrl.step(Vec3(0.1, -0.2, 0.05), Vec3(0.01, 0.02, -0.01), u, info);
        bytes = ctrl.memory_bytes();
        used = arena.used();
        CHECK(!arena.exhausted());
      }
      n = counts();
      CHECK(again == need);
    }
    MESSAGE(std::string(cs.name) << ": required_bytes " << need << ", memory_bytes " << bytes << "; operator new " << n.news
                    << ", delete " << n.deletes << ", malloc " << n.mallocs);
    CHECK(n.total() == 0);
    CHECK(used == need);
    CHECK(bytes == sizeof(Controller) + need);
    CHECK(u.allFinite());
  }
  // One byte short: refused before any step can run on a partial layout.
  const std::size_t need = Controller::required_bytes(paper_config(2));
  std::vector<std::max_align_t> block(need / sizeof(std::max_align_t) + 1);
  Arena small(block.data(), need - 1);
  CHECK_THROWS_AS(Controller(paper_config(2), small), std::length_error);
  CHECK_THROWS_AS(Controller::required_bytes(paper_config(kMaxHorizon + 1)), std::invalid_argument);
  // The stagewise path's memory grows linearly: N = 100 takes less than twice N = 50's.
  CHECK(Controller::required_bytes(paper_config(100)) < 2 * Controller::required_bytes(paper_config(50)));
}

namespace {

// A closed loop on the paper scenario that exercises every real-time entry point, the
// active-set changes of a saturating transient, a bad measurement, re-linearisation after a
// tension change, and reset(). Returns counts; fills the statistics.
struct LoopStats {
  int steps = 0;
  int qp_iter_total = 0;
  int max_qp_iter = 0;
  int torque_saturated = 0;    // some torque component at a bound
  int active_set_changes = 0;  // samples whose set of components at a bound differs from the last
  int invalid = 0;
  int relinearized = 0;
  bool all_in_bounds = true;
  int estimator_updates = 0;   // adaptive: windows that moved the estimate
};

// plant (in): the debris the loop integrates; default the controller's own model.
Counts run_counted_loop(const Params& cfg, LoopStats& st, const ModelParams* plant_model = nullptr) {
  Controller ctrl(cfg);
  tsr_test::Plant plant(plant_model ? *plant_model : model_params(cfg), Vec3(0.4, -0.3, 0.5), Vec3(0.2, -0.3, 0.25));
  const Vec3 nan3 = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  const Vec3 inf3(0.0, std::numeric_limits<double>::infinity(), 0.0);
  Vec4 u = Vec4::Zero();
  StepInfo info;
  Counts result{};
  unsigned last_at_bound = 0;
  {
    Counting c;
    ctrl.reset(Vec4(0.5, 0.0, 0.0, 0.0));
    ctrl.prepare();
    for (int k = 0; k < 400; ++k) {
      Vec3 s = plant.sigma();
      const Vec3 w = plant.omega();
      if (k % 37 == 5) s = -s / s.squaredNorm();  // shadow set of the same attitude
      Status status;
      if (k == 120) {
        status = ctrl.step(nan3, w, u, info);  // bad measurement
      } else if (k == 121) {
        status = ctrl.feedback(s, inf3, u, info);  // bad again, via feedback()
        ctrl.prepare(&info);
      } else if (k >= 180 && k < 184) {
        status = ctrl.step_predicted(u, info);  // a navigation outage: the prediction flown
      } else if (k == 184) {
        status = ctrl.feedback_predicted(u, info);  // via feedback_predicted, no prepare after
      } else if (k % 3 == 0) {
        status = ctrl.feedback(s, w, u, info);  // split feedback/prepare
        ctrl.prepare(&info);
      } else if (k % 11 == 0) {
        status = ctrl.feedback(s, w, u, info);  // feedback without a prepare in between
      } else {
        status = ctrl.step(s, w, u, info);
      }
      Vec6 predicted[kMaxHorizon + 1];  // the getter of the prediction, on the stack
      if (ctrl.predicted_states(predicted) && !predicted[cfg.N].allFinite()) st.all_in_bounds = false;
      if (k == 200) ctrl.set_tension(Vec3(0.0, 40.0, 5.0));
      if (k == 260) ctrl.set_tension(cfg.T);
      if (k == 250) {
        // A snapshot and its restore into the same instance, and a refused (corrupt) one.
        alignas(16) static unsigned char snap[1 << 22];
        const std::size_t n = ctrl.snapshot_size();
        char msg[256];
        const bool ok = n <= sizeof snap && ctrl.snapshot(snap, n) && ctrl.restore(snap, n, msg, sizeof msg);
        snap[n / 2] ^= 1;
        if (!ok || ctrl.restore(snap, n, msg, sizeof msg)) st.all_in_bounds = false;
      }
      if (k == 300) ctrl.reset(Vec4(0.2, 1.0, -1.0, 0.0));
      if (k == 310) ctrl.reset();
      // FDIR reconfiguration: thruster x lost, the TM stuck where it is, a refused set (its
      // message formatted), then the bounds as built again.
      if (k == 330 || k == 350 || k == 370 || k == 390) {
        Vec4 lo = tsr_test::lower_bounds(cfg), hi = tsr_test::upper_bounds(cfg);
        if (k == 330) lo(1) = hi(1) = 0.0;
        if (k == 350) lo(0) = hi(0) = u(0);
        if (k == 370) lo(2) = hi(2) + 1.0;
        char msg[256];
        const bool ok = ctrl.set_bounds(lo, hi, msg, sizeof msg);
        if (ok == (k == 370)) st.all_in_bounds = false;  // only the crossed set is refused
      }
      // Book-keeping on plain variables only (no allocation).
      ++st.steps;
      st.qp_iter_total += info.qp_iterations;
      if (info.qp_iterations > st.max_qp_iter) st.max_qp_iter = info.qp_iterations;
      if (status == Status::kInvalidMeasurement) ++st.invalid;
      if (info.relinearized) ++st.relinearized;
      if (!tsr_test::in_bounds(u, cfg)) st.all_in_bounds = false;
      unsigned at_bound = 0;
      for (int i = 0; i < kNu; ++i) {
        if (u(i) == tsr_test::lower_bounds(cfg)(i)) at_bound |= 1u << (2 * i);
        if (u(i) == tsr_test::upper_bounds(cfg)(i)) at_bound |= 2u << (2 * i);
      }
      if (at_bound & ~3u) ++st.torque_saturated;
      if (k > 0 && at_bound != last_at_bound) ++st.active_set_changes;
      last_at_bound = at_bound;
      plant.advance(u);
      if (k == 150) plant.x.tail<3>() += Vec3(0.5, -0.4, 0.3);  // a kick: saturate again
    }
    result = counts();
  }
  st.estimator_updates = ctrl.estimator().counts().updates;
  return result;
}

}  // namespace

TEST_CASE("Controller real-time path allocates nothing (paper scenario)") {
  struct Case {
    std::string name;
    Params cfg;
  };
  std::vector<Case> cases;
  cases.push_back({"N=2", paper_config(2)});
  cases.push_back({"N=50", paper_config(50)});
  {
    Params c = paper_config(10);
    c.max_sqp_iter = 4;  // SQP iterations re-linearise and re-condense inside feedback
    cases.push_back({"N=10, max_sqp_iter=4", c});
  }
  {
    Params c = paper_config(20);
    c.qp_path = 1;
    c.qp_max_iter = 1;  // iteration-limit path (clipped iterate)
    cases.push_back({"N=20 dense, qp_max_iter=1", c});
  }
  {
    Params c = paper_config(5);
    c.terminal_weight = 3.0;
    c.terminal_soft = 100.0;
    cases.push_back({"N=5, terminal terms", c});
  }
  {
    Params c = paper_config(10);
    c.dl_rate_max = 0.05;  // general rows in the QP
    c.S_l = 1.0;
    c.S_tau = Vec3(1e-3, 1e-3, 1e-3).asDiagonal();
    c.terminal_riccati = true;
    c.stage_from_one = true;
    cases.push_back({"N=10, dl rate rows, S, Riccati terminal, stage_from_one", c});
  }
  {
    Params c = paper_config(100);  // auto: the stagewise path
    cases.push_back({"N=100 (stagewise)", c});
  }
  {
    Params c = paper_config(10);
    c.qp_path = 2;  // stagewise below the auto switch, with every option
    c.dl_rate_max = 0.05;
    c.S_l = 1.0;
    c.S_tau = Vec3(1e-3, 1e-3, 1e-3).asDiagonal();
    c.terminal_riccati = true;
    c.stage_from_one = true;
    cases.push_back({"N=10 stagewise, dl rate rows, S, Riccati terminal, stage_from_one", c});
  }
  {
    Params c = paper_config(20);
    c.qp_path = 2;
    c.qp_max_iter = 6;  // the stagewise iteration-limit path (6 interior-point iterations)
    c.max_sqp_iter = 3;
    cases.push_back({"N=20 stagewise, qp_max_iter=6, max_sqp_iter=3", c});
  }
  {
    Params c = paper_config(30);
    c.qp_path = 1;  // dense above the auto switch
    cases.push_back({"N=30 dense", c});
  }
  {
    Params c = paper_config(10);
    c.track_equilibrium_set = true;  // the target re-chosen in every prepare
    c.terminal_riccati = true;
    cases.push_back({"N=10, track_equilibrium_set", c});
    c.N = 20;  // the stagewise path
    c.set_twist_weight = 0.01;
    cases.push_back({"N=20, track_equilibrium_set", c});
  }
  // adaptive on, with a plant off in J and C, so that the estimate moves the model, sigma_eq
  // and (terminal_riccati) the re-solved terminal weight during the counted loop.
  ModelParams off = model_params(paper_config());
  off.J = 1.3 * off.J;
  off.J(0, 1) = off.J(1, 0) = 120.0;
  off.C += Vec3(0.2, 0.2, 0.2);
  const std::size_t first_adaptive = cases.size();
  {
    Params c = paper_config(2);
    c.adaptive = true;
    cases.push_back({"N=2, adaptive", c});
  }
  {
    Params c = paper_config(10);
    c.adaptive = true;
    c.adapt_rate_noise = 0.0;  // no excitation gate: an update every window
    c.adapt_window = 3;
    c.dl_rate_max = 0.1;
    c.S_l = 1000.0;
    c.S_tau = Vec3(0.1, 0.1, 0.1).asDiagonal();
    c.terminal_riccati = true;
    cases.push_back({"N=10 (recommended options), adaptive, window 3, no gate", c});
  }
  {
    Params c = paper_config(20);
    c.qp_path = 2;
    c.adaptive = true;
    c.terminal_riccati = true;
    cases.push_back({"N=20 stagewise, adaptive, Riccati terminal", c});
  }
  {
    Params c = paper_config(10);
    c.adaptive = true;  // the estimate moves the arm: the twist direction of Q follows
    c.adapt_rate_noise = 0.0;
    c.adapt_window = 3;
    c.track_equilibrium_set = true;
    cases.push_back({"N=10, adaptive, track_equilibrium_set", c});
  }
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Case& cs = cases[i];
    CAPTURE(cs.name);
    LoopStats st;
    const Counts n = run_counted_loop(cs.cfg, st, i >= first_adaptive ? &off : nullptr);
    MESSAGE(cs.name << ": operator new " << n.news << ", delete " << n.deletes << ", malloc "
                    << n.mallocs << " over " << st.steps << " samples; QP iterations total "
                    << st.qp_iter_total << " (max " << st.max_qp_iter << "), torque-saturated samples "
                    << st.torque_saturated << ", output active-set changes "
                    << st.active_set_changes << ", re-linearised " << st.relinearized);
    CHECK(n.news == 0);
    CHECK(n.deletes == 0);
    CHECK(n.mallocs == 0);
    CHECK(st.all_in_bounds);
    CHECK(st.invalid == 2);
    // The loop really did exercise the active set (otherwise the test proves little).
    CHECK(st.torque_saturated > 0);
    CHECK(st.active_set_changes > 0);
    CHECK(st.qp_iter_total > 0);
    if (cs.cfg.adaptive) CHECK(st.estimator_updates > 0);  // the estimate did move the model
  }
}

TEST_CASE("Plant::advance and run_closed_loop allocate nothing (tension per substep, noise, mismatch)") {
  const Params cfg = paper_config(2);
  PlantParams pp;  // the paper's debris, 20 substeps
  pp.J(0, 1) = pp.J(1, 0) = 30.0;  // model mismatch: the plant is not the controller's model
  pp.C += Vec3(0.02, -0.01, 0.03);
  const int K = 600;  // 60 s: the TM moves and the thrusters saturate
  // Every buffer is the caller's, made outside the counted region.
  std::vector<double> plant_T(static_cast<std::size_t>(K) * 20 * 3), meas_T(K * 3), sn(K * 3), wn(K * 3);
  for (int i = 0; i < K * 20; ++i) {  // a tension that changes at every substep
    plant_T[3 * i] = 0.0;
    plant_T[3 * i + 1] = 75.0 + 5.0 * std::sin(0.01 * i);
    plant_T[3 * i + 2] = 1.0;
  }
  for (int k = 0; k < K; ++k)
    for (int j = 0; j < 3; ++j) {
      meas_T[3 * k + j] = plant_T[3 * 20 * k + j];
      sn[3 * k + j] = 1e-3 * std::sin(1.0 + k + j);
      wn[3 * k + j] = 1e-4 * std::cos(2.0 + k - j);
    }
  ClosedLoopStorage store(K);
  const ClosedLoopRecord out = store.record();
  ClosedLoopInput in;
  in.samples = K;
  in.omega0 = Vec3(0.05, -0.03, 0.04);
  in.plant_tension = plant_T.data();
  in.measured_tension = meas_T.data();
  in.sigma_noise = sn.data();
  in.omega_noise = wn.data();
  Controller ctrl(cfg);
  Params adaptive_cfg = cfg;
  adaptive_cfg.adaptive = true;
  Controller adaptive_ctrl(adaptive_cfg);
  Plant plant(pp);
  int done = 0, done_adaptive = 0;
  Counts n{};
  {
    Counting c;
    Vec3 s = Vec3::Zero(), w(0.01, 0.0, 0.0);
    plant.advance(s, w, Vec4(0.1, 1.0, 0.0, 0.0), nullptr, 0.05);
    plant.advance(s, w, Vec4(0.1, 1.0, 0.0, 0.0), plant_T.data());
    done = run_closed_loop(ctrl, plant, in, out);
    done_adaptive = run_closed_loop(adaptive_ctrl, plant, in, out);
    n = counts();
  }
  CHECK(done == K);
  CHECK(done_adaptive == K);
  CHECK(adaptive_ctrl.estimator().counts().updates > 0);  // the estimator did run
  CHECK(n.total() == 0);
  double dl_max = 0.0;
  for (int k = 0; k < K; ++k) dl_max = std::max(dl_max, store.u[4 * k]);
  CHECK(dl_max > 0.0);  // the loop really moved the TM
}

TEST_CASE("DenseQp factorize/solve allocate nothing") {
  const int n = 12, m = 6;
  DenseQp qp(n, m);
  std::vector<double> H(n * n), g(n), lb(n), ub(n), A(m * n), lbA(m), ubA(m), z(n);
  // Deterministic, well-conditioned data: H = I + 0.1 * (pattern), rows with mixed signs.
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) H[i + j * n] = (i == j ? 2.0 : 0.0) + 0.1 / (1.0 + i + j);
  for (int r = 0; r < m; ++r)
    for (int j = 0; j < n; ++j) A[r + j * m] = ((r + 2 * j) % 5) - 2.0;
  const double inf = std::numeric_limits<double>::infinity();
  int optimal = 0, iters = 0;
  Counts cnt{};
  {
    Counting c;
    for (int rep = 0; rep < 200; ++rep) {
      for (int i = 0; i < n; ++i) {
        g[i] = ((rep * 7 + i * 3) % 11) - 5.0;
        lb[i] = (i % 4 == 0) ? -inf : -1.0 - 0.001 * rep;
        ub[i] = (i % 5 == 0) ? inf : 0.5 + 0.001 * rep;
      }
      for (int r = 0; r < m; ++r) {
        lbA[r] = (r % 2) ? -inf : -1.5;
        ubA[r] = 1.0 + 0.1 * r;
      }
      if (rep % 10 == 0) {
        H[1 + 0 * n] = H[0 + 1 * n] = 0.1 + 0.001 * rep;  // new Hessian now and then
        qp.factorize(n, H.data());
      }
      const QpStatus s = qp.solve(m, g.data(), lb.data(), ub.data(), A.data(), lbA.data(),
                                  ubA.data(), z.data(), rep % 3 != 0);
      if (s == QpStatus::kOptimal) ++optimal;
      iters += qp.iterations();
      // The combined form, bounds only.
      qp.solve(n, 0, H.data(), g.data(), lb.data(), ub.data(), nullptr, nullptr, nullptr,
               z.data(), true);
      iters += qp.iterations();
    }
    // Error paths allocate nothing either.
    g[0] = std::numeric_limits<double>::quiet_NaN();
    qp.solve(m, g.data(), lb.data(), ub.data(), A.data(), lbA.data(), ubA.data(), z.data(), true);
    lb[1] = 2.0;
    ub[1] = 1.0;
    g[0] = 0.0;
    qp.solve(m, g.data(), lb.data(), ub.data(), A.data(), lbA.data(), ubA.data(), z.data(), true);
    cnt = counts();
  }
  MESSAGE("DenseQp: operator new " << cnt.news << ", delete " << cnt.deletes << ", malloc "
                                   << cnt.mallocs << "; " << optimal << "/200 optimal, "
                                   << iters << " active-set changes");
  CHECK(cnt.total() == 0);
  CHECK(optimal > 0);
  CHECK(iters > 0);
}

TEST_CASE("InertiaEstimator updates, rejections and guard fallbacks allocate nothing") {
  Params p;
  p.adaptive = true;
  p.adapt_rate_noise = 0.0;
  p.adapt_J_range = 0.9;
  PlantParams fake;  // data of a J with a negative entry: the guard has to fall back
  fake.J(0, 0) = -800.0;
  Plant plant(fake);
  std::vector<IntervalData> data(300);
  Vec3 s(0.1, 0.0, 0.2), w(0.01, 0.0, 0.0);
  for (int k = 0; k < 300; ++k) {
    IntervalData& d = data[static_cast<std::size_t>(k)];
    d.sigma_a = s;
    d.omega_a = w;
    d.T_a = d.T_b = fake.T;
    d.u = Vec4(0.5 + 0.45 * std::sin(0.37 * k), 12.0 * std::sin(0.11 * k), 12.0 * std::sin(0.07 * k + 1.1),
               12.0 * std::cos(0.05 * k));
    plant.advance(s, w, d.u);
    d.sigma_b = s;
    d.omega_b = w;
  }
  data[7].omega_b(0) = std::numeric_limits<double>::quiet_NaN();  // one rejected interval
  InertiaEstimator est;
  Counts n{};
  {
    Counting c;
    est.reset(p);
    for (const IntervalData& d : data) est.add_interval(d, p);
    n = counts();
  }
  MESSAGE("estimator: updates " << est.counts().updates << ", fallbacks " << est.counts().fallbacks << ", rejected "
                                << est.counts().rejected);
  CHECK(est.counts().updates > 0);
  CHECK(est.counts().fallbacks > 0);
  CHECK(est.counts().rejected == 1);
  CHECK(n.total() == 0);
}
