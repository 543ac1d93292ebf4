/* The bare-metal board support of targets/: output through semihosting, exit, and the stack
 * high-water mark. The project's own startup (startup.c) and linker script (mps2.ld) for the
 * qemu MPS2 boards; a team's own board replaces these three files. */
#ifndef TSR_RT_BOARD_H
#define TSR_RT_BOARD_H

#include <stddef.h>

/* text: in, NUL-terminated; written to the host's stdout (semihosting SYS_WRITE0). */
void board_puts(const char* text);
/* code: in, 0 for success; ends the program (semihosting SYS_EXIT). Never returns. */
void board_exit(int code) __attribute__((noreturn));
/* Bytes of the stack ever used since the reset (the painted stack's untouched words counted
 * from its bottom). */
size_t board_stack_used(void);

#endif
