// Small geometric helpers shared by the estimators.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "estimators/joint_data.h"
#include "estimators/result.h"

namespace jointfit {

constexpr double kPi = 3.14159265358979323846;
inline double deg(double rad) { return rad * 180.0 / kPi; }
inline double rad(double deg) { return deg * kPi / 180.0; }

/// Point on the line through p with unit direction a nearest to x.
inline Eigen::Vector3d nearestOnLine(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& x) {
  return p + a * a.dot(x - p);
}

/// Angle between two lines' directions in degrees, in [0, 90] (directions are sign-free).
inline double lineAngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  // atan2 keeps full precision for small angles, where acos of a dot product does not.
  return deg(std::atan2(a.cross(b).norm(), std::abs(a.dot(b))));
}

/// Fixes the sign of an axis direction: its largest-magnitude component is positive.
inline Eigen::Vector3d canonicalDirection(const Eigen::Vector3d& a) {
  Eigen::Index k;
  a.cwiseAbs().maxCoeff(&k);
  return a[k] < 0 ? Eigen::Vector3d(-a) : a;
}

/// Given an axis in the reference frame, its line in the moving frame: each frame's relative
/// pose maps it into moving coordinates; directions are sign-aligned and averaged, points are
/// the transformed points nearest to data.jointMov, averaged, then put on the averaged line.
Line axisInMoving(const JointData& data, const std::vector<int>& sel, const Line& axisRef);
/// Given an axis in the moving frame, its line in the reference frame (same construction).
Line axisInReference(const JointData& data, const std::vector<int>& sel, const Line& axisMov);
/// Mean over frames of Q_i^T (c_ref - q_i): a reference-frame point in moving coordinates.
Eigen::Vector3d pointInMoving(const JointData& data, const std::vector<int>& sel, const Eigen::Vector3d& cRef);

/// Status for a Result built from an error.
inline Result failed(Method m, Status s, std::string message) {
  Result r;
  r.method = m;
  r.isAxis = isAxisMethod(m);
  r.status = s;
  r.message = std::move(message);
  return r;
}

}  // namespace jointfit
