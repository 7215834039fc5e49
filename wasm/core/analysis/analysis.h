// One request, one answer: what the page, the worker and the command line ask of the core.
// Trial + segments + methods -> poses, the relative motion, and every method's Result with the
// axis (or centre) also placed in the lab at one frame. Stateless.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "analysis/anatomy.h"
#include "analysis/fusion.h"
#include "estimators/estimators.h"
#include "pose/marker_rigidity.h"
#include "pose/pose.h"

namespace jointfit {

/// A trial of more than this many frames is long: the expected error's simulated trials report
/// their count as they run, and the page draws the answer before its bootstrap and expected error
/// (web/src/app/panels/estimate.js, through web/src/generated/limits.json).
constexpr int kLongTrialFrames = 20000;

struct AnalysisRequest {
  std::vector<int> reference, moving;  ///< marker indices of the two segments
  int first = -1, last = -1;           ///< trial frame range (0-based, inclusive); -1: whole trial
  std::vector<Method> methods;         ///< methods to run, in this order
  int atFrame = -1;                    ///< trial frame for the lab results; -1: the first frame used
  EstimateOptions estimate;
  PoseOptions pose;
  /// Re-run with the markers that are not rigid with their segment (pose/marker_rigidity.h)
  /// left out of it, where >= 3 markers remain.
  bool dropNonRigid = false;
  MarkerRigidityOptions rigidity;
  /// Side, joint, landmarks: the axis sign convention and the centre on it (analysis/anatomy.h).
  AnatomyRequest anatomy;
  /// The anatomical prediction that Method::Fused fuses with the functional estimate (analysis/fusion.h).
  PriorRequest prior;
  /// Called before each step of the methods' loop with (steps done, steps in all, stage): one
  /// step per method (stage = its name), two with the expected error (then "<name>: expected
  /// error (N simulated trials)"). The poses are computed once for all of them. May be empty.
  std::function<void(int, int, const std::string&)> progress;
};

/// A marker that is not rigid with its segment (see pose/marker_rigidity.h).
struct NonRigidMarker {
  bool moving = false;  ///< in the moving segment (else the reference)
  MarkerMotion motion;
};

struct MethodOutput {
  Result result;
  Line labAxis;                                       ///< axis methods, at Analysis::atFrame
  Eigen::Vector3d labCentre = Eigen::Vector3d::Zero();  ///< centre methods, at Analysis::atFrame
};

struct Analysis {
  Status status = Status::Ok;  ///< not Ok: nothing could be estimated (bad segments, no common frames)
  std::string message;
  SegmentPoses reference, moving;
  JointData data;
  MotionRange motion;
  int atFrame = -1;      ///< trial frame index of the lab results
  int atIndex = -1;      ///< its index into data.frames
  std::vector<MethodOutput> outputs;
  /// Per-marker rigidity of each segment, measured against the joint angle (motion.angleDeg).
  ClusterRigidity referenceRigidity, movingRigidity;
  std::vector<NonRigidMarker> nonRigidMarkers;
  std::vector<NonRigidMarker> droppedMarkers;  ///< dropNonRigid: what was left out (figures from the first run)
  /// Said of the segments, not of a method (non-rigid markers, near-collinearity); every
  /// output's warnings start with these.
  std::vector<std::string> segmentWarnings;
  /// What analysis/anatomy.h applied to the axes (side, joint, convention, landmarks).
  AnatomyApplied anatomy;
  /// The segments warned nearly collinear (true: moving).
  std::vector<bool> collinearSegments;
};

/// The verdict's thresholds on the expected error (p95; a centre's distance, an axis's Eq. 3
/// distance and angle) and its blocking findings (resultQuality).
constexpr double kGoodErrorMm = 10.0, kGoodErrorDeg = 5.0;
constexpr double kFairErrorMm = 20.0, kFairErrorDeg = 10.0;
/// A residual above max(this, kPoorResidualNoiseFactor x the markers' noise SD) is more than
/// any noise the trial shows: the two segments do not share a joint.
constexpr double kPoorResidualMm = 20.0, kPoorResidualNoiseFactor = 20.0;
/// Below this RoM the joint cannot be located whatever the noise.
constexpr double kPoorRomDeg = 5.0;

/// The verdict on one result of `a` (after its expected error and anatomy): "good" when the
/// expected error is within kGood*, "fair" within kFair*, "poor" beyond; capped at "poor" by a
/// blocking finding (residual beyond what the noise explains, too small a RoM, a clear hinge
/// reading of a named hip for a centre or ball reading of a named knee for an axis) and at
/// "fair" by a weaker one (no expected error computed, a non-rigid marker kept, a nearly
/// collinear segment, a contradicting reading for the other kind of method).
Quality resultQuality(const Result& r, const Analysis& a, const EstimateOptions& o);
/// A hinge reading of a joint named a hip, or a ball reading of one named a knee, in words ("": none).
std::string readingContradiction(const Result& r, const AnatomyApplied& anatomy);

Analysis analyse(const Trial& trial, const AnalysisRequest& request);

}  // namespace jointfit
