// Internal helpers shared by the readers and writers (not part of the public API).
#pragma once
#include <cmath>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <new>
#include <limits>
#include <string>
#include <string_view>
#include <unordered_set>
#include <vector>
#if defined(__linux__) && !defined(__EMSCRIPTEN__)
#include <sys/mman.h>
#endif

#include "readers/recording.h"
#include "util/format.h"

namespace jointfit {
namespace readers_detail {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

using jointfit::format;  // printf into a std::string (util/format.h)

inline ReadOutcome fail(const char* code, std::string message, std::size_t offset) {
  ReadOutcome out;
  out.ok = false;
  out.error.code = code;
  out.error.message = std::move(message);
  out.error.offset = offset;
  return out;
}

/// A reader's entry point: runs read() and turns what it throws into an error, never an escape:
/// "out-of-memory" for std::bad_alloc, "unexpected-error" (a reader bug) for anything else.
/// `what` names the input in the message ("the C3D file", "the text file", "the file").
template <class Read>
ReadOutcome guardedRead(const char* what, Read&& read) {
  try {
    return read();
  } catch (const std::bad_alloc&) {
    return fail("out-of-memory", std::string("out of memory while reading ") + what, 0);
  } catch (const std::exception& e) {
    return fail("unexpected-error", std::string("unexpected error while reading ") + what + ": " + e.what(), 0);
  } catch (...) {
    return fail("unexpected-error", std::string("unexpected error while reading ") + what, 0);
  }
}

inline bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\0'; }

inline std::string_view trim(std::string_view s) {
  std::size_t b = 0, e = s.size();
  while (b < e && isSpace(s[b])) ++b;
  while (e > b && isSpace(s[e - 1])) --e;
  return s.substr(b, e - b);
}

inline char lower(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }

inline bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (lower(a[i]) != lower(b[i])) return false;
  return true;
}

inline bool istartsWith(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() && iequals(s.substr(0, prefix.size()), prefix);
}

/// Printable text for a label or message: trimmed, control bytes and bytes that are not valid
/// UTF-8 replaced by '?', at most maxLen bytes.
inline std::string cleanText(std::string_view raw, std::size_t maxLen = 256) {  // = kMaxLabel
  std::string_view s = trim(raw);
  std::string out;
  out.reserve(s.size() < maxLen ? s.size() : maxLen);
  std::size_t i = 0;
  while (i < s.size() && out.size() < maxLen) {
    unsigned char c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      out.push_back((c < 0x20 || c == 0x7f) ? '?' : static_cast<char>(c));
      ++i;
      continue;
    }
    int len = (c >= 0xc2 && c <= 0xdf) ? 2 : (c >= 0xe0 && c <= 0xef) ? 3 : (c >= 0xf0 && c <= 0xf4) ? 4 : 0;
    bool good = len > 0 && i + static_cast<std::size_t>(len) <= s.size();
    for (int k = 1; good && k < len; ++k) {
      unsigned char cc = static_cast<unsigned char>(s[i + static_cast<std::size_t>(k)]);
      if ((cc & 0xc0) != 0x80) good = false;
    }
    if (good && len == 3) {  // no overlongs, no surrogates
      unsigned char c1 = static_cast<unsigned char>(s[i + 1]);
      if ((c == 0xe0 && c1 < 0xa0) || (c == 0xed && c1 >= 0xa0)) good = false;
    }
    if (good && len == 4) {
      unsigned char c1 = static_cast<unsigned char>(s[i + 1]);
      if ((c == 0xf0 && c1 < 0x90) || (c == 0xf4 && c1 >= 0x90)) good = false;
    }
    if (good && out.size() + static_cast<std::size_t>(len) <= maxLen) {
      out.append(s.data() + i, static_cast<std::size_t>(len));
      i += static_cast<std::size_t>(len);
    } else {
      out.push_back('?');
      ++i;
    }
  }
  std::string_view t = trim(out);
  return std::string(t);
}

