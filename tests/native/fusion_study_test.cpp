// analysis/fusion_study.h, teaching mode's study: the figures the page shows are checked here.
//  - The scoring: each subject's three errors recomputed from the same analysis with this file's
//    own rigid fit (Eigen::umeyama) and its own Eq. 3, against the study's truth.
//  - The truth: without artefact and with a large RoM the functional estimate lands on it
//    (a truth placed anywhere else would not be found), and the hip's anatomical error is the
//    individual deviation from the regression the study draws.
//  - The lesson: at the smallest RoM the anatomy beats the functional estimate, at the largest
//    the functional estimate beats the anatomy, and the fused answer is never more than 1.2x the
//    better of the two; its stated p95 covers its true error in >= 80 % of the subjects.
//  - The same subjects at every RoM; the same numbers from the same seed.
#include "analysis/fusion_study.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "analysis/analysis.h"

using namespace jointfit;
using Eigen::Vector3d;

namespace {

// Eq. 3 of Ehrig et al. 2007, this file's own: the RMS in-plane distance between the estimate's
// and the true axis' intersections with the planes z = +-10 mm (the truth is the design z axis).
double eq3AboutZ(const Line& l) {
  const Vector3d d = l.direction.normalized();
  if (std::abs(d.z()) < 1e-9) return INFINITY;
  double s2 = 0;
  for (double h : {-10.0, 10.0}) {
    const Vector3d x = l.point + ((h - l.point.z()) / d.z()) * d;
    s2 += x.x() * x.x() + x.y() * x.y();
  }
  return std::sqrt(s2 / 2);
}

struct Mapping {
  Eigen::Matrix3d R;
  Vector3d t;
  Vector3d point(const Vector3d& x) const { return R * x + t; }
  Line line(const Line& l) const { return {point(l.point), R * l.direction}; }
};

// Reference local frame -> design frame, by Eigen's own rigid fit of the noise-free markers.
Mapping toDesign(const Analysis& a, const FusionStudyTrial& t) {
  const Eigen::Matrix4d T = Eigen::umeyama(a.reference.shapeLocal, t.referenceDesign, false);
  return {T.topLeftCorner<3, 3>(), T.topRightCorner<3, 1>()};
}

Analysis analyseFused(const FusionStudyTrial& t, const FusionStudyOptions& o) {
  AnalysisRequest q;
  q.reference = t.reference;
  q.moving = t.moving;
  q.methods = {Method::Fused};
  q.estimate.accuracy = o.accuracyTrials;
  q.anatomy.joint = o.joint;
  q.anatomy.side = Side::Right;
  return analyse(t.trial, q);
}

}  // namespace

TEST(FusionStudy, ScoresRecomputedIndependently) {
  for (JointName joint : {JointName::Knee, JointName::Hip}) {
    FusionStudyOptions o;
    o.joint = joint;
    o.romDeg = 15;
    o.accuracyTrials = 20;
    for (int k = 0; k < 2; ++k) {
      const FusionStudyTrial t = fusionStudyTrial(o, k);
      const FusionStudyScore s = scoreFusionStudyTrial(t, o);
      ASSERT_TRUE(s.message.empty()) << s.message;
      const Analysis a = analyseFused(t, o);
      ASSERT_EQ(a.outputs.size(), 1u);
      const Result& r = a.outputs[0].result;
      ASSERT_TRUE(r.ok()) << r.message;
      const Mapping m = toDesign(a, t);
      if (joint == JointName::Knee) {
        EXPECT_NEAR(s.functionalMm, eq3AboutZ(m.line(r.fusion.functionalAxis)), 1e-6);
        EXPECT_NEAR(s.anatomicalMm, eq3AboutZ(m.line(r.fusion.anatomicalAxis)), 1e-6);
        EXPECT_NEAR(s.fusedMm, eq3AboutZ(m.line(r.axisRef)), 1e-6);
        EXPECT_EQ(s.fusedP95Mm, r.accuracy.eq3Mm.p95);
      } else {
        EXPECT_NEAR(s.functionalMm, (m.point(r.fusion.functionalCentre) - t.centre).norm(), 1e-6);
        EXPECT_NEAR(s.anatomicalMm, (m.point(r.fusion.anatomicalCentre) - t.centre).norm(), 1e-6);
        EXPECT_NEAR(s.fusedMm, (m.point(r.centreRef) - t.centre).norm(), 1e-6);
        EXPECT_EQ(s.fusedP95Mm, r.accuracy.centreMm.p95);
      }
      EXPECT_GT(s.anatomicalWeight, 0.0);
      EXPECT_LT(s.anatomicalWeight, 1.0);
    }
  }
}

