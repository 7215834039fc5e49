// analysis/fusion.h with known truth: simulated hips and knees across the range of motion, thigh
// soft-tissue artefact of 5-7 mm (a drift not locked to the angle, or a translation locked to
// it), truth = the regression (Harrington 2007 / the epicondyle line) plus an individual
// deviation with the literature's spread. The generator below shares no code with the code under
// test (its own pelvis geometry, its own Harrington formula, std::mt19937_64).
// Checks: in every RoM band the fused median error is <= 1.2x the better of the functional and
// the anatomical ones; the fused p95 covers the true error in >= 80 % of trials; a wrong landmark
// triggers the disagreement warning. JOINTFIT_FUSION_TABLE=1 prints the tables (docs/fusion.md).
#include "analysis/fusion.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "analysis/analysis.h"

using namespace jointfit;
using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

constexpr double kPi = 3.14159265358979323846;
double rad(double d) { return d * kPi / 180.0; }
constexpr int kFrames = 300;

struct Rand {
  std::mt19937_64 g;
  explicit Rand(std::uint64_t s) : g(s) {}
  double n() { return std::normal_distribution<double>(0.0, 1.0)(g); }
  double u(double a, double b) { return std::uniform_real_distribution<double>(a, b)(g); }
};

Matrix3d rot(const Vector3d& v) {
  const double a = v.norm();
  return a > 0 ? Matrix3d(Eigen::AngleAxisd(a, v / a)) : Matrix3d::Identity();
}

void put(Trial& t, int f, int m, const Vector3d& x) {
  for (int c = 0; c < 3; ++c) t.xyz[(static_cast<std::size_t>(f) * t.markers + m) * 3 + c] = x[c];
}

// Soft-tissue artefact of one cluster: a slow collective translation (three random sinusoids per
// coordinate, not locked to the joint angle) of RMS amplitude `mm`, plus 0.5 mm independent noise.
struct Artefact {
  Vector3d amp[3], freq, phase[3];
  Artefact(Rand& r, double mm) {
    for (int k = 0; k < 3; ++k) {
      amp[k] = Vector3d(r.n(), r.n(), r.n()).normalized() * (mm * std::sqrt(2.0 / 3.0));
      freq[k] = r.u(0.3, 2.5);
      phase[k] = Vector3d(r.u(0, 2 * kPi), r.u(0, 2 * kPi), r.u(0, 2 * kPi));
    }
  }
  Vector3d at(int f) const {
    Vector3d o = Vector3d::Zero();
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c) o[c] += amp[k][c] * std::sin(2 * kPi * freq[k] * f / kFrames + phase[k][c]);
    return o;
  }
};

// The artefact's family: Drift, a slow translation not locked to the angle (Artefact above);
// Locked, a translation of the cluster linear in the joint's angles (the skin lags the bone in
// step with the motion: Cappozzo et al. 1996), which moves the functional estimate itself.
enum class Family { Drift, Locked };

struct Case {
  Trial trial;
  std::vector<int> reference, moving;
  // Truth in the reference bone frame, and the bone -> lab pose of the reference bone at frame 0.
  Vector3d centre = Vector3d::Zero(), axis = Vector3d::UnitZ();
  std::vector<Vector3d> refBoneShape;  // the reference cluster markers in the bone frame (no artefact)
};