/// Sizes v to n elements that the caller then overwrites all of: the trial's final storage. On
/// Linux a large buffer is advised onto transparent huge pages first, so that the first touch of
/// fresh memory costs one page fault per 2 MB instead of one per 4 kB (most of a cold read's
/// time otherwise: a 200 MB C3D decodes to ~300 MB of coordinates).
template <class T>
void allocateForOverwrite(std::vector<T>& v, std::size_t n) {
  v.clear();
  v.reserve(n);
#if defined(__linux__) && !defined(__EMSCRIPTEN__) && defined(MADV_HUGEPAGE)
  constexpr std::size_t kHugeAdviceBytes = std::size_t(8) << 20;
  const std::size_t bytes = n * sizeof(T);
  if (bytes >= kHugeAdviceBytes) {
    const std::uintptr_t b = reinterpret_cast<std::uintptr_t>(v.data());
    const std::uintptr_t a = (b + 4095) & ~std::uintptr_t(4095), e = (b + bytes) & ~std::uintptr_t(4095);
    if (e > a) madvise(reinterpret_cast<void*>(a), e - a, MADV_HUGEPAGE);  // advice only: errors ignored
  }
#endif
  v.resize(n);
}

/// Short quoted excerpt of a cell for error messages.
inline std::string excerpt(std::string_view s) {
  std::string t = cleanText(s.substr(0, s.size() < 40 ? s.size() : 40), 40);
  return "'" + t + (s.size() > 40 ? "...'" : "'");
}

/// The longest prefix of s of at most n bytes that does not cut a UTF-8 sequence.
inline std::string utf8Prefix(const std::string& s, std::size_t n) {
  if (s.size() <= n) return s;
  while (n > 0 && (static_cast<unsigned char>(s[n]) & 0xc0) == 0x80) --n;
  return s.substr(0, n);
}

constexpr std::size_t kMaxLabel = 256;  // bytes; cleanText's default limit

/// Blank labels -> "M001".. (1-based position), duplicates -> "_2", "_3".., never colliding with
/// another label and never longer than kMaxLabel (the base is shortened to fit the suffix, so a
/// label read back through cleanText is unchanged). Appends one note listing the renames.
inline void finalizeLabels(std::vector<std::string>& labels, std::vector<std::string>& notes,
                           const std::string& where) {
  int blanks = 0;
  for (std::size_t i = 0; i < labels.size(); ++i)
    if (labels[i].empty()) {
      labels[i] = format("M%03zu", i + 1);
      ++blanks;
    }
  if (blanks > 0)
    notes.push_back(format("%d %s label(s) were blank; named M### after their position", blanks,
                           where.c_str()));
  std::unordered_set<std::string> originals(labels.begin(), labels.end());
  if (originals.size() == labels.size()) return;
  std::unordered_set<std::string> seen;
  std::string renamed;
  int count = 0;
  for (auto& label : labels) {
    if (seen.insert(label).second) continue;
    for (int k = 2;; ++k) {
      std::string suffix = "_" + std::to_string(k);
      std::string candidate = utf8Prefix(label, kMaxLabel - suffix.size()) + suffix;
      if (!seen.count(candidate) && !originals.count(candidate)) {
        if (count < 12) renamed += (count ? ", " : "") + label + " -> " + candidate;
        ++count;
        label = candidate;
        seen.insert(candidate);
        break;
      }
    }
  }
  notes.push_back(format("%d duplicate %s label(s) kept with a suffix: %s%s", count, where.c_str(),
                         renamed.c_str(), count > 12 ? ", ..." : ""));
}

/// Distinct "Subject:" prefixes, in order of first appearance.
inline void collectSubjects(const std::vector<std::string>& labels, std::vector<std::string>& subjects) {
  for (const auto& label : labels) {
    std::size_t colon = label.find(':');
    if (colon == std::string::npos || colon == 0 || colon + 1 >= label.size()) continue;
    std::string subject = label.substr(0, colon);
    bool known = false;
    for (const auto& s : subjects) known = known || s == subject;
    if (!known) subjects.push_back(subject);
  }
}

/// A count or size stated by a file header, as a size_t: <= 0 or NaN -> 0, clamped to 2e9 so
/// that the double -> integer conversion is always defined (also with a 32-bit size_t).
inline std::size_t clampCount(double v) {
  if (!(v > 0)) return 0;
  return static_cast<std::size_t>(v < 2e9 ? v : 2e9);
}

/// Frame numbers the readers accept (|n| <= 1e9); others are ignored with a note.
constexpr double kMaxFrameNumber = 1e9;

/// Event frame number convention (c3d.org): time 0 s is file frame 1.
inline int eventFrame(double timeS, double rateHz) {
  if (!(rateHz > 0) || !std::isfinite(timeS)) return 0;
  double f = std::round(timeS * rateHz) + 1.0;
  if (f > 2e9) return 2000000000;
  if (f < -2e9) return -2000000000;
  return static_cast<int>(f);
}

