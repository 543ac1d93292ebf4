/* The controller in a static buffer this program owns, with no heap allocation at all.
 *
 * The program defines malloc, calloc, realloc, free, aligned_alloc, posix_memalign and memalign
 * itself (forwarding to glibc's __libc_* functions), so every heap call in the process is seen:
 * the library's, and libstdc++'s (operator new, exceptions) too. It then checks, in one process:
 *
 *   1. static buffer: tsr_rt_params_init + tsr_rt_validate + tsr_rt_memsize + tsr_rt_create_in
 *      in a static array + a closed loop of STEPS samples on a plant of its own + tsr_rt_destroy
 *      make ZERO heap calls; so do the rejected create_in calls (misaligned, too small buffer)
 *      and tsr_rt_validate and tsr_rt_memsize of a rejected parameter set (the validator writes
 *      its message in place);
 *   2. the hook counts: the same loop through tsr_rt_create makes exactly one malloc and one
 *      free.
 *
 * It prints every count and exits 0 only if all checks hold.
 * Usage: static_buffer [N]          (horizon, default 2 = the paper scenario)
 *        static_buffer --memsize    (tsr_rt_memsize of the paper scenario for N = 1, 2, 10, 50) */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <tsr_rt/tsr_rt.h>

#ifndef __GLIBC__
#error "the allocation hook forwards to glibc's __libc_malloc family"
#endif

/* ---- allocation hook ------------------------------------------------------------------- */
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void __libc_free(void*);

typedef struct { long malloc_, calloc_, realloc_, free_, aligned; } counts_t;
static counts_t g_counts;
static int g_counting; /* single-threaded program: a plain flag */

static long total(const counts_t* c) { return c->malloc_ + c->calloc_ + c->realloc_ + c->free_ + c->aligned; }
static void count_start(void) { memset(&g_counts, 0, sizeof g_counts); g_counting = 1; }
static counts_t count_stop(void) { g_counting = 0; return g_counts; }

void* malloc(size_t n) { if (g_counting) ++g_counts.malloc_; return __libc_malloc(n); }
void* calloc(size_t k, size_t n) { if (g_counting) ++g_counts.calloc_; return __libc_calloc(k, n); }
void* realloc(void* p, size_t n) { if (g_counting) ++g_counts.realloc_; return __libc_realloc(p, n); }
void free(void* p) { if (p != NULL && g_counting) ++g_counts.free_; __libc_free(p); }
void* memalign(size_t a, size_t n) { if (g_counting) ++g_counts.aligned; return __libc_memalign(a, n); }
void* aligned_alloc(size_t a, size_t n) { if (g_counting) ++g_counts.aligned; return __libc_memalign(a, n); }
int posix_memalign(void** out, size_t a, size_t n) {
  void* p;
  if (g_counting) ++g_counts.aligned;
  if (a < sizeof(void*) || (a & (a - 1)) != 0) return EINVAL;
  p = __libc_memalign(a, n);
  if (p == NULL) return ENOMEM;
  *out = p;
  return 0;
}

static void print_counts(const char* what, const counts_t* c) {
  printf("%s: %ld heap calls (malloc %ld, calloc %ld, realloc %ld, free %ld, aligned %ld)\n", what, total(c),
         c->malloc_, c->calloc_, c->realloc_, c->free_, c->aligned);
}

/* ---- the instance's memory: a static array, sized at compile time ----------------------- */
#define STATIC_BUFFER_BYTES (128u * 1024u) /* fits N <= 14 (tsr_rt_memsize grows ~560 N^2) */
static _Alignas(TSR_RT_BUFFER_ALIGNMENT) unsigned char g_buffer[STATIC_BUFFER_BYTES];

/* ---- plant: rigid body with the tether torque, RK4 (written for this test) -------------- */
typedef struct {
  double J[3][3], Jinv[3][3];
  double base[3]; /* C + l0 a: lever arm at dl = 0, body frame [m] */
  double axis[3]; /* TM axis a */
  double T[3];    /* tension, LVLH [N] */
} plant_t;

static void cross3(const double a[3], const double b[3], double out[3]) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}
static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static void mat_vec(const double M[3][3], const double v[3], double out[3]) {
  for (int i = 0; i < 3; ++i) out[i] = M[i][0] * v[0] + M[i][1] * v[1] + M[i][2] * v[2];
}

