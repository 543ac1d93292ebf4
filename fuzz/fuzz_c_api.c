/* libFuzzer harness over the tsr_rt C API (tsr_rt.h).
 *
 * Each input is read as: one byte choosing how the parameters are drawn, the parameter
 * draws, then a sequence of calls (step / feedback / prepare / reset / set_tension / set_bounds, with
 * arbitrary doubles, NULL pointers now and then). Every output is checked against the
 * header's contract and the harness aborts (a libFuzzer finding) on any violation:
 *   - tsr_rt_create: OK, or INVALID_PARAMS / OUT_OF_MEMORY with out == NULL and a
 *     NUL-terminated message inside msg_len; tsr_rt_memsize is 0 for parameters the
 *     validator refuses and equals tsr_rt_footprint for accepted ones (the instance's block is exactly that
 *     size, so ASan sees any write past the layout); tsr_rt_validate refuses what create
 *     refuses, with the same message, and of valid-range parameters only by the numerical
 *     envelope (its kind, not its text);
 *   - step/feedback: a status in 0..5 (a sample with no navigation: 6, 7 or a QP's), u finite and inside [dl_min, dl_max] x [tau_min, tau_max]
 *     (the bounds in use: set_bounds changes them mid-sequence)
 *     exactly, the TM rate limit kept; status 4 exactly when the measurement is invalid
 *     (non-finite sigma/omega or a rate norm |omega| > 10 rad/s) and then u is the safe
 *     control (hold dl, zero thrust, clipped into the bounds) bit for bit;
 *   - NULL pointers and non-finite arguments: INVALID_ARGUMENT and nothing written;
 *   - info (when given) agrees with the returned status, its flags are 0/1.
 * With TSR_RT_FUZZ_STRICT=1 in the environment it also requires, for parameters drawn from
 * the valid ranges, a finite error state info.x on every valid measurement and a non-NaN
 * cost whenever the status is OK (stricter than the header promises; for exploring).
 *
 * LLVMFuzzerInitialize runs the fixed API contract checks once (NULL pointers, create
 * messages, status strings), so they run on every fuzz campaign and regression replay.
 * Build and run: fuzz/README.md.
 */
#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tsr_rt/tsr_rt.h"

#define MAX_OPS 64      /* calls per input (and a work budget below): executions stay short */

static int g_strict = 0;
static int g_verbose = 0;  /* TSR_RT_FUZZ_VERBOSE=1: print the parameters and every call (reproducers) */
static int g_max_n = 0;    /* TSR_RT_FUZZ_MAX_N=k: garbage N reduced modulo k (0 = any int) */
static int g_riccati = 0;  /* TSR_RT_FUZZ_RICCATI=1: draw terminal_riccati = 1 too (slow creates) */

#define CHECK(cond, ...)                                                        \
  do {                                                                          \
    if (!(cond)) {                                                              \
      fprintf(stderr, "\ntsr_rt fuzz: contract violated: %s\n  at %s:%d\n  ", #cond, \
              __FILE__, __LINE__);                                              \
      fprintf(stderr, __VA_ARGS__);                                             \
      fprintf(stderr, "\n");                                                    \
      abort();                                                                  \
    }                                                                           \
  } while (0)

static void print_vec(const char* name, const double* v, int n) {
  fprintf(stderr, "%s = [", name);
  for (int i = 0; i < n; ++i) fprintf(stderr, "%s%.17g", i ? ", " : "", v[i]);
  fprintf(stderr, "]\n");
}

/* ---- byte reader ------------------------------------------------------------------- */
typedef struct {
  const uint8_t* p;
  size_t n;
  int step;  /* +1: from the start; -1: the tail reader, from the last byte backwards */
} reader;

static uint8_t rd_u8(reader* r) {
  if (r->n == 0) return 0;
  r->n--;
  const uint8_t b = *r->p;
  r->p += r->step;
  return b;
}
static uint16_t rd_u16(reader* r) { return (uint16_t)(rd_u8(r) | (rd_u8(r) << 8)); }
static uint32_t rd_u32(reader* r) { return (uint32_t)rd_u16(r) | ((uint32_t)rd_u16(r) << 16); }
static double rd_raw(reader* r) {
  uint64_t b = (uint64_t)rd_u32(r) | ((uint64_t)rd_u32(r) << 32);
  double d;
  memcpy(&d, &b, sizeof d);
  return d;
}
static double rd_unit(reader* r) { return rd_u16(r) / 65535.0; }
static double rd_range(reader* r, double lo, double hi) { return lo + (hi - lo) * rd_unit(r); }
static double rd_log(reader* r, double lo, double hi) { return exp(rd_range(r, log(lo), log(hi))); }

static const double k_special[] = {
    0.0, -0.0, NAN, INFINITY, -INFINITY, 1e300, -1e300, DBL_MAX, -DBL_MAX, DBL_MIN,
    4.9406564584124654e-324, 1.0, -1.0, 10.0, 10.000000000000002, -10.0, 9.999999999999998,
    1e154, 1e-154, 1e-300, 0.5, 2.0, 1e8, -1e8};
#define N_SPECIAL (sizeof k_special / sizeof k_special[0])

/* An arbitrary double, biased towards the interesting ones. */
static double rd_value(reader* r, double scale) {
  const uint8_t m = rd_u8(r);
  switch (m % 16) {
    case 0: case 1: case 2: case 3: case 4: case 5:
      return rd_range(r, -1.0, 1.0) * scale;
    case 6: case 7:
      return rd_range(r, -1.0, 1.0) * pow(10.0, rd_range(r, -12.0, 12.0));
    case 8: case 9:
      return rd_raw(r);
    case 10: case 11:
      return k_special[rd_u8(r) % N_SPECIAL];
    default:
      return rd_range(r, -1.0, 1.0) * scale * 1e-3;
  }
}

/* ---- parameters ------------------------------------------------------------------- */
/* Every field of tsr_rt_params, from the schema's X-macro (tsr_rt_params.h): the garbage
 * draws, the printout and the coverage check below follow the schema, with no list here. */
enum {
#define FIELD_ENUM(name, kind, rows, cols) FIELD_##name,
  TSR_RT_PARAMS_C_FIELDS(FIELD_ENUM)
#undef FIELD_ENUM
  N_FIELDS
};

/* Garbage ints, reduced where a huge valid value only makes every call slow. */
static int garbage_int(int field, int iv) {
  switch (field) {
    case FIELD_m: return iv % 16;
    case FIELD_N: return g_max_n > 0 ? iv % g_max_n : iv;
    case FIELD_max_sqp_iter: return iv % 8;
    case FIELD_qp_max_iter: return iv % 1000;
    case FIELD_adapt_window: return iv % 100000;
    default: return iv;
  }
}

/* Any one element of any field: any double, any int (bools take any int too). */
static void garbage_field(reader* r, tsr_rt_params* p) {
  const int f = rd_u8(r) % N_FIELDS;
  const uint8_t at = rd_u8(r);
  const double v = rd_value(r, 100.0);
  const int iv = (int)(int32_t)rd_u32(r);
  switch (f) {
#define SET_REAL(name, n) ((double*)&p->name)[at % (n)] = v
#define SET_INT(name, n) p->name = garbage_int(FIELD_##name, iv)
#define SET_BOOL(name, n) p->name = iv
#define FIELD_SET(name, kind, rows, cols) \
  case FIELD_##name:                      \
    SET_##kind(name, (rows) * (cols));    \
    break;
    TSR_RT_PARAMS_C_FIELDS(FIELD_SET)
#undef FIELD_SET
#undef SET_REAL
#undef SET_INT
#undef SET_BOOL
    default: break;
  }
}

