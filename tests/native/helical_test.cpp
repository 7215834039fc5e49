#include "eigen_near.h"
#include "joint_test_support.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include <Eigen/Eigenvalues>

#include "simulation/reproduction.h"

using namespace jointfit;
using namespace jointfit_test;

namespace {
const Method kPairMethods[] = {Method::Mha, Method::MhaUnweighted, Method::SchwartzMean, Method::SchwartzMedian,
                               Method::SchwartzMode};
}

TEST(FramePairMethods, RecoverKnownAxisWhenBothSegmentsMove) {
  const auto s = makeSynthetic(SyntheticOptions{});
  const Fixture fx_data = fixture(s);
  const JointData& data = fx_data.data;
  for (Method m : kPairMethods) {
    const Result r = runMethod(m, data, allFrames(data), EstimateOptions{});
    ASSERT_TRUE(r.ok()) << methodName(m) << ": " << r.message;
    const AxisError e = axisError(r, fx_data);
    EXPECT_LT(e.angleDeg, 1e-6) << methodName(m);
    EXPECT_LT(e.distanceMm, 1e-6) << methodName(m);
    EXPECT_GT(r.pairsUsed, 15000) << methodName(m);
  }
}

TEST(FramePairMethods, StayAccurateWithNoiseAndGaps) {
  SyntheticOptions o;
  o.noiseSdMm = 1.0;
  o.gapFraction = 0.1;
  o.romDeg = 60;
  const auto s = makeSynthetic(o);
  const Fixture fx_data = fixture(s);
  const JointData& data = fx_data.data;
  for (Method m : kPairMethods) {
    const Result r = runMethod(m, data, allFrames(data), EstimateOptions{});
    ASSERT_TRUE(r.ok()) << methodName(m) << ": " << r.message;
    const AxisError e = axisError(r, fx_data);
    EXPECT_LT(e.angleDeg, 5.0) << methodName(m);
    EXPECT_LT(e.distanceMm, 10.0) << methodName(m);
  }
}

TEST(MeanHelicalAxis, WeightedOverAllPairsEqualsTheAttToRoundOff) {
  // The paper (§4): with w = sin^2(theta/2) over all frame pairs (no minimum angle) the mean
  // helical axis and the ATT coincide. The identity is exact: on a noisy trial with gaps
  // the two lines agree to round-off, not merely to first order in the noise. (The method as used skips pairs below 2 degrees,
  // EstimateOptions::minPairAngleDeg, and then differs from the ATT.)
  SyntheticOptions o;
  o.noiseSdMm = 1.0;
  o.gapFraction = 0.05;
  o.romDeg = 40;
  const auto s = makeSynthetic(o);
  const Fixture fx_data = fixture(s);
  const JointData& data = fx_data.data;
  EstimateOptions all;
  all.minPairAngleDeg = 0.0;
  const Result w = meanHelicalAxis(data, allFrames(data), true, all);
  const Result u = meanHelicalAxis(data, allFrames(data), false, all);
  const Result a = att(data, allFrames(data), all);
  ASSERT_TRUE(w.ok() && u.ok() && a.ok());
  EXPECT_EQ(w.pairsUsed, data.size() * (data.size() - 1) / 2);
  const double angle = lineAngleDeg(w.axisRef.direction, a.axisRef.direction);
  const Eigen::Vector3d pw = nearestOnLine(w.axisRef.point, w.axisRef.direction, data.jointRef);
  const Eigen::Vector3d pa = nearestOnLine(a.axisRef.point, a.axisRef.direction, data.jointRef);
  std::printf("MHA (weighted, all pairs) vs ATT: %.3g deg, %.3g mm; unweighted vs ATT: %.3g deg\n", angle,
              (pw - pa).norm(), lineAngleDeg(u.axisRef.direction, a.axisRef.direction));
  EXPECT_LT(angle, 1e-9);
  EXPECT_LT((pw - pa).norm(), 1e-9);
  // The unweighted mean is a different estimator, and the noise shows it.
  EXPECT_GT(lineAngleDeg(u.axisRef.direction, a.axisRef.direction), 1e-4);
  // The default minimum pair angle (2 degrees) leaves pairs out: no longer the ATT.
  const Result w2 = meanHelicalAxis(data, allFrames(data), true, EstimateOptions{});
  ASSERT_TRUE(w2.ok());
  EXPECT_LT(w2.pairsUsed, w.pairsUsed);
  EXPECT_GT(lineAngleDeg(w2.axisRef.direction, a.axisRef.direction), 1e-6);
}

