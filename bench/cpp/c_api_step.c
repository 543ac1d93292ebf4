/* The C API as a bench stepper (bench/c_api_peer.py loads it with ctypes): one instance of the
 * paper scenario at horizon N, stepped as flight software steps it. Built with the bench
 * (TSR_RT_BUILD_BENCH) on whichever model the build has (TSR_RT_MODEL_DIR), so the generic and
 * the specialised model are timed through the same calls. */
#include <stdlib.h>

#include <tsr_rt/tsr_rt.h>

/* N (in): the horizon. msg (out): the refusal, msg_len bytes. Returns the instance, or NULL. */
tsr_rt_controller* bench_create(int N, char* msg, int msg_len) {
  tsr_rt_params p;
  tsr_rt_controller* c = NULL;
  tsr_rt_params_init(&p);
  p.N = N;
  return tsr_rt_create(&p, &c, msg, msg_len) == TSR_RT_OK ? c : NULL;
}

/* One sample: feedback on (sigma, omega) (in), u (out, 4), then prepare. out (out, 3): the
 * feedback's and the preparation's time [s] by the library's clock, and the QP status.
 * Returns the feedback's tsr_rt_status. */
int bench_step(tsr_rt_controller* c, const double sigma[3], const double omega[3], double u[4], double out[3]) {
  tsr_rt_info fb, pr;
  const tsr_rt_status st = tsr_rt_feedback(c, sigma, omega, u, &fb);
  tsr_rt_prepare(c, &pr);
  out[0] = fb.feedback_time;
  out[1] = pr.prepare_time;
  out[2] = (double)fb.qp_status;
  return (int)st;
}

/* c (in): the instance to free. */
void bench_destroy(tsr_rt_controller* c) { tsr_rt_destroy(c); }
