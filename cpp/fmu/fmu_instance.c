/* The FMU instance's life cycle: instantiation, initialisation (where the controller is made
 * in the importer's memory), the sample of each fmi2DoStep, reset and free. */
#include "fmu_instance.h"

#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "tsr_rt_fmu_ports.h"

/* How far a communication step may differ from dT, and a communication point from the one
 * the last step ended at, as a fraction of dT: round-off of the master's own time arithmetic,
 * never a different step (which is refused, not resampled). */
#define FMU_TIME_TOL 1e-6

/* A refusal from the C API can pass 256 characters (tsr_rt.h); the rest is our own text. */
#define FMU_MESSAGE_LEN 768

static const char* phase_name(fmu_phase p) {
  switch (p) {
    case FMU_INSTANTIATED: return "instantiated";
    case FMU_INITIALIZATION: return "initialisation mode";
    case FMU_STEPPING: return "stepping";
    case FMU_TERMINATED: return "terminated";
    case FMU_ERROR: return "the error state";
  }
  return "?";
}

static void vlog(const fmi2CallbackFunctions* cb, const char* name, int logging_on, fmi2Status status,
                 const char* fmt, va_list ap) {
  if (cb == NULL || cb->logger == NULL) return;
  if (status < fmi2Error && !logging_on) return;
  char text[FMU_MESSAGE_LEN];
  vsnprintf(text, sizeof text, fmt, ap);
  const char* category = status >= fmi2Error ? "logStatusError" : status == fmi2Warning ? "logStatusWarning" : "logInfo";
  /* The text goes as an argument: a '%' in it must not be read as a format. */
  cb->logger(cb->componentEnvironment, name ? name : "tsr_rt", status, category, "%s", text);
}

void fmu_log(const fmu_instance* f, fmi2Status status, const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vlog(&f->cb, f->name, f->logging_on, status, fmt, ap);
  va_end(ap);
}

fmi2Status fmu_fail(fmu_instance* f, const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vlog(&f->cb, f->name, f->logging_on, fmi2Error, fmt, ap);
  va_end(ap);
  f->phase = FMU_ERROR;
  return fmi2Error;
}

fmi2Status fmu_require(fmu_instance* f, unsigned allowed, const char* what) {
  if (allowed & (1u << f->phase)) return fmi2OK;
  if (f->phase == FMU_ERROR) {
    /* Already failed: say so, and stay in the error state. */
    fmu_log(f, fmi2Error, "%s refused: the instance is in the error state after an earlier error; "
                          "call fmi2Reset or fmi2FreeInstance", what);
    return fmi2Error;
  }
  return fmu_fail(f, "%s is not allowed in %s", what, phase_name(f->phase));
}

static void fail_early(const fmi2CallbackFunctions* cb, fmi2String name, const char* fmt, ...)
    __attribute__((format(printf, 3, 4)));
static void fail_early(const fmi2CallbackFunctions* cb, fmi2String name, const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vlog(cb, name, 1, fmi2Error, fmt, ap);
  va_end(ap);
}

fmu_instance* fmu_new(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resource_location,
                      const fmi2CallbackFunctions* functions, fmi2Boolean logging_on) {
  if (functions == NULL || functions->allocateMemory == NULL || functions->freeMemory == NULL) {
    fail_early(functions, name, "fmi2Instantiate: the callbacks allocateMemory and freeMemory are required");
    return NULL;
  }
  if (name == NULL || name[0] == '\0') {
    fail_early(functions, name, "fmi2Instantiate: the instance name must not be empty");
    return NULL;
  }
  if (type != fmi2CoSimulation) {
    fail_early(functions, name, "fmi2Instantiate: this FMU is for co-simulation only (fmuType %d)", (int)type);
    return NULL;
  }
  if (guid == NULL || strcmp(guid, TSR_RT_FMU_GUID) != 0) {
    fail_early(functions, name, "fmi2Instantiate: GUID %s is not this binary's %s (modelDescription.xml from "
               "another build)", guid ? guid : "(null)", TSR_RT_FMU_GUID);
    return NULL;
  }
  tsr_rt_params start;
  double port_start[TSR_RT_FMU_VR_END - TSR_RT_FMU_PORT_BASE];
  char msg[FMU_MESSAGE_LEN];
  if (fmu_read_start_values(resource_location, &start, port_start, msg, sizeof msg) != 0) {
    fail_early(functions, name, "fmi2Instantiate: %s", msg);
    return NULL;
  }
  fmu_instance* f = (fmu_instance*)functions->allocateMemory(1, sizeof(fmu_instance));
  char* copy = (char*)functions->allocateMemory(strlen(name) + 1, 1);
  if (f == NULL || copy == NULL) {
    if (f) functions->freeMemory(f);
    if (copy) functions->freeMemory(copy);
    fail_early(functions, name, "fmi2Instantiate: allocateMemory gave no memory");
    return NULL;
  }
  memcpy(copy, name, strlen(name) + 1);
  /* The callbacks' struct has const members: copied as bytes. */
  memcpy((void*)&f->cb, functions, sizeof f->cb);
  f->name = copy;
  f->logging_on = logging_on != fmi2False;
  f->start = start;
  memcpy(f->port_start, port_start, sizeof port_start);
  f->block = NULL;
  f->ctrl = NULL;
  fmu_reset(f);
  return f;
}

static void drop_controller(fmu_instance* f) {
  if (f->ctrl) tsr_rt_destroy(f->ctrl);
  if (f->block) f->cb.freeMemory(f->block);
  f->ctrl = NULL;
  f->block = NULL;
}

