// The messages' printf, for builds without the C library's: a bare-metal newlib's snprintf
// prints a double through its dtoa, which takes its buffers from malloc. A refusal message
// must not need a heap, so the freestanding build (TSR_RT_FREESTANDING) formats with this.
//
// The subset the library's messages use: %s, %c, %d, %u, %zu, %x (with a width and the '0'
// flag), %g and %f (with a precision, ".N" or ".*"), and %%. %g gives the same text as the C
// library's to the digits asked for, except that the last digit can differ where the exact
// decimal value lies within rounding of a tie (the scaling by 10^k is one correctly rounded
// operation for |k| <= 22, two beyond: 2.5e300 at %.1g gives 2e+300, the C library 3e+300).
// Hosted builds keep the C library's vsnprintf.
#pragma once

#include <cstdarg>
#include <cstddef>

namespace tsr_rt {

// out (out, may be null when len is 0): the text, NUL-terminated, truncated to len bytes.
// fmt (in): the format; the arguments as for printf. Returns the length the whole text would
// have (as snprintf). Allocates nothing.
int vformat(char* out, std::size_t len, const char* fmt, va_list args) noexcept;
int format(char* out, std::size_t len, const char* fmt, ...) noexcept;

// The one printf of the library's messages (validate, the C API): vformat where the build
// defines TSR_RT_OWN_FORMAT (TSR_RT_FREESTANDING), the C library's vsnprintf elsewhere.
// Arguments as for vformat.
int vprint_message(char* out, std::size_t len, const char* fmt, va_list args) noexcept;
int print_message_c(char* out, std::size_t len, const char* fmt, ...) noexcept;
// print_message for a refusal: writes the text (out may be null: nothing) and returns false,
// so that a check reads `return fail_message(msg, len, ...);`.
bool fail_message_c(char* out, std::size_t len, const char* fmt, ...) noexcept;

namespace format_detail {
// A varargs call promotes a float to double anyway. Written out here, once, the conversion
// leaves -Wdouble-promotion (a float build's proof of no double arithmetic) to flag only
// arithmetic, not the messages' arguments.
inline double vararg(float v) noexcept { return static_cast<double>(v); }
template <class T>
T vararg(T v) noexcept {
  return v;
}
}  // namespace format_detail

// print_message_c and fail_message_c with the arguments as for printf: what the library calls.
template <class... A>
int print_message(char* out, std::size_t len, const char* fmt, A... args) noexcept {
  return print_message_c(out, len, fmt, format_detail::vararg(args)...);
}
template <class... A>
bool fail_message(char* out, std::size_t len, const char* fmt, A... args) noexcept {
  return fail_message_c(out, len, fmt, format_detail::vararg(args)...);
}
// text (in) copied into out (out, may be null), NUL-terminated, truncated to len bytes.
void copy_message(char* out, std::size_t len, const char* text) noexcept;

}  // namespace tsr_rt
