// pose/qcp_kernels.h: the lane kernels of estimatePoses (two frames at a time in lanes::F64x2)
// give, in each lane, what the scalar path (V = double, one frame) gives on that frame, bit for
// bit (the same operations in the same order); and the scalar path is the least-squares pose
// (Eigen's umeyama) to a tight tolerance. Random shapes, poses and noise.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "pose/qcp_kernels.h"
#include "pose/rigid_fit.h"

using namespace jointfit;
using jointfit::lanes::F64x2;
namespace qk = jointfit::qcp_kernels;

namespace {

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// A random cluster of K markers among `markers` trial markers (its indices scattered), a shape
// about 100 mm across, and two frames of rows (markers x 3 doubles each): the shape under a
// random rotation and translation, with noise of sd mm per coordinate.
struct Case {
  int K = 0, markers = 0;
  std::vector<int> index;
  Eigen::Matrix3Xd shape;
  std::vector<double> row[2];
};

Case randomCase(std::mt19937_64& rng, int K, double sd) {
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  Case c;
  c.K = K;
  c.markers = K + 3;
  for (int k = 0; k < c.markers; ++k) c.index.push_back(k);
  std::shuffle(c.index.begin(), c.index.end(), rng);
  c.index.resize(K);
  c.shape.resize(3, K);
  for (int k = 0; k < K; ++k) c.shape.col(k) = 50.0 * Eigen::Vector3d(uniform(rng), uniform(rng), uniform(rng));
  c.shape = c.shape.colwise() - c.shape.rowwise().mean();
  for (int i = 0; i < 2; ++i) {
    const Eigen::Quaterniond q = Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized();
    const Eigen::Vector3d t = 500.0 * Eigen::Vector3d(uniform(rng), uniform(rng), uniform(rng));
    c.row[i].assign(3 * static_cast<std::size_t>(c.markers), 1e6);  // the other markers: far away
    for (int k = 0; k < K; ++k) {
      const Eigen::Vector3d x = q * c.shape.col(k) + t + sd * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
      for (int a = 0; a < 3; ++a) c.row[i][3 * c.index[k] + a] = x[a];
    }
  }
  return c;
}

// The two frames in lanes, and each alone with plain doubles.
struct Fits {
  F64x2 cb2[3], R2[9], unit2[4];
  bool ok2[2];
  std::vector<F64x2> lab2;
  double cb1[2][3], R1[2][9], unit1[2][4];
  bool ok1[2][2];
  std::vector<double> lab1[2];
  bool fitted2 = false, fitted1[2] = {false, false};
};

Fits fitBoth(const Case& c, const qk::CentredShape& shape, bool testVisible, bool fast = true) {
  Fits r;
  r.lab2.resize(3 * static_cast<std::size_t>(c.K));
  const double* rows2[2] = {c.row[0].data(), c.row[1].data()};
  r.fitted2 = qk::fitFrames(shape, c.index.data(), rows2, r.lab2.data(), r.cb2, r.R2, r.ok2, testVisible, fast, r.unit2);
  for (int i = 0; i < 2; ++i) {
    r.lab1[i].resize(3 * static_cast<std::size_t>(c.K));
    const double* rows1[1] = {c.row[i].data()};
    r.fitted1[i] = qk::fitFrames(shape, c.index.data(), rows1, r.lab1[i].data(), r.cb1[i], r.R1[i], r.ok1[i], testVisible, fast,
                                 r.unit1[i]);
  }
  return r;
}

double lane(F64x2 v, int i) { return i ? v.lane1() : v.lane0(); }

}  // namespace

