/* A library built on the paper mission's specialised model (-DTSR_RT_MODEL_DIR=
 * cpp/generated/fixed_paper; tests/test_fixed_model.py builds and runs it):
 *   1. the paper's parameters are accepted; J[0], C[1], l0 or dT changed, or adaptive on, are
 *      refused with TSR_RT_REFUSAL_MODEL and a message naming the field;
 *   2. T and sigma_eq stay run-time: another tension with its equilibrium is accepted;
 *   3. a closed loop's controls, printed as "u k: ..." with %.17g, for the test to compare with
 *      the generic model's (the Python controller on the same measurements).
 * Usage: fixed_model N STEPS */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <tsr_rt/tsr_rt.h>

static int failures = 0;

static void expect_model_refusal(const tsr_rt_params* p, const char* what, const char* name) {
  char msg[512];
  const tsr_rt_refusal kind = tsr_rt_validate(p, msg, (int)sizeof msg);
  if (kind != TSR_RT_REFUSAL_MODEL || strstr(msg, name) == NULL) {
    printf("FAIL %s: refusal %d, message '%s'\n", what, (int)kind, msg);
    ++failures;
  } else {
    printf("refused %s: %s\n", what, msg);
  }
}

int main(int argc, char** argv) {
  tsr_rt_params p, q;
  char msg[512];
  tsr_rt_controller* c = NULL;
  tsr_rt_info info;
  double sigma[3] = {0.0, 0.0, 0.0}, omega[3] = {0.0, 0.0, 0.0}, u[4];
  const int N = argc > 1 ? atoi(argv[1]) : 10, steps = argc > 2 ? atoi(argv[2]) : 50;
  int k, kind;

  tsr_rt_params_init(&p);
  p.N = N;
  kind = (int)tsr_rt_validate(&p, msg, (int)sizeof msg);
  if (kind != TSR_RT_REFUSAL_NONE) {
    printf("FAIL the paper's parameters: refusal %d: %s\n", kind, msg);
    return 1;
  }
  q = p;
  q.J[0] = 1600.0;
  expect_model_refusal(&q, "J[0] = 1600", "J[0]");
  q = p;
  q.C[1] = 0.1;
  expect_model_refusal(&q, "C[1] = 0.1", "C[1]");
  q = p;
  q.l0 = 1.8;
  expect_model_refusal(&q, "l0 = 1.8", "l0");
  q = p;
  q.dT = 0.2;
  expect_model_refusal(&q, "dT = 0.2", "dT");
  q = p;
  q.adaptive = 1;
  expect_model_refusal(&q, "adaptive", "adaptive");
  if (tsr_rt_create(&q, &c, msg, (int)sizeof msg) == TSR_RT_OK) {
    printf("FAIL create accepted adaptive\n");
    ++failures;
    tsr_rt_destroy(c);
    c = NULL;
  }
  q = p;
  q.T[1] = 40.0;
  q.T[0] = 5.0;
  if (tsr_rt_equilibrium(q.C, q.alpha, q.beta, q.l0, q.T, NULL, q.sigma_eq) != TSR_RT_OK ||
      (kind = (int)tsr_rt_validate(&q, msg, (int)sizeof msg)) != TSR_RT_REFUSAL_NONE) {
    printf("FAIL another tension with its equilibrium: refusal %d: %s\n", kind, msg);
    ++failures;
  }

  if (tsr_rt_create(&p, &c, msg, (int)sizeof msg) != TSR_RT_OK) {
    printf("FAIL create: %s\n", msg);
    return 1;
  }
  /* The measurements: a fixed tumble, not a plant, so that the test can replay them exactly. */
  for (k = 0; k < steps; ++k) {
    const double t = 0.1 * k;
    sigma[0] = 0.1 * sin(0.3 * t);
    sigma[1] = -0.05 + 0.02 * t / (1.0 + t);
    sigma[2] = 0.2 * cos(0.2 * t);
    omega[0] = 0.03 * cos(0.3 * t);
    omega[1] = -0.02;
    omega[2] = 0.01 * sin(0.5 * t);
    if (tsr_rt_feedback(c, sigma, omega, u, &info) != TSR_RT_OK || info.qp_status != 0) {
      printf("FAIL feedback at %d: status %d, QP status %d\n", k, info.status, info.qp_status);
      ++failures;
    }
    printf("u %d: %.17g %.17g %.17g %.17g\n", k, u[0], u[1], u[2], u[3]);
    tsr_rt_prepare(c, NULL);
  }
  tsr_rt_destroy(c);
  if (failures == 0) printf("fixed_model: all checks passed\n");
  return failures == 0 ? 0 : 1;
}
