// Per-marker rigidity (pose/marker_rigidity.h), its use in analyse() and suggestSegments(), and
// the near-collinearity check relative to the noise (pose/pose.h).
#include "pose/marker_rigidity.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "analysis/analysis.h"
#include "estimators/geometry.h"
#include "joint_test_support.h"
#include "analysis/segments.h"
#include "readers/recording.h"
#include "test_data.h"
#include "util/rng.h"

using namespace jointfit;

namespace {

constexpr double kPiT = 3.14159265358979323846;

// A knee: thigh (reference) markers T1..T4 rigid, plus T5 at the lateral epicondyle sliding
// along the thigh's long axis by slideMm * (flexion / RoM); shank (moving) S1..S4. Flexion
// follows a sinusoid over [0, romDeg]; the thigh moves globally; independent noise on every
// coordinate. Marker indices: T1..T5 = 0..4, S1..S4 = 5..8.
struct SlidingKnee {
  Trial trial;
  std::vector<int> thigh{0, 1, 2, 3, 4}, shank{5, 6, 7, 8};
  double slideRmsMm = 0;  // RMS of the simulated slide about its mean
};

SlidingKnee makeSlidingKnee(double slideMm, double noiseMm, std::uint64_t seed, int frames = 300,
                            double romDeg = 60.0) {
  using Eigen::Vector3d;
  Rng rng(seed);
  SlidingKnee k;
  // Joint frame: axis z through the origin; the thigh is +y, the shank -y.
  const std::vector<Vector3d> thigh = {{35, 180, 40}, {-30, 200, 45}, {10, 260, -35}, {-20, 150, -40},
                                       {0, 40, 55}};  // T5 near the joint, lateral
  const std::vector<Vector3d> shank = {{30, -150, 35}, {-35, -140, 25}, {-5, -200, -30}, {15, -120, -35}};
  k.trial.frames = frames;
  k.trial.markers = 9;
  k.trial.labels = {"T1", "T2", "T3", "T4", "T5", "K1", "K2", "K3", "K4"};
  k.trial.rateHz = 100;
  k.trial.xyz.resize(static_cast<std::size_t>(frames) * 27);
  const Vector3d c0(100, -50, 800);
  std::vector<double> slide(frames);
  double mean = 0;
  for (int f = 0; f < frames; ++f) {
    const double u = 0.5 - 0.5 * std::cos(2 * kPiT * 2.5 * f / (frames - 1));  // 0..1, 2.5 cycles
    const double flex = romDeg * u;
    slide[f] = slideMm * u;
    mean += slide[f];
    const Eigen::Matrix3d G = (Eigen::AngleAxisd(0.3 * std::sin(0.01 * f), Vector3d(0.2, 0.1, 1).normalized()) *
                               Eigen::AngleAxisd(0.2 * std::cos(0.013 * f), Vector3d::UnitX()))
                                  .toRotationMatrix();
    const Vector3d g(100 * std::sin(0.02 * f), 50 * std::cos(0.017 * f), 20 * std::sin(0.03 * f));
    const Eigen::Matrix3d Rk = Eigen::AngleAxisd(-flex * kPiT / 180, Vector3d::UnitZ()).toRotationMatrix();
    auto put = [&](int m, const Vector3d& xj) {
      const Vector3d x = G * xj + c0 + g;
      for (int c = 0; c < 3; ++c)
        k.trial.xyz[(static_cast<std::size_t>(f) * 9 + m) * 3 + c] = x[c] + noiseMm * rng.normal();
    };
    for (int m = 0; m < 5; ++m) put(m, thigh[m] + (m == 4 ? Vector3d(0, slide[f], 0) : Vector3d::Zero()));
    for (int m = 0; m < 4; ++m) put(5 + m, Rk * shank[m]);
  }
  mean /= frames;
  double ss = 0;
  for (double s : slide) ss += (s - mean) * (s - mean);
  k.slideRmsMm = std::sqrt(ss / frames);
  return k;
}

AnalysisRequest kneeRequest(const SlidingKnee& k) {
  AnalysisRequest q;
  q.reference = k.thigh;
  q.moving = k.shank;
  q.methods = {Method::Sara};
  return q;
}

std::vector<std::string> namesOf(const Trial& t, const Analysis& a) {
  std::vector<std::string> v;
  for (const auto& n : a.nonRigidMarkers) v.push_back(t.labels[n.motion.marker]);
  return v;
}

bool readTrial(const std::string& path, Trial& out) {
  const auto bytes = jointfit_test::loadBytes(path);
  if (bytes.empty()) return false;
  const ReadOutcome r = readAny(bytes.data(), bytes.size(), path);
  if (!r.ok) return false;
  out = r.recording.trial;
  return true;
}

std::vector<int> indicesOf(const Trial& t, const std::vector<std::string>& labels) {
  std::vector<int> v;
  for (const auto& l : labels) {
    const int i = t.find(l);
    EXPECT_GE(i, 0) << l;
    if (i >= 0) v.push_back(i);
  }
  return v;
}

}  // namespace

