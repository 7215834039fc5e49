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

/// The rotation by |v| about v / |v| for a rotation vector v (rad), by Rodrigues' formula:
/// exp([v]x) = I + A [v]x + B [v]x^2 = (1 - B a^2) I + A [v]x + B v v^T, with a = |v|,
/// A = sin a / a and B = (1 - cos a) / a^2. The pose noise is a fraction of a degree:
/// below a = 0.05 rad, A and B are their Taylor series in a^2 up to a^8 (the first term left out is
/// below 3e-21), with no square root or sine; larger rotations take sin and cos.
inline Eigen::Matrix3d rotationFromVector(const Eigen::Vector3d& v) {
  const double a2 = v.squaredNorm();
  double A, B;
  if (a2 < 0.0025) {
    A = 1.0 - a2 / 6.0 * (1.0 - a2 / 20.0 * (1.0 - a2 / 42.0 * (1.0 - a2 / 72.0)));
    B = 0.5 * (1.0 - a2 / 12.0 * (1.0 - a2 / 30.0 * (1.0 - a2 / 56.0 * (1.0 - a2 / 90.0))));
  } else {
    const double a = std::sqrt(a2);
    A = std::sin(a) / a;
    B = (1.0 - std::cos(a)) / a2;
  }
  Eigen::Matrix3d R = B * (v * v.transpose());
  R.diagonal().array() += 1.0 - B * a2;
  R(0, 1) -= A * v.z(); R(1, 0) += A * v.z();
  R(0, 2) += A * v.y(); R(2, 0) -= A * v.y();
  R(1, 2) -= A * v.x(); R(2, 1) += A * v.x();
  return R;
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
