// Simulated accuracy: what error to expect of THIS trial's result, by re-running the same
// method on virtual trials that copy the trial (issue 10, item 3).
//
// The bootstrap (estimate.cpp) measures precision: how much the estimate moves when the same
// frames are resampled. It cannot see error that every frame shares, such as slow skin
// artefact. This module builds K virtual trials with a known answer, in the spirit of the
// paper's virtual joint (Ehrig et al. 2007, §2.3) but shaped after the real trial:
//   - truth: the estimated axis (point p_ref nearest the joint, direction a_ref) or centre c_ref
//     of the real trial, in the reference segment's local frame;
//   - motion: the real reference poses (R_i, t_i) and the real relative rotations Q_i, with the
//     relative translation set so that the truth point is fixed in both segments,
//     q_i = p_ref - Q_i p_mov, p_mov = mean_i Q_i^T (p_ref - q_i^real). For an axis, each Q_i is
//     split into a twist theta_i about a_ref and a swing s_i (the off-axis rotation vector,
//     swing-twist decomposition Q_i = exp(s_i) Rot(a_ref, theta_i)); the part of the swing that
//     follows the flexion angle (a least-squares cubic in theta) stays in the motion, as the
//     joint's own coupled rotation; what is left, s_i - s(theta_i), is rotational artefact;
//   - clusters: the two segments' reference shapes (SegmentPoses::shapeLocal), hence their real
//     distances from the joint;
//   - noise measured in the trial:
//       independent, per marker: each marker's SD along each local axis from its cluster fit
//         residuals, sigma^2 = mean r^2 * N / (N - 2) (the fit takes 6 of the 3N degrees of
//         freedom), then scaled so that a pilot virtual trial's fit residuals have the real RMS;
//       collective, per cluster (one offset per cluster and frame, shared by its markers): the
//         power of the joint residual e_i = p_ref - Q_i p_mov - q_i (block_bootstrap.h) beyond
//         what the independent noise alone leaves in it (pilot virtual trials with that noise
//         only), split equally between the two clusters (the joint residual sees only the sum of
//         the two offsets), then rescaled bin by bin on calibration virtual trials so that their
//         residuals, like the real ones taken at their own estimate (which absorbs part of a slow
//         artefact), match the real residuals;
//       rotational (axes only): the off-axis rotation left after the cubic, beyond what the
//         pilots show, simulated as a relative rotation about the truth point perpendicular to
//         the axis (which leaves the joint residual unchanged);
//       temporal correlation: for the independent noise an AR(1) whose long-run variance ratio
//         (1 + phi)/(1 - phi) matches the one measured (Politis-White flat-top estimate,
//         block_bootstrap.h) in the per-marker fit residuals; for the collective translation and
//         rotation the whole measured spectrum: the periodogram of the real series (smoothed over
//         3 bins) minus the pilots' mean periodogram, clipped at 0, simulated by spectralSeries
//         (slow and periodic artefact keep their correlation at every lag, which an AR(1) fitted
//         at short lags misses);
//   - each virtual trial runs the full pipeline (markers -> poses -> the same method, same
//     options), its estimate is mapped into the real reference frame through the fit of its
//     reference shape onto the real one, and scored: Eq. 3 with planes +-10 mm about the joint
//     (the truth point) and the direction angle for axes; the distance for centres.
//   - the split of the collective translation between the two clusters is not observable (the
//     joint residual sees their sum): a few trials with all of it on the reference cluster and a
//     few with all of it on the moving one are run, and the split whose errors are the larger is
//     kept (the worse of the extreme splits, not equal halves);
//   - bias-corrected parametric bootstrap: the same few trials give the mean shift of the
//     simulated estimates from the truth (at low RoM SARA and SCoRE are biased by the noise
//     itself, and trials centred on an already biased estimate do not reproduce it); when it is
//     more than twice its standard error the virtual truth is moved back by it and the K trials
//     are simulated about the moved truth;
//   - markers named non-rigid (pose/marker_rigidity.h) that stay in their segment slide in the
//     virtual trials by their measured motion, following the joint angle;
//   - the artefact the data cannot show, as a stated prior (ArtefactPrior): skin artefact that is
//     a function of the joint angle is part of the motion the data show, so it cannot be measured
//     (the cubic in the angle treats any off-axis rotation that follows it as the joint's). Bone-pin
//     and fluoroscopy studies measure it: rigid motion of the marker cluster relative to the bone,
//     mostly following the joint angle, largest on the thigh (10-30 mm), smaller on the shank and
//     smallest on the pelvis (Cappozzo et al. 1996; Leardini et al. 2005, review; Benoit et al.
//     2006; Barre et al. 2017, whose modal analysis finds the rigid part the largest share of
//     thigh artefact). Its size is scaled from what THIS trial shows (the per-marker and
//     collective artefact measured above: a subject whose skin moves much, moves much with the
//     angle too) by a ratio per segment (kLockedRatio, accuracy.cpp), so that a clean trial is not
//     overstated. Separate trials carrying only that motion (a translation and a rotation of each
//     cluster, linear in the relative rotation vector with random coefficients) give its own
//     error quantiles (AccuracySummary::prior*), combined with the observed ones in quadrature.
// Reported: median and 95th percentile over the trials that succeeded, the combined figure in
// eq3Mm/angleDeg/centreMm, its two parts in observed* and prior*.
// Limitations: the prior is a prior, not a measurement (its ratios are stated and selectable, and
// docs/accuracy.md gives its calibration against artefact models it does not make); the collective
// noise is a translation of each cluster and a relative rotation with the measured spectrum; the
// kept rotations, which carry the real noise of the flexion already, get it once more.
#pragma once
#include <functional>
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
  /// Rotational artefact of the moving segment relative to the reference one: a rotation about
  /// `rotationCentreRef` (reference coordinates) whose rotation vector lies perpendicular to
  /// `rotationAxisRef`, each of its two components an AR(1) of SD rotationSdRad.
  double rotationSdRad = 0, rotationPhi = 0;
  Eigen::Vector3d rotationAxisRef = Eigen::Vector3d::UnitZ(), rotationCentreRef = Eigen::Vector3d::Zero();
  /// When not empty: the collective offsets (each coordinate of each cluster) and the rotation
  /// components are Gaussian series with this power spectrum instead of the AR(1) (see
  /// spectralSeries); the SD and phi fields above are then only a summary.
  std::vector<double> collectiveSpectrum, rotationSpectrum;
  /// Amplitude factor of each cluster's collective offset (the split between the clusters).
  double collectiveGain[2] = {1, 1};
  /// Angle-locked motion (the literature prior and sliding markers). angleSeries: per frame, the
  /// relative rotation vector about its mean, scaled to RMS norm 1 (empty: none). Each cluster s
  /// moves rigidly in its local frame by a translation lockedMm[s] A_s w_f and a rotation
  /// lockedRad[s] B_s w_f about its centroid (A_s, B_s 3x3 with standard normal entries, drawn
  /// per trial: SD lockedMm per coordinate, lockedRad per component); marker m (reference markers
  /// first) slides by slideMm[m] / sqrt(3) C_m w_f (RMS slideMm).
  std::vector<Eigen::Vector3d> angleSeries;
  double lockedMm[2] = {0, 0}, lockedRad[2] = {0, 0};
  std::vector<double> slideMm;
};

