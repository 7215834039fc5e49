// The simulated accuracy (analysis/accuracy.h): its noise measurement, its honesty on simulated
// knees with a different artefact model, and on right_knee.c3d against the bootstrap.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <tuple>
#include <vector>

#include "analysis/accuracy.h"
#include "knee_scoring.h"
#include "readers/recording.h"
#include "test_data.h"

using namespace jointfit;
using namespace jointfit_test;

namespace {

double quantile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const double pos = p * (v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(pos), hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (pos - lo) * (v[hi] - v[lo]);
}

// A virtual hinge with known noise: the joint frame is the reference frame.
VirtualJoint knownJoint(int frames) {
  VirtualJoint j;
  j.shapeRef = Eigen::Matrix3Xd(3, 4);
  j.shapeMov = Eigen::Matrix3Xd(3, 4);
  j.shapeRef << 30, -25, 5, -5, 105, 95, 120, 80, 25, 30, -30, -25;
  j.shapeMov << 25, -30, -5, 10, -155, -145, -170, -130, 30, 20, -25, -30;
  for (int i = 0; i < frames; ++i) {
    const double u = double(i) / frames;
    j.R.push_back(Eigen::AngleAxisd(0.2 * std::sin(6.0 * u), Eigen::Vector3d(0.3, 0.9, 0.1).normalized()).toRotationMatrix());
    j.t.push_back(Eigen::Vector3d(100 * std::sin(4.0 * u), 50 * std::cos(3.0 * u), 800));
    j.Q.push_back(Eigen::AngleAxisd(0.4 * std::sin(2 * M_PI * 2 * u), Eigen::Vector3d::UnitZ()).toRotationMatrix());
    j.q.push_back(Eigen::Vector3d::Zero());  // the axis through the origin of both frames
  }
  return j;
}

}  // namespace

TEST(Accuracy, MeasuresTheNoiseItWasGiven) {
  // Markers from virtualTrial with known independent and collective AR(1) noise; the accuracy
  // estimate's noise model must find them again (SDs to 15%, the independent phi to 0.07).
  const VirtualJoint j = knownJoint(1500);
  MarkerNoise noise;
  noise.independentSdMm[0] = 0.5; noise.independentSdMm[1] = 0.8;
  noise.independentPhi[0] = 0.0; noise.independentPhi[1] = 0.5;
  noise.collectiveSdMm[0] = noise.collectiveSdMm[1] = 2.0;
  noise.collectivePhi[0] = noise.collectivePhi[1] = 0.9;
  const Trial trial = virtualTrial(j, noise, 17);
  AnalysisRequest q;
  q.reference = {0, 1, 2, 3};
  q.moving = {4, 5, 6, 7};
  q.methods = {Method::Sara};
  q.estimate.accuracy = 20;
  const Analysis a = analyse(trial, q);
  ASSERT_EQ(a.status, Status::Ok) << a.message;
  ASSERT_TRUE(a.outputs[0].result.ok()) << a.outputs[0].result.message;
  const AccuracySummary& acc = a.outputs[0].result.accuracy;
  std::printf("measured: independent %.3f/%.3f mm phi %.3f/%.3f; collective %.3f mm phi %.3f\n", acc.independentSdMm[0],
              acc.independentSdMm[1], acc.independentPhi[0], acc.independentPhi[1], acc.collectiveSdMm, acc.collectivePhi);
  EXPECT_NEAR(acc.independentSdMm[0], 0.5, 0.075);
  EXPECT_NEAR(acc.independentSdMm[1], 0.8, 0.12);
  EXPECT_NEAR(acc.independentPhi[0], 0.0, 0.05);
  EXPECT_NEAR(acc.independentPhi[1], 0.5, 0.07);
  EXPECT_NEAR(acc.collectiveSdMm, 2.0, 0.3);
  // The collective noise is simulated from its measured spectrum; phi is the summary lag-1
  // correlation of that spectrum (smoothed, clipped and calibrated: somewhat below the true 0.9).
  EXPECT_GT(acc.collectivePhi, 0.7);
  EXPECT_LT(acc.collectivePhi, 0.95);
  EXPECT_EQ(acc.trials, 20);
  EXPECT_EQ(acc.failed, 0);
  EXPECT_GT(acc.eq3Mm.p95, acc.eq3Mm.median);
  EXPECT_GT(acc.angleDeg.p95, acc.angleDeg.median);
}

