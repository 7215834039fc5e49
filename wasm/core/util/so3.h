// The rotation group SO(3) as the core uses it: the exponential map (a rotation vector, rad, to
// its rotation), the logarithm (a unit quaternion to its rotation vector) and the twist of a
// rotation about an axis (the swing-twist decomposition). Each rule is written once here; where
// the core has two rules for one map they differ in their bits (a series against sin and cos,
// std::atan2 against util/arctangent.h, the small-angle limit), so both are kept, each under its
// own name, and every caller keeps the rule it had.
//
// Exponential map: exp([v]x) is the rotation by |v| about v / |v| (Rodrigues' formula,
// exp([v]x) = I + sin a / a [v]x + (1 - cos a) / a^2 [v]x^2, a = |v|).
// Logarithm: for the unit quaternion q = (cos(a/2), sin(a/2) n), taken with w >= 0 (q and -q are
// one rotation), the rotation vector is a n = q.vec 2 atan2(|q.vec|, w) / |q.vec|, angle in
// [0, pi].
// Twist: q = s t with t the rotation about the unit axis a (the twist) and s a rotation about an
// axis perpendicular to a (the swing); t is q's scalar part and the projection of its vector
// part on a, (w, (q.vec . a) a), normalised, and its angle is 2 atan2(q.vec . a, w).
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

#include "util/arctangent.h"
#include "util/lanes.h"

namespace jointfit {

/// exp([v]x) for a rotation vector v (rad), by Rodrigues' formula:
/// exp([v]x) = I + A [v]x + B [v]x^2 = (1 - B a^2) I + A [v]x + B v v^T, with a = |v|,
/// A = sin a / a and B = (1 - cos a) / a^2. The pose noise is a fraction of a degree:
/// below a = 0.05 rad, A and B are their Taylor series in a^2 up to a^8 (the first term left out is
/// below 3e-21), with no square root or sine; larger rotations take sin and cos.
inline Eigen::Matrix3d expRotation(const Eigen::Vector3d& v) {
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

/// exp([v]x) as Eigen's angle-axis rotation by a = |v| about v / a, and the identity for
/// a <= identityAtOrBelow (the simulations: 1e-15 in the accuracy study, 0 in the fusion study).
inline Eigen::Matrix3d expRotationAngleAxis(const Eigen::Vector3d& v, double identityAtOrBelow) {
  const double a = v.norm();
  return a > identityAtOrBelow ? Eigen::AngleAxisd(a, v / a).toRotationMatrix() : Eigen::Matrix3d::Identity();
}

/// The rotation vector of a unit quaternion (angle in [0, pi], q taken with w >= 0), by
/// std::atan2; below |q.vec| = 1e-15 its first-order value 2 q.vec.
inline Eigen::Vector3d logRotation(Eigen::Quaterniond q) {
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const double s = q.vec().norm();
  return s > 1e-15 ? Eigen::Vector3d(q.vec() * (2.0 * std::atan2(s, q.w()) / s)) : Eigen::Vector3d(2.0 * q.vec());
}

/// The rotation vector (rx, ry, rz) of the unit quaternion (w, x, y, z), written once over
/// lanes.h's value types (two quaternions at a time in lanes::F64x2, or one in doubles, the same
/// bits): the quaternion sign-flipped to w >= 0, then x, y, z times 2 arctan2(s, w) / s,
/// s = |(x, y, z)|, by util/arctangent.h's arctan2; 0 below s = 1e-15.
template <class V>
inline void logRotationLanes(V w, V x, V y, V z, V& rx, V& ry, V& rz) {
  const auto b = [](double c) { return lanes::broadcast<V>(c); };
  const V sign = lanes::select(lanes::less(w, b(0.0)), b(-1.0), b(1.0));
  x = x * sign; y = y * sign; z = z * sign;
  const V s = lanes::sqrt(x * x + y * y + z * z);
  const auto some = lanes::greater(s, b(1e-15));
  const V f = lanes::select(some, b(2.0) * arctan2(s, w * sign) / lanes::select(some, s, b(1.0)), b(0.0));
  rx = x * f; ry = y * f; rz = z * f;
}

/// The twist of the unit quaternion q about the unit axis a: (w, (q.vec . a) a) normalised, the
/// identity when its norm is at most 1e-12 (q then turns by pi about an axis perpendicular to a).
/// q times the twist's conjugate is the swing.
inline Eigen::Quaterniond twistAbout(const Eigen::Quaterniond& q, const Eigen::Vector3d& a) {
  const double p = q.vec().dot(a);
  const Eigen::Quaterniond twist(q.w(), p * a.x(), p * a.y(), p * a.z());
  const double norm = twist.norm();
  return norm > 1e-12 ? Eigen::Quaterniond(twist.coeffs() / norm) : Eigen::Quaterniond::Identity();
}
/// The angle (rad, in (-pi, pi]) of a twist about the unit axis a: 2 atan2(twist.vec . a, twist.w).
inline double twistAngle(const Eigen::Quaterniond& twist, const Eigen::Vector3d& a) {
  return 2.0 * std::atan2(twist.vec().dot(a), twist.w());
}

/// The twist about the unit axis a of q r, for one fixed unit quaternion r and many q, without
/// forming the products: the scalar part w and the part v along a of q r are linear in q's
/// coefficients (c = (x, y, z, w), as Eigen stores them), w = c . W and v = c . V with
/// W = (-r_vec, r_w) and V = (r_w a + r_vec x a, a . r_vec) (from the product
/// p r = (p_w r_vec + r_w p_vec + p_vec x r_vec, p_w r_w - p_vec . r_vec)); the twist's angle is
/// 2 atan2(v, w), unnormalised.
struct TwistOfProduct {
  Eigen::Vector4d W, V;
  TwistOfProduct(const Eigen::Quaterniond& r, const Eigen::Vector3d& a) {
    W << -r.vec(), r.w();
    V << r.w() * a + r.vec().cross(a), a.dot(r.vec());
  }
  /// w and v of q r (above).
  double w(const Eigen::Quaterniond& q) const { return q.coeffs().dot(W); }
  double v(const Eigen::Quaterniond& q) const { return q.coeffs().dot(V); }
  /// The twist's angle, 2 atan2(v, w).
  double angle(const Eigen::Quaterniond& q) const { return 2.0 * std::atan2(v(q), w(q)); }
};

}  // namespace jointfit
