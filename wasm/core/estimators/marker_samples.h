// The moving markers' samples in reference coordinates, gathered once per fit: shared by the
// axis fits (fitting.cpp) and the sphere fits (sphere_fits.cpp).
#pragma once
#include <Eigen/Core>
#include <vector>

#include "estimators/joint_data.h"
#include "estimators/result.h"

namespace jointfit {

constexpr int kMinFitFrames = 3;          ///< fewer selected frames: TooFewFrames
constexpr int kMinSamplesPerMarker = 3;   ///< a marker needs this many visible samples to count

/// The moving markers' visible samples over the selected frames, in reference coordinates
/// minus `origin` (their centroid, for conditioning), stored marker by marker in one array.
struct MarkerSamples {
  std::vector<Eigen::Vector3d> p;
  std::vector<int> begin;  ///< marker k owns p[begin[k] .. begin[k+1])
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  int markers() const { return static_cast<int>(begin.size()) - 1; }
  int count() const { return static_cast<int>(p.size()); }
};

/// Collects the samples; on degenerate input returns false and sets `fail` (`what` names the
/// fit in the message, e.g. "a fit", "a sphere fit").
bool gatherSamples(const JointData& data, const std::vector<int>& sel, Method m, const char* what,
                   MarkerSamples& s, Result& fail);

/// The per-marker scatter sums both algebraic systems are built from (fitting.cpp Eq. F1-F3,
/// sphere_fits.cpp Eq. S1-S3). With m_k the mean of marker k's n_k samples p_ik:
///   C_k = sum_i (p_ik - m_k)(p_ik - m_k)^T,   B_k = sum_i (p_ik - m_k) |p_ik|^2,
/// B_k computed without cancellation as sum_i y |y|^2 + 2 C_k m_k (y = p - m_k,
/// |p|^2 = |y|^2 + 2 y.m + |m|^2 and sum_i y = 0).
struct MarkerScatter {
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();   ///< sum_k C_k / n_k
  Eigen::Vector3d B = Eigen::Vector3d::Zero();   ///< sum_k B_k / n_k
  double w = 0;                                  ///< sum_k (n_k - 1) / n_k (the sphere fit's bias terms)
  Eigen::Vector3d wm = Eigen::Vector3d::Zero();  ///< sum_k (n_k - 1) / n_k m_k
};
MarkerScatter markerScatter(const MarkerSamples& s);

/// RMS distance of the samples from their centroid (mm): the iterative fits' length scale.
double rmsRadius(const MarkerSamples& s);

}  // namespace jointfit