TEST(MeanHelicalAxis, SkipsPairsBelowTheMinimumAngle) {
  SyntheticOptions o;
  o.romDeg = 3.0;
  const auto s = makeSynthetic(o);
  const Fixture fx_data = fixture(s);
  const JointData& data = fx_data.data;
  EstimateOptions big;
  big.minPairAngleDeg = 10.0;
  const Result r = meanHelicalAxis(data, allFrames(data), true, big);
  EXPECT_EQ(r.status, Status::NoRotation);
  EXPECT_NE(r.message.find("minimum pair angle"), std::string::npos);
  EstimateOptions small;
  small.minPairAngleDeg = 1.0;
  const Result ok = meanHelicalAxis(data, allFrames(data), true, small);
  ASSERT_TRUE(ok.ok());
  EXPECT_LT(ok.pairsUsed, 200 * 199 / 2);
  EXPECT_GT(ok.pairsUsed, 1000);
}

TEST(MeanHelicalAxis, SamplesASeededSubsetOfPairsInLongTrials) {
  SyntheticOptions o;
  o.frames = 1500;
  o.noiseSdMm = 0.5;
  const auto s = makeSynthetic(o);
  const Fixture fx_data = fixture(s);
  const JointData& data = fx_data.data;
  EstimateOptions opt;
  opt.maxPairs = 5000;
  const Result a = meanHelicalAxis(data, allFrames(data), true, opt);
  const Result b = meanHelicalAxis(data, allFrames(data), true, opt);
  ASSERT_TRUE(a.ok());
  EXPECT_LE(a.pairsUsed, 5000);
  EXPECT_EIGEN_NEAR(a.axisRef.point, b.axisRef.point, 0.0);  // same seed, same answer
  opt.pairSeed = 2;
  const Result c = meanHelicalAxis(data, allFrames(data), true, opt);
  EXPECT_GT((a.axisRef.point - c.axisRef.point).norm(), 0.0);
  EXPECT_LT(axisError(a, fx_data).angleDeg, 1.0);
}

TEST(Schwartz, ModeAndMedianResistOutlyingPairsThatSkewTheMean) {
  // Small-angle pairs give wild helical axes (the paper: "outlying results that seemed to skew
  // the axes" for the mean).
  SyntheticOptions o;
  o.noiseSdMm = 1.0;
  o.romDeg = 20;
  int meanWorse = 0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    o.seed = seed;
    const auto s = makeSynthetic(o);
    const Fixture fx_data = fixture(s);
  const JointData& data = fx_data.data;
    EstimateOptions opt;
    opt.minPairAngleDeg = 0.5;
    // The reference frame's origin (the cluster centroid, ~100 mm from the axis): the wild axes'
    // points nearest it scatter widely. (About the default origin, a point on the joint's axis,
    // they scatter far less and the mean is no longer reliably the worst.)
    opt.schwartzOrigin = SchwartzOrigin::ReferenceCentroid;
    const Result mean = schwartz(data, allFrames(data), Averaging::Mean, opt);
    const Result median = schwartz(data, allFrames(data), Averaging::Median, opt);
    const Result mode = schwartz(data, allFrames(data), Averaging::Mode, opt);
    ASSERT_TRUE(mean.ok() && median.ok() && mode.ok());
    const double em = axisError(mean, fx_data).distanceMm;
    meanWorse += em > axisError(median, fx_data).distanceMm && em > axisError(mode, fx_data).distanceMm;
  }
  EXPECT_GE(meanWorse, 6);
}