void fmu_free(fmu_instance* f) {
  if (f == NULL) return;
  drop_controller(f);
  f->cb.freeMemory(f->name);
  f->cb.freeMemory(f);
}

fmi2Status fmu_reset(fmu_instance* f) {
  drop_controller(f);
  f->params = f->start;
  f->start_time = 0.0;
  f->next_time = 0.0;
  f->samples = 0;
  f->tension_set = 0;
  fmu_ports_to_start(f);
  f->phase = FMU_INSTANTIATED;
  return fmi2OK;
}

fmi2Status fmu_setup(fmu_instance* f, double start_time) {
  if (fmu_require(f, 1u << FMU_INSTANTIATED, "fmi2SetupExperiment") != fmi2OK) return fmi2Error;
  if (!isfinite(start_time)) return fmu_fail(f, "fmi2SetupExperiment: start time %g is not finite", start_time);
  f->start_time = start_time;
  return fmi2OK;
}

fmi2Status fmu_enter_initialization(fmu_instance* f) {
  if (fmu_require(f, 1u << FMU_INSTANTIATED, "fmi2EnterInitializationMode") != fmi2OK) return fmi2Error;
  f->phase = FMU_INITIALIZATION;
  return fmi2OK;
}

fmi2Status fmu_exit_initialization(fmu_instance* f) {
  if (fmu_require(f, 1u << FMU_INITIALIZATION, "fmi2ExitInitializationMode") != fmi2OK) return fmi2Error;
  char msg[FMU_MESSAGE_LEN];
  /* The validator's own message: the one tsr_rt_create_in would give. */
  if (tsr_rt_validate(&f->params, msg, (int)sizeof msg) != TSR_RT_REFUSAL_NONE)
    return fmu_fail(f, "fmi2ExitInitializationMode: the parameters are refused: %s", msg);
  const size_t need = tsr_rt_memsize(&f->params);
  /* allocateMemory promises malloc's alignment only: align inside a larger block. */
  f->block = f->cb.allocateMemory(need + TSR_RT_BUFFER_ALIGNMENT, 1);
  if (f->block == NULL)
    return fmu_fail(f, "fmi2ExitInitializationMode: allocateMemory gave no %zu bytes", need + TSR_RT_BUFFER_ALIGNMENT);
  const uintptr_t a = (uintptr_t)f->block;
  void* buf = (void*)((a + TSR_RT_BUFFER_ALIGNMENT - 1) & ~(uintptr_t)(TSR_RT_BUFFER_ALIGNMENT - 1));
  const tsr_rt_status s = tsr_rt_create_in(&f->params, buf, need, &f->ctrl, msg, (int)sizeof msg);
  if (s != TSR_RT_OK) {
    drop_controller(f);
    return fmu_fail(f, "fmi2ExitInitializationMode: %s: %s", tsr_rt_status_string(s), msg);
  }
  /* A tension input never set is the parameter T: the controller starts from it. */
  if (!f->tension_set) memcpy(f->tension, f->params.T, sizeof f->tension);
  tsr_rt_sigma_eq(f->ctrl, f->sigma_eq);
  f->next_time = f->start_time;
  f->samples = 0;
  f->phase = FMU_STEPPING;
  fmu_log(f, fmi2OK, "controller created: N = %d, dT = %g s, %zu bytes", f->params.N, f->params.dT, need);
  return fmi2OK;
}

fmi2Status fmu_do_step(fmu_instance* f, double t, double h) {
  if (f->phase == FMU_INSTANTIATED || f->phase == FMU_INITIALIZATION)
    return fmu_fail(f, "fmi2DoStep before initialisation: call fmi2EnterInitializationMode and "
                       "fmi2ExitInitializationMode first");
  if (fmu_require(f, 1u << FMU_STEPPING, "fmi2DoStep") != fmi2OK) return fmi2Error;
  const double dT = f->params.dT;
  if (!(fabs(h - dT) <= FMU_TIME_TOL * dT))
    return fmu_fail(f, "fmi2DoStep: communication step %.17g s is not the controller's sample time dT = %.17g s: "
                       "step the FMU at dT (it samples, it does not resample)", h, dT);
  if (!(fabs(t - f->next_time) <= FMU_TIME_TOL * dT))
    return fmu_fail(f, "fmi2DoStep: communication point %.17g s is not where the last step ended (%.17g s)", t,
                    f->next_time);
  /* The sample at t. The inputs are finite (fmu_set_real refuses others), so neither call
   * can refuse them; a sample without navigation is flown on the controller's prediction. */
  tsr_rt_info info;
  tsr_rt_measure_tension(f->ctrl, f->tension);
  const tsr_rt_status s = f->valid ? tsr_rt_feedback(f->ctrl, f->sigma, f->omega, f->u, &info)
                                   : tsr_rt_feedback_predicted(f->ctrl, f->u, &info);
  f->status = (int)s;
  f->qp_iterations = info.qp_iterations;
  f->feedback_time = info.feedback_time;
  tsr_rt_sigma_eq(f->ctrl, f->sigma_eq);
  tsr_rt_prepare(f->ctrl, &info);
  f->prepare_time = info.prepare_time;
  f->next_time = t + h;
  ++f->samples;
  return fmi2OK;
}

fmi2Status fmu_terminate(fmu_instance* f) {
  if (fmu_require(f, 1u << FMU_STEPPING, "fmi2Terminate") != fmi2OK) return fmi2Error;
  f->phase = FMU_TERMINATED;
  return fmi2OK;
}
