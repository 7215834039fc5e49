// The functional estimate fused with the anatomical prediction by their uncertainties.
//
// Anatomical predictions, each with the spread the validation literature reports:
//   hip:  Harrington et al. 2007 (analysis/prior.h) from the pelvis landmarks. Spread: the
//         regression's own leave-one-out error against MRI is 5.2/3.6/3.2 mm (X/Y/Z, Harrington
//         2007); with palpated, skin-mounted markers the validation studies find 3-D errors of
//         about 10-15 mm in adults (Sangeux et al. 2014, Gait Posture 40:20, against 3-D
//         ultrasound; Kainz et al. 2015, Gait Posture 41:1, systematic review). The prior takes
//         Harrington's per-axis proportions scaled to a 3-D RMS of 12 mm: SD 8.9/6.1/5.5 mm
//         along the pelvis X/Y/Z axes.
//   knee: the line through the lateral and medial femoral epicondyles (proposeLandmarks). Spread:
//         palpation of the epicondyles varies 6-21 mm RMS between examiners (Della Croce et al.
//         1999, Med Biol Eng Comput 37:155); the prior takes 10 mm 3-D RMS per landmark (5.8 mm per
//         coordinate, independent), and the transepicondylar line differs from the functional
//         flexion axis by a few degrees (Churchill et al. 1998, Clin Orthop 356:111; Most et al.
//         2004): a further 3 deg SD per tangent direction.
// Both are carried into the reference segment's frame through the analysis' reference poses
// (mean over the frames where the landmarks are visible), or from a static trial through the
// reference cluster fitted there (fitShapeTrack).
//
// The functional part's spread is the second moment of its simulated errors
// (AccuracySummary::centreCovariance / axisCovariance, from the expected error's trials).
// Fusion: C = (Cf^-1 + Ca^-1)^-1, x = C (Cf^-1 xf + Ca^-1 xa), with Cf widened when the two
// disagree beyond the 90 % level of their chi-square (functionalScale in fusion.cpp). An axis is fused in the line
// parameters of estimators/line_parameters.h about the functional line (the direction as
// gnomonic coordinates in the tangent plane at the functional direction, the point in the plane
// perpendicular to it through the functional point) and mapped back. Agreement: chi-square of
// xf - xa by Cf + Ca; beyond its 99 % level a warning. The fused answer's expected error is that
// of a Gaussian error with covariance C (seeded sampling: median and 95th percentile of the centre
// distance, or of Eq. 3's distance and the angle).
#pragma once
#include <Eigen/Core>
#include <string>

#include "analysis/anatomy.h"
#include "estimators/joint_data.h"
#include "estimators/line_parameters.h"
#include "estimators/result.h"
#include "pose/pose.h"
#include "trial/trial.h"

namespace jointfit {

constexpr double kHarringtonSdMm[3] = {8.9, 6.1, 5.5};  ///< pelvis X, Y, Z (see above)
constexpr double kEpicondyleSdMm = 5.8;                 ///< per coordinate, each landmark
constexpr double kTransepicondylarAngleSdDeg = 3.0;     ///< per tangent direction
constexpr int kFusionAccuracyTrials = 60;               ///< the functional part's trials when none were asked for
constexpr double kChiSquare99[5] = {0, 6.635, 9.210, 11.345, 13.277};  ///< 99 % level by degrees of freedom

/// The prior's names as the JS API and the CLI give them ("anatomical" is the default).
constexpr const char* kPriorNames[] = {"anatomical", "none"};

/// What the analysis is asked about the prior (AnalysisRequest::prior).
struct PriorRequest {
  bool use = true;                      ///< false (--prior none): no anatomical prediction; `fused` fails
  const Trial* staticTrial = nullptr;   ///< when given: the landmarks from this trial (same labels)
};

/// An anatomical prediction in the reference frame.
struct CentrePrior {
  bool ok = false;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  std::string prior, source, message;   ///< "harrington-2007"; "trial" | "static"; why not, when !ok
};
struct AxisPrior {
  bool ok = false;
  Eigen::Vector3d lateral = Eigen::Vector3d::Zero(), medial = Eigen::Vector3d::Zero();
  double landmarkSdMm = kEpicondyleSdMm;
  double angleSdRad = kTransepicondylarAngleSdDeg * 3.14159265358979323846 / 180.0;
  std::string prior, source, message;   ///< "epicondyles"; "trial" | "static"; why not
  Line line() const { return {0.5 * (lateral + medial), (lateral - medial).normalized()}; }
};

/// The hip prior (Harrington 2007 + spread) of `side` in the reference frame of `data`, from
/// `landmarks` (a trial with pelvis markers: the analysed trial, or a static one with the
/// reference cluster's labels, carried through the cluster's shape `reference`).
CentrePrior hipPrior(const Trial& trial, const SegmentPoses& reference, const JointData& data, Side side,
                     const Trial* staticTrial);
/// The knee prior: the epicondyle line of `side`.
AxisPrior kneePrior(const Trial& trial, const SegmentPoses& reference, const JointData& data, Side side,
                    const Trial* staticTrial);

/// The prior's mean and covariance in the line parameters about f (numerical Jacobian of the two
/// landmarks; plus the angle spread).
void axisPriorParameters(const AxisPrior& p, const AxisFrame& f, Eigen::Vector4d& mean, Eigen::Matrix4d& covariance);

struct CentreFusion {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double functionalScale = 1;  ///< the functional covariance's widening for a disagreement (fusion.cpp)
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  double functionalWeight = 0, anatomicalWeight = 0, chiSquare = 0, differenceMm = 0;
  bool agree = true;
  ErrorQuantiles errorMm;
};
CentreFusion fuseCentres(const Eigen::Vector3d& xf, const Eigen::Matrix3d& Cf, const Eigen::Vector3d& xa,
                         const Eigen::Matrix3d& Ca);

struct AxisFusion {
  Line line;
  double functionalScale = 1;  ///< the functional covariance's widening for a disagreement (fusion.cpp)
  Eigen::Vector4d parameters = Eigen::Vector4d::Zero();  ///< about the functional line
  Eigen::Matrix4d covariance = Eigen::Matrix4d::Zero();
  double functionalWeight = 0, anatomicalWeight = 0, chiSquare = 0, differenceMm = 0, differenceDeg = 0;
  bool agree = true;
  ErrorQuantiles eq3Mm, angleDeg;
};
/// f: the functional line's frame (its parameters are 0); pa, Ca: the prior's parameters about f.
AxisFusion fuseAxes(const AxisFrame& f, const Eigen::Matrix4d& Cf, const Eigen::Vector4d& pa, const Eigen::Matrix4d& Ca);

/// Expected error of a zero-mean Gaussian error (seeded sampling, the same on every platform).
ErrorQuantiles centreErrorQuantiles(const Eigen::Matrix3d& C);
void axisErrorQuantiles(const Eigen::Matrix4d& C, ErrorQuantiles& eq3Mm, ErrorQuantiles& angleDeg);

/// The side and joint an analysis would read (as applyAnatomy does), and the joint by landmarks
/// when neither labels nor file name name it.
void jointAndSide(const Trial& trial, const std::vector<int>& reference, const std::vector<int>& moving,
                  const AnatomyRequest& q, Side& side, JointName& joint);

/// The fused result: the functional result `functional` (SARA for a knee, SCoRE for a hip, with its
/// expected error's covariance) with the prior. Not ok, with the reason, when the prior is not.
Result fusedResult(const Result& functional, const CentrePrior* hip, const AxisPrior* knee, const JointData& data);

}  // namespace jointfit