// ---- the Schwartz averages' origin ------------------------------------------------------------

namespace {

/// RMS over `trials` of Eq. 3 (mm) of the Schwartz averages on one cell of the paper's grid.
std::array<double, 3> schwartzRmsMm(int cell, int trials, SchwartzOrigin origin) {
  ReproductionOptions o;
  o.seed = 1;
  o.estimate.schwartzOrigin = origin;
  const std::vector<double> d = cellDistances(o, cell, 0, trials);
  const std::vector<Method>& methods = axisMethods();
  std::array<double, 3> rms{};
  const Method which[3] = {Method::SchwartzMean, Method::SchwartzMedian, Method::SchwartzMode};
  for (int w = 0; w < 3; ++w) {
    const std::size_t m = static_cast<std::size_t>(std::find(methods.begin(), methods.end(), which[w]) - methods.begin());
    double ss = 0;
    for (int t = 0; t < trials; ++t) ss += std::pow(d[static_cast<std::size_t>(t) * methods.size() + m], 2);
    rms[static_cast<std::size_t>(w)] = std::sqrt(ss / trials);
  }
  return rms;
}

int gridCell(Scenario s, Noise n, double rom) {
  const auto& g = reproductionGrid();
  for (std::size_t k = 0; k < g.size(); ++k)
    if (g[k].scenario == s && g[k].noise == n && g[k].romDeg == rom) return static_cast<int>(k);
  return -1;
}

}  // namespace

TEST(Schwartz, JointOriginGivesASmallerEq3ErrorThanTheMovingCentroid) {
  // The paper's scenario B (both segments moving, combined noise) at 10 and 20 degrees: the same
  // seeds with each origin. The moving cluster sits 150 mm from the axis, so the points nearest it
  // spread with the pair axes' tilt, and the median and the mode of the spread points are biased.
  for (double rom : {10.0, 20.0}) {
    const int cell = gridCell(Scenario::B, Noise::Combined, rom);
    ASSERT_GE(cell, 0);
    const auto joint = schwartzRmsMm(cell, 100, SchwartzOrigin::Joint);
    const auto refc = schwartzRmsMm(cell, 100, SchwartzOrigin::ReferenceCentroid);
    const auto movc = schwartzRmsMm(cell, 100, SchwartzOrigin::MovingCentroid);
    for (int w = 0; w < 3; ++w) {
      std::printf("B combined %g deg, Schwartz %s: Eq. 3 RMS joint %.2f mm, reference centroid %.2f, moving centroid %.2f\n",
                  rom, w == 0 ? "mean" : w == 1 ? "median" : "mode", joint[w], refc[w], movc[w]);
      EXPECT_LT(joint[w], movc[w]) << rom << " " << w;
    }
  }
}