// A thigh marker that slides 10 mm with flexion is named, with a motion close to the simulated
// one, and the four rigid thigh markers and the shank are not.
TEST(MarkerRigidity, NamesASlidingMarkerWithItsSimulatedRms) {
  for (double noise : {0.5, 1.0}) {
    for (std::uint64_t seed : {1u, 2u, 3u}) {
      const SlidingKnee k = makeSlidingKnee(10.0, noise, seed);
      const Analysis a = analyse(k.trial, kneeRequest(k));
      ASSERT_EQ(a.status, Status::Ok) << a.message;
      ASSERT_EQ(a.nonRigidMarkers.size(), 1u) << "noise " << noise << " seed " << seed;
      const NonRigidMarker& n = a.nonRigidMarkers[0];
      EXPECT_EQ(k.trial.labels[n.motion.marker], "T5");
      EXPECT_FALSE(n.moving);
      EXPECT_EQ(n.motion.relativeTo, (std::vector<int>{0, 1, 2, 3}));
      // The noise-corrected motion is the slide's RMS (3.54 mm); the raw RMS adds the noise.
      EXPECT_NEAR(n.motion.motionMm, k.slideRmsMm, 0.1 * k.slideRmsMm) << "noise " << noise;
      EXPECT_NEAR(n.motion.rmsMm, std::hypot(k.slideRmsMm, n.motion.expectedRmsMm), 0.1 * k.slideRmsMm);
      EXPECT_GT(n.motion.angleR2, 0.5);
      // The expected RMS comes from the cluster's noise: sigma * sqrt(3 + 3/4 + lever), the lever
      // large for T5 (150 mm from the core's centroid): about 2.8 sigma.
      EXPECT_NEAR(a.referenceRigidity.noiseMm, noise, 0.15 * noise);
      EXPECT_GT(n.motion.expectedRmsMm, 2.4 * noise);
      EXPECT_LT(n.motion.expectedRmsMm, 3.2 * noise);
      // One warning per marker, first in every result's warnings.
      ASSERT_FALSE(a.outputs.empty());
      ASSERT_FALSE(a.outputs[0].result.warnings.empty());
      EXPECT_EQ(a.outputs[0].result.warnings[0].rfind("T5 moves ", 0), 0u) << a.outputs[0].result.warnings[0];
      EXPECT_NE(a.outputs[0].result.warnings[0].find("relative to T1,T2,T3,T4"), std::string::npos);
      if (seed == 1)
        std::printf("sliding marker, noise %.1f mm: simulated %.2f mm RMS, reported %.2f mm RMS (motion %.2f, "
                    "expected %.2f, angle R2 %.2f)\n", noise, k.slideRmsMm, n.motion.rmsMm, n.motion.motionMm,
                    n.motion.expectedRmsMm, n.motion.angleR2);
    }
  }
}

// No false positives: rigid clusters at 0.2-2 mm noise name no marker, in either segment.
TEST(MarkerRigidity, NamesNoMarkerOfRigidClustersAtAnyNoiseLevel) {
  for (double noise : {0.2, 0.5, 1.0, 2.0})
    for (std::uint64_t seed : {11u, 12u, 13u, 14u}) {
      const SlidingKnee k = makeSlidingKnee(0.0, noise, seed);
      const Analysis a = analyse(k.trial, kneeRequest(k));
      ASSERT_EQ(a.status, Status::Ok) << a.message;
      EXPECT_TRUE(a.nonRigidMarkers.empty()) << "noise " << noise << " seed " << seed << ": "
                                             << (a.nonRigidMarkers.empty() ? "" : nonRigidWarning(k.trial, a.nonRigidMarkers[0].motion));
      for (const MarkerMotion& m : a.referenceRigidity.markers) EXPECT_LT(m.rmsMm / m.expectedRmsMm, 1.3);
    }
}

