// What the estimators see: the two segments' poses at the frames where both have one, and
// the moving segment's markers expressed in the reference segment's frame (for the fits).
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "estimators/result.h"
#include "pose/pose.h"
#include "util/series.h"

namespace jointfit {

struct JointData {
  std::vector<int> frames;                   ///< trial frame index of each used frame
  /// Reference / moving pose rotations (local -> lab) and translations (mm): views of the
  /// segments' poses when every frame of a range has both (makeJointData), copies otherwise.
  Series<Eigen::Matrix3d> R, S;
  Series<Eigen::Vector3d> t, d;
  /// R and S as unit quaternions (SegmentPoses::q, viewed or copied as R and S are), from which
  /// relativeQuaternion forms Q. Empty in joint data built without them (R and S alone).
  Series<Eigen::Quaterniond> qR, qS;
  /// Moving markers in reference coordinates, c_ref = R^T (x_lab - t); one column per marker of
  /// the moving segment, NaN where the marker is missing. Size = frames.size().
  std::vector<Eigen::Matrix3Xd> movingInRef;
  /// The joint "midpoint": the midpoint of the two cluster centroids, averaged over frames and
  /// expressed in each local frame. Reported axis points are the axis points nearest to it.
  Eigen::Vector3d jointRef = Eigen::Vector3d::Zero(), jointMov = Eigen::Vector3d::Zero();
  /// Orientation noise of each segment's poses: covariance of the rotation vector (local frame,
  /// rad^2) from its rigid-fit residuals and shape (orientationNoise, joint_reading.h). The
  /// hinge-or-ball reading calibrates itself with it. Zero for exact data.
  Eigen::Matrix3d orientationCovRef = Eigen::Matrix3d::Zero(), orientationCovMov = Eigen::Matrix3d::Zero();

  int size() const { return static_cast<int>(frames.size()); }
  /// Relative pose of the moving segment in the reference frame: Q = R^T S, q = R^T (d - t).
  Eigen::Matrix3d Q(int i) const { return R[i].transpose() * S[i]; }
  Eigen::Vector3d q(int i) const { return R[i].transpose() * (d[i] - t[i]); }
  /// Q(i) as a unit quaternion (motionRange hands these on to readJoint): from the poses'
  /// quaternions when the joint data has them, conj(q_R) q_S (16 products, a third of the cost of
  /// converting R^T S), else from Q(i).
  Eigen::Quaterniond relativeQuaternion(int i) const {
    const Eigen::Quaterniond u = qR.size() == R.size() && qS.size() == S.size() ? qR[i].conjugate() * qS[i]
                                                                                 : Eigen::Quaterniond(Q(i));
    return Eigen::Quaterniond(u.coeffs() * (1.0 / u.norm()));
  }
};

/// Pairs the poses of two segments over the frames where both have one. withMarkers = false
/// skips movingInRef (the transformation techniques do not need it; the fits do).
JointData makeJointData(const Trial& trial, const SegmentPoses& reference, const SegmentPoses& moving,
                        bool withMarkers = true);

/// True for the methods that read JointData::movingInRef (the fits).
bool needsMarkers(Method m);

/// Range of the relative motion actually seen: relative rotations about their mean (quaternion
/// average), as rotation vectors; their extent along the principal direction is the primary
/// RoM, along the second direction the secondary RoM (a hinge has a small secondary RoM).
struct MotionRange {
  double primaryDeg = 0, secondaryDeg = 0;
  Eigen::Vector3d principalAxisRef = Eigen::Vector3d::UnitZ();
  std::vector<double> angleDeg;  ///< per used frame, signed angle about the principal axis
};
/// relative (optional, out): each frame's relative rotation Q_i = R_i^T S_i as a unit
/// quaternion, the pass's by-product, for readJoint's overload that takes them.
MotionRange motionRange(const JointData& data, std::vector<Eigen::Quaterniond>* relative = nullptr);

}  // namespace jointfit
