/* The exported FMI 2.0 co-simulation functions: each checks its instance pointer and hands
 * over to the instance (fmu_instance.c, fmu_values.c). What this FMU does not offer (FMU
 * state, directional derivatives, input derivatives, asynchronous steps; none is declared in
 * modelDescription.xml) is an fmi2Error with a message. */
#include <stddef.h>

#include "fmi2_abi.h"
#include "fmu_instance.h"

#define AS_FMU(c) ((fmu_instance*)(c))
#define REQUIRE_INSTANCE(c) \
  if ((c) == NULL) return fmi2Error

const char* fmi2GetTypesPlatform(void) { return "default"; }
const char* fmi2GetVersion(void) { return "2.0"; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean logging_on, size_t n_categories,
                               const fmi2String categories[]) {
  REQUIRE_INSTANCE(c);
  (void)n_categories;
  (void)categories;  /* every category follows the one switch */
  AS_FMU(c)->logging_on = logging_on != fmi2False;
  return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instance_name, fmi2Type fmu_type, fmi2String guid,
                              fmi2String resource_location, const fmi2CallbackFunctions* functions,
                              fmi2Boolean visible, fmi2Boolean logging_on) {
  (void)visible;  /* no user interface either way */
  return fmu_new(instance_name, fmu_type, guid, resource_location, functions, logging_on);
}

void fmi2FreeInstance(fmi2Component c) { fmu_free(AS_FMU(c)); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolerance_defined, fmi2Real tolerance,
                               fmi2Real start_time, fmi2Boolean stop_time_defined, fmi2Real stop_time) {
  REQUIRE_INSTANCE(c);
  (void)tolerance_defined;
  (void)tolerance;  /* the controller has no integration tolerance */
  (void)stop_time_defined;
  (void)stop_time;
  return fmu_setup(AS_FMU(c), start_time);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
  REQUIRE_INSTANCE(c);
  return fmu_enter_initialization(AS_FMU(c));
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
  REQUIRE_INSTANCE(c);
  return fmu_exit_initialization(AS_FMU(c));
}

fmi2Status fmi2Terminate(fmi2Component c) {
  REQUIRE_INSTANCE(c);
  return fmu_terminate(AS_FMU(c));
}

fmi2Status fmi2Reset(fmi2Component c) {
  REQUIRE_INSTANCE(c);
  return fmu_reset(AS_FMU(c));
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
  REQUIRE_INSTANCE(c);
  return fmu_get_real(AS_FMU(c), vr, nvr, value);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
  REQUIRE_INSTANCE(c);
  return fmu_get_integer(AS_FMU(c), vr, nvr, value);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
  REQUIRE_INSTANCE(c);
  return fmu_get_boolean(AS_FMU(c), vr, nvr, value);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
  REQUIRE_INSTANCE(c);
  (void)value;
  if (nvr == 0) return fmi2OK;
  return fmu_fail(AS_FMU(c), "fmi2GetString: value reference %u: this FMU has no String variables", vr ? vr[0] : 0u);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
  REQUIRE_INSTANCE(c);
  return fmu_set_real(AS_FMU(c), vr, nvr, value);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
  REQUIRE_INSTANCE(c);
  return fmu_set_integer(AS_FMU(c), vr, nvr, value);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
  REQUIRE_INSTANCE(c);
  return fmu_set_boolean(AS_FMU(c), vr, nvr, value);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
  REQUIRE_INSTANCE(c);
  (void)value;
  if (nvr == 0) return fmi2OK;
  return fmu_fail(AS_FMU(c), "fmi2SetString: value reference %u: this FMU has no String variables", vr ? vr[0] : 0u);
}

static fmi2Status not_offered(fmi2Component c, const char* what) {
  REQUIRE_INSTANCE(c);
  return fmu_fail(AS_FMU(c), "%s: not offered by this FMU (see its modelDescription.xml capabilities)", what);
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* state) {
  (void)state;
  return not_offered(c, "fmi2GetFMUstate");
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
  (void)state;
  return not_offered(c, "fmi2SetFMUstate");
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* state) {
  (void)state;
  return not_offered(c, "fmi2FreeFMUstate");
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t* size) {
  (void)state;
  (void)size;
  return not_offered(c, "fmi2SerializedFMUstateSize");
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
  (void)state;
  (void)bytes;
  (void)size;
  return not_offered(c, "fmi2SerializeFMUstate");
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate* state) {
  (void)bytes;
  (void)size;
  (void)state;
  return not_offered(c, "fmi2DeSerializeFMUstate");
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference unknown[], size_t n_unknown,
                                        const fmi2ValueReference known[], size_t n_known, const fmi2Real dv_known[],
                                        fmi2Real dv_unknown[]) {
  (void)unknown;
  (void)n_unknown;
  (void)known;
  (void)n_known;
  (void)dv_known;
  (void)dv_unknown;
  return not_offered(c, "fmi2GetDirectionalDerivative");
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
  (void)vr;
  (void)nvr;
  (void)order;
  (void)value;
  return not_offered(c, "fmi2SetRealInputDerivatives");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
  (void)vr;
  (void)nvr;
  (void)order;
  (void)value;
  return not_offered(c, "fmi2GetRealOutputDerivatives");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real current_communication_point, fmi2Real communication_step_size,
                      fmi2Boolean no_set_state_prior) {
  REQUIRE_INSTANCE(c);
  (void)no_set_state_prior;  /* no FMU state is kept either way */
  return fmu_do_step(AS_FMU(c), current_communication_point, communication_step_size);
}

fmi2Status fmi2CancelStep(fmi2Component c) { return not_offered(c, "fmi2CancelStep (every step is synchronous)"); }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Status* value) {
  (void)kind;
  (void)value;
  return not_offered(c, "fmi2GetStatus (every step is synchronous)");
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Real* value) {
  (void)kind;
  (void)value;
  return not_offered(c, "fmi2GetRealStatus (every step is synchronous)");
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Integer* value) {
  (void)kind;
  (void)value;
  return not_offered(c, "fmi2GetIntegerStatus (every step is synchronous)");
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Boolean* value) {
  (void)kind;
  (void)value;
  return not_offered(c, "fmi2GetBooleanStatus (every step is synchronous)");
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind kind, fmi2String* value) {
  (void)kind;
  (void)value;
  return not_offered(c, "fmi2GetStringStatus (every step is synchronous)");
}
