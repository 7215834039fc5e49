#include <Eigen/Geometry>
#include <cmath>
#include <cstring>

#include "eigen_near.h"
#include "estimators/method_registry.h"
#include "util/rng.h"
#include "joint_test_support.h"

using namespace jointfit;
using namespace jointfit_test;

TEST(Sara, RecoversKnownAxisWhenBothSegmentsMove) {
  const auto s = makeSynthetic(SyntheticOptions{});
  const Fixture fx_data = fixture(s);
  const JointData& data = fx_data.data;
  const Result r = sara(data, allFrames(data));
  ASSERT_TRUE(r.ok()) << r.message;
  const AxisError e = axisError(r, fx_data);
  EXPECT_LT(e.angleDeg, 1e-7);
  EXPECT_LT(e.distanceMm, 1e-7);
  EXPECT_EQ(r.singularValues.size(), 6);
  // Normal equations resolve sigma6 only down to sqrt(eps) * sigma1; the stacked SVD fully.
  EXPECT_LT(r.singularValues[5], 1e-7 * r.singularValues[0]);
  EstimateOptions svd;
  svd.stackedSvd = true;
  const Result rs = sara(data, allFrames(data), svd);
  EXPECT_LT(rs.singularValues[5], 1e-12 * rs.singularValues[0]);
  EXPECT_LT(r.residualRmsMm, 1e-8);
  EXPECT_LT(r.axisMismatchDeg, 1e-6);
}

TEST(Sara, ReportsThePointNearestTheJointNotTheLabOrigin) {
  const auto s = makeSynthetic(SyntheticOptions{});
  const Fixture fx_data = fixture(s);
  const JointData& data = fx_data.data;
  const Result r = sara(data, allFrames(data));
  ASSERT_TRUE(r.ok());
  // The synthetic joint centre is on the axis, midway-ish between the clusters: the reported
  // point must be the axis point nearest the clusters' midpoint, within the clusters' span.
  const Eigen::Vector3d expected = nearestOnLine(r.axisRef.point, r.axisRef.direction, data.jointRef);
  EXPECT_EIGEN_NEAR(r.axisRef.point, expected, 1e-9);
  EXPECT_LT((data.R[0] * r.axisRef.point + data.t[0] - s.centreLab[0]).norm(), 2.0);
}

TEST(Sara, StaysAccurateWithNoiseAndGaps) {
  SyntheticOptions o;
  o.noiseSdMm = 1.0;
  o.gapFraction = 0.1;
  const auto s = makeSynthetic(o);
  const Fixture fx_data = fixture(s);
  const JointData& data = fx_data.data;
  const Result r = sara(data, allFrames(data));
  ASSERT_TRUE(r.ok()) << r.message;
  const AxisError e = axisError(r, fx_data);
  EXPECT_LT(e.angleDeg, 2.0);
  EXPECT_LT(e.distanceMm, 3.0);
}

TEST(Sara, NormalEquationsAgreeWithStackedSvdOnIllConditionedMotion) {
  // Half a degree of rotation: sigma5 / sigma1 is tiny, the normal matrix squares it.
  SyntheticOptions o;
  o.romDeg = 0.5;
  o.noiseSdMm = 0.01;
  const auto s = makeSynthetic(o);
  const Fixture fx_data = fixture(s);
  const JointData& data = fx_data.data;
  EstimateOptions svd;
  svd.stackedSvd = true;
  const Result a = sara(data, allFrames(data));
  const Result b = sara(data, allFrames(data), svd);
  ASSERT_TRUE(a.ok()) << a.message;
  ASSERT_TRUE(b.ok()) << b.message;
  EXPECT_LT(lineAngleDeg(a.axisRef.direction, b.axisRef.direction), 1e-6);
  EXPECT_EIGEN_NEAR(a.axisRef.point, b.axisRef.point, 1e-5);
  EXPECT_EIGEN_NEAR(a.singularValues, b.singularValues, 1e-8 * a.singularValues[0]);
}

TEST(Att, EqualsSaraOnTheSamePoses) {
  SyntheticOptions o;
  o.noiseSdMm = 1.5;
  o.romDeg = 25;
  const auto s = makeSynthetic(o);
  const Fixture fx_data = fixture(s);
  const JointData& data = fx_data.data;
  const Result a = sara(data, allFrames(data));
  const Result b = att(data, allFrames(data));
  ASSERT_TRUE(a.ok());
  ASSERT_TRUE(b.ok());
  EXPECT_EIGEN_NEAR(a.axisRef.direction, b.axisRef.direction, 1e-9);
  EXPECT_EIGEN_NEAR(a.axisRef.point, b.axisRef.point, 1e-9);
  EXPECT_EIGEN_NEAR(a.axisMov.direction, b.axisMov.direction, 1e-9);
  EXPECT_EIGEN_NEAR(a.axisMov.point, b.axisMov.point, 1e-9);
  EXPECT_EIGEN_NEAR(a.singularValues, b.singularValues, 1e-9);
}

