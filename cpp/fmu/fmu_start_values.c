/* The FMU's start values, from resources/start_values.txt: the scenario the FMU was built for
 * (python -m tsr_rt.fmu build writes the file and modelDescription.xml's start attributes from
 * the same values), so the binary itself holds no scenario.
 *
 * The file: a first line "tsr_rt start values <GUID>", then one line a value reference,
 * "<value reference> <value> [name]", every parameter and port exactly once; a value is what
 * strtod reads (inf included), integral for an Integer or Boolean. */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmu_instance.h"

#define FMU_START_FILE "start_values.txt"
#define FMU_START_HEADER "tsr_rt start values "

/* The path a file: URI names, percent-decoded; 0 or -1 if it is no local file URI. */
static int uri_to_path(const char* uri, char* out, size_t len) {
  const char* p = uri;
  if (strncmp(p, "file:", 5) != 0) return -1;
  p += 5;
  if (strncmp(p, "//", 2) == 0) {  /* file://host/path: only the local host */
    p += 2;
    if (strncmp(p, "localhost", 9) == 0) p += 9;
    if (*p != '/') return -1;
  }
  size_t n = 0;
  while (*p) {
    int c = (unsigned char)*p++;
    if (c == '%' && isxdigit((unsigned char)p[0]) && isxdigit((unsigned char)p[1])) {
      const char hex[3] = {p[0], p[1], '\0'};
      c = (int)strtol(hex, NULL, 16);
      p += 2;
    }
    if (n + 1 >= len) return -1;
    out[n++] = (char)c;
  }
  out[n] = '\0';
  return 0;
}

int fmu_read_start_values(const char* resource_location, tsr_rt_params* params, double* port_start, char* msg,
                          size_t msg_len) {
  if (resource_location == NULL) {
    snprintf(msg, msg_len, "no resource location: the start values are in the FMU's resources/%s", FMU_START_FILE);
    return -1;
  }
  char path[4096];
  if (uri_to_path(resource_location, path, sizeof path - sizeof FMU_START_FILE - 1) != 0) {
    snprintf(msg, msg_len, "resource location %s is not a local file: URI", resource_location);
    return -1;
  }
  const size_t n = strlen(path);
  snprintf(path + n, sizeof path - n, "%s%s", (n > 0 && path[n - 1] == '/') ? "" : "/", FMU_START_FILE);
  FILE* file = fopen(path, "r");
  if (file == NULL) {
    snprintf(msg, msg_len, "cannot open %s: %s", path, strerror(errno));
    return -1;
  }
  tsr_rt_params_init(params);
  enum { kPorts = TSR_RT_FMU_VR_END - TSR_RT_FMU_PORT_BASE };
  unsigned char seen[TSR_RT_FMU_PARAMETERS + kPorts];
  memset(seen, 0, sizeof seen);
  char line[512];
  int ok = 0, lineno = 0;
  if (fgets(line, sizeof line, file) == NULL || strncmp(line, FMU_START_HEADER, strlen(FMU_START_HEADER)) != 0 ||
      strncmp(line + strlen(FMU_START_HEADER), TSR_RT_FMU_GUID, strlen(TSR_RT_FMU_GUID)) != 0) {
    snprintf(msg, msg_len, "%s does not start with \"%s%s\" (another build's file)", path, FMU_START_HEADER,
             TSR_RT_FMU_GUID);
    goto done;
  }
  lineno = 1;
  while (fgets(line, sizeof line, file) != NULL) {
    ++lineno;
    char* end = NULL;
    errno = 0;
    const unsigned long vr = strtoul(line, &end, 10);
    if (end == line || errno != 0) {
      snprintf(msg, msg_len, "%s:%d: no value reference", path, lineno);
      goto done;
    }
    char* vend = NULL;
    const double v = strtod(end, &vend);
    if (vend == end) {
      snprintf(msg, msg_len, "%s:%d: no value after value reference %lu", path, lineno, vr);
      goto done;
    }
    int kind = 0, input = 0;
    size_t slot = 0;
    void* at = NULL;
    if (vr < TSR_RT_FMU_PARAMETERS) {
      at = fmu_parameter(params, (fmi2ValueReference)vr, &kind, NULL, 0);
      slot = vr;
    } else if (vr >= TSR_RT_FMU_PORT_BASE && vr < TSR_RT_FMU_VR_END) {
      at = fmu_port_kind((fmi2ValueReference)vr, &kind, &input) ? port_start : NULL;
      slot = TSR_RT_FMU_PARAMETERS + (vr - TSR_RT_FMU_PORT_BASE);
    }
    if (at == NULL) {
      snprintf(msg, msg_len, "%s:%d: value reference %lu is not one of this FMU's", path, lineno, vr);
      goto done;
    }
    if (seen[slot]) {
      snprintf(msg, msg_len, "%s:%d: value reference %lu given twice", path, lineno, vr);
      goto done;
    }
    seen[slot] = 1;
    if (kind != KIND_REAL && !(v == floor(v) && fabs(v) < 2147483648.0)) {
      snprintf(msg, msg_len, "%s:%d: value reference %lu takes an integer, not %g", path, lineno, vr, v);
      goto done;
    }
    if (vr < TSR_RT_FMU_PARAMETERS) {
      if (kind == KIND_REAL)
        *(double*)at = v;
      else
        *(int*)at = (int)v;
    } else {
      port_start[vr - TSR_RT_FMU_PORT_BASE] = v;
    }
  }
  for (size_t i = 0; i < sizeof seen; ++i)
    if (!seen[i]) {
      const unsigned long vr = i < TSR_RT_FMU_PARAMETERS ? (unsigned long)i
                                                         : TSR_RT_FMU_PORT_BASE + (unsigned long)(i - TSR_RT_FMU_PARAMETERS);
      snprintf(msg, msg_len, "%s: no start value for value reference %lu", path, vr);
      goto done;
    }
  ok = 1;
done:
  fclose(file);
  return ok ? 0 : -1;
}