// A right hip: pelvis (RASI, LASI, RPSI, LPSI, SACR: the reference cluster, rigid) in its ISB frame,
// the thigh cluster (RTHI1..4) about the true centre, flexion +-amp, abduction +-amp/2, rotation
// +-amp/3, thigh artefact 5-7 mm.
Case simulatedHip(std::uint64_t seed, double ampDeg, bool wrongLandmark = false, Family family = Family::Drift) {
  Rand r(seed);
  Case c;
  const double pw = r.u(220, 270), pd = r.u(140, 175);
  // Harrington 2007 (own copy): X = -0.24 PD - 9.9, Y = -0.30 PW - 10.9, Z = 0.33 PW + 7.3.
  const Vector3d regression(-0.24 * pd - 9.9, -0.30 * pw - 10.9, 0.33 * pw + 7.3);
  const Vector3d deviation(kHarringtonSdMm[0] * r.n(), kHarringtonSdMm[1] * r.n(), kHarringtonSdMm[2] * r.n());
  c.centre = regression + deviation;
  const std::vector<Vector3d> pelvis = {{0, 0, pw / 2}, {0, 0, -pw / 2}, {-pd, 15, 45}, {-pd, 15, -45}, {-pd - 10, 20, 0}};
  c.refBoneShape = pelvis;
  const std::vector<Vector3d> thigh = {{35, -160, 30}, {-25, -210, 50}, {30, -280, 45}, {-5, -330, 25}};  // about the centre
  Trial& t = c.trial;
  t.labels = {"RASI", "LASI", "RPSI", "LPSI", "SACR", "RTHI1", "RTHI2", "RTHI3", "RTHI4"};
  t.markers = 9;
  t.frames = kFrames;
  t.rateHz = 100;
  t.xyz.assign(static_cast<std::size_t>(kFrames) * t.markers * 3, 0.0);
  c.reference = {0, 1, 2, 3, 4};
  c.moving = {5, 6, 7, 8};
  const Artefact sta(r, r.u(5, 7));
  const double f1 = r.u(1.5, 3.0), f2 = r.u(1.0, 2.0), ph = r.u(0, 2 * kPi);
  // Locked: off = M w, w the three angles each scaled to RMS 1, M Gaussian with |M|_F = 5-7 mm.
  // (Its own stream, so that the drift family's trials stay as they were.)
  Rand lr(seed ^ 0x6c6f636b6564ULL);
  Matrix3d lock;
  for (int i = 0; i < 9; ++i) lock(i % 3, i / 3) = lr.n();
  lock *= lr.u(5, 7) / lock.norm();
  for (int f = 0; f < kFrames; ++f) {
    const double s = static_cast<double>(f) / kFrames;
    const Matrix3d Rp = rot(Vector3d(0.05 * std::sin(2 * kPi * s), 0.1 * std::sin(2 * kPi * 0.7 * s), 0.05));
    const Vector3d tp(900 + 20 * std::sin(2 * kPi * s), 50 * s, 950);
    const Matrix3d Rt = rot(Vector3d(0, 0, rad(ampDeg) * std::sin(2 * kPi * f1 * s))) *
                        rot(Vector3d(rad(ampDeg / 2) * std::sin(2 * kPi * f2 * s + ph), 0, 0)) *
                        rot(Vector3d(0, rad(ampDeg / 3) * std::sin(2 * kPi * 0.8 * s), 0));
    for (int m = 0; m < 5; ++m) {
      Vector3d x = pelvis[static_cast<std::size_t>(m)];
      if (wrongLandmark && m == 0) x += Vector3d(0, -60, 40);  // RASI misplaced: the pelvis read wrong
      put(t, f, m, Rp * x + tp + 0.3 * Vector3d(r.n(), r.n(), r.n()));
    }
    const Vector3d w = std::sqrt(2.0) * Vector3d(std::sin(2 * kPi * f1 * s), std::sin(2 * kPi * f2 * s + ph), std::sin(2 * kPi * 0.8 * s));
    const Vector3d off = family == Family::Locked ? Vector3d(lock * w) : sta.at(f);
    for (int m = 0; m < 4; ++m)
      put(t, f, 5 + m, Rp * (c.centre + Rt * thigh[static_cast<std::size_t>(m)]) + tp + off + 0.5 * Vector3d(r.n(), r.n(), r.n()));
  }
  return c;
}

