// Exact order statistics of long per-frame arrays in about one pass over them.
//
// The rigidity threshold of a segment's poses (the median of the frames' largest residuals,
// then the median of their distances from it) and the noise of its orientation (the median of
// the frames' residual variances) are medians over every frame of the trial: three selections
// per segment, 100 000 values each on a long trial. std::nth_element partitions the whole array
// several times. Here, as in Floyd & Rivest's SELECT (1975): an evenly spaced sample of the values
// is sorted, two of its values bracket the wanted rank with a wide margin, one pass counts the
// values below the bracket and copies those inside it, and only those (about 1 in 8) are
// selected. The answer is the same value std::nth_element gives, always: when the bracket misses
// the rank (possible only for values whose order defeats the sample), the whole array is selected.
// The medians over these arrays: util/statistics.h (upperMedian).
#pragma once
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace jointfit {

/// The k-th smallest (0-based, k < n) of v[0..n), as std::nth_element places it; v itself is not
/// changed. The values must be ordered (no NaN). `scratch` is reused storage.
inline double kthSmallest(const double* v, std::size_t n, std::size_t k, std::vector<double>& scratch) {
  constexpr std::size_t kDirect = 4096;  // below this, std::nth_element on a copy
  constexpr std::size_t kSample = 1024;
  constexpr std::size_t kMargin = 64;    // sample ranks each side: 4 SD of a sample quantile's rank
  auto whole = [&] {
    scratch.assign(v, v + n);
    std::nth_element(scratch.begin(), scratch.begin() + static_cast<std::ptrdiff_t>(k), scratch.end());
    return scratch[k];
  };
  if (n <= kDirect) return whole();
  // (64-bit index arithmetic: size_t is 32 bits in WebAssembly, and 1024 x n overflows it.)
  const std::uint64_t last = static_cast<std::uint64_t>(n) - 1;
  if (scratch.size() < n) scratch.resize(n);  // (the sample first, then the values inside the bracket)
  double* const buf = scratch.data();
  for (std::size_t i = 0; i < kSample; ++i) buf[i] = v[static_cast<std::size_t>(i * last / (kSample - 1))];
  std::sort(buf, buf + kSample);
  const std::size_t ks = static_cast<std::size_t>(static_cast<std::uint64_t>(k) * (kSample - 1) / last);
  const double lo = buf[ks > kMargin ? ks - kMargin : 0];
  const double hi = buf[std::min(kSample - 1, ks + kMargin)];
  // One pass, without branches: every value is written, and the write position advances only
  // for the values inside [lo, hi].
  std::size_t below = 0, m = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double x = v[i];
    below += x < lo;
    buf[m] = x;
    m += (x >= lo) & (x <= hi);
  }
  if (k < below || k >= below + m) return whole();
  double* const at = buf + (k - below);
  std::nth_element(buf, at, buf + m);
  return *at;
}

}  // namespace jointfit
