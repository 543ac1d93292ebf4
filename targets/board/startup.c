/* Reset, vector table and semihosting for the qemu MPS2 Cortex-M boards (mps2.ld).
 *
 * The reset handler turns the FPU on (CPACR: CP10 and CP11 full access; the core starts with
 * it off, and the first floating-point instruction would fault), copies .data, clears .bss,
 * paints the stack with a pattern so that its high-water mark can be read back, runs the C++
 * constructors and calls main. Faults print their name and stop the emulator. */
#include <stdint.h>

#include "board.h"

extern uint32_t __data_start, __data_end, __data_load, __bss_start, __bss_end;
extern uint32_t __stack_bottom, __stack_top;
extern void (*__init_array_start[])(void);
extern void (*__init_array_end[])(void);
int main(void);

#define STACK_PAINT 0x5AA5C33Cu
/* Words below the reset handler's own frame that painting leaves alone. */
#define PAINT_MARGIN_WORDS 64u

static int semihost(int op, const void* arg) {
  register int r0 __asm__("r0") = op;
  register const void* r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

void board_puts(const char* text) { semihost(0x04, text); /* SYS_WRITE0 */ }

void board_exit(int code) {
  /* SYS_EXIT: qemu exits 0 for ADP_Stopped_ApplicationExit, 1 for any other reason. */
  semihost(0x18, (const void*)(uintptr_t)(code == 0 ? 0x20026u : 0x20024u));
  for (;;) {
  }
}

size_t board_stack_used(void) {
  const uint32_t* p = &__stack_bottom;
  while (p < &__stack_top && *p == STACK_PAINT) ++p;
  return (size_t)((const char*)&__stack_top - (const char*)p);
}

static void fault(const char* what) {
  board_puts(what);
  board_exit(1);
}
static void hard_fault(void) { fault("board: hard fault\n"); }
static void other_fault(void) { fault("board: fault or unexpected interrupt\n"); }

void tsr_board_reset(void) {
  volatile uint32_t* cpacr = (volatile uint32_t*)0xE000ED88u;
  *cpacr |= 0xFu << 20;
  __asm__ volatile("dsb\n\tisb" ::: "memory");
  for (uint32_t *s = &__data_load, *d = &__data_start; d < &__data_end;) *d++ = *s++;
  for (uint32_t* d = &__bss_start; d < &__bss_end;) *d++ = 0;
  uint32_t* sp;
  __asm__ volatile("mov %0, sp" : "=r"(sp));
  for (uint32_t* p = &__stack_bottom; p < sp - PAINT_MARGIN_WORDS; ++p) *p = STACK_PAINT;
  for (void (**f)(void) = __init_array_start; f < __init_array_end; ++f) (*f)();
  board_exit(main());
}

/* Initial stack pointer, reset, then the 14 system exceptions (MemManage .. SysTick). */
__attribute__((section(".vectors"), used)) static void* const vectors[16] = {
    &__stack_top, (void*)tsr_board_reset, (void*)other_fault, (void*)hard_fault,
    (void*)other_fault, (void*)other_fault, (void*)other_fault, 0, 0, 0, 0,
    (void*)other_fault, (void*)other_fault, 0, (void*)other_fault, (void*)other_fault};
