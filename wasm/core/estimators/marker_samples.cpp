#include "estimators/marker_samples.h"

#include <cmath>
#include <string>

#include "estimators/geometry.h"

namespace jointfit {

bool gatherSamples(const JointData& data, const std::vector<int>& sel, Method m, const char* what,
                   MarkerSamples& s, Result& fail) {
  if (static_cast<int>(sel.size()) < kMinFitFrames) {
    fail = failed(m, Status::TooFewFrames, std::string(what) + " needs at least " + std::to_string(kMinFitFrames) +
                                               " frames, got " + std::to_string(sel.size()));
    return false;
  }
  if (data.movingInRef.size() != data.frames.size()) {
    fail = failed(m, Status::InvalidInput, "movingInRef has a different number of frames than the poses");
    return false;
  }
  Eigen::Index K = -1;
  for (int i : sel) {
    if (i < 0 || i >= data.size()) {
      fail = failed(m, Status::InvalidInput, "frame index " + std::to_string(i) + " out of range");
      return false;
    }
    if (K < 0) K = data.movingInRef[i].cols();
    if (data.movingInRef[i].cols() != K) {
      fail = failed(m, Status::InvalidInput, "movingInRef has a different marker count in some frames");
      return false;
    }
  }
  s.p.clear();
  s.p.reserve(static_cast<std::size_t>(K) * sel.size());
  s.begin.assign(1, 0);
  for (Eigen::Index k = 0; k < K; ++k) {
    const std::size_t start = s.p.size();
    for (int i : sel) {
      const Eigen::Vector3d x = data.movingInRef[i].col(k);
      if (x.allFinite()) s.p.push_back(x);
    }
    if (static_cast<int>(s.p.size() - start) < kMinSamplesPerMarker)
      s.p.resize(start);  // too few samples to say anything about this marker's circle
    else
      s.begin.push_back(static_cast<int>(s.p.size()));
  }
  if (s.markers() == 0) {
    fail = failed(m, Status::TooFewMarkers, "no marker of the moving segment is visible in at least " +
                                                std::to_string(kMinSamplesPerMarker) + " selected frames");
    return false;
  }
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& x : s.p) sum += x;
  s.origin = sum / static_cast<double>(s.count());
  for (auto& x : s.p) x -= s.origin;
  return true;
}

MarkerScatter markerScatter(const MarkerSamples& s) {
  MarkerScatter out;
  for (int k = 0; k < s.markers(); ++k) {
    const int b0 = s.begin[k], b1 = s.begin[k + 1];
    const double n = b1 - b0;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int i = b0; i < b1; ++i) mean += s.p[i];
    mean /= n;
    Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
    Eigen::Vector3d B = Eigen::Vector3d::Zero();
    for (int i = b0; i < b1; ++i) {
      const Eigen::Vector3d y = s.p[i] - mean;
      C.noalias() += y * y.transpose();  // Eq. (F1) / (S1)
      B += y * y.squaredNorm();
    }
    B += 2.0 * C * mean;  // Eq. (F2) / (S2) without cancellation
    out.C += C / n;       // Eq. (F3) / (S3), without the factor 2 of A
    out.B += B / n;
    out.w += (n - 1) / n;
    out.wm += (n - 1) / n * mean;
  }
  return out;
}

double rmsRadius(const MarkerSamples& s) {
  double scale = 0;
  for (const auto& x : s.p) scale += x.squaredNorm();
  return std::sqrt(scale / s.count());
}

}  // namespace jointfit
