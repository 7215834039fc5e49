// Tests of the sphere fits for a ball joint's centre (wasm/core/estimators/sphere_fits.cpp):
// algebraic, bias-compensated algebraic and geometric.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "eigen_near.h"
#include "fit_test_support.h"
#include "estimators/estimators.h"
#include "estimators/geometry.h"
#include "util/rng.h"

namespace jointfit {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using namespace jointfit_test;

const std::vector<NamedFit>& sphereFits() {
  static const std::vector<NamedFit> fits = {
      {"algebraic", Method::SphereAlgebraic, sphereFitAlgebraic},
      {"bias-compensated", Method::SphereBiasCompensated, sphereFitBiasCompensated},
      {"geometric", Method::SphereGeometric, sphereFitGeometric},
  };
  return fits;
}

struct BallOptions {
  int frames = 200;
  double romDeg = 40;            ///< two angles, each uniform in [-romDeg, romDeg]
  bool hinge = false;            ///< only the first angle: a hinge through the centre
  double noiseMm = 0;            ///< independent Gaussian SD on every moving-marker coordinate
  double gapFraction = 0;        ///< probability that a moving-marker sample is missing
  bool referenceMoves = true;    ///< random global motion of the whole joint
  std::uint64_t seed = 1;
};

/// A virtual ball joint: the centre is fixed in the reference frame; the moving segment's four
/// markers sit 90-110 mm from it. Lab poses and lab marker positions are kept so that the data
/// can be re-expressed under other lab or local frames exactly as a pose module would.
struct Ball {
  JointData data;
  std::vector<Eigen::Matrix3Xd> markersLab;  ///< moving markers in the lab, NaN where missing
  Vector3d centreRef, centreMov;             ///< the exact centre
};

Ball makeBall(const BallOptions& o) {
  Rng rng(o.seed);
  const Vector3d c(15, -190, 25);  // the centre, reference frame
  const Vector3d down = (c - Vector3d(0, 0, 0)).normalized();  // away from the reference origin
  const Vector3d side = down.unitOrthogonal(), front = down.cross(side);
  const Vector3d dirs[4] = {(down + 0.3 * side).normalized(), (down - 0.25 * side + 0.2 * front).normalized(),
                            (down + 0.1 * side - 0.3 * front).normalized(), (down + 0.35 * front).normalized()};
  const double radius[4] = {100, 90, 110, 95};
  Eigen::Matrix3Xd x0(3, 4);  // moving markers in the neutral pose, reference frame
  for (int k = 0; k < 4; ++k) x0.col(k) = c + radius[k] * dirs[k];
  const Matrix3d Q0 = Eigen::AngleAxisd(-0.9, Vector3d(2, -1, 1).normalized()).toRotationMatrix();
  const Vector3d q0 = x0.rowwise().mean();
  const Eigen::Matrix3Xd mLocal = Q0.transpose() * (x0.colwise() - q0);

  Ball b;
  JointData& d = b.data;
  Vector3d jointRefSum = Vector3d::Zero(), jointMovSum = Vector3d::Zero();
  for (int i = 0; i < o.frames; ++i) {
    Matrix3d Rrel = Eigen::AngleAxisd(rad(rng.uniform(-o.romDeg, o.romDeg)), side).toRotationMatrix();
    if (!o.hinge) Rrel = Rrel * Eigen::AngleAxisd(rad(rng.uniform(-o.romDeg, o.romDeg)), front).toRotationMatrix();
    const Matrix3d Qi = Rrel * Q0;
    const Vector3d qi = c + Rrel * (q0 - c);
    Matrix3d R = Matrix3d::Identity();
    Vector3d t = Vector3d::Zero();
    if (o.referenceMoves) {
      R = randomRotation(rng);
      t = Vector3d(rng.uniform(-500, 500), rng.uniform(-500, 500), rng.uniform(0, 1000));
    }
    d.frames.push_back(i);
    d.R.push_back(R);
    d.t.push_back(t);
    d.S.push_back(R * Qi);
    d.d.push_back(R * qi + t);
    Eigen::Matrix3Xd lab = (d.S.back() * mLocal).colwise() + d.d.back();
    for (int k = 0; k < 4; ++k) {
      for (int j = 0; j < 3; ++j) lab(j, k) += o.noiseMm * rng.normal();
      if (o.gapFraction > 0 && rng.uniform() < o.gapFraction) lab.col(k).setConstant(std::nan(""));
    }
    b.markersLab.push_back(lab);
    jointRefSum += qi / 2;
    jointMovSum += -Qi.transpose() * qi / 2;
  }
  refreshMovingInRef(d, b.markersLab);
  d.jointRef = jointRefSum / o.frames;
  d.jointMov = jointMovSum / o.frames;
  b.centreRef = c;
  b.centreMov = Q0.transpose() * (c - q0);
  return b;
}

void expectRecoversExactCentre(const NamedFit& f) {
  SCOPED_TRACE(f.name);
  const Ball b = makeBall({});
  const Result r = f.fit(b.data, everyFrame(b.data), {});
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.method, f.method);
  EXPECT_FALSE(r.isAxis);
  EXPECT_EQ(r.framesUsed, 200);
  EXPECT_EIGEN_NEAR(r.centreRef, b.centreRef, 1e-6);
  EXPECT_EIGEN_NEAR(r.centreMov, b.centreMov, 1e-6);
  EXPECT_LT(r.residualRmsMm, 1e-6);
}