TEST(Accuracy, IsSeededAndOffUnlessAsked) {
  KneeOptions ko;
  const Knee k = makeKnee(ko);
  EstimateOptions o;
  EXPECT_EQ(scoreKnee(k, Method::Sara, o).result.accuracy.trials, 0);
  o.accuracy = 10;
  const KneeScore a = scoreKnee(k, Method::Sara, o), b = scoreKnee(k, Method::Sara, o);
  ASSERT_TRUE(a.ok && b.ok);
  EXPECT_EQ(a.result.accuracy.eq3Mm.p95, b.result.accuracy.eq3Mm.p95);
  o.accuracySeed = 2;
  EXPECT_NE(scoreKnee(k, Method::Sara, o).result.accuracy.eq3Mm.p95, a.result.accuracy.eq3Mm.p95);
}

// The honesty test (issue 10, item 3). Simulated knees (SARA) and ball joints (SCoRE) with
// collective, temporally correlated skin artefact of 1-6 mm at RoM 8-60 deg, made by
// artefact_knee.h's smooth model (Gaussian-smoothed noise plus a sinusoid, unequal on the two
// clusters), not the AR(1) the accuracy estimate simulates, and with other seeds. For each
// configuration the true error distribution is found by re-simulating it with fresh artefact
// draws; on held-back draws of the same configuration, the reported p95 must lie above the true
// error in >= 80% of trials, and the median ratio reported p95 / true p95 must be in [0.5, 2].
TEST(Accuracy, ReportedP95CoversAndIsCalibratedOnKneesWithSmoothArtefact) {
  const int truthDraws = 40, heldBack = 3, K = 50;
  const auto t0 = std::chrono::steady_clock::now();
  for (Method method : {Method::Sara, Method::Score}) {
    const bool axis = isAxisMethod(method);
    std::vector<double> ratioEq3, ratioAngle;
    int covered[2] = {0, 0}, n = 0;
    int config = 0;
    for (double rom : {8.0, 15.0, 30.0, 60.0}) {
      for (double art : {1.0, 3.0, 6.0}) {
        ++config;
        KneeOptions ko;
        ko.romDeg = rom;
        ko.artefactMm = art;
        ko.ball = !axis;
        ko.motionSeed = mixSeed(424242, config, axis);
        std::vector<double> trueA, trueB;  // eq3 / angle (axes) or distance (centres)
        EstimateOptions plain;
        for (int d = 0; d < truthDraws; ++d) {
          ko.artefactSeed = mixSeed(777, config, d);
          const KneeScore s = scoreKnee(makeKnee(ko), method, plain);
          if (!s.ok) continue;
          trueA.push_back(axis ? s.eq3Mm : s.pointMm);
          trueB.push_back(s.angleDeg);
        }
        ASSERT_GE(trueA.size(), truthDraws * 0.9) << "rom " << rom << " artefact " << art;
        const double p95A = quantile(trueA, 0.95), p95B = quantile(trueB, 0.95);
        for (int h = 0; h < heldBack; ++h) {
          ko.artefactSeed = mixSeed(31337, config, h);
          EstimateOptions withAccuracy;
          withAccuracy.accuracy = K;
          // The observed part's calibration: this model has no angle-locked artefact, so the
          // literature prior (which widens the angle most) is left out here;
          // artefact_calibration_test.cpp calibrates the whole figure with it.
          withAccuracy.artefactPrior = ArtefactPrior::None;
          withAccuracy.accuracySeed = mixSeed(5, config, h);
          const KneeScore s = scoreKnee(makeKnee(ko), method, withAccuracy);
          ASSERT_TRUE(s.ok) << "rom " << rom << " artefact " << art;
          const AccuracySummary& acc = s.result.accuracy;
          const double repA = axis ? acc.eq3Mm.p95 : acc.centreMm.p95, errA = axis ? s.eq3Mm : s.pointMm;
          ++n;
          covered[0] += errA <= repA;
          ratioEq3.push_back(repA / p95A);
          if (axis) {
            covered[1] += s.angleDeg <= acc.angleDeg.p95;
            ratioAngle.push_back(acc.angleDeg.p95 / p95B);
          }
          std::printf("%s rom %2.0f art %.0f: true err %7.2f, reported p95 %7.2f (median %6.2f), true p95 %7.2f%s\n",
                      methodName(method), rom, art, errA, repA, axis ? acc.eq3Mm.median : acc.centreMm.median, p95A,
                      errA <= repA ? "" : "  NOT COVERED");
        }
      }
    }
    const double medianRatio = quantile(ratioEq3, 0.5);
    std::printf("%s: %s coverage %.2f (%d trials), median ratio reported/true p95 %.2f", methodName(method),
                axis ? "Eq. 3" : "centre", double(covered[0]) / n, n, medianRatio);
    if (axis) std::printf("; angle coverage %.2f, median ratio %.2f", double(covered[1]) / n, quantile(ratioAngle, 0.5));
    std::printf("\n");
    EXPECT_GE(covered[0], 0.8 * n) << methodName(method);
    EXPECT_GE(medianRatio, 0.5) << methodName(method);
    EXPECT_LE(medianRatio, 2.0) << methodName(method);
    if (axis) {
      EXPECT_GE(covered[1], 0.8 * n);
      EXPECT_GE(quantile(ratioAngle, 0.5), 0.5);
      EXPECT_LE(quantile(ratioAngle, 0.5), 2.0);
    }
  }
  std::printf("honesty test: %.1f s\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
}

// right_knee.c3d: the expected error is reported and larger than the (block) bootstrap's cone
// and spread, which see precision only.
TEST(Accuracy, RightKneeExpectedErrorExceedsTheBootstrapCone) {
  const std::string path = dataPath("c3d/right_knee.c3d");
  const std::vector<std::uint8_t> bytes = loadBytes(path);
  ASSERT_FALSE(bytes.empty()) << path;
  const ReadOutcome rd = readAny(bytes.data(), bytes.size(), "right_knee.c3d");
  ASSERT_TRUE(rd.ok) << rd.error.message;
  const Trial& trial = rd.recording.trial;
  AnalysisRequest q;
  for (const char* l : {"RTHI1", "RTHI2", "RTHI3"}) q.reference.push_back(trial.find(l));
  for (const char* l : {"RLEG1", "RLEG2", "RLEG3"}) q.moving.push_back(trial.find(l));
  for (int m : q.reference) ASSERT_GE(m, 0);
  for (int m : q.moving) ASSERT_GE(m, 0);
  q.methods = {Method::Sara};
  q.estimate.bootstrap = 200;
  q.estimate.accuracy = 100;
  const auto t0 = std::chrono::steady_clock::now();
  const Analysis a = analyse(trial, q);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(a.status, Status::Ok) << a.message;
  const Result& r = a.outputs[0].result;
  ASSERT_TRUE(r.ok()) << r.message;
  q.estimate.bootstrapMode = BootstrapMode::Frames;
  q.estimate.accuracy = 0;
  const Result frames = analyse(trial, q).outputs[0].result;
  const AccuracySummary& acc = r.accuracy;
  std::printf("right_knee SARA (%d frames, %.2f s): bootstrap block %d frames: cone %.3f deg, spread %.2f mm; "
              "frame-wise: cone %.3f deg, spread %.2f mm\n",
              r.framesUsed, s, r.bootstrap.blockLength, r.bootstrap.coneHalfAngleDeg, r.bootstrap.pointSpreadMm,
              frames.bootstrap.coneHalfAngleDeg, frames.bootstrap.pointSpreadMm);
  std::printf("  expected error (%d trials, %d failed): Eq. 3 median %.2f p95 %.2f mm, angle median %.3f p95 %.3f deg\n",
              acc.trials, acc.failed, acc.eq3Mm.median, acc.eq3Mm.p95, acc.angleDeg.median, acc.angleDeg.p95);
  std::printf("  noise: independent %.3f / %.3f mm (phi %.3f / %.3f), collective %.3f mm (phi %.3f), rotation %.3f deg (phi %.3f)\n",
              acc.independentSdMm[0], acc.independentSdMm[1], acc.independentPhi[0], acc.independentPhi[1], acc.collectiveSdMm,
              acc.collectivePhi, acc.rotationSdDeg, acc.rotationPhi);
  EXPECT_EQ(acc.trials, 100);
  EXPECT_LE(acc.failed, 5);
  EXPECT_GT(acc.collectiveSdMm, 0.0);
  EXPECT_GT(acc.angleDeg.p95, r.bootstrap.coneHalfAngleDeg);
  EXPECT_GT(acc.eq3Mm.p95, r.bootstrap.pointSpreadMm);
  EXPECT_GE(r.bootstrap.blockLength, 2);  // the real residuals are correlated in time
}

// On a long trial the simulated trials report their count as they run, within the step the
// expected error already has (analysis.cpp); a short trial's progress is the steps alone.
TEST(Accuracy, ReportsTheSimulatedTrialsAsTheyRunOnALongTrial) {
  for (int frames : {2000, 25000}) {
    SimulationOptions so;
    so.scenario = Scenario::B;
    so.frames = frames;
    so.noiseSdMm = 0.5;
    so.seed = 8;
    const SimulatedTrial sim = simulateHinge(so);
    AnalysisRequest q;
    q.reference = sim.reference;
    q.moving = sim.moving;
    q.methods = {Method::Sara};
    q.estimate.accuracy = 40;
    std::vector<std::tuple<int, int, std::string>> calls;
    q.progress = [&](int done, int total, const std::string& stage) { calls.emplace_back(done, total, stage); };
    const Analysis a = analyse(sim.trial, q);
    ASSERT_EQ(a.status, Status::Ok) << a.message;
    ASSERT_GE(calls.size(), 2u);
    EXPECT_EQ(calls[0], std::make_tuple(0, 2, std::string("sara")));
    EXPECT_EQ(calls[1], std::make_tuple(1, 2, std::string("sara: expected error (40 simulated trials)")));
    if (frames < 20000) {
      EXPECT_EQ(calls.size(), 2u);
      continue;
    }
    ASSERT_EQ(calls.size(), 2u + 19u);  // every 2nd of 40, from the 2nd to the 38th
    for (std::size_t i = 2; i < calls.size(); ++i) {
      const int k = 2 * static_cast<int>(i - 1);
      EXPECT_EQ(calls[i], std::make_tuple(1, 2, "sara: expected error (" + std::to_string(k) + " of 40 simulated trials)"));
    }
    EXPECT_EQ(a.outputs[0].result.accuracy.trials, 40);
  }
}

// The literature prior (issue 33): its own part of the expected error, combined into the p95 in
// quadrature; none leaves the observed figure alone; high adds more than typical; seeded.
TEST(Accuracy, AddsTheAngleLockedPriorAsItsOwnPart) {
  KneeOptions ko;
  ko.romDeg = 30;
  ko.artefactMm = 2;
  const Knee k = makeKnee(ko);
  EstimateOptions o;
  o.accuracy = 20;
  o.artefactPrior = ArtefactPrior::None;
  const KneeScore none = scoreKnee(k, Method::Sara, o);
  o.artefactPrior = ArtefactPrior::Typical;
  const KneeScore typical = scoreKnee(k, Method::Sara, o);
  o.artefactPrior = ArtefactPrior::High;
  const KneeScore high = scoreKnee(k, Method::Sara, o);
  ASSERT_TRUE(none.ok && typical.ok && high.ok);
  const AccuracySummary &n = none.result.accuracy, &t = typical.result.accuracy, &h = high.result.accuracy;
  EXPECT_EQ(n.artefactPrior, "none");
  EXPECT_EQ(t.artefactPrior, "typical");
  EXPECT_EQ(n.priorEq3Mm.p95, 0.0);
  EXPECT_EQ(n.eq3Mm.p95, n.observedEq3Mm.p95);
  // The observed part does not depend on the prior (its trials are the same).
  EXPECT_EQ(t.observedEq3Mm.p95, n.observedEq3Mm.p95);
  EXPECT_GT(t.priorEq3Mm.p95, 0.0);
  EXPECT_GT(t.priorAngleDeg.p95, 0.0);
  EXPECT_NEAR(t.eq3Mm.p95, std::hypot(t.observedEq3Mm.p95, t.priorEq3Mm.p95), 1e-9);
  EXPECT_GT(h.priorEq3Mm.p95, t.priorEq3Mm.p95);
  EXPECT_GT(t.priorMm[0], 0.0);
  EXPECT_NE(t.collectiveSplit, "equal");  // the worse of the extreme splits
  std::printf("observed p95 %.2f mm, prior typical %.2f mm (%.2f / %.2f mm), high %.2f mm; split %s, bias %.2f mm\n",
              t.observedEq3Mm.p95, t.priorEq3Mm.p95, t.priorMm[0], t.priorMm[1], h.priorEq3Mm.p95, t.collectiveSplit.c_str(),
              t.biasCorrectionMm);
  // The verdict names the prior's part.
  ASSERT_FALSE(typical.result.quality.reasons.empty());
  EXPECT_NE(typical.result.quality.reasons[0].find("from artefact the data cannot show (literature prior, typical)"), std::string::npos);
}

// The verdict: from the expected error when it is computed, and says so when it is not.
TEST(Accuracy, VerdictFollowsTheExpectedErrorOrSaysItWasNotComputed) {
  KneeOptions ko;
  ko.romDeg = 60;
  ko.artefactMm = 0.5;
  ko.noiseMm = 0.2;
  const Knee k = makeKnee(ko);
  EstimateOptions o;
  const KneeScore plain = scoreKnee(k, Method::Sara, o);
  ASSERT_TRUE(plain.ok);
  EXPECT_EQ(plain.result.quality.verdict, "fair");
  ASSERT_FALSE(plain.result.quality.reasons.empty());
  EXPECT_NE(plain.result.quality.reasons[0].find("expected error was not computed"), std::string::npos);
  o.accuracy = 20;
  const KneeScore clean = scoreKnee(k, Method::Sara, o);
  ASSERT_TRUE(clean.ok);
  EXPECT_EQ(clean.result.quality.verdict, "good") << clean.result.quality.reasons[0];
  // A small RoM with much artefact: poor.
  ko.romDeg = 8;
  ko.artefactMm = 6;
  const KneeScore bad = scoreKnee(makeKnee(ko), Method::Sara, o);
  ASSERT_TRUE(bad.ok);
  EXPECT_EQ(bad.result.quality.verdict, "poor") << bad.result.quality.reasons[0];
  EXPECT_FALSE(bad.result.quality.advice.empty());
}

// Low RoM under white noise (issue 33, item 6): SARA's own noise bias at 10 deg. The expected
// error, with its bias correction (the virtual truth moved back by the mean simulated shift), must
// cover the true Eq. 3 error of most fresh draws (the prior left out: the model has no
// angle-locked artefact). On this knee the correction applies in every trial and moves the median
// ratio from 1.09 to 1.17; the coverage is 12 of 12 with or without it.
TEST(Accuracy, BiasCorrectedAtLowRomUnderWhiteNoise) {
  KneeOptions ko;
  ko.romDeg = 10;
  ko.artefactMm = 0.0;
  ko.noiseMm = 0.6;
  ko.motionSeed = 99;
  std::vector<double> trueErr;
  for (int d = 0; d < 40; ++d) {
    ko.artefactSeed = mixSeed(4242, d);
    const KneeScore s = scoreKnee(makeKnee(ko), Method::Sara, EstimateOptions{});
    if (s.ok) trueErr.push_back(s.eq3Mm);
  }
  ASSERT_GE(trueErr.size(), 36u);
  const double p95 = quantile(trueErr, 0.95);
  int covered = 0, n = 0, corrected = 0;
  std::vector<double> ratio;
  for (int h = 0; h < 12; ++h) {
    ko.artefactSeed = mixSeed(777, h);
    EstimateOptions o;
    o.accuracy = 40;
    o.accuracySeed = mixSeed(3, h);
    o.artefactPrior = ArtefactPrior::None;
    const KneeScore s = scoreKnee(makeKnee(ko), Method::Sara, o);
    if (!s.ok) continue;
    ++n;
    covered += s.eq3Mm <= s.result.accuracy.eq3Mm.p95;
    corrected += s.result.accuracy.biasCorrectionMm > 0;
    ratio.push_back(s.result.accuracy.eq3Mm.p95 / p95);
  }
  std::printf("low RoM white noise: %d of %d covered, median ratio %.2f, bias-corrected in %d\n", covered, n, quantile(ratio, 0.5),
              corrected);
  ASSERT_GE(n, 10);
  EXPECT_GE(covered, 0.75 * n);
  EXPECT_GE(quantile(ratio, 0.5), 0.75);
}
