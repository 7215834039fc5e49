// Tests of the hinge-or-ball reading (wasm/core/estimators/joint_reading.cpp) and of its use by
// every method through estimate(): known hinges and ball joints, simulated and real.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>

#include "estimators/joint_reading.h"
#include "joint_test_support.h"
#include "pose/pose.h"
#include "readers/recording.h"
#include "simulation/virtual_joint.h"
#include "test_data.h"

using namespace jointfit;
using namespace jointfit_test;

namespace {

JointData simulatedHinge(Scenario sc, Noise noise, double romDeg, std::uint64_t seed, int frames = 0) {
  SimulationOptions so;
  if (frames > 0) so.frames = frames;
  so.scenario = sc;
  so.noise = noise;
  so.romDeg = romDeg;
  so.seed = seed;
  const SimulatedTrial sim = simulateHinge(so);
  const SegmentPoses a = estimatePoses(sim.trial, sim.reference), b = estimatePoses(sim.trial, sim.moving);
  EXPECT_EQ(a.status, Status::Ok);
  EXPECT_EQ(b.status, Status::Ok);
  return makeJointData(sim.trial, a, b);
}

/// Smooth motion about a ball joint: flexion F cos(wt) about the design x axis and abduction
/// B sin(k wt) about z, two turns of w over the trial, with independent marker noise; the
/// reference segment stands still. F = B, k = 1 is circumduction (the moving segment's long axis
/// traces a cone); B << F with k = 3 a hinge with an uncoupled wobble.
JointData ballMotion(double flexDeg, double abdDeg, int harmonic, double noiseMm, std::uint64_t seed, int frames = 300) {
  Rng rng(seed);
  const double mov[4][3] = {{25, -155, 30}, {-30, -145, 20}, {-5, -170, -25}, {10, -130, -30}};
  const double ref[4][3] = {{30, 105, 25}, {-25, 95, 30}, {5, 120, -30}, {-5, 80, -25}};
  Trial t;
  t.frames = frames;
  t.markers = 8;
  t.labels = {"R1", "R2", "R3", "R4", "M1", "M2", "M3", "M4"};
  t.rateHz = 100;
  t.xyz.resize(static_cast<std::size_t>(t.frames) * 24);
  const double F = flexDeg * M_PI / 180.0, B = abdDeg * M_PI / 180.0;
  for (int f = 0; f < t.frames; ++f) {
    const double w = 4.0 * M_PI * f / t.frames;
    const Eigen::Matrix3d Rm = (Eigen::AngleAxisd(F * std::cos(w), Eigen::Vector3d::UnitX()) *
                                Eigen::AngleAxisd(B * std::sin(harmonic * w), Eigen::Vector3d::UnitZ())).toRotationMatrix();
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d xr(ref[k][0], ref[k][1], ref[k][2]);
      const Eigen::Vector3d xm = Rm * Eigen::Vector3d(mov[k][0], mov[k][1], mov[k][2]);
      for (int c = 0; c < 3; ++c) {
        t.xyz[(static_cast<std::size_t>(f) * 8 + k) * 3 + c] = xr[c] + noiseMm * rng.normal();
        t.xyz[(static_cast<std::size_t>(f) * 8 + 4 + k) * 3 + c] = xm[c] + noiseMm * rng.normal();
      }
    }
  }
  const SegmentPoses a = estimatePoses(t, {0, 1, 2, 3}), b = estimatePoses(t, {4, 5, 6, 7});
  EXPECT_EQ(a.status, Status::Ok);
  EXPECT_EQ(b.status, Status::Ok);
  return makeJointData(t, a, b);
}

void print(const char* what, const JointReading& r) {
  std::printf("%-34s %-7s sigma6/sigma5 %.3f, perfect hinge %.3f (95%% %.3f), noise %.2f deg\n", what,
              jointKindName(r.kind), r.ratio, r.expectedHingeRatio, r.hingeUpperRatio, r.noiseDeg);
}

