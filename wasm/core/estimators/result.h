// One result shape for every estimator.
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

#include "util/status.h"

namespace jointfit {

enum class Method {
  // axes of rotation
  Sara, Att, Mha, MhaUnweighted, SchwartzMean, SchwartzMedian, SchwartzMode,
  GeometricAxis, CylinderAxis, AlgebraicAxis,
  // centres of rotation
  Score, SphereAlgebraic, SphereBiasCompensated, SphereGeometric,
  // the functional estimate fused with the anatomical prediction (analysis/fusion.h): SCoRE with
  // Harrington 2007 for a hip, SARA with the epicondyle line for a knee; run by analyse() only
  Fused,
};
constexpr int kMethodCount = 15;

/// The lookups below read the method registry (method_registry.h).
const char* methodName(Method m);              ///< "sara", "mha-unweighted", "sphere-geometric", ...
bool methodFromName(const std::string& name, Method& m);
bool isAxisMethod(Method m);
const std::vector<Method>& axisMethods();      ///< the survey's ten, in the paper's order
const std::vector<Method>& centreMethods();    ///< SCoRE and the sphere fits (not the fusion)

/// A line: a point on it and a unit direction.
struct Line {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();
};

/// How the bootstrap resamples frames: contiguous blocks (circular block bootstrap, the
/// default: skin artefact is correlated in time) or single frames independently.
enum class BootstrapMode { Block, Frames };

struct BootstrapSummary {
  int resamples = 0;             ///< resamples requested (0: no bootstrap)
  BootstrapMode mode = BootstrapMode::Block;
  int blockLength = 1;           ///< frames per block (1 for BootstrapMode::Frames)
  int failed = 0;                ///< resamples whose estimate did not succeed
  double coneHalfAngleDeg = 0;   ///< 95th percentile of the angle to the estimate (axis)
  double pointSpreadMm = 0;      ///< 95th percentile of the distance of the point near the joint
};

/// Median and 95th percentile of one error over the simulated trials.
struct ErrorQuantiles {
  double median = 0, p95 = 0;
};

/// The simulated accuracy of one result (analysis/accuracy.h): errors of the same method on
/// virtual trials built from this trial's motion and noise, with the estimate as the truth.
struct AccuracySummary {
  int trials = 0;            ///< simulated trials requested (0: not computed)
  int failed = 0;            ///< trials whose estimate did not succeed (not in the quantiles)
  ErrorQuantiles eq3Mm;      ///< axes: Eq. 3 distance, planes +-10 mm about the joint (mm)
  ErrorQuantiles angleDeg;   ///< axes: angle to the true direction (deg)
  ErrorQuantiles centreMm;   ///< centres: distance to the true centre (mm)
  // The parts of the quantiles above (which combine them, sqrt(observed^2 + prior^2)): what the
  // trial's measured noise gives, and what the literature prior of angle-locked artefact adds.
  std::string artefactPrior = "none";  ///< the prior's level: "none", "typical", "high"
  ErrorQuantiles observedEq3Mm, observedAngleDeg, observedCentreMm;
  ErrorQuantiles priorEq3Mm, priorAngleDeg, priorCentreMm;  ///< zero with artefactPrior "none"
  double priorMm[2] = {0, 0};          ///< angle-locked cluster translation, SD per coordinate (reference, moving)
  double priorDeg[2] = {0, 0};         ///< angle-locked cluster rotation, SD per component
  double slidingMm = 0;                ///< largest measured motion of a non-rigid marker simulated as sliding (0: none)
  std::string collectiveSplit = "equal";  ///< collective artefact put on the "reference" or "moving" cluster (the worse)
  double biasCorrectionMm = 0;         ///< the virtual truth's re-centring by the mean simulated shift (0: none)
  // The noise model measured in the trial (per coordinate, mm; correlation as the AR(1) coefficient per frame).
  double independentSdMm[2] = {0, 0};  ///< reference, moving markers
  double independentPhi[2] = {0, 0};
  double collectiveSdMm = 0;           ///< per cluster (the joint residual's excess, split equally)
  double collectivePhi = 0;
  double rotationSdDeg = 0;            ///< axes: off-axis rotational artefact, per component
  double rotationPhi = 0;
  // The error's full spread over the same simulated trials (the fusion with an anatomical
  // prediction weighs by it, analysis/fusion.h): second moments about zero, so a bias counts.
  /// Centres: E[e e^T] of e = estimate - truth, reference frame (mm^2).
  Eigen::Matrix3d centreCovariance = Eigen::Matrix3d::Zero();
  /// Axes: E[p p^T] of the estimate's line parameters p = (alpha, beta [rad], u, v [mm]) about the
  /// truth (estimators/line_parameters.h): origin axisOrigin, direction axisDirection, reference
  /// frame. The tangent basis is AxisFrame::at(axisOrigin, axisDirection)'s.
  Eigen::Matrix4d axisCovariance = Eigen::Matrix4d::Zero();
  Eigen::Vector3d axisOrigin = Eigen::Vector3d::Zero(), axisDirection = Eigen::Vector3d::UnitZ();
  int covarianceTrials = 0;            ///< trials in the second moments (the scored ones)
};

/// One start of an iterative axis fit (geometric, cylinder): where it started and where it ended.
struct FitStartRecord {
  std::string from;         ///< "algebraic" or "sara"
  double cost = 0;          ///< the fit's objective at the end (Eq. F8 or F10), mm^2
  int iterations = 0;
  bool converged = false;
  bool kept = false;        ///< this start's end is the reported axis
};

/// The hinge-or-ball reading of the relative motion (joint_reading.h): sigma6/sigma5 of the
/// SARA system against what a perfect hinge gives with this trial's noise and angles.
enum class JointKind { Hinge, Ball, Unclear };
const char* jointKindName(JointKind k);  ///< "hinge", "ball", "unclear"
struct JointReading {
  bool valid = false;               ///< false: not computed (e.g. no rotation)
  JointKind kind = JointKind::Unclear;
  double ratio = 0;                 ///< observed sigma6/sigma5
  double expectedHingeRatio = 0;    ///< median sigma6/sigma5 of a perfect hinge with this noise and these angles
  double hingeUpperRatio = 0;       ///< its 95th percentile
  double noiseDeg = 0;              ///< measured relative-orientation noise, SD per axis (deg)
  std::string words;                ///< the reading in plain words (the page and the warnings use these)
};

/// What Method::Fused combined (analysis/fusion.h), in the reference frame.
struct FusionReport {
  bool applied = false;
  Method functional = Method::Sara;      ///< the functional part's method (SARA or SCoRE)
  std::string prior;                     ///< "harrington-2007" or "epicondyles"
  std::string priorSource;               ///< "trial" (its own landmarks) or "static" (a static trial's)
  Eigen::Vector3d functionalCentre = Eigen::Vector3d::Zero(), anatomicalCentre = Eigen::Vector3d::Zero();
  Line functionalAxis, anatomicalAxis;
  /// Each part's share of the fused answer: tr(C W_part) / dim, C the fused covariance and W the
  /// part's inverse covariance (they add up to 1).
  double functionalWeight = 0, anatomicalWeight = 0;
  /// The factor the functional covariance was widened by because the two parts disagree (1: not
  /// widened; analysis/fusion.cpp functionalScale).
  double functionalScale = 1;
  /// Each part's expected error from its own covariance (centre distance or Eq. 3, mm; angle, deg).
  ErrorQuantiles functionalErrorMm, anatomicalErrorMm, functionalAngleDeg, anatomicalAngleDeg;
  /// The agreement test: chi-square of the difference by the summed covariance, its 99 % level
  /// (3 degrees of freedom for a centre, 4 for an axis), and the difference in words' units.
  double chiSquare = 0, chiSquare99 = 0;
  bool agree = true;
  double differenceMm = 0, differenceDeg = 0;
};

/// A verdict a user can act on (analysis.cpp, resultQuality): from the expected error against
/// stated thresholds, and from blocking findings.
struct Quality {
  std::string verdict;               ///< "good", "fair", "poor" ("" before analyse() sets it)
  std::vector<std::string> reasons;  ///< why, in words; the first is the figure the verdict rests on
  std::string advice;                ///< what to do, in one line
};

struct Result {
  Method method = Method::Sara;
  Status status = Status::Ok;
  std::string message;  ///< empty when ok; otherwise what went wrong, in words