TEST(Sara, MovesWithAGlobalRigidTransformOfTheData) {
  SyntheticOptions o;
  o.noiseSdMm = 1.0;
  const auto s = makeSynthetic(o);
  const Eigen::Matrix3d G = Eigen::AngleAxisd(1.1, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  const Eigen::Vector3d g(1500, -300, 42);
  Synthetic moved = s;
  moved.trial = transformed(s.trial, G, g);
  const JointData d1 = jointData(s), d2 = jointData(moved);
  const Result a = sara(d1, allFrames(d1)), b = sara(d2, allFrames(d2));
  ASSERT_TRUE(a.ok());
  ASSERT_TRUE(b.ok());
  for (int i : {0, 57, 199}) {
    const Line la = labAxisAt(a, d1, i, 0.5 * (d1.t[i] + d1.d[i]));
    const Line lb = labAxisAt(b, d2, i, 0.5 * (d2.t[i] + d2.d[i]));
    EXPECT_LT(lineAngleDeg(G * la.direction, lb.direction), 1e-8);
    EXPECT_EIGEN_NEAR(Eigen::Vector3d(G * la.point + g), lb.point, 1e-6);
  }
}

TEST(Sara, SwappingReferenceAndMovingGivesTheSameLabAxis) {
  SyntheticOptions o;
  o.noiseSdMm = 1.0;
  const auto s = makeSynthetic(o);
  const JointData d1 = jointData(s), d2 = jointData(s, true);
  const Result a = sara(d1, allFrames(d1)), b = sara(d2, allFrames(d2));
  ASSERT_TRUE(a.ok());
  ASSERT_TRUE(b.ok());
  // Reference and moving local axes swap roles exactly.
  EXPECT_EIGEN_NEAR(a.axisRef.point, b.axisMov.point, 1e-8);
  EXPECT_LT(lineAngleDeg(a.axisRef.direction, b.axisMov.direction), 1e-8);
  EXPECT_EIGEN_NEAR(a.singularValues, b.singularValues, 1e-8);
  const Line la = labAxisAt(a, d1, 10, 0.5 * (d1.t[10] + d1.d[10]));
  const Eigen::Vector3d lbDir = d2.S[10] * b.axisMov.direction;
  const Eigen::Vector3d lbPoint = d2.S[10] * b.axisMov.point + d2.d[10];
  EXPECT_LT(lineAngleDeg(la.direction, lbDir), 0.5);
  EXPECT_LT(((lbPoint - la.point) - la.direction * la.direction.dot(lbPoint - la.point)).norm(), 1.0);
}

TEST(Sara, DegenerateMotionGivesSpecificStatusesNeverNaN) {
  SyntheticOptions still;
  still.romDeg = 0.0;
  still.globalRotationDeg = 0.0;
  const auto s0 = makeSynthetic(still);
  const Fixture fx_d0 = fixture(s0);
  const JointData& d0 = fx_d0.data;
  const Result noRot = sara(d0, allFrames(d0));
  EXPECT_EQ(noRot.status, Status::NoRotation);
  EXPECT_TRUE(noRot.axisRef.point.allFinite());
  EXPECT_EQ(sara(d0, {0}).status, Status::TooFewFrames);
  EXPECT_EQ(sara(d0, {}).status, Status::TooFewFrames);
  EXPECT_EQ(att(d0, allFrames(d0)).status, Status::NoRotation);
  // Rotation about several axes: a hinge method must refuse it (the hinge-or-ball reading,
  // applied by estimate() to every axis method).
  SyntheticOptions ball;
  ball.ball = true;
  ball.romDeg = 40;
  const auto sb = makeSynthetic(ball);
  const Fixture fx_db = fixture(sb);
  const JointData& db = fx_db.data;
  const Result nh = estimate(Method::Sara, db);
  EXPECT_EQ(nh.status, Status::NotHinge) << nh.message;
  EXPECT_FALSE(nh.message.empty());
}

TEST(Score, RecoversKnownCentreOfABallJoint) {
  SyntheticOptions o;
  o.ball = true;
  o.romDeg = 40;
  const auto s = makeSynthetic(o);
  const Fixture fx_data = fixture(s);
  const JointData& data = fx_data.data;
  const Result r = score(data, allFrames(data));
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_LT(centreError(r, fx_data), 1e-7);
  EXPECT_LT(r.residualRmsMm, 1e-8);
  o.noiseSdMm = 1.0;
  o.gapFraction = 0.1;
  const auto sn = makeSynthetic(o);
  const Fixture fx_dn = fixture(sn);
  const JointData& dn = fx_dn.data;
  const Result rn = score(dn, allFrames(dn));
  ASSERT_TRUE(rn.ok());
  EXPECT_LT(centreError(rn, fx_dn), 3.0);
}

TEST(Score, RefusesAPureHingeAsIllConditioned) {
  const auto s = makeSynthetic(SyntheticOptions{});
  const Fixture fx_data = fixture(s);
  const JointData& data = fx_data.data;
  EXPECT_EQ(score(data, allFrames(data)).status, Status::IllConditioned);
}

// EstimateOptions::residuals = false (the bootstrap's resamples, the expected error's virtual
// trials, the grid): the residual passes are skipped, every axis and centre keeps its bits, and
// the figures not computed are NaN, not a plausible 0.
TEST(Residuals, SkippingThemKeepsEveryAxisAndCentreBitForBitAndLeavesTheFiguresNaN) {
  auto same = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::memcmp(a.data(), b.data(), sizeof(double) * 3) == 0;
  };
  EstimateOptions with, without;
  without.residuals = false;
  SyntheticOptions ho;
  ho.noiseSdMm = 1.0;
  ho.gapFraction = 0.1;
  const Fixture hinge = fixture(makeSynthetic(ho));
  for (Method m : {Method::Sara, Method::Att, Method::SchwartzMean, Method::SchwartzMedian, Method::SchwartzMode}) {
    const Result a = runMethod(m, hinge.data, allFrames(hinge.data), with);
    const Result b = runMethod(m, hinge.data, allFrames(hinge.data), without);
    ASSERT_TRUE(a.ok() && b.ok()) << methodName(m);
    EXPECT_TRUE(same(a.axisRef.point, b.axisRef.point) && same(a.axisRef.direction, b.axisRef.direction) &&
                same(a.axisMov.point, b.axisMov.point) && same(a.axisMov.direction, b.axisMov.direction))
        << methodName(m);
    EXPECT_GT(a.residualRmsMm, 0.1) << methodName(m);  // 1 mm noise
    EXPECT_TRUE(std::isnan(b.residualRmsMm)) << methodName(m);
    if (m == Method::Sara || m == Method::Att) {
      EXPECT_GT(a.axisMismatchDeg, 0.0);
      EXPECT_TRUE(std::isnan(b.axisMismatchDeg)) << methodName(m);
    }
  }
  SyntheticOptions bo = ho;
  bo.ball = true;
  bo.romDeg = 40;
  const Fixture ball = fixture(makeSynthetic(bo));
  const Result a = runMethod(Method::Score, ball.data, allFrames(ball.data), with);
  const Result b = runMethod(Method::Score, ball.data, allFrames(ball.data), without);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_TRUE(same(a.centreRef, b.centreRef) && same(a.centreMov, b.centreMov));
  EXPECT_GT(a.residualRmsMm, 0.1);
  EXPECT_TRUE(std::isnan(b.residualRmsMm));
}

