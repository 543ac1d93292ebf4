/* Values by reference: the parameters (every tsr_rt_params element, numbered in the schema's
 * order from TSR_RT_PARAMS_C_FIELDS) and the ports (tsr_rt_fmu_ports.h). */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "fmu_instance.h"
#include "tsr_rt_fmu_ports.h"

typedef struct {
  const char* name;
  size_t offset;
  int kind;
  int rows, cols;
} param_field;

#define TSR_RT_FMU_FIELD(name, kind, rows, cols) {#name, offsetof(tsr_rt_params, name), KIND_##kind, rows, cols},
static const param_field kFields[] = {TSR_RT_PARAMS_C_FIELDS(TSR_RT_FMU_FIELD)};
#undef TSR_RT_FMU_FIELD

/* "name" (1 x 1), "name[i]" (n x 1) or "name[r,c]", 1-based: modelDescription.xml's names. */
static void element_name(const char* base, int rows, int cols, int i, char* out, size_t len) {
  if (rows * cols == 1)
    snprintf(out, len, "%s", base);
  else if (cols == 1)
    snprintf(out, len, "%s[%d]", base, i + 1);
  else
    snprintf(out, len, "%s[%d,%d]", base, i / cols + 1, i % cols + 1);
}

void* fmu_parameter(tsr_rt_params* p, fmi2ValueReference vr, int* kind, char* name, size_t name_len) {
  fmi2ValueReference first = 0;
  for (size_t k = 0; k < sizeof kFields / sizeof kFields[0]; ++k) {
    const param_field* fd = &kFields[k];
    const int count = fd->rows * fd->cols;
    if (vr < first + (fmi2ValueReference)count) {
      const int i = (int)(vr - first);
      *kind = fd->kind;
      if (name) element_name(fd->name, fd->rows, fd->cols, i, name, name_len);
      char* base = (char*)p + fd->offset;
      return fd->kind == KIND_REAL ? (void*)((double*)base + i) : (void*)((int*)base + i);
    }
    first += (fmi2ValueReference)count;
  }
  return NULL;
}

/* Where each port's elements live in an instance. */
#define FMU_STORE_SIGMA(f) (f)->sigma
#define FMU_STORE_OMEGA(f) (f)->omega
#define FMU_STORE_TENSION(f) (f)->tension
#define FMU_STORE_VALID(f) &(f)->valid
#define FMU_STORE_U(f) (f)->u
#define FMU_STORE_STATUS(f) &(f)->status
#define FMU_STORE_QP_ITERATIONS(f) &(f)->qp_iterations
#define FMU_STORE_PREPARE_TIME(f) &(f)->prepare_time
#define FMU_STORE_FEEDBACK_TIME(f) &(f)->feedback_time
#define FMU_STORE_SIGMA_EQ_IN_USE(f) (f)->sigma_eq

