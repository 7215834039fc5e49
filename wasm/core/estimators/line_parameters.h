// Four numbers for a line near a given one: the parametrisation the expected error's axis
// covariance (AccuracySummary::axisCovariance) and the fusion of two axes (analysis/fusion.h) use.
//
// About a reference line (origin o, unit direction a) with the tangent basis e1 = a.unitOrthogonal(),
// e2 = a x e1: a line with direction d (sign-aligned so that d.a > 0) through the point x where it
// crosses the plane through o perpendicular to a has
//   alpha = atan2(d.e1, d.a), beta = atan2(d.e2, d.a)   (rad; the direction on the sphere, in the
//                                                         tangent plane at a: gnomonic coordinates)
//   u = (x - o).e1, v = (x - o).e2                       (mm; the point in the perpendicular plane)
// The reference line itself is (0, 0, 0, 0). Linearised, Eq. 3's distance with planes +-h about o
// is sqrt(u^2 + v^2 + h^2 (tan^2 alpha + tan^2 beta)).
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

#include "estimators/result.h"

namespace jointfit {

struct AxisFrame {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d a = Eigen::Vector3d::UnitZ(), e1 = Eigen::Vector3d::UnitX(), e2 = Eigen::Vector3d::UnitY();
  static AxisFrame at(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction) {
    AxisFrame f;
    f.origin = origin;
    f.a = direction.normalized();
    f.e1 = f.a.unitOrthogonal();
    f.e2 = f.a.cross(f.e1);
    return f;
  }
};

/// (alpha, beta, u, v) of `l` about `f`; NaN when `l` is (nearly) perpendicular to f.a.
inline Eigen::Vector4d lineParameters(const AxisFrame& f, const Line& l) {
  Eigen::Vector3d d = l.direction.normalized();
  if (d.dot(f.a) < 0) d = -d;
  const double c = d.dot(f.a);
  if (!(c > 1e-9)) return Eigen::Vector4d::Constant(std::nan(""));
  const Eigen::Vector3d x = l.point + (f.a.dot(f.origin - l.point) / c) * d;
  return {std::atan2(d.dot(f.e1), c), std::atan2(d.dot(f.e2), c), (x - f.origin).dot(f.e1), (x - f.origin).dot(f.e2)};
}

/// The line of parameters p about f (its point in the plane through f.origin perpendicular to f.a).
inline Line lineFromParameters(const AxisFrame& f, const Eigen::Vector4d& p) {
  Line l;
  l.direction = (f.a + std::tan(p[0]) * f.e1 + std::tan(p[1]) * f.e2).normalized();
  l.point = f.origin + p[2] * f.e1 + p[3] * f.e2;
  return l;
}

}  // namespace jointfit
