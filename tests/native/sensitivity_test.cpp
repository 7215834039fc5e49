// The paper's open choices (issue: which conclusions survive them): layout, angle law, Eq. 3
// planes, and Eq. 4 over all trials. Each test compares two grid cells within Monte-Carlo error
// (delta-method standard errors of the RMS), and checks that the comparison could fail by
// showing a contrast the same N resolves.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <vector>

#include "simulation/axis_shift.h"
#include "simulation/reproduction.h"

using namespace jointfit;

namespace {

constexpr int kSara = 0, kGeometric = 7, kCylinder = 8;

int cellIndex(Scenario s, Noise n, double rom) {
  const auto& g = reproductionGrid();
  for (std::size_t i = 0; i < g.size(); ++i)
    if (g[i].scenario == s && g[i].noise == n && g[i].romDeg == rom) return static_cast<int>(i);
  return -1;
}

struct Rms {
  double cm;  ///< Eq. 4 over the trials (all must succeed)
  double se;  ///< its Monte-Carlo standard error: SD(d^2) / (2 RMS sqrt(N)), in cm
};

Rms rmsOf(const ReproductionOptions& o, Scenario s, Noise n, double rom, int method, int trials) {
  const int cell = cellIndex(s, n, rom);
  const std::vector<double> d = cellDistances(o, cell, 0, trials);
  const std::size_t M = axisMethods().size();
  double sum = 0, sum2 = 0;
  for (int t = 0; t < trials; ++t) {
    const double x = d[static_cast<std::size_t>(t) * M + static_cast<std::size_t>(method)];
    EXPECT_TRUE(std::isfinite(x)) << "trial " << t << " failed";
    sum += x * x;
    sum2 += x * x * x * x;
  }
  const double mean = sum / trials, var = std::max(0.0, sum2 / trials - mean * mean) * trials / (trials - 1.0);
  const double rms = std::sqrt(mean);
  return {rms / 10.0, std::sqrt(var / trials) / (2.0 * rms) / 10.0};
}

// |a - b| within k combined standard errors.
::testing::AssertionResult withinMc(const Rms& a, const Rms& b, double k = 3.0) {
  const double se = std::hypot(a.se, b.se), diff = std::abs(a.cm - b.cm);
  if (diff <= k * se) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << a.cm << " cm vs " << b.cm << " cm differ by " << diff << " > " << k << " x " << se;
}

ReproductionOptions options(Layout layout, AngleLaw law, double planesMm = 10.0) {
  ReproductionOptions o;
  o.seed = 7;
  o.layout = layout;
  o.angleLaw = law;
  o.planeOffsetMm = planesMm;
  return o;
}

constexpr int kTrials = 16;

}  // namespace

TEST(Sensitivity, WithAngledClustersScenarioBIsAsHardAsAForSara) {
  const ReproductionOptions angled = options(Layout::Angled, AngleLaw::Symmetric);
  const Rms a = rmsOf(angled, Scenario::A, Noise::Independent, 5, kSara, kTrials);
  const Rms b = rmsOf(angled, Scenario::B, Noise::Independent, 5, kSara, kTrials);
  EXPECT_TRUE(withinMc(a, b)) << "angled layout, independent noise, 5 deg";
  // The contrast the same N resolves: with the clusters on opposite sides, B is much easier.
  const ReproductionOptions opposite = options(Layout::Opposite, AngleLaw::Symmetric);
  const Rms ao = rmsOf(opposite, Scenario::A, Noise::Independent, 5, kSara, kTrials);
  const Rms bo = rmsOf(opposite, Scenario::B, Noise::Independent, 5, kSara, kTrials);
  EXPECT_LT(bo.cm + 5 * std::hypot(ao.se, bo.se), ao.cm) << "opposite: B " << bo.cm << " vs A " << ao.cm;
}