/* The fields that came after the first corpus, drawn from valid ranges. They read the input's
 * tail backwards (tail), so that the committed regression inputs still decode, from the front,
 * to the parameters and calls they were found with. A zero byte (also what an exhausted reader
 * gives) keeps each field's default. */
static void draw_later_fields(reader* t, tsr_rt_params* p) {
  p->dl_min = rd_u8(t) < 200 ? 0.0 : p->dl_max * rd_range(t, 0.0, 1.0);
  p->track_equilibrium_set = rd_u8(t) >= 200;
  p->set_twist_weight = rd_u8(t) < 128 ? 0.0 : rd_range(t, 0.0, 1.0);
  p->sqp_tol = rd_u8(t) < 200 ? p->sqp_tol : rd_log(t, 1e-12, 1e-3);
  p->qp_path = rd_u8(t) % 3;
  p->qp_warm_start = rd_u8(t) < 220;
  p->relinearize_threshold = rd_u8(t) < 200 ? p->relinearize_threshold : rd_log(t, 1e-3, 2.0);
  p->slack_tension = rd_u8(t) < 200 ? p->slack_tension : rd_log(t, 1e-3, 20.0);
  p->follow_tension = rd_u8(t) < 230;
  p->max_predicted_samples = rd_u8(t) < 200 ? p->max_predicted_samples : rd_u8(t) % 30;
  p->tension_timeout = rd_u8(t) < 200 ? INFINITY : rd_log(t, 0.05, 10.0);
  p->max_measured_rate = rd_u8(t) < 200 ? p->max_measured_rate : rd_log(t, 0.5, 50.0);
  p->adaptive = rd_u8(t) >= 200;
  p->adapt_window = rd_u8(t) < 200 ? p->adapt_window : 1 + rd_u8(t) % 30;
  p->adapt_forgetting = rd_u8(t) < 200 ? p->adapt_forgetting : rd_range(t, 0.5, 1.0);
  p->adapt_residual_std = rd_u8(t) < 200 ? p->adapt_residual_std : rd_log(t, 1e-3, 10.0);
  p->adapt_rate_noise = rd_u8(t) < 200 ? p->adapt_rate_noise : (rd_u8(t) < 64 ? 0.0 : rd_log(t, 1e-6, 1e-2));
  p->adapt_excitation = rd_u8(t) < 200 ? p->adapt_excitation : rd_range(t, 0.0, 100.0);
  p->adapt_J_range = rd_u8(t) < 200 ? p->adapt_J_range : rd_range(t, 0.01, 1.0);
  p->adapt_C_range = rd_u8(t) < 200 ? p->adapt_C_range : rd_log(t, 1e-3, 5.0);
  p->adapt_max_step = rd_u8(t) < 200 ? p->adapt_max_step : rd_range(t, 0.01, 1.0);
}

static int draw_params(reader* r, reader* tail, tsr_rt_params* p) {
  tsr_rt_params_init(p);
  const uint8_t mode = rd_u8(r);
  const int keep_paper = mode < 24;  /* ~10%: the paper scenario as it is */
  if (!keep_paper) {
    /* A body's inertia: J = tr(S) I - S for a positive definite second-moment matrix S (its
     * off-diagonal correlations within 0.3 keep it definite), so that the principal moments
     * obey the triangle inequality that tsr_rt_validate requires of J. */
    const double s0 = rd_log(r, 0.5, 5e4), s1 = rd_log(r, 0.5, 5e4), s2 = rd_log(r, 0.5, 5e4);
    const double f01 = rd_range(r, -0.3, 0.3), f02 = rd_range(r, -0.3, 0.3), f12 = rd_range(r, -0.3, 0.3);
    const double S01 = f01 * sqrt(s0 * s1), S02 = f02 * sqrt(s0 * s2), S12 = f12 * sqrt(s1 * s2);
    const double J[9] = {s1 + s2, -S01, -S02, -S01, s0 + s2, -S12, -S02, -S12, s0 + s1};
    memcpy(p->J, J, sizeof J);
    for (int i = 0; i < 3; ++i) p->C[i] = rd_range(r, -5.0, 5.0);
    p->alpha = rd_range(r, -3.2, 3.2);
    p->beta = rd_range(r, -1.6, 1.6);
    p->l0 = rd_log(r, 0.05, 10.0);
    const double tm = rd_log(r, 1e-3, 1e4);
    double t[3] = {rd_range(r, -1, 1), rd_range(r, -1, 1), rd_range(r, -1, 1)};
    const double tn = sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
    for (int i = 0; i < 3; ++i) p->T[i] = tn > 1e-3 ? t[i] / tn * tm : (i == 1 ? tm : 0.0);
    /* sigma_eq must be an equilibrium of the drawn geometry (tsr_rt_create refuses others):
     * the point of the equilibrium circle nearest a random reference attitude, in its short
     * form, on or near the shadow boundary, or as its long shadow (-s/|s|^2, the same attitude). */
    const uint8_t sm = rd_u8(r);
    double ref[3] = {rd_range(r, -1, 1), rd_range(r, -1, 1), rd_range(r, -1, 1)};
    double s[3] = {0.0, 0.0, 0.0};
    if (tsr_rt_equilibrium(p->C, p->alpha, p->beta, p->l0, p->T, sm % 4 == 3 ? NULL : ref, s) == TSR_RT_OK) {
      const double s2 = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
      for (int i = 0; i < 3; ++i) p->sigma_eq[i] = (sm % 4 == 1 && s2 > 1e-6) ? -s[i] / s2 : s[i];
    }
    p->dT = rd_log(r, 0.005, 1.0);
    p->m = 1 + rd_u8(r) % 8;
    const uint8_t nb = rd_u8(r);
    p->N = nb < 180 ? 1 + nb % 5 : nb < 250 ? 6 + nb % 10 : 16 + nb % 35;
    for (int i = 0; i < 36; ++i) p->Q[i] = 0.0;
    for (int i = 0; i < 6; ++i) p->Q[i * 7] = rd_u8(r) < 25 ? 0.0 : rd_log(r, 1e-3, 1e5);
    p->R_l = rd_log(r, 1e-4, 1e3);
    for (int i = 0; i < 9; ++i) p->R_tau[i] = 0.0;
    for (int i = 0; i < 3; ++i) p->R_tau[i * 4] = rd_log(r, 1e-6, 10.0);
    p->dl_max = rd_u8(r) < 8 ? 0.0 : rd_log(r, 1e-4, 10.0);
    const uint8_t bm = rd_u8(r);
    for (int i = 0; i < 3; ++i) {
      const double hi = rd_log(r, 1e-3, 1e3);
      if (bm < 200) {  /* a box around zero */
        p->tau_max[i] = hi;
        p->tau_min[i] = -hi * rd_range(r, 0.0, 2.0);
      } else {  /* a box that excludes zero thrust (or a single point) */
        const double lo = hi * rd_range(r, 0.0, 1.0);
        const int neg = bm & 1;
        p->tau_min[i] = neg ? -hi : lo;
        p->tau_max[i] = neg ? -lo : hi;
      }
    }
    p->terminal_weight = rd_u8(r) < 150 ? 0.0 : rd_range(r, 0.0, 100.0);
    p->terminal_soft = rd_u8(r) < 180 ? 0.0 : rd_log(r, 1e-3, 1e4);
    p->S_l = rd_u8(r) < 150 ? 0.0 : rd_log(r, 1e-4, 100.0);
    for (int i = 0; i < 9; ++i) p->S_tau[i] = 0.0;
    if (rd_u8(r) >= 150)
      for (int i = 0; i < 3; ++i) p->S_tau[i * 4] = rd_log(r, 1e-5, 1.0);
    /* The DARE fixed-point iteration in tsr_rt_create can run up to 10^6 iterations
     * (0.2 s optimised, tens of seconds under ASan): only on request (TSR_RT_FUZZ_RICCATI=1).
     * tests/test_properties.py covers terminal_riccati on the optimised build. */
    p->terminal_riccati = g_riccati && rd_u8(r) < 16;
    p->stage_from_one = rd_u8(r) < 80;
    p->dl_rate_max = rd_u8(r) < 150 ? INFINITY : rd_log(r, 1e-4, 1.0);
    p->max_sqp_iter = rd_u8(r) < 230 ? 1 : 2 + rd_u8(r) % 3;
    p->qp_max_iter = rd_u8(r) < 230 ? 500 : 1 + rd_u8(r) % 20;
    draw_later_fields(tail, p);
  }
  /* ~1 in 8: garbage in a few fields (any double, any int). */
  int garbage = 0;
  if (mode >= 224) {
    garbage = 1;
    const int k = 1 + rd_u8(r) % 4;
    for (int j = 0; j < k; ++j) {
      const uint8_t f = rd_u8(r) % 24;
      const double v = rd_value(r, 100.0);
      const int iv = (int)(int32_t)rd_u32(r);
      switch (f) {
        case 0: p->J[rd_u8(r) % 9] = v; break;
        case 1: p->C[rd_u8(r) % 3] = v; break;
        case 2: p->alpha = v; break;
        case 3: p->beta = v; break;
        case 4: p->l0 = v; break;
        case 5: p->T[rd_u8(r) % 3] = v; break;
        case 6: p->sigma_eq[rd_u8(r) % 3] = v; break;
        case 7: p->dT = v; break;
        case 8: p->m = iv % 16; break;  /* small: a huge valid m makes every step slow */
        case 9: p->N = g_max_n > 0 ? iv % g_max_n : iv; break;
        case 10: p->Q[rd_u8(r) % 36] = v; break;
        case 11: p->R_l = v; break;
        case 12: p->R_tau[rd_u8(r) % 9] = v; break;
        case 13: p->dl_max = v; break;
        case 14: p->tau_min[rd_u8(r) % 3] = v; break;
        case 15: p->tau_max[rd_u8(r) % 3] = v; break;
        case 16: p->terminal_weight = v; break;
        case 17: p->terminal_soft = v; break;
        case 18: p->S_l = v; break;
        case 19: p->S_tau[rd_u8(r) % 9] = v; break;
        case 20: p->dl_rate_max = v; break;
        case 21: p->max_sqp_iter = iv % 8; break;
        case 22: p->qp_max_iter = iv % 1000; break;
        default: p->stage_from_one = iv; break;
      }
    }
    /* and in any field of the schema (the cases above are the first corpus's 24). */
    const int more = rd_u8(tail) % 3;
    for (int j = 0; j < more; ++j) garbage_field(tail, p);
  }
  return garbage;
}

