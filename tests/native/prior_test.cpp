// analysis/prior.h: the ISB pelvis frame on known geometry (any pose in the lab), Harrington
// 2007's coefficients, the two sides mirroring each other, and the landmarks found by label.
#include "analysis/prior.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "eigen_near.h"

using namespace jointfit;
using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

// A pelvis posed in the lab by (R0, o): landmarks given in its own ISB frame.
struct PosedPelvis {
  Matrix3d R0;
  Vector3d o;
  Vector3d lab(const Vector3d& local) const { return o + R0 * local; }
};

PosedPelvis somePose() {
  PosedPelvis p;
  p.R0 = (Eigen::AngleAxisd(0.7, Vector3d(0.2, 1.0, -0.4).normalized()) *
          Eigen::AngleAxisd(-0.3, Vector3d::UnitX())).toRotationMatrix();
  p.o = Vector3d(312.0, -87.5, 941.0);
  return p;
}

}  // namespace

TEST(PelvisFrame, KnownGeometryInAnyPose) {
  const PosedPelvis P = somePose();
  const double w = 250.0, d = 160.0;
  // ASIS at +-w/2 on Z, PSIS at -d on X, 45 mm either side.
  const PelvisFrame f = pelvisFrame(P.lab({0, 0, w / 2}), P.lab({0, 0, -w / 2}), P.lab({-d, 0, 45}), P.lab({-d, 0, -45}));
  ASSERT_TRUE(f.ok);
  EXPECT_EIGEN_NEAR(f.R, P.R0, 1e-12);
  EXPECT_EIGEN_NEAR(f.origin, P.o, 1e-9);
  EXPECT_NEAR(f.widthMm, w, 1e-9);
  EXPECT_NEAR(f.depthMm, d, 1e-9);
  EXPECT_EIGEN_NEAR(f.toLocal(P.lab({1, 2, 3})), Vector3d(1, 2, 3), 1e-9);
}

TEST(PelvisFrame, XIsInTheAsisPsisPlaneAndOrthogonalToZ) {
  const PosedPelvis P = somePose();
  // PSIS midpoint 40 mm superior of the ASIS line's level and 10 mm to the right: X tilts in the
  // plane, Z stays along the ASIS line; the depth is the full 3-D distance (Harrington's PD).
  const Vector3d mid(-150, 40, 10);
  const PelvisFrame f = pelvisFrame(P.lab({0, 0, 120}), P.lab({0, 0, -120}), P.lab(mid + Vector3d(0, 0, 40)),
                                    P.lab(mid - Vector3d(0, 0, 40)));
  ASSERT_TRUE(f.ok);
  EXPECT_EIGEN_NEAR(f.R.transpose() * f.R, Matrix3d::Identity(), 1e-12);
  EXPECT_NEAR(f.R.determinant(), 1.0, 1e-12);
  EXPECT_EIGEN_NEAR(f.R.col(2), P.R0.col(2), 1e-12);
  const Vector3d xExpected = P.R0 * Vector3d(150, -40, 0).normalized();
  EXPECT_EIGEN_NEAR(f.R.col(0), xExpected, 1e-12);
  EXPECT_NEAR(f.depthMm, mid.norm(), 1e-9);
  // X points from the PSIS midpoint to the ASIS midpoint: the PSIS midpoint lies on -X.
  EXPECT_NEAR(f.toLocal(P.lab(mid)).y(), 0.0, 1e-9);
  EXPECT_LT(f.toLocal(P.lab(mid)).x(), 0.0);
}

TEST(PelvisFrame, SacrumForBothPsisAndDegenerateInputs) {
  const PosedPelvis P = somePose();
  const PelvisFrame both = pelvisFrame(P.lab({0, 0, 125}), P.lab({0, 0, -125}), P.lab({-160, 0, 40}), P.lab({-160, 0, -40}));
  const PelvisFrame sacr = pelvisFrame(P.lab({0, 0, 125}), P.lab({0, 0, -125}), P.lab({-160, 0, 0}), P.lab({-160, 0, 0}));
  ASSERT_TRUE(sacr.ok);
  EXPECT_EIGEN_NEAR(sacr.R, both.R, 1e-12);
  EXPECT_NEAR(sacr.depthMm, both.depthMm, 1e-9);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(pelvisFrame(P.lab({0, 0, 0}), P.lab({0, 0, 0}), P.lab({-160, 0, 0}), P.lab({-160, 0, 0})).ok);
  EXPECT_FALSE(pelvisFrame(P.lab({0, 0, 125}), P.lab({0, 0, -125}), P.lab({0, 0, 40}), P.lab({0, 0, -40})).ok);
  EXPECT_FALSE(pelvisFrame(Vector3d(nan, 0, 0), P.lab({0, 0, -125}), P.lab({-160, 0, 0}), P.lab({-160, 0, 0})).ok);
}