/// Every axis method through estimate(): all give the same status, and none warns of a ball joint.
void expectAxisMethodsAgree(const JointData& data, Status expected) {
  for (Method m : axisMethods()) {
    const Result r = estimate(m, data);
    EXPECT_EQ(r.status, expected) << methodName(m) << ": " << r.message;
    EXPECT_TRUE(r.jointReading.valid) << methodName(m);
    for (const std::string& w : r.warnings) EXPECT_EQ(w.find("ball joint"), std::string::npos) << methodName(m) << ": " << w;
  }
}

}  // namespace

// The case of issue 10: SARA refused a +-2 degree hinge (sigma6/sigma5 above the old fixed 0.75)
// while the mean helical axis and the fits returned it. A perfect hinge with the paper's noise
// (1 mm, both segments moving, combined noise) at RoM +-2 degrees has sigma6/sigma5 near 0.75.
TEST(JointReading, ReadsASmallNoisyHingeAsAHingeForEveryMethod) {
  for (std::uint64_t seed : {1, 2, 3}) {
    const JointData data = simulatedHinge(Scenario::B, Noise::Combined, 2.0, seed);
    const JointReading r = readJoint(data, allFrames(data));
    print("hinge B combined +-2 deg", r);
    ASSERT_TRUE(r.valid);
    EXPECT_EQ(r.kind, JointKind::Hinge) << r.words;
    EXPECT_GT(r.ratio, 0.5);                 // a fixed cut-off at 0.3 called it a ball joint
    EXPECT_GT(r.expectedHingeRatio, 0.5);    // and so does the noise: the expectation follows it
    EXPECT_LT(std::abs(r.ratio / r.expectedHingeRatio - 1.0), 0.15);
    expectAxisMethodsAgree(data, Status::Ok);
  }
}

TEST(JointReading, ReadsNoisyHingesOfTwentyToSixtyDegreesAsHinges) {
  for (double rom : {20.0, 45.0, 60.0})
    for (Scenario sc : {Scenario::A, Scenario::B}) {
      const JointData data = simulatedHinge(sc, Noise::Combined, rom, 7);
      const JointReading r = readJoint(data, allFrames(data));
      print(("hinge " + std::string(scenarioName(sc)) + " +-" + std::to_string(int(rom)) + " deg").c_str(), r);
      ASSERT_TRUE(r.valid);
      EXPECT_EQ(r.kind, JointKind::Hinge) << r.words;
      EXPECT_LT(std::abs(r.ratio / r.expectedHingeRatio - 1.0), 0.15);
      EXPECT_NE(r.words.find("consistent with a hinge"), std::string::npos);
    }
}

TEST(JointReading, ReadsAnExactHingeAsAHinge) {
  SyntheticOptions o;  // no noise: sigma6 is round-off, the expected ratio zero
  const auto s = makeSynthetic(o);
  const JointData data = jointData(s);
  const JointReading r = readJoint(data, allFrames(data));
  ASSERT_TRUE(r.valid);
  EXPECT_EQ(r.kind, JointKind::Hinge) << r.words;
  EXPECT_LT(r.ratio, 1e-6);
}

TEST(JointReading, ReadsCircumductionAsABallJointAndEveryAxisMethodRefusesIt) {
  for (double cone : {15.0, 30.0}) {
    const JointData data = ballMotion(cone, cone, 1, 1.0, 3);
    const JointReading r = readJoint(data, allFrames(data));
    print(("circumduction cone " + std::to_string(int(cone)) + " deg").c_str(), r);
    ASSERT_TRUE(r.valid);
    EXPECT_EQ(r.kind, JointKind::Ball) << r.words;
    EXPECT_GT(r.ratio, 0.45);
    EXPECT_NE(r.words.find("ball joint"), std::string::npos);
    for (Method m : axisMethods()) {
      const Result e = estimate(m, data);
      EXPECT_EQ(e.status, Status::NotHinge) << methodName(m) << ": " << e.message;
      EXPECT_NE(e.message.find("SCoRE"), std::string::npos) << methodName(m);
      EXPECT_EQ(e.jointReading.kind, JointKind::Ball);
    }
    const Result c = estimate(Method::Score, data);
    ASSERT_TRUE(c.ok()) << c.message;
    EXPECT_TRUE(c.warnings.empty() || c.warnings[0].find("close to a hinge") == std::string::npos);
  }
}