  bool isAxis = true;
  Line axisRef, axisMov;                        ///< axis in reference / moving local frames
  Eigen::Vector3d centreRef = Eigen::Vector3d::Zero(), centreMov = Eigen::Vector3d::Zero();

  Eigen::VectorXd singularValues;  ///< descending; empty where the method has none
  double residualRmsMm = 0;        ///< the method's own residual (see each method)
  double axisMismatchDeg = 0;      ///< transformation axes: mean angle between R a_ref and S a_mov
  int framesUsed = 0;
  int pairsUsed = 0;               ///< frame-pair methods
  int iterations = 0;              ///< iterative fits
  double romDeg = 0, secondaryRomDeg = 0;
  std::vector<std::string> warnings;
  /// Findings that the result is implausible (analysis/plausibility.h: a residual far beyond the
  /// segments' own marker motion, a hip centre far from the pelvis, a knee axis far from the
  /// epicondyles); each is also in `warnings`.
  std::vector<std::string> plausibility;
  BootstrapSummary bootstrap;
  AccuracySummary accuracy;
  std::vector<FitStartRecord> fitStarts;  ///< iterative axis fits: every start tried (empty otherwise)
  JointReading jointReading;              ///< set by estimate() for every method
  FusionReport fusion;                    ///< Method::Fused: its two parts (else applied = false)
  Quality quality;                        ///< set by analyse() for every result

  bool ok() const { return status == Status::Ok; }
};

}  // namespace jointfit