/* R(sigma) v for the MRP DCM (LVLH -> body): v - 4(1-s2)/(1+s2)^2 s x v + 8/(1+s2)^2 s x (s x v). */
static void dcm_apply(const double s[3], const double v[3], double out[3]) {
  const double s2 = dot3(s, s), den = (1.0 + s2) * (1.0 + s2);
  double sv[3], ssv[3];
  cross3(s, v, sv);
  cross3(s, sv, ssv);
  for (int i = 0; i < 3; ++i) out[i] = v[i] - 4.0 * (1.0 - s2) / den * sv[i] + 8.0 / den * ssv[i];
}

static void derivative(const plant_t* pl, const double x[6], const double u[4], double dx[6]) {
  const double* s = x;
  const double* w = x + 3;
  const double s2 = dot3(s, s), sw = dot3(s, w);
  double sxw[3], lever[3], Tb[3], torque[3], Jw[3], gyro[3], rhs[3];
  cross3(s, w, sxw);
  for (int i = 0; i < 3; ++i) dx[i] = 0.25 * ((1.0 - s2) * w[i] + 2.0 * sxw[i] + 2.0 * sw * s[i]);
  for (int i = 0; i < 3; ++i) lever[i] = pl->base[i] + u[0] * pl->axis[i];
  dcm_apply(s, pl->T, Tb);
  cross3(lever, Tb, torque);
  mat_vec(pl->J, w, Jw);
  cross3(w, Jw, gyro);
  for (int i = 0; i < 3; ++i) rhs[i] = torque[i] + u[1 + i] - gyro[i];
  mat_vec(pl->Jinv, rhs, dx + 3);
}

static void plant_advance(const plant_t* pl, double x[6], const double u[4], double dt) {
  const int sub = 20;
  const double h = dt / sub;
  for (int k = 0; k < sub; ++k) {
    double a[6], b[6], c[6], d[6], y[6];
    derivative(pl, x, u, a);
    for (int i = 0; i < 6; ++i) y[i] = x[i] + 0.5 * h * a[i];
    derivative(pl, y, u, b);
    for (int i = 0; i < 6; ++i) y[i] = x[i] + 0.5 * h * b[i];
    derivative(pl, y, u, c);
    for (int i = 0; i < 6; ++i) y[i] = x[i] + h * c[i];
    derivative(pl, y, u, d);
    for (int i = 0; i < 6; ++i) x[i] += h / 6.0 * (a[i] + 2.0 * b[i] + 2.0 * c[i] + d[i]);
    const double s2 = dot3(x, x);
    if (s2 > 1.0) for (int i = 0; i < 3; ++i) x[i] = -x[i] / s2; /* same attitude, |s| <= 1 */
  }
}

static void plant_init(plant_t* pl, const tsr_rt_params* p) {
  const double(*J)[3] = (const double(*)[3])p->J;
  double det;
  memcpy(pl->J, p->J, sizeof pl->J);
  /* inverse by cofactors */
  pl->Jinv[0][0] = J[1][1] * J[2][2] - J[1][2] * J[2][1];
  pl->Jinv[0][1] = J[0][2] * J[2][1] - J[0][1] * J[2][2];
  pl->Jinv[0][2] = J[0][1] * J[1][2] - J[0][2] * J[1][1];
  pl->Jinv[1][0] = J[1][2] * J[2][0] - J[1][0] * J[2][2];
  pl->Jinv[1][1] = J[0][0] * J[2][2] - J[0][2] * J[2][0];
  pl->Jinv[1][2] = J[0][2] * J[1][0] - J[0][0] * J[1][2];
  pl->Jinv[2][0] = J[1][0] * J[2][1] - J[1][1] * J[2][0];
  pl->Jinv[2][1] = J[0][1] * J[2][0] - J[0][0] * J[2][1];
  pl->Jinv[2][2] = J[0][0] * J[1][1] - J[0][1] * J[1][0];
  det = J[0][0] * pl->Jinv[0][0] + J[0][1] * pl->Jinv[1][0] + J[0][2] * pl->Jinv[2][0];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) pl->Jinv[i][j] /= det;
  pl->axis[0] = cos(p->beta) * sin(p->alpha);
  pl->axis[1] = cos(p->beta) * cos(p->alpha);
  pl->axis[2] = sin(p->beta);
  for (int i = 0; i < 3; ++i) {
    pl->base[i] = p->C[i] + p->l0 * pl->axis[i];
    pl->T[i] = p->T[i];
  }
}