static void print_params(const tsr_rt_params* p, int garbage) {
  fprintf(stderr, "params (%s):\n", garbage ? "with garbage fields" : "valid ranges");
#define PRINT_REAL(name, n) print_vec("  " #name, (const double*)&p->name, n)
#define PRINT_INT(name, n) fprintf(stderr, "  " #name " = %d\n", (int)p->name)
#define PRINT_BOOL(name, n) PRINT_INT(name, n)
#define FIELD_PRINT(name, kind, rows, cols) PRINT_##kind(name, (rows) * (cols));
  TSR_RT_PARAMS_C_FIELDS(FIELD_PRINT)
#undef FIELD_PRINT
#undef PRINT_REAL
#undef PRINT_INT
#undef PRINT_BOOL
}

/* ---- the model of the contract ------------------------------------------------------ */
typedef struct {
  tsr_rt_params p;
  double dl_prev;  /* the TM length the controller holds (its u_prev[0]) */
  double T[3];     /* the last tension it was given */
} expect;

static double clampd(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

static int valid_measurement(const tsr_rt_params* p, const double s[3], const double w[3]) {
  for (int i = 0; i < 3; ++i)
    if (!isfinite(s[i]) || !isfinite(w[i])) return 0;
  /* Same expression, same order as the controller: |omega| > max_measured_rate is invalid. */
  return !(sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]) > p->max_measured_rate);
}

static void check_output(const expect* e, int status, const double s[3], const double w[3],
                         const double u[4], const tsr_rt_info* info, int strict) {
  const tsr_rt_params* p = &e->p;
  /* s == NULL: a sample with no navigation (tsr_rt_feedback_predicted). */
  const int predicted = s == NULL;
  const int valid = predicted || valid_measurement(p, s, w);
  if (status < 0 || status > 8 || (valid && status == 4) || (!valid && status != 4) ||
      !isfinite(u[0]) || !isfinite(u[1]) || !isfinite(u[2]) || !isfinite(u[3])) {
    if (!predicted) {
      print_vec("sigma", s, 3);
      print_vec("omega", w, 3);
    }
    print_vec("u", u, 4);
  }
  if (predicted) {
    CHECK(status == TSR_RT_PREDICTED || status == TSR_RT_NAVIGATION_LOST || (status >= 1 && status <= 3) ||
              status == TSR_RT_NOT_CONVERGED, "predicted sample gave status %d", status);
  } else {
    CHECK((status >= 0 && status <= 5) || status == TSR_RT_TENSION_STALE, "status %d", status);
  }
  CHECK(valid || status == TSR_RT_INVALID_MEASUREMENT, "invalid measurement gave status %d", status);
  CHECK(!valid || status != TSR_RT_INVALID_MEASUREMENT, "valid measurement gave status 4");
  for (int i = 0; i < 4; ++i) CHECK(isfinite(u[i]), "u[%d] = %g is not finite (status %d)", i, u[i], status);
  CHECK(u[0] >= p->dl_min && u[0] <= p->dl_max, "dl = %.17g outside [%.17g, %.17g] (status %d)", u[0], p->dl_min,
        p->dl_max, status);
  for (int i = 0; i < 3; ++i)
    CHECK(u[i + 1] >= p->tau_min[i] && u[i + 1] <= p->tau_max[i],
          "tau[%d] = %.17g outside [%.17g, %.17g] (status %d)", i, u[i + 1], p->tau_min[i], p->tau_max[i], status);
  if (isfinite(p->dl_rate_max)) {
    const double step = p->dl_rate_max * p->dT;
    const double tol = 1e-12 * (1.0 + fabs(e->dl_prev) + step);
    CHECK(u[0] >= e->dl_prev - step - tol && u[0] <= e->dl_prev + step + tol,
          "dl = %.17g moved more than %.17g from %.17g (status %d)", u[0], step, e->dl_prev, status);
  }
  if (status == TSR_RT_INVALID_MEASUREMENT || status == TSR_RT_NAVIGATION_LOST) {
    const double safe[4] = {clampd(e->dl_prev, p->dl_min, p->dl_max), clampd(0.0, p->tau_min[0], p->tau_max[0]),
                            clampd(0.0, p->tau_min[1], p->tau_max[1]), clampd(0.0, p->tau_min[2], p->tau_max[2])};
    for (int i = 0; i < 4; ++i)
      CHECK(u[i] == safe[i], "safe control u[%d] = %.17g, expected %.17g", i, u[i], safe[i]);
  }
  if (info != NULL) {
    CHECK(info->status == status, "info.status %d != returned %d", info->status, status);
    CHECK(info->qp_status >= 0 && info->qp_status <= 4, "qp_status %d", info->qp_status);
    CHECK(info->relinearized == 0 || info->relinearized == 1, "relinearized %d", info->relinearized);
    CHECK(info->clipped == 0 || info->clipped == 1, "clipped %d", info->clipped);
    CHECK(info->slack == 0 || info->slack == 1, "slack %d", info->slack);
    CHECK(info->qp_iterations >= 0 && info->sqp_iterations >= 0, "iterations %d %d", info->qp_iterations,
          info->sqp_iterations);
    const double tn = sqrt(e->T[0] * e->T[0] + e->T[1] * e->T[1] + e->T[2] * e->T[2]);
    if (isfinite(tn) && fabs(tn - p->slack_tension) > 1e-9)
      CHECK(info->slack == (tn < p->slack_tension), "slack flag %d with |T| = %.17g", info->slack, tn);
    CHECK(predicted ? info->predicted >= 1 : info->predicted == 0, "info.predicted %d", info->predicted);
    if (strict && valid && !predicted) {
      for (int i = 0; i < 6; ++i) {
        if (!isfinite(info->x[i])) {
          print_vec("sigma", s, 3);
          print_vec("sigma_eq", p->sigma_eq, 3);
        }
        CHECK(isfinite(info->x[i]), "strict: error state x[%d] = %g on a valid measurement", i, info->x[i]);
      }
      CHECK(status != TSR_RT_OK || !isnan(info->cost), "strict: status OK with a NaN cost");
    }
  }
}

