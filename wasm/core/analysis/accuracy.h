// Simulated accuracy: what error to expect of THIS trial's result, by re-running the same
// method on virtual trials that copy the trial (issue 10, item 3).
//
// The bootstrap (estimate.cpp) measures precision: how much the estimate moves when the same
// frames are resampled. It cannot see error that every frame shares, such as slow skin
// artefact. This module builds K virtual trials with a known answer, in the spirit of the
// paper's virtual joint (Ehrig et al. 2007, §2.3) but shaped after the real trial:
//   - truth: the estimated axis (point p_ref nearest the joint, direction a_ref) or centre c_ref
//     of the real trial, in the reference segment's local frame;
//   - motion: the real reference poses (R_i, t_i) and ALL of the real relative rotations Q_i, with
//     the relative translation set so that the truth point is fixed in both segments,
//     q_i = p_ref - Q_i p_mov, p_mov = mean_i Q_i^T (p_ref - q_i^real);
//   - clusters: the two segments' reference shapes (SegmentPoses::shapeLocal), hence their real
//     distances from the joint;
//   - noise measured in the trial:
//       independent, per marker: each marker's SD along each local axis from its cluster fit
//         residuals, sigma^2 = mean r^2 * N / (N - 2) (the fit takes 6 of the 3N degrees of
//         freedom), then scaled so that a pilot virtual trial's fit residuals have the real RMS;
//       collective, per cluster (one offset per cluster and frame, shared by its markers): the
//         variance of the joint residual e_i = p_ref - Q_i p_mov - q_i (block_bootstrap.h) beyond
//         what the independent noise alone gives it (measured on pilot virtual trials with that
//         noise only), split equally between the two clusters (the joint residual sees only the
//         sum of the two offsets);
//       temporal correlation of each: an AR(1) whose long-run variance ratio (1 + phi)/(1 - phi)
//         matches the one measured (Politis-White flat-top estimate, block_bootstrap.h) in the
//         residual series: per marker coordinate for the independent noise, the joint residual's
//         excess over the pilots' for the collective noise;
//   - each virtual trial runs the full pipeline (markers -> poses -> the same method, same
//     options), its estimate is mapped into the real reference frame through the fit of its
//     reference shape onto the real one, and scored: Eq. 3 with planes +-10 mm about the joint
//     (the truth point) and the direction angle for axes; the distance for centres.
// Reported: median and 95th percentile over the trials that succeeded.
// Limitations: artefact that follows the joint angle exactly (a function of the angle) is part
// of the motion the data show, so it is neither measured nor simulated; the collective noise is
// a translation of the whole cluster (no cluster rotation or deformation beyond the per-marker
// noise) with one AR(1) correlation per kind; the real rotations, which carry the real noise
// already, are kept as the truth, so the rotation noise is counted about twice.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "estimators/estimators.h"
#include "pose/pose.h"
#include "trial/trial.h"

namespace jointfit {

/// The noise-free motion of a virtual two-segment joint, frame by frame.
struct VirtualJoint {
  std::vector<Eigen::Matrix3d> R;      ///< reference segment pose (local -> lab)
  std::vector<Eigen::Vector3d> t;
  std::vector<Eigen::Matrix3d> Q;      ///< moving segment in reference coordinates
  std::vector<Eigen::Vector3d> q;
  Eigen::Matrix3Xd shapeRef, shapeMov; ///< markers in each segment's local frame (mm)
  int frames() const { return static_cast<int>(R.size()); }
};

/// Marker noise of a virtual trial: index 0 reference, 1 moving. SDs per coordinate (mm); phi
/// the AR(1) coefficient per frame (0: white).
struct MarkerNoise {
  double independentSdMm[2] = {0, 0}, independentPhi[2] = {0, 0};
  /// When not empty: each marker's own independent SD along its segment's local axes (one entry
  /// per marker of that segment), instead of independentSdMm.
  std::vector<Eigen::Vector3d> markerSdMm[2];
  double collectiveSdMm[2] = {0, 0}, collectivePhi[2] = {0, 0};
};

/// The markers of one virtual trial: reference markers first ("R1".."Rn"), then moving ("M1"..),
/// every marker visible; seeded (util/rng.h), the same on every platform.
Trial virtualTrial(const VirtualJoint& joint, const MarkerNoise& noise, std::uint64_t seed);

/// The simulated accuracy of `r` (a successful result of `method` on `data`, built from `trial`
/// with the poses `reference`, `moving`): o.accuracy trials seeded by o.accuracySeed.
AccuracySummary simulatedAccuracy(const Trial& trial, const SegmentPoses& reference, const SegmentPoses& moving,
                                  const JointData& data, Method method, const Result& r, const EstimateOptions& o,
                                  const PoseOptions& pose = {});

}  // namespace jointfit