TEST(Harrington, Coefficients) {
  PelvisFrame f;
  f.ok = true;
  f.widthMm = 250.0;
  f.depthMm = 160.0;
  // X = -0.24 PD - 9.9, Y = -0.30 PW - 10.9, Z = 0.33 PW + 7.3 (right).
  EXPECT_EIGEN_NEAR(harringtonHipCentre(f, Side::Right), Vector3d(-48.3, -85.9, 89.8), 1e-9);
  EXPECT_EIGEN_NEAR(harringtonHipCentre(f, Side::Left), Vector3d(-48.3, -85.9, -89.8), 1e-9);
  f.widthMm = 200.0;
  f.depthMm = 100.0;
  EXPECT_EIGEN_NEAR(harringtonHipCentre(f, Side::Right), Vector3d(-33.9, -70.9, 73.3), 1e-9);
  EXPECT_FALSE(harringtonHipCentre(f, Side::Unknown).allFinite());
}

TEST(Harrington, SidesMirrorEachOtherInTheLab) {
  const PosedPelvis P = somePose();
  const Vector3d rasi = P.lab({3, 1, 127}), lasi = P.lab({-2, -1, -121}), rpsi = P.lab({-158, 30, 42}),
                 lpsi = P.lab({-163, 28, -37});
  const PelvisFrame f = pelvisFrame(rasi, lasi, rpsi, lpsi);
  ASSERT_TRUE(f.ok);
  const Vector3d right = f.toLab(harringtonHipCentre(f, Side::Right)), left = f.toLab(harringtonHipCentre(f, Side::Left));
  // Mirror through the pelvis' sagittal plane (normal Z through the origin): one onto the other.
  const Vector3d n = f.R.col(2);
  const Vector3d mirroredRight = right - 2.0 * n.dot(right - f.origin) * n;
  EXPECT_EIGEN_NEAR(mirroredRight, left, 1e-9);
  // A mirrored pelvis (lab mirror, labels swapped) gives the mirrored hip of the other side.
  const Vector3d m(0.3, -0.8, 0.52);
  const Vector3d mn = m.normalized(), c(10, 20, 30);
  auto mirror = [&](const Vector3d& x) { return Vector3d(x - 2.0 * mn.dot(x - c) * mn); };
  const PelvisFrame g = pelvisFrame(mirror(lasi), mirror(rasi), mirror(lpsi), mirror(rpsi));
  ASSERT_TRUE(g.ok);
  EXPECT_EIGEN_NEAR(g.toLab(harringtonHipCentre(g, Side::Left)), mirror(right), 1e-9);
  EXPECT_EIGEN_NEAR(g.toLab(harringtonHipCentre(g, Side::Right)), mirror(left), 1e-9);
  // The centre is inferior, posterior and lateral of the ASIS midpoint on its own side.
  const Vector3d local = harringtonHipCentre(f, Side::Right);
  EXPECT_LT(local.x(), 0);
  EXPECT_LT(local.y(), 0);
  EXPECT_GT(local.z(), 0);
  EXPECT_LT(local.z(), f.widthMm / 2);  // medial of the ASIS
}

TEST(PelvisLandmarks, FoundByLabel) {
  Trial t;
  t.labels = {"RTHI", "Sub:LASI", "RASI", "R_PSIS", "LPSI", "SACR", "LKNE"};
  t.markers = static_cast<int>(t.labels.size());
  t.frames = 1;
  t.xyz.assign(static_cast<std::size_t>(t.markers) * 3, 0.0);
  PelvisLandmarks l = findPelvisLandmarks(t);
  EXPECT_EQ(l.rasi, 2);
  EXPECT_EQ(l.lasi, 1);
  EXPECT_EQ(l.rpsi, 3);
  EXPECT_EQ(l.lpsi, 4);
  EXPECT_EQ(l.sacr, 5);
  EXPECT_TRUE(l.ok());
  EXPECT_TRUE(l.bothPsis());
  t.labels = {"LEFTASIS", "RIGHTASIS", "SACRUM", "RKNE"};
  t.markers = 4;
  t.xyz.assign(12, 0.0);
  l = findPelvisLandmarks(t);
  EXPECT_EQ(l.lasi, 0);
  EXPECT_EQ(l.rasi, 1);
  EXPECT_EQ(l.sacr, 2);
  EXPECT_EQ(l.rpsi, -1);
  EXPECT_TRUE(l.ok());
  EXPECT_FALSE(l.bothPsis());
  t.labels = {"RASI", "RPSI", "LPSI", "RKNE"};
  l = findPelvisLandmarks(t);
  EXPECT_EQ(l.lasi, -1);
  EXPECT_FALSE(l.ok());
}

