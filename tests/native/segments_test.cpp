// suggestSegments: rigid clusters and the suggested reference/moving pair, on synthetic trials
// with a known answer, on degenerate input, and on the real functional trials (tests/data; the
// extended corpus for right_hip). The labels asserted below were checked by hand against the
// marker sets of those files.
#include "analysis/segments.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "eigen_near.h"
#include "estimators/joint_data.h"
#include "pose/pose.h"
#include "readers/recording.h"
#include "synthetic.h"
#include "test_data.h"
#include "util/rng.h"

using namespace jointfit;
using Eigen::Vector3d;

namespace {

constexpr double kPi = 3.14159265358979323846;
double rad(double d) { return d * kPi / 180.0; }

// ---- a small generator: rigid bodies with a pose per frame, plus random-walk markers --------
struct Body {
  std::vector<Vector3d> local;
  std::vector<std::string> labels;
  std::function<Eigen::Isometry3d(int)> pose;
};

void setMarker(Trial& t, int f, int m, const Vector3d& x) {
  for (int c = 0; c < 3; ++c) t.xyz[(static_cast<std::size_t>(f) * t.markers + m) * 3 + c] = x[c];
}

Trial makeBodies(const std::vector<Body>& bodies, int frames, double noiseMm, std::uint64_t seed = 3) {
  Rng rng(seed);
  Trial t;
  t.frames = frames;
  t.rateHz = 100;
  for (const Body& b : bodies) t.labels.insert(t.labels.end(), b.labels.begin(), b.labels.end());
  t.markers = static_cast<int>(t.labels.size());
  t.xyz.assign(static_cast<std::size_t>(frames) * t.markers * 3, 0.0);
  for (int f = 0; f < frames; ++f) {
    int m = 0;
    for (const Body& b : bodies) {
      const Eigen::Isometry3d P = b.pose(f);
      for (const Vector3d& x : b.local)
        setMarker(t, f, m++, P * x + noiseMm * Vector3d(rng.normal(), rng.normal(), rng.normal()));
    }
  }
  return t;
}

std::vector<std::string> labelsOf(const Trial& t, const Cluster& c) {
  std::vector<std::string> out;
  for (int m : c.markers) out.push_back(t.labels[m]);
  return out;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : " ") + x;
  return s;
}

void print(const std::string& name, const Trial& t, const SegmentSuggestion& s, double ms) {
  std::printf("[%s] %s in %.1f ms (%d frames sampled of %d, %d markers)\n", name.c_str(), s.message.c_str(), ms,
              s.sampledFrames, t.frames, t.markers);
  for (std::size_t i = 0; i < s.clusters.size(); ++i) {
    const Cluster& c = s.clusters[i];
    const char* role = static_cast<int>(i) == s.reference ? "REFERENCE" : static_cast<int>(i) == s.moving ? "MOVING" : "";
    std::printf("  cluster %zu %-9s rigidity %.2f mm, visible %.2f, lab rotation %5.1f deg, lab motion %5.1f mm, part %d side %s%s%s: %s\n",
                i, role, c.rigidityMm, c.visibleFraction, c.labRotationDeg, c.labMotionMm, static_cast<int>(c.part),
                sideName(c.side), c.subject.empty() ? "" : ", subject ", c.subject.c_str(), join(labelsOf(t, c)).c_str());
  }
  std::printf("  noise %.2f mm, threshold %.2f mm, still markers %zu, side %s (%s), joint %s (%s), default %s, landmarks %zu\n",
              s.noiseMm, s.thresholdMm, s.stillMarkers.size(), sideName(s.side), s.sideSource.c_str(), jointName(s.joint),
              s.jointSource.c_str(), s.defaultMethod.c_str(), s.landmarks.size());
  if (s.ok)
    std::printf("  relative RoM %.1f deg, joint residual %.1f mm, gap %.0f mm, joint-like %d\n", s.relativeRomDeg,
                s.jointResidualMm, s.jointGapMm, s.jointLike);
}

// Thigh-like reference body (4 markers around the origin of its frame, the knee below it at
// (0, 0, -200)) and a shank-like body hinged at the knee about the local x axis.
std::vector<Vector3d> thighMarkers() {
  return {Vector3d(40, 30, 0), Vector3d(-35, 40, -60), Vector3d(30, -40, -120), Vector3d(-30, -30, 60)};
}
std::vector<Vector3d> shankMarkers() {
  return {Vector3d(45, 20, -280), Vector3d(-40, 35, -330), Vector3d(35, -30, -400), Vector3d(-25, -40, -450)};
}
Eigen::Isometry3d thighPose(int f) {
  Eigen::Isometry3d P = Eigen::Isometry3d::Identity();
  P.linear() = Eigen::AngleAxisd(rad(8.0) * std::sin(0.013 * f), Vector3d(0.2, 1, 0.1).normalized()).toRotationMatrix();
  P.translation() = Vector3d(300 + 40 * std::sin(0.02 * f), 200, 900 + 20 * std::cos(0.017 * f));
  return P;
}
// Knee flexion 0..romDeg.
Eigen::Isometry3d shankPose(int f, double romDeg) {
  const Vector3d knee(0, 0, -200);
  Eigen::Isometry3d hinge = Eigen::Isometry3d::Identity();
  hinge.linear() = Eigen::AngleAxisd(rad(romDeg) * 0.5 * (1 - std::cos(0.05 * f)), Vector3d::UnitX()).toRotationMatrix();
  hinge.translation() = knee - hinge.linear() * knee;
  return thighPose(f) * hinge;
}

SegmentSuggestion timedSuggest(const std::string& name, const Trial& t, double* msOut = nullptr,
                               const SegmentOptions& o = {}) {
  const auto t0 = std::chrono::steady_clock::now();
  SegmentSuggestion s = suggestSegments(t, o);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  print(name, t, s, ms);
  if (msOut) *msOut = ms;
  return s;
}

bool allIn(const std::vector<std::string>& labels, const std::set<std::string>& allowed) {
  for (const auto& l : labels)
    if (!allowed.count(l)) return false;
  return true;
}
bool contains(const std::vector<std::string>& labels, const std::string& l) {
  return std::find(labels.begin(), labels.end(), l) != labels.end();
}

}  // namespace

