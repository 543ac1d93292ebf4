/* One FMU instance: the controller behind the FMI 2.0 co-simulation interface.
 *
 * The instance is a sampled controller. fmi2DoStep(t, h) takes the sample at t: it gives the
 * inputs set at t to tsr_rt_measure_tension and tsr_rt_feedback, makes the outputs the control
 * to hold over [t, t + h], and then runs tsr_rt_prepare for the next sample. The outputs do not
 * depend on the inputs of the same instant (ModelStructure: no direct feedthrough). With a
 * master that sets the inputs from the plant at t, steps this FMU and then the plant, the loop
 * is the one tsr_rt.simulate runs. h must be the controller's dT.
 *
 * Every memory block comes from the importer's allocateMemory, the controller's through
 * tsr_rt_create_in at fmi2ExitInitializationMode. Every refusal is an fmi2Error with a message
 * to the importer's logger (errors are logged whatever loggingOn says; info only with it on),
 * and puts the instance in the error state, where only the fmi2Get functions, fmi2Reset and
 * fmi2FreeInstance are accepted, as FMI 2.0 prescribes.
 */
#ifndef TSR_RT_FMU_INSTANCE_H
#define TSR_RT_FMU_INSTANCE_H

#include "fmi2_abi.h"
#include "tsr_rt/tsr_rt.h"
#include "tsr_rt_fmu_ports.h"

/* A value's type: the kinds of TSR_RT_PARAMS_C_FIELDS and TSR_RT_FMU_PORTS, which are FMI's
 * Real, Integer and Boolean. */
enum { KIND_REAL = 0, KIND_INT = 1, KIND_BOOL = 2 };

typedef enum {
  FMU_INSTANTIATED,    /* after fmi2Instantiate or fmi2Reset: parameters and inputs settable */
  FMU_INITIALIZATION,  /* between fmi2EnterInitializationMode and fmi2ExitInitializationMode */
  FMU_STEPPING,        /* the controller exists; fmi2DoStep takes samples */
  FMU_TERMINATED,      /* after fmi2Terminate */
  FMU_ERROR            /* after any fmi2Error: fmi2Reset or fmi2FreeInstance */
} fmu_phase;

typedef struct fmu_instance {
  fmi2CallbackFunctions cb;  /* the importer's; every block comes from cb.allocateMemory */
  char* name;                /* instance name, for the logger */
  int logging_on;            /* log info messages too (errors always) */
  fmu_phase phase;

  tsr_rt_params start;   /* the FMU's start values (resources/start_values.txt): fmi2Reset's */
  tsr_rt_params params;  /* the parameters as set; copied into the controller at exit-init */
  /* the ports' start values, by value reference - TSR_RT_FMU_PORT_BASE (the same file) */
  double port_start[TSR_RT_FMU_VR_END - TSR_RT_FMU_PORT_BASE];

  double sigma[3], omega[3], tension[3]; /* inputs */
  int valid;                             /* input: navigation valid */
  int tension_set;                       /* the tension input was set since (re)instantiation */

  double u[4];           /* outputs: the last sample's */
  int status, qp_iterations;
  double prepare_time, feedback_time, sigma_eq[3];

  double start_time;     /* fmi2SetupExperiment's (0 if it is not called) */
  double next_time;      /* the communication point the next fmi2DoStep must start at */
  long samples;          /* samples taken since initialisation */

  void* block;                 /* from cb.allocateMemory: the controller's buffer */
  tsr_rt_controller* ctrl;     /* in block, from fmi2ExitInitializationMode on */
} fmu_instance;

/* fmi2Instantiate's work. All pointers in, as FMI 2.0 defines them. Returns the instance, or
 * NULL after logging why (through functions->logger when there is one). */
fmu_instance* fmu_new(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resource_location,
                      const fmi2CallbackFunctions* functions, fmi2Boolean logging_on);
/* f: in, the instance or NULL; its blocks go back to the importer's freeMemory. */
void fmu_free(fmu_instance* f);

/* Log message (printf format) at status; errors always, the rest only with logging on. */
void fmu_log(const fmu_instance* f, fmi2Status status, const char* fmt, ...)
    __attribute__((format(printf, 3, 4)));
/* Log an error, put f in the error state, and return fmi2Error. */
fmi2Status fmu_fail(fmu_instance* f, const char* fmt, ...) __attribute__((format(printf, 2, 3)));
/* fmi2Error unless f->phase is one of the allowed ones (a bitmask of 1 << fmu_phase); what
 * names the call in the message. */
fmi2Status fmu_require(fmu_instance* f, unsigned allowed, const char* what);

/* The life cycle: each returns fmi2OK or fmu_fail's fmi2Error. */
fmi2Status fmu_setup(fmu_instance* f, double start_time);
fmi2Status fmu_enter_initialization(fmu_instance* f);
fmi2Status fmu_exit_initialization(fmu_instance* f); /* validates, creates the controller */
fmi2Status fmu_do_step(fmu_instance* f, double t, double h);
fmi2Status fmu_terminate(fmu_instance* f);
fmi2Status fmu_reset(fmu_instance* f); /* back to FMU_INSTANTIATED with the start values */

/* Values by reference (fmu_values.c). vr: in, nvr references; values: in (set) or out (get).
 * A reference of another type, unknown, or not settable in this phase is an fmi2Error, and
 * a set changes nothing then. */
fmi2Status fmu_get_real(fmu_instance* f, const fmi2ValueReference vr[], size_t nvr, fmi2Real values[]);
fmi2Status fmu_get_integer(fmu_instance* f, const fmi2ValueReference vr[], size_t nvr, fmi2Integer values[]);
fmi2Status fmu_get_boolean(fmu_instance* f, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean values[]);
fmi2Status fmu_set_real(fmu_instance* f, const fmi2ValueReference vr[], size_t nvr, const fmi2Real values[]);
fmi2Status fmu_set_integer(fmu_instance* f, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer values[]);
fmi2Status fmu_set_boolean(fmu_instance* f, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean values[]);

/* The inputs and outputs before the first sample: f->port_start. */
void fmu_ports_to_start(fmu_instance* f);

/* Read resources/start_values.txt under the FMU's resource location (a file: URI): the start
 * value of every parameter into *params and of every port into port_start (fmu_start_values.c).
 * Returns 0, or -1 after writing why into msg (msg_len bytes). */
int fmu_read_start_values(const char* resource_location, tsr_rt_params* params, double* port_start, char* msg,
                          size_t msg_len);

/* The parameter element with value reference vr (fmu_values.c): its field's kind (0 real, 1
 * int, 2 bool: KIND_*) and address in *p, or NULL if vr is no parameter's. name: out, "J[1,2]". */
void* fmu_parameter(tsr_rt_params* p, fmi2ValueReference vr, int* kind, char* name, size_t name_len);
/* The port element with value reference vr: kind as fmu_parameter's, *input 1 for an input,
 * its storage in *f, or NULL if vr is no port's. name: out, "u[2]". */
void* fmu_port(fmu_instance* f, fmi2ValueReference vr, int* kind, int* input, char* name, size_t name_len);
/* The port table alone: 1 and its kind and input flag if vr is a port's, else 0. */
int fmu_port_kind(fmi2ValueReference vr, int* kind, int* input);

#endif /* TSR_RT_FMU_INSTANCE_H */