TEST(Schwartz, ResultsMoveWithTheLabWhenTheJointIsTheOrigin) {
  SyntheticOptions o;
  o.noiseSdMm = 1.0;
  o.romDeg = 30;
  const auto s = makeSynthetic(o);
  const Eigen::Matrix3d G = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d g(1500.0, -800.0, 2500.0);
  Synthetic moved = s;
  moved.trial = transformed(s.trial, Eigen::Matrix3d::Identity(), g);
  Synthetic turned = s;
  turned.trial = transformed(s.trial, G, g);
  const Fixture f0 = fixture(s), f1 = fixture(moved), f2 = fixture(turned);
  EstimateOptions eo;
  eo.schwartzOrigin = SchwartzOrigin::Joint;
  for (Method m : {Method::SchwartzMean, Method::SchwartzMedian, Method::SchwartzMode}) {
    const Result r0 = estimate(m, f0.data, eo), r1 = estimate(m, f1.data, eo), r2 = estimate(m, f2.data, eo);
    ASSERT_TRUE(r0.ok() && r1.ok() && r2.ok()) << methodName(m);
    // In the lab at frame 0: translated by g, and rotated by G then translated.
    const Line l0 = labAxisAt(r0, f0.data, 0, f0.data.t[0]);
    const Line l1 = labAxisAt(r1, f1.data, 0, f1.data.t[0]);
    const Line l2 = labAxisAt(r2, f2.data, 0, f2.data.t[0]);
    EXPECT_LT(lineAngleDeg(l0.direction, l1.direction), 1e-9) << methodName(m);
    EXPECT_LT((l0.point + g - l1.point).norm(), 1e-6) << methodName(m);
    // A lab rotation turns the local frames (their axes are the lab's at the first frame): the
    // component-wise mean turns with them; the median and the mode are component-wise order
    // statistics and depend on the axes (Schwartz & Rozumalski's averaging), so only the mean is held.
    if (m != Method::SchwartzMean) continue;
    EXPECT_LT(lineAngleDeg(G * l0.direction, l2.direction), 1e-6) << methodName(m);
    EXPECT_LT((G * l0.point + g - l2.point).norm(), 1e-4) << methodName(m);
  }
}

// ---- the vectorised pair arithmetic against a plain reference ---------------------------------

TEST(HelicalPairs, EqualTheAxesFormedOneByOneWithEigenQuaternions) {
  // The pairs are formed row by row in branch-free arithmetic (helical.cpp); here each pair is
  // formed as Woltring's finite helical axis directly, with Eigen's quaternion product and
  // rotation, and the two lists must agree pair for pair, pairs below the minimum angle dropped.
  SyntheticOptions so;
  so.noiseSdMm = 1.0;
  so.gapFraction = 0.05;
  so.romDeg = 15;  // many pairs below the 2 degree minimum, so the packing is exercised
  const auto s = makeSynthetic(so);
  const Fixture fx = fixture(s);
  const JointData& data = fx.data;
  const std::vector<int> sel = allFrames(data);
  const EstimateOptions o;
  const HelicalPairs pairs = helicalPairs(data, sel, o);
  const double minSinHalf = std::sin(0.5 * o.minPairAngleDeg * M_PI / 180.0);
  std::size_t k = 0, dropped = 0;
  for (std::size_t i = 0; i < sel.size(); ++i)
    for (std::size_t j = i + 1; j < sel.size(); ++j) {
      const Eigen::Quaterniond ui = Eigen::Quaterniond(data.Q(sel[i])).normalized();
      const Eigen::Quaterniond uj = Eigen::Quaterniond(data.Q(sel[j])).normalized();
      Eigen::Quaterniond rel = uj * ui.conjugate();
      if (rel.w() < 0) rel.coeffs() = -rel.coeffs();
      const double sinHalf = rel.vec().norm();
      if (!(sinHalf >= minSinHalf)) { ++dropped; continue; }
      const Eigen::Vector3d n = rel.vec() / sinHalf;
      const Eigen::Vector3d t = data.q(sel[j]) - rel * data.q(sel[i]);
      const Eigen::Vector3d sp = 0.5 * (t - n * n.dot(t) + (rel.w() / sinHalf) * n.cross(t));
      ASSERT_LT(k, pairs.size());
      EXPECT_NEAR(pairs.axis(k).n.x(), n.x(), 1e-12);
      EXPECT_NEAR(pairs.axis(k).n.y(), n.y(), 1e-12);
      EXPECT_NEAR(pairs.axis(k).n.z(), n.z(), 1e-12);
      EXPECT_NEAR(pairs.axis(k).s.x(), sp.x(), 1e-7 * (1 + sp.norm()));
      EXPECT_NEAR(pairs.axis(k).s.y(), sp.y(), 1e-7 * (1 + sp.norm()));
      EXPECT_NEAR(pairs.axis(k).s.z(), sp.z(), 1e-7 * (1 + sp.norm()));
      EXPECT_NEAR(pairs.axis(k).sinHalf2, sinHalf * sinHalf, 1e-15);
      ++k;
    }
  EXPECT_EQ(k, pairs.size());
  EXPECT_GT(dropped, 1000u);
  EXPECT_EQ(pairs.considered, static_cast<long long>(sel.size() * (sel.size() - 1) / 2));
}

