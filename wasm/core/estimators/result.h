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
};
constexpr int kMethodCount = 14;

const char* methodName(Method m);              ///< "sara", "mha-unweighted", "sphere-geometric", ...
bool methodFromName(const std::string& name, Method& m);
bool isAxisMethod(Method m);
const std::vector<Method>& axisMethods();      ///< the survey's ten, in the paper's order
const std::vector<Method>& centreMethods();

/// A line: a point on it and a unit direction.
struct Line {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();
};

struct BootstrapSummary {
  int resamples = 0;             ///< resamples requested (0: no bootstrap)
  int failed = 0;                ///< resamples whose estimate did not succeed
  double coneHalfAngleDeg = 0;   ///< 95th percentile of the angle to the estimate (axis)
  double pointSpreadMm = 0;      ///< 95th percentile of the distance of the point near the joint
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
  BootstrapSummary bootstrap;
  std::vector<FitStartRecord> fitStarts;  ///< iterative axis fits: every start tried (empty otherwise)
  JointReading jointReading;              ///< set by estimate() for every method

  bool ok() const { return status == Status::Ok; }
};

}  // namespace jointfit
