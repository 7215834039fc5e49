#include "estimators/joint_data.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "estimators/geometry.h"
#include "estimators/joint_reading.h"

namespace jointfit {

JointData makeJointData(const Trial& trial, const SegmentPoses& reference, const SegmentPoses& moving,
                        bool withMarkers) {
  JointData data;
  if (reference.status != Status::Ok || moving.status != Status::Ok) return data;
  const int F = trial.frames;
  int count = 0, lo = F, hi = -1;
  for (int f = 0; f < F; ++f)
    if (reference.hasPose(f) && moving.hasPose(f)) {
      ++count;
      lo = std::min(lo, f);
      hi = f;
    }
  // The frames with both poses are one contiguous range (the usual case: no gaps, perhaps a
  // frame range chosen): the poses are viewed, not copied.
  const bool contiguous = count > 0 && hi - lo + 1 == count;
  data.frames.reserve(count);
  if (contiguous) {
    data.R = reference.R.view(lo, count); data.t = reference.t.view(lo, count);
    data.S = moving.R.view(lo, count); data.d = moving.t.view(lo, count);
  } else {
    data.R.reserve(count); data.S.reserve(count); data.t.reserve(count); data.d.reserve(count);
  }
  if (withMarkers) data.movingInRef.reserve(count);
  const int K = static_cast<int>(moving.markers.size());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Eigen::Vector3d sumRef = Eigen::Vector3d::Zero(), sumMov = Eigen::Vector3d::Zero();
  for (int f = 0; f < F; ++f) {
    if (!reference.hasPose(f) || !moving.hasPose(f)) continue;
    const Eigen::Matrix3d& R = reference.R[f];
    const Eigen::Vector3d& t = reference.t[f];
    data.frames.push_back(f);
    if (!contiguous) {
      data.R.push_back(R); data.t.push_back(t);
      data.S.push_back(moving.R[f]); data.d.push_back(moving.t[f]);
    }
    if (withMarkers) {
      Eigen::Matrix3Xd m(3, K);
      for (int k = 0; k < K; ++k) {
        const int idx = moving.markers[k];
        m.col(k) = trial.visible(f, idx) ? Eigen::Vector3d(R.transpose() * (trial.at(f, idx) - t))
                                         : Eigen::Vector3d(nan, nan, nan);
      }
      data.movingInRef.push_back(std::move(m));
    }
    // The local origins are the cluster centroids, so t and d are the centroids in the lab.
    const Eigen::Vector3d mid = 0.5 * (t + moving.t[f]);
    sumRef += R.transpose() * (mid - t);
    sumMov += moving.R[f].transpose() * (mid - moving.t[f]);
  }
  if (count > 0) {
    data.jointRef = sumRef / count;
    data.jointMov = sumMov / count;
  }
  data.orientationCovRef = orientationNoise(reference);
  data.orientationCovMov = orientationNoise(moving);
  return data;
}

MotionRange motionRange(const JointData& data) {
  MotionRange out;
  const int n = data.size();
  if (n == 0) return out;
  // Mean relative orientation: principal eigenvector of sum q q^T (sign-free quaternion mean).
  std::vector<Eigen::Quaterniond> qs(n);
  Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
  for (int i = 0; i < n; ++i) {
    qs[i] = Eigen::Quaterniond(data.Q(i)).normalized();
    const Eigen::Vector4d v = qs[i].coeffs();
    M.noalias() += v * v.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(M);
  const Eigen::Vector4d mc = es.eigenvectors().col(3);
  const Eigen::Quaterniond mean(mc[3], mc[0], mc[1], mc[2]);
  // Rotation vectors of each relative orientation about the mean, in reference coordinates.
  std::vector<Eigen::Vector3d> r(n);
  Eigen::Vector3d rMean = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    Eigen::Quaterniond d = qs[i] * mean.conjugate();
    if (d.w() < 0) d.coeffs() = -d.coeffs();
    const double s = d.vec().norm();
    const double angle = 2.0 * std::atan2(s, d.w());
    r[i] = s > 1e-15 ? Eigen::Vector3d(d.vec() * (angle / s)) : Eigen::Vector3d::Zero();
    rMean += r[i];
  }
  rMean /= n;
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (int i = 0; i < n; ++i) C.noalias() += (r[i] - rMean) * (r[i] - rMean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> ec(C);
  const Eigen::Vector3d u1 = canonicalDirection(ec.eigenvectors().col(2));
  const Eigen::Vector3d u2 = ec.eigenvectors().col(1);
  double lo1 = 0, hi1 = 0, lo2 = 0, hi2 = 0;
  out.angleDeg.resize(n);
  for (int i = 0; i < n; ++i) {
    const double a1 = r[i].dot(u1), a2 = r[i].dot(u2);
    if (i == 0) { lo1 = hi1 = a1; lo2 = hi2 = a2; }
    lo1 = std::min(lo1, a1); hi1 = std::max(hi1, a1);
    lo2 = std::min(lo2, a2); hi2 = std::max(hi2, a2);
    out.angleDeg[i] = deg(a1);
  }
  out.primaryDeg = deg(hi1 - lo1);
  out.secondaryDeg = deg(hi2 - lo2);
  out.principalAxisRef = u1;
  return out;
}

}  // namespace jointfit