// ---- synthetic -------------------------------------------------------------------------------

// The brief's case, with synthetic.h's hinge: two rigid 4-marker clusters (the reference one
// turning up to 10 deg in the lab, the moving one 60 deg more about the hinge), two random-walk
// markers, 0.5 mm noise. The trial's marker order puts a walker and the moving cluster first, so
// the reference must be found by its motion, not by its index.
namespace {
Trial syntheticWithWalkers(double noiseSdMm) {
  jointfit_test::SyntheticOptions o;
  o.frames = 300;
  o.romDeg = 60;
  o.noiseSdMm = noiseSdMm;
  o.globalRotationDeg = 10;
  o.globalTranslationMm = 100;
  const auto syn = jointfit_test::makeSynthetic(o);
  // New order: W1, M1..M4, W2, R1..R4.
  Trial t;
  t.frames = syn.trial.frames;
  t.markers = 10;
  t.rateHz = 100;
  t.labels = {"W1", "M1", "M2", "M3", "M4", "W2", "R1", "R2", "R3", "R4"};
  t.xyz.assign(static_cast<std::size_t>(t.frames) * 10 * 3, 0.0);
  const int from[10] = {-1, 4, 5, 6, 7, -1, 0, 1, 2, 3};
  Rng rng(11);
  Vector3d w1(150, 0, 800), w2(0, 100, 950);
  for (int f = 0; f < t.frames; ++f) {
    w1 += 6.0 * Vector3d(rng.normal(), rng.normal(), rng.normal());
    w2 += 6.0 * Vector3d(rng.normal(), rng.normal(), rng.normal());
    for (int m = 0; m < 10; ++m)
      setMarker(t, f, m, from[m] >= 0 ? syn.trial.at(f, from[m]) : (m == 0 ? w1 : w2));
  }
  return t;
}
}  // namespace

TEST(Segments, FindsTheTwoRigidClustersAndTheLessMovingReference) {
  const Trial t = syntheticWithWalkers(0.5);
  const SegmentSuggestion s = timedSuggest("synthetic", t);
  ASSERT_TRUE(s.ok) << s.message;
  ASSERT_EQ(s.clusters.size(), 2u);
  std::set<std::vector<int>> found{s.clusters[0].markers, s.clusters[1].markers};
  EXPECT_EQ(found, (std::set<std::vector<int>>{{1, 2, 3, 4}, {6, 7, 8, 9}}));
  ASSERT_GE(s.reference, 0);
  ASSERT_GE(s.moving, 0);
  EXPECT_EQ(s.clusters[s.reference].markers, (std::vector<int>{6, 7, 8, 9}));
  EXPECT_EQ(s.clusters[s.moving].markers, (std::vector<int>{1, 2, 3, 4}));
  EXPECT_LT(s.clusters[s.reference].labRotationDeg, s.clusters[s.moving].labRotationDeg);
  // 300 uniform draws over [-30, 30] deg: the simulated range is 59-60 deg, and the noise-free
  // trial gives it. With 0.5 mm noise on 4-marker clusters ~50 mm across, each relative
  // orientation is off by ~0.6 deg (SD), and the range (max - min over 300 frames) grows by a
  // few degrees: the range is an extent, not a fit.
  const SegmentSuggestion clean = suggestSegments(syntheticWithWalkers(0.0));
  ASSERT_TRUE(clean.ok) << clean.message;
  EXPECT_NEAR(clean.relativeRomDeg, 59.6, 0.5);
  EXPECT_GT(s.relativeRomDeg, clean.relativeRomDeg - 0.5);
  // All frames sampled: the range is exactly motionRange(makeJointData(...)) on the trial.
  const JointData jd = makeJointData(t, estimatePoses(t, {6, 7, 8, 9}), estimatePoses(t, {1, 2, 3, 4}));
  EXPECT_NEAR(s.relativeRomDeg, motionRange(jd).primaryDeg, 1e-9);
  EXPECT_LT(s.relativeRomDeg, clean.relativeRomDeg + 5.0);
  for (const Cluster& c : s.clusters) {
    EXPECT_LT(c.rigidityMm, 1.5);  // distance SD of two 0.5 mm-noise markers ~ 0.7 mm
    EXPECT_GT(c.rigidityMm, 0.3);
    EXPECT_DOUBLE_EQ(c.visibleFraction, 1.0);
    EXPECT_EQ(c.subject, "");
  }
  EXPECT_TRUE(s.jointLike);
  EXPECT_LT(s.jointResidualMm, 3.0);
  EXPECT_EQ(s.sampledFrames, 300);
}

// Smooth knee-like motion from the generator, 20% of the samples missing, more frames than
// maxFrames: the clusters, the reference and the RoM still come out.
TEST(Segments, KneeLikeHingeWithGapsAndFrameSampling) {
  Body thigh{thighMarkers(), {"T1", "T2", "T3", "T4"}, thighPose};
  Body shank{shankMarkers(), {"K1", "K2", "K3", "K4"}, [](int f) { return shankPose(f, 80.0); }};
  Trial t = makeBodies({shank, thigh}, 2000, 0.5);
  Rng rng(5);
  for (int f = 0; f < t.frames; ++f)
    for (int m = 0; m < t.markers; ++m)
      if (rng.uniform() < 0.2) setMarker(t, f, m, Vector3d::Constant(std::nan("")));
  const SegmentSuggestion s = timedSuggest("knee-like", t);
  ASSERT_TRUE(s.ok) << s.message;
  ASSERT_EQ(s.clusters.size(), 2u);
  EXPECT_EQ(s.sampledFrames, 600);
  EXPECT_EQ(s.clusters[s.reference].markers, (std::vector<int>{4, 5, 6, 7}));  // thigh
  EXPECT_EQ(s.clusters[s.moving].markers, (std::vector<int>{0, 1, 2, 3}));     // shank
  EXPECT_NEAR(s.relativeRomDeg, 80.0, 1.5);
  // >= 3 of 4 visible with 20% gaps: 0.8^4 + 4 * 0.8^3 * 0.2 = 0.82.
  for (const Cluster& c : s.clusters) EXPECT_NEAR(c.visibleFraction, 0.82, 0.05);
  EXPECT_TRUE(s.jointLike);
  EXPECT_LT(s.jointResidualMm, 3.0);
  EXPECT_LT(s.jointGapMm, 150.0);  // the knee is ~100 mm from the nearest marker of each body
}