/// Millimetres per unit for a unit string, 0 when not recognised.
inline double unitFactor(std::string_view unit) {
  std::string_view u = trim(unit);
  if (iequals(u, "mm") || iequals(u, "millimeters") || iequals(u, "millimetres") || iequals(u, "millimeter")) return 1.0;
  if (iequals(u, "m") || iequals(u, "meters") || iequals(u, "metres") || iequals(u, "meter")) return 1000.0;
  if (iequals(u, "cm") || iequals(u, "centimeters") || iequals(u, "centimetres") || iequals(u, "centimeter")) return 10.0;
  if (iequals(u, "dm")) return 100.0;
  return 0.0;
}

// ---- number parsing ------------------------------------------------------------------------

enum class NumberKind { Value, Empty, Missing, Bad };

/// Parses a decimal number occupying exactly [b, e) after trimming blanks. Empty cell -> Empty,
/// "NaN"/"nan"/"inf"/"NA"/"null"/"-" and non-finite results -> Missing. Exact for up to 19
/// significant digits with small exponents (Clinger's fast path), strtod otherwise.
inline NumberKind parseNumber(const char* b, const char* e, double& out) {
  while (b < e && (*b == ' ' || *b == '\t' || *b == '\r' || *b == '"')) ++b;
  while (e > b && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r' || e[-1] == '"')) --e;
  if (b == e) return NumberKind::Empty;
  const char* p = b;
  bool neg = false;
  if (*p == '-' || *p == '+') {
    neg = *p == '-';
    ++p;
  }
  std::uint64_t mant = 0;
  int digits = 0, exp10 = 0;
  bool any = false, dropped = false;
  while (p < e && *p >= '0' && *p <= '9') {
    any = true;
    if (digits < 19) {
      mant = mant * 10 + static_cast<std::uint64_t>(*p - '0');
      if (mant) ++digits;
    } else {
      ++exp10;
      dropped = dropped || *p != '0';
    }
    ++p;
  }
  if (p < e && *p == '.') {
    ++p;
    while (p < e && *p >= '0' && *p <= '9') {
      any = true;
      if (digits < 19) {
        mant = mant * 10 + static_cast<std::uint64_t>(*p - '0');
        if (mant) ++digits;
        --exp10;
      } else {
        dropped = dropped || *p != '0';
      }
      ++p;
    }
  }
  if (!any) {
    std::string_view s(b, static_cast<std::size_t>(e - b));
    if (s.size() > 0 && (s[0] == '-' || s[0] == '+')) s.remove_prefix(1);
    if (iequals(s, "nan") || iequals(s, "inf") || iequals(s, "infinity") || iequals(s, "na") ||
        iequals(s, "n/a") || iequals(s, "null") || iequals(s, "nan(ind)") || s.empty() ||
        iequals(s, "#n/a"))
      return NumberKind::Missing;
    return NumberKind::Bad;
  }
  if (p < e && (*p == 'e' || *p == 'E')) {
    ++p;
    bool eneg = false;
    if (p < e && (*p == '-' || *p == '+')) {
      eneg = *p == '-';
      ++p;
    }
    if (p == e || *p < '0' || *p > '9') return NumberKind::Bad;
    int ev = 0;
    while (p < e && *p >= '0' && *p <= '9') {
      if (ev < 100000) ev = ev * 10 + (*p - '0');
      ++p;
    }
    exp10 += eneg ? -ev : ev;
  }
  if (p != e) return NumberKind::Bad;
  static const double kPow10[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                  1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                  1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  double v;
  if (!dropped && mant < (std::uint64_t(1) << 53) && exp10 >= -22 && exp10 <= 22) {
    v = static_cast<double>(mant);
    v = exp10 < 0 ? v / kPow10[-exp10] : v * kPow10[exp10];
  } else {
    char buf[64];
    std::size_t n = static_cast<std::size_t>(e - b);
    if (n < sizeof buf) {
      std::memcpy(buf, b, n);
      buf[n] = '\0';
      v = std::strtod(buf, nullptr);
    } else {  // long but well-formed (e.g. "%.4f" of 1e300): the grammar was checked above
      v = std::strtod(std::string(b, n).c_str(), nullptr);
    }
    out = v;
    return std::isfinite(v) ? NumberKind::Value : NumberKind::Missing;
  }
  out = neg ? -v : v;
  return std::isfinite(out) ? NumberKind::Value : NumberKind::Missing;
}

}  // namespace readers_detail
}  // namespace jointfit