static void log_call(const char* what, const double s[3], const double w[3], const double u[4], int st,
                     const tsr_rt_info* info) {
  fprintf(stderr, "%s -> %d", what, st);
  if (info) fprintf(stderr, " (qp %d, relinearized %d, slack %d)", info->qp_status, info->relinearized, info->slack);
  fprintf(stderr, "\n");
  print_vec("  sigma", s, 3);
  print_vec("  omega", w, 3);
  print_vec("  u", u, 4);
  if (info) print_vec("  x", info->x, 6);
}

static void rd_vec3(reader* r, double v[3], double scale) {
  for (int i = 0; i < 3; ++i) v[i] = rd_value(r, scale);
}

/* A measurement attitude: anything, with the MRP boundaries and the equilibrium's shadow. */
static void rd_sigma(reader* r, const expect* e, double s[3]) {
  const uint8_t m = rd_u8(r) % 8;
  rd_vec3(r, s, 1.0);
  if (m == 5 || m == 6) {  /* |s| = 1 (+ a tiny offset): the shadow-set boundary */
    const double n = sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    const double k = m == 5 ? 1.0 : 1.0 + rd_range(r, -1e-9, 1e-9);
    if (isfinite(n) && n > 1e-6)
      for (int i = 0; i < 3; ++i) s[i] = s[i] / n * k;
  } else if (m == 7) {  /* the equilibrium, its negative or its shadow: the same attitudes */
    const uint8_t w = rd_u8(r) % 3;
    const double* q = e->p.sigma_eq;
    const double n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2];
    for (int i = 0; i < 3; ++i) s[i] = w == 0 ? q[i] : w == 1 ? -q[i] : (n2 > 0 ? -q[i] / n2 : 0.0);
  }
}

static void rd_omega(reader* r, double w[3]) {
  const uint8_t m = rd_u8(r) % 4;
  rd_vec3(r, w, m == 0 ? 12.0 : m == 1 ? 1.0 : 0.1);
}