// A right knee: thigh cluster (RTHI1..4, the reference, with artefact 5-7 mm), palpated
// epicondyles RLFE/RMFE (bone-fixed, each off by N(0, 5.8^2) per coordinate, the line turned by a
// transepicondylar-to-flexion-axis angle of SD 3 deg), shank cluster (RTIB1..4) flexing about the
// true axis through [0, rom] (uniform-ish sweep), small secondary rotations.
Case simulatedKnee(std::uint64_t seed, double romDeg, bool wrongLandmark = false, Family family = Family::Drift) {
  Rand r(seed);
  Case c;
  c.centre = Vector3d(0, 0, 0);
  c.axis = Vector3d::UnitZ();  // lateral (right knee)
  const double w = r.u(85, 105);
  const Vector3d tea = (c.axis + rad(kTransepicondylarAngleSdDeg) * Vector3d(r.n(), r.n(), 0)).normalized();
  Vector3d lfe = c.centre + 0.5 * w * tea + kEpicondyleSdMm * Vector3d(r.n(), r.n(), r.n());
  const Vector3d mfe = c.centre - 0.5 * w * tea + kEpicondyleSdMm * Vector3d(r.n(), r.n(), r.n());
  if (wrongLandmark) lfe += Vector3d(45, 30, 0);
  const std::vector<Vector3d> thigh = {{40, 150, 35}, {-30, 200, 55}, {35, 260, 40}, {0, 300, -20}};
  const std::vector<Vector3d> shank = {{35, -120, 30}, {-20, -170, 45}, {40, -230, 35}, {5, -280, -25}};
  c.refBoneShape = thigh;
  Trial& t = c.trial;
  t.labels = {"RTHI1", "RTHI2", "RTHI3", "RTHI4", "RLFE", "RMFE", "RTIB1", "RTIB2", "RTIB3", "RTIB4"};
  t.markers = 10;
  t.frames = kFrames;
  t.rateHz = 100;
  t.xyz.assign(static_cast<std::size_t>(kFrames) * t.markers * 3, 0.0);
  c.reference = {0, 1, 2, 3};
  c.moving = {6, 7, 8, 9};
  const Artefact sta(r, r.u(5, 7));
  const double f1 = r.u(1.5, 3.0);
  // Locked: off = amp v (flexion - its mean) / its SD, v a random unit vector, amp 5-7 mm.
  Rand lr(seed ^ 0x6c6f636b6564ULL);  // its own stream (the drift family's trials stay as they were)
  Vector3d lockDir;
  for (int c = 0; c < 3; ++c) lockDir[c] = lr.n();
  lockDir = lockDir.normalized() * lr.u(5, 7);
  for (int f = 0; f < kFrames; ++f) {
    const double s = static_cast<double>(f) / kFrames;
    const Matrix3d Rb = rot(Vector3d(0.1 * std::sin(2 * kPi * s), 0.2 * std::sin(2 * kPi * 0.6 * s), 0.05 * s));
    const Vector3d tb(500 + 100 * s, 30 * std::sin(2 * kPi * s), 500);
    const double flex = rad(romDeg) * 0.5 * (1 - std::cos(2 * kPi * f1 * s));
    const Matrix3d Q = rot(c.axis * flex) * rot(Vector3d(rad(1.0) * std::sin(2 * kPi * 1.3 * s), 0, 0));
    const double flexScore = (0.5 * (1 - std::cos(2 * kPi * f1 * s)) - 0.5) / std::sqrt(0.125);
    const Vector3d off = family == Family::Locked ? Vector3d(lockDir * flexScore) : sta.at(f);
    for (int m = 0; m < 4; ++m)
      put(t, f, m, Rb * thigh[static_cast<std::size_t>(m)] + tb + off + 0.5 * Vector3d(r.n(), r.n(), r.n()));
    put(t, f, 4, Rb * lfe + tb + off);  // skin-mounted: the same artefact as the cluster
    put(t, f, 5, Rb * mfe + tb + off);
    for (int m = 0; m < 4; ++m)
      put(t, f, 6 + m, Rb * (c.centre + Q * shank[static_cast<std::size_t>(m)]) + tb + 0.5 * Vector3d(r.n(), r.n(), r.n()));
  }
  return c;
}

// Bone frame -> the analysis' reference local frame (its reference shape): Eigen's umeyama.
void boneToLocal(const Case& c, const Analysis& a, Matrix3d& R, Vector3d& t) {
  Eigen::Matrix3Xd src(3, static_cast<Eigen::Index>(c.refBoneShape.size()));
  for (std::size_t k = 0; k < c.refBoneShape.size(); ++k) src.col(static_cast<Eigen::Index>(k)) = c.refBoneShape[k];
  const Eigen::Matrix4d T = Eigen::umeyama(src, a.reference.shapeLocal, false);
  R = T.topLeftCorner<3, 3>();
  t = T.topRightCorner<3, 1>();
}

