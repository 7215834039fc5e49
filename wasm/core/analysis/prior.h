// Anatomical predictions of a joint from landmarks: the hip centre from the pelvis (Harrington
// et al. 2007) and, with them, the spreads the validation literature reports, so that a
// functional estimate can be fused with them (analysis/fusion.h).
//
// Pelvis frame (ISB, Wu et al. 2002, J Biomech 35:543): origin at the midpoint of the two ASIS;
// Z from LASI to RASI (the subject's right); X anterior, in the plane of the two ASIS and the
// PSIS midpoint, from the PSIS midpoint towards the ASIS midpoint, made orthogonal to Z; Y = Z x X
// superior. With only a sacral marker (SACR) it stands for the PSIS midpoint.
//
// Harrington et al. 2007 (J Biomech 40:595-602, "Prediction of the hip joint centre in adults,
// children, and patients with cerebral palsy based on magnetic resonance imaging"), in mm, in the
// pelvis frame, with PW the inter-ASIS distance and PD the distance between the ASIS and PSIS
// midpoints (both from the markers, as in the paper):
//   X = -0.24 PD - 9.9,   Y = -0.30 PW - 10.9,   Z = +-(0.33 PW + 7.3)   (+ right, - left).
// (The same coefficients as in the paper's Table/abstract and in the open implementations of it
// that the project checked, e.g. biomechZoo's hipJointCentreHarrington.)
#pragma once
#include <Eigen/Core>
#include <string>

#include "analysis/anatomy.h"
#include "trial/trial.h"

namespace jointfit {

/// The ISB pelvis frame at one instant. R's columns are the X, Y, Z axes in the lab.
struct PelvisFrame {
  bool ok = false;  ///< false: coincident ASIS, the PSIS midpoint on the ASIS line, or a non-finite input
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  ///< mid-ASIS (lab)
  double widthMm = 0;  ///< PW: |RASI - LASI|
  double depthMm = 0;  ///< PD: |mid-ASIS - mid-PSIS|
  Eigen::Vector3d toLab(const Eigen::Vector3d& local) const { return origin + R * local; }
  Eigen::Vector3d toLocal(const Eigen::Vector3d& lab) const { return R.transpose() * (lab - origin); }
};

/// The pelvis frame from the four landmarks (lab). Pass the same point (SACR) for both PSIS
/// when that is all there is.
PelvisFrame pelvisFrame(const Eigen::Vector3d& rasi, const Eigen::Vector3d& lasi, const Eigen::Vector3d& rpsi,
                        const Eigen::Vector3d& lpsi);

/// Harrington et al. 2007: the hip centre of this side in the pelvis frame (mm). Side::Unknown
/// gives NaN (the side decides the sign of Z; guessing it would put the centre on the other hip).
Eigen::Vector3d harringtonHipCentre(const PelvisFrame& pelvis, Side side);

/// The pelvis landmarks of a trial, found by label (analysis/anatomy.h readLabel): a side prefix
/// and the stem ASI/ASIS (RASI, L_ASIS, RightASIS, ...), PSI/PSIS, and an unsided SACR/SAC
/// (SACR, SACRUM). Marker indices, -1 when absent; the first match wins.
struct PelvisLandmarks {
  int rasi = -1, lasi = -1, rpsi = -1, lpsi = -1, sacr = -1;
  /// Both ASIS and either both PSIS or the sacrum.
  bool ok() const { return rasi >= 0 && lasi >= 0 && ((rpsi >= 0 && lpsi >= 0) || sacr >= 0); }
  /// The markers used for the frame: RASI, LASI and both PSIS, or the sacrum twice.
  bool bothPsis() const { return rpsi >= 0 && lpsi >= 0; }
};
PelvisLandmarks findPelvisLandmarks(const Trial& trial);

/// The pelvis frame at trial frame f (not ok when a landmark is missing there; both PSIS are
/// preferred, the sacrum is used when either PSIS is missing).
PelvisFrame pelvisFrameAt(const Trial& trial, const PelvisLandmarks& landmarks, int f);

/// Two hip centres (e.g. a session's RHJC and LHJC written into its static trial) against each
/// other and the regression, in the trial's pelvis frame (mean over the frames where the pelvis
/// and both centres are visible): the left one mirrored (Z negated) against the right one, and
/// each against Harrington's prediction of its side.
struct HipCentreCheck {
  bool ok = false;
  std::string message;                       ///< why not, when !ok
  int frames = 0;                            ///< frames used
  Eigen::Vector3d right = Eigen::Vector3d::Zero(), left = Eigen::Vector3d::Zero();  ///< pelvis frame (mm)
  Eigen::Vector3d predictedRight = Eigen::Vector3d::Zero(), predictedLeft = Eigen::Vector3d::Zero();
  double mirrorMm = 0;                       ///< |right - mirror(left)|
  double rightFromPredictionMm = 0, leftFromPredictionMm = 0;
};
HipCentreCheck checkHipCentres(const Trial& trial, int rightCentre, int leftCentre);

}  // namespace jointfit
