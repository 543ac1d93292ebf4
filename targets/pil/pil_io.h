/* Output of the processor-in-the-loop program, the same on every target: a line of text to
 * the host, and the exit. Linux targets write to stdout with write(2); bare-metal ones go
 * through the board's semihosting (targets/board). No stdio, so no heap behind it. */
#ifndef TSR_RT_PIL_IO_H
#define TSR_RT_PIL_IO_H

#include <stddef.h>

#if defined(__linux__)
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
static void pil_puts(const char* text) {
  size_t left = strlen(text);
  while (left > 0) {
    const ssize_t n = write(1, text, left);
    if (n <= 0) return;
    text += n;
    left -= (size_t)n;
  }
}
static size_t pil_stack_used(void) { return 0; } /* not measured: the static bound is */
#else
#include "board.h"
static void pil_puts(const char* text) { board_puts(text); }
static size_t pil_stack_used(void) { return board_stack_used(); }
#endif

#endif
