// Descriptive statistics shared by the core: the interpolated quantile (Hyndman & Fan 1996,
// definition 7: the one R and numpy use by default), so that every p95 and quartile the user
// sees is the same rule.
#pragma once
#include <algorithm>
#include <cstddef>
#include <vector>

namespace jointfit {

/// The p-quantile (0 <= p <= 1) of v by linear interpolation between order statistics:
/// position p (n - 1) in the sorted values. 0 for an empty v. Takes v by value (it sorts).
inline double interpolatedQuantile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = p * static_cast<double>(v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(pos), hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

}  // namespace jointfit