TEST(Sensitivity, SymmetricLawAtRomRIsTheOneSidedLawAtTwiceRInScenarioA) {
  const ReproductionOptions sym = options(Layout::Opposite, AngleLaw::Symmetric);
  const ReproductionOptions one = options(Layout::Opposite, AngleLaw::OneSided);
  for (double r : {5.0, 10.0}) {
    const Rms s = rmsOf(sym, Scenario::A, Noise::Independent, r, kSara, kTrials);
    const Rms o2 = rmsOf(one, Scenario::A, Noise::Independent, 2 * r, kSara, kTrials);
    EXPECT_TRUE(withinMc(s, o2)) << "symmetric " << r << " vs one-sided " << 2 * r;
    // ... and not the one-sided law at the same r, whose span is half.
    const Rms o1 = rmsOf(one, Scenario::A, Noise::Independent, r, kSara, kTrials);
    EXPECT_GT(o1.cm - 5 * std::hypot(o1.se, s.se), s.cm) << "one-sided " << r << ": " << o1.cm << " vs symmetric " << s.cm;
  }
}

TEST(Sensitivity, PlanesAtEightyMillimetresRankTheCylinderFitBelowTheGeometricFitFromThirtyDegrees) {
  const ReproductionOptions far = options(Layout::Opposite, AngleLaw::Symmetric, 80.0);
  for (double rom : {30.0, 45.0, 90.0}) {
    const Rms cyl = rmsOf(far, Scenario::A, Noise::Independent, rom, kCylinder, kTrials);
    const Rms geo = rmsOf(far, Scenario::A, Noise::Independent, rom, kGeometric, kTrials);
    EXPECT_GT(cyl.cm - 3 * std::hypot(cyl.se, geo.se), geo.cm) << rom << " deg at +-80 mm: cylinder " << cyl.cm << " geometric " << geo.cm;
  }
}

TEST(Sensitivity, PlaneOffsetOnlyRescoresTheSameAxes) {
  // Parallel estimates score the same at any planes; tilted ones grow with the offset.
  ReproductionOptions near = options(Layout::Opposite, AngleLaw::Symmetric, 10.0), far = near;
  far.planeOffsetMm = 80.0;
  const int cell = cellIndex(Scenario::A, Noise::Independent, 30);
  const auto dn = cellDistances(near, cell, 0, 3), df = cellDistances(far, cell, 0, 3);
  ASSERT_EQ(dn.size(), df.size());
  for (std::size_t k = 0; k < dn.size(); ++k) EXPECT_GE(df[k], dn[k] - 1e-9) << k;
}

TEST(Sensitivity, RmsOverAllTrialsCountsFailuresAndEqualsRmsWithoutThem) {
  const std::size_t M = axisMethods().size();
  const GridCell cell = reproductionGrid()[0];
  std::vector<double> d(3 * M, 2.0);  // 2 mm everywhere
  d[1 * M + 4] = std::numeric_limits<double>::infinity();  // trial 1 of method 4 failed
  d[0 * M + 4] = 5.0;
  const auto rows = summariseCell(cell, d, 3);
  for (std::size_t m = 0; m < M; ++m) {
    EXPECT_GE(rows[m].rmsAllCm, rows[m].rmsCm) << m;
    if (m == 4) {
      EXPECT_EQ(rows[m].failures, 1);
      EXPECT_TRUE(std::isinf(rows[m].rmsAllCm));
      EXPECT_NEAR(rows[m].rmsCm, std::sqrt((25.0 + 4.0) / 2) / 10, 1e-12);
      EXPECT_NEAR(rows[m].medianCm, 0.5, 1e-12);  // median of {2, 5, inf} mm
    } else {
      EXPECT_EQ(rows[m].rmsAllCm, rows[m].rmsCm);
      EXPECT_NEAR(rows[m].medianCm, 0.2, 1e-12);
    }
  }
  // On the grid itself: rms_all_cm >= rms_cm, equal in every row without failures.
  ReproductionOptions o;
  o.trials = 4;
  for (int c : {0, cellIndex(Scenario::B, Noise::Collective, 5)}) {
    for (const auto& r : summariseCell(reproductionGrid()[c], cellDistances(o, c, 0, 4), 4)) {
      if (r.failures == 0) EXPECT_EQ(r.rmsAllCm, r.rmsCm) << methodName(r.method);
      else EXPECT_TRUE(std::isinf(r.rmsAllCm)) << methodName(r.method);
    }
  }
  const std::string csv = reproductionCsv(rows);
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "scenario,noise,rom_deg,method,rms_cm,n_trials,failures,rms_all_cm,median_cm");
  EXPECT_NE(csv.find(",3,1,inf,0.5\n"), std::string::npos) << csv;
}

