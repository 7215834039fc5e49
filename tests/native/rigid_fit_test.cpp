#include "pose/rigid_fit.h"

#include <Eigen/Geometry>
#include <cstring>
#include <limits>
#include <vector>

#include "eigen_near.h"
#include "util/rng.h"

using namespace jointfit;

namespace {

Eigen::Matrix3d randomRotation(Rng& rng) {
  Eigen::Quaterniond q(rng.normal(), rng.normal(), rng.normal(), rng.normal());
  return q.normalized().toRotationMatrix();
}

bool qcpFit(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b, Eigen::Matrix3d& R) {
  const Eigen::Matrix3Xd ac = a.colwise() - a.rowwise().mean();
  const Eigen::Matrix3Xd bc = b.colwise() - b.rowwise().mean();
  const Eigen::Matrix3d H = ac * bc.transpose();
  return qcpRotation(H, 0.5 * (ac.squaredNorm() + bc.squaredNorm()), R);
}

}  // namespace

TEST(QcpRotation, MatchesUmeyamaOnRandomNoisyClusters) {
  Rng rng(3);
  for (int trial = 0; trial < 500; ++trial) {
    const int n = 3 + trial % 6;
    Eigen::Matrix3Xd local(3, n);
    for (int k = 0; k < n; ++k) local.col(k) = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()) * 40.0;
    const Eigen::Matrix3d R0 = randomRotation(rng);
    const Eigen::Vector3d t0(rng.normal() * 500, rng.normal() * 500, rng.normal() * 500);
    Eigen::Matrix3Xd lab = (R0 * local).colwise() + t0;
    for (int k = 0; k < n; ++k) lab.col(k) += Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()) * 2.0;
    Eigen::Matrix3d Rq, Ru;
    Eigen::Vector3d tu;
    ASSERT_TRUE(qcpFit(local, lab, Rq));
    umeyamaRotation(local, lab, Ru, tu);
    EXPECT_EIGEN_NEAR(Rq, Ru, 1e-9);
    EXPECT_NEAR(Rq.determinant(), 1.0, 1e-12);
  }
}

TEST(QcpRotation, RecoversExactRotationIncludingHalfTurns) {
  Rng rng(5);
  Eigen::Matrix3Xd local(3, 4);
  local << 30, -25, 5, -5, 5, -5, 20, -20, 25, 30, -30, -25;
  for (double angle : {0.0, 1e-8, 0.5, 3.0, 3.14159265358979, M_PI}) {
    const Eigen::Vector3d axis = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized();
    const Eigen::Matrix3d R0 = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
    Eigen::Matrix3d R;
    ASSERT_TRUE(qcpFit(local, R0 * local, R)) << angle;
    EXPECT_EIGEN_NEAR(R, R0, 1e-10);
  }
}

TEST(QcpRotation, ReturnsProperRotationWhenTheBestFitIsAReflection) {
  // A mirrored cluster: the least-squares *rotation* is what both methods must return.
  Eigen::Matrix3Xd local(3, 4);
  local << 30, -25, 5, -5, 5, -5, 20, -20, 25, 30, -30, -25;
  Eigen::Matrix3Xd mirrored = local;
  mirrored.row(0) *= -1.0;
  Eigen::Matrix3d Rq, Ru;
  Eigen::Vector3d tu;
  const bool ok = qcpFit(local, mirrored, Rq);
  umeyamaRotation(local, mirrored, Ru, tu);
  EXPECT_NEAR(Ru.determinant(), 1.0, 1e-12);
  if (ok) {
    EXPECT_NEAR(Rq.determinant(), 1.0, 1e-12);
    // Same objective value (the optimum may be degenerate, so compare costs, not matrices).
    const Eigen::Matrix3Xd a = local.colwise() - local.rowwise().mean();
    const Eigen::Matrix3Xd b = mirrored.colwise() - mirrored.rowwise().mean();
    const double cq = (Rq * a - b).squaredNorm();
    const double cu = (Ru * a - b).squaredNorm();
    EXPECT_NEAR(cq, cu, 1e-6 * cu);
  }
}

TEST(QcpRotation, DeclinesCollinearPointsSoTheCallerFallsBack) {
  Eigen::Matrix3Xd local(3, 4);
  local << 0, 10, 20, 30, 0, 0, 0, 0, 0, 0, 0, 0;
  const Eigen::Matrix3d R0 = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  Eigen::Matrix3d R;
  EXPECT_FALSE(qcpFit(local, R0 * local, R));
}

TEST(QcpRotation2, GivesTheBitsOfTwoQcpRotationCallsWhateverTheOtherLaneDoes) {
  // Problems whose Newton iterations end after different numbers of steps (exact and noisy fits,
  // half turns, near-identity), and ones QCP declines (collinear, all points at one place, a
  // NaN), paired every way: each lane must give exactly what qcpRotation gives for it alone,
  // and leave R untouched where qcpRotation returns false.
  Rng rng(11);
  struct Problem {
    Eigen::Matrix3d H;
    double E0;
  };
  std::vector<Problem> problems;
  auto add = [&](const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b) {
    const Eigen::Matrix3Xd ac = a.colwise() - a.rowwise().mean(), bc = b.colwise() - b.rowwise().mean();
    problems.push_back({ac * bc.transpose(), 0.5 * (ac.squaredNorm() + bc.squaredNorm())});
  };
  for (int i = 0; i < 40; ++i) {
    const int n = 3 + i % 5;
    Eigen::Matrix3Xd local(3, n);
    for (int k = 0; k < n; ++k) local.col(k) = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()) * 40.0;
    const double angle = i % 4 == 0 ? M_PI : i % 4 == 1 ? 1e-7 : 2.0 * rng.normal();
    const Eigen::Matrix3d R0 = Eigen::AngleAxisd(angle, Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized()).toRotationMatrix();
    Eigen::Matrix3Xd lab = R0 * local;
    if (i % 3 != 0)
      for (int k = 0; k < n; ++k) lab.col(k) += Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()) * (i % 3) * 3.0;
    add(local, lab);
  }
  Eigen::Matrix3Xd line(3, 4);
  line << 0, 10, 20, 30, 0, 0, 0, 0, 0, 0, 0, 0;
  add(line, line);
  add(Eigen::Matrix3Xd::Zero(3, 4), Eigen::Matrix3Xd::Zero(3, 4));
  Problem nan = problems[1];
  nan.H(1, 2) = std::numeric_limits<double>::quiet_NaN();
  problems.push_back(nan);
  const Eigen::Matrix3d untouched = Eigen::Matrix3d::Constant(7.0);
  int declined = 0;
  for (const Problem& a : problems)
    for (const Problem& b : problems) {
      Eigen::Matrix3d Ra1 = untouched, Rb1 = untouched, Ra2 = untouched, Rb2 = untouched;
      const bool okA = qcpRotation(a.H, a.E0, Ra1), okB = qcpRotation(b.H, b.E0, Rb1);
      bool ok[2] = {!okA, !okB};
      qcpRotation2(a.H, a.E0, b.H, b.E0, Ra2, Rb2, ok);
      ASSERT_EQ(ok[0], okA);
      ASSERT_EQ(ok[1], okB);
      ASSERT_EQ(std::memcmp(Ra1.data(), Ra2.data(), sizeof(double) * 9), 0) << Ra1 << "\n" << Ra2;
      ASSERT_EQ(std::memcmp(Rb1.data(), Rb2.data(), sizeof(double) * 9), 0) << Rb1 << "\n" << Rb2;
      declined += !okA;
    }
  EXPECT_GE(declined, 3 * static_cast<int>(problems.size()));  // the three declined problems, in lane a
}
