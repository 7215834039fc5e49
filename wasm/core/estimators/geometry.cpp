#include "estimators/geometry.h"

#include <Eigen/Eigenvalues>

namespace jointfit {
namespace {

// Maps a line by each frame's transform and averages the images: directions sign-aligned to
// the first and averaged, points taken nearest to `target` and averaged, then the averaged
// point moved onto the averaged line nearest `target`. mapLine(i, line, p, a) maps the point
// and the direction of `line` by frame i's transform (one relative pose per frame for both).
template <typename MapLine>
Line averageMappedLine(const std::vector<int>& sel, const Line& in, const Eigen::Vector3d& target, MapLine mapLine) {
  Eigen::Vector3d dirSum = Eigen::Vector3d::Zero(), pointSum = Eigen::Vector3d::Zero();
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  bool haveFirst = false;
  for (int i : sel) {
    Eigen::Vector3d a, p;
    mapLine(i, in, p, a);
    if (!haveFirst) { first = a; haveFirst = true; }
    if (a.dot(first) < 0) a = -a;
    dirSum += a;
    pointSum += nearestOnLine(p, a, target);
  }
  Line out;
  if (sel.empty()) return out;
  out.direction = dirSum.normalized();
  out.point = nearestOnLine(pointSum / static_cast<double>(sel.size()), out.direction, target);
  if (out.direction.dot(canonicalDirection(out.direction)) < 0) out.direction = -out.direction;
  return out;
}

}  // namespace

Line axisInMoving(const JointData& data, const std::vector<int>& sel, const Line& axisRef) {
  return averageMappedLine(sel, axisRef, data.jointMov,
                           [&](int i, const Line& l, Eigen::Vector3d& p, Eigen::Vector3d& a) {
                             const Eigen::Matrix3d Q = data.Q(i);
                             p = Q.transpose() * (l.point - data.q(i));
                             a = Q.transpose() * l.direction;
                           });
}

Line axisInReference(const JointData& data, const std::vector<int>& sel, const Line& axisMov) {
  return averageMappedLine(sel, axisMov, data.jointRef,
                           [&](int i, const Line& l, Eigen::Vector3d& p, Eigen::Vector3d& a) {
                             const Eigen::Matrix3d Q = data.Q(i);
                             p = Q * l.point + data.q(i);
                             a = Q * l.direction;
                           });
}

Eigen::Vector3d pointInMoving(const JointData& data, const std::vector<int>& sel, const Eigen::Vector3d& cRef) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int i : sel) sum += data.Q(i).transpose() * (cRef - data.q(i));
  return sel.empty() ? sum : Eigen::Vector3d(sum / static_cast<double>(sel.size()));
}

// exp([v]x) = I + A [v]x + B [v]x^2 = (1 - B a^2) I + A [v]x + B v v^T, with a = |v|,
// A = sin a / a and B = (1 - cos a) / a^2 (Rodrigues). The pose noise is a fraction of a degree:
// below a = 0.05 rad, A and B are their Taylor series in a^2 up to a^8 (the first term left out is
// below 3e-21), with no square root or sine; larger rotations take sin and cos.
Eigen::Matrix3d rotationFromVector(const Eigen::Vector3d& v) {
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

}  // namespace jointfit