/* ---- closed loop ------------------------------------------------------------------------ */
#define STEPS 400

typedef struct {
  double x0_norm, x_end_norm; /* |error state| at the first and the last sample */
  int not_ok;                 /* samples whose status was not TSR_RT_OK */
  int out_of_bounds;          /* controls outside [0, dl_max] x [tau_min, tau_max] */
} loop_t;

/* Runs STEPS samples from rest at the LVLH attitude. No allocation, no output. */
static void closed_loop(tsr_rt_controller* c, const tsr_rt_params* p, loop_t* r) {
  plant_t pl;
  double x[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0}, u[4];
  tsr_rt_info info;
  plant_init(&pl, p);
  memset(r, 0, sizeof *r);
  for (int k = 0; k < STEPS; ++k) {
    const tsr_rt_status st = tsr_rt_feedback(c, x, x + 3, u, &info);
    if (st != TSR_RT_OK) ++r->not_ok;
    if (!(u[0] >= 0.0 && u[0] <= p->dl_max)) ++r->out_of_bounds;
    for (int i = 0; i < 3; ++i)
      if (!(u[1 + i] >= p->tau_min[i] && u[1 + i] <= p->tau_max[i])) ++r->out_of_bounds;
    tsr_rt_prepare(c, NULL);
    {
      const double n = sqrt(dot3(info.x, info.x) + dot3(info.x + 3, info.x + 3));
      if (k == 0) r->x0_norm = n;
      r->x_end_norm = n;
    }
    plant_advance(&pl, x, u, p->dT);
  }
}