// The three-marker case: a slider changes both of its distances while the third stays
// constant; it is named (distances only), and a rigid triangle is not. A triangle needs
// rms >= 8 x expected (its noise comes from one distance, the steadiest, biased low): at
// 0.1 mm noise the 3.5 mm slide is about 10x and named; at 0.5 mm (about 2x) it is not, which
// the test also pins down.
TEST(MarkerRigidity, ThreeMarkerClusterNamesTheMarkerOppositeTheSteadyDistance) {
  {
    const SlidingKnee k = makeSlidingKnee(10.0, 0.5, 5);
    const ClusterRigidity r = assessMarkerRigidity(k.trial, {0, 2, 4}, 0, k.trial.frames - 1);
    ASSERT_TRUE(r.assessed);
    EXPECT_TRUE(r.nonRigid.empty());
    EXPECT_GT(r.markers[2].rmsMm / r.markers[2].expectedRmsMm, 1.5);
    EXPECT_LT(r.markers[2].rmsMm / r.markers[2].expectedRmsMm, 8.0);
  }
  const SlidingKnee k = makeSlidingKnee(10.0, 0.1, 5);
  const ClusterRigidity slid = [&] {
    const Analysis a = analyse(k.trial, kneeRequest(k));
    std::vector<double> angle(static_cast<std::size_t>(k.trial.frames), NAN);
    for (std::size_t i = 0; i < a.data.frames.size(); ++i) angle[a.data.frames[i]] = a.motion.angleDeg[i];
    return assessMarkerRigidity(k.trial, {0, 2, 4}, 0, k.trial.frames - 1, &angle);
  }();
  ASSERT_TRUE(slid.assessed) << slid.message;
  ASSERT_EQ(slid.nonRigid, std::vector<int>{4});
  const MarkerMotion& m = slid.markers[2];
  EXPECT_TRUE(m.triangle);
  std::printf("three markers, 0.1 mm noise: simulated %.2f mm RMS, reported %.2f mm (motion %.2f, expected %.2f)\n",
              k.slideRmsMm, m.rmsMm, m.motionMm, m.expectedRmsMm);
  // Identifiable: the slide is along +y, which lies in the plane through T1, T3 and T5, so
  // nearly all of it is seen.
  EXPECT_GT(m.motionMm, 0.8 * k.slideRmsMm);
  EXPECT_LT(m.motionMm, 1.15 * k.slideRmsMm);
  const ClusterRigidity rigid = assessMarkerRigidity(k.trial, {0, 1, 2}, 0, k.trial.frames - 1);
  ASSERT_TRUE(rigid.assessed);
  EXPECT_TRUE(rigid.nonRigid.empty());
}

// suggestSegments never includes the sliding marker: neither at the default 3 mm linkage nor
// when the linkage is loose enough to let it into the thigh cluster.
TEST(MarkerRigidity, SegmentSuggestionExcludesTheSlidingMarker) {
  const SlidingKnee k = makeSlidingKnee(10.0, 0.5, 21);
  for (double linkage : {3.0, 8.0}) {
    SegmentOptions o;
    o.maxDistanceSdMm = linkage;
    const SegmentSuggestion s = suggestSegments(k.trial, o);
    ASSERT_TRUE(s.ok) << s.message;
    for (const Cluster& c : s.clusters)
      EXPECT_EQ(std::count(c.markers.begin(), c.markers.end(), 4), 0) << "linkage " << linkage;
    const auto& ref = s.clusters[static_cast<std::size_t>(s.reference)].markers;
    const auto& mov = s.clusters[static_cast<std::size_t>(s.moving)].markers;
    const std::vector<int> thigh{0, 1, 2, 3}, shank{5, 6, 7, 8};
    EXPECT_TRUE((ref == thigh && mov == shank) || (ref == shank && mov == thigh)) << "linkage " << linkage;
  }
  // The loose linkage does put T5 in the thigh cluster before the per-marker test: the test
  // is what removes it (its distance SDs to the thigh markers are 2-4 mm).
  double worst = 0;
  for (int m : {0, 1, 2, 3}) {
    double s = 0, s2 = 0;
    for (int f = 0; f < k.trial.frames; ++f) {
      const double d = (k.trial.at(f, 4) - k.trial.at(f, m)).norm();
      s += d;
      s2 += d * d;
    }
    const double n = k.trial.frames;
    worst = std::max(worst, std::sqrt(s2 / n - (s / n) * (s / n)));
  }
  EXPECT_LT(worst, 8.0);
}