TEST(AxisShift, InScenarioATheSaraAxisShiftsTowardTheNoisyMovingCluster) {
  for (Layout layout : {Layout::Opposite, Layout::Angled}) {
    const ReproductionOptions o = options(layout, AngleLaw::Symmetric);
    const AxisShiftSummary s = axisShift(o, cellIndex(Scenario::A, Noise::Independent, 5), Method::Sara, kTrials);
    ASSERT_EQ(s.failures, 0);
    // A systematic shift: the mean is many standard errors from zero, and toward the moving cluster.
    EXPECT_GT(s.meanTowardMovingMm, 5 * s.sdTowardMovingMm / std::sqrt(kTrials)) << layoutName(layout);
    EXPECT_GT(s.meanTowardMovingMm, 2 * s.sdTowardMovingMm) << layoutName(layout);
  }
}

TEST(AxisShift, TheMovingClusterLiesWhereTheLayoutPutsIt) {
  EXPECT_NEAR(towardMovingCluster(Layout::Opposite, AngleLaw::Symmetric, 30).y(), -1.0, 1e-12);
  EXPECT_NEAR(towardMovingCluster(Layout::Angled, AngleLaw::Symmetric, 30).x(), 1.0, 1e-12);
  const Eigen::Vector3d u = towardMovingCluster(Layout::Angled, AngleLaw::OneSided, 90);  // mean angle 45 deg
  EXPECT_NEAR(u.x(), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(u.y(), std::sqrt(0.5), 1e-12);
  AngleLaw law;
  Layout layout;
  EXPECT_TRUE(angleLawFromName("one-sided", law));
  EXPECT_EQ(law, AngleLaw::OneSided);
  EXPECT_FALSE(angleLawFromName("onesided", law));
  EXPECT_EQ(law, AngleLaw::OneSided);  // untouched
  EXPECT_TRUE(layoutFromName("angled", layout));
  EXPECT_EQ(layout, Layout::Angled);
  EXPECT_FALSE(layoutFromName("Angled", layout));
}

TEST(ScoreInDesign, MapsAxesThroughTheReferenceFitAndScoresThemAtTheChosenPlanes) {
  // A reference shape in a local frame rotated 90 deg about x and shifted from the design frame.
  Eigen::Matrix3Xd design(3, 4);
  design << 30, -25, 5, -5, 105, 95, 120, 80, 25, 30, -30, -25;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.5 * std::acos(-1.0), Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Vector3d t(10, -20, 5);
  const Eigen::Matrix3Xd local = (R.transpose() * (design.colwise() - t));  // design = R local + t
  // In the local frame: the exact axis shifted 3 mm along design x, and one tilted by 0.01 rad.
  Line shifted, tilted, perpendicular;
  shifted.point = R.transpose() * (Eigen::Vector3d(3, 0, 0) - t);
  shifted.direction = R.transpose() * Eigen::Vector3d::UnitZ();
  tilted.point = R.transpose() * (Eigen::Vector3d::Zero() - t);
  tilted.direction = R.transpose() * Eigen::Vector3d(std::sin(0.01), 0, std::cos(0.01));
  perpendicular.point = tilted.point;
  perpendicular.direction = R.transpose() * Eigen::Vector3d::UnitX();
  for (double planes : {10.0, 80.0}) {
    const DesignScore s = scoreInDesign(local, design, {shifted, tilted, perpendicular}, planes);
    EXPECT_LT((s.R - R).norm(), 1e-9);
    EXPECT_LT((s.t - t).norm(), 1e-9);
    EXPECT_LT((s.axes[0].point - Eigen::Vector3d(3, 0, 0)).norm(), 1e-9);
    EXPECT_NEAR(s.distancesMm[0], 3.0, 1e-9) << planes;                          // parallel: the same at any planes
    EXPECT_NEAR(s.distancesMm[1], planes * std::tan(0.01), 1e-9) << planes;      // tilted: grows with the planes
    EXPECT_TRUE(std::isinf(s.distancesMm[2]));                                   // misses the planes: a failure
  }
}
