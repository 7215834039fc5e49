// Text from numbers for the core's messages, notes, tables and figures: one printf formatter
// (format, any length; formatNumber, one number by one conversion), and the segment suggestion's fixed-decimal rounding, a different rule
// (roundedDecimals: half away from zero on the decimal scaled value, where printf rounds the
// binary value exactly).
#pragma once
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace jointfit {

/// printf into a std::string, of any length (C99 vsnprintf: into a 512-byte buffer, and when the
/// text is longer a second call into a string of the length the first returned). Messages, notes
/// and tables only; never on a hot path.
inline std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
inline std::string format(const char* fmt, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, fmt);
  int n = std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  if (n < 0) return std::string();
  if (static_cast<std::size_t>(n) < sizeof buf) return std::string(buf, static_cast<std::size_t>(n));
  std::string s(static_cast<std::size_t>(n) + 1, '\0');
  va_start(ap, fmt);
  std::vsnprintf(&s[0], s.size(), fmt, ap);
  va_end(ap);
  s.resize(static_cast<std::size_t>(n));
  return s;
}

/// One number x by one printf conversion f ("%.2f", "%.3g", ...): the messages' numbers.
inline std::string formatNumber(const char* f, double x) { return format(f, x); }

/// v with `decimals` (>= 0) digits after the point, rounded half away from zero as
/// std::llround(v 10^decimals) rounds; "n/a" for a value that is not finite. The segment
/// suggestion's words (analysis/segments.cpp).
inline std::string roundedDecimals(double v, int decimals = 1) {
  if (!std::isfinite(v)) return "n/a";
  const double scale = std::pow(10.0, decimals);
  const long long r = std::llround(v * scale);
  std::string s = std::to_string(std::llabs(r) / static_cast<long long>(scale));
  if (decimals > 0) {
    std::string frac = std::to_string(std::llabs(r) % static_cast<long long>(scale));
    while (static_cast<int>(frac.size()) < decimals) frac = "0" + frac;
    s += "." + frac;
  }
  return (r < 0 ? "-" : "") + s;
}

}  // namespace jointfit