// Between the two: flexion of +-30 degrees with an uncoupled abduction wobble of +-11 degrees
// (three times as fast): sigma6/sigma5 about 0.38, far above a perfect hinge's but not a ball joint.
// Every axis method returns the axis with the reading as a warning.
TEST(JointReading, ReadsAHingeWithAnUncoupledWobbleAsUnclearAndWarnsEveryAxisMethod) {
  const JointData data = ballMotion(30.0, 11.0, 3, 1.0, 5);
  const JointReading r = readJoint(data, allFrames(data));
  print("flexion 30, wobble 11 deg", r);
  ASSERT_TRUE(r.valid);
  EXPECT_EQ(r.kind, JointKind::Unclear) << r.words;
  EXPECT_GT(r.ratio, 0.3);
  EXPECT_LT(r.ratio, 0.45);
  EXPECT_LT(r.hingeUpperRatio, 0.15);
  for (Method m : axisMethods()) {
    const Result e = estimate(m, data);
    ASSERT_TRUE(e.ok()) << methodName(m) << ": " << e.message;
    bool warned = false;
    for (const std::string& w : e.warnings) warned |= w == r.words;
    EXPECT_TRUE(warned) << methodName(m);
  }
}

// Rotation about random axes (no axis at all) is no hinge, even when small.
TEST(JointReading, ReadsSmallRotationsAboutRandomAxesAsABallJoint) {
  SyntheticOptions o;
  o.ball = true;
  o.romDeg = 8;
  o.noiseSdMm = 0.2;
  const auto s = makeSynthetic(o);
  const JointData data = jointData(s);
  const JointReading r = readJoint(data, allFrames(data));
  print("random axes, 8 deg", r);
  ASSERT_TRUE(r.valid);
  EXPECT_EQ(r.kind, JointKind::Ball) << r.words;
  EXPECT_EQ(estimate(Method::Sara, data).status, Status::NotHinge);
  EXPECT_EQ(estimate(Method::GeometricAxis, data).status, Status::NotHinge);
}

namespace {

JointData realJoint(const std::string& path, const std::string& ref, const std::string& mov) {
  const std::vector<std::uint8_t> bytes = loadBytes(path);
  const ReadOutcome rec = readAny(bytes.data(), bytes.size(), path);
  EXPECT_TRUE(rec.ok) << path;
  if (!rec.ok) return JointData{};
  const Trial& t = rec.recording.trial;
  auto indices = [&](const std::string& list) {
    std::vector<int> v;
    std::stringstream ss(list);
    std::string label;
    while (std::getline(ss, label, ',')) {
      v.push_back(t.find(label));
      EXPECT_GE(v.back(), 0) << label;
    }
    return v;
  };
  const SegmentPoses a = estimatePoses(t, indices(ref)), b = estimatePoses(t, indices(mov));
  EXPECT_EQ(a.status, Status::Ok) << a.message;
  EXPECT_EQ(b.status, Status::Ok) << b.message;
  return makeJointData(t, a, b);
}

}  // namespace

