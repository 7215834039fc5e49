// Descriptive statistics shared by the core, each rule written once: the interpolated quantile
// (Hyndman & Fan 1996, definition 7: the one R and numpy use by default), so that every p95 and
// quartile the user sees is the same rule; the upper median (the value of rank n / 2, exact, by
// util/selection.h's kthSmallest), the median of the poses' rigidity, the orientation noise, the
// segment suggestion and the plausibility checks; the mean and sample standard deviation.
//
// Two medians, two rules: interpolatedQuantile(v, 0.5) is the mean of the two middle values for
// an even n (as v[lo] + (v[hi] - v[lo]) / 2), upperMedian the upper of them. (The Schwartz
// averages of estimators/helical.cpp take (lower + upper) / 2, within their own rank selection.)
#pragma once
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "util/selection.h"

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

/// The median as the poses, the hinge-or-ball reading, the segment suggestion's noise and the
/// plausibility checks define it: the value of rank n / 2 (the upper of the two middle values for
/// even n); 0 for no values. `scratch` is reused storage (kthSmallest's).
inline double upperMedian(const std::vector<double>& v, std::vector<double>& scratch) {
  return v.empty() ? 0.0 : kthSmallest(v.data(), v.size(), v.size() / 2, scratch);
}
/// The same, with its own scratch.
inline double upperMedian(const std::vector<double>& v) {
  std::vector<double> scratch;
  return upperMedian(v, scratch);
}

/// The mean of v and its sample standard deviation (divisor n - 1; 0 for fewer than two values),
/// both 0 for an empty v: the sum in order, divided by n, then the squared deviations' sum.
inline void meanAndSampleSd(const std::vector<double>& v, double& mean, double& sd) {
  mean = sd = 0;
  if (v.empty()) return;
  for (double x : v) mean += x;
  mean /= static_cast<double>(v.size());
  for (double x : v) sd += (x - mean) * (x - mean);
  sd = v.size() > 1 ? std::sqrt(sd / static_cast<double>(v.size() - 1)) : 0.0;
}

}  // namespace jointfit
