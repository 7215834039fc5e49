#include "estimators/joint_reading.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "estimators/geometry.h"
#include "util/format.h"
#include "util/rng.h"
#include "util/so3.h"
#include "util/statistics.h"

namespace jointfit {
namespace {

/// Virtual hinge trials behind the expected ratio (seeded: the same reading on every run).
constexpr int kHingeDraws = 40;
constexpr std::uint64_t kReadingSeed = 0x6a6f696e74ULL;  // "joint"
/// sigma5/sigma1 below this: no rotation (as in transformation.cpp).
constexpr double kNoRotationRatio = 1e-5;
/// Observed ratio up to this times the 95th percentile of the noisy perfect hinges: a hinge.
constexpr double kConsistentFactor = 1.25;
/// A ball joint needs an observed ratio at least this many times the hinge's 95th percentile,
/// and at least kBallFloor: circumduction gives 0.5-1.
constexpr double kBallFactor = 2.0;
constexpr double kBallFloor = 0.45;

/// sigma6/sigma5 of the SARA system from the sum of the n relative rotations (header comment).
double ratioOfSum(const Eigen::Matrix3d& sumQ, double n, double* sigma5sq = nullptr) {
  const Eigen::Vector3d s = Eigen::JacobiSVD<Eigen::Matrix3d>(sumQ).singularValues();
  const double s6 = std::max(0.0, n - s[0]), s5 = std::max(0.0, n - s[1]);
  if (sigma5sq) *sigma5sq = s5;
  return s5 > 0 ? std::sqrt(s6 / s5) : 1.0;
}

/// A rotation by a draw from N(0, C) (L: the symmetric square root of C) without its component
/// along `axis`: the measured hinge angles already carry the noise about the axis.
Eigen::Matrix3d noisyRotation(const Eigen::Matrix3d& L, const Eigen::Vector3d& axis, Rng& rng) {
  const double x = rng.normal(), y = rng.normal(), z = rng.normal();
  Eigen::Vector3d v = L * Eigen::Vector3d(x, y, z);
  v -= axis * axis.dot(v);
  return expRotation(v);  // util/so3.h
}

/// E[exp([v]x)] for v ~ N(0, P C P), P = I - axis axis^T (the draw of noisyRotation), to second
/// order: I + E[[v]x^2] / 2 = I + (P C P - tr(P C P) I) / 2, since [v]x^2 = v v^T - |v|^2 I. The
/// error is of order |C|^2, i.e. (noise angle)^4.
Eigen::Matrix3d meanNoisyRotation(const Eigen::Matrix3d& C, const Eigen::Vector3d& axis) {
  const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - axis * axis.transpose();
  const Eigen::Matrix3d Cp = P * C * P;
  return Eigen::Matrix3d::Identity() + 0.5 * (Cp - Cp.trace() * Eigen::Matrix3d::Identity());
}

Eigen::Matrix3d sqrtPsd(const Eigen::Matrix3d& C) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  return es.eigenvectors() * es.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal() * es.eigenvectors().transpose();
}

}  // namespace