/// A marker named non-rigid that stays in its segment: its trial index and measured motion.
struct SlidingMarker {
  int marker = -1;
  double motionMm = 0;  ///< noise-corrected RMS motion relative to the rest of its cluster
};

/// A stationary Gaussian series of length n whose autocovariance is the inverse DFT of
/// `spectrum` (size N, a power of two >= 2n: the circulant embedding, Dietrich & Newsam 1997),
/// drawn with random complex Gaussian Fourier coefficients (as in phase-randomised surrogate
/// data, Theiler et al. 1992). spectrum[k] is the power per sample at frequency k / N, so the
/// series' variance is the mean of the spectrum.
std::vector<double> spectralSeries(const std::vector<double>& spectrum, int n, std::uint64_t seed);

/// The periodogram |X_k|^2 / n of x (mean removed) on N = the smallest power of two >= 2n points.
std::vector<double> periodogram(const std::vector<double>& x);

/// The markers of one virtual trial: reference markers first ("R1".."Rn"), then moving ("M1"..),
/// every marker visible; seeded (util/rng.h), the same on every platform.
Trial virtualTrial(const VirtualJoint& joint, const MarkerNoise& noise, std::uint64_t seed);

/// The simulated accuracy of `r` (a successful result of `method` on `data`, built from `trial`
/// with the poses `reference`, `moving`): o.accuracy trials seeded by o.accuracySeed.
/// onTrial(k, K), when given, is called before each of the K simulated trials (a long trial's
/// take minutes: the page shows how far they are).
AccuracySummary simulatedAccuracy(const Trial& trial, const SegmentPoses& reference, const SegmentPoses& moving,
                                  const JointData& data, Method method, const Result& r, const EstimateOptions& o,
                                  const PoseOptions& pose = {},
                                  const std::function<void(int, int)>& onTrial = {},
                                  const std::vector<SlidingMarker>& sliding = {});

}  // namespace jointfit