/* ---- fixed API checks, once per process -------------------------------------------- */
static void contract_checks(void) {
  tsr_rt_params p;
  tsr_rt_params_init(&p);
  tsr_rt_params_init(NULL);
  tsr_rt_controller* c = (tsr_rt_controller*)0x1;
  char msg[128];
  CHECK(tsr_rt_create(NULL, &c, msg, sizeof msg) == TSR_RT_INVALID_ARGUMENT && c == NULL, "create(NULL params)");
  CHECK(tsr_rt_create(&p, NULL, msg, sizeof msg) == TSR_RT_INVALID_ARGUMENT, "create(NULL out)");
  /* Bad parameters: a message, NUL-terminated, truncated to msg_len; NULL msg is allowed. */
  tsr_rt_params bad = p;
  bad.N = 0;
  c = (tsr_rt_controller*)0x1;
  memset(msg, 'x', sizeof msg);
  CHECK(tsr_rt_create(&bad, &c, msg, sizeof msg) == TSR_RT_INVALID_PARAMS && c == NULL, "create(N = 0)");
  CHECK(memchr(msg, '\0', sizeof msg) != NULL && strstr(msg, "N must be") != NULL, "message: %.100s", msg);
  memset(msg, 'x', sizeof msg);
  CHECK(tsr_rt_create(&bad, &c, msg, 8) == TSR_RT_INVALID_PARAMS && msg[7] == '\0' && strlen(msg) == 7 &&
            msg[8] == 'x', "message truncated to msg_len = 8");
  memset(msg, 'x', sizeof msg);
  CHECK(tsr_rt_create(&bad, &c, msg, 1) == TSR_RT_INVALID_PARAMS && msg[0] == '\0' && msg[1] == 'x', "msg_len 1");
  /* A struct from another tsr_rt_params.h (another size or field list) is refused, by name. */
  {
    tsr_rt_params other = p;
    other.struct_size -= 8;
    c = (tsr_rt_controller*)0x1;
    CHECK(tsr_rt_create(&other, &c, msg, sizeof msg) == TSR_RT_INVALID_PARAMS && c == NULL &&
              strstr(msg, "not made by this library's tsr_rt_params_init") != NULL,
          "create(struct_size - 8): %.100s", msg);
    other = p;
    other.layout ^= 1u;
    CHECK(tsr_rt_create(&other, &c, msg, sizeof msg) == TSR_RT_INVALID_PARAMS && c == NULL &&
              strstr(msg, "layout") != NULL, "create(another layout): %.100s", msg);
    CHECK(tsr_rt_memsize(&other) == 0, "memsize(another layout) is 0");
    memset(&other, 0, sizeof other); /* never initialised: struct_size 0 */
    CHECK(tsr_rt_create(&other, &c, msg, sizeof msg) == TSR_RT_INVALID_PARAMS && c == NULL,
          "create(zeroed params)");
  }
  /* tsr_rt_validate: the kind of each rule, the message create gives, "" when accepted. */
  {
    tsr_rt_params kinds[5];
    const tsr_rt_refusal expected[5] = {TSR_RT_REFUSAL_NONE, TSR_RT_REFUSAL_FIELD, TSR_RT_REFUSAL_CROSS_FIELD,
                                        TSR_RT_REFUSAL_EQUILIBRIUM, TSR_RT_REFUSAL_NUMERICAL};
    for (int i = 0; i < 5; ++i) kinds[i] = p;
    kinds[1].N = 0;
    kinds[2].tau_min[0] = kinds[2].tau_max[0] + 1.0;
    kinds[3].sigma_eq[0] += 0.5;
    kinds[4].dT = 8.0; /* m = 1 is too few RK4 substeps for the swing at 8 s */
    kinds[4].m = 1;
    for (int i = 0; i < 5; ++i) {
      char said[sizeof msg]; /* the same size: both messages are truncated alike */
      memset(msg, 'x', sizeof msg);
      const tsr_rt_refusal kind = tsr_rt_validate(&kinds[i], said, (int)sizeof said);
      const tsr_rt_status st = tsr_rt_create(&kinds[i], &c, msg, sizeof msg);
      CHECK(kind == expected[i], "validate case %d: kind %d, expected %d: %.100s", i, (int)kind, (int)expected[i],
            said);
      CHECK((kind == TSR_RT_REFUSAL_NONE) == (st == TSR_RT_OK) && strcmp(said, msg) == 0,
            "validate case %d: \"%.100s\", create %d \"%.100s\"", i, said, (int)st, msg);
      if (st == TSR_RT_OK) tsr_rt_destroy(c);
    }
    tsr_rt_params other = p;
    other.layout ^= 1u;
    CHECK(tsr_rt_validate(NULL, msg, sizeof msg) == TSR_RT_REFUSAL_STRUCT && strcmp(msg, "p is NULL") == 0,
          "validate(NULL): %.100s", msg);
    CHECK(tsr_rt_validate(&other, msg, sizeof msg) == TSR_RT_REFUSAL_STRUCT && strstr(msg, "layout") != NULL,
          "validate(another layout): %.100s", msg);
    memset(msg, 'x', sizeof msg);
    CHECK(tsr_rt_validate(&bad, msg, 8) == TSR_RT_REFUSAL_FIELD && strlen(msg) == 7 && msg[8] == 'x',
          "validate: message truncated to msg_len = 8");
    CHECK(tsr_rt_validate(&bad, NULL, 64) == TSR_RT_REFUSAL_FIELD && tsr_rt_validate(&bad, msg, -1) == TSR_RT_REFUSAL_FIELD,
          "validate: NULL msg, negative msg_len");
  }
  memset(msg, 'x', sizeof msg);
  CHECK(tsr_rt_create(&bad, &c, msg, 0) == TSR_RT_INVALID_PARAMS && msg[0] == 'x', "msg_len 0 writes nothing");
  CHECK(tsr_rt_create(&bad, &c, NULL, 64) == TSR_RT_INVALID_PARAMS && c == NULL, "NULL msg");
  CHECK(tsr_rt_create(&bad, &c, msg, -5) == TSR_RT_INVALID_PARAMS && msg[0] == 'x', "negative msg_len");

  CHECK(tsr_rt_create(&p, &c, msg, sizeof msg) == TSR_RT_OK && c != NULL && msg[0] == '\0', "create(paper)");
  const double s[3] = {0.0, 0.0, 0.0}, w[3] = {0.01, -0.02, 0.03};
  const double sentinel = -12345.0;
  double u[4] = {sentinel, sentinel, sentinel, sentinel};
  tsr_rt_info info;
  CHECK(tsr_rt_step(NULL, s, w, u, &info) == TSR_RT_INVALID_ARGUMENT, "step(NULL c)");
  CHECK(tsr_rt_step(c, NULL, w, u, &info) == TSR_RT_INVALID_ARGUMENT, "step(NULL sigma)");
  CHECK(tsr_rt_step(c, s, NULL, u, &info) == TSR_RT_INVALID_ARGUMENT, "step(NULL omega)");
  CHECK(tsr_rt_step(c, s, w, NULL, &info) == TSR_RT_INVALID_ARGUMENT, "step(NULL u)");
  CHECK(tsr_rt_feedback(NULL, s, w, u, &info) == TSR_RT_INVALID_ARGUMENT, "feedback(NULL c)");
  CHECK(tsr_rt_feedback(c, NULL, w, u, &info) == TSR_RT_INVALID_ARGUMENT, "feedback(NULL sigma)");
  CHECK(tsr_rt_feedback(c, s, NULL, u, &info) == TSR_RT_INVALID_ARGUMENT, "feedback(NULL omega)");
  CHECK(tsr_rt_feedback(c, s, w, NULL, &info) == TSR_RT_INVALID_ARGUMENT, "feedback(NULL u)");
  for (int i = 0; i < 4; ++i) CHECK(u[i] == sentinel, "u written by a call that returned INVALID_ARGUMENT");
  CHECK(tsr_rt_prepare(NULL, &info) == TSR_RT_INVALID_ARGUMENT, "prepare(NULL)");
  CHECK(tsr_rt_reset(NULL, NULL) == TSR_RT_INVALID_ARGUMENT, "reset(NULL)");
  const double nan4[4] = {NAN, 0, 0, 0}, inf4[4] = {0, 0, INFINITY, 0};
  CHECK(tsr_rt_reset(c, nan4) == TSR_RT_INVALID_ARGUMENT, "reset(NaN)");
  CHECK(tsr_rt_reset(c, inf4) == TSR_RT_INVALID_ARGUMENT, "reset(inf)");
  const double Tn[3] = {0, NAN, 0}, Ti[3] = {-INFINITY, 0, 0}, T0[3] = {0, 75, 0};
  CHECK(tsr_rt_set_tension(NULL, T0) == TSR_RT_INVALID_ARGUMENT, "set_tension(NULL c)");
  CHECK(tsr_rt_set_tension(c, NULL) == TSR_RT_INVALID_ARGUMENT, "set_tension(NULL T)");
  CHECK(tsr_rt_set_tension(c, Tn) == TSR_RT_INVALID_ARGUMENT, "set_tension(NaN)");
  CHECK(tsr_rt_set_tension(c, Ti) == TSR_RT_INVALID_ARGUMENT, "set_tension(-inf)");
  double lo[4] = {0.0, -15.0, -15.0, -15.0}, hi[4] = {1.0, 15.0, 15.0, 15.0};
  CHECK(tsr_rt_set_bounds(NULL, lo, hi, msg, sizeof msg) == TSR_RT_INVALID_ARGUMENT, "set_bounds(NULL c)");
  CHECK(tsr_rt_set_bounds(c, NULL, hi, msg, sizeof msg) == TSR_RT_INVALID_ARGUMENT, "set_bounds(NULL lower)");
  CHECK(tsr_rt_set_bounds(c, lo, NULL, NULL, 0) == TSR_RT_INVALID_ARGUMENT, "set_bounds(NULL upper)");
  lo[1] = 16.0;
  CHECK(tsr_rt_set_bounds(c, lo, hi, msg, sizeof msg) == TSR_RT_INVALID_PARAMS && strstr(msg, "tau_min[0]") != NULL,
        "set_bounds(tau_min > tau_max): %.100s", msg);
  lo[1] = -15.0;
  lo[0] = NAN;
  CHECK(tsr_rt_set_bounds(c, lo, hi, msg, sizeof msg) == TSR_RT_INVALID_PARAMS && strstr(msg, "dl_min") != NULL,
        "set_bounds(NaN): %.100s", msg);
  lo[0] = 0.0;
  CHECK(tsr_rt_feedback_predicted(NULL, u, &info) == TSR_RT_INVALID_ARGUMENT, "feedback_predicted(NULL c)");
  CHECK(tsr_rt_feedback_predicted(c, NULL, &info) == TSR_RT_INVALID_ARGUMENT, "feedback_predicted(NULL u)");
  CHECK(tsr_rt_step_predicted(NULL, u, &info) == TSR_RT_INVALID_ARGUMENT, "step_predicted(NULL c)");
  CHECK(tsr_rt_step_predicted(c, NULL, NULL) == TSR_RT_INVALID_ARGUMENT, "step_predicted(NULL u)");
  CHECK(tsr_rt_measure_tension(NULL, T0) == TSR_RT_INVALID_ARGUMENT, "measure_tension(NULL c)");
  CHECK(tsr_rt_measure_tension(c, NULL) == TSR_RT_INVALID_ARGUMENT, "measure_tension(NULL T)");
  CHECK(tsr_rt_measure_tension(c, Tn) == TSR_RT_INVALID_ARGUMENT, "measure_tension(NaN)");
  /* The tension in use, measured again, changes nothing either (no re-linearisation). */
  CHECK(tsr_rt_measure_tension(c, p.T) == TSR_RT_OK, "measure_tension(the same T)");
  double eq[3] = {sentinel, sentinel, sentinel};
  CHECK(tsr_rt_sigma_eq(NULL, eq) == TSR_RT_INVALID_ARGUMENT && eq[0] == sentinel, "sigma_eq(NULL c)");
  CHECK(tsr_rt_sigma_eq(c, NULL) == TSR_RT_INVALID_ARGUMENT, "sigma_eq(NULL out)");
  CHECK(tsr_rt_sigma_eq(c, eq) == TSR_RT_OK && memcmp(eq, p.sigma_eq, sizeof eq) == 0, "sigma_eq: the given one");
  /* None of the rejected calls changed anything: the first step equals a fresh controller's. */
  tsr_rt_controller* fresh = NULL;
  CHECK(tsr_rt_create(&p, &fresh, NULL, 0) == TSR_RT_OK, "create(paper) again");
  double u2[4];
  CHECK(tsr_rt_step(c, s, w, u, NULL) == TSR_RT_OK, "step with info NULL");
  CHECK(tsr_rt_step(fresh, s, w, u2, &info) == TSR_RT_OK && info.status == 0, "fresh step");
  CHECK(memcmp(u, u2, sizeof u) == 0, "a rejected call changed the controller");
  /* Feedback without info, prepare without info. */
  CHECK(tsr_rt_feedback(c, s, w, u, NULL) == TSR_RT_OK && tsr_rt_prepare(c, NULL) == TSR_RT_OK, "NULL info");
  /* An accepted set: thruster x lost; every later u has it at 0. */
  lo[1] = hi[1] = 0.0;
  CHECK(tsr_rt_set_bounds(c, lo, hi, msg, sizeof msg) == TSR_RT_OK && msg[0] == '\0', "set_bounds(x lost): %.100s", msg);
  CHECK(tsr_rt_step(c, s, w, u, &info) == TSR_RT_OK && u[1] == 0.0, "after set_bounds: u[1] = %g", u[1]);
  /* Snapshot and restore: NULLs, a short buffer, a corrupt one refused, and a round trip into
   * a fresh instance that then steps as the original, bit for bit. */
  static unsigned char snap[1 << 20];
  const size_t ns = tsr_rt_snapshot_size(c);
  CHECK(ns > 0 && ns <= sizeof snap && tsr_rt_snapshot_size(NULL) == 0, "snapshot_size %zu", ns);
  CHECK(tsr_rt_snapshot(NULL, snap, ns) == TSR_RT_INVALID_ARGUMENT && tsr_rt_snapshot(c, NULL, ns) == TSR_RT_INVALID_ARGUMENT,
        "snapshot(NULL)");
  CHECK(tsr_rt_snapshot(c, snap, ns - 1) == TSR_RT_BUFFER_TOO_SMALL, "snapshot(short buffer)");
  CHECK(tsr_rt_snapshot(c, snap, ns) == TSR_RT_OK, "snapshot");
  tsr_rt_controller* twin = NULL;
  CHECK(tsr_rt_create(&p, &twin, NULL, 0) == TSR_RT_OK, "create(twin)");
  CHECK(tsr_rt_restore(NULL, snap, ns, msg, sizeof msg) == TSR_RT_INVALID_ARGUMENT, "restore(NULL c)");
  CHECK(tsr_rt_restore(twin, NULL, ns, msg, sizeof msg) == TSR_RT_INVALID_ARGUMENT, "restore(NULL buf)");
  snap[ns / 2] ^= 4;
  CHECK(tsr_rt_restore(twin, snap, ns, msg, sizeof msg) == TSR_RT_INVALID_SNAPSHOT && strstr(msg, "CRC") != NULL,
        "restore(corrupt): %.100s", msg);
  snap[ns / 2] ^= 4;
  CHECK(tsr_rt_restore(twin, snap, ns, msg, sizeof msg) == TSR_RT_OK && msg[0] == '\0', "restore: %.100s", msg);
  double ua[4], ub[4];
  CHECK(tsr_rt_step(c, s, w, ua, NULL) == tsr_rt_step(twin, s, w, ub, NULL) && memcmp(ua, ub, sizeof ua) == 0,
        "the restored twin steps as the original");
  tsr_rt_destroy(twin);
  CHECK(tsr_rt_footprint(NULL) == 0 && tsr_rt_footprint(c) > 0, "footprint");
  CHECK(tsr_rt_version() != NULL && tsr_rt_version()[0] != '\0', "version");
  const int codes[] = {0, 1, 2, 3, 4, 5, 100, 101, 102, 6, 99, 127};
  for (size_t i = 0; i < sizeof codes / sizeof codes[0]; ++i)
    CHECK(tsr_rt_status_string((tsr_rt_status)codes[i]) != NULL, "status_string(%d)", codes[i]);
  /* A C caller may hand any int (e.g. -1 or 1000) to tsr_rt_status_string. Those lie outside
   * the C++ enum's range of values, which UBSan reports (known finding, fuzz/README.md):
   * checked only on request, by tests/test_fuzz.py. */
  const char* wide = getenv("TSR_RT_FUZZ_STATUS_RANGE");
  if (wide != NULL && wide[0] == '1') {
    CHECK(tsr_rt_status_string((tsr_rt_status)-1) != NULL, "status_string(-1)");
    CHECK(tsr_rt_status_string((tsr_rt_status)1000) != NULL, "status_string(1000)");
  }
  CHECK(strcmp(tsr_rt_status_string(TSR_RT_INVALID_MEASUREMENT), "invalid measurement") == 0, "status 4 text");
  tsr_rt_destroy(c);
  tsr_rt_destroy(fresh);
  tsr_rt_destroy(NULL);
}

