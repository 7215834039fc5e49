#include <Eigen/Geometry>
#include <cmath>

#include "eigen_near.h"
#include "estimators/geometry.h"
#include "simulation/reproduction.h"

using namespace jointfit;

TEST(VirtualJoint, IsReproducibleFromItsSeedAndVariesWithIt) {
  SimulationOptions o;
  o.scenario = Scenario::B;
  o.noise = Noise::Combined;
  o.seed = 9;
  const SimulatedTrial a = simulateHinge(o), b = simulateHinge(o);
  EXPECT_EQ(a.trial.xyz, b.trial.xyz);
  o.seed = 10;
  EXPECT_NE(simulateHinge(o).trial.xyz, a.trial.xyz);
  EXPECT_EQ(a.trial.frames, 200);
  EXPECT_EQ(a.trial.markers, 8);
}

TEST(VirtualJoint, MarkersLieOnCirclesAboutTheExactAxisWithoutNoise) {
  SimulationOptions o;
  o.noiseSdMm = 0.0;
  o.romDeg = 45;
  const SimulatedTrial s = simulateHinge(o);
  for (int m = 4; m < 8; ++m) {
    const Eigen::Vector3d p0 = s.trial.at(0, m);
    for (int f = 1; f < s.trial.frames; ++f) {
      const Eigen::Vector3d p = s.trial.at(f, m);
      EXPECT_NEAR(std::hypot(p.x(), p.y()), std::hypot(p0.x(), p0.y()), 1e-9);  // radius about z
      EXPECT_NEAR(p.z(), p0.z(), 1e-9);                                         // plane normal to z
    }
  }
  // Angles are drawn within +-RoM and the reference markers stand still in scenario A.
  for (double a : s.angleDeg) EXPECT_LE(std::abs(a), 45.0);
  EXPECT_EIGEN_NEAR(s.trial.at(0, 0), s.trial.at(199, 0), 0.0);
  // The clusters sit about 10 cm and 15 cm from the axis.
  EXPECT_NEAR(std::hypot(s.referenceDesign.row(0).mean(), s.referenceDesign.row(1).mean()), 100.0, 5.0);
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int m = 4; m < 8; ++m) c += s.trial.at(0, m) / 4.0;
  EXPECT_NEAR(std::hypot(c.x(), c.y()), 150.0, 5.0);
}

TEST(VirtualJoint, CollectiveNoiseMovesAMarkerSetRigidly) {
  SimulationOptions o;
  o.noise = Noise::Collective;
  o.romDeg = 0.0;
  const SimulatedTrial s = simulateHinge(o);
  SimulationOptions clean = o;
  clean.noiseSdMm = 0.0;
  const SimulatedTrial c = simulateHinge(clean);
  for (int f = 0; f < s.trial.frames; ++f) {
    const Eigen::Vector3d off = s.trial.at(f, 4) - c.trial.at(f, 4);
    for (int m = 5; m < 8; ++m) EXPECT_EIGEN_NEAR(Eigen::Vector3d(s.trial.at(f, m) - c.trial.at(f, m)), off, 1e-9);
  }
}

TEST(AxisDistanceEq3, IsTheDistanceForParallelAxesAndGrowsWithTilt) {
  Line exact;
  double d = 0;
  Line parallel;
  parallel.point = Eigen::Vector3d(3, 4, 77);
  ASSERT_TRUE(axisDistanceEq3(parallel, exact, Eigen::Vector3d::Zero(), d));
  EXPECT_NEAR(d, 5.0, 1e-12);
  // Through the centre, tilted by alpha: both intersections 10 mm * tan(alpha) away.
  Line tilted;
  tilted.direction = Eigen::Vector3d(std::sin(0.3), 0, std::cos(0.3));
  ASSERT_TRUE(axisDistanceEq3(tilted, exact, Eigen::Vector3d::Zero(), d));
  EXPECT_NEAR(d, 10.0 * std::tan(0.3), 1e-12);
  // Perpendicular: a failure (d = infinity).
  Line perpendicular;
  perpendicular.direction = Eigen::Vector3d::UnitX();
  EXPECT_FALSE(axisDistanceEq3(perpendicular, exact, Eigen::Vector3d::Zero(), d));
  EXPECT_TRUE(std::isinf(d));
}