// Eq. 3 (planes +-10 mm about the true centre, normal to the true axis), own implementation.
double eq3(const Vector3d& p, const Vector3d& dIn, const Vector3d& c, const Vector3d& a) {
  const Vector3d d = dIn.normalized();
  double s2 = 0;
  for (double h : {-10.0, 10.0}) {
    const Vector3d plane = c + h * a;
    const double den = d.dot(a);
    if (std::abs(den) < 1e-9) return 1e9;
    const Vector3d x = p + ((plane - p).dot(a) / den) * d;
    const Vector3d off = x - plane;
    s2 += (off - off.dot(a) * a).squaredNorm();
  }
  return std::sqrt(s2 / 2);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

struct Band {
  double median[3] = {0, 0, 0};  // functional, anatomical, fused
  double coverage = 0;
  int trials = 0, warnings = 0;
};

Band runBand(bool hip, double rom, int trials, std::uint64_t seed0, Family family) {
  std::vector<double> err[3];
  int covered = 0, n = 0, warned = 0;
  for (int k = 0; k < trials; ++k) {
    const Case c = hip ? simulatedHip(seed0 + k, rom, false, family) : simulatedKnee(seed0 + k, rom, false, family);
    AnalysisRequest q;
    q.reference = c.reference;
    q.moving = c.moving;
    q.methods = {Method::Fused};
    q.estimate.accuracy = 40;
    const Analysis a = analyse(c.trial, q);
    if (a.status != Status::Ok || a.outputs.empty()) continue;
    const Result& r = a.outputs[0].result;
    EXPECT_TRUE(r.ok()) << r.message;
    if (!r.ok()) continue;
    EXPECT_TRUE(r.fusion.applied);
    Matrix3d R;
    Vector3d t;
    boneToLocal(c, a, R, t);
    const Vector3d trueC = R * c.centre + t, trueA = R * c.axis;
    double e[3];
    if (hip) {
      e[0] = (r.fusion.functionalCentre - trueC).norm();
      e[1] = (r.fusion.anatomicalCentre - trueC).norm();
      e[2] = (r.centreRef - trueC).norm();
      covered += e[2] <= r.accuracy.centreMm.p95;
    } else {
      e[0] = eq3(r.fusion.functionalAxis.point, r.fusion.functionalAxis.direction, trueC, trueA);
      e[1] = eq3(r.fusion.anatomicalAxis.point, r.fusion.anatomicalAxis.direction, trueC, trueA);
      e[2] = eq3(r.axisRef.point, r.axisRef.direction, trueC, trueA);
      covered += e[2] <= r.accuracy.eq3Mm.p95;
    }
    warned += !r.fusion.agree;
    for (int j = 0; j < 3; ++j) err[j].push_back(e[j]);
    ++n;
  }
  Band b;
  for (int j = 0; j < 3; ++j) b.median[j] = median(err[j]);
  b.coverage = n ? static_cast<double>(covered) / n : 0;
  b.trials = n;
  b.warnings = warned;
  return b;
}

int trialsPerBand() {
  const char* s = std::getenv("JOINTFIT_FUSION_TRIALS");
  return s ? std::max(5, std::atoi(s)) : 20;
}

// The angle-locked family runs at least 40 trials a band: there the fused answer can at best
// follow the anatomy (the functional one is biased far beyond its stated spread), and a median of
// 20 trials varies by about 0.5 mm, a tenth of the epicondyle line's error.
void checkBands(bool hip, const std::vector<double>& roms, Family family = Family::Drift) {
  const bool table = std::getenv("JOINTFIT_FUSION_TABLE") != nullptr;
  if (table) std::printf("| %s | %s | anatomical median (mm) | fused median (mm) | fused p95 coverage | disagreement warnings |\n|---|---|---|---|---|---|\n",
                         hip ? "hip amplitude" : "knee RoM", hip ? "SCoRE median (mm)" : "SARA median (mm, Eq. 3)");
  for (double rom : roms) {
    const int trials = family == Family::Locked ? std::max(40, trialsPerBand()) : trialsPerBand();
    const Band b = runBand(hip, rom, trials, hip ? 1000 : 2000, family);
    if (table)
      std::printf("| %s%g deg | %.1f | %.1f | %.1f | %.0f %% (%d trials) | %d |\n", hip ? "+-" : "", rom, b.median[0], b.median[1],
                  b.median[2], 100 * b.coverage, b.trials, b.warnings);
    ASSERT_GT(b.trials, 0);
    EXPECT_LE(b.median[2], 1.2 * std::min(b.median[0], b.median[1])) << "RoM " << rom;
    EXPECT_GE(b.coverage, 0.8) << "RoM " << rom;
  }
}

}  // namespace

