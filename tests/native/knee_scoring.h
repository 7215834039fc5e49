// Scoring a result on an artefact_knee.h trial against its known truth, in the joint frame.
#pragma once
#include <limits>

#include "analysis/analysis.h"
#include "artefact_knee.h"
#include "estimators/geometry.h"
#include "pose/rigid_fit.h"
#include "simulation/virtual_joint.h"

namespace jointfit_test {

struct KneeScore {
  bool ok = false;
  jointfit::Result result;
  double eq3Mm = std::numeric_limits<double>::infinity();  ///< axes: Eq. 3, planes +-10 mm about the joint
  double angleDeg = 90;                                    ///< axes
  double pointMm = std::numeric_limits<double>::infinity(); ///< axes: axis point near the joint to the true axis point there; centres: distance
};

/// Runs `method` on the knee through analyse() with `estimate` options, and scores it.
inline KneeScore scoreKnee(const Knee& k, jointfit::Method method, const jointfit::EstimateOptions& estimate) {
  using namespace jointfit;
  AnalysisRequest q;
  q.reference = k.reference;
  q.moving = k.moving;
  q.methods = {method};
  q.estimate = estimate;
  const Analysis a = analyse(k.trial, q);
  KneeScore s;
  if (a.status != Status::Ok || a.outputs.empty() || !a.outputs[0].result.ok()) return s;
  s.result = a.outputs[0].result;
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  umeyamaRotation(a.reference.shapeLocal, k.referenceDesign, R, t);  // local -> joint frame
  const Eigen::Vector3d joint = R * a.data.jointRef + t;
  if (s.result.isAxis) {
    const Line exact{Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ()};
    Line l{R * s.result.axisRef.point + t, R * s.result.axisRef.direction};
    if (!axisDistanceEq3(l, exact, joint, s.eq3Mm)) return s;
    s.angleDeg = lineAngleDeg(l.direction, exact.direction);
    s.pointMm = (l.point - Eigen::Vector3d(0, 0, joint.z())).norm();
  } else {
    s.pointMm = (R * s.result.centreRef + t).norm();
  }
  s.ok = true;
  return s;
}

}  // namespace jointfit_test