TEST(FusionStudy, TheTruthIsWhereTheMotionSaysItIs) {
  for (JointName joint : {JointName::Knee, JointName::Hip}) {
    FusionStudyOptions o;
    o.joint = joint;
    o.romDeg = 90;
    o.artefactMm = 0;
    o.accuracyTrials = 10;
    const FusionStudyScore s = scoreFusionStudyTrial(fusionStudyTrial(o, 0), o);
    ASSERT_TRUE(s.message.empty()) << s.message;
    EXPECT_LT(s.functionalMm, 1.0) << (joint == JointName::Hip ? "hip" : "knee");
  }
  // The hip's pelvis is the ISB frame itself: its Harrington prediction from the trial's markers
  // (this file's copy of the regression) differs from the truth by the drawn deviation, whose
  // 3-D RMS the prior states as about 12 mm.
  FusionStudyOptions o;
  o.joint = JointName::Hip;
  o.artefactMm = 0;
  double sum2 = 0;
  const int n = 40;
  for (int k = 0; k < n; ++k) {
    const FusionStudyTrial t = fusionStudyTrial(o, k);
    const Eigen::Matrix3Xd& p = t.referenceDesign;  // RASI, LASI, RPSI, LPSI
    const double pw = (p.col(0) - p.col(1)).norm();
    const double pd = (0.5 * (p.col(0) + p.col(1)) - 0.5 * (p.col(2) + p.col(3))).norm();
    const Vector3d predicted(-0.24 * pd - 9.9, -0.30 * pw - 10.9, 0.33 * pw + 7.3);
    sum2 += (t.centre - predicted).squaredNorm();
  }
  EXPECT_NEAR(std::sqrt(sum2 / n), 12.0, 3.5);
}

TEST(FusionStudy, SmallRomNeedsTheAnatomy) {
  struct Case {
    JointName joint;
    double small, large;
  };
  for (const Case c : {Case{JointName::Knee, 5, 90}, Case{JointName::Hip, 5, 60}}) {
    FusionStudyOptions o;
    o.joint = c.joint;
    o.trials = 10;
    o.accuracyTrials = 30;
    int covered = 0, scored = 0;
    for (double rom : {c.small, 20.0, c.large}) {
      o.romDeg = rom;
      const FusionStudySummary s = fusionStudy(o);
      const char* name = c.joint == JointName::Hip ? "hip" : "knee";
      EXPECT_EQ(s.failures, 0) << name << " " << rom;
      const double better = std::min(s.functionalMm.median, s.anatomicalMm.median);
      EXPECT_LE(s.fusedMm.median, 1.2 * better) << name << " at " << rom << " deg";
      if (rom == c.small) EXPECT_LT(s.anatomicalMm.median, s.functionalMm.median) << name;
      if (rom == c.large) EXPECT_LT(s.functionalMm.median, s.anatomicalMm.median) << name;
      // The prior's share falls as the RoM grows.
      if (rom == c.small) EXPECT_GT(s.anatomicalWeight, 0.6) << name;
      if (rom == c.large) EXPECT_LT(s.anatomicalWeight, 0.4) << name;
      covered += static_cast<int>(std::lround(s.coverage * (s.trials - s.failures)));
      scored += s.trials - s.failures;
    }
    EXPECT_GE(covered, 0.8 * scored);
  }
}

TEST(FusionStudy, SameSubjectsAtEveryRomAndSameNumbersFromTheSameSeed) {
  FusionStudyOptions o;
  o.trials = 3;
  o.accuracyTrials = 10;
  o.romDeg = 10;
  const FusionStudySummary a = fusionStudy(o);
  o.romDeg = 40;
  const FusionStudySummary b = fusionStudy(o);
  const FusionStudySummary b2 = fusionStudy(o);
  ASSERT_EQ(a.scores.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    // The epicondyles are the same palpation at both RoMs; the skin moves them alike, so the
    // anatomical error differs only by how the artefact averages over the two motions.
    EXPECT_NEAR(a.scores[k].anatomicalMm, b.scores[k].anatomicalMm, 1.0);
    EXPECT_EQ(b.scores[k].fusedMm, b2.scores[k].fusedMm);
    EXPECT_NE(a.scores[k].functionalMm, b.scores[k].functionalMm);
  }
  o.seed = 2;
  EXPECT_NE(fusionStudy(o).scores[0].anatomicalMm, b.scores[0].anatomicalMm);
}