Eigen::Matrix3d orientationNoise(const SegmentPoses& p) {
  if (p.status != Status::Ok || p.shapeLocal.cols() < 3) return Eigen::Matrix3d::Zero();
  // Per frame: sum of squared residuals / degrees of freedom (3m - 6 for m >= 3 markers).
  std::vector<double> v;
  v.reserve(p.issue.size());
  int dofSum = 0;
  for (std::size_t f = 0; f < p.issue.size(); ++f) {
    if (p.issue[f] != FrameIssue::None || !std::isfinite(p.rmsResidualMm[f])) continue;
    const int m = p.visibleCount[f];
    if (m < 3) continue;
    const int dof = std::max(3, 3 * m - 6);
    v.push_back(p.rmsResidualMm[f] * p.rmsResidualMm[f] * m / dof);
    dofSum += dof;
  }
  if (v.empty()) return Eigen::Matrix3d::Zero();
  std::vector<double> scratch;
  const double medianVariance = upperMedian(v, scratch);
  const double k = static_cast<double>(dofSum) / static_cast<double>(v.size());
  // Median of chi^2_k / k (Wilson-Hilferty): the median of the per-frame variances is this
  // fraction of the variance (robust to the occasional frame with a slipping marker).
  const double medianFraction = std::pow(1.0 - 2.0 / (9.0 * k), 3);
  const double s2 = medianVariance / medianFraction;  // mm^2
  if (!(s2 > 0)) return Eigen::Matrix3d::Zero();
  Eigen::Vector3d c = p.shapeLocal.rowwise().mean();
  Eigen::Matrix3d J = Eigen::Matrix3d::Zero();
  for (Eigen::Index k2 = 0; k2 < p.shapeLocal.cols(); ++k2) {
    const Eigen::Vector3d r = p.shapeLocal.col(k2) - c;
    J += r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(J);
  if (!(es.eigenvalues()[0] > 1e-9 * es.eigenvalues()[2])) return Eigen::Matrix3d::Zero();  // collinear
  return s2 * es.eigenvectors() * es.eigenvalues().cwiseInverse().asDiagonal() * es.eigenvectors().transpose();
}

JointReading readJoint(const JointData& data, const std::vector<int>& sel, int maxDrawFrames) {
  std::vector<Eigen::Quaterniond> relative(static_cast<std::size_t>(data.size()));
  for (int i : sel) relative[static_cast<std::size_t>(i)] = data.relativeQuaternion(i);
  return readJoint(data, sel, relative, maxDrawFrames);
}

JointReading readJoint(const JointData& data, const std::vector<int>& sel, const std::vector<Eigen::Quaterniond>& relative,
                       int maxDrawFrames, double hingeAllowance) {
  if (hingeAllowance < 0) hingeAllowance = kHingeAllowance;
  JointReading out;
  const double n = static_cast<double>(sel.size());
  if (sel.size() < 3) {
    out.words = "too few frames to tell a hinge from a ball joint";
    return out;
  }
  // sum Q_i from the unit quaternions: each entry of a rotation matrix is a quadratic form in its
  // quaternion (w, x, y, z), e.g. Q_00 = 1 - 2 (y^2 + z^2), Q_01 = 2 (x y - w z), so the sum
  // needs the nine sums of products only.
  Eigen::Matrix3d sumQ;
  {
    double xx = 0, yy = 0, zz = 0, xy = 0, xz = 0, yz = 0, wx = 0, wy = 0, wz = 0;
    for (int i : sel) {
      const Eigen::Quaterniond& q = relative[static_cast<std::size_t>(i)];
      const double w = q.w(), x = q.x(), y = q.y(), z = q.z();
      xx += x * x; yy += y * y; zz += z * z;
      xy += x * y; xz += x * z; yz += y * z;
      wx += w * x; wy += w * y; wz += w * z;
    }
    sumQ << n - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy),
            2 * (xy + wz), n - 2 * (xx + zz), 2 * (yz - wx),
            2 * (xz - wy), 2 * (yz + wx), n - 2 * (xx + yy);
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sumQ, Eigen::ComputeFullU | Eigen::ComputeFullV);
  double s5sq = 0;
  out.ratio = ratioOfSum(sumQ, n, &s5sq);
  const double s1sq = n + svd.singularValues()[0];
  if (!(s5sq > kNoRotationRatio * kNoRotationRatio * s1sq)) {
    out.words = "the segments do not rotate relative to each other";
    return out;
  }
  // The hinge that fits best: axis a (reference frame) = top left singular vector of sum Q_i,
  // mean rotation Qbar = U V^T; the hinge angles are the twists of Q_i Qbar^T about a.
  const Eigen::Vector3d a = svd.matrixU().col(0);
  Eigen::Matrix3d Qbar = svd.matrixU() * svd.matrixV().transpose();
  if (Qbar.determinant() < 0) {
    Eigen::Matrix3d U = svd.matrixU();
    U.col(2) = -U.col(2);
    Qbar = U * svd.matrixV().transpose();
  }
  // The virtual hinges turn through the trial's own angles: every frame's, or on a long trial
  // those of m = maxDrawFrames frames spread evenly over it (see the scaling below).
  const std::size_t m = std::min<std::size_t>(sel.size(), static_cast<std::size_t>(std::max(3, maxDrawFrames)));
  // The twist of Q_i Qbar^T about a, from the quaternion q_i qbar^-1 (util/so3.h, TwistOfProduct:
  // its scalar part and its part along a are linear in q_i's coefficients).
  const TwistOfProduct twistOf(Eigen::Quaterniond(Qbar.transpose()), a);
  std::vector<Eigen::Matrix3d> hinge;
  hinge.reserve(m);
  for (std::size_t j = 0; j < m; ++j) {
    const int i = m == sel.size() ? sel[j] : sel[j * (sel.size() - 1) / (m - 1)];
    const double twist = twistOf.angle(relative[static_cast<std::size_t>(i)]);
    hinge.push_back(Eigen::AngleAxisd(twist, a).toRotationMatrix() * Qbar);
  }
  // Virtual perfect hinges with the measured pose noise: Q = exp(e_ref) H exp(e_mov).
  const Eigen::Matrix3d Lref = sqrtPsd(data.orientationCovRef), Lmov = sqrtPsd(data.orientationCovMov);
  out.noiseDeg = deg(std::sqrt((data.orientationCovRef.trace() + data.orientationCovMov.trace()) / 3.0));
  const Eigen::Vector3d aMov = Qbar.transpose() * a;  // the axis in the moving frame
  // A sum over n frames from a sum over m of them: the frames' noise is independent, so each
  // draw's n-frame sum is its mean over all n frames plus sqrt(n/m) times the m-frame sum's
  // deviation from its own mean: S_n = M_n + sqrt(n/m) (S_m - M_m). The means are second order
  // in the noise (meanNoisyRotation), M = E_ref (sum_i H_i) E_mov, and the sum of the hinges is
  // closed-form in their angles: sum_i Rot(a, theta_i) = C I + S [a]x + (n - C) a a^T with
  // C = sum cos theta_i, S = sum sin theta_i (Rodrigues), so M_n takes every frame's angle at the
  // cost of one quaternion per frame. (n = m: S_n = S_m.)
  const bool scaled = m < sel.size();
  const double grow = static_cast<double>(sel.size()) / static_cast<double>(m);
  Eigen::Matrix3d meanAll = Eigen::Matrix3d::Zero(), meanDrawn = Eigen::Matrix3d::Zero();
  if (scaled) {
    const Eigen::Matrix3d Eref = meanNoisyRotation(data.orientationCovRef, a);
    const Eigen::Matrix3d Emov = meanNoisyRotation(data.orientationCovMov, aMov);
    double C = 0, S = 0;
    for (int i : sel) {
      const Eigen::Quaterniond& q = relative[static_cast<std::size_t>(i)];
      const double w = twistOf.w(q), v = twistOf.v(q), r2 = w * w + v * v;  // theta = 2 atan2(v, w)
      if (!(r2 > 0)) { C += 1; continue; }
      C += (w * w - v * v) / r2;
      S += 2 * w * v / r2;
    }
    Eigen::Matrix3d ax;
    ax << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
    const Eigen::Matrix3d sumRot = C * Eigen::Matrix3d::Identity() + S * ax + (n - C) * a * a.transpose();
    meanAll = Eref * sumRot * Qbar * Emov;
    for (const Eigen::Matrix3d& H : hinge) meanDrawn += Eref * H * Emov;
  }
  std::vector<double> ratios(kHingeDraws);
  Rng rng(mixSeed(kReadingSeed, sel.size()));
  for (int k = 0; k < kHingeDraws; ++k) {
    Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
    for (const Eigen::Matrix3d& H : hinge) {
      // The reference segment's draw first, then the moving one's (one order in every build).
      const Eigen::Matrix3d Eref = noisyRotation(Lref, a, rng);
      const Eigen::Matrix3d Emov = noisyRotation(Lmov, aMov, rng);
      sum.noalias() += Eref * H * Emov;
    }
    if (scaled) sum = meanAll + std::sqrt(grow) * (sum - meanDrawn);
    ratios[static_cast<std::size_t>(k)] = ratioOfSum(sum, n);
  }
  out.expectedHingeRatio = interpolatedQuantile(ratios, 0.5);  // util/statistics.h
  out.hingeUpperRatio = interpolatedQuantile(ratios, 0.95);
  out.valid = true;
  const double hingeLimit = std::max(kConsistentFactor * out.hingeUpperRatio, hingeAllowance);
  const double ballLimit = std::max(kBallFactor * out.hingeUpperRatio, kBallFloor);
  const std::string observed = "sigma6/sigma5 = " + formatNumber("%.2f", out.ratio);
  const std::string expected = "a perfect hinge gives " + formatNumber("%.2f", out.expectedHingeRatio) + " (95% up to " +
                               formatNumber("%.2f", out.hingeUpperRatio) + ") with this trial's angles and pose noise (" +
                               formatNumber("%.2g", out.noiseDeg) + " deg)";
  if (out.ratio <= hingeLimit) {
    out.kind = JointKind::Hinge;
    out.words = observed + "; " + expected + ": the motion is consistent with a hinge";
    // 2 r_95 > 1: no motion at all could read as a ball joint, so the rotation is too small for
    // the noise to tell (the RoM warning says how much that costs).
    if (kBallFactor * out.hingeUpperRatio > 1.0)
      out.words += " (with this little rotation for the noise, other motion could not be told from it)";
  } else if (out.ratio >= ballLimit) {
    out.kind = JointKind::Ball;
    out.words = observed + ", well above what " + expected +
                ": the motion is not about one axis; the joint behaves like a ball joint";
  } else {
    out.kind = JointKind::Unclear;
    out.words = observed + ", above what " + expected +
                ": there is off-axis motion, but not clearly a ball joint; treat the axis with caution";
  }
  return out;
}

}  // namespace jointfit
