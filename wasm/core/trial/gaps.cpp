#include "trial/gaps.h"

#include <cmath>
#include <cstddef>

namespace jointfit {

std::vector<int> gapSummary(const Trial& trial) {
  const std::size_t markers = trial.markers > 0 ? static_cast<std::size_t>(trial.markers) : 0;
  const std::size_t frames = trial.frames > 0 ? static_cast<std::size_t>(trial.frames) : 0;
  std::vector<int> missing(markers, 0);
  const double* p = trial.xyz.data();
  for (std::size_t f = 0; f < frames; ++f)
    for (std::size_t m = 0; m < markers; ++m, p += 3)
      missing[m] += !(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]));
  return missing;
}

}  // namespace jointfit