// Real hips (Vicon Plug-in Gait functional trials, pelvis -> thigh): sigma6/sigma5 0.68 and 0.63,
// a perfect hinge with their noise and angles gives about 0.06: ball joints, refused by every axis method.
TEST(JointReading, ReadsTheRealHipsAsBallJoints) {
  const std::string files[2][3] = {{"c3d/Test_func_rhip.c3d", "LASI,RASI,LPSI,RPSI", "RTHI,RTHIB,RTHID"},
                                   {"c3d/Test_func_lhip.c3d", "LASI,RASI,LPSI,RPSI", "LTHI,LTHIB,LTHID"}};
  for (const auto& f : files) {
    const std::string path = dataPath(f[0]);
    ASSERT_FALSE(path.empty()) << f[0] << " is bundled";
    const JointData data = realJoint(path, f[1], f[2]);
    ASSERT_GT(data.size(), 100);
    const JointReading r = readJoint(data, allFrames(data));
    print(f[0].c_str(), r);
    ASSERT_TRUE(r.valid);
    EXPECT_EQ(r.kind, JointKind::Ball) << r.words;
    EXPECT_GT(r.ratio, 0.55);
    EXPECT_LT(r.ratio, 0.75);
    EXPECT_LT(r.hingeUpperRatio, 0.15);
    EXPECT_EQ(estimate(Method::Sara, data).status, Status::NotHinge);
    EXPECT_EQ(estimate(Method::Mha, data).status, Status::NotHinge);
    EXPECT_TRUE(estimate(Method::Score, data).ok());
  }
}

// Real knees: right_knee.c3d (QTM, RLFE RTHI2 RTHI3 -> RATT RLEG1-3) and Test_func_rknee.c3d
// (Vicon, RTHI RTHIB RTHID -> RTIB RTIBF RTIBD): hinges, no ball-joint warning on any axis method.
TEST(JointReading, ReadsTheRealKneesAsHinges) {
  const std::string files[2][3] = {{"c3d/right_knee.c3d", "RLFE,RTHI2,RTHI3", "RATT,RLEG1,RLEG2,RLEG3"},
                                   {"c3d/Test_func_rknee.c3d", "RTHI,RTHIB,RTHID", "RTIB,RTIBF,RTIBD"}};
  for (const auto& f : files) {
    const std::string path = dataPath(f[0]);
    ASSERT_FALSE(path.empty()) << f[0] << " is bundled";
    const JointData data = realJoint(path, f[1], f[2]);
    ASSERT_GT(data.size(), 100);
    const JointReading r = readJoint(data, allFrames(data));
    print(f[0].c_str(), r);
    ASSERT_TRUE(r.valid);
    EXPECT_EQ(r.kind, JointKind::Hinge) << r.words;
    EXPECT_LT(r.ratio, 0.2);
    expectAxisMethodsAgree(data, Status::Ok);
  }
}

TEST(JointReading, IsInvalidWithoutRotationAndWithTooFewFrames) {
  SyntheticOptions o;
  o.romDeg = 0;
  o.globalRotationDeg = 0;
  const auto s = makeSynthetic(o);
  const JointData data = jointData(s);
  EXPECT_FALSE(readJoint(data, allFrames(data)).valid);
  EXPECT_FALSE(readJoint(data, {0, 1}).valid);
  EXPECT_FALSE(readJoint(data, {0, 1}).words.empty());
}

// A long trial's virtual hinges turn through 400 of its frames, their sums scaled to all n
// (readJoint): on hinges and ball motions of 4 000 and 20 000 frames the reading is the one the
// draws over every frame give, within 2% in the expected ratio and 3% in its 95th percentile.
// Without the scaling (the m-frame sums read as n-frame ones) the expected ratio would be near 1.
TEST(JointReading, ALongTrialReadsAsWithDrawsOverEveryFrame) {
  struct Case { const char* what; JointData data; };
  std::vector<Case> cases;
  for (int frames : {4000, 20000}) {
    cases.push_back({"hinge B combined +-5 deg", simulatedHinge(Scenario::B, Noise::Combined, 5.0, 11, frames)});
    cases.push_back({"hinge A combined +-30 deg", simulatedHinge(Scenario::A, Noise::Combined, 30.0, 12, frames)});
    cases.push_back({"circumduction 15 deg", ballMotion(15.0, 15.0, 1, 1.0, 13, frames)});
    cases.push_back({"hinge with a 2 deg wobble", ballMotion(30.0, 2.0, 3, 1.0, 14, frames)});
  }
  for (const Case& c : cases) {
    const std::vector<int> sel = allFrames(c.data);
    const JointReading every = readJoint(c.data, sel, c.data.size());
    const JointReading sampled = readJoint(c.data, sel);
    std::printf("%d frames, ", c.data.size());
    print(c.what, every);
    std::printf("%d frames, ", c.data.size());
    print("  the same from 400 frames", sampled);
    ASSERT_TRUE(every.valid);
    ASSERT_TRUE(sampled.valid);
    EXPECT_EQ(sampled.kind, every.kind) << c.what << ": " << sampled.words;
    EXPECT_EQ(sampled.ratio, every.ratio);  // observed on every frame either way
    EXPECT_NEAR(sampled.expectedHingeRatio, every.expectedHingeRatio, 0.02 * every.expectedHingeRatio) << c.what;
    EXPECT_NEAR(sampled.hingeUpperRatio, every.hingeUpperRatio, 0.03 * every.hingeUpperRatio) << c.what;
  }
}