TEST(QcpKernels, LanesGiveTheScalarPathsBitsAndTheLeastSquaresPose) {
  std::mt19937_64 rng(20261225);
  for (int trial = 0; trial < 400; ++trial) {
    const int K = 3 + trial % 6;
    const double sd = 0.5 * (trial % 4);  // mm; a quarter of the cases noise-free
    const Case c = randomCase(rng, K, sd);
    qk::CentredShape shape(K);
    shape.set(c.shape);
    const Fits r = fitBoth(c, shape, true);
    ASSERT_TRUE(r.fitted2 && r.fitted1[0] && r.fitted1[1]);
    for (int i = 0; i < 2; ++i) {
      SCOPED_TRACE(::testing::Message() << "case " << trial << " lane " << i);
      ASSERT_TRUE(r.ok1[i][0]);
      EXPECT_EQ(r.ok2[i], r.ok1[i][0]);
      for (int a = 0; a < 3; ++a) EXPECT_TRUE(sameBits(lane(r.cb2[a], i), r.cb1[i][a]));
      for (int e = 0; e < 9; ++e) EXPECT_TRUE(sameBits(lane(r.R2[e], i), r.R1[i][e])) << "R[" << e << "]";
      for (int e = 0; e < 4; ++e) EXPECT_TRUE(sameBits(lane(r.unit2[e], i), r.unit1[i][e])) << "unit[" << e << "]";
      for (int e = 0; e < 3 * K; ++e) EXPECT_TRUE(sameBits(lane(r.lab2[e], i), r.lab1[i][e]));

      // The scalar path's pose against umeyama on the same markers (the reference).
      Eigen::Matrix3Xd lab(3, K);
      for (int k = 0; k < K; ++k) lab.col(k) = Eigen::Vector3d(r.lab1[i][3 * k], r.lab1[i][3 * k + 1], r.lab1[i][3 * k + 2]);
      Eigen::Matrix3d Ru;
      Eigen::Vector3d tu;
      umeyamaRotation(c.shape, lab, Ru, tu);
      Eigen::Matrix3Xd labN(3, K);
      Eigen::Matrix3d R;
      Eigen::Vector3d t;
      double R1[9];
      std::memcpy(R1, r.R1[i], sizeof R1);
      qk::lanePose(R1, r.cb1[i], r.lab1[i].data(), true, 0, shape, c.shape, labN, R, t);
      // (QCP's Newton iteration stops at a relative step of 1e-13; tests/native/rigid_fit_test.cpp.)
      EXPECT_LT((R - Ru).cwiseAbs().maxCoeff(), 1e-9);
      EXPECT_LT((t - tu).cwiseAbs().maxCoeff(), 1e-6);
      const Eigen::Quaterniond q(r.unit1[i][0], r.unit1[i][1], r.unit1[i][2], r.unit1[i][3]);
      EXPECT_NEAR(q.norm(), 1.0, 1e-14);
      EXPECT_LT((q.toRotationMatrix() - R).cwiseAbs().maxCoeff(), 1e-14);

      // The lane pose of the two-frame fit is the scalar one.
      F64x2 R2[9];
      std::memcpy(R2, r.R2, sizeof R2);
      Eigen::Matrix3d Rl;
      Eigen::Vector3d tl;
      qk::lanePose(R2, r.cb2, r.lab2.data(), true, i, shape, c.shape, labN, Rl, tl);
      for (int e = 0; e < 9; ++e) EXPECT_TRUE(sameBits(Rl(e / 3, e % 3), R(e / 3, e % 3)));
      for (int a = 0; a < 3; ++a) EXPECT_TRUE(sameBits(tl[a], t[a]));
    }

    // Residuals: in each lane the scalar path's sum of squares, largest and its marker, and
    // these are the residuals of the pose, computed plainly.
    F64x2 ss2, worst2, worstK2;
    qk::fitResiduals(r.R2, r.cb2, r.lab2.data(), shape, ss2, worst2, worstK2);
    for (int i = 0; i < 2; ++i) {
      double ss, worst, worstK;
      qk::fitResiduals(r.R1[i], r.cb1[i], r.lab1[i].data(), shape, ss, worst, worstK);
      EXPECT_TRUE(sameBits(lane(ss2, i), ss));
      EXPECT_TRUE(sameBits(lane(worst2, i), worst));
      EXPECT_TRUE(sameBits(lane(worstK2, i), worstK));
      Eigen::Matrix3d R;
      for (int e = 0; e < 9; ++e) R(e / 3, e % 3) = r.R1[i][e];
      const Eigen::Vector3d cb(r.cb1[i][0], r.cb1[i][1], r.cb1[i][2]);
      double plainSs = 0, plainWorst = -1;
      int plainK = -1;
      for (int k = 0; k < K; ++k) {
        const Eigen::Vector3d b(r.lab1[i][3 * k], r.lab1[i][3 * k + 1], r.lab1[i][3 * k + 2]);
        const double r2 = (R * (c.shape.col(k) - shape.mean) - (b - cb)).squaredNorm();
        plainSs += r2;
        if (r2 > plainWorst) { plainWorst = r2; plainK = k; }
      }
      EXPECT_NEAR(ss, plainSs, 1e-9 * (1.0 + plainSs));
      EXPECT_NEAR(worst, plainWorst, 1e-9 * (1.0 + plainWorst));
      if (plainWorst > 1e-6) {
        EXPECT_EQ(static_cast<int>(worstK), plainK);
      }
    }

    // Local coordinates (one Procrustes pass): the lanes' sums where kept are the scalar sums.
    const bool keep0 = trial % 3 != 1, keep1 = trial % 3 != 2;
    std::vector<F64x2> sums2(3 * static_cast<std::size_t>(K), F64x2::splat(0.0));
    F64x2 far2;
    qk::localCoordinates(r.R2, r.cb2, r.lab2.data(), shape, c.shape,
                         lanes::notEqual(F64x2::of(keep0, keep1), F64x2::splat(0.0)), far2, sums2.data());
    for (int i = 0; i < 2; ++i) {
      std::vector<double> sums1(3 * static_cast<std::size_t>(K), 0.0);
      double far1;
      qk::localCoordinates(r.R1[i], r.cb1[i], r.lab1[i].data(), shape, c.shape, i ? keep1 : keep0, far1, sums1.data());
      EXPECT_TRUE(sameBits(lane(far2, i), far1));
      for (int e = 0; e < 3 * K; ++e) EXPECT_TRUE(sameBits(lane(sums2[e], i), sums1[e]));
      // The local coordinates are the lab markers mapped back by the pose: the shape, up to the
      // noise (exactly, to rounding, without it); a frame not kept adds nothing.
      for (int k = 0; k < K; ++k)
        for (int a = 0; a < 3; ++a)
          EXPECT_NEAR(sums1[3 * k + a], (i ? keep1 : keep0) ? c.shape(a, k) : 0.0, 1e-9 + 8.0 * sd);
    }
  }
}