// A marker that swaps labels with its neighbour half-way is not rigid with the rest of its
// body: both swapped markers leave the cluster, the other three stay.
TEST(Segments, LabelSwapTakesTheSwappedMarkersOutOfTheCluster) {
  std::vector<Vector3d> five = thighMarkers();
  five.push_back(Vector3d(0, 50, -170));
  Body thigh{five, {"T1", "T2", "T3", "T4", "T5"}, thighPose};
  Body shank{shankMarkers(), {"K1", "K2", "K3", "K4"}, [](int f) { return shankPose(f, 70.0); }};
  Trial t = makeBodies({thigh, shank}, 400, 0.3);
  for (int f = 200; f < t.frames; ++f) {
    const Vector3d a = t.at(f, 0), b = t.at(f, 2);
    setMarker(t, f, 0, b);
    setMarker(t, f, 2, a);
  }
  const SegmentSuggestion s = timedSuggest("label swap", t);
  ASSERT_TRUE(s.ok) << s.message;
  ASSERT_EQ(s.clusters.size(), 2u);
  EXPECT_EQ(s.clusters[s.reference].markers, (std::vector<int>{1, 3, 4}));
  EXPECT_EQ(s.clusters[s.moving].markers, (std::vector<int>{5, 6, 7, 8}));
  EXPECT_NEAR(s.relativeRomDeg, 70.0, 1.5);
}

