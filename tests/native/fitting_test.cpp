// Tests of the fitting techniques for a hinge axis (wasm/core/estimators/fitting.cpp):
// algebraic, geometric and cylinder axis fits.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "eigen_near.h"
#include "fit_test_support.h"
#include "estimators/estimators.h"
#include "estimators/geometry.h"
#include "pose/pose.h"
#include "simulation/reproduction.h"
#include "util/rng.h"

namespace jointfit {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using namespace jointfit_test;

const std::vector<NamedFit>& axisFits() {
  static const std::vector<NamedFit> fits = {
      {"algebraic", Method::AlgebraicAxis, algebraicAxisFit},
      {"geometric", Method::GeometricAxis, geometricAxisFit},
      {"cylinder", Method::CylinderAxis, cylinderAxisFit},
  };
  return fits;
}

struct HingeOptions {
  int frames = 200;
  double romDeg = 60;            ///< angles uniform in [0, romDeg]
  double noiseMm = 0;            ///< independent Gaussian SD on every moving-marker coordinate
  double gapFraction = 0;        ///< probability that a moving-marker sample is missing
  bool referenceMoves = true;    ///< random global motion of the whole joint
  double translationMm = 0;      ///< relative translation along a fixed direction instead of rotation
  std::uint64_t seed = 1;
};

/// A virtual hinge: the axis is fixed in the reference frame; the moving segment's four markers
/// sit 100-140 mm from it. Lab poses and lab marker positions are kept so that the data can be
/// re-expressed under other lab or local frames exactly as a pose module would.
struct Hinge {
  JointData data;
  std::vector<Eigen::Matrix3Xd> markersLab;  ///< moving markers in the lab, NaN where missing
  Line axisRef, axisMov;                     ///< the exact axis, points nearest jointRef / jointMov
};

Hinge makeHinge(const HingeOptions& o) {
  Rng rng(o.seed);
  const Vector3d c(20, -180, 10);                      // a point of the axis, reference frame
  const Vector3d a = Vector3d(0.3, -0.2, 1.0).normalized();
  const Vector3d e = (c - a * a.dot(c)).normalized();  // from the reference origin towards the axis
  const Vector3d e2 = a.cross(e);
  const double radius[4] = {100, 120, 140, 110}, height[4] = {-30, 0, 25, 40}, phiDeg[4] = {-20, 5, 15, -5};
  Eigen::Matrix3Xd x0(3, 4);  // moving markers at angle 0, reference frame
  for (int k = 0; k < 4; ++k) {
    const double phi = rad(phiDeg[k]);
    x0.col(k) = c + a * height[k] + radius[k] * (std::cos(phi) * e + std::sin(phi) * e2);
  }
  const Matrix3d Q0 = Eigen::AngleAxisd(0.7, Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Vector3d q0 = x0.rowwise().mean();
  const Eigen::Matrix3Xd mLocal = Q0.transpose() * (x0.colwise() - q0);  // moving-frame marker positions
  const Vector3d slide = Vector3d(1, -1, 0.5).normalized();

  Hinge h;
  JointData& d = h.data;
  Vector3d jointRefSum = Vector3d::Zero(), jointMovSum = Vector3d::Zero();
  for (int i = 0; i < o.frames; ++i) {
    Matrix3d Qi = Q0;
    Vector3d qi = q0;
    if (o.translationMm > 0) {
      qi = q0 + slide * rng.uniform(0, o.translationMm);
    } else {
      const Matrix3d Ri = Eigen::AngleAxisd(rad(rng.uniform(0, o.romDeg)), a).toRotationMatrix();
      Qi = Ri * Q0;
      qi = c + Ri * (q0 - c);
    }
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
    h.markersLab.push_back(lab);
    jointRefSum += qi / 2;                    // midpoint of the two cluster origins, reference frame
    jointMovSum += -Qi.transpose() * qi / 2;  // the same point in the moving frame
  }
  refreshMovingInRef(d, h.markersLab);
  d.jointRef = jointRefSum / o.frames;
  d.jointMov = jointMovSum / o.frames;
  h.axisRef.direction = canonicalDirection(a);
  h.axisRef.point = nearestOnLine(c, a, d.jointRef);
  h.axisMov.direction = canonicalDirection(Q0.transpose() * a);
  h.axisMov.point = nearestOnLine(Q0.transpose() * (c - q0), h.axisMov.direction, d.jointMov);
  return h;
}

/// The survey's accuracy measure (Ehrig et al. 2007, Eq. 3): two planes normal to the exact axis
/// at +-10 mm from the joint centre `centre` (a point of the exact axis); d1, d2 are the distances
/// in those planes from the exact axis to the estimated line; d = sqrt((d1^2 + d2^2) / 2).
/// An estimate perpendicular to the exact axis never meets the planes: infinity.
double eq3Distance(const Line& estimate, const Vector3d& centre, const Vector3d& exactDirection) {
  const Vector3d a = exactDirection.normalized();
  const double cosine = a.dot(estimate.direction);
  if (std::abs(cosine) < 1e-12) return std::numeric_limits<double>::infinity();
  double sum = 0;
  for (double offset : {-10.0, 10.0}) {
    const Vector3d planePoint = centre + offset * a;
    const double s = a.dot(planePoint - estimate.point) / cosine;
    sum += (estimate.point + s * estimate.direction - planePoint).squaredNorm();
  }
  return std::sqrt(sum / 2);
}

double eq3Distance(const Result& r, const Hinge& h) {
  return eq3Distance(r.axisRef, h.axisRef.point, h.axisRef.direction);
}

/// The same line direction up to sign.
Vector3d alignedTo(const Vector3d& a, const Vector3d& reference) { return a.dot(reference) < 0 ? Vector3d(-a) : a; }

void expectRecoversExactAxis(const NamedFit& f) {
  SCOPED_TRACE(f.name);
  const Hinge h = makeHinge({});
  const Result r = f.fit(h.data, everyFrame(h.data), {});
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.method, f.method);
  EXPECT_TRUE(r.isAxis);
  EXPECT_EQ(r.framesUsed, 200);
  EXPECT_EIGEN_NEAR(r.axisRef.direction, h.axisRef.direction, 1e-6);
  EXPECT_EIGEN_NEAR(r.axisRef.point, h.axisRef.point, 1e-6);
  EXPECT_EIGEN_NEAR(r.axisMov.direction, h.axisMov.direction, 1e-6);
  EXPECT_EIGEN_NEAR(r.axisMov.point, h.axisMov.point, 1e-6);
  EXPECT_LT(r.residualRmsMm, 1e-6);
}

TEST(AlgebraicAxisFit, RecoversKnownAxisWhenBothSegmentsMove) { expectRecoversExactAxis(axisFits()[0]); }
TEST(GeometricAxisFit, RecoversKnownAxisWhenBothSegmentsMove) { expectRecoversExactAxis(axisFits()[1]); }
TEST(CylinderAxisFit, RecoversKnownAxisWhenBothSegmentsMove) { expectRecoversExactAxis(axisFits()[2]); }

// 1 mm independent noise on every moving-marker coordinate, 90 degree RoM, both segments
// moving, mean Eq. (3) distance over 10 seeded trials. Measured means: algebraic 0.50 mm,
// geometric 0.28 mm, cylinder 0.48 mm; with 10 % gaps added 0.51 / 0.18 / 0.33 mm. The bounds
// are about 2.5 times those.
struct NoiseCase {
  double gapFraction;
  double bound[3];  ///< algebraic, geometric, cylinder (mm)
};

void expectWithinNoiseTolerance(int fitIndex, const NoiseCase& nc) {
  const NamedFit& f = axisFits()[fitIndex];
  SCOPED_TRACE(f.name);
  double sum = 0;
  const int trials = 10;
  for (int trial = 0; trial < trials; ++trial) {
    HingeOptions o;
    o.romDeg = 90;
    o.noiseMm = 1;
    o.gapFraction = nc.gapFraction;
    o.seed = 100 + trial;
    const Hinge h = makeHinge(o);
    const Result r = f.fit(h.data, everyFrame(h.data), {});
    ASSERT_TRUE(r.ok()) << r.message;
    ASSERT_TRUE(allOutputsFinite(r));
    EXPECT_NEAR(r.residualRmsMm, std::sqrt(f.method == Method::CylinderAxis ? 1.0 : 2.0), 0.2);
    sum += eq3Distance(r, h);
  }
  EXPECT_LT(sum / trials, nc.bound[fitIndex]);
}

const NoiseCase kNoise{0.0, {1.25, 0.7, 1.2}};
const NoiseCase kNoiseAndGaps{0.1, {1.3, 0.7, 1.2}};

TEST(AlgebraicAxisFit, StaysWithinToleranceWithOneMillimetreNoise) { expectWithinNoiseTolerance(0, kNoise); }
TEST(GeometricAxisFit, StaysWithinToleranceWithOneMillimetreNoise) { expectWithinNoiseTolerance(1, kNoise); }
TEST(CylinderAxisFit, StaysWithinToleranceWithOneMillimetreNoise) { expectWithinNoiseTolerance(2, kNoise); }
TEST(AlgebraicAxisFit, StaysWithinToleranceWithNoiseAndTenPercentGaps) { expectWithinNoiseTolerance(0, kNoiseAndGaps); }
TEST(GeometricAxisFit, StaysWithinToleranceWithNoiseAndTenPercentGaps) { expectWithinNoiseTolerance(1, kNoiseAndGaps); }
TEST(CylinderAxisFit, StaysWithinToleranceWithNoiseAndTenPercentGaps) { expectWithinNoiseTolerance(2, kNoiseAndGaps); }

TEST(AxisFits, LocalResultsDoNotChangeUnderAGlobalRigidTransform) {
  HingeOptions o;
  o.noiseMm = 1;
  o.gapFraction = 0.1;
  const Hinge h = makeHinge(o);
  // Move the whole lab: every pose of both segments and every marker by the same transform.
  const Matrix3d G = Eigen::AngleAxisd(2.1, Vector3d(-1, 0.4, 2).normalized()).toRotationMatrix();
  const Vector3d g(-1500, 800, 2400);
  JointData moved = h.data;
  std::vector<Eigen::Matrix3Xd> lab = h.markersLab;
  for (int i = 0; i < moved.size(); ++i) {
    moved.R.writable()[i] = G * h.data.R[i];
    moved.t.writable()[i] = G * h.data.t[i] + g;
    moved.S.writable()[i] = G * h.data.S[i];
    moved.d.writable()[i] = G * h.data.d[i] + g;
    lab[i] = (G * h.markersLab[i]).colwise() + g;
  }
  refreshMovingInRef(moved, lab);
  for (const NamedFit& f : axisFits()) {
    SCOPED_TRACE(f.name);
    const Result r0 = f.fit(h.data, everyFrame(h.data), {});
    const Result r1 = f.fit(moved, everyFrame(moved), {});
    ASSERT_TRUE(r0.ok() && r1.ok()) << r0.message << r1.message;
    EXPECT_EIGEN_NEAR(r1.axisRef.point, r0.axisRef.point, 1e-9);
    EXPECT_EIGEN_NEAR(r1.axisRef.direction, r0.axisRef.direction, 1e-9);
    EXPECT_EIGEN_NEAR(r1.axisMov.point, r0.axisMov.point, 1e-9);
    EXPECT_EIGEN_NEAR(r1.axisMov.direction, r0.axisMov.direction, 1e-9);
  }
}

TEST(AxisFits, ReferenceResultMovesWithARigidChangeOfTheReferenceFrame) {
  HingeOptions o;
  o.noiseMm = 1;
  const Hinge h = makeHinge(o);
  // New reference local frame: x_old = G x_new + g, so R' = R G, t' = t + R g.
  const Matrix3d G = Eigen::AngleAxisd(-1.3, Vector3d(0.2, 1, -0.5).normalized()).toRotationMatrix();
  const Vector3d g(35, -60, 12);
  JointData changed = h.data;
  for (int i = 0; i < changed.size(); ++i) {
    changed.R.writable()[i] = h.data.R[i] * G;
    changed.t.writable()[i] = h.data.t[i] + h.data.R[i] * g;
  }
  refreshMovingInRef(changed, h.markersLab);
  changed.jointRef = G.transpose() * (h.data.jointRef - g);
  for (const NamedFit& f : axisFits()) {
    SCOPED_TRACE(f.name);
    const Result r0 = f.fit(h.data, everyFrame(h.data), {});
    const Result r1 = f.fit(changed, everyFrame(changed), {});
    ASSERT_TRUE(r0.ok() && r1.ok()) << r0.message << r1.message;
    const Vector3d expectedDir = G.transpose() * r0.axisRef.direction;
    EXPECT_EIGEN_NEAR(alignedTo(r1.axisRef.direction, expectedDir), expectedDir, 1e-9);
    EXPECT_EIGEN_NEAR(r1.axisRef.point, Vector3d(G.transpose() * (r0.axisRef.point - g)), 1e-9);
    EXPECT_EIGEN_NEAR(r1.axisMov.point, r0.axisMov.point, 1e-9);
    EXPECT_EIGEN_NEAR(r1.axisMov.direction, r0.axisMov.direction, 1e-9);
  }
}

TEST(AxisFits, CountARepeatedFrameAsOftenAsItIsListed) {
  HingeOptions o;
  o.noiseMm = 1;
  o.frames = 50;
  const Hinge h = makeHinge(o);
  // Frame 3 listed three times must equal data in which frame 3 is physically present three times.
  std::vector<int> sel = everyFrame(h.data);
  sel.push_back(3);
  sel.push_back(3);
  JointData copy = h.data;
  for (int rep = 0; rep < 2; ++rep) {
    copy.frames.push_back(h.data.frames[3]);
    copy.R.push_back(h.data.R[3]);
    copy.t.push_back(h.data.t[3]);
    copy.S.push_back(h.data.S[3]);
    copy.d.push_back(h.data.d[3]);
    copy.movingInRef.push_back(h.data.movingInRef[3]);
  }
  for (const NamedFit& f : axisFits()) {
    SCOPED_TRACE(f.name);
    const Result r0 = f.fit(h.data, sel, {});
    const Result r1 = f.fit(copy, everyFrame(copy), {});
    const Result r2 = f.fit(h.data, everyFrame(h.data), {});
    ASSERT_TRUE(r0.ok() && r1.ok() && r2.ok());
    EXPECT_EQ(r0.framesUsed, 52);
    EXPECT_EIGEN_NEAR(r0.axisRef.point, r1.axisRef.point, 1e-9);
    EXPECT_EIGEN_NEAR(r0.axisRef.direction, r1.axisRef.direction, 1e-9);
    EXPECT_GT((r0.axisRef.point - r2.axisRef.point).norm(), 1e-6);  // the repeats did count
  }
}

TEST(AxisFits, ReportNoRotationWhenTheJointDoesNotMove) {
  HingeOptions o;
  o.romDeg = 0;  // the reference still moves through the lab
  const Hinge h = makeHinge(o);
  for (const NamedFit& f : axisFits()) {
    SCOPED_TRACE(f.name);
    const Result r = f.fit(h.data, everyFrame(h.data), {});
    EXPECT_EQ(r.status, Status::NoRotation);
    EXPECT_EQ(r.method, f.method);
    EXPECT_FALSE(r.message.empty());
    EXPECT_TRUE(allOutputsFinite(r));
  }
}

TEST(AxisFits, ReportTooFewFramesForOneFrame) {
  const Hinge h = makeHinge({});
  for (const NamedFit& f : axisFits()) {
    SCOPED_TRACE(f.name);
    const Result one = f.fit(h.data, {7}, {});
    EXPECT_EQ(one.status, Status::TooFewFrames);
    EXPECT_TRUE(allOutputsFinite(one));
    EXPECT_EQ(f.fit(h.data, {}, {}).status, Status::TooFewFrames);
  }
}

TEST(AxisFits, ReportTooFewMarkersWhenAllMovingMarkersAreMissing) {
  Hinge h = makeHinge({});
  for (auto& m : h.data.movingInRef) m.setConstant(std::nan(""));
  for (const NamedFit& f : axisFits()) {
    SCOPED_TRACE(f.name);
    const Result r = f.fit(h.data, everyFrame(h.data), {});
    EXPECT_EQ(r.status, Status::TooFewMarkers);
    EXPECT_TRUE(allOutputsFinite(r));
  }
}

TEST(AxisFits, ReportInvalidInputForAFrameIndexOutOfRange) {
  const Hinge h = makeHinge({});
  for (const NamedFit& f : axisFits()) {
    SCOPED_TRACE(f.name);
    EXPECT_EQ(f.fit(h.data, {0, 1, 2, 200}, {}).status, Status::InvalidInput);
    EXPECT_EQ(f.fit(h.data, {0, -1, 2}, {}).status, Status::InvalidInput);
  }
}

TEST(AxisFits, ReportIllConditionedForAPureTranslation) {
  HingeOptions o;
  o.translationMm = 30;  // the moving segment slides, it never rotates
  const Hinge h = makeHinge(o);
  for (const NamedFit& f : axisFits()) {
    SCOPED_TRACE(f.name);
    const Result r = f.fit(h.data, everyFrame(h.data), {});
    EXPECT_EQ(r.status, Status::IllConditioned) << r.message;
    EXPECT_TRUE(allOutputsFinite(r));
  }
}

TEST(GeometricAxisFit, ReportsNotConvergedWhenIterationsRunOut) {
  HingeOptions o;
  o.romDeg = 30;
  o.noiseMm = 1;
  const Hinge h = makeHinge(o);
  EstimateOptions opts;
  opts.maxIterations = 1;
  const Result r = geometricAxisFit(h.data, everyFrame(h.data), opts);
  EXPECT_EQ(r.status, Status::NotConverged);
  EXPECT_EQ(r.iterations, 1);
  EXPECT_FALSE(r.message.empty());
  EXPECT_TRUE(allOutputsFinite(r));
  const Result full = geometricAxisFit(h.data, everyFrame(h.data), {});
  ASSERT_TRUE(full.ok()) << full.message;
  EXPECT_GT(full.iterations, 1);
}

TEST(CylinderAxisFit, ReportsNotConvergedWhenIterationsRunOut) {
  HingeOptions o;
  o.romDeg = 30;
  o.noiseMm = 1;
  const Hinge h = makeHinge(o);
  EstimateOptions opts;
  opts.maxIterations = 1;
  const Result r = cylinderAxisFit(h.data, everyFrame(h.data), opts);
  EXPECT_EQ(r.status, Status::NotConverged);
  EXPECT_TRUE(allOutputsFinite(r));
}

TEST(GeometricAxisFit, LowersTheGeometricResidualOfTheAlgebraicStart) {
  HingeOptions o;
  o.romDeg = 20;
  o.noiseMm = 1;
  const Hinge h = makeHinge(o);
  const Result alg = algebraicAxisFit(h.data, everyFrame(h.data), {});
  const Result geo = geometricAxisFit(h.data, everyFrame(h.data), {});
  ASSERT_TRUE(alg.ok() && geo.ok());
  EXPECT_LT(geo.residualRmsMm, alg.residualRmsMm);  // both are the RMS distance to the circles
}

// Ehrig et al. (2007) §3, Fig. 3 top: one segment still, independent 1 mm noise on the other,
// small RoM: the geometric fit is the most accurate, the cylinder fit far less accurate.
// RoM 10 degrees, 200 frames, 50 seeded trials, RMS of the Eq. (3) distance (Eq. 4).
TEST(AxisFits, GeometricBeatsAlgebraicAndCylinderIsWorstOnAShortNoisyArc) {
  const int trials = 50;
  double sumSq[3] = {0, 0, 0};
  int notOk[3] = {0, 0, 0};
  for (int trial = 0; trial < trials; ++trial) {
    HingeOptions o;
    o.romDeg = 10;
    o.noiseMm = 1;
    o.referenceMoves = false;
    o.seed = 5000 + trial;
    const Hinge h = makeHinge(o);
    for (int j = 0; j < 3; ++j) {
      const Result r = axisFits()[j].fit(h.data, everyFrame(h.data), {});
      ASSERT_TRUE(allOutputsFinite(r));
      if (!r.ok()) { ++notOk[j]; continue; }
      const double d = eq3Distance(r, h);
      sumSq[j] += d * d;
    }
  }
  const double rmsAlg = std::sqrt(sumSq[0] / (trials - notOk[0]));
  const double rmsGeo = std::sqrt(sumSq[1] / (trials - notOk[1]));
  const double rmsCyl = std::sqrt(sumSq[2] / (trials - notOk[2]));
  EXPECT_EQ(notOk[0], 0);
  EXPECT_EQ(notOk[1], 0);
  RecordProperty("rms_algebraic_mm", std::to_string(rmsAlg));
  RecordProperty("rms_geometric_mm", std::to_string(rmsGeo));
  RecordProperty("rms_cylinder_mm", std::to_string(rmsCyl));
  RecordProperty("cylinder_not_ok", notOk[2]);
  EXPECT_LT(rmsGeo, rmsAlg);
  EXPECT_GT(rmsCyl, rmsAlg);
  EXPECT_GT(rmsCyl, rmsGeo);
}

// ---- starts ---------------------------------------------------------------------------------

/// The joint data of trial `trial` of cell `cell` of the paper's grid at seed 1, exactly as
/// cellDistances builds it (simulation/reproduction.cpp).
JointData gridTrial(int cell, int trial) {
  const GridCell& c = reproductionGrid().at(static_cast<std::size_t>(cell));
  SimulationOptions so;
  so.scenario = c.scenario;
  so.noise = c.noise;
  so.romDeg = c.romDeg;
  so.seed = mixSeed(1, static_cast<std::uint64_t>(cell), static_cast<std::uint64_t>(trial));
  const SimulatedTrial sim = simulateHinge(so);
  const SegmentPoses ref = estimatePoses(sim.trial, sim.reference), mov = estimatePoses(sim.trial, sim.moving);
  EXPECT_EQ(ref.status, Status::Ok);
  EXPECT_EQ(mov.status, Status::Ok);
  return makeJointData(sim.trial, ref, mov);
}

// Scenario B, independent noise (grid cells 18: 5 degrees, 19: 10 degrees), seed 1: trials on
// which the fit started from the algebraic fit alone ends at a stationary point of higher cost
// than the one reached from the SARA line (found by running all 200 trials of each cell: 63 and
// 22 of 200 for the geometric fit, 12 and 111 for the cylinder fit).
TEST(AxisFits, TwoStartsReachTheLowerCostOnSeedsWhereTheAlgebraicStartFails) {
  struct Case { int cell, trial; Method method; } cases[] = {
      {18, 1, Method::GeometricAxis}, {18, 2, Method::GeometricAxis}, {19, 5, Method::GeometricAxis},
      {18, 5, Method::CylinderAxis},  {19, 1, Method::CylinderAxis},  {19, 2, Method::CylinderAxis}};
  for (const Case& c : cases) {
    SCOPED_TRACE(std::string(methodName(c.method)) + " cell " + std::to_string(c.cell) + " trial " + std::to_string(c.trial));
    const JointData data = gridTrial(c.cell, c.trial);
    EstimateOptions algebraicOnly, saraOnly;
    algebraicOnly.fitStart = FitStart::Algebraic;
    saraOnly.fitStart = FitStart::Sara;
    const Result best = runMethod(c.method, data, allFrames(data), EstimateOptions{});
    const Result oldStart = runMethod(c.method, data, allFrames(data), algebraicOnly);
    const Result fromSara = runMethod(c.method, data, allFrames(data), saraOnly);
    ASSERT_TRUE(best.ok() && oldStart.ok() && fromSara.ok()) << best.message << oldStart.message << fromSara.message;
    ASSERT_EQ(best.fitStarts.size(), 2u);
    ASSERT_EQ(oldStart.fitStarts.size(), 1u);
    ASSERT_EQ(fromSara.fitStarts.size(), 1u);
    EXPECT_EQ(best.fitStarts[0].from, "algebraic");
    EXPECT_EQ(best.fitStarts[1].from, "sara");
    EXPECT_EQ(oldStart.fitStarts[0].from, "algebraic");
    EXPECT_EQ(fromSara.fitStarts[0].from, "sara");
    const double costBest = std::min(best.fitStarts[0].cost, best.fitStarts[1].cost);
    const double costOld = oldStart.fitStarts[0].cost, costSara = fromSara.fitStarts[0].cost;
    // The default keeps the lowest cost of both starts ...
    EXPECT_LE(costBest, costOld);
    EXPECT_LE(costBest, costSara);
    EXPECT_TRUE(best.fitStarts[1].kept);
    EXPECT_FALSE(best.fitStarts[0].kept);
    // ... the same starts as when each runs alone ...
    EXPECT_DOUBLE_EQ(best.fitStarts[0].cost, costOld);
    EXPECT_DOUBLE_EQ(best.fitStarts[1].cost, costSara);
    // ... and the old single start ends far higher on these seeds, and the result says so.
    EXPECT_GT(costOld, 1.3 * costBest);
    ASSERT_EQ(best.warnings.size(), 1u);
    EXPECT_NE(best.warnings[0].find("different minima from the sara and the algebraic starts"), std::string::npos)
        << best.warnings[0];
    EXPECT_TRUE(oldStart.warnings.empty());
    // The kept line is where the SARA start ended.
    EXPECT_LT(lineAngleDeg(best.axisRef.direction, fromSara.axisRef.direction), 1e-9);
  }
}

// Where both starts reach the same minimum (a long arc), the result is the old one, without a warning.
TEST(AxisFits, StartsThatAgreeGiveTheOldAnswerWithoutAWarning) {
  HingeOptions o;
  o.romDeg = 60;
  o.noiseMm = 1;
  const Hinge h = makeHinge(o);
  EstimateOptions algebraicOnly;
  algebraicOnly.fitStart = FitStart::Algebraic;
  for (Method m : {Method::GeometricAxis, Method::CylinderAxis}) {
    const Result best = runMethod(m, h.data, everyFrame(h.data), EstimateOptions{});
    const Result old = runMethod(m, h.data, everyFrame(h.data), algebraicOnly);
    ASSERT_TRUE(best.ok() && old.ok()) << methodName(m);
    ASSERT_EQ(best.fitStarts.size(), 2u);
    EXPECT_NEAR(best.fitStarts[0].cost, best.fitStarts[1].cost, 1e-9 * best.fitStarts[0].cost) << methodName(m);
    EXPECT_TRUE(best.warnings.empty()) << methodName(m);
    EXPECT_LT(lineAngleDeg(best.axisRef.direction, old.axisRef.direction), 1e-6) << methodName(m);
  }
}

// Fit-start names round-trip; an unknown one is refused.
TEST(AxisFits, FitStartNamesRoundTrip) {
  for (FitStart f : {FitStart::Best, FitStart::Algebraic, FitStart::Sara}) {
    FitStart back = FitStart::Best;
    EXPECT_TRUE(fitStartFromName(fitStartName(f), back));
    EXPECT_EQ(back, f);
  }
  FitStart x = FitStart::Sara;
  EXPECT_FALSE(fitStartFromName("random", x));
  EXPECT_EQ(x, FitStart::Sara);
}

}  // namespace
}  // namespace jointfit

