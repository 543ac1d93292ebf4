/* Processor-in-the-loop: a closed loop with the controller and the plant both on the target.
 *
 * The scenario (PIL_SCENARIO, a header that targets/build.py writes from a tsr_rt.Scenario:
 * every parameter, and the number of samples) runs from rest at the LVLH attitude, each
 * sample as a flight task would: tsr_rt_feedback at the measurement, tsr_rt_prepare after
 * the control is out. The instance lives in a static buffer through tsr_rt_create_in.
 *
 * Each sample prints one line, every double as the hex of its IEEE bits so that the host
 * reads exactly what the target computed: "s k status qp_iterations u[4] x[6]" with x the
 * error state the controller used. Then "memsize B", "stack B" (bare metal: the painted stack's high-water
 * mark; 0 where not measured) and "done". A controller refused at create prints "refused"
 * and its message and exits 1.
 *
 * tsr_rt_pil_mark() is called before tsr_rt_feedback, between it and tsr_rt_prepare, and
 * after tsr_rt_prepare: the instruction counter (targets/qemu_insn) reads its count at each
 * call, so the three marks of a sample bound its feedback and its prepare. Two marks in a
 * row first measure what a mark itself adds. */
#include <stdint.h>
#include <string.h>

#include <tsr_rt/tsr_rt.h>

#include "pil_io.h"
#include "rigid_body_plant.h"
#include PIL_SCENARIO /* void pil_scenario(tsr_rt_params*); PIL_SAMPLES */

#ifndef PIL_ARENA_BYTES
#define PIL_ARENA_BYTES (1024 * 1024)
#endif
#define PLANT_SUBSTEPS 20

static _Alignas(TSR_RT_BUFFER_ALIGNMENT) unsigned char arena[PIL_ARENA_BYTES];
/* Never set: keeps tsr_rt_step in the image, so that its heap check covers step as well. */
static volatile int pil_use_step = 0;

__attribute__((noinline)) void tsr_rt_pil_mark(void) { __asm__ volatile("" ::: "memory"); }

static char* put_hex(char* out, uint64_t bits, int digits) {
  for (int i = digits - 1; i >= 0; --i) *out++ = "0123456789abcdef"[(bits >> (4 * i)) & 15u];
  return out;
}

static char* put_double(char* out, double v) {
  uint64_t bits;
  memcpy(&bits, &v, sizeof bits);
  *out++ = ' ';
  return put_hex(out, bits, 16);
}

static void put_count(const char* label, uint64_t n) {
  char line[64];
  char* o = line;
  while (*label) *o++ = *label++;
  *o++ = ' ';
  o = put_hex(o, n, 16);
  *o++ = '\n';
  *o = '\0';
  pil_puts(line);
}

int main(void) {
  tsr_rt_params p;
  tsr_rt_params_init(&p);
  pil_scenario(&p);
  char msg[512];
  const size_t need = tsr_rt_memsize(&p);
  tsr_rt_controller* c = NULL;
  if (need == 0 || need > sizeof arena ||
      tsr_rt_create_in(&p, arena, sizeof arena, &c, msg, (int)sizeof msg) != TSR_RT_OK) {
    pil_puts("refused ");
    pil_puts(need > sizeof arena ? "memsize above PIL_ARENA_BYTES" : msg);
    pil_puts("\n");
    return 1;
  }
  rbp_plant plant;
  rbp_init(&plant, &p);
  double y[6] = {0, 0, 0, 0, 0, 0};
  tsr_rt_pil_mark();
  tsr_rt_pil_mark();
  for (int k = 0; k < PIL_SAMPLES; ++k) {
    double u[4];
    tsr_rt_info info;
    tsr_rt_status st;
    if (pil_use_step) {
      st = tsr_rt_step(c, y, y + 3, u, &info);
    } else {
      tsr_rt_pil_mark();
      st = tsr_rt_feedback(c, y, y + 3, u, &info);
      tsr_rt_pil_mark();
      tsr_rt_prepare(c, NULL);
      tsr_rt_pil_mark();
    }
    char line[24 + 10 * 17 + 2];
    char* o = line;
    *o++ = 's';
    *o++ = ' ';
    o = put_hex(o, (uint64_t)k, 8);
    *o++ = ' ';
    o = put_hex(o, (uint64_t)st, 2);
    *o++ = ' ';
    o = put_hex(o, (uint64_t)info.qp_iterations, 4);
    for (int i = 0; i < 4; ++i) o = put_double(o, u[i]);
    for (int i = 0; i < 6; ++i) o = put_double(o, info.x[i]);
    *o++ = '\n';
    *o = '\0';
    pil_puts(line);
    rbp_advance(&plant, y, u, p.dT, PLANT_SUBSTEPS);
  }
  put_count("memsize", need);
  put_count("stack", pil_stack_used());
  /* No tsr_rt_destroy: a flight task's instance lives as long as its buffer, and destroy's
   * free() (for tsr_rt_create's block) is the one heap symbol it would bring into the image. */
  pil_puts("done\n");
  return 0;
}