TEST(SphereFitAlgebraic, RecoversKnownCentreWhenBothSegmentsMove) { expectRecoversExactCentre(sphereFits()[0]); }
TEST(SphereFitBiasCompensated, RecoversKnownCentreWhenBothSegmentsMove) { expectRecoversExactCentre(sphereFits()[1]); }
TEST(SphereFitGeometric, RecoversKnownCentreWhenBothSegmentsMove) { expectRecoversExactCentre(sphereFits()[2]); }

// 1 mm independent noise, +-40 degrees in two directions, both segments moving, mean centre
// error over 10 seeded trials. Measured means: algebraic 0.43 mm, bias-compensated 0.23 mm,
// geometric 0.22 mm; with 10 % gaps added 0.50 / 0.38 / 0.37 mm. The bounds are about 2.5
// times those.
struct NoiseCase {
  double gapFraction;
  double bound[3];  ///< algebraic, bias-compensated, geometric (mm)
};

void expectWithinNoiseTolerance(int fitIndex, const NoiseCase& nc) {
  const NamedFit& f = sphereFits()[fitIndex];
  SCOPED_TRACE(f.name);
  double sum = 0;
  const int trials = 10;
  for (int trial = 0; trial < trials; ++trial) {
    BallOptions o;
    o.noiseMm = 1;
    o.gapFraction = nc.gapFraction;
    o.seed = 300 + trial;
    const Ball b = makeBall(o);
    const Result r = f.fit(b.data, everyFrame(b.data), {});
    ASSERT_TRUE(r.ok()) << r.message;
    ASSERT_TRUE(allOutputsFinite(r));
    EXPECT_NEAR(r.residualRmsMm, 1.0, 0.1);  // the radial component of the noise
    sum += (r.centreRef - b.centreRef).norm();
  }
  EXPECT_LT(sum / trials, nc.bound[fitIndex]);
}

const NoiseCase kNoise{0.0, {1.1, 0.6, 0.6}};
const NoiseCase kNoiseAndGaps{0.1, {1.25, 0.95, 0.95}};

TEST(SphereFitAlgebraic, StaysWithinToleranceWithOneMillimetreNoise) { expectWithinNoiseTolerance(0, kNoise); }
TEST(SphereFitBiasCompensated, StaysWithinToleranceWithOneMillimetreNoise) { expectWithinNoiseTolerance(1, kNoise); }
TEST(SphereFitGeometric, StaysWithinToleranceWithOneMillimetreNoise) { expectWithinNoiseTolerance(2, kNoise); }
TEST(SphereFitAlgebraic, StaysWithinToleranceWithNoiseAndTenPercentGaps) { expectWithinNoiseTolerance(0, kNoiseAndGaps); }
TEST(SphereFitBiasCompensated, StaysWithinToleranceWithNoiseAndTenPercentGaps) {
  expectWithinNoiseTolerance(1, kNoiseAndGaps);
}
TEST(SphereFitGeometric, StaysWithinToleranceWithNoiseAndTenPercentGaps) { expectWithinNoiseTolerance(2, kNoiseAndGaps); }

