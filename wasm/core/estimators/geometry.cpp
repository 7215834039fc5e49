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

}  // namespace jointfit