namespace {

/// The Schwartz mode of one component as helical.cpp defines it, written the plain way: the
/// quartiles from a full sort, linear between ranks (numpy's default percentile), the
/// Freedman-Diaconis histogram over [Q1 - 3 IQR, Q3 + 3 IQR] with bin width 2 IQR / n^(1/3) and
/// one division per sample, its peak (the bin counted twice plus its neighbours, the first
/// maximum), and the plain mean of the samples within one bin width of the peak bin's centre.
double referenceMode(const std::vector<double>& v) {
  const std::size_t n = v.size();
  std::vector<double> sorted = v;
  std::sort(sorted.begin(), sorted.end());
  auto quantile = [&](double p) {
    const double h = static_cast<double>(n - 1) * p;
    const std::size_t i = static_cast<std::size_t>(std::floor(h));
    return i + 1 < n ? sorted[i] + (h - static_cast<double>(i)) * (sorted[i + 1] - sorted[i]) : sorted[i];
  };
  const double q1 = quantile(0.25), q3 = quantile(0.75), iqr = q3 - q1;
  const double h = 2.0 * iqr / std::cbrt(static_cast<double>(n)), a = q1 - 3.0 * iqr, b = q3 + 3.0 * iqr;
  const int bins = std::max(1, std::min(4096, static_cast<int>(std::ceil((b - a) / h))));
  std::vector<long> count(static_cast<std::size_t>(bins), 0);
  for (double x : v)
    if (x >= a && x < b) ++count[static_cast<std::size_t>(std::min(bins - 1, static_cast<int>((x - a) / h)))];
  int best = 0;
  long bestCount = -1;
  for (int k = 0; k < bins; ++k) {
    const long c = 2 * count[k] + (k > 0 ? count[k - 1] : 0) + (k + 1 < bins ? count[k + 1] : 0);
    if (c > bestCount) { bestCount = c; best = k; }
  }
  const double centre = a + (best + 0.5) * h;
  double sum = 0;
  std::size_t m = 0;
  for (double x : v)
    if (std::abs(x - centre) <= h) { sum += x; ++m; }
  return m > 0 ? sum / static_cast<double>(m) : centre;
}

}  // namespace

namespace {

/// The Schwartz mean, median and mode of `pairs` the plain way: the components formed one pair
/// at a time from the pairs' list, their plain average, a full sort for the median and
/// referenceMode for the mode; then the averaged line as schwartz() reports it.
std::array<Line, 3> plainSchwartzAxes(const HelicalPairs& pairs, const JointData& data) {
  const std::size_t n = pairs.size();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(pairs.unweighted.nn);
  const Eigen::Vector3d refDir = es.eigenvectors().col(2);
  const Eigen::Vector3d& O = pairs.schwartzOrigin;
  Eigen::Matrix<double, 6, 1> avg[3];
  for (int c = 0; c < 6; ++c) {
    std::vector<double> v(n);
    double sum = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const HelicalAxis h = pairs.axis(k);
      const double sign = h.n.dot(refDir) < 0 ? -1.0 : 1.0;
      v[k] = c < 3 ? sign * h.n[c] : h.s[c - 3] + h.n[c - 3] * h.n.dot(O) - O[c - 3];
      sum += v[k];
    }
    avg[0][c] = sum / static_cast<double>(n);
    avg[2][c] = referenceMode(v);
    std::sort(v.begin(), v.end());
    avg[1][c] = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  }
  std::array<Line, 3> out;
  for (int w = 0; w < 3; ++w) {
    const Eigen::Vector3d d = avg[w].head<3>().normalized(), p = avg[w].tail<3>();
    out[w].direction = canonicalDirection(d);
    out[w].point = nearestOnLine(O + p - d * d.dot(p), out[w].direction, data.jointRef);
  }
  return out;
}

}  // namespace