// --drop-non-rigid: analyse re-runs without the slider, says what it dropped, and the SARA
// axis comes back to the truth.
TEST(MarkerRigidity, DropNonRigidReRunsWithoutTheSlider) {
  const SlidingKnee k = makeSlidingKnee(10.0, 0.5, 31);
  AnalysisRequest q = kneeRequest(k);
  q.dropNonRigid = true;
  const Analysis a = analyse(k.trial, q);
  ASSERT_EQ(a.status, Status::Ok) << a.message;
  ASSERT_EQ(a.droppedMarkers.size(), 1u);
  EXPECT_EQ(a.droppedMarkers[0].motion.marker, 4);
  EXPECT_EQ(a.reference.markers, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_TRUE(a.nonRigidMarkers.empty());
  ASSERT_TRUE(a.outputs[0].result.ok());
  // A segment that would keep < 3 markers is not reduced, and the result says so (0.1 mm
  // noise, so that the three-marker test names T5).
  const SlidingKnee k2 = makeSlidingKnee(10.0, 0.1, 31);
  AnalysisRequest small = kneeRequest(k2);
  small.dropNonRigid = true;
  small.reference = {0, 2, 4};
  const Analysis b = analyse(k2.trial, small);
  ASSERT_EQ(b.status, Status::Ok) << b.message;
  ASSERT_EQ(b.nonRigidMarkers.size(), 1u);
  EXPECT_TRUE(b.droppedMarkers.empty());
  EXPECT_EQ(b.reference.markers, (std::vector<int>{0, 2, 4}));
  bool said = false;
  for (const auto& w : b.outputs[0].result.warnings) said |= w.find("not dropped") != std::string::npos;
  EXPECT_TRUE(said);
}

// ---- real files: knee epicondyle markers in the thigh cluster ------------------------------

namespace {

struct RealCase {
  const char* file;
  std::vector<std::string> thigh, epicondyles, shank;
};

void checkEpicondylesNamed(const RealCase& c) {
  const std::string path = jointfit_test::dataPath(std::string("c3d/") + c.file);
  ASSERT_FALSE(path.empty()) << c.file << " is bundled in tests/data";
  Trial t;
  ASSERT_TRUE(readTrial(path, t)) << path;
  AnalysisRequest q;
  std::vector<std::string> ref = c.thigh;
  ref.insert(ref.end(), c.epicondyles.begin(), c.epicondyles.end());
  q.reference = indicesOf(t, ref);
  q.moving = indicesOf(t, c.shank);
  ASSERT_EQ(q.reference.size(), 5u);
  ASSERT_EQ(q.moving.size(), c.shank.size());
  q.methods = {Method::Sara};
  const Analysis a = analyse(t, q);
  ASSERT_EQ(a.status, Status::Ok) << a.message;
  std::vector<std::string> named = namesOf(t, a);
  std::sort(named.begin(), named.end());
  EXPECT_EQ(named, c.epicondyles);
  for (const auto& n : a.nonRigidMarkers) {
    EXPECT_EQ(n.motion.relativeTo, indicesOf(t, c.thigh));
    std::printf("%s: %s\n", c.file, nonRigidWarning(t, n.motion).c_str());
  }
  // The sliders, not collinearity, are blamed (their motion inflates the segment's noise).
  for (const auto& w : a.outputs[0].result.warnings) EXPECT_EQ(w.find("nearly collinear"), std::string::npos) << w;
  // Dropping them gives the thigh-only axis, and the axis moves.
  AnalysisRequest drop = q;
  drop.dropNonRigid = true;
  const Analysis b = analyse(t, drop);
  ASSERT_EQ(b.status, Status::Ok) << b.message;
  EXPECT_EQ(b.reference.markers, indicesOf(t, c.thigh));
  EXPECT_EQ(b.droppedMarkers.size(), 2u);
  ASSERT_TRUE(a.outputs[0].result.ok() && b.outputs[0].result.ok());
  const Line& la = a.outputs[0].labAxis;
  const Line& lb = b.outputs[0].labAxis;
  const double angle = lineAngleDeg(la.direction, lb.direction);
  // Distance between the two lab axes at the joint: the point of b nearest the joint midpoint
  // to line a.
  const Eigen::Vector3d p = lb.point;
  const Eigen::Vector3d d = la.direction.normalized();
  const double dist = ((p - la.point) - d * d.dot(p - la.point)).norm();
  std::printf("%s: SARA axis with vs without %s,%s: %.2f deg, %.1f mm\n", c.file, c.epicondyles[0].c_str(),
              c.epicondyles[1].c_str(), angle, dist);
  EXPECT_GT(angle, 1.0);
  // The suggestion excludes them. (The 3 mm complete linkage already does: each epicondyle's
  // distance to some thigh marker varies by more than 3 mm SD; the per-marker test would too.)
  for (const auto& e : c.epicondyles) {
    double worst = 0;
    for (int m : indicesOf(t, c.thigh)) {
      double s1 = 0, s2 = 0;
      int n = 0;
      for (int f = 0; f < t.frames; ++f) {
        if (!t.visible(f, m) || !t.visible(f, t.find(e))) continue;
        const double d = (t.at(f, m) - t.at(f, t.find(e))).norm();
        s1 += d; s2 += d * d; ++n;
      }
      worst = std::max(worst, std::sqrt(std::max(0.0, s2 / n - (s1 / n) * (s1 / n))));
    }
    std::printf("%s: %s's largest distance SD to the thigh markers %.1f mm\n", c.file, e.c_str(), worst);
    EXPECT_GT(worst, 3.0);
  }
  const SegmentSuggestion s = suggestSegments(t);
  ASSERT_TRUE(s.ok) << s.message;
  for (const Cluster& cl : s.clusters) {
    std::string labels;
    for (int m : cl.markers) labels += t.labels[m] + " ";
    std::printf("%s: suggested cluster %s\n", c.file, labels.c_str());
    for (const auto& e : c.epicondyles) EXPECT_EQ(std::count(cl.markers.begin(), cl.markers.end(), t.find(e)), 0) << e;
  }
}

}  // namespace

TEST(MarkerRigidity, TestFuncRkneeNamesRkneAndRknem) {
  checkEpicondylesNamed({"Test_func_rknee.c3d", {"RTHI", "RTHIB", "RTHID"}, {"RKNE", "RKNEM"}, {"RTIB", "RTIBF", "RTIBD"}});
}

TEST(MarkerRigidity, TestFuncLkneeNamesLkneAndLknem) {
  checkEpicondylesNamed({"Test_func_lknee.c3d", {"LTHI", "LTHIB", "LTHID"}, {"LKNE", "LKNEM"}, {"LTIB", "LTIBF", "LTIBD"}});
}

// ---- near-collinearity relative to the noise -----------------------------------------------

namespace {

// A hinge whose reference segment is three markers on a 150 mm line with the middle one
// `offMm` off it (lying in the plane of the hinge axis), moving segment a well-spread four.
Trial nearlyCollinearHinge(double offMm, double noiseMm, std::uint64_t seed, int frames = 300) {
  using Eigen::Vector3d;
  Rng rng(seed);
  const std::vector<Vector3d> ref = {{0, 80, 0}, {offMm, 155, 0}, {0, 230, 0}};
  const std::vector<Vector3d> mov = {{30, -150, 35}, {-35, -140, 25}, {-5, -200, -30}, {15, -120, -35}};
  Trial t;
  t.frames = frames;
  t.markers = 7;
  t.labels = {"A", "B", "C", "K1", "K2", "K3", "K4"};
  t.xyz.resize(static_cast<std::size_t>(frames) * 21);
  for (int f = 0; f < frames; ++f) {
    const double flex = 60.0 * (0.5 - 0.5 * std::cos(2 * kPiT * 2.5 * f / (frames - 1)));
    const Eigen::Matrix3d G = Eigen::AngleAxisd(0.3 * std::sin(0.011 * f), Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
    const Vector3d g(80 * std::sin(0.02 * f), 40 * std::cos(0.017 * f), 900);
    const Eigen::Matrix3d Rk = Eigen::AngleAxisd(flex * kPiT / 180, Vector3d::UnitZ()).toRotationMatrix();
    auto put = [&](int m, const Vector3d& xj) {
      const Vector3d x = G * xj + g;
      for (int c = 0; c < 3; ++c) t.xyz[(static_cast<std::size_t>(f) * 7 + m) * 3 + c] = x[c] + noiseMm * rng.normal();
    };
    for (int m = 0; m < 3; ++m) put(m, ref[m]);
    for (int m = 0; m < 4; ++m) put(3 + m, Rk * mov[m]);
  }
  return t;
}

}  // namespace

// 5 mm off a 150 mm line passes the absolute 2 mm floor; at 1 mm noise the rotation about the
// line is known only to noise / sqrt(lambda2 + lambda3) = 1 / sqrt(16.7) rad = 14 deg per frame.
// The result says so and blames the segment; at 0.1 mm noise the same cluster is fine; at 4 mm
// noise it is hopeless (Status::Collinear); an exactly collinear one is Collinear at any noise.
TEST(Collinearity, IsJudgedRelativeToTheClusterNoise) {
  const double predictedPerMm = 180 / kPiT / std::sqrt(2 * (5.0 / 3) * (5.0 / 3) + (10.0 / 3) * (10.0 / 3));  // 14.0 deg per mm noise
  {
    const Trial t = nearlyCollinearHinge(5.0, 1.0, 3);
    AnalysisRequest q;
    q.reference = {0, 1, 2};
    q.moving = {3, 4, 5, 6};
    q.methods = {Method::Sara};
    const Analysis a = analyse(t, q);
    ASSERT_EQ(a.status, Status::Ok) << a.message;
    EXPECT_NEAR(a.reference.lineRotationSdDeg, predictedPerMm * 1.0, 0.15 * predictedPerMm);
    EXPECT_NEAR(a.reference.offLineMm, std::sqrt(50.0 / 9), 0.1);  // the reference shape carries the noise
    EXPECT_LT(a.moving.lineRotationSdDeg, 1.0);
    ASSERT_TRUE(a.outputs[0].result.ok()) << a.outputs[0].result.message;
    bool blamesSegment = false;
    for (const auto& w : a.outputs[0].result.warnings)
      blamesSegment |= w.rfind("the reference segment is nearly collinear", 0) == 0;
    EXPECT_TRUE(blamesSegment);
    // ... and the warning is deserved: the SARA axis is off by a degree or more (truth: z).
    Eigen::Vector3d dir = a.outputs[0].result.axisRef.direction;
    // The local frame has the lab axes at the first full frame; map z through that frame's G.
    const Eigen::Matrix3d G0 = Eigen::AngleAxisd(0.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const double err = lineAngleDeg(G0 * dir, Eigen::Vector3d::UnitZ());
    std::printf("near-collinear reference (5 mm off 150 mm, 1 mm noise): line rotation +-%.1f deg per frame "
                "(predicted %.1f), SARA error %.2f deg\n", a.reference.lineRotationSdDeg, predictedPerMm, err);
    EXPECT_GT(err, 0.5);
  }
  {
    const Trial t = nearlyCollinearHinge(5.0, 0.1, 3);
    const SegmentPoses p = estimatePoses(t, {0, 1, 2});
    ASSERT_EQ(p.status, Status::Ok) << p.message;
    EXPECT_NEAR(p.lineRotationSdDeg, 0.1 * predictedPerMm, 0.02 * predictedPerMm);
    AnalysisRequest q;
    q.reference = {0, 1, 2};
    q.moving = {3, 4, 5, 6};
    q.methods = {Method::Sara};
    const Analysis a = analyse(t, q);
    ASSERT_EQ(a.status, Status::Ok);
    for (const auto& w : a.outputs[0].result.warnings) EXPECT_EQ(w.find("collinear"), std::string::npos) << w;
  }
  {
    const Trial t = nearlyCollinearHinge(5.0, 4.0, 3);
    const SegmentPoses p = estimatePoses(t, {0, 1, 2});
    EXPECT_EQ(p.status, Status::Collinear);
    EXPECT_NE(p.message.find("nearly collinear for their noise"), std::string::npos) << p.message;
  }
  {
    const Trial t = nearlyCollinearHinge(0.0, 0.0, 3);
    EXPECT_EQ(estimatePoses(t, {0, 1, 2}).status, Status::Collinear);
  }
}

// A long trial is assessed on maxFrames evenly spaced frames (MarkerRigidityOptions): on a
// 12 000-frame knee the sampled assessment names the same slider, relative to the same markers,
// with figures within a few per cent of the assessment on every frame, and reports the frames
// it used; rigid markers stay rigid.
TEST(MarkerRigidity, ALongTrialIsAssessedOnSampledFramesWithTheSameVerdicts) {
  const SlidingKnee k = makeSlidingKnee(10.0, 1.0, 7, 12000);
  AnalysisRequest every = kneeRequest(k), sampled = kneeRequest(k);
  every.rigidity.maxFrames = 1 << 30;
  ASSERT_EQ(sampled.rigidity.maxFrames, 2000);
  const Analysis all = analyse(k.trial, every), few = analyse(k.trial, sampled);
  ASSERT_EQ(all.status, Status::Ok) << all.message;
  ASSERT_EQ(few.status, Status::Ok) << few.message;
  ASSERT_EQ(namesOf(k.trial, all), std::vector<std::string>{"T5"});
  EXPECT_EQ(namesOf(k.trial, few), std::vector<std::string>{"T5"});
  for (int s = 0; s < 2; ++s) {
    const ClusterRigidity& a = s ? all.movingRigidity : all.referenceRigidity;
    const ClusterRigidity& b = s ? few.movingRigidity : few.referenceRigidity;
    ASSERT_TRUE(a.assessed) << a.message;
    ASSERT_TRUE(b.assessed) << b.message;
    EXPECT_EQ(b.nonRigid, a.nonRigid);
    EXPECT_EQ(b.core, a.core);
    EXPECT_NEAR(b.noiseMm, a.noiseMm, 0.03 * a.noiseMm);
    ASSERT_EQ(b.markers.size(), a.markers.size());
    for (std::size_t i = 0; i < a.markers.size(); ++i) {
      const MarkerMotion &x = a.markers[i], &y = b.markers[i];
      const std::string& label = k.trial.labels[x.marker];
      EXPECT_EQ(y.marker, x.marker);
      EXPECT_EQ(y.relativeTo, x.relativeTo) << label;
      EXPECT_EQ(y.rigid, x.rigid) << label;
      EXPECT_EQ(x.frames, 12000) << label;
      EXPECT_EQ(y.frames, 2000) << label;
      EXPECT_NEAR(y.rmsMm, x.rmsMm, 0.05 * x.rmsMm) << label;
      EXPECT_NEAR(y.expectedRmsMm, x.expectedRmsMm, 0.05 * x.expectedRmsMm) << label;
      if (std::isfinite(x.angleR2)) EXPECT_NEAR(y.angleR2, x.angleR2, 0.05) << label;
    }
  }
  EXPECT_NEAR(few.nonRigidMarkers[0].motion.motionMm, k.slideRmsMm, 0.1 * k.slideRmsMm);
}

// The cores' reference shapes from 100 frames (coreShapeFrames) give the verdicts and figures of
// shapes from 500: a shape error is a fixed offset in the core's frame. With 3 frames the noise
// estimate is visibly inflated (tens of per cent), which the test must see.
TEST(MarkerRigidity, CoreShapesFromAHundredFramesGiveTheVerdictsOfFiveHundred) {
  const SlidingKnee k = makeSlidingKnee(10.0, 1.0, 11, 2000);
  AnalysisRequest full = kneeRequest(k), lean = kneeRequest(k), tiny = kneeRequest(k);
  full.rigidity.coreShapeFrames = 500;
  ASSERT_EQ(lean.rigidity.coreShapeFrames, 100);
  tiny.rigidity.coreShapeFrames = 3;
  const Analysis a = analyse(k.trial, full), b = analyse(k.trial, lean), c = analyse(k.trial, tiny);
  ASSERT_EQ(a.status, Status::Ok) << a.message;
  ASSERT_EQ(b.status, Status::Ok) << b.message;
  ASSERT_EQ(c.status, Status::Ok) << c.message;
  EXPECT_EQ(namesOf(k.trial, a), std::vector<std::string>{"T5"});
  EXPECT_EQ(namesOf(k.trial, b), std::vector<std::string>{"T5"});
  double worstTiny = 0;
  for (int s = 0; s < 2; ++s) {
    const ClusterRigidity& x = s ? a.movingRigidity : a.referenceRigidity;
    const ClusterRigidity& y = s ? b.movingRigidity : b.referenceRigidity;
    const ClusterRigidity& z = s ? c.movingRigidity : c.referenceRigidity;
    ASSERT_TRUE(x.assessed && y.assessed && z.assessed);
    EXPECT_EQ(y.core, x.core);
    EXPECT_EQ(y.nonRigid, x.nonRigid);
    EXPECT_NEAR(y.noiseMm, x.noiseMm, 0.02 * x.noiseMm);
    worstTiny = std::max(worstTiny, std::abs(z.noiseMm / x.noiseMm - 1));
    ASSERT_EQ(y.markers.size(), x.markers.size());
    for (std::size_t i = 0; i < x.markers.size(); ++i) {
      const std::string& label = k.trial.labels[x.markers[i].marker];
      EXPECT_EQ(y.markers[i].rigid, x.markers[i].rigid) << label;
      // The RMS does not see the shape (a fixed offset); the expected RMS sees the noise estimate.
      EXPECT_NEAR(y.markers[i].rmsMm, x.markers[i].rmsMm, 0.002 * x.markers[i].rmsMm) << label;
      EXPECT_NEAR(y.markers[i].expectedRmsMm, x.markers[i].expectedRmsMm, 0.02 * x.markers[i].expectedRmsMm) << label;
    }
  }
  EXPECT_GT(worstTiny, 0.1) << "3-frame core shapes should inflate the noise estimate";
}

// The share of a marker's motion that follows the joint angle (MarkerMotion::angleR2): a cubic
// in the standardised angle fitted by least squares, checked against a QR factorisation of the
// design matrix itself. A still, noise-free cluster of four markers keeps
// the fifth marker's local coordinates its lab ones, so the reference needs no poses. Cases: all
// of the motion a cubic of the angle (R^2 = 1); a cubic along x and as much unrelated motion
// along y (neither 0 nor 1); and an angle with two values only (the design has rank 2: the fit is
// then the two groups' means, which the earlier QR of the design itself missed by 1e-2).
TEST(MarkerRigidity, AngleShareIsTheCubicFitsShareOfTheMotion) {
  using Eigen::Vector3d;
  const std::vector<Vector3d> cluster = {{0, 0, 0}, {80, 0, 10}, {10, 90, -5}, {-20, 30, 70}};
  const int frames = 600;
  for (int c = 0; c < 3; ++c) {
    Rng rng(70 + c);
    Trial t;
    t.frames = frames;
    t.markers = 5;
    t.labels = {"C1", "C2", "C3", "C4", "M"};
    t.rateHz = 100;
    t.xyz.resize(static_cast<std::size_t>(frames) * 15);
    std::vector<double> angle(frames);
    for (int f = 0; f < frames; ++f) {
      angle[f] = c == 2 ? (f % 2 ? 10.0 : -10.0) : 40.0 * std::sin(2 * kPiT * 1.5 * f / frames) + 5.0;
      const double u = angle[f] / 40.0;
      Vector3d m(30 + 8 * u - 3 * u * u + 2 * u * u * u, 40, 20);
      if (c == 1) m.y() += 4.0 * rng.normal();
      if (c == 2) m += Vector3d(rng.normal(), rng.normal(), rng.normal());
      for (int k = 0; k < 5; ++k) {
        const Vector3d x = k < 4 ? cluster[k] : m;
        for (int d = 0; d < 3; ++d) t.xyz[(static_cast<std::size_t>(f) * 5 + k) * 3 + d] = x[d];
      }
    }
    const ClusterRigidity cr = assessMarkerRigidity(t, {0, 1, 2, 3, 4}, 0, frames - 1, &angle, MarkerRigidityOptions{});
    ASSERT_TRUE(cr.assessed) << cr.message;
    const MarkerMotion& mm = cr.markers[4];
    ASSERT_EQ(mm.marker, 4);
    ASSERT_EQ(mm.relativeTo.size(), 4u);
    // The reference: D the marker's centred positions, A = [1 u u^2 u^3] of the standardised angle.
    Eigen::MatrixXd D(frames, 3), A(frames, 4);
    double am = 0, as = 0;
    for (double a : angle) am += a;
    am /= frames;
    for (double a : angle) as += (a - am) * (a - am);
    as = std::sqrt(as / frames);
    for (int f = 0; f < frames; ++f) {
      for (int d = 0; d < 3; ++d) D(f, d) = t.xyz[(static_cast<std::size_t>(f) * 5 + 4) * 3 + d];
      const double u = (angle[f] - am) / as;
      A.row(f) << 1, u, u * u, u * u * u;
    }
    D.rowwise() -= D.colwise().mean();
    double expected = (A * A.colPivHouseholderQr().solve(D)).squaredNorm() / D.squaredNorm();
    if (c == 2) {
      // Two angles: the fitted values are the two groups' means. (A QR of the rank-2 design with
      // Eigen's default pivot threshold reads it as of higher rank, and misses this by 1e-2.)
      Eigen::RowVector3d g[2] = {Eigen::RowVector3d::Zero(), Eigen::RowVector3d::Zero()};
      int n[2] = {0, 0};
      for (int f = 0; f < frames; ++f) { g[angle[f] > 0] += D.row(f); ++n[angle[f] > 0]; }
      expected = (g[0].squaredNorm() / n[0] + g[1].squaredNorm() / n[1]) / D.squaredNorm();
    }
    std::printf("case %d: angle share %.12f (expected %.12f)\n", c, mm.angleR2, expected);
    EXPECT_NEAR(mm.angleR2, expected, 1e-9);
    if (c == 0) EXPECT_NEAR(mm.angleR2, 1.0, 1e-9);
    if (c == 1) { EXPECT_GT(mm.angleR2, 0.3); EXPECT_LT(mm.angleR2, 0.9); }
  }
}
