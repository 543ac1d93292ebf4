/* 10 Hz detumbling loop on the paper scenario through the tsr_rt C API, with a plant of
 * its own (rigid_body_plant.h: rigid body, Eq. 2, RK4 at 5 ms). Prints the settling time
 * (|x| < 1e-2 for good) and the worst step time. Usage: flight_loop [duration_s] */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include <tsr_rt/tsr_rt.h>

#include "rigid_body_plant.h"

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char** argv) {
  const double duration = argc > 1 ? atof(argv[1]) : 200.0;
  tsr_rt_params prm;
  tsr_rt_params_init(&prm);
  char msg[512];  /* a refusal can pass 256 characters */
  tsr_rt_controller* ctrl = NULL;
  tsr_rt_status st = tsr_rt_create(&prm, &ctrl, msg, (int)sizeof msg);
  if (st != TSR_RT_OK) {
    fprintf(stderr, "tsr_rt_create: %s: %s\n", tsr_rt_status_string(st), msg);
    return 1;
  }
  rbp_plant p;
  rbp_init(&p, &prm);
  double y[6] = {0, 0, 0, 0, 0, 0}; /* at rest, aligned with LVLH */
  const int steps = (int)(duration / prm.dT + 0.5);
  double settle = 0.0, worst = 0.0;
  int bad_status = 0;
  for (int k = 0; k < steps; ++k) {
    double u[4];
    tsr_rt_info info;
    const double t0 = now_s();
    st = tsr_rt_feedback(ctrl, y, y + 3, u, &info); /* at the measurement */
    /* ... u goes to the actuators here ... */
    tsr_rt_prepare(ctrl, NULL);                      /* after sending, for the next period */
    const double dt = now_s() - t0;
    if (dt > worst) worst = dt;
    if (st != TSR_RT_OK) ++bad_status;
    double xn = 0.0;
    for (int i = 0; i < 6; ++i) xn += info.x[i] * info.x[i];
    if (sqrt(xn) >= 1e-2) settle = (k + 1) * prm.dT;
    rbp_advance(&p, y, u, prm.dT, 20);
  }
  printf("tsr_rt %s, paper scenario, %d steps at %.0f Hz\n", tsr_rt_version(), steps, 1.0 / prm.dT);
  if (settle >= steps * prm.dT) printf("settling time: not settled\n");
  else printf("settling time: %.1f s\n", settle);
  printf("worst step time: %.1f us\n", worst * 1e6);
  printf("steps with nonzero status: %d\n", bad_status);
  printf("controller footprint: %lu bytes\n", tsr_rt_footprint(ctrl));
  tsr_rt_destroy(ctrl);
  return (settle < steps * prm.dT && bad_status == 0) ? 0 : 1;
}