// The observed ratio is sigma6/sigma5 of SARA's own system (the ratio read from sum Q_i, which
// readJoint forms from the unit quaternions' products), and the reading from the quaternions
// motionRange hands on is the one readJoint forms itself, and the one a hinge's twists about the
// matrices' mean rotation give: checked on a hinge, a ball motion and a frame subset.
TEST(JointReading, TheRatioIsSaraSigma6OverSigma5AndTheSharedQuaternionsGiveTheSameReading) {
  struct Case { const char* what; JointData data; };
  std::vector<Case> cases;
  cases.push_back({"hinge B combined +-20 deg", simulatedHinge(Scenario::B, Noise::Combined, 20.0, 21)});
  cases.push_back({"hinge A independent +-45 deg, 2000 frames", simulatedHinge(Scenario::A, Noise::Independent, 45.0, 22, 2000)});
  cases.push_back({"circumduction 20 deg", ballMotion(20.0, 20.0, 1, 1.0, 23)});
  for (const Case& c : cases) {
    const std::vector<int> sel = allFrames(c.data);
    const Result s = sara(c.data, sel);
    ASSERT_TRUE(s.ok()) << c.what;
    std::vector<Eigen::Quaterniond> relative;
    motionRange(c.data, &relative);
    ASSERT_EQ(relative.size(), static_cast<std::size_t>(c.data.size()));
    for (int i : {0, c.data.size() / 2, c.data.size() - 1})
      EXPECT_LT((relative[static_cast<std::size_t>(i)].toRotationMatrix() - c.data.Q(i)).norm(), 1e-12) << c.what;
    const JointReading shared = readJoint(c.data, sel, relative);
    const JointReading own = readJoint(c.data, sel);
    ASSERT_TRUE(shared.valid) << c.what;
    EXPECT_NEAR(shared.ratio, s.singularValues[5] / s.singularValues[4], 1e-9 * shared.ratio) << c.what;
    EXPECT_NEAR(own.ratio, shared.ratio, 1e-12 * shared.ratio) << c.what;
    EXPECT_NEAR(own.expectedHingeRatio, shared.expectedHingeRatio, 1e-9 * shared.expectedHingeRatio) << c.what;
    EXPECT_NEAR(own.hingeUpperRatio, shared.hingeUpperRatio, 1e-9 * shared.hingeUpperRatio) << c.what;
    EXPECT_EQ(own.kind, shared.kind) << c.what;
    // Every other frame: the subset's reading from the shared quaternions, and SARA's on it.
    std::vector<int> half;
    for (std::size_t i = 0; i < sel.size(); i += 2) half.push_back(sel[i]);
    const JointReading sub = readJoint(c.data, half, relative);
    const Result sh = sara(c.data, half);
    EXPECT_NEAR(sub.ratio, sh.singularValues[5] / sh.singularValues[4], 1e-9 * sub.ratio) << c.what;
  }
}

