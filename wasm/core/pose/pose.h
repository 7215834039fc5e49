// Per-frame rigid poses of a marker cluster (docs/methods.md §1).
//
// A segment is a set of >= 3 markers assumed rigid. Its reference shape is the mean shape of
// the cluster over the frames where every marker is visible (generalised Procrustes: align
// every frame to the current mean, re-average, `shapePasses` times; frames that the previous
// pass found non-rigid are left out of the mean). The local frame has its origin at the
// centroid of the reference shape and its axes equal to the lab axes at the first frame where
// every marker is visible. Each frame's pose (R, t) maps local to lab, x_lab = R x_local + t,
// and is the least-squares fit (Söderkvist & Wedin 1993) of the reference shape to the markers
// visible in that frame.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "trial/trial.h"
#include "util/series.h"
#include "util/status.h"

namespace jointfit {

/// Why a frame has no usable pose.
enum class FrameIssue : std::uint8_t {
  None = 0,
  TooFewMarkers,  ///< fewer than 3 markers visible
  Collinear,      ///< visible markers (nearly) collinear
  NonRigid,       ///< the cluster is not rigid in this frame (label swap, marker jump)
  Excluded,       ///< outside the requested frame range
};
const char* frameIssueCode(FrameIssue issue);

struct PoseOptions {
  int shapePasses = 3;
  /// Frames used to build the reference shape are spread evenly over the trial, at most this many.
  int maxShapeFrames = 500;
  /// A visible subset is collinear when the second singular value of its centred coordinates,
  /// divided by sqrt(n), is below this (mm).
  double collinearToleranceMm = 2.0;
  /// Near-collinearity relative to the noise: the rotation about the markers' principal line
  /// is determined per frame to about noise / sqrt(lambda2 + lambda3) rad (lambda: eigenvalues
  /// of the reference shape's scatter; first-order error of the least-squares pose). Above
  /// this the segment is Collinear (hopeless); above warnLineRotationSdDeg analyse() warns.
  /// Both only when the cluster is elongated: that rotation is >= minLineRotationRatio times
  /// worse than the best-determined one (sqrt((lambda1 + lambda2) / (lambda2 + lambda3))), so
  /// that a compact cluster with large noise is not called collinear.
  double maxLineRotationSdDeg = 20.0;
  double warnLineRotationSdDeg = 2.0;
  double minLineRotationRatio = 3.0;
  /// A frame is non-rigid when a marker's fit residual exceeds
  /// max(rigidityFloorMm, median + rigidityMadFactor * 1.4826 * MAD) of the per-frame maxima.
  double rigidityFloorMm = 8.0;
  double rigidityMadFactor = 8.0;
  /// Keep non-rigid frames (flagged but still given a pose) instead of leaving them out.
  bool keepNonRigid = false;
  /// Use the closed-form quaternion fit (QCP); false forces Eigen::umeyama for every frame.
  bool fastRotation = true;
};

struct SegmentPoses {
  Status status = Status::Ok;
  std::string message;
  std::vector<int> markers;        ///< marker indices into the trial
  Eigen::Matrix3Xd shapeLocal;     ///< reference shape, one column per marker (mm, local frame)
  int shapeFrames = 0;             ///< frames that built the reference shape
  double rigidityThresholdMm = 0;  ///< the threshold in force (see PoseOptions)
  double noiseMm = 0;              ///< per-coordinate noise SD from the fit residuals, sqrt(sum r^2 / sum (3n - 6))
  double offLineMm = 0;            ///< RMS distance of the reference shape's markers from their principal line
  double lineRotationSdDeg = 0;    ///< per-frame SD of the rotation about that line, noise / sqrt(lambda2 + lambda3)
  double lineRotationRatio = 1;    ///< sqrt((lambda1 + lambda2) / (lambda2 + lambda3)): how much worse than the best axis

  // Per trial frame (size = trial.frames). Frames without a pose have issue != None and an
  // identity pose; their residuals are NaN.
  Series<Eigen::Matrix3d> R;  ///< (the joint data views these: util/series.h)
  Series<Eigen::Vector3d> t;
  /// R as a unit quaternion: QCP's own where it fitted the frame (R is formed from it), else
  /// converted from R. The joint data's relative rotations come from these (joint_data.h).
  Series<Eigen::Quaterniond> q;
  std::vector<FrameIssue> issue;
  std::vector<double> rmsResidualMm;   ///< RMS marker fit residual per frame
  std::vector<double> maxResidualMm;   ///< largest marker fit residual per frame
  std::vector<int> worstMarker;        ///< index into `markers` of that largest residual, or -1
  std::vector<std::uint8_t> visibleCount;
  /// 1 where the frame failed the rigidity test (whether or not it was kept).
  std::vector<std::uint8_t> nonRigid;

  int framesWithPose = 0;
  int framesTooFewMarkers = 0, framesCollinear = 0, framesNonRigid = 0, framesExcluded = 0;

  bool hasPose(int f) const { return issue[f] == FrameIssue::None; }
};

/// Estimates the poses of the cluster `markers` in frames [first, last] (0-based trial
/// indices, inclusive; other frames are marked Excluded). Status is TooFewMarkers (< 3
/// markers), Collinear (reference shape collinear), TooFewFrames (no frame with every marker
/// visible, or no frame with a pose), or InvalidInput (bad index, duplicates, bad range).
SegmentPoses estimatePoses(const Trial& trial, const std::vector<int>& markers, int first, int last,
                           const PoseOptions& options = {});
inline SegmentPoses estimatePoses(const Trial& trial, const std::vector<int>& markers,
                                  const PoseOptions& options = {}) {
  return estimatePoses(trial, markers, 0, trial.frames - 1, options);
}

}  // namespace jointfit