// The bootstrap's path: the normal equations' terms formed once and summed per selection give the
// bits of forming them per selection, and so SARA's and SCoRE's results.
TEST(NormalEquationTerms, SummedOverASelectionGiveTheBitsOfTheDirectSums) {
  SyntheticOptions ho;
  ho.noiseSdMm = 1.0;
  ho.gapFraction = 0.1;
  const Fixture hinge = fixture(makeSynthetic(ho));
  const JointData& data = hinge.data;
  const NormalEquationTerms terms = normalEquationTerms(data);
  ASSERT_EQ(static_cast<int>(terms.RtS.size()), data.size());
  Rng rng(5);
  std::vector<int> sel(static_cast<std::size_t>(data.size()));
  for (int& i : sel) i = static_cast<int>(rng.below(static_cast<std::uint32_t>(data.size())));  // with repeats
  const NormalEquations a = normalEquations(data, sel), b = normalEquations(terms, sel);
  EXPECT_EQ(std::memcmp(a.N.data(), b.N.data(), sizeof(double) * 36), 0);
  EXPECT_EQ(std::memcmp(a.g.data(), b.g.data(), sizeof(double) * 6), 0);
  EstimateOptions o;
  o.residuals = false;
  const Result ra = sara(data, sel, o), rb = sara(data, sel, terms, o);
  ASSERT_TRUE(ra.ok() && rb.ok());
  EXPECT_EQ(std::memcmp(ra.axisRef.point.data(), rb.axisRef.point.data(), sizeof(double) * 3), 0);
  EXPECT_EQ(std::memcmp(ra.axisRef.direction.data(), rb.axisRef.direction.data(), sizeof(double) * 3), 0);
  EXPECT_EQ(std::memcmp(ra.singularValues.data(), rb.singularValues.data(), sizeof(double) * 6), 0);
  // A different selection sums different terms (the test would pass on a constant otherwise).
  std::vector<int> half(sel.begin(), sel.begin() + static_cast<std::ptrdiff_t>(sel.size() / 2));
  EXPECT_NE(normalEquations(terms, half).g[0], b.g[0]);
  EXPECT_EQ(sara(data, {0}, terms, o).status, Status::TooFewFrames);
  SyntheticOptions bo = ho;
  bo.ball = true;
  bo.romDeg = 40;
  const Fixture ball = fixture(makeSynthetic(bo));
  const NormalEquationTerms bt = normalEquationTerms(ball.data);
  const std::vector<int> all = allFrames(ball.data);
  const Result sa = score(ball.data, all, o), sb = score(ball.data, all, bt, o);
  ASSERT_TRUE(sa.ok() && sb.ok());
  EXPECT_EQ(std::memcmp(sa.centreRef.data(), sb.centreRef.data(), sizeof(double) * 3), 0);
  EXPECT_EQ(std::memcmp(sa.centreMov.data(), sb.centreMov.data(), sizeof(double) * 3), 0);
}