TEST(Reproduction, GridHasThePapersThirtySixCellsAndCsvColumns) {
  EXPECT_EQ(reproductionGrid().size(), 36u);
  ReproductionOptions o;
  o.trials = 2;
  const auto d = cellDistances(o, 0, 0, 2);
  ASSERT_EQ(d.size(), 20u);
  const auto rows = summariseCell(reproductionGrid()[0], d, 2);
  const std::string csv = reproductionCsv(rows);
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "scenario,noise,rom_deg,method,rms_cm,n_trials,failures,rms_all_cm,median_cm");
  EXPECT_NE(csv.find("\nA,independent,5,sara,"), std::string::npos);
  // Trials are seeded individually: a sub-range gives the same distances.
  const auto tail = cellDistances(o, 0, 1, 2);
  for (int k = 0; k < 10; ++k) EXPECT_EQ(tail[k], d[10 + k]);
}

namespace {

// RMS (cm) per method of one cell over `trials` trials.
std::vector<double> cellRms(int cell, int trials) {
  ReproductionOptions o;
  o.trials = trials;
  o.seed = 2024;
  const auto rows = summariseCell(reproductionGrid()[cell], cellDistances(o, cell, 0, trials), trials);
  std::vector<double> rms;
  for (const auto& r : rows) rms.push_back(r.failures == 0 ? r.rmsCm : std::numeric_limits<double>::infinity());
  return rms;
}
int cellIndex(Scenario s, Noise n, double rom) {
  const auto& g = reproductionGrid();
  for (std::size_t i = 0; i < g.size(); ++i)
    if (g[i].scenario == s && g[i].noise == n && g[i].romDeg == rom) return static_cast<int>(i);
  return -1;
}
constexpr int kSara = 0, kAtt = 1, kMha = 2, kGeometric = 7, kCylinder = 8, kAlgebraic = 9;
constexpr int kTrials = 30;  // the statements hold with margin at this N; the paper used 1000

}  // namespace

TEST(Reproduction, AtNinetyDegreesSaraAttAndMeanHelicalAreWithinAMillimetreEverywhere) {
  for (Scenario s : {Scenario::A, Scenario::B})
    for (Noise n : {Noise::Independent, Noise::Collective, Noise::Combined}) {
      const auto rms = cellRms(cellIndex(s, n, 90), kTrials);
      for (int m : {kSara, kAtt, kMha}) EXPECT_LE(rms[m], 0.1) << scenarioName(s) << " " << noiseName(n) << " " << m;
    }
}

TEST(Reproduction, GeometricFitIsBestAtSmallRomInScenarioAWithIndependentNoise) {
  for (double rom : {5.0, 10.0}) {
    const auto rms = cellRms(cellIndex(Scenario::A, Noise::Independent, rom), kTrials);
    for (int m = 0; m < static_cast<int>(rms.size()); ++m)
      if (m != kGeometric) EXPECT_LT(rms[kGeometric], rms[m]) << rom << " deg, method " << m;
  }
}

TEST(Reproduction, CylinderAndAlgebraicFitsAreNeverBetterThanSaraInScenarioB) {
  for (Noise n : {Noise::Independent, Noise::Collective, Noise::Combined})
    for (double rom : reproductionRoms()) {
      const auto rms = cellRms(cellIndex(Scenario::B, n, rom), kTrials);
      EXPECT_GE(rms[kCylinder], rms[kSara]) << noiseName(n) << " " << rom;
      EXPECT_GE(rms[kAlgebraic], rms[kSara]) << noiseName(n) << " " << rom;
    }
}

TEST(Reproduction, SaraStaysBelowThreeMillimetresUnderCollectiveNoiseInScenarioB) {
  for (double rom : reproductionRoms()) EXPECT_LE(cellRms(cellIndex(Scenario::B, Noise::Collective, rom), kTrials)[kSara], 0.3) << rom;
}
