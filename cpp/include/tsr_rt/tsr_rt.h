/* tsr_rt C API: the SQP-RTI detumbling controller for flight software.
 *
 * Plain C types; no exception crosses this boundary; every call that can fail returns a
 * status. Units are SI and radians throughout; matrices are row-major.
 *
 * Call sequence of a 10 Hz task, with the instance in memory the caller owns (no malloc):
 *     tsr_rt_params p;  tsr_rt_params_init(&p);  (edit p; fields in docs/parameters.md)
 *     size_t need = tsr_rt_memsize(&p);            (0: p is invalid)
 *     (buf: need bytes, aligned to TSR_RT_BUFFER_ALIGNMENT, e.g. a static array)
 *     tsr_rt_controller* c;  char msg[512];          (a refusal can pass 256 characters)
 *     tsr_rt_create_in(&p, buf, need, &c, msg, (int)sizeof msg);
 *     each period:  tsr_rt_feedback(c, sigma, omega, u, &info);  send u;  tsr_rt_prepare(c, &info);
 *     tsr_rt_destroy(c);                           (then the caller frees or reuses buf)
 * or, with one malloc inside:  tsr_rt_create(&p, &c, msg, (int)sizeof msg); ... tsr_rt_destroy(c);
 *
 * Memory: tsr_rt_create makes exactly one malloc (and tsr_rt_destroy the matching free);
 * no other function allocates, tsr_rt_create_in and tsr_rt_memsize included, and no C++
 * exception is thrown inside (the library builds with -fno-exceptions -fno-rtti for the flight
 * targets). Every refusal, the validator's and a terminal Riccati equation with no usable
 * solution, is a status and a message.
 * Threads: the one global state is the clock hook (tsr_rt_set_clock), set before any instance
 * runs. One instance must not be used from two threads at once; separate instances, and the
 * functions that take no instance, may be used concurrently.
 *
 * The contract.
 *   What create accepts: a p from tsr_rt_params_init (same struct_size and layout), every
 *   field within its rule (docs/parameters.md; J a rigid body's inertia), sigma_eq an
 *   equilibrium of the geometry, and numerics that can work, checked on the model linearised
 *   at the equilibrium: the sample time resolves the fastest swing (dT |lambda| <=
 *   TSR_RT_SAMPLE_MODE_LIMIT), the RK4 substep integrates it at every valid rate
 *   (dT/m (|lambda| + max_measured_rate) <= TSR_RT_RK4_STEP_LIMIT), the prediction and the
 *   stage Hessian are finite (and positive definite), and one sample of full control cannot
 *   take the debris from rest past max_measured_rate. A refusal is one message naming the
 *   quantity and the change it needs (for example the m or dT to use); tsr_rt_validate gives
 *   its kind as well (tsr_rt_refusal).
 *   What each status means for u: u is always finite and within the bounds and the TM rate
 *   limit. 0: the QP's optimum. 1: the QP's iterate at its cap, clipped. 2, 3: the plan held
 *   from the last good solve, clipped. 4: the safe control (hold dl, zero thrust, clipped).
 *   5: the last SQP iterate (max_sqp_iter > 1 only). 6: the QP's optimum at the controller's
 *   own prediction (no measurement). 7: the safe control (no measurement for too long).
 *   8: the QP's optimum on a stale tension (older than p.tension_timeout; the last is kept).
 *   What recovers how: a bad measurement (status 4) needs nothing: the next good one is used
 *   as if none had been bad. A non-finite tension is refused (TSR_RT_INVALID_ARGUMENT) and
 *   changes nothing; a finite one, however large or small, keeps sigma_eq finite. After any
 *   sequence of calls, tsr_rt_reset and a good measurement and tension return the instance to
 *   work (status 0 at an equilibrium of that tension). The equilibrium follows the tension's
 *   direction by the smallest rotation each time it changes, so it depends on the path: a
 *   closed loop of directions leaves it turned about the lever arm by the loop's solid angle
 *   (still an equilibrium).
 */
#ifndef TSR_RT_H
#define TSR_RT_H

#include <stddef.h>

#include "tsr_rt_params.h" /* tsr_rt_params and the limits, generated from the parameter schema */