TEST(Schwartz, MedianAndMeanEqualASortOfEachComponent) {
  // The median is selected in O(n) (a coarse histogram over a sampled range, then nth_element
  // among the candidates of the buckets holding the middle ranks); it must be the exact median of
  // a full sort (plainSchwartzAxes), for an odd and for an even number of pairs. The mean: the
  // plain average.
  bool seen[2] = {false, false};
  for (int frames = 150; frames < 170 && !(seen[0] && seen[1]); ++frames) {
    SyntheticOptions so;
    so.noiseSdMm = 1.0;
    so.romDeg = 40;
    so.frames = frames;
    const auto s = makeSynthetic(so);
    const Fixture fx = fixture(s);
    const JointData& data = fx.data;
    const std::vector<int> sel = allFrames(data);
    const EstimateOptions o;
    const HelicalPairs pairs = helicalPairs(data, sel, o);
    const std::size_t n = pairs.size();
    ASSERT_GT(n, 1000u);
    if (seen[n % 2]) continue;
    seen[n % 2] = true;
    const std::array<Line, 3> expected = plainSchwartzAxes(pairs, data);
    for (int w : {0, 1}) {
      const Result r = schwartz(data, sel, pairs, w == 0 ? Averaging::Mean : Averaging::Median);
      ASSERT_TRUE(r.ok()) << r.message;
      EXPECT_LT(lineAngleDeg(r.axisRef.direction, expected[w].direction), 1e-9) << n;
      EXPECT_LT((r.axisRef.point - expected[w].point).norm(), 1e-8) << n;
    }
  }
  EXPECT_TRUE(seen[0] && seen[1]);
}

TEST(Schwartz, AllThreeAveragesEqualAPlainImplementationOnAGridTrial) {
  // One trial of the paper's grid per scenario (B combined noise, 20 degrees: ~19 900 pairs; A
  // independent, 5 degrees: many pairs below the minimum angle; A collective, 20 degrees: rigid
  // clusters, so most pairs' direction is exactly the z axis and a direction component's middle
  // ranks are all exactly 1), through the grid's shared path (helicalPairs into reused storage,
  // schwartzAll), against plainSchwartzAxes.
  HelicalPairs reused;  // filled three times: a trial must not see the previous one's pairs
  bool spike = false;
  for (const GridCell& cell : {GridCell{Scenario::B, Noise::Combined, 20.0}, GridCell{Scenario::A, Noise::Independent, 5.0},
                               GridCell{Scenario::A, Noise::Collective, 20.0}}) {
    SimulationOptions so;
    so.scenario = cell.scenario;
    so.noise = cell.noise;
    so.romDeg = cell.romDeg;
    so.seed = 7;
    const SimulatedTrial sim = simulateHinge(so);
    const SegmentPoses ref = estimatePoses(sim.trial, sim.reference), mov = estimatePoses(sim.trial, sim.moving);
    ASSERT_EQ(ref.status, Status::Ok);
    ASSERT_EQ(mov.status, Status::Ok);
    const JointData data = makeJointData(sim.trial, ref, mov);
    const std::vector<int> sel = allFrames(data);
    const EstimateOptions o;
    helicalPairs(data, sel, o, reused);
    const HelicalPairs fresh = helicalPairs(data, sel, o);
    ASSERT_EQ(reused.size(), fresh.size());
    ASSERT_GT(fresh.size(), 1000u);
    const std::size_t n = fresh.size();
    std::size_t unitZ = 0;
    for (std::size_t k = 0; k < n; ++k) unitZ += std::abs(fresh.axis(k).n.z()) == 1.0;
    spike |= unitZ > 3 * n / 4;
    const std::array<Result, 3> all = schwartzAll(data, sel, reused, true);
    const std::array<Line, 3> expected = plainSchwartzAxes(fresh, data);
    for (int w = 0; w < 3; ++w) {
      ASSERT_TRUE(all[w].ok()) << all[w].message;
      EXPECT_LT(lineAngleDeg(all[w].axisRef.direction, expected[w].direction), 1e-9) << w;
      EXPECT_LT((all[w].axisRef.point - expected[w].point).norm(), 1e-9 * (1 + expected[w].point.norm())) << w;
      // The residual: RMS distance of the point to the pair axes, pair by pair.
      double ss = 0;
      for (std::size_t k = 0; k < n; ++k) {
        const HelicalAxis h = fresh.axis(k);
        const Eigen::Vector3d r = all[w].axisRef.point - h.s;
        ss += (r - h.n * h.n.dot(r)).squaredNorm();
      }
      EXPECT_NEAR(all[w].residualRmsMm, std::sqrt(ss / static_cast<double>(n)), 1e-9 * (1 + all[w].residualRmsMm)) << w;
    }
    // And the mean helical axis's sums from the reused storage equal the fresh ones.
    EXPECT_EQ(reused.weighted.nn, fresh.weighted.nn);
    EXPECT_EQ(reused.unweighted.v, fresh.unweighted.v);
  }
  EXPECT_TRUE(spike) << "no trial had most pair directions exactly on the z axis";
}