void* fmu_port(fmu_instance* f, fmi2ValueReference vr, int* kind, int* input, char* name, size_t len) {
#define TSR_RT_FMU_PORT(macro, base, size, k, in)                                  \
  if (vr >= TSR_RT_FMU_VR_##macro && vr < TSR_RT_FMU_VR_##macro + (size)) {          \
    const int i = (int)(vr - TSR_RT_FMU_VR_##macro);                                  \
    *kind = KIND_##k;                                                                 \
    *input = in;                                                                      \
    if (name) element_name(base, size, 1, i, name, len);                              \
    return (void*)(FMU_STORE_##macro(f) + i);                                         \
  }
  TSR_RT_FMU_PORTS(TSR_RT_FMU_PORT)
#undef TSR_RT_FMU_PORT
  return NULL;
}

int fmu_port_kind(fmi2ValueReference vr, int* kind, int* input) {
#define TSR_RT_FMU_PORT_KIND(macro, base, size, k, in)                    \
  if (vr >= TSR_RT_FMU_VR_##macro && vr < TSR_RT_FMU_VR_##macro + (size)) { \
    *kind = KIND_##k;                                                      \
    *input = in;                                                           \
    return 1;                                                              \
  }
  TSR_RT_FMU_PORTS(TSR_RT_FMU_PORT_KIND)
#undef TSR_RT_FMU_PORT_KIND
  return 0;
}

void fmu_ports_to_start(fmu_instance* f) {
  for (fmi2ValueReference vr = TSR_RT_FMU_PORT_BASE; vr < TSR_RT_FMU_VR_END; ++vr) {
    int kind = 0, input = 0;
    void* at = fmu_port(f, vr, &kind, &input, NULL, 0);
    const double v = f->port_start[vr - TSR_RT_FMU_PORT_BASE];
    if (kind == KIND_REAL)
      *(double*)at = v;
    else
      *(int*)at = (int)v;
  }
}

static const char* const kTypeName[] = {"Real", "Integer", "Boolean"};

/* Where value reference vr of FMI type `type` lives, for reading (set = 0) or writing
 * (set = 1) in f's phase; NULL after fmu_fail says why. */
static void* locate(fmu_instance* f, fmi2ValueReference vr, int type, int set, char* name, size_t len,
                    int* is_input) {
  int kind = 0, input = 0;
  void* at = fmu_parameter(&f->params, vr, &kind, name, len);
  const int is_param = at != NULL;
  if (!at) at = fmu_port(f, vr, &kind, &input, name, len);
  if (!at) {
    fmu_fail(f, "value reference %u is not one of this FMU's", vr);
    return NULL;
  }
  if (kind != type) {
    fmu_fail(f, "%s (value reference %u) is a %s, not a %s", name, vr, kTypeName[kind], kTypeName[type]);
    return NULL;
  }
  if (set) {
    if (is_param && f->phase != FMU_INSTANTIATED && f->phase != FMU_INITIALIZATION) {
      fmu_fail(f, "parameter %s is fixed: set it before fmi2ExitInitializationMode (or after fmi2Reset)", name);
      return NULL;
    }
    if (!is_param && !input) {
      fmu_fail(f, "%s is an output: it cannot be set", name);
      return NULL;
    }
  }
  *is_input = input;
  return at;
}

static const unsigned kSettable = (1u << FMU_INSTANTIATED) | (1u << FMU_INITIALIZATION) | (1u << FMU_STEPPING);
static const unsigned kReadable = ~0u;

/* One loop for the three types: check every reference first, so that a refused set changes
 * nothing, then copy. */
#define TSR_RT_FMU_ACCESS(fn_name, c_type, type, set, what, copy)                                      \
  fmi2Status fn_name(fmu_instance* f, const fmi2ValueReference vr[], size_t nvr, c_type values[]) {     \
    if (fmu_require(f, (set) ? kSettable : kReadable, what) != fmi2OK) return fmi2Error;                 \
    if (nvr > 0 && (vr == NULL || values == NULL)) return fmu_fail(f, "%s: NULL array", what);        \
    char name[64];                                                                                      \
    int input = 0;                                                                                      \
    for (int pass = 0; pass < 2; ++pass)                                                                \
      for (size_t n = 0; n < nvr; ++n) {                                                                \
        void* at = locate(f, vr[n], type, set, name, sizeof name, &input);                              \
        if (!at) return fmi2Error;                                                                      \
        copy                                                                                            \
      }                                                                                                 \
    return fmi2OK;                                                                                      \
  }

TSR_RT_FMU_ACCESS(fmu_get_real, fmi2Real, KIND_REAL, 0, "fmi2GetReal",
                  if (pass == 1) values[n] = *(double*)at;)
TSR_RT_FMU_ACCESS(fmu_get_integer, fmi2Integer, KIND_INT, 0, "fmi2GetInteger",
                  if (pass == 1) values[n] = *(int*)at;)
TSR_RT_FMU_ACCESS(fmu_get_boolean, fmi2Boolean, KIND_BOOL, 0, "fmi2GetBoolean",
                  if (pass == 1) values[n] = *(int*)at ? fmi2True : fmi2False;)
/* A measurement must be finite: a sample without navigation is valid = false. Parameters
 * may be anything here; fmi2ExitInitializationMode validates them all together. */
TSR_RT_FMU_ACCESS(fmu_set_real, const fmi2Real, KIND_REAL, 1, "fmi2SetReal",
                  if (pass == 0 && input && !isfinite(values[n])) return fmu_fail(
                      f, "input %s = %g is not finite: set valid = false for a sample without navigation", name,
                      values[n]);
                  if (pass == 1) {
                    *(double*)at = values[n];
                    if (vr[n] >= TSR_RT_FMU_VR_TENSION && vr[n] < TSR_RT_FMU_VR_TENSION + 3) f->tension_set = 1;
                  })
TSR_RT_FMU_ACCESS(fmu_set_integer, const fmi2Integer, KIND_INT, 1, "fmi2SetInteger",
                  if (pass == 1) *(int*)at = values[n];)
TSR_RT_FMU_ACCESS(fmu_set_boolean, const fmi2Boolean, KIND_BOOL, 1, "fmi2SetBoolean",
                  if (pass == 1) *(int*)at = values[n] != fmi2False;)