TEST(SphereFits, LocalResultsDoNotChangeUnderAGlobalRigidTransform) {
  BallOptions o;
  o.noiseMm = 1;
  o.gapFraction = 0.1;
  const Ball b = makeBall(o);
  // Move the whole lab: every pose of both segments and every marker by the same transform.
  const Matrix3d G = Eigen::AngleAxisd(2.1, Vector3d(-1, 0.4, 2).normalized()).toRotationMatrix();
  const Vector3d g(-1500, 800, 2400);
  JointData moved = b.data;
  std::vector<Eigen::Matrix3Xd> lab = b.markersLab;
  for (int i = 0; i < moved.size(); ++i) {
    moved.R.writable()[i] = G * b.data.R[i];
    moved.t.writable()[i] = G * b.data.t[i] + g;
    moved.S.writable()[i] = G * b.data.S[i];
    moved.d.writable()[i] = G * b.data.d[i] + g;
    lab[i] = (G * b.markersLab[i]).colwise() + g;
  }
  refreshMovingInRef(moved, lab);
  for (const NamedFit& f : sphereFits()) {
    SCOPED_TRACE(f.name);
    const Result r0 = f.fit(b.data, everyFrame(b.data), {});
    const Result r1 = f.fit(moved, everyFrame(moved), {});
    ASSERT_TRUE(r0.ok() && r1.ok()) << r0.message << r1.message;
    EXPECT_EIGEN_NEAR(r1.centreRef, r0.centreRef, 1e-9);
    EXPECT_EIGEN_NEAR(r1.centreMov, r0.centreMov, 1e-9);
  }
}

TEST(SphereFits, ReferenceResultMovesWithARigidChangeOfTheReferenceFrame) {
  BallOptions o;
  o.noiseMm = 1;
  const Ball b = makeBall(o);
  // New reference local frame: x_old = G x_new + g, so R' = R G, t' = t + R g.
  const Matrix3d G = Eigen::AngleAxisd(-1.3, Vector3d(0.2, 1, -0.5).normalized()).toRotationMatrix();
  const Vector3d g(35, -60, 12);
  JointData changed = b.data;
  for (int i = 0; i < changed.size(); ++i) {
    changed.R.writable()[i] = b.data.R[i] * G;
    changed.t.writable()[i] = b.data.t[i] + b.data.R[i] * g;
  }
  refreshMovingInRef(changed, b.markersLab);
  changed.jointRef = G.transpose() * (b.data.jointRef - g);
  for (const NamedFit& f : sphereFits()) {
    SCOPED_TRACE(f.name);
    const Result r0 = f.fit(b.data, everyFrame(b.data), {});
    const Result r1 = f.fit(changed, everyFrame(changed), {});
    ASSERT_TRUE(r0.ok() && r1.ok()) << r0.message << r1.message;
    EXPECT_EIGEN_NEAR(r1.centreRef, Vector3d(G.transpose() * (r0.centreRef - g)), 1e-9);
    EXPECT_EIGEN_NEAR(r1.centreMov, r0.centreMov, 1e-9);
  }
}

TEST(SphereFits, CountARepeatedFrameAsOftenAsItIsListed) {
  BallOptions o;
  o.noiseMm = 1;
  o.frames = 50;
  const Ball b = makeBall(o);
  std::vector<int> sel = everyFrame(b.data);
  sel.push_back(3);
  sel.push_back(3);
  JointData copy = b.data;
  for (int rep = 0; rep < 2; ++rep) {
    copy.frames.push_back(b.data.frames[3]);
    copy.R.push_back(b.data.R[3]);
    copy.t.push_back(b.data.t[3]);
    copy.S.push_back(b.data.S[3]);
    copy.d.push_back(b.data.d[3]);
    copy.movingInRef.push_back(b.data.movingInRef[3]);
  }
  for (const NamedFit& f : sphereFits()) {
    SCOPED_TRACE(f.name);
    const Result r0 = f.fit(b.data, sel, {});
    const Result r1 = f.fit(copy, everyFrame(copy), {});
    const Result r2 = f.fit(b.data, everyFrame(b.data), {});
    ASSERT_TRUE(r0.ok() && r1.ok() && r2.ok());
    EXPECT_EQ(r0.framesUsed, 52);
    EXPECT_EIGEN_NEAR(r0.centreRef, r1.centreRef, 1e-9);
    EXPECT_GT((r0.centreRef - r2.centreRef).norm(), 1e-6);  // the repeats did count
  }
}

TEST(SphereFits, ReportNoRotationWhenTheJointDoesNotMove) {
  BallOptions o;
  o.romDeg = 0;  // the reference still moves through the lab
  const Ball b = makeBall(o);
  for (const NamedFit& f : sphereFits()) {
    SCOPED_TRACE(f.name);
    const Result r = f.fit(b.data, everyFrame(b.data), {});
    EXPECT_EQ(r.status, Status::NoRotation);
    EXPECT_EQ(r.method, f.method);
    EXPECT_FALSE(r.isAxis);
    EXPECT_FALSE(r.message.empty());
    EXPECT_TRUE(allOutputsFinite(r));
  }
}