TEST(Schwartz, AveragesAreExactWhereTheRangeSampleSeesOnlyOneValue) {
  // The coarse histogram that locates the ranks takes its range from every (n / 256)-th sample.
  // Here that sample's middle half is one value, 7.25, in the point's x component, but the
  // component is not: 7.25 sits at exactly the sampled positions, 176 of 5001 values, so neither
  // the median nor a quartile is 7.25. The averages must fall back on the full range and still
  // be exact. Pairs are written by hand (direction near z, points spread over +-100 mm).
  const Fixture fx = fixture(makeSynthetic({}));
  const JointData& data = fx.data;
  const std::vector<int> sel = allFrames(data);
  const std::size_t n = 5001, stride = n / 256;
  HelicalPairs pairs;
  pairs.stride = pairs.count = n;
  pairs.considered = static_cast<long long>(n);
  pairs.columns.assign(HelicalPairs::kColumns * n, 0.0);
  std::uint64_t state = 12345;
  auto uniform = [&] {  // in [-1, 1)
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) * 0x1p-52 - 1.0;
  };
  double* col = pairs.columns.data();
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3d d = Eigen::Vector3d(0.05 * uniform(), 0.05 * uniform(), 1.0).normalized();
    const bool sampled = k % stride == 0 && k / stride >= 40 && k / stride < 216;
    const double x = sampled ? 7.25 : 100.0 * uniform() * std::abs(uniform());
    const double v[7] = {d.x(), d.y(), d.z(), x, 50.0 * uniform(), 20.0 * uniform(), 0.5};
    for (int c = 0; c < 7; ++c) col[c * n + k] = v[c];
    pairs.unweighted.nn += d * d.transpose();
  }
  const std::array<Line, 3> expected = plainSchwartzAxes(pairs, data);
  const Averaging which[3] = {Averaging::Mean, Averaging::Median, Averaging::Mode};
  for (int w = 0; w < 3; ++w) {
    const Result r = schwartz(data, sel, pairs, which[w]);
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_LT(lineAngleDeg(r.axisRef.direction, expected[w].direction), 1e-9) << w;
    EXPECT_LT((r.axisRef.point - expected[w].point).norm(), 1e-9 * (1 + expected[w].point.norm())) << w;
  }
}