/* Every schema field takes values other than its default among the valid-range draws: a new
 * field without a draw in draw_later_fields fails here, on every campaign and replay. */
static void check_valid_draws_cover_the_schema(void) {
  tsr_rt_params dflt, p;
  tsr_rt_params_init(&dflt);
  int varied[N_FIELDS] = {0};
  uint8_t buf[512];
  uint32_t x = 12345u;
  for (int k = 0; k < 400; ++k) {
    for (size_t i = 0; i < sizeof buf; ++i) {
      x = x * 1664525u + 1013904223u;  /* an LCG: the same inputs on every run */
      buf[i] = (uint8_t)(x >> 24);
    }
    buf[0] = (uint8_t)(24 + buf[0] % 200);  /* a valid-range mode */
    reader r = {buf, sizeof buf, 1};
    reader tail = {buf + sizeof buf - 1, sizeof buf, -1};
    draw_params(&r, &tail, &p);
#define FIELD_VARIED(name, kind, rows, cols) \
  varied[FIELD_##name] |= memcmp(&p.name, &dflt.name, sizeof p.name) != 0;
    TSR_RT_PARAMS_C_FIELDS(FIELD_VARIED)
#undef FIELD_VARIED
  }
  if (!g_riccati) varied[FIELD_terminal_riccati] = 1;  /* drawn only with TSR_RT_FUZZ_RICCATI=1 */
  static const char* const names[] = {
#define FIELD_NAME(name, kind, rows, cols) #name,
      TSR_RT_PARAMS_C_FIELDS(FIELD_NAME)
#undef FIELD_NAME
  };
  for (int f = 0; f < N_FIELDS; ++f)
    CHECK(varied[f], "the valid-range draws never vary %s: give it a draw in draw_later_fields", names[f]);
}

int LLVMFuzzerInitialize(int* argc, char*** argv) {
  (void)argc;
  (void)argv;
  const char* strict = getenv("TSR_RT_FUZZ_STRICT");
  g_strict = strict != NULL && strict[0] == '1';
  const char* verbose = getenv("TSR_RT_FUZZ_VERBOSE");
  g_verbose = verbose != NULL && verbose[0] == '1';
  const char* riccati = getenv("TSR_RT_FUZZ_RICCATI");
  g_riccati = riccati != NULL && riccati[0] == '1';
  const char* max_n = getenv("TSR_RT_FUZZ_MAX_N");
  g_max_n = max_n != NULL ? atoi(max_n) : 0;
  contract_checks();
  check_valid_draws_cover_the_schema();
  return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  reader r = {data, size, 1};
  reader tail = {size > 0 ? data + size - 1 : data, size, -1};
  expect e;
  const int garbage = draw_params(&r, &tail, &e.p);
  const int strict = g_strict && !garbage;
  memcpy(e.T, e.p.T, sizeof e.T);
  e.dl_prev = clampd(0.0, e.p.dl_min, e.p.dl_max);  /* the hold starts in the stroke (dl_min > 0 too) */

  char msg[128];
  const int msg_len = (int)(rd_u8(&r) % 100);  /* 0..99, sometimes shorter than the message */
  memset(msg, 'x', sizeof msg);
  tsr_rt_controller* c = (tsr_rt_controller*)0x1;
  const tsr_rt_status cs = tsr_rt_create(&e.p, &c, msg, msg_len);
  if (g_verbose) {
    print_params(&e.p, garbage);
    fprintf(stderr, "create -> %d (msg_len %d) \"%.*s\"\n", (int)cs, msg_len, msg_len > 0 ? msg_len : 0,
            msg_len > 0 ? msg : "");
  }
  if (msg_len > 0) CHECK(memchr(msg, '\0', (size_t)msg_len) != NULL, "create message not NUL-terminated");
  if (msg_len < (int)sizeof msg) CHECK(msg[msg_len] == 'x', "create wrote past msg_len = %d", msg_len);
  if (cs != TSR_RT_OK) {
    CHECK(cs == TSR_RT_INVALID_PARAMS || cs == TSR_RT_OUT_OF_MEMORY, "create returned %d", (int)cs);
    /* An out-of-range horizon is a parameter error, whatever its size (not OUT_OF_MEMORY). */
    CHECK(e.p.N >= 1 && e.p.N <= TSR_RT_MAX_HORIZON ? 1 : cs == TSR_RT_INVALID_PARAMS, "N = %d gave status %d",
          e.p.N, (int)cs);
    CHECK(c == NULL, "create failed but *out != NULL");
    CHECK(msg_len < 2 || msg[0] != '\0', "create failed without a message");
    {
      /* The whole message (msg may be truncated to the drawn msg_len): the reason for refusal. */
      char why[512], said[512];
      tsr_rt_controller* again = NULL;
      CHECK(tsr_rt_create(&e.p, &again, why, (int)sizeof why) == cs && again == NULL, "create not repeatable");
      /* The validator on its own refuses what create refuses, with the same message; what it
       * accepts, create refuses only for the heap or a terminal Riccati equation without a
       * usable solution (solved when the instance is built). */
      const tsr_rt_refusal kind = tsr_rt_validate(&e.p, said, (int)sizeof said);
      CHECK((int)kind >= TSR_RT_REFUSAL_NONE && (int)kind <= TSR_RT_REFUSAL_NUMERICAL, "validate gave kind %d", (int)kind);
      /* memsize is 0 exactly for what the validator refuses: the Riccati equation sizes nothing. */
      CHECK((tsr_rt_memsize(&e.p) == 0) == (kind != TSR_RT_REFUSAL_NONE), "memsize %zu for validate kind %d",
            tsr_rt_memsize(&e.p), (int)kind);
      if (kind != TSR_RT_REFUSAL_NONE)
        CHECK(cs == TSR_RT_INVALID_PARAMS && strcmp(why, said) == 0, "validate (kind %d) says \"%.200s\", create %d "
              "\"%.200s\"", (int)kind, said, (int)cs, why);
      else
        CHECK(said[0] == '\0' && (cs == TSR_RT_OUT_OF_MEMORY || e.p.terminal_riccati),
              "validate accepted what create refused (%d): %.200s", (int)cs, why);
      /* Parameters drawn from the valid ranges pass every rule but the numerical envelope (on
       * the model linearised at the equilibrium, refusing what can never work:
       * tests/test_envelope.py); a terminal_riccati set may still fail its Riccati equation. */
      CHECK(garbage || kind == TSR_RT_REFUSAL_NUMERICAL || (kind == TSR_RT_REFUSAL_NONE && e.p.terminal_riccati),
            "valid-range parameters rejected (kind %d): %.200s", (int)kind, why);
    }
    return 0;
  }
  CHECK(c != NULL, "create OK but *out == NULL");
  /* tsr_rt_create's block is exactly tsr_rt_memsize bytes: ASan sees any write past the layout. */
  CHECK(tsr_rt_footprint(c) == tsr_rt_memsize(&e.p), "footprint %lu != memsize %zu", tsr_rt_footprint(c),
        tsr_rt_memsize(&e.p));
  /* What create accepted must be usable: the bounds the output is checked against. */
  CHECK(isfinite(e.p.dl_max) && e.p.dl_max >= 0.0 && isfinite(e.p.dT) && e.p.dT > 0.0, "accepted dl_max/dT");
  for (int i = 0; i < 3; ++i)
    CHECK(isfinite(e.p.tau_min[i]) && isfinite(e.p.tau_max[i]) && e.p.tau_min[i] <= e.p.tau_max[i],
          "accepted tau bounds");

  /* A work budget keeps each execution short: a step costs ~N^2 (the condensed QP). */
  const long step_cost = (long)e.p.N * e.p.N + 4L * e.p.N + 8L * e.p.m;
  long budget = 4000;
  for (int op = 0; op < MAX_OPS && r.n > 0 && (budget > 0 || op < 3); ++op) {
    budget -= step_cost;
    const uint8_t code = rd_u8(&r);
    tsr_rt_info info;
    tsr_rt_info* ip = (code & 0x80) ? NULL : &info;
    double s[3], w[3], u[4];
    switch (code % 16) {
      case 0: case 1: case 2: case 3: case 4: case 5: case 6: {  /* step */
        rd_sigma(&r, &e, s);
        rd_omega(&r, w);
        const int st = tsr_rt_step(c, s, w, u, ip);
        if (g_verbose) log_call("step", s, w, u, st, ip);
        check_output(&e, st, s, w, u, ip, strict);
        e.dl_prev = u[0];
        break;
      }
      case 8: {  /* a sample with no navigation (prepare may or may not follow) */
        const int st = tsr_rt_feedback_predicted(c, u, ip);
        if (g_verbose) fprintf(stderr, "feedback_predicted -> %d\n", st);
        check_output(&e, st, NULL, NULL, u, ip, strict);
        e.dl_prev = u[0];
        break;
      }
      case 7: {  /* feedback only (prepare may or may not follow) */
        rd_sigma(&r, &e, s);
        rd_omega(&r, w);
        const int st = tsr_rt_feedback(c, s, w, u, ip);
        if (g_verbose) log_call("feedback", s, w, u, st, ip);
        check_output(&e, st, s, w, u, ip, strict);
        e.dl_prev = u[0];
        break;
      }
      case 9: case 10: {
        const int st = tsr_rt_prepare(c, ip);
        if (g_verbose) fprintf(stderr, "prepare -> %d\n", st);
        CHECK(st >= 0 && st <= 5, "prepare returned %d", st);
        if (ip) CHECK(ip->prepare_time >= 0.0, "prepare_time %g", ip->prepare_time);
        break;
      }
      case 11: {  /* reset: NULL, finite or not */
        const uint8_t k = rd_u8(&r) % 3;
        double up[4];
        for (int i = 0; i < 4; ++i) up[i] = rd_value(&r, 2.0);
        const int st = tsr_rt_reset(c, k == 0 ? NULL : up);
        if (g_verbose) {
          fprintf(stderr, "reset(%s) -> %d\n", k == 0 ? "NULL" : "u_prev", st);
          if (k != 0) print_vec("  u_prev", up, 4);
        }
        const int fin = isfinite(up[0]) && isfinite(up[1]) && isfinite(up[2]) && isfinite(up[3]);
        if (k == 0) {
          CHECK(st == TSR_RT_OK, "reset(NULL u_prev) returned %d", st);
          e.dl_prev = clampd(0.0, e.p.dl_min, e.p.dl_max);
        } else if (fin) {
          CHECK(st == TSR_RT_OK, "reset(finite) returned %d", st);
          e.dl_prev = clampd(up[0], e.p.dl_min, e.p.dl_max);
        } else {
          CHECK(st == TSR_RT_INVALID_ARGUMENT, "reset(non-finite) returned %d", st);
        }
        break;
      }
      case 13: {  /* set_bounds: an axis kept, lost, derated, stuck, or anything */
        double lo[4] = {e.p.dl_min, e.p.tau_min[0], e.p.tau_min[1], e.p.tau_min[2]};
        double hi[4] = {e.p.dl_max, e.p.tau_max[0], e.p.tau_max[1], e.p.tau_max[2]};
        for (int i = 0; i < 4; ++i) {
          const uint8_t k = rd_u8(&r) % 6;
          if (k == 1) lo[i] = hi[i] = 0.0;
          else if (k == 2) { const double f = rd_range(&r, 0.0, 1.0); lo[i] *= f; hi[i] *= f; }
          else if (k == 3) lo[i] = hi[i] = i == 0 ? e.dl_prev : rd_value(&r, 10.0);
          else if (k == 4) { lo[i] = rd_value(&r, 10.0); hi[i] = rd_value(&r, 10.0); }
        }
        char bmsg[300];
        const int st = tsr_rt_set_bounds(c, lo, hi, bmsg, (int)sizeof bmsg);
        if (g_verbose) {
          fprintf(stderr, "set_bounds -> %d %s\n", st, bmsg);
          print_vec("  lower", lo, 4);
          print_vec("  upper", hi, 4);
        }
        CHECK(st == TSR_RT_OK || st == TSR_RT_INVALID_PARAMS, "set_bounds returned %d", st);
        CHECK((st == TSR_RT_OK) == (bmsg[0] == '\0'), "set_bounds: status %d with message '%.100s'", st, bmsg);
        if (st == TSR_RT_OK) {
          for (int i = 0; i < 4; ++i) CHECK(isfinite(lo[i]) && isfinite(hi[i]) && lo[i] <= hi[i], "accepted bounds");
          CHECK(lo[0] >= 0.0, "accepted dl_min %g", lo[0]);
          e.p.dl_min = lo[0];
          e.p.dl_max = hi[0];
          for (int i = 0; i < 3; ++i) {
            e.p.tau_min[i] = lo[i + 1];
            e.p.tau_max[i] = hi[i + 1];
          }
          e.dl_prev = clampd(e.dl_prev, lo[0], hi[0]);  /* the TM is where its bounds say */
        }
        break;
      }
      case 12: {  /* set_tension: arbitrary, slack, sign flips */
        double T[3];
        const uint8_t k = rd_u8(&r) % 6;
        if (k == 0) for (int i = 0; i < 3; ++i) T[i] = -e.T[i];
        else if (k == 1) for (int i = 0; i < 3; ++i) T[i] = e.T[i] * rd_log(&r, 1e-6, 1.0);
        else if (k == 2) for (int i = 0; i < 3; ++i) T[i] = 0.0;
        else rd_vec3(&r, T, k == 3 ? 1.0 : 100.0);
        const int fin = isfinite(T[0]) && isfinite(T[1]) && isfinite(T[2]);
        const int st = tsr_rt_set_tension(c, T);
        if (g_verbose) {
          fprintf(stderr, "set_tension -> %d\n", st);
          print_vec("  T", T, 3);
        }
        CHECK(st == (fin ? TSR_RT_OK : TSR_RT_INVALID_ARGUMENT), "set_tension returned %d (finite %d)", st, fin);
        if (fin) memcpy(e.T, T, sizeof T);
        break;
      }
      case 14: {  /* NULL pointers mid-sequence: rejected, nothing written */
        double s0[3] = {0, 0, 0}, w0[3] = {0, 0, 0};
        for (int i = 0; i < 4; ++i) u[i] = -777.0;
        const uint8_t k = rd_u8(&r) % 6;
        int st;
        switch (k) {
          case 0: st = tsr_rt_step(c, NULL, w0, u, ip); break;
          case 1: st = tsr_rt_step(c, s0, NULL, u, ip); break;
          case 2: st = tsr_rt_step(c, s0, w0, NULL, ip); break;
          case 3: st = tsr_rt_feedback(c, NULL, w0, u, ip); break;
          case 4: st = tsr_rt_feedback(c, s0, NULL, u, ip); break;
          default: st = tsr_rt_set_tension(c, NULL); break;
        }
        CHECK(st == TSR_RT_INVALID_ARGUMENT, "NULL argument %d returned %d", k, st);
        for (int i = 0; i < 4; ++i) CHECK(u[i] == -777.0, "u written on INVALID_ARGUMENT");
        break;
      }
      default: {  /* a burst of steps at one measurement plus small noise */
        rd_sigma(&r, &e, s);
        rd_omega(&r, w);
        const int n = 1 + rd_u8(&r) % 8;
        for (int k = 0; k < n; ++k) {
          double sk[3], wk[3];
          for (int i = 0; i < 3; ++i) {
            sk[i] = s[i] + 1e-3 * k * (i + 1);
            wk[i] = w[i] * (1.0 - 0.05 * k);
          }
          const int st = tsr_rt_step(c, sk, wk, u, ip);
          if (g_verbose) log_call("step", sk, wk, u, st, ip);
          check_output(&e, st, sk, wk, u, ip, strict);
          e.dl_prev = u[0];
        }
        break;
      }
    }
  }
  tsr_rt_destroy(c);
  return 0;
}