TEST(SphereFits, ReportTooFewFramesForOneFrame) {
  const Ball b = makeBall({});
  for (const NamedFit& f : sphereFits()) {
    SCOPED_TRACE(f.name);
    const Result one = f.fit(b.data, {7}, {});
    EXPECT_EQ(one.status, Status::TooFewFrames);
    EXPECT_TRUE(allOutputsFinite(one));
    EXPECT_EQ(f.fit(b.data, {}, {}).status, Status::TooFewFrames);
  }
}

TEST(SphereFits, ReportTooFewMarkersWhenAllMovingMarkersAreMissing) {
  Ball b = makeBall({});
  for (auto& m : b.data.movingInRef) m.setConstant(std::nan(""));
  for (const NamedFit& f : sphereFits()) {
    SCOPED_TRACE(f.name);
    const Result r = f.fit(b.data, everyFrame(b.data), {});
    EXPECT_EQ(r.status, Status::TooFewMarkers);
    EXPECT_TRUE(allOutputsFinite(r));
  }
}

TEST(SphereFits, ReportIllConditionedOnPureHingeMotion) {
  BallOptions o;
  o.hinge = true;
  o.romDeg = 45;
  const Ball b = makeBall(o);
  for (const NamedFit& f : sphereFits()) {
    SCOPED_TRACE(f.name);
    const Result r = f.fit(b.data, everyFrame(b.data), {});
    EXPECT_EQ(r.status, Status::IllConditioned);
    EXPECT_NE(r.message.find("hinge"), std::string::npos) << r.message;
    EXPECT_TRUE(allOutputsFinite(r));
  }
}

TEST(SphereFitGeometric, ReportsNotConvergedWhenIterationsRunOut) {
  BallOptions o;
  o.romDeg = 20;
  o.noiseMm = 1;
  const Ball b = makeBall(o);
  EstimateOptions opts;
  opts.maxIterations = 1;
  const Result r = sphereFitGeometric(b.data, everyFrame(b.data), opts);
  EXPECT_EQ(r.status, Status::NotConverged);
  EXPECT_EQ(r.iterations, 1);
  EXPECT_FALSE(r.message.empty());
  EXPECT_TRUE(allOutputsFinite(r));
  const Result full = sphereFitGeometric(b.data, everyFrame(b.data), {});
  ASSERT_TRUE(full.ok()) << full.message;
  EXPECT_GT(full.iterations, 1);
}

TEST(SphereFitGeometric, LowersTheRadialResidualOfTheAlgebraicStart) {
  BallOptions o;
  o.romDeg = 20;
  o.noiseMm = 1;
  const Ball b = makeBall(o);
  const Result alg = sphereFitAlgebraic(b.data, everyFrame(b.data), {});
  const Result geo = sphereFitGeometric(b.data, everyFrame(b.data), {});
  ASSERT_TRUE(alg.ok() && geo.ok());
  EXPECT_LT(geo.residualRmsMm, alg.residualRmsMm);
}

// Halvorsen (2003): the algebraic centre is biased by noise, most on small ranges of motion;
// the compensated estimate removes the bias. +-20 degrees in two directions, 1 mm noise, markers
// ~100 mm from the centre, 200 frames x 4 markers, 50 seeded trials, stationary reference.
TEST(SphereFitBiasCompensated, HasASmallerMeanErrorThanTheAlgebraicFitOnASmallNoisyRange) {
  const int trials = 50;
  double sumAlg = 0, sumComp = 0;
  Vector3d biasAlg = Vector3d::Zero(), biasComp = Vector3d::Zero();
  for (int trial = 0; trial < trials; ++trial) {
    BallOptions o;
    o.romDeg = 20;
    o.noiseMm = 1;
    o.referenceMoves = false;
    o.seed = 9000 + trial;
    const Ball b = makeBall(o);
    const Result alg = sphereFitAlgebraic(b.data, everyFrame(b.data), {});
    const Result comp = sphereFitBiasCompensated(b.data, everyFrame(b.data), {});
    ASSERT_TRUE(alg.ok()) << alg.message;
    ASSERT_TRUE(comp.ok()) << comp.message;
    sumAlg += (alg.centreRef - b.centreRef).norm();
    sumComp += (comp.centreRef - b.centreRef).norm();
    biasAlg += alg.centreRef - b.centreRef;
    biasComp += comp.centreRef - b.centreRef;
  }
  RecordProperty("mean_error_algebraic_mm", std::to_string(sumAlg / trials));
  RecordProperty("mean_error_compensated_mm", std::to_string(sumComp / trials));
  EXPECT_LT(sumComp, sumAlg);
  EXPECT_LT(biasComp.norm(), biasAlg.norm());  // what the compensation is for: the mean offset
}

}  // namespace
}  // namespace jointfit