static int g_failures;
#define CHECK(cond, ...)                                      \
  do {                                                        \
    if (!(cond)) {                                            \
      ++g_failures;                                           \
      printf("FAILED: %s: ", #cond);                          \
      printf(__VA_ARGS__);                                    \
      printf("\n");                                           \
    }                                                         \
  } while (0)

static void report_loop(const char* what, const loop_t* r) {
  printf("%s: %d samples, |x| %.4f -> %.4f, %d not ok, %d out of bounds\n", what, STEPS, r->x0_norm,
         r->x_end_norm, r->not_ok, r->out_of_bounds);
}

int main(int argc, char** argv) {
  tsr_rt_params p;
  tsr_rt_controller* c = NULL;
  char msg[160];
  size_t need;
  tsr_rt_status st, st_misaligned, st_small;
  tsr_rt_refusal kind;
  tsr_rt_controller *c_misaligned = (tsr_rt_controller*)g_buffer, *c_small = (tsr_rt_controller*)g_buffer;
  unsigned long footprint;
  loop_t loop;
  counts_t n;
  int N = 2;

  if (argc > 1 && strcmp(argv[1], "--memsize") == 0) {
    const int horizons[] = {1, 2, 10, 50};
    tsr_rt_params_init(&p);
    for (int i = 0; i < 4; ++i) {
      p.N = horizons[i];
      p.dl_rate_max = INFINITY;
      need = tsr_rt_memsize(&p);
      p.dl_rate_max = 0.1;
      printf("tsr_rt_memsize paper scenario N=%d: %zu bytes (with the TM speed limit rows: %zu)\n", horizons[i],
             need, tsr_rt_memsize(&p));
    }
    return 0;
  }
  if (argc > 1) N = atoi(argv[1]);

  /* 1. Static buffer: memsize, create_in, the loop, destroy: no heap call at all. */
  count_start();
  tsr_rt_params_init(&p);
  p.N = N;
  kind = tsr_rt_validate(&p, msg, (int)sizeof msg);
  need = tsr_rt_memsize(&p);
  if (need == 0 || need > sizeof g_buffer) {
    count_stop();
    printf("tsr_rt_memsize(N=%d) = %zu: 0 (invalid) or above the static buffer's %zu bytes\n", N, need,
           sizeof g_buffer);
    return 2;
  }
  st_misaligned = tsr_rt_create_in(&p, g_buffer + 8, sizeof g_buffer - 8, &c_misaligned, NULL, 0);
  st_small = tsr_rt_create_in(&p, g_buffer, need - 1, &c_small, NULL, 0);
  st = tsr_rt_create_in(&p, g_buffer, sizeof g_buffer, &c, msg, (int)sizeof msg);
  if (st == TSR_RT_OK) {
    footprint = tsr_rt_footprint(c);
    closed_loop(c, &p, &loop);
    tsr_rt_destroy(c);
  }
  n = count_stop();
  printf("tsr_rt_memsize(N=%d): %zu bytes; static buffer: %zu bytes at %p\n", N, need, sizeof g_buffer,
         (void*)g_buffer);
  CHECK(st == TSR_RT_OK, "tsr_rt_create_in: %s: %s", tsr_rt_status_string(st), msg);
  if (st != TSR_RT_OK) return 1;
  CHECK(kind == TSR_RT_REFUSAL_NONE, "tsr_rt_validate refused the parameters create_in accepts: kind %d", (int)kind);
  CHECK(footprint == need, "footprint %lu != memsize %zu", footprint, need);
  CHECK(st_misaligned == TSR_RT_BUFFER_MISALIGNED && c_misaligned == NULL, "misaligned: %s",
        tsr_rt_status_string(st_misaligned));
  CHECK(st_small == TSR_RT_BUFFER_TOO_SMALL && c_small == NULL, "one byte short: %s", tsr_rt_status_string(st_small));
  report_loop("static buffer closed loop", &loop);
  CHECK(loop.not_ok == 0 && loop.out_of_bounds == 0, "statuses and bounds");
  CHECK(loop.x_end_norm < 0.5 * loop.x0_norm, "the loop must bring the error state down");
  print_counts("static buffer (params_init + validate + memsize + 2 rejected create_in + create_in + loop + destroy)",
               &n);
  CHECK(total(&n) == 0, "the static-buffer path must make no heap call");

  /* 2. The hook counts: the same through tsr_rt_create (one malloc, one free) ... */
  {
    loop_t heap_loop;
    count_start();
    st = tsr_rt_create(&p, &c, msg, (int)sizeof msg);
    if (st == TSR_RT_OK) {
      closed_loop(c, &p, &heap_loop);
      tsr_rt_destroy(c);
    }
    n = count_stop();
    CHECK(st == TSR_RT_OK, "tsr_rt_create: %s: %s", tsr_rt_status_string(st), msg);
    print_counts("tsr_rt_create path (create + loop + destroy)", &n);
    CHECK(n.malloc_ == 1 && n.free_ == 1 && total(&n) == 2, "tsr_rt_create: exactly one malloc and one free");
    CHECK(heap_loop.x_end_norm == loop.x_end_norm, "same controls in the heap instance");
  }
  /* A rejected parameter set is told so without a heap call: the validator runs before any
   * C++ object is built, and writes its message into the caller's array. */
  {
    size_t bad;
    tsr_rt_controller* none = NULL;
    char why[sizeof msg];
    p.N = 0;
    count_start();
    kind = tsr_rt_validate(&p, why, (int)sizeof why);
    bad = tsr_rt_memsize(&p);
    st = tsr_rt_create_in(&p, g_buffer, sizeof g_buffer, &none, msg, (int)sizeof msg);
    n = count_stop();
    print_counts("rejected params (N = 0; validate, memsize and create_in)", &n);
    CHECK(kind == TSR_RT_REFUSAL_FIELD && strcmp(why, msg) == 0, "validate(N = 0): kind %d, %s", (int)kind, why);
    CHECK(bad == 0, "memsize of N = 0 is 0");
    CHECK(st == TSR_RT_INVALID_PARAMS && none == NULL && strstr(msg, "N must be >= 1") != NULL,
          "create_in(N = 0): %s", msg);
    CHECK(total(&n) == 0, "rejected params: no heap call");
  }
  printf("%s\n", g_failures == 0 ? "static_buffer: all checks passed" : "static_buffer: FAILED");
  return g_failures == 0 ? 0 : 1;
}