// Labels with different "Subject:" prefixes never share a cluster, even on one rigid body; the
// common prefix fills `subject`. Without the prefixes the same six markers are one cluster.
TEST(Segments, ClustersDoNotMixSubjectPrefixes) {
  std::vector<Vector3d> six = thighMarkers();
  six.push_back(Vector3d(60, 0, 30));
  six.push_back(Vector3d(-50, 10, -150));
  Body box{six, {"Daphnee:A", "Daphnee:B", "Daphnee:C", "boite:D", "boite:E", "boite:F"}, thighPose};
  Body shank{shankMarkers(), {"Daphnee:K1", "Daphnee:K2", "Daphnee:K3", "Daphnee:K4"},
             [](int f) { return shankPose(f, 50.0); }};
  const Trial t = makeBodies({box, shank}, 300, 0.3);
  const SegmentSuggestion s = timedSuggest("prefixes", t);
  ASSERT_TRUE(s.ok) << s.message;
  ASSERT_EQ(s.clusters.size(), 3u);
  // Largest first: the 4-marker shank, then the two 3-marker halves of the box by first index.
  EXPECT_EQ(s.clusters[0].markers, (std::vector<int>{6, 7, 8, 9}));
  EXPECT_EQ(s.clusters[0].subject, "Daphnee");
  EXPECT_EQ(s.clusters[1].markers, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(s.clusters[1].subject, "Daphnee");
  EXPECT_EQ(s.clusters[2].markers, (std::vector<int>{3, 4, 5}));
  EXPECT_EQ(s.clusters[2].subject, "boite");
  for (const Cluster& c : s.clusters) {
    std::set<std::string> subjects;
    for (int m : c.markers) subjects.insert(labelSubject(t.labels[m]));
    EXPECT_EQ(subjects.size(), 1u);
  }
  EXPECT_EQ(s.moving, 0);
  EXPECT_NEAR(s.relativeRomDeg, 50.0, 1.5);

  Trial plain = t;
  for (auto& l : plain.labels) l = l.substr(l.find(':') + 1);
  const SegmentSuggestion p = timedSuggest("no prefixes", plain);
  ASSERT_TRUE(p.ok) << p.message;
  ASSERT_EQ(p.clusters.size(), 2u);
  EXPECT_EQ(p.clusters[0].markers, (std::vector<int>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(p.clusters[0].subject, "");
  EXPECT_EQ(p.reference, 0);

  EXPECT_EQ(labelSubject("Daphnee:RSHO"), "Daphnee");
  EXPECT_EQ(labelSubject("P01_MH:RKNE"), "P01_MH");
  EXPECT_EQ(labelSubject("RSHO"), "");
  EXPECT_EQ(labelSubject(":RSHO"), "");
  EXPECT_EQ(labelSubject("RSHO:"), "");
}

// Collinear clusters are dropped; what is left is reported.
TEST(Segments, CollinearClustersAreDropped) {
  Body thigh{thighMarkers(), {"T1", "T2", "T3", "T4"}, thighPose};
  Body line{{Vector3d(0, 0, -250), Vector3d(0, 0, -350), Vector3d(0, 0, -450)},
            {"L1", "L2", "L3"},
            [](int f) { return shankPose(f, 60.0); }};
  const SegmentSuggestion s = timedSuggest("collinear", makeBodies({thigh, line}, 300, 0.1));
  EXPECT_FALSE(s.ok);
  ASSERT_EQ(s.clusters.size(), 1u);
  EXPECT_EQ(s.clusters[0].markers, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_NE(s.message.find("no two rigid clusters found"), std::string::npos) << s.message;
}

// Two bodies that slide against each other without turning: two clusters, no joint.
TEST(Segments, NoRelativeRotationGivesNoSuggestion) {
  Body a{thighMarkers(), {"A1", "A2", "A3", "A4"}, thighPose};
  Body b{shankMarkers(), {"B1", "B2", "B3", "B4"}, [](int f) {
           Eigen::Isometry3d P = thighPose(f);
           P.translate(Vector3d(0, 40 * std::sin(0.03 * f), 30 * std::cos(0.02 * f)));
           return P;
         }};
  const SegmentSuggestion s = timedSuggest("sliding", makeBodies({a, b}, 300, 0.3));
  EXPECT_FALSE(s.ok);
  EXPECT_EQ(s.clusters.size(), 2u);
  EXPECT_EQ(s.reference, -1);
  EXPECT_NE(s.message.find("rotates more than 5 deg"), std::string::npos) << s.message;
}

// A static trial: every distance is constant, so all markers are one rigid group, but it stands
// still in the lab: it is not presented as a body segment (issue 11), and no pair is suggested.
TEST(Segments, StaticTrialIsStillNotACluster) {
  Body a{thighMarkers(), {"A1", "A2", "A3", "A4"}, [](int) { return Eigen::Isometry3d::Identity(); }};
  Body b{shankMarkers(), {"B1", "B2", "B3", "B4"}, [](int) { return Eigen::Isometry3d::Identity(); }};
  const SegmentSuggestion s = timedSuggest("static", makeBodies({a, b}, 200, 0.3));
  EXPECT_FALSE(s.ok);
  EXPECT_TRUE(s.clusters.empty());
  EXPECT_EQ(s.stillMarkers, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7}));
  EXPECT_NE(s.message.find("no two rigid clusters found"), std::string::npos) << s.message;
  EXPECT_NE(s.message.find("8 markers stand still"), std::string::npos) << s.message;
}

// Two bodies turning independently (no point fixed in both): still a suggestion, but flagged.
// Two bodies that move independently are no joint: the point fixed in both leaves a residual far
// beyond what the clusters' noise explains, and without labels naming a joint there is no
// suggestion.
TEST(Segments, IndependentBodiesAreNoJoint) {
  Body a{thighMarkers(), {"A1", "A2", "A3", "A4"}, thighPose};
  Body b{shankMarkers(), {"B1", "B2", "B3", "B4"}, [](int f) {
           Eigen::Isometry3d P = Eigen::Isometry3d::Identity();
           P.linear() = Eigen::AngleAxisd(rad(70) * std::sin(0.031 * f), Vector3d(1, 0.3, 0).normalized()).toRotationMatrix();
           P.translation() = Vector3d(350 + 150 * std::sin(0.047 * f), 150 + 100 * std::cos(0.023 * f), 1150);
           return P;
         }};
  const SegmentSuggestion s = timedSuggest("independent", makeBodies({a, b}, 400, 0.3));
  EXPECT_FALSE(s.ok);
  EXPECT_EQ(s.clusters.size(), 2u);
  EXPECT_NE(s.message.find("no pair of clusters behaves like one joint"), std::string::npos) << s.message;
}

TEST(Segments, ClustersFarApartAreNotPaired) {
  Body a{thighMarkers(), {"A1", "A2", "A3", "A4"}, thighPose};
  Body b{shankMarkers(), {"B1", "B2", "B3", "B4"}, [](int f) {
           Eigen::Isometry3d P = shankPose(f, 60.0);
           P.pretranslate(Vector3d(2000, 0, 0));
           return P;
         }};
  const SegmentSuggestion s = timedSuggest("far apart", makeBodies({a, b}, 300, 0.3));
  EXPECT_FALSE(s.ok);
  EXPECT_EQ(s.clusters.size(), 2u);
  EXPECT_NE(s.message.find("within 900 mm"), std::string::npos) << s.message;
}

// ---- degenerate input --------------------------------------------------------------------------

TEST(Segments, DegenerateInputGivesAMessageNotACrash) {
  auto expectFail = [](const Trial& t, const std::string& needle, const SegmentOptions& o = {}) {
    const SegmentSuggestion s = suggestSegments(t, o);
    EXPECT_FALSE(s.ok);
    EXPECT_EQ(s.reference, -1);
    EXPECT_EQ(s.moving, -1);
    EXPECT_NE(s.message.find(needle), std::string::npos) << "expected '" << needle << "' in: " << s.message;
  };
  expectFail(Trial{}, "no frames");

  Trial noFrames;
  noFrames.markers = 8;
  noFrames.labels.assign(8, "X");
  expectFail(noFrames, "no frames");

  Body a{thighMarkers(), {"A1", "A2", "A3", "A4"}, thighPose};
  Body b{shankMarkers(), {"B1", "B2", "B3", "B4"}, [](int f) { return shankPose(f, 60.0); }};
  const Trial good = makeBodies({a, b}, 200, 0.3);
  ASSERT_TRUE(suggestSegments(good).ok);

  Trial five = good;  // keep only 5 markers
  five.markers = 5;
  five.labels.resize(5);
  five.xyz.clear();
  for (int f = 0; f < good.frames; ++f)
    for (int m = 0; m < 5; ++m)
      for (int c = 0; c < 3; ++c) five.xyz.push_back(good.at(f, m)[c]);
  expectFail(five, "fewer than 6 markers");
  Trial two = five;
  two.markers = 2;
  two.labels.resize(2);
  two.xyz.resize(static_cast<std::size_t>(two.frames) * 6);
  expectFail(two, "fewer than 6 markers");

  Trial allNan = good;
  std::fill(allNan.xyz.begin(), allNan.xyz.end(), std::nan(""));
  expectFail(allNan, "no marker is visible");

  Trial mostlyNan = good;  // only 3 markers ever visible
  for (int f = 0; f < mostlyNan.frames; ++f)
    for (int m = 3; m < 8; ++m) setMarker(mostlyNan, f, m, Vector3d::Constant(std::nan("")));
  expectFail(mostlyNan, "fewer than 6 markers are visible in enough frames");

  Trial badSize = good;
  badSize.xyz.pop_back();
  expectFail(badSize, "does not match");

  Trial fewFrames = good;
  fewFrames.frames = 5;
  fewFrames.xyz.resize(static_cast<std::size_t>(5) * 8 * 3);
  expectFail(fewFrames, "too few frames");
  Trial oneFrame = good;
  oneFrame.frames = 1;
  oneFrame.xyz.resize(8 * 3);
  expectFail(oneFrame, "too few frames");

  Trial infinite = good;  // infinities are missing samples; huge finite values are not rigid
  for (std::size_t i = 0; i < infinite.xyz.size(); i += 7) infinite.xyz[i] = std::numeric_limits<double>::infinity();
  for (std::size_t i = 3; i < infinite.xyz.size(); i += 11) infinite.xyz[i] = 1e300;
  const SegmentSuggestion inf = suggestSegments(infinite);
  EXPECT_FALSE(inf.message.empty());

  SegmentOptions nanOption;
  nanOption.maxDistanceSdMm = std::nan("");
  expectFail(good, "maxDistanceSdMm", nanOption);
  SegmentOptions zeroFrames;
  zeroFrames.maxFrames = 0;  // sampled frames clamp to 1: too few
  expectFail(good, "too few frames", zeroFrames);

  Trial noLabels = good;  // fewer labels than markers: treated as unprefixed
  noLabels.labels.clear();
  EXPECT_TRUE(suggestSegments(noLabels).ok);

  // Many markers: beyond the limit the suggestion is refused, quickly.
  Trial many;
  many.frames = 20;
  many.markers = 1100;
  many.labels.assign(1100, "M");
  Rng rng(1);
  for (std::size_t i = 0; i < static_cast<std::size_t>(20) * 1100 * 3; ++i) many.xyz.push_back(1000 * rng.uniform());
  expectFail(many, "too many markers");
}

// 40 bodies of 5 markers (200 markers), 3000 frames, 5% gaps: well under a second natively. The
// bodies move independently, so every cluster is found and no pair is a joint.
TEST(Segments, TwoHundredMarkersAreFast) {
  std::vector<Body> bodies;
  Rng shapeRng(9);
  for (int b = 0; b < 40; ++b) {
    Body body;
    for (int k = 0; k < 5; ++k) {
      body.local.push_back(Vector3d(shapeRng.uniform(-60, 60), shapeRng.uniform(-60, 60), shapeRng.uniform(-60, 60)));
      body.labels.push_back("B" + std::to_string(b) + "_" + std::to_string(k));
    }
    const double w = 0.01 + 0.002 * b, phase = b;
    const Vector3d axis = Vector3d(std::cos(phase), std::sin(phase), 0.5).normalized();
    const Vector3d at(200.0 * (b % 8), 200.0 * (b / 8), 1000);
    body.pose = [=](int f) {
      Eigen::Isometry3d P = Eigen::Isometry3d::Identity();
      P.linear() = Eigen::AngleAxisd(rad(40) * std::sin(w * f + phase), axis).toRotationMatrix();
      P.translation() = at + Vector3d(30 * std::sin(w * 1.3 * f), 30 * std::cos(w * 0.7 * f), 0);
      return P;
    };
    bodies.push_back(std::move(body));
  }
  Trial t = makeBodies(bodies, 3000, 0.3);
  Rng rng(2);
  for (int f = 0; f < t.frames; ++f)
    for (int m = 0; m < t.markers; ++m)
      if (rng.uniform() < 0.05) setMarker(t, f, m, Vector3d::Constant(std::nan("")));
  const auto t0 = std::chrono::steady_clock::now();
  const SegmentSuggestion s = suggestSegments(t);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[200 markers x 3000 frames] %zu clusters, %s, %.1f ms\n", s.clusters.size(), s.message.c_str(), ms);
  EXPECT_FALSE(s.ok) << s.message;
  EXPECT_NE(s.message.find("no pair of clusters behaves like one joint"), std::string::npos) << s.message;
  ASSERT_EQ(s.clusters.size(), 40u);
  for (const Cluster& c : s.clusters) {
    ASSERT_EQ(c.markers.size(), 5u);
    EXPECT_EQ(c.markers.back() - c.markers.front(), 4);  // one body each
    EXPECT_EQ(c.markers.front() % 5, 0);
  }
  // Timing is measured by the benchmarks, not asserted here (ms is printed above).
}

// ---- real files --------------------------------------------------------------------------------

// QTM knee flexion-extension (73 markers, full-body set): the right thigh and the right shank.
// The right thigh markers are RGT, RLFE, RMFE, RTHI1-3; the right shank RATT (tibial
// tuberosity), RLEG1-3, RLM and RSPH (malleoli). RTHI1 and RGT sit on soft tissue and move by
// more than 3 mm SD against the rest, so the thigh cluster is RLFE RTHI2 RTHI3.
TEST(Segments, RightKneeTrialGivesRightThighAndShank) {
  const Trial t = jointfit_test::readDataTrial("c3d/right_knee.c3d");
  ASSERT_EQ(t.markers, 73);
  double ms = 0;
  const SegmentSuggestion s = timedSuggest("right_knee.c3d", t, &ms);
  ASSERT_TRUE(s.ok) << s.message;
  const auto ref = labelsOf(t, s.clusters[s.reference]);
  const auto mov = labelsOf(t, s.clusters[s.moving]);
  EXPECT_TRUE(allIn(ref, {"RGT", "RLFE", "RMFE", "RTHI1", "RTHI2", "RTHI3"})) << join(ref);
  EXPECT_GE(ref.size(), 3u);
  EXPECT_TRUE(allIn(mov, {"RATT", "RLEG1", "RLEG2", "RLEG3", "RLM", "RSPH"})) << join(mov);
  EXPECT_TRUE(contains(mov, "RATT") && contains(mov, "RLEG1") && contains(mov, "RLEG2")) << join(mov);
  EXPECT_GE(mov.size(), 4u);
  EXPECT_GT(s.relativeRomDeg, 30.0);
  EXPECT_TRUE(s.jointLike);
  EXPECT_LT(s.clusters[s.reference].labRotationDeg, s.clusters[s.moving].labRotationDeg);
  // Timing is measured by the benchmarks, not asserted here (ms is printed above).
}

// QTM hip functional trial: the pelvis (ASIS/PSIS) and the right thigh. RLFE and RMFE swap
// labels at file frame 750, so neither may be in any cluster with other thigh markers.
TEST(Segments, RightHipTrialGivesPelvisAndRightThigh) {
  JOINTFIT_REQUIRE_DATA(path, "c3d/right_hip.c3d");
  const Trial t = jointfit_test::readDataTrial("c3d/right_hip.c3d");
  ASSERT_EQ(t.markers, 73);
  double ms = 0;
  const SegmentSuggestion s = timedSuggest("right_hip.c3d", t, &ms);
  ASSERT_TRUE(s.ok) << s.message;
  const auto ref = labelsOf(t, s.clusters[s.reference]);
  const auto mov = labelsOf(t, s.clusters[s.moving]);
  EXPECT_TRUE(allIn(ref, {"LASIS", "RASIS", "LPSIS", "RPSIS"})) << join(ref);
  EXPECT_GE(ref.size(), 3u);
  EXPECT_TRUE(allIn(mov, {"RGT", "RTHI1", "RTHI2", "RTHI3"})) << join(mov);
  EXPECT_GE(mov.size(), 3u);
  EXPECT_GT(s.relativeRomDeg, 30.0);
  EXPECT_TRUE(s.jointLike);
  const int rlfe = t.find("RLFE"), rmfe = t.find("RMFE");
  for (const Cluster& c : s.clusters)
    for (int m : c.markers) {
      EXPECT_NE(m, rlfe);
      EXPECT_NE(m, rmfe);
    }
  // Timing is measured by the benchmarks, not asserted here (ms is printed above).
}

// Vicon Plug-in Gait knee trial (12 Hz): RTHI/RTHIB/RTHID on the thigh, RTIB/RTIBF/RTIBD on the
// shank.
TEST(Segments, TestFuncRkneeGivesRightThighAndShank) {
  const Trial t = jointfit_test::readDataTrial("c3d/Test_func_rknee.c3d");
  ASSERT_EQ(t.markers, 60);
  const SegmentSuggestion s = timedSuggest("Test_func_rknee.c3d", t);
  ASSERT_TRUE(s.ok) << s.message;
  const auto ref = labelsOf(t, s.clusters[s.reference]);
  const auto mov = labelsOf(t, s.clusters[s.moving]);
  EXPECT_TRUE(allIn(ref, {"RTHI", "RTHIB", "RTHID", "RKNE", "RKNEM"})) << join(ref);
  EXPECT_TRUE(allIn(mov, {"RTIB", "RTIBF", "RTIBD", "RANK", "RANKM"})) << join(mov);
  EXPECT_GE(ref.size(), 3u);
  EXPECT_GE(mov.size(), 3u);
  EXPECT_GT(s.relativeRomDeg, 30.0);
}

// The same Vicon capture as CSV and as C3D: the same clusters and the same suggestion (the
// upper arm and the forearm of Daphnee), and the box "boite:" is one cluster of its own.
TEST(Segments, MarkersCsvAndC3dGiveTheSameClusters) {
  const Trial c3d = jointfit_test::readDataTrial("c3d/markers_analogs.c3d");
  const Trial csv = jointfit_test::readDataTrial("text/markers.csv");
  ASSERT_EQ(c3d.markers, 51);
  ASSERT_EQ(csv.markers, 51);
  ASSERT_EQ(c3d.labels, csv.labels);
  const SegmentSuggestion a = timedSuggest("markers_analogs.c3d", c3d);
  const SegmentSuggestion b = timedSuggest("markers.csv", csv);
  ASSERT_TRUE(a.ok) << a.message;
  ASSERT_TRUE(b.ok) << b.message;
  ASSERT_EQ(a.clusters.size(), b.clusters.size());
  for (std::size_t i = 0; i < a.clusters.size(); ++i) {
    EXPECT_EQ(a.clusters[i].markers, b.clusters[i].markers) << i;
    EXPECT_EQ(a.clusters[i].subject, b.clusters[i].subject) << i;
    EXPECT_NEAR(a.clusters[i].rigidityMm, b.clusters[i].rigidityMm, 0.01) << i;
  }
  EXPECT_EQ(a.reference, b.reference);
  EXPECT_EQ(a.moving, b.moving);
  EXPECT_NEAR(a.relativeRomDeg, b.relativeRomDeg, 0.5);
  // No cluster mixes subjects; the box is one 8-marker cluster.
  bool box = false;
  for (const Cluster& c : a.clusters) {
    for (int m : c.markers) EXPECT_EQ(labelSubject(c3d.labels[m]), c.subject);
    if (c.subject == "boite") {
      EXPECT_EQ(c.markers.size(), 8u);
      box = true;
    }
  }
  EXPECT_TRUE(box);
  const auto ref = labelsOf(c3d, a.clusters[a.reference]);
  const auto mov = labelsOf(c3d, a.clusters[a.moving]);
  EXPECT_TRUE(allIn(ref, {"Daphnee:DELT", "Daphnee:ARMl", "Daphnee:ARMm", "Daphnee:ARMp_up", "Daphnee:ARMp_do",
                          "Daphnee:EPICl", "Daphnee:EPICm"}))
      << join(ref);
  EXPECT_TRUE(allIn(mov, {"Daphnee:LARMm", "Daphnee:LARMl", "Daphnee:LARM_elb", "Daphnee:LARM_ant"})) << join(mov);
  EXPECT_GT(a.relativeRomDeg, 30.0);
  EXPECT_TRUE(a.jointLike);
}

// ---- every functional trial: the right pair, side, joint and default method (issue 11) ------

namespace {
struct Expected {
  const char* file;
  std::set<std::string> reference, moving;  // the allowed labels of each segment
  Side side;
  JointName joint;
  const char* method;
};
void checkFunctional(const Expected& e, std::size_t minReference = 3) {
  const Trial t = jointfit_test::readDataTrial(e.file);
  ASSERT_GT(t.markers, 0) << e.file;
  SegmentOptions o;
  o.fileName = e.file;
  const SegmentSuggestion s = timedSuggest(e.file, t, nullptr, o);
  ASSERT_TRUE(s.ok) << e.file << ": " << s.message;
  const auto ref = labelsOf(t, s.clusters[s.reference]);
  const auto mov = labelsOf(t, s.clusters[s.moving]);
  EXPECT_TRUE(allIn(ref, e.reference)) << e.file << " reference: " << join(ref);
  EXPECT_TRUE(allIn(mov, e.moving)) << e.file << " moving: " << join(mov);
  EXPECT_GE(ref.size(), minReference) << e.file << " reference: " << join(ref);
  EXPECT_GE(mov.size(), 3u);
  EXPECT_GT(s.relativeRomDeg, 30.0) << e.file;
  // A joint of two rigid bones: the residual within what their own deformation explains.
  EXPECT_LE(s.jointResidualMm, 3 * s.explainedResidualMm + 5) << e.file;
  EXPECT_TRUE(s.warnings.empty()) << e.file << ": " << (s.warnings.empty() ? "" : s.warnings[0]);
  EXPECT_EQ(s.side, e.side) << e.file;
  EXPECT_EQ(s.joint, e.joint) << e.file;
  EXPECT_EQ(s.functionalMethod, e.method) << e.file;
  // Each of these hips has its pelvis landmarks and each knee its epicondyles: fused by default.
  EXPECT_EQ(s.defaultMethod, "fused") << e.file;
  // Confirmed on every frame of the trial: within the linkage limit.
  EXPECT_GT(s.clusters[s.reference].confirmedRigidityMm, 0.0);
  EXPECT_LT(s.clusters[s.reference].confirmedRigidityMm, 8.0) << e.file;
  EXPECT_LT(s.clusters[s.moving].confirmedRigidityMm, 8.0) << e.file;
  // No still marker is in a cluster.
  for (const Cluster& c : s.clusters)
    for (int m : c.markers) EXPECT_FALSE(std::binary_search(s.stillMarkers.begin(), s.stillMarkers.end(), m));
}
}  // namespace

TEST(Segments, FunctionalTrialsGetTheirJointSideAndMethod) {
  const std::set<std::string> pigPelvis{"LASI", "RASI", "LPSI", "RPSI", "SACR", "S3"};  // S3: a sacral marker
  // The knees track the thigh on its cluster, not on the epicondyles (landmarks, which slide).
  checkFunctional({"c3d/Test_func_rknee.c3d", {"RTHI", "RTHIB", "RTHID"},
                   {"RTIB", "RTIBF", "RTIBD", "RANK", "RANKM"}, Side::Right, JointName::Knee, "sara"});
  checkFunctional({"c3d/Test_func_lknee.c3d", {"LTHI", "LTHIB", "LTHID"},
                   {"LTIB", "LTIBF", "LTIBD", "LANK", "LANKM"}, Side::Left, JointName::Knee, "sara"});
  // The hips: the pelvis on >= 4 of its markers, the thigh cluster (not the shank).
  checkFunctional({"c3d/Test_func_rhip.c3d", pigPelvis, {"RTHI", "RTHIB", "RTHID"}, Side::Right, JointName::Hip, "score"}, 4);
  checkFunctional({"c3d/Test_func_lhip.c3d", pigPelvis, {"LTHI", "LTHIB", "LTHID"}, Side::Left, JointName::Hip, "score"}, 4);
  checkFunctional({"c3d/right_knee.c3d", {"RGT", "RTHI1", "RTHI2", "RTHI3"},
                   {"RATT", "RLEG1", "RLEG2", "RLEG3", "RLM", "RSPH"}, Side::Right, JointName::Knee, "sara"});
}

// Pairs that are no joint: the sample files' trunk and forearm (an adjacent pair is suggested
// instead), both legs or several bones in one cluster (no suggestion).
TEST(Segments, OnlyAdjacentSegmentsFormAJoint) {
  for (const char* file : {"c3d/pc_real.c3d", "c3d/dec_int.c3d", "c3d/sgi_real.c3d"}) {
    const Trial t = jointfit_test::readDataTrial(file);
    const SegmentSuggestion s = timedSuggest(file, t);
    ASSERT_TRUE(s.ok) << file << ": " << s.message;
    EXPECT_TRUE(s.anatomical) << file;
    bool proximal = false;
    EXPECT_NE(adjacentJoint(s.clusters[s.reference].part, s.clusters[s.moving].part, proximal), JointName::Unknown)
        << file << ": " << bodyPartName(s.clusters[s.reference].part) << " -> " << bodyPartName(s.clusters[s.moving].part);
    EXPECT_TRUE(proximal) << file;
    EXPECT_LE(s.jointResidualMm, 3 * s.explainedResidualMm + 5) << file;
  }
  for (const char* file : {"c3d/admarche2.c3d", "c3d/kyowadengyo.c3d"}) {
    const Trial t = jointfit_test::readDataTrial(file);
    const SegmentSuggestion s = timedSuggest(file, t);
    EXPECT_FALSE(s.ok) << file << ": " << s.message;
    EXPECT_TRUE(s.message.find("joint") != std::string::npos) << s.message;
  }
}

TEST(Segments, ExtendedTrialsThatAreNoJointGetNoSuggestion) {
  JOINTFIT_REQUIRE_DATA(bts, "c3d/BTS.c3d");
  JOINTFIT_REQUIRE_DATA(phasespace, "c3d/phasespace_sample.c3d");
  for (const char* file : {"c3d/BTS.c3d", "c3d/phasespace_sample.c3d"}) {
    const SegmentSuggestion s = timedSuggest(file, jointfit_test::readDataTrial(file));
    EXPECT_FALSE(s.ok) << file << ": " << s.message;
  }
}

// A hip with a realistic thigh soft-tissue artefact (5-8 mm, each marker its own smooth motion
// partly locked to the hip angle, so the thigh's inter-marker distances vary by several mm) and a
// knee that bends a little: the pelvis -> thigh pair, not the shank, with labels and without.
namespace {
Trial artefactHip(bool labelled, double artefactMm, std::uint64_t seed) {
  Rng rng(seed);
  const int F = 600;
  const Vector3d hip(0, -90, 900);  // lab, mm
  const std::vector<Vector3d> pelvis{{120, 0, 100}, {120, -180, 100}, {-60, -40, 120}, {-60, -140, 120}};
  const std::vector<Vector3d> thigh{{40, -10, -150}, {60, 20, -260}, {20, -40, -330}, {50, 30, -200}};
  const std::vector<Vector3d> shank{{40, -10, -520}, {60, 20, -600}, {20, -40, -700}, {50, 30, -650}};
  std::vector<Vector3d> amp(thigh.size()), phase(thigh.size());
  for (std::size_t k = 0; k < thigh.size(); ++k) {
    amp[k] = Vector3d(rng.uniform(), rng.uniform(), rng.uniform()).normalized() * artefactMm;
    phase[k] = Vector3d(rng.uniform(), rng.uniform(), rng.uniform()) * 2 * kPi;
  }
  Trial t;
  t.frames = F;
  t.rateHz = 100;
  t.labels = labelled ? std::vector<std::string>{"RASI", "LASI", "RPSI", "LPSI", "RTHI1", "RTHI2", "RTHI3", "RTHI4",
                                                 "RTIB1", "RTIB2", "RTIB3", "RTIB4"}
                      : std::vector<std::string>{"M1", "M2", "M3", "M4", "M5", "M6", "M7", "M8", "M9", "M10", "M11", "M12"};
  t.markers = 12;
  t.xyz.assign(static_cast<std::size_t>(F) * 12 * 3, 0.0);
  for (int f = 0; f < F; ++f) {
    const double s = 2 * kPi * f / 200.0;
    // The pelvis sways a little; the thigh flexes +-30 deg and abducts +-15 deg about the hip.
    const Eigen::Matrix3d P = Eigen::AngleAxisd(rad(4) * std::sin(0.5 * s), Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Matrix3d T = P * (Eigen::AngleAxisd(rad(30) * std::sin(s), Vector3d::UnitY()) *
                                   Eigen::AngleAxisd(rad(15) * std::sin(0.7 * s), Vector3d::UnitX()))
                                      .toRotationMatrix();
    const double knee = rad(8) * (1 + std::sin(1.3 * s));
    const Vector3d kneeCentre(0, 0, -420);
    int m = 0;
    auto put = [&](const Vector3d& x) {
      setMarker(t, f, m++, x + 0.4 * Vector3d(rng.normal(), rng.normal(), rng.normal()));
    };
    for (const Vector3d& x : pelvis) put(hip + P * (x - Vector3d(0, -90, 0)));
    for (std::size_t k = 0; k < thigh.size(); ++k) {
      const Vector3d skin(amp[k].x() * std::sin(s + phase[k].x()), amp[k].y() * std::sin(1.9 * s + phase[k].y()),
                          amp[k].z() * std::sin(0.6 * s + phase[k].z()));
      put(hip + T * (thigh[k] + skin));
    }
    const Eigen::Matrix3d K = Eigen::AngleAxisd(-knee, Vector3d::UnitY()).toRotationMatrix();
    for (const Vector3d& x : shank) put(hip + T * (kneeCentre + K * (x - kneeCentre)));
  }
  return t;
}
}  // namespace

TEST(Segments, HipWithThighSkinArtefactGivesPelvisAndThigh) {
  // Unlabelled markers are grouped by their distance SDs alone: up to 8 mm SD in the first phase
  // of the linkage, up to 15 mm for the markers it leaves over (a thigh under skin artefact); it
  // may leave one thigh marker out. At 8 mm, with the knee bending only 0-16 deg, the thigh moves
  // against the shank barely more than against itself: without labels that is a limit.
  for (bool labelled : {true, false})
    for (double mm : {5.0, 6.5, 8.0}) {
      if (!labelled && mm > 7) continue;
      const Trial t = artefactHip(labelled, mm, 11);
      SegmentOptions o;
      o.fileName = "session_right_hip.c3d";
      const SegmentSuggestion s = timedSuggest(labelled ? "artefact hip, labelled" : "artefact hip, unlabelled", t, nullptr, o);
      ASSERT_TRUE(s.ok) << s.message;
      EXPECT_EQ(s.clusters[s.reference].markers, (std::vector<int>{0, 1, 2, 3})) << labelled << " " << mm;
      const std::vector<int>& mov = s.clusters[s.moving].markers;
      if (labelled) {
        EXPECT_EQ(mov, (std::vector<int>{4, 5, 6, 7})) << mm;
      } else {  // the thigh, perhaps without its most deforming marker: never the shank
        EXPECT_GE(mov.size(), 3u);
        for (int m : mov) EXPECT_TRUE(m >= 4 && m <= 7) << m;
      }
      EXPECT_EQ(s.joint, JointName::Hip);
      EXPECT_EQ(s.functionalMethod, "score");
      EXPECT_EQ(s.defaultMethod, labelled ? "fused" : "score");  // the pelvis landmarks by label
    }
}

TEST(Segments, ExtendedFunctionalTrialsGetTheirJointSideAndMethod) {
  JOINTFIT_REQUIRE_DATA(hip, "c3d/right_hip.c3d");
  JOINTFIT_REQUIRE_DATA(circle, "text/RightBigCircle1.csv");
  checkFunctional({"c3d/right_hip.c3d", {"LASIS", "RASIS", "LPSIS", "RPSIS"}, {"RGT", "RTHI1", "RTHI2", "RTHI3"},
                   Side::Right, JointName::Hip, "score"});
  checkFunctional({"text/RightBigCircle1.csv", {"RAsis", "LAsis", "RPsi", "LPsi"},
                   {"RThigh1", "RThigh2", "RThigh3", "RKneeOut", "RKneeIn"}, Side::Right, JointName::Hip, "score"});
}

TEST(Segments, FunctionalMethodFollowsTheJointThenTheMotion) {
  EXPECT_EQ(functionalMethodFor(JointName::Hip, true, JointKind::Hinge).method, "score");
  EXPECT_EQ(functionalMethodFor(JointName::Hip, true, JointKind::Hinge).reason, "hip");
  EXPECT_EQ(functionalMethodFor(JointName::Elbow, false, JointKind::Ball).method, "sara");
  EXPECT_EQ(functionalMethodFor(JointName::Unknown, true, JointKind::Ball).method, "score");
  EXPECT_EQ(functionalMethodFor(JointName::Unknown, true, JointKind::Ball).reason, "ball-like motion");
  EXPECT_EQ(functionalMethodFor(JointName::Unknown, true, JointKind::Hinge).reason, "hinge-like motion");
  EXPECT_EQ(functionalMethodFor(JointName::Unknown, false, JointKind::Ball).method, "sara");  // no reading: no ball
  EXPECT_EQ(functionalMethodFor(JointName::Unknown, true, JointKind::Unclear).reason, "no joint named and the motion is not ball-like");
}
