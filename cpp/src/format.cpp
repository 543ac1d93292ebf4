#include "tsr_rt/format.hpp"

#include "tsr_rt/real.hpp"

#include <cmath>
#include <cstdint>
#ifndef TSR_RT_OWN_FORMAT
#include <cstdio>
#endif

namespace tsr_rt {

namespace {

// The text being written: counts every character, stores those that fit.
struct Sink {
  char* out;
  std::size_t len;
  std::size_t n = 0;
  void put(char c) noexcept {
    if (out != nullptr && n + 1 < len) out[n] = c;
    ++n;
  }
  void put(const char* s) noexcept {
    while (*s) put(*s++);
  }
};

void put_unsigned(Sink& s, std::uint64_t v, unsigned base, int width, bool zero) noexcept {
  char digits[24];
  int k = 0;
  do {
    digits[k++] = "0123456789abcdef"[v % base];
    v /= base;
  } while (v != 0);
  for (int i = k; i < width; ++i) s.put(zero ? '0' : ' ');
  while (k > 0) s.put(digits[--k]);
}

// The numbers are formatted in the controller's scalar (real.hpp): a float build keeps no
// double arithmetic, its messages included. Per precision: the largest k with 10^k exact, the
// digits that tell every value apart, and where the subnormals start (with the power of ten
// that lifts them, within an ulp of its decimal value).
#if defined(TSR_RT_REAL_FLOAT)
constexpr int kExactPow10 = 10;
constexpr int kMaxDigits = 9;
constexpr Real kTiny = 1e-30;
constexpr int kTinyShift = 20;
#else
constexpr int kExactPow10 = 22;
constexpr int kMaxDigits = 17;
constexpr Real kTiny = 1e-280;
constexpr int kTinyShift = 200;
#endif

// 10^k: exact for 0 <= k <= kExactPow10.
Real pow10(int k) noexcept {
  Real r = 1;
  for (int i = 0; i < k; ++i) r *= 10;
  return r;
}

// a (> 0, finite) * 10^-k, as one correctly rounded operation where 10^|k| is exact.
Real scale_down(Real a, int k) noexcept {
  const int x = kExactPow10;
  if (k >= 0) return k <= x ? a / pow10(k) : a / pow10(x) / pow10(k - x);
  return -k <= x ? a * pow10(-k) : a * pow10(x) * pow10(-k - x);
}

// The p significant digits of a (> 0, finite, 1 <= p <= kMaxDigits): digits (out, most
// significant first) and the decimal exponent of the first one.
void significant(Real a, int p, char* digits, int& exp10) noexcept {
  // A subnormal holds fewer bits than the digits asked for after any scaling that keeps it
  // subnormal: bring it into the normal range first.
  int shift = 0;
  if (a < kTiny) {
    a *= pow10(kTinyShift / 2) * pow10(kTinyShift / 2);
    shift = -kTinyShift;
  }
  int e = static_cast<int>(std::floor(std::log10(a)));
  std::uint64_t n = 0;
  const Real top = pow10(p), bottom = pow10(p - 1);
  for (int tries = 0; tries < 3; ++tries) {  // log10 can be one off near powers of ten
    const Real m = std::nearbyint(scale_down(a, e - p + 1));
    if (m >= top) {
      ++e;
      continue;
    }
    if (m < bottom) {
      --e;
      continue;
    }
    n = static_cast<std::uint64_t>(m);
    break;
  }
  if (n == 0) n = static_cast<std::uint64_t>(bottom);  // unreachable for finite a > 0
  for (int i = p - 1; i >= 0; --i) {
    digits[i] = static_cast<char>('0' + n % 10);
    n /= 10;
  }
  exp10 = e + shift;
}

void put_special(Sink& s, Real v) noexcept {
  if (std::signbit(v)) s.put('-');
  s.put(std::isnan(v) ? "nan" : "inf");
}

// %.pg
void put_g(Sink& s, Real v, int p) noexcept {
  if (!std::isfinite(v)) return put_special(s, v);
  if (p == 0) p = 1;
  if (p > kMaxDigits) p = kMaxDigits;
  if (std::signbit(v)) s.put('-');
  const Real a = std::abs(v);
  if (a == 0) return s.put('0');
  char d[kMaxDigits];
  int x = 0;
  significant(a, p, d, x);
  int last = p - 1;  // trailing zeros go
  while (last > 0 && d[last] == '0') --last;
  if (x < -4 || x >= p) {
    s.put(d[0]);
    if (last > 0) {
      s.put('.');
      for (int i = 1; i <= last; ++i) s.put(d[i]);
    }
    s.put('e');
    s.put(x < 0 ? '-' : '+');
    put_unsigned(s, static_cast<std::uint64_t>(x < 0 ? -x : x), 10, 2, true);
    return;
  }
  if (x < 0) {
    s.put("0.");
    for (int i = 0; i < -x - 1; ++i) s.put('0');
    for (int i = 0; i <= last; ++i) s.put(d[i]);
    return;
  }
  for (int i = 0; i <= x; ++i) s.put(d[i]);
  if (last > x) {
    s.put('.');
    for (int i = x + 1; i <= last; ++i) s.put(d[i]);
  }
}

// %.pf, for the magnitudes messages print (10^p |v| below 1e18); larger ones as %g.
void put_f(Sink& s, Real v, int p) noexcept {
  if (!std::isfinite(v)) return put_special(s, v);
  if (p > 9 || !(std::abs(v) * pow10(p) < Real(1e18))) return put_g(s, v, kMaxDigits);
  if (std::signbit(v)) s.put('-');
  const Real scaled = std::nearbyint(std::abs(v) * pow10(p));
  const std::uint64_t n = static_cast<std::uint64_t>(scaled), unit = static_cast<std::uint64_t>(pow10(p));
  put_unsigned(s, n / unit, 10, 1, false);
  if (p > 0) {
    s.put('.');
    put_unsigned(s, n % unit, 10, p, true);
  }
}

}  // namespace

int vformat(char* out, std::size_t len, const char* fmt, va_list args) noexcept {
  Sink s{out, len};
  for (const char* f = fmt; *f != '\0'; ++f) {
    if (*f != '%') {
      s.put(*f);
      continue;
    }
    ++f;
    bool zero = false;
    if (*f == '0') {
      zero = true;
      ++f;
    }
    int width = 0;
    while (*f >= '0' && *f <= '9') width = 10 * width + (*f++ - '0');
    int precision = -1;
    if (*f == '.') {
      ++f;
      precision = 0;
      if (*f == '*') {
        precision = va_arg(args, int);
        ++f;
      } else {
        while (*f >= '0' && *f <= '9') precision = 10 * precision + (*f++ - '0');
      }
    }
    bool size_t_arg = false;
    if (*f == 'z') {
      size_t_arg = true;
      ++f;
    }
    switch (*f) {
      case 's': s.put(va_arg(args, const char*)); break;
      case 'c': s.put(static_cast<char>(va_arg(args, int))); break;
      case 'd': {
        const long long v = va_arg(args, int);
        if (v < 0) s.put('-');
        put_unsigned(s, static_cast<std::uint64_t>(v < 0 ? -v : v), 10, width, zero);
        break;
      }
      case 'u':
      case 'x': {
        const std::uint64_t v = size_t_arg ? va_arg(args, std::size_t) : va_arg(args, unsigned);
        put_unsigned(s, v, *f == 'x' ? 16 : 10, width, zero);
        break;
      }
      // A Real reaches here promoted to double (varargs); back to Real is the one conversion.
      case 'g': put_g(s, static_cast<Real>(va_arg(args, double)), precision < 0 ? 6 : precision); break;
      case 'f': put_f(s, static_cast<Real>(va_arg(args, double)), precision < 0 ? 6 : precision); break;
      case '%': s.put('%'); break;
      case '\0': --f; break;  // a lone '%' at the end
      default: s.put('?'); break;
    }
  }
  if (out != nullptr && len > 0) out[s.n < len ? s.n : len - 1] = '\0';
  return static_cast<int>(s.n);
}

int format(char* out, std::size_t len, const char* fmt, ...) noexcept {
  va_list args;
  va_start(args, fmt);
  const int n = vformat(out, len, fmt, args);
  va_end(args);
  return n;
}

int vprint_message(char* out, std::size_t len, const char* fmt, va_list args) noexcept {
#ifdef TSR_RT_OWN_FORMAT
  return vformat(out, len, fmt, args);
#else
  return std::vsnprintf(out, len, fmt, args);
#endif
}

void copy_message(char* out, std::size_t len, const char* text) noexcept {
  if (out == nullptr || len == 0) return;
  std::size_t i = 0;
  for (; i + 1 < len && text[i] != '\0'; ++i) out[i] = text[i];
  out[i] = '\0';
}

int print_message_c(char* out, std::size_t len, const char* fmt, ...) noexcept {
  va_list args;
  va_start(args, fmt);
  const int n = vprint_message(out, len, fmt, args);
  va_end(args);
  return n;
}

bool fail_message_c(char* out, std::size_t len, const char* fmt, ...) noexcept {
  if (out == nullptr || len == 0) return false;
  va_list args;
  va_start(args, fmt);
  vprint_message(out, len, fmt, args);
  va_end(args);
  return false;
}

}  // namespace tsr_rt