// The joint data of one simulated trial of scenario B (the grid's pipeline: poses, then the joint data).
static jointfit::JointData simulatedJointData(jointfit::Noise noise, double romDeg, std::uint64_t seed) {
  using namespace jointfit;
  SimulationOptions so;
  so.scenario = Scenario::B;
  so.noise = noise;
  so.romDeg = romDeg;
  so.seed = seed;
  const SimulatedTrial sim = simulateHinge(so);
  return makeJointData(sim.trial, estimatePoses(sim.trial, sim.reference), estimatePoses(sim.trial, sim.moving));
}

// axisFits (the reproduction grid's call): the three fits from one gathering of the samples and
// one SARA solve are each exactly what the fit's own function gives, for every choice of start;
// on a short, noisy arc the two starts reach different minima, so a wrong start would show. A
// degenerate selection gives each fit's own failure.
TEST(AxisFits, TheSharedCallGivesEachFitExactlyAsAlone) {
  using namespace jointfit;
  const JointData data = simulatedJointData(Noise::Independent, 5, 1);
  const std::vector<int> sel = allFrames(data);
  int startsDiffered = 0;
  for (FitStart start : {FitStart::Best, FitStart::Algebraic, FitStart::Sara}) {
    EstimateOptions o;
    o.fitStart = start;
    const Result saraResult = sara(data, sel, o);
    ASSERT_TRUE(saraResult.ok());
    const Result alone[3] = {algebraicAxisFit(data, sel, o), geometricAxisFit(data, sel, o), cylinderAxisFit(data, sel, o)};
    for (const std::array<Result, 3>& shared : {jointfit::axisFits(data, sel, o, &saraResult), jointfit::axisFits(data, sel, o)})
      for (int k = 0; k < 3; ++k) {
        SCOPED_TRACE(std::string(fitStartName(start)) + " " + methodName(alone[k].method));
        EXPECT_EQ(shared[k].method, alone[k].method);
        EXPECT_EQ(shared[k].status, alone[k].status);
        EXPECT_EQ(shared[k].axisRef.point, alone[k].axisRef.point);
        EXPECT_EQ(shared[k].axisRef.direction, alone[k].axisRef.direction);
        EXPECT_EQ(shared[k].axisMov.point, alone[k].axisMov.point);
        EXPECT_EQ(shared[k].residualRmsMm, alone[k].residualRmsMm);
        EXPECT_EQ(shared[k].iterations, alone[k].iterations);
        ASSERT_EQ(shared[k].fitStarts.size(), alone[k].fitStarts.size());
        for (std::size_t s = 0; s < alone[k].fitStarts.size(); ++s) EXPECT_EQ(shared[k].fitStarts[s].cost, alone[k].fitStarts[s].cost);
        EXPECT_EQ(shared[k].warnings, alone[k].warnings);
      }
    for (int k = 1; k < 3; ++k)
      if (alone[k].fitStarts.size() == 2 && std::abs(alone[k].fitStarts[0].cost - alone[k].fitStarts[1].cost) > 1e-6)
        ++startsDiffered;
  }
  EXPECT_GT(startsDiffered, 0);  // (the case is one where the start matters)
  const std::vector<int> two = {0, 1};
  const std::array<Result, 3> few = jointfit::axisFits(data, two, EstimateOptions{});
  const Result fewAlone[3] = {algebraicAxisFit(data, two), geometricAxisFit(data, two), cylinderAxisFit(data, two)};
  for (int k = 0; k < 3; ++k) {
    EXPECT_FALSE(few[k].ok());
    EXPECT_EQ(few[k].method, fewAlone[k].method);
    EXPECT_EQ(few[k].message, fewAlone[k].message);
  }
}

// The Schwartz origin from a SARA result the caller already has is the one solved inside.
TEST(HelicalPairs, SchwartzOriginFromTheCallersSaraEqualsTheOneSolvedInside) {
  using namespace jointfit;
  const JointData data = simulatedJointData(Noise::Combined, 20, 3);
  const std::vector<int> sel = allFrames(data);
  const EstimateOptions o;
  const Result s = sara(data, sel, o);
  HelicalPairs inside, given;
  helicalPairs(data, sel, o, inside);
  helicalPairs(data, sel, o, given, &s);
  EXPECT_EQ(given.schwartzOrigin, inside.schwartzOrigin);
  EXPECT_EQ(given.schwartzOrigin, s.axisRef.point);
  EXPECT_EQ(schwartz(data, sel, given, Averaging::Median).axisRef.point, schwartz(data, sel, inside, Averaging::Median).axisRef.point);
}
