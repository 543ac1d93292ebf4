/* 10 Hz detumbling loop on the paper scenario through the tsr_rt C API, with a plant of
 * its own (rigid body, Eq. 2, RK4 at 5 ms). Prints the settling time (|x| < 1e-2 for good)
 * and the worst step time. Usage: flight_loop [duration_s] */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include <tsr_rt/tsr_rt.h>

static void cross(const double a[3], const double b[3], double o[3]) {
  o[0] = a[1] * b[2] - a[2] * b[1];
  o[1] = a[2] * b[0] - a[0] * b[2];
  o[2] = a[0] * b[1] - a[1] * b[0];
}

/* R(sigma) v, R the LVLH -> body DCM of the paper. */
static void rotate(const double s[3], const double v[3], double o[3]) {
  const double ss = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
  const double d = (1.0 + ss) * (1.0 + ss);
  double c[3], e[3];
  cross(s, v, c);
  cross(s, c, e);
  for (int i = 0; i < 3; ++i) o[i] = v[i] - 4.0 * (1.0 - ss) / d * c[i] + 8.0 / d * e[i];
}

typedef struct { double J[9], Jinv[9], arm0[3], axis[3], T[3]; } plant_t;

static void rates(const plant_t* p, const double y[6], const double u[4], double dy[6]) {
  const double* s = y;
  const double* w = y + 3;
  const double ss = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
  const double sw = s[0] * w[0] + s[1] * w[1] + s[2] * w[2];
  double sxw[3], arm[3], tb[3], tt[3], h[3], wxh[3], m[3];
  cross(s, w, sxw);
  for (int i = 0; i < 3; ++i) dy[i] = 0.25 * ((1.0 - ss) * w[i] + 2.0 * sxw[i] + 2.0 * s[i] * sw);
  for (int i = 0; i < 3; ++i) arm[i] = p->arm0[i] + u[0] * p->axis[i];
  rotate(s, p->T, tb);
  cross(arm, tb, tt);
  for (int i = 0; i < 3; ++i) h[i] = p->J[3 * i] * w[0] + p->J[3 * i + 1] * w[1] + p->J[3 * i + 2] * w[2];
  cross(w, h, wxh);
  for (int i = 0; i < 3; ++i) m[i] = tt[i] + u[1 + i] - wxh[i];
  for (int i = 0; i < 3; ++i) dy[3 + i] = p->Jinv[3 * i] * m[0] + p->Jinv[3 * i + 1] * m[1] + p->Jinv[3 * i + 2] * m[2];
}

static void advance(const plant_t* p, double y[6], const double u[4], double dt, int n) {
  const double h = dt / n;
  for (int k = 0; k < n; ++k) {
    double k1[6], k2[6], k3[6], k4[6], t[6];
    rates(p, y, u, k1);
    for (int i = 0; i < 6; ++i) t[i] = y[i] + 0.5 * h * k1[i];
    rates(p, t, u, k2);
    for (int i = 0; i < 6; ++i) t[i] = y[i] + 0.5 * h * k2[i];
    rates(p, t, u, k3);
    for (int i = 0; i < 6; ++i) t[i] = y[i] + h * k3[i];
    rates(p, t, u, k4);
    for (int i = 0; i < 6; ++i) y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    const double ss = y[0] * y[0] + y[1] * y[1] + y[2] * y[2];
    if (ss > 1.0) for (int i = 0; i < 3; ++i) y[i] = -y[i] / ss; /* shadow set */
  }
}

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
  plant_t p;
  for (int i = 0; i < 9; ++i) p.J[i] = prm.J[i];
  /* J is diagonal in the paper scenario; a general J would need a 3x3 inverse here. */
  for (int i = 0; i < 9; ++i) p.Jinv[i] = 0.0;
  for (int i = 0; i < 3; ++i) p.Jinv[4 * i] = 1.0 / prm.J[4 * i];
  p.axis[0] = cos(prm.beta) * sin(prm.alpha);
  p.axis[1] = cos(prm.beta) * cos(prm.alpha);
  p.axis[2] = sin(prm.beta);
  for (int i = 0; i < 3; ++i) {
    p.arm0[i] = prm.C[i] + prm.l0 * p.axis[i];
    p.T[i] = prm.T[i];
  }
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
    advance(&p, y, u, prm.dT, 20);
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
