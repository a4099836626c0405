#pragma once
// Numbers as text: the one formatter behind every report, message and generated file of
// ipamacs (instead of a fixed-size snprintf buffer in each folder). Three forms:
//
//   format(fmt, ...)         printf into a std::string of any length (C locale digits as
//                            printf writes them). The format string is checked at compile time.
//   format_finite(fmt, v)    format(fmt, v) for a finite v, else `non_finite` ("n/a"): tables
//                            where a missing figure must not print as "nan" or "-nan".
//   round_trip(v)            the fewest significant digits (%.Ng, N = 1…17) that read back with
//                            strtod to exactly v, but never fewer than v's integer digits, so
//                            an integer keeps all its digits: 0.1 → "0.1", 100000 → "100000",
//                            1/3 → "0.3333333333333333", 1e21 → "1e+21", NaN → "nan" or "-nan"
//                            (as printf writes it), inf → "inf".
//
// Bad input: none; format() with a format that does not match its arguments is undefined, as
// for printf (the compiler warns: -Wformat). These allocate: use them before or after a
// real-time loop, never inside it.
//
//   std::string s = core::format("%.6g V/mN (R² %.5f)", slope, r2);
//   std::string t = core::round_trip(0.25);   // "0.25", for a pattern file that must re-read

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace ipamacs::core {

#if defined(__GNUC__) || defined(__clang__)
#define IPAMACS_PRINTF_FORMAT(fmt_index, first_arg) \
  __attribute__((format(printf, fmt_index, first_arg)))
#else
#define IPAMACS_PRINTF_FORMAT(fmt_index, first_arg)
#endif

inline std::string format(const char* fmt, ...) IPAMACS_PRINTF_FORMAT(1, 2);
#undef IPAMACS_PRINTF_FORMAT

inline std::string format(const char* fmt, ...) {
  char small[128];
  va_list args;
  va_start(args, fmt);
  va_list again;
  va_copy(again, args);
  const int n = std::vsnprintf(small, sizeof small, fmt, args);
  va_end(args);
  std::string out;
  if (n < 0) {
    out = "";  // an encoding error: nothing printable
  } else if (static_cast<std::size_t>(n) < sizeof small) {
    out.assign(small, static_cast<std::size_t>(n));
  } else {
    out.resize(static_cast<std::size_t>(n) + 1);
    std::vsnprintf(out.data(), out.size(), fmt, again);
    out.resize(static_cast<std::size_t>(n));
  }
  va_end(again);
  return out;
}

inline std::string format_finite(const char* fmt, double v, const char* non_finite = "n/a") {
  return std::isfinite(v) ? format(fmt, v) : std::string(non_finite);
}

inline std::string round_trip(double v) {
  char buf[40];
  const int integer_digits =
      v != 0.0 && std::isfinite(v) ? static_cast<int>(std::floor(std::log10(std::fabs(v)))) + 1 : 1;
  for (int digits = std::clamp(integer_digits, 1, 17); digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

}  // namespace ipamacs::core
