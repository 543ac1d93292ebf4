/* tsr_rt C API: the SQP-RTI detumbling controller for flight software.
 *
 * Plain C types, no exceptions cross this boundary, every function returns a status.
 * Call sequence of a 10 Hz task:
 *     tsr_rt_params_init(&p);  (edit p)  tsr_rt_create(&p, &c, msg, sizeof msg);
 *     each period: tsr_rt_feedback(c, sigma, omega, u, &info);  send u;  tsr_rt_prepare(c, &info);
 *     tsr_rt_destroy(c);
 * Memory: tsr_rt_create allocates once; no other call allocates. One instance must not be
 * used from two threads at once; separate instances are independent.
 */
#ifndef TSR_RT_H
#define TSR_RT_H

#include "tsr_rt_params.h" /* tsr_rt_params and the limits, generated from the parameter schema */

#ifdef __cplusplus
extern "C" {
#endif

typedef enum tsr_rt_status {
  TSR_RT_OK = 0,                    /* control computed, QP optimal */
  TSR_RT_QP_ITERATION_LIMIT = 1,    /* QP stopped at its cap; u is the in-bounds clipped iterate */
  TSR_RT_QP_INFEASIBLE = 2,         /* QP infeasible (not expected with box bounds); u = held plan */
  TSR_RT_QP_NUMERICAL_FAILURE = 3,  /* QP failed numerically; u = held plan, in bounds */
  TSR_RT_INVALID_MEASUREMENT = 4,   /* non-finite sigma/omega or |omega| > p.max_measured_rate; u = hold dl,
                                       zero thrust (in bounds); the next good one recovers */
  TSR_RT_NOT_CONVERGED = 5,         /* max_sqp_iter > 1 and the SQP did not converge; u in bounds */
  TSR_RT_INVALID_ARGUMENT = 100,    /* null pointer or non-finite argument; nothing changed */
  TSR_RT_INVALID_PARAMS = 101,      /* tsr_rt_create: the parameters are unusable (see message) */
  TSR_RT_OUT_OF_MEMORY = 102        /* tsr_rt_create: allocation failed */
} tsr_rt_status;

typedef struct tsr_rt_info {
  int status;            /* tsr_rt_status of this call */
  int qp_status;         /* 0 optimal, 1 iteration limit, 2 infeasible, 3 numerical, 4 invalid input */
  int qp_iterations;
  int sqp_iterations;
  int relinearized;      /* 1 if feedback had to linearise at the measurement */
  int clipped;           /* 1 if the output had to be clipped to the bounds or rate limit */
  int slack;             /* 1 if the last tension is below the slack threshold (thrusters only) */
  double cost;           /* predicted cost (Eq. 9), NaN if the QP failed */
  double prepare_time;   /* seconds */
  double feedback_time;  /* seconds */
  double x[6];           /* error state used */
} tsr_rt_info;

typedef struct tsr_rt_controller tsr_rt_controller;

/* p (out): every field set to the paper's scenario (NOTES.md) with its reported equilibrium,
 * plus struct_size and layout, which tsr_rt_create checks. Start every tsr_rt_params here. */
void tsr_rt_params_init(tsr_rt_params* p);

/* Validate p and allocate a controller into *out. On TSR_RT_INVALID_PARAMS, if msg is not
 * NULL, a description is written into msg (at most msg_len bytes, NUL-terminated): a field
 * outside its rule (docs/parameters.md), or a p not made by this library's tsr_rt_params_init
 * (another struct_size or layout). */
tsr_rt_status tsr_rt_create(const tsr_rt_params* p, tsr_rt_controller** out, char* msg, int msg_len);
void tsr_rt_destroy(tsr_rt_controller* c);

/* feedback then prepare. sigma: MRP body relative to LVLH; omega: body rate [rad/s];
 * u: out [dl, tau_x, tau_y, tau_z], always within the bounds. info may be NULL. */
tsr_rt_status tsr_rt_step(tsr_rt_controller* c, const double sigma[3], const double omega[3],
                          double u[4], tsr_rt_info* info);
tsr_rt_status tsr_rt_feedback(tsr_rt_controller* c, const double sigma[3], const double omega[3],
                              double u[4], tsr_rt_info* info);
tsr_rt_status tsr_rt_prepare(tsr_rt_controller* c, tsr_rt_info* info);
/* Forget the plan; u_prev (may be NULL for zero) is the control applied before the next step. */
tsr_rt_status tsr_rt_reset(tsr_rt_controller* c, const double u_prev[4]);
/* New tension measurement (LVLH); the next feedback re-linearises. Its direction moves the
 * equilibrium to the nearest one of the new direction (p.follow_tension); below p.slack_tension
 * the tether counts as slack. */
tsr_rt_status tsr_rt_set_tension(tsr_rt_controller* c, const double T[3]);

/* Text of a status; takes int so that any value a caller passes is defined ("unknown status"). */
const char* tsr_rt_status_string(int status);
/* Bytes allocated by tsr_rt_create for this instance (the controller object and its buffers). */
unsigned long tsr_rt_footprint(const tsr_rt_controller* c);
const char* tsr_rt_version(void);

#ifdef __cplusplus
}
#endif

#endif /* TSR_RT_H */
