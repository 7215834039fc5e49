#include "estimators/joint_data.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

#include "estimators/geometry.h"
#include "estimators/joint_reading.h"
#include "util/lanes.h"
#include "util/so3.h"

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
  // The poses' quaternions, where they have them (estimatePoses gives them; poses built by hand
  // may have R alone).
  const bool quaternions = reference.q.size() == reference.R.size() && moving.q.size() == moving.R.size();
  data.frames.reserve(count);
  if (contiguous) {
    data.R = reference.R.view(lo, count); data.t = reference.t.view(lo, count);
    data.S = moving.R.view(lo, count); data.d = moving.t.view(lo, count);
    if (quaternions) { data.qR = reference.q.view(lo, count); data.qS = moving.q.view(lo, count); }
  } else {
    data.R.reserve(count); data.S.reserve(count); data.t.reserve(count); data.d.reserve(count);
    if (quaternions) { data.qR.reserve(count); data.qS.reserve(count); }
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
      if (quaternions) { data.qR.push_back(reference.q[f]); data.qS.push_back(moving.q[f]); }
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

MotionRange motionRange(const JointData& data, std::vector<Eigen::Quaterniond>* relative) {
  MotionRange out;
  const int n = data.size();
  std::vector<Eigen::Quaterniond> own;
  std::vector<Eigen::Quaterniond>& qs = relative ? *relative : own;
  qs.resize(static_cast<std::size_t>(n));
  if (n == 0) return out;
  // Mean relative orientation: principal eigenvector of sum q q^T (sign-free quaternion mean),
  // its ten distinct sums (coefficients in Eigen's order x, y, z, w).
  double m[10] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  for (int i = 0; i < n; ++i) {
    qs[static_cast<std::size_t>(i)] = data.relativeQuaternion(i);
    const Eigen::Vector4d& v = qs[static_cast<std::size_t>(i)].coeffs();
    m[0] += v[0] * v[0]; m[1] += v[0] * v[1]; m[2] += v[0] * v[2]; m[3] += v[0] * v[3];
    m[4] += v[1] * v[1]; m[5] += v[1] * v[2]; m[6] += v[1] * v[3];
    m[7] += v[2] * v[2]; m[8] += v[2] * v[3];
    m[9] += v[3] * v[3];
  }
  Eigen::Matrix4d M;
  M << m[0], m[1], m[2], m[3], m[1], m[4], m[5], m[6], m[2], m[5], m[7], m[8], m[3], m[6], m[8], m[9];
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(M);
  const Eigen::Vector4d mc = es.eigenvectors().col(3);
  const Eigen::Quaterniond mean(mc[3], mc[0], mc[1], mc[2]);
  const Eigen::Quaterniond meanInv = mean.conjugate();
  // Rotation vectors of each relative orientation about the mean, in reference coordinates, and
  // their sums and sums of products (their covariance: C = sum r r^T - n rbar rbar^T). Two frames
  // at a time (lanes::F64x2, even and odd frames; an odd last frame into the even lane); the
  // angle by arctan2 (util/arctangent.h), which is two at a time what one std::atan2 costs.
  std::vector<Eigen::Vector3d> r(static_cast<std::size_t>(n));
  using lanes::F64x2;
  const double mw = meanInv.w(), mx = meanInv.x(), my = meanInv.y(), mz = meanInv.z();
  // Frames' quaternions q (w, x, y, z) in lanes: d = q meanInv, and its rotation vector
  // (util/so3.h, logRotationLanes: sign-flipped to d.w >= 0, 0 below |d.vec| = 1e-15).
  auto rotationVector = [&](auto qw, auto qx, auto qy, auto qz, auto& rx, auto& ry, auto& rz) {
    using V = std::decay_t<decltype(qw)>;
    const auto b = [](double c) { return lanes::broadcast<V>(c); };
    const V dw = qw * b(mw) - qx * b(mx) - qy * b(my) - qz * b(mz);
    const V dx = qw * b(mx) + qx * b(mw) + qy * b(mz) - qz * b(my);
    const V dy = qw * b(my) + qy * b(mw) + qz * b(mx) - qx * b(mz);
    const V dz = qw * b(mz) + qz * b(mw) + qx * b(my) - qy * b(mx);
    logRotationLanes(dw, dx, dy, dz, rx, ry, rz);
  };
  F64x2 acc[9];  // sum r (3), then sum r r^T: xx xy xz yy yz zz
  for (F64x2& a : acc) a = F64x2::splat(0.0);
  int i = 0;
  for (; i + 1 < n; i += 2) {
    const Eigen::Quaterniond &q0 = qs[static_cast<std::size_t>(i)], &q1 = qs[static_cast<std::size_t>(i) + 1];
    F64x2 rx, ry, rz;
    rotationVector(F64x2::of(q0.w(), q1.w()), F64x2::of(q0.x(), q1.x()), F64x2::of(q0.y(), q1.y()),
                   F64x2::of(q0.z(), q1.z()), rx, ry, rz);
    r[static_cast<std::size_t>(i)] = Eigen::Vector3d(rx.lane0(), ry.lane0(), rz.lane0());
    r[static_cast<std::size_t>(i) + 1] = Eigen::Vector3d(rx.lane1(), ry.lane1(), rz.lane1());
    acc[0] += rx; acc[1] += ry; acc[2] += rz;
    acc[3] += rx * rx; acc[4] += rx * ry; acc[5] += rx * rz;
    acc[6] += ry * ry; acc[7] += ry * rz; acc[8] += rz * rz;
  }
  double t[9];
  for (int k = 0; k < 9; ++k) t[k] = acc[k].lane0();
  if (i < n) {
    const Eigen::Quaterniond& q = qs[static_cast<std::size_t>(i)];
    double rx, ry, rz;
    rotationVector(q.w(), q.x(), q.y(), q.z(), rx, ry, rz);
    r[static_cast<std::size_t>(i)] = Eigen::Vector3d(rx, ry, rz);
    t[0] += rx; t[1] += ry; t[2] += rz;
    t[3] += rx * rx; t[4] += rx * ry; t[5] += rx * rz;
    t[6] += ry * ry; t[7] += ry * rz; t[8] += rz * rz;
  }
  for (int k = 0; k < 9; ++k) t[k] += acc[k].lane1();
  const Eigen::Vector3d rSum(t[0], t[1], t[2]);
  const double c[6] = {t[3], t[4], t[5], t[6], t[7], t[8]};
  const Eigen::Vector3d rMean = rSum / n;
  Eigen::Matrix3d C;
  C << c[0], c[1], c[2], c[1], c[3], c[4], c[2], c[4], c[5];
  C -= n * (rMean * rMean.transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> ec(C);
  const Eigen::Vector3d u1 = canonicalDirection(ec.eigenvectors().col(2));
  const Eigen::Vector3d u2 = ec.eigenvectors().col(1);
  double lo1 = 0, hi1 = 0, lo2 = 0, hi2 = 0;
  out.angleDeg.resize(n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d& ri = r[static_cast<std::size_t>(i)];
    const double a1 = ri.dot(u1), a2 = ri.dot(u2);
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