TEST(PelvisLandmarks, FrameAtUsesThePsisElseTheSacrum) {
  const PosedPelvis P = somePose();
  Trial t;
  t.labels = {"RASI", "LASI", "RPSI", "LPSI", "SACR"};
  t.markers = 5;
  t.frames = 2;
  const Vector3d pts[5] = {P.lab({0, 0, 125}), P.lab({0, 0, -125}), P.lab({-160, 0, 40}), P.lab({-160, 0, -40}),
                           P.lab({-170, 0, 0})};
  for (int f = 0; f < 2; ++f)
    for (int m = 0; m < 5; ++m)
      for (int k = 0; k < 3; ++k) t.xyz.push_back(pts[m][k]);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int k = 0; k < 3; ++k) t.xyz[(1 * 5 + 3) * 3 + k] = nan;  // LPSI missing in frame 1
  const PelvisLandmarks l = findPelvisLandmarks(t);
  const PelvisFrame f0 = pelvisFrameAt(t, l, 0), f1 = pelvisFrameAt(t, l, 1);
  ASSERT_TRUE(f0.ok);
  ASSERT_TRUE(f1.ok);
  EXPECT_NEAR(f0.depthMm, 160.0, 1e-9);
  EXPECT_NEAR(f1.depthMm, 170.0, 1e-9);  // the sacrum stands in
  EXPECT_EIGEN_NEAR(f1.R, P.R0, 1e-12);
  EXPECT_FALSE(pelvisFrameAt(t, l, 2).ok);
}

// Two hip centres against each other and the regression in a static trial's pelvis frame: placed
// exactly at Harrington's prediction they are mirror images (0 mm) and 0 mm from it, in any pose;
// moving the left one by a known vector moves both figures by its length.
TEST(HipCentreCheck, MirrorAndRegressionDistancesOfPlacedCentres) {
  const PosedPelvis P = somePose();
  const double w = 240.0, d = 150.0;
  const Vector3d rasi(0, 0, w / 2), lasi(0, 0, -w / 2), rpsi(-d, 0, 40), lpsi(-d, 0, -40);
  const PelvisFrame local = pelvisFrame(rasi, lasi, rpsi, lpsi);
  ASSERT_TRUE(local.ok);
  const Vector3d hr = harringtonHipCentre(local, Side::Right), hl = harringtonHipCentre(local, Side::Left);
  auto makeTrial = [&](const Vector3d& shiftLeft) {
    Trial t;
    t.frames = 5;
    t.labels = {"RASI", "LASI", "RPSI", "LPSI", "RHJC", "LHJC"};
    t.markers = 6;
    const std::vector<Vector3d> pts{rasi, lasi, rpsi, lpsi, hr, hl + shiftLeft};
    for (int f = 0; f < t.frames; ++f) {
      PosedPelvis Q = P;
      Q.o += Vector3d(3.0 * f, -2.0 * f, 1.0 * f);  // a little sway: the frame follows it
      for (const Vector3d& x : pts) {
        const Vector3d y = Q.lab(x);
        t.xyz.insert(t.xyz.end(), {y.x(), y.y(), y.z()});
      }
    }
    return t;
  };
  const HipCentreCheck exact = checkHipCentres(makeTrial(Vector3d::Zero()), 4, 5);
  ASSERT_TRUE(exact.ok) << exact.message;
  EXPECT_EQ(exact.frames, 5);
  EXPECT_NEAR(exact.mirrorMm, 0.0, 1e-9);
  EXPECT_NEAR(exact.rightFromPredictionMm, 0.0, 1e-9);
  EXPECT_NEAR(exact.leftFromPredictionMm, 0.0, 1e-9);
  EXPECT_NEAR(exact.right.z(), 0.33 * w + 7.3, 1e-9);
  const HipCentreCheck moved = checkHipCentres(makeTrial(Vector3d(3, 4, 12)), 4, 5);
  ASSERT_TRUE(moved.ok);
  EXPECT_NEAR(moved.mirrorMm, 13.0, 1e-9);  // |(3, 4, -12)|
  EXPECT_NEAR(moved.leftFromPredictionMm, 13.0, 1e-9);
  EXPECT_NEAR(moved.rightFromPredictionMm, 0.0, 1e-9);
  // Missing pieces are said, not guessed.
  EXPECT_FALSE(checkHipCentres(makeTrial(Vector3d::Zero()), 4, -1).ok);
  Trial noPelvis = makeTrial(Vector3d::Zero());
  noPelvis.labels = {"A", "B", "C", "D", "RHJC", "LHJC"};
  const HipCentreCheck none = checkHipCentres(noPelvis, 4, 5);
  EXPECT_FALSE(none.ok);
  EXPECT_NE(none.message.find("pelvis landmarks"), std::string::npos);
}
