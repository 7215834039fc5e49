// The Trial: what every reader produces and every estimator consumes.
#pragma once
#include <Eigen/Core>
#include <cmath>
#include <string>
#include <vector>

namespace jointfit {

/// Marker trajectories of one capture: F frames x M markers x 3 coordinates in millimetres,
/// stored frame-major (`xyz[(f * M + m) * 3 + k]`). A missing sample is NaN in all three
/// coordinates; a sample with any non-finite coordinate counts as missing.
struct Trial {
  int frames = 0;
  int markers = 0;
  std::vector<double> xyz;
  std::vector<std::string> labels;  ///< one per marker, unique within the trial
  double rateHz = 0.0;              ///< 0 when the file gives none
  int firstFrame = 1;               ///< the file's own number of frame 0

  Eigen::Vector3d at(int f, int m) const {
    const double* p = &xyz[(static_cast<std::size_t>(f) * markers + m) * 3];
    return {p[0], p[1], p[2]};
  }
  /// Every coordinate finite; without branches (the pose loop tests every marker of every frame).
  bool visible(int f, int m) const {
    const double* p = &xyz[(static_cast<std::size_t>(f) * markers + m) * 3];
    return std::isfinite(p[0]) & std::isfinite(p[1]) & std::isfinite(p[2]);
  }
  /// Index of the marker with this label, or -1.
  int find(const std::string& label) const {
    for (int m = 0; m < markers; ++m)
      if (labels[m] == label) return m;
    return -1;
  }
};

}  // namespace jointfit