TEST(QcpKernels, AMissingMarkerInEitherLaneEndsTheFastPath) {
  std::mt19937_64 rng(7);
  for (int i = 0; i < 2; ++i) {
    Case c = randomCase(rng, 4, 0.3);
    c.row[i][3 * c.index[2] + 1] = std::numeric_limits<double>::quiet_NaN();
    qk::CentredShape shape(4);
    shape.set(c.shape);
    const Fits r = fitBoth(c, shape, true);
    EXPECT_FALSE(r.fitted2);
    EXPECT_FALSE(r.fitted1[i]);
    EXPECT_TRUE(r.fitted1[1 - i]);
    // Without the test (the shape passes, whose frames are full) the kernel fits regardless.
    EXPECT_TRUE(fitBoth(c, shape, false).fitted2);
  }
}

TEST(QcpKernels, TheUmeyamaFallbackWritesOnlyItsLane) {
  std::mt19937_64 rng(11);
  const Case c = randomCase(rng, 5, 0.5);
  qk::CentredShape shape(5);
  shape.set(c.shape);
  // fastRotation off: QCP is not asked, every lane falls back.
  const Fits r = fitBoth(c, shape, false, false);
  ASSERT_TRUE(r.fitted2);
  EXPECT_FALSE(r.ok2[0] || r.ok2[1]);
  F64x2 R2[9];
  for (int e = 0; e < 9; ++e) R2[e] = F64x2::of(100.0 + e, 200.0 + e);
  Eigen::Matrix3Xd labN(3, 5);
  for (int i = 0; i < 2; ++i) {
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
    qk::lanePose(R2, r.cb2, r.lab2.data(), false, i, shape, c.shape, labN, R, t);
    Eigen::Matrix3Xd lab(3, 5);
    for (int k = 0; k < 5; ++k) lab.col(k) = Eigen::Vector3d(lane(r.lab2[3 * k], i), lane(r.lab2[3 * k + 1], i), lane(r.lab2[3 * k + 2], i));
    Eigen::Matrix3d Ru;
    Eigen::Vector3d tu;
    umeyamaRotation(c.shape, lab, Ru, tu);
    EXPECT_EQ(R, Ru);
    EXPECT_EQ(t, tu);
    for (int e = 0; e < 9; ++e) {
      EXPECT_TRUE(sameBits(lane(R2[e], i), Ru(e / 3, e % 3)));
      if (i == 0) {
        EXPECT_EQ(R2[e].lane1(), 200.0 + e);  // lane 1 untouched until its turn
      }
    }
  }
}