TEST(Fusion, CentresByInverseCovariance) {
  const Matrix3d Cf = Vector3d(100, 100, 100).asDiagonal(), Ca = Vector3d(100, 25, 400).asDiagonal();
  const CentreFusion f = fuseCentres(Vector3d(10, 10, 10), Cf, Vector3d(0, 0, 0), Ca);
  EXPECT_NEAR(f.centre.x(), 5.0, 1e-9);
  EXPECT_NEAR(f.centre.y(), 2.0, 1e-9);
  EXPECT_NEAR(f.centre.z(), 8.0, 1e-9);
  EXPECT_NEAR(f.functionalWeight + f.anatomicalWeight, 1.0, 1e-12);
  EXPECT_TRUE(f.agree);
  const CentreFusion g = fuseCentres(Vector3d(60, 0, 0), Cf, Vector3d::Zero(), Ca);
  EXPECT_FALSE(g.agree);  // 60^2 / 200 = 18 > 11.34
}

TEST(Fusion, WidensTheFunctionalPartWhenTheTwoDisagree) {
  // A functional centre (SD 10 mm) 30 mm from a prior of SD 5 mm: chi-square 900/125 = 7.2,
  // beyond the 90 % level (6.25), so the functional covariance is widened until 900/(100 s + 25)
  // = 3: s = 2.75, and the centre moves from 6 mm (plain inverse covariances) to
  // 30 (1/275) / (1/275 + 1/25) = 2.5 mm.
  const Matrix3d wide = 100 * Matrix3d::Identity(), narrow = 25 * Matrix3d::Identity();
  const CentreFusion w = fuseCentres(Vector3d(30, 0, 0), wide, Vector3d::Zero(), narrow);
  EXPECT_NEAR(w.functionalScale, 2.75, 1e-9);
  EXPECT_NEAR(w.centre.x(), 2.5, 1e-9);
  EXPECT_NEAR(w.chiSquare, 7.2, 1e-9);  // the agreement test on the covariances as given
  EXPECT_TRUE(w.agree);
  // The functional part the more certain one: the same rule, 900/(25 s + 100) = 3, s = 8, so the
  // centre is 30 (1/200) / (1/200 + 1/100) = 10 mm (24 mm unwidened).
  const CentreFusion s = fuseCentres(Vector3d(30, 0, 0), narrow, Vector3d::Zero(), wide);
  EXPECT_NEAR(s.functionalScale, 8.0, 1e-9);
  EXPECT_NEAR(s.centre.x(), 10.0, 1e-9);
  // A difference the covariances expect: not widened.
  EXPECT_EQ(fuseCentres(Vector3d(10, 0, 0), wide, Vector3d::Zero(), narrow).functionalScale, 1.0);
  // An axis: a functional line 12 mm from the prior's (in u), the same rule in 4 parameters.
  const AxisFrame f = AxisFrame::at(Vector3d::Zero(), Vector3d::UnitZ());
  const Eigen::Matrix4d Cf = Eigen::Vector4d(4e-3, 4e-3, 25, 25).asDiagonal(), Ca = Eigen::Vector4d(1e-3, 1e-3, 4, 4).asDiagonal();
  const AxisFusion a = fuseAxes(f, Cf, Eigen::Vector4d(0, 0, 12, 0), Ca);
  // chi-square 144/29 = 4.97 < 7.78: not widened; 24 mm: 576/29 = 19.9: widened to 576/(25 s + 4) = 4.
  EXPECT_EQ(a.functionalScale, 1.0);
  const AxisFusion b = fuseAxes(f, Cf, Eigen::Vector4d(0, 0, 24, 0), Ca);
  EXPECT_NEAR(b.functionalScale, (576.0 / 4.0 - 4.0) / 25.0, 1e-6);
  EXPECT_FALSE(b.agree);
}

TEST(Fusion, AxesOnTheSphere) {
  // Two lines 4 deg apart with equal covariances: the fused direction halfway on the sphere.
  const AxisFrame f = AxisFrame::at(Vector3d(1, 2, 3), Vector3d(0, 0, 1));
  const Line other{Vector3d(1, 2, 3) + 2.0 * f.e1, (f.a + std::tan(rad(4)) * f.e2).normalized()};
  const Eigen::Vector4d p = lineParameters(f, other);
  EXPECT_NEAR(p[1], rad(4), 1e-12);
  EXPECT_NEAR(p[2], 2.0, 1e-12);
  const Eigen::Matrix4d C = Eigen::Vector4d(1e-3, 1e-3, 4, 4).asDiagonal();
  const AxisFusion fu = fuseAxes(f, C, p, C);
  EXPECT_NEAR(std::acos(fu.line.direction.dot(f.a)) * 180 / kPi, 2.0, 1e-9);
  EXPECT_NEAR((fu.line.point - f.origin).dot(f.e1), 1.0, 1e-9);
  // A flipped prior direction is the same line.
  const AxisFusion flipped = fuseAxes(f, C, lineParameters(f, Line{other.point, -other.direction}), C);
  EXPECT_NEAR((flipped.line.direction - fu.line.direction).norm(), 0.0, 1e-12);
}

