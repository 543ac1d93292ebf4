/* The debris as the C consumers of tsr_rt simulate it (examples/flight_loop, the
 * processor-in-the-loop program of targets/pil): a rigid body under the tension torque of
 * Eq. 2 and the thrust, its attitude an MRP (LVLH -> body) with the shadow-set switch, RK4.
 * Written apart from the library's own plant, in plain C99, so that it runs on any target. */
#ifndef TSR_RT_RIGID_BODY_PLANT_H
#define TSR_RT_RIGID_BODY_PLANT_H

#include <math.h>

#include <tsr_rt/tsr_rt.h>

typedef struct {
  double J[9], Jinv[9]; /* inertia [kg m^2] and its inverse, row-major, body frame */
  double arm0[3];       /* lever arm at dl = 0, C + l0 e_TM, body frame [m] */
  double axis[3];       /* TM axis e_TM, body frame */
  double T[3];          /* tension, LVLH [N] */
} rbp_plant;

static void rbp_cross(const double a[3], const double b[3], double o[3]) {
  o[0] = a[1] * b[2] - a[2] * b[1];
  o[1] = a[2] * b[0] - a[0] * b[2];
  o[2] = a[0] * b[1] - a[1] * b[0];
}

/* R(sigma) v, R the LVLH -> body DCM of the paper. */
static void rbp_rotate(const double s[3], const double v[3], double o[3]) {
  const double ss = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
  const double d = (1.0 + ss) * (1.0 + ss);
  double c[3], e[3];
  rbp_cross(s, v, c);
  rbp_cross(s, c, e);
  for (int i = 0; i < 3; ++i) o[i] = v[i] - 4.0 * (1.0 - ss) / d * c[i] + 8.0 / d * e[i];
}

/* The plant of the parameters p (in): their J, C, l0, alpha, beta and T. J is inverted by
 * its adjugate (J is symmetric positive definite, validated by the library). */
static void rbp_init(rbp_plant* pl, const tsr_rt_params* p) {
  const double* J = p->J;
  double adj[9];
  adj[0] = J[4] * J[8] - J[5] * J[7];
  adj[1] = J[2] * J[7] - J[1] * J[8];
  adj[2] = J[1] * J[5] - J[2] * J[4];
  adj[3] = J[5] * J[6] - J[3] * J[8];
  adj[4] = J[0] * J[8] - J[2] * J[6];
  adj[5] = J[2] * J[3] - J[0] * J[5];
  adj[6] = J[3] * J[7] - J[4] * J[6];
  adj[7] = J[1] * J[6] - J[0] * J[7];
  adj[8] = J[0] * J[4] - J[1] * J[3];
  const double det = J[0] * adj[0] + J[1] * adj[3] + J[2] * adj[6];
  for (int i = 0; i < 9; ++i) {
    pl->J[i] = J[i];
    pl->Jinv[i] = adj[i] / det;
  }
  pl->axis[0] = cos(p->beta) * sin(p->alpha);
  pl->axis[1] = cos(p->beta) * cos(p->alpha);
  pl->axis[2] = sin(p->beta);
  for (int i = 0; i < 3; ++i) {
    pl->arm0[i] = p->C[i] + p->l0 * pl->axis[i];
    pl->T[i] = p->T[i];
  }
}

/* dy = f(y, u): y = [sigma (3), omega (3)], u = [dl, tau_x, tau_y, tau_z]. */
static void rbp_rates(const rbp_plant* p, const double y[6], const double u[4], double dy[6]) {
  const double* s = y;
  const double* w = y + 3;
  const double ss = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
  const double sw = s[0] * w[0] + s[1] * w[1] + s[2] * w[2];
  double sxw[3], arm[3], tb[3], tt[3], h[3], wxh[3], m[3];
  rbp_cross(s, w, sxw);
  for (int i = 0; i < 3; ++i) dy[i] = 0.25 * ((1.0 - ss) * w[i] + 2.0 * sxw[i] + 2.0 * s[i] * sw);
  for (int i = 0; i < 3; ++i) arm[i] = p->arm0[i] + u[0] * p->axis[i];
  rbp_rotate(s, p->T, tb);
  rbp_cross(arm, tb, tt);
  for (int i = 0; i < 3; ++i) h[i] = p->J[3 * i] * w[0] + p->J[3 * i + 1] * w[1] + p->J[3 * i + 2] * w[2];
  rbp_cross(w, h, wxh);
  for (int i = 0; i < 3; ++i) m[i] = tt[i] + u[1 + i] - wxh[i];
  for (int i = 0; i < 3; ++i) dy[3 + i] = p->Jinv[3 * i] * m[0] + p->Jinv[3 * i + 1] * m[1] + p->Jinv[3 * i + 2] * m[2];
}

/* y (in/out) advanced by dt [s] under u held, in n RK4 steps. */
static void rbp_advance(const rbp_plant* p, double y[6], const double u[4], double dt, int n) {
  const double h = dt / n;
  for (int k = 0; k < n; ++k) {
    double k1[6], k2[6], k3[6], k4[6], t[6];
    rbp_rates(p, y, u, k1);
    for (int i = 0; i < 6; ++i) t[i] = y[i] + 0.5 * h * k1[i];
    rbp_rates(p, t, u, k2);
    for (int i = 0; i < 6; ++i) t[i] = y[i] + 0.5 * h * k2[i];
    rbp_rates(p, t, u, k3);
    for (int i = 0; i < 6; ++i) t[i] = y[i] + h * k3[i];
    rbp_rates(p, t, u, k4);
    for (int i = 0; i < 6; ++i) y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    const double ss = y[0] * y[0] + y[1] * y[1] + y[2] * y[2];
    if (ss > 1.0)
      for (int i = 0; i < 3; ++i) y[i] = -y[i] / ss; /* shadow set */
  }
}

#endif