#ifdef __cplusplus
extern "C" {
#endif

/* Alignment in bytes that tsr_rt_create_in requires of its buffer, the same on every target
 * (the layout's, for Eigen's fixed-size types; a static array needs
 * _Alignas(TSR_RT_BUFFER_ALIGNMENT) in C11). Where malloc aligns to less (8 on 32-bit ARM),
 * tsr_rt_create aligns within the block it allocates. */
#define TSR_RT_BUFFER_ALIGNMENT 16

typedef enum tsr_rt_status {
  TSR_RT_OK = 0,                    /* control computed, QP optimal */
  TSR_RT_QP_ITERATION_LIMIT = 1,    /* QP stopped at its cap (stagewise path: or stalled short of its
                                        tolerances); u is the in-bounds clipped (best) iterate */
  TSR_RT_QP_INFEASIBLE = 2,         /* QP infeasible (not expected with box bounds); u = held plan */
  TSR_RT_QP_NUMERICAL_FAILURE = 3,  /* QP failed numerically; u = held plan, in bounds */
  TSR_RT_INVALID_MEASUREMENT = 4,   /* non-finite sigma/omega or |omega| > p.max_measured_rate; u = hold dl,
                                       zero thrust (in bounds); the next good one recovers */
  TSR_RT_NOT_CONVERGED = 5,         /* max_sqp_iter > 1 and the SQP did not converge; u in bounds */
  TSR_RT_PREDICTED = 6,             /* no measurement (tsr_rt_feedback_predicted): the QP's optimum at the
                                       controller's own prediction, up to p.max_predicted_samples in a row */
  TSR_RT_NAVIGATION_LOST = 7,       /* no measurement, past p.max_predicted_samples or with nothing to
                                       predict from: u = hold dl, zero thrust (in bounds); the next
                                       measurement recovers */
  TSR_RT_TENSION_STALE = 8,         /* the QP's optimum, on the last tension, which is older than
                                       p.tension_timeout (no tsr_rt_set_tension or
                                       tsr_rt_measure_tension for longer); info.tension_stale */
  TSR_RT_INVALID_ARGUMENT = 100,    /* null pointer or non-finite argument; nothing changed */
  TSR_RT_INVALID_PARAMS = 101,      /* create/create_in: the parameters are unusable (see message) */
  TSR_RT_OUT_OF_MEMORY = 102,       /* tsr_rt_create: allocation failed */
  TSR_RT_BUFFER_TOO_SMALL = 103,    /* tsr_rt_create_in: size < tsr_rt_memsize(p) */
  TSR_RT_BUFFER_MISALIGNED = 104,   /* tsr_rt_create_in: buffer not aligned to TSR_RT_BUFFER_ALIGNMENT */
  TSR_RT_INVALID_SNAPSHOT = 105     /* tsr_rt_restore: refused (see message); nothing changed */
} tsr_rt_status;

typedef struct tsr_rt_info {
  int status;            /* tsr_rt_status of this call */
  int qp_status;         /* 0 optimal, 1 iteration limit, 2 infeasible, 3 numerical, 4 invalid input */
  int qp_iterations;
  int sqp_iterations;
  int relinearized;      /* 1 if feedback had to linearise at the measurement */
  int clipped;           /* 1 if the output had to be clipped to the bounds or rate limit */
  int slack;             /* 1 if the last tension is below the slack threshold (thrusters only) */
  int predicted;         /* samples in a row without a measurement, this one included (0 with one) */
  int tension_stale;     /* 1 if the tension in use is older than p.tension_timeout */
  double tension_age;    /* [s] since the last tsr_rt_set_tension or tsr_rt_measure_tension */
  double cost;           /* predicted cost (Eq. 9), NaN if the QP failed */
  double prepare_time;   /* seconds by the clock hook (tsr_rt_set_clock); 0 with no clock */
  double feedback_time;  /* seconds by the clock hook; 0 with no clock */
  double x[6];           /* error state used */
} tsr_rt_info;

/* An instance: opaque, made by tsr_rt_create or tsr_rt_create_in, ended by tsr_rt_destroy. */
typedef struct tsr_rt_controller tsr_rt_controller;

/* Fill *p with the paper's scenario (docs/paper.md, horizon N = 2) and its reported equilibrium,
 * and set p->struct_size and p->layout, which every create checks: start every tsr_rt_params
 * here, then change what differs.
 *   p: out; every field is written. NULL: nothing happens.
 * Allocates nothing; thread-safe. */
void tsr_rt_params_init(tsr_rt_params* p);

/* The kind of rule a parameter set breaks (tsr_rt_validate), so that a caller can act on the
 * kind, e.g. draw again after a numerical-envelope refusal, without reading the message (the
 * message says what to change). */
typedef enum tsr_rt_refusal {
  TSR_RT_REFUSAL_NONE = 0,         /* accepted: every rule holds */
  TSR_RT_REFUSAL_FIELD = 1,        /* one field outside its own rule (docs/parameters.md): finite,
                                      bounds, integer range, matrix definiteness */
  TSR_RT_REFUSAL_CROSS_FIELD = 2,  /* a rule across fields: T nonzero, lever arm BN0 nonzero,
                                      dl_min <= dl_max, tau_min <= tau_max */
  TSR_RT_REFUSAL_EQUILIBRIUM = 3,  /* sigma_eq is not an equilibrium of the geometry (residual torque
                                      above TSR_RT_SIGMA_EQ_RESIDUAL_TOL |BN0||T|) */
  TSR_RT_REFUSAL_NUMERICAL = 4,    /* the numerical envelope, on the model linearised at the
                                      equilibrium: sample time, RK4 substeps, control authority,
                                      finite prediction, stage Hessian (see "The contract") */
  TSR_RT_REFUSAL_STRUCT = 5,       /* p is NULL, or not made by this library's tsr_rt_params_init
                                      (another struct_size or layout) */
  TSR_RT_REFUSAL_MODEL = 6         /* this library's model is specialised for one mission (python -m
                                      codegen --fixed; CMake TSR_RT_MODEL_DIR): p's J, C, alpha,
                                      beta, l0, dT or m differ from those it folds, or p asks for
                                      the adaptive estimator, which needs the run-time model */
} tsr_rt_refusal;

/* The validator tsr_rt_create and tsr_rt_create_in run, on its own: builds nothing.
 *   p:       in, the parameters, or NULL (TSR_RT_REFUSAL_STRUCT).
 *   msg:     out, may be NULL; on return "" if p is accepted, else the message tsr_rt_create_in
 *            gives for it, at most msg_len bytes including the terminating NUL (msg_len <= 0:
 *            not written).
 *   msg_len: in, size of msg in bytes.
 * Returns the kind of the first rule p breaks, in the order STRUCT, FIELD, CROSS_FIELD, MODEL,
 * EQUILIBRIUM, NUMERICAL, or TSR_RT_REFUSAL_NONE if p breaks none: then tsr_rt_memsize(p) > 0,
 * and create accepts p unless terminal_riccati is set and its Riccati equation has no usable
 * solution (that equation is solved only when the instance is built: TSR_RT_INVALID_PARAMS).
 * Allocates nothing; thread-safe. */
tsr_rt_refusal tsr_rt_validate(const tsr_rt_params* p, char* msg, int msg_len);

/* Bytes an instance with parameters *p needs in tsr_rt_create_in (the instance object and
 * every buffer, alignment padding included; it grows about as 560 N^2 bytes).
 *   p: in, the parameters; validated exactly as tsr_rt_create_in validates them.
 * Returns 0 if p is NULL or the parameters are invalid (tsr_rt_validate refuses them and
 * says why). The terminal Riccati equation sizes nothing and is not solved here: a
 * terminal_riccati set without a usable solution has a size, and create refuses it.
 * Allocates nothing; thread-safe. */
size_t tsr_rt_memsize(const tsr_rt_params* p);

/* Validate *p and lay a whole instance out in the caller's buffer: no malloc, no new.
 *   p:       in, the parameters (copied; p may be discarded afterwards).
 *   buffer:  in, at least tsr_rt_memsize(p) bytes, aligned to TSR_RT_BUFFER_ALIGNMENT. The
 *            caller owns it: it must stay valid and untouched until tsr_rt_destroy(*out), after
 *            which the caller frees or reuses it (tsr_rt_destroy never frees it).
 *   size:    in, bytes available at buffer; only the first tsr_rt_memsize(p) are used.
 *   out:     out, the instance (it starts at buffer). On any failure *out is set to NULL.
 *   msg:     out, may be NULL; on return holds "" on success or a description of the failure,
 *            at most msg_len bytes including the terminating NUL (msg_len <= 0: not written).
 * Returns TSR_RT_OK; TSR_RT_INVALID_ARGUMENT if out, p or buffer is NULL (with out NULL
 * nothing is written at all); TSR_RT_BUFFER_MISALIGNED; TSR_RT_INVALID_PARAMS (checked
 * before anything is written into buffer: a field outside its rule, docs/parameters.md, or a
 * p not made by this library's tsr_rt_params_init, i.e. another struct_size or layout); TSR_RT_BUFFER_TOO_SMALL (message gives both
 * sizes). On failure the buffer may have been partly written and holds no instance.
 * Allocates nothing for valid parameters; thread-safe on distinct buffers. */
tsr_rt_status tsr_rt_create_in(const tsr_rt_params* p, void* buffer, size_t size, tsr_rt_controller** out,
                               char* msg, int msg_len);

/* As tsr_rt_create_in, in one block from malloc of tsr_rt_memsize(p) bytes (the convenience
 * form; tsr_rt_destroy frees the block). p, out, msg, msg_len as for tsr_rt_create_in.
 * Returns TSR_RT_OK, TSR_RT_INVALID_ARGUMENT (out or p NULL), TSR_RT_INVALID_PARAMS or
 * TSR_RT_OUT_OF_MEMORY; on failure *out is NULL and nothing stays allocated.
 * Allocates exactly once on success; thread-safe. */
tsr_rt_status tsr_rt_create(const tsr_rt_params* p, tsr_rt_controller** out, char* msg, int msg_len);

/* End an instance: runs its destructors; frees its block if tsr_rt_create made it, frees
 * nothing if tsr_rt_create_in did (the caller then owns the buffer again).
 *   c: in, the instance, or NULL (nothing happens); it must not be used afterwards.
 * Must not run concurrently with any other call on c. */
void tsr_rt_destroy(tsr_rt_controller* c);

/* One sample: tsr_rt_feedback, then tsr_rt_prepare for the next one.
 *   c:     in/out, the instance.
 *   sigma: in, MRP of the body relative to LVLH (any |sigma|; the shadow set is handled).
 *   omega: in, body rate relative to LVLH, body frame [rad/s].
 *   u:     out, [dl (TM length change) m, tau_x, tau_y, tau_z N m], always finite and within
 *          the bounds and the TM rate limit, whatever the status (see tsr_rt_status).
 *   info:  out, may be NULL; details of this call (see tsr_rt_info).
 * Returns a tsr_rt_status 0..5 or 8, or TSR_RT_INVALID_ARGUMENT if c, sigma, omega or u is NULL
 * (then nothing is written and nothing changes). Allocates nothing; does not block. */
tsr_rt_status tsr_rt_step(tsr_rt_controller* c, const double sigma[3], const double omega[3],
                          double u[4], tsr_rt_info* info);

/* The latency-critical half of a sample: solve the QP prepared by the last tsr_rt_prepare
 * (re-linearising at the measurement if it has to) and return the control to apply now.
 * Arguments, statuses and the NULL case as for tsr_rt_step. Allocates nothing. */
tsr_rt_status tsr_rt_feedback(tsr_rt_controller* c, const double sigma[3], const double omega[3],
                              double u[4], tsr_rt_info* info);

/* A sample with no navigation: the controller flies its own prediction (the state its model
 * gives from the last sample under the control applied since) as if it had been measured.
 *   c:    in/out, the instance.
 *   u:    out, as for tsr_rt_feedback: finite, within the bounds and the TM rate limit.
 *   info: out, may be NULL; info->predicted counts the samples in a row without a measurement.
 * Returns TSR_RT_PREDICTED (the QP's optimum; a non-optimal QP gives its own status 1-3, 5) for
 * up to p.max_predicted_samples samples in a row, then TSR_RT_NAVIGATION_LOST with the safe
 * control, as also when there is nothing to predict from (no good measurement since create,
 * reset or an invalid one). The next tsr_rt_feedback with a measurement recovers as after an
 * invalid one. A predicted sample gives the adaptive estimator no interval.
 * TSR_RT_INVALID_ARGUMENT if c or u is NULL (nothing written, nothing changed). Allocates
 * nothing. */
tsr_rt_status tsr_rt_feedback_predicted(tsr_rt_controller* c, double u[4], tsr_rt_info* info);

/* tsr_rt_feedback_predicted, then tsr_rt_prepare for the next sample. Arguments and statuses as
 * for tsr_rt_feedback_predicted. Allocates nothing. */
tsr_rt_status tsr_rt_step_predicted(tsr_rt_controller* c, double u[4], tsr_rt_info* info);

/* The other half: linearise and condense along the shifted plan for the next sample (needs
 * no measurement; call it after sending u).
 *   c:    in/out, the instance.
 *   info: out, may be NULL; only info->prepare_time [s] is written.
 * Returns TSR_RT_OK, or TSR_RT_INVALID_ARGUMENT if c is NULL. Allocates nothing. */
tsr_rt_status tsr_rt_prepare(tsr_rt_controller* c, tsr_rt_info* info);

/* Forget the plan and the warm start: the instance behaves like a fresh one.
 *   c:      in/out, the instance.
 *   u_prev: in, may be NULL for zero; the control applied before the next step, [m, N m x3],
 *           clipped into the bounds.
 * Returns TSR_RT_OK, or TSR_RT_INVALID_ARGUMENT (nothing changed) if c is NULL or u_prev is
 * not finite. Allocates nothing. */
tsr_rt_status tsr_rt_reset(tsr_rt_controller* c, const double u_prev[4]);

/* New tension measurement; the next feedback re-linearises with it.
 *   c: in/out, the instance.
 *   T: in, tension in LVLH [N]. A taut tether (|T| >= p.slack_tension) whose direction changed moves
 *      the equilibrium to the nearest one of the new direction (p.follow_tension); below
 *      p.slack_tension the tether counts as slack (equilibrium held, thrusters only;
 *      info.slack = 1).
 * Returns TSR_RT_OK, or TSR_RT_INVALID_ARGUMENT (nothing changed) if c or T is NULL or T is
 * not finite. Allocates nothing. */
tsr_rt_status tsr_rt_set_tension(tsr_rt_controller* c, const double T[3]);

/* New bounds on u, at run time: an actuator lost, derated or stuck, told to the controller
 * without re-creating it (the plan, the warm start, the tension state and the estimate stay).
 *   c:       in/out, the instance.
 *   lower:   in, [dl_min m, tau_min x3 N m]; upper: in, [dl_max m, tau_max x3 N m]. A lost
 *            thruster axis is lower = upper = 0, a stuck TM lower[0] = upper[0] = its length.
 *   msg:     out, may be NULL; "" on success, else the refusal (as tsr_rt_create_in's), at most
 *            msg_len bytes including the terminating NUL (msg_len <= 0: not written).
 * Validated as create validates dl_min, dl_max, tau_min and tau_max, on the parameters the
 * instance was created with (the same rules: finite, 0 <= dl_min <= dl_max, tau_min <= tau_max,
 * the control authority of one sample). Applied from the next tsr_rt_feedback, which
 * re-linearises. The last applied control moves into the new box, so the TM rate limit holds
 * against it. Every later u is within the new bounds, whatever the status.
 * Returns TSR_RT_OK; TSR_RT_INVALID_PARAMS (refused: nothing changed); TSR_RT_INVALID_ARGUMENT
 * if c, lower or upper is NULL (nothing changed). Allocates nothing. */
tsr_rt_status tsr_rt_set_bounds(tsr_rt_controller* c, const double lower[4], const double upper[4], char* msg,
                                int msg_len);

/* Snapshot and restore, for a processor reset: everything the next controls depend on (the
 * plan, the warm starts, the prepared QP, the tension state, the adaptive estimate, the
 * bounds in use), with a header (format and library versions, the parameter layout, a
 * fingerprint of the parameters the instance was created with, the sizes) and a CRC-32.
 * Restored into an instance created with the same parameters, in any buffer, it gives
 * bit-identical controls to the uninterrupted instance from the next call on. Take it between
 * calls (after tsr_rt_prepare, or between feedback and prepare); keep it where a reset does
 * not reach. None of the three allocates.
 *
 * Bytes tsr_rt_snapshot writes for c (about tsr_rt_footprint(c) + 60); 0 if c is NULL. */
size_t tsr_rt_snapshot_size(const tsr_rt_controller* c);

/*   c:    in, the instance.
 *   buf:  out, tsr_rt_snapshot_size(c) bytes or more, any alignment.
 *   size: in, bytes at buf.
 * Returns TSR_RT_OK; TSR_RT_BUFFER_TOO_SMALL (nothing written); TSR_RT_INVALID_ARGUMENT if c or
 * buf is NULL. */
tsr_rt_status tsr_rt_snapshot(const tsr_rt_controller* c, void* buf, size_t size);

/*   c:    in/out, an instance created with the parameters the snapshot was taken with.
 *   buf:  in, the snapshot; size: in, its bytes.
 *   msg:  out, may be NULL; "" on success, else why it is refused, at most msg_len bytes
 *         including the NUL.
 * Returns TSR_RT_OK; TSR_RT_INVALID_SNAPSHOT, nothing changed, if it is truncated, corrupt
 * (every single-bit error is caught), of another format or library version or parameter
 * layout, of other parameters, or of another size; TSR_RT_INVALID_ARGUMENT if c or buf is
 * NULL. */
tsr_rt_status tsr_rt_restore(tsr_rt_controller* c, const void* buf, size_t size, char* msg, int msg_len);

/* A tension measurement as a sampled loop has one every sample: tsr_rt_set_tension when T
 * differs from the tension in use, nothing otherwise (an unchanged tension then costs no
 * re-linearisation). The batch closed loop and the Python Controller apply this same rule.
 *   c: in/out, the instance.
 *   T: in, tension in LVLH [N].
 * Returns TSR_RT_OK, or TSR_RT_INVALID_ARGUMENT (nothing changed) if c or T is NULL or T is
 * not finite. Allocates nothing. */
tsr_rt_status tsr_rt_measure_tension(tsr_rt_controller* c, const double T[3]);

/* The equilibrium the instance regulates to now: the parameters' sigma_eq as the tension
 * (follow_tension), the equilibrium set (track_equilibrium_set) and the estimate (adaptive)
 * have moved it.
 *   c:        in, the instance.
 *   sigma_eq: out, MRP LVLH -> body.
 * Returns TSR_RT_OK, or TSR_RT_INVALID_ARGUMENT (nothing written) if c or sigma_eq is NULL.
 * Allocates nothing. */
tsr_rt_status tsr_rt_sigma_eq(const tsr_rt_controller* c, double sigma_eq[3]);

/* The equilibrium attitude of Eq. 3 for a geometry of the caller's own: the attitude whose
 * lever arm BN0 = C + l0 a(alpha, beta) points along the tension (stable branch, BN0 x R T = 0
 * with BN0 . R T > 0), reached from `reference` by the smallest rotation.
 *   C:            in, capture point, body frame [m].
 *   alpha, beta:  in, TM axis angles [rad], a = [cos b sin a, cos b cos a, sin b].
 *   l0:           in, TM length [m] (any finite value; only the lever arm matters).
 *   T:            in, tension, LVLH [N]; only its direction matters.
 *   reference:    in, may be NULL for LVLH (zero MRP); the attitude to rotate from (MRP).
 *   sigma_eq_out: out, the equilibrium MRP (LVLH -> body), |sigma_eq_out| <= 1.
 * Returns TSR_RT_OK, or TSR_RT_INVALID_ARGUMENT, sigma_eq_out untouched, if a pointer other
 * than reference is NULL, an input is not finite, or |BN0| or |T| is below 1e-12 (no
 * equilibrium). Allocates nothing; thread-safe. */
tsr_rt_status tsr_rt_equilibrium(const double C[3], double alpha, double beta, double l0, const double T[3],
                                 const double reference[3], double sigma_eq_out[3]);

/* Text of a status (static storage, never NULL). Takes int so that any value a caller passes
 * is defined ("unknown status"). Allocates nothing; thread-safe. */
const char* tsr_rt_status_string(int status);

/* Bytes the instance occupies: the instance object and every buffer, padding included; equal
 * to tsr_rt_memsize of its parameters, for either way of creating it. 0 if c is NULL.
 * Allocates nothing; thread-safe (reads nothing that changes). */
unsigned long tsr_rt_footprint(const tsr_rt_controller* c);

/* The library version, "major.minor.patch" (static storage). Thread-safe. */
const char* tsr_rt_version(void);

/* Bytes of the scalar the controller computes in: 8 (double, the default build) or 4 (a
 * float build, TSR_RT_REAL=float, for single-precision FPUs). Every value crossing this API
 * is a double either way: a float build converts once on the way in and once on the way out,
 * and refuses a parameter that float cannot carry. Thread-safe. */
size_t tsr_rt_real_bytes(void);

/* The clock that times tsr_rt_info.prepare_time and feedback_time, for every instance.
 *   now: in, returns seconds from a fixed origin, monotonic (e.g. a board timer); NULL: no
 *        clock, and both times are then 0.
 * Hosted builds start with the C++ steady clock; a bare-metal build (CMAKE_SYSTEM_NAME
 * Generic, TSR_RT_STEADY_CLOCK=OFF) starts with none. Call it before any instance runs, not
 * while one does: it is one process-wide pointer, read on every step. Allocates nothing. */
void tsr_rt_set_clock(double (*now)(void));

#ifdef __cplusplus
}
#endif

#endif /* TSR_RT_H */