TEST(Fusion, HipAcrossAmplitudes) { checkBands(true, {6, 12, 32}); }
TEST(Fusion, KneeAcrossRangesOfMotion) { checkBands(false, {8, 15, 45}); }
TEST(Fusion, HipAcrossAmplitudesAngleLockedArtefact) { checkBands(true, {6, 12, 32}, Family::Locked); }
TEST(Fusion, KneeAcrossRangesOfMotionAngleLockedArtefact) { checkBands(false, {8, 15, 45}, Family::Locked); }

TEST(Fusion, WrongLandmarkTriggersTheDisagreementWarning) {
  for (int hip = 0; hip < 2; ++hip) {
    int warned = 0;
    for (int k = 0; k < 3; ++k) {
      const Case c = hip ? simulatedHip(77 + k, 32, true) : simulatedKnee(77 + k, 45, true);
      AnalysisRequest q;
      q.reference = c.reference;
      q.moving = c.moving;
      q.methods = {Method::Fused};
      q.estimate.accuracy = 40;
      const Analysis a = analyse(c.trial, q);
      ASSERT_EQ(a.status, Status::Ok);
      const Result& r = a.outputs[0].result;
      ASSERT_TRUE(r.ok()) << r.message;
      const bool w = std::any_of(r.warnings.begin(), r.warnings.end(), [](const std::string& s) {
        return s.find("disagree by") != std::string::npos && s.find("check the segments and landmarks") != std::string::npos;
      });
      warned += w && !r.fusion.agree;
    }
    EXPECT_GE(warned, 2) << (hip ? "hip" : "knee");
  }
}

TEST(Fusion, PriorOffAndNoLandmarks) {
  Case c = simulatedKnee(5, 45);
  AnalysisRequest q;
  q.reference = c.reference;
  q.moving = c.moving;
  q.methods = {Method::Sara, Method::Fused};
  q.estimate.accuracy = 20;
  q.prior.use = false;
  Analysis a = analyse(c.trial, q);
  ASSERT_EQ(a.outputs.size(), 2u);
  EXPECT_TRUE(a.outputs[0].result.ok());
  EXPECT_FALSE(a.outputs[1].result.ok());
  c.trial.labels[4] = "RX1";
  c.trial.labels[5] = "RX2";
  q.prior.use = true;
  a = analyse(c.trial, q);
  EXPECT_FALSE(a.outputs[1].result.ok());
  EXPECT_NE(a.outputs[1].result.message.find("epicondyle"), std::string::npos) << a.outputs[1].result.message;
}

TEST(Fusion, StaticTrialLandmarksCarriedThroughTheReferenceCluster) {
  const Case c = simulatedKnee(9, 45);
  // A static trial: the first 20 frames, with the epicondyles; the functional trial without them.
  Trial st = c.trial;
  st.frames = 20;
  st.xyz.resize(static_cast<std::size_t>(20) * st.markers * 3);
  Trial fn = c.trial;
  fn.labels[4] = "X1";
  fn.labels[5] = "X2";
  AnalysisRequest q;
  q.reference = c.reference;
  q.moving = c.moving;
  q.methods = {Method::Fused};
  q.estimate.accuracy = 20;
  q.prior.staticTrial = &st;
  const Analysis a = analyse(fn, q);
  const Result& r = a.outputs[0].result;
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.fusion.priorSource, "static");
  // The same landmarks from the trial itself give nearly the same prior line.
  AnalysisRequest q2 = q;
  q2.prior.staticTrial = nullptr;
  const Analysis b = analyse(c.trial, q2);
  ASSERT_TRUE(b.outputs[0].result.ok());
  EXPECT_LT((b.outputs[0].result.fusion.anatomicalAxis.point - r.fusion.anatomicalAxis.point).norm(), 8.0);
}
