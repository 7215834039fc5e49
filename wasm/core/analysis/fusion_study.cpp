#include "analysis/fusion_study.h"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "analysis/accuracy.h"
#include "analysis/fusion.h"
#include "simulation/reproduction.h"
#include "util/rng.h"
#include "util/so3.h"
#include "util/statistics.h"

namespace jointfit {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRateHz = 100.0;
constexpr double kMarkerNoiseMm = 0.5;      ///< independent, every marker, per coordinate
constexpr double kArtefactPhi = 0.98;       ///< the skin's AR(1) coefficient per frame (~0.5 s memory)
constexpr double kPlaneOffsetMm = 10.0;     ///< Eq. 3's planes, as the paper's
constexpr std::uint64_t kSubjectStream = 0x7375626aULL;  ///< "subj"
constexpr std::uint64_t kNoiseStream = 0x6e6f6973ULL;    ///< "nois"

double rad(double deg) { return deg * kPi / 180.0; }
/// exp([v]x) (util/so3.h), the identity only for v = 0.
Eigen::Matrix3d rotation(const Eigen::Vector3d& v) { return expRotationAngleAxis(v, 0.0); }
// The draws are sequenced statements: the order of a call's arguments is unspecified in C++ (GCC
// and clang differ), and a seed must give the same subject natively and in WebAssembly.
Eigen::Vector3d gaussian3(Rng& r, double sd) {
  Eigen::Vector3d v;
  for (int c = 0; c < 3; ++c) v[c] = sd * r.normal();
  return v;
}
Eigen::Vector3d uniform3(Rng& r, double half) {
  Eigen::Vector3d v;
  for (int c = 0; c < 3; ++c) v[c] = r.uniform(-half, half);
  return v;
}
Eigen::Matrix3Xd columns(const std::vector<Eigen::Vector3d>& v) {
  Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(v.size()));
  for (std::size_t k = 0; k < v.size(); ++k) m.col(static_cast<Eigen::Index>(k)) = v[k];
  return m;
}

// The reference segment's slow wander in the lab (the joint is analysed in its frame, so this
// only keeps the lab coordinates realistic).
void wander(VirtualJoint& j, int frames, double phase) {
  for (int f = 0; f < frames; ++f) {
    const double s = static_cast<double>(f) / frames;
    j.R.push_back(rotation(Eigen::Vector3d(0.05 * std::sin(2 * kPi * s), 0.1 * std::sin(2 * kPi * 0.7 * s + phase), 0.05 * s)));
    j.t.push_back(Eigen::Vector3d(700 + 60 * s, 20 * std::sin(2 * kPi * s), 900));
  }
}

// The virtual hinge with epicondyles: reference (thigh) markers 0-3, epicondyles 4-5, moving
// (shank) markers 6-9 (see the header).
FusionStudyTrial knee(const FusionStudyOptions& o, Rng& subject, VirtualJoint& j) {
  FusionStudyTrial t;
  std::vector<Eigen::Vector3d> thigh, shank;
  for (int m = 0; m < 4; ++m) thigh.push_back(Eigen::Vector3d(0, kReferenceDistanceMm, 0) + uniform3(subject, kClusterHalfSpreadMm));
  for (int m = 0; m < 4; ++m) shank.push_back(Eigen::Vector3d(0, -kMovingDistanceMm, 0) + uniform3(subject, kClusterHalfSpreadMm));
  const double width = subject.uniform(85, 105);
  const double tilt = rad(kTransepicondylarAngleSdDeg);
  const double tiltX = tilt * subject.normal(), tiltY = tilt * subject.normal();
  const Eigen::Vector3d tea = Eigen::Vector3d(tiltX, tiltY, 1).normalized();
  const Eigen::Vector3d lateral = 0.5 * width * tea + gaussian3(subject, kEpicondyleSdMm);
  const Eigen::Vector3d medial = -0.5 * width * tea + gaussian3(subject, kEpicondyleSdMm);
  const double phase = subject.uniform(0, 2 * kPi);
  std::vector<Eigen::Vector3d> reference = thigh;
  reference.push_back(lateral);
  reference.push_back(medial);
  j.shapeRef = columns(reference);
  j.shapeMov = columns(shank);
  wander(j, o.frames, phase);
  for (int f = 0; f < o.frames; ++f) {
    // Flexion through [0, RoM], two cycles (the knee's flexion starts from extension).
    const double angle = rad(o.romDeg) * 0.5 * (1 - std::cos(2 * kPi * 2.0 * f / o.frames));
    j.Q.push_back(rotation(Eigen::Vector3d(0, 0, angle)));
    j.q.push_back(Eigen::Vector3d::Zero());
  }
  t.reference = {0, 1, 2, 3};
  t.moving = {6, 7, 8, 9};
  t.referenceDesign = columns(thigh);
  t.axis = Line{Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ()};
  t.trial.labels = {"RTHI1", "RTHI2", "RTHI3", "RTHI4", "RLFE", "RMFE", "RTIB1", "RTIB2", "RTIB3", "RTIB4"};
  return t;
}

// The virtual hip: pelvis markers 0-3 (RASI, LASI, RPSI, LPSI) in the ISB frame, thigh 4-7.
FusionStudyTrial hip(const FusionStudyOptions& o, Rng& subject, VirtualJoint& j) {
  FusionStudyTrial t;
  const double pw = subject.uniform(220, 270), pd = subject.uniform(140, 175);
  // Harrington et al. 2007 (analysis/prior.h), right side, plus the individual deviation.
  const Eigen::Vector3d regression(-0.24 * pd - 9.9, -0.30 * pw - 10.9, 0.33 * pw + 7.3);
  Eigen::Vector3d deviation;
  for (int c = 0; c < 3; ++c) deviation[c] = kHarringtonSdMm[c] * subject.normal();
  t.centre = regression + deviation;
  const std::vector<Eigen::Vector3d> pelvis = {{0, 0, pw / 2}, {0, 0, -pw / 2}, {-pd, 0, 45}, {-pd, 0, -45}};
  const Eigen::Vector3d base[4] = {{35, -160, 30}, {-25, -210, 50}, {30, -280, 45}, {-5, -330, 25}};
  std::vector<Eigen::Vector3d> thigh;
  for (const Eigen::Vector3d& b : base) thigh.push_back(b + uniform3(subject, 10));
  const double f1 = subject.uniform(1.5, 3.0), f2 = subject.uniform(1.0, 2.0), phase = subject.uniform(0, 2 * kPi);
  j.shapeRef = columns(pelvis);
  j.shapeMov = columns(thigh);  // the thigh's local frame has its origin at the centre
  wander(j, o.frames, phase);
  const double a = rad(o.romDeg);
  for (int f = 0; f < o.frames; ++f) {
    const double s = static_cast<double>(f) / o.frames;
    j.Q.push_back(rotation(Eigen::Vector3d(0, 0, 0.5 * a * std::sin(2 * kPi * f1 * s))) *
                  rotation(Eigen::Vector3d(0.25 * a * std::sin(2 * kPi * f2 * s + phase), 0, 0)) *
                  rotation(Eigen::Vector3d(0, a / 6 * std::sin(2 * kPi * 0.8 * s), 0)));
    j.q.push_back(t.centre);
  }
  t.reference = {0, 1, 2, 3};
  t.moving = {4, 5, 6, 7};
  t.referenceDesign = columns(pelvis);
  t.trial.labels = {"RASI", "LASI", "RPSI", "LPSI", "RTHI1", "RTHI2", "RTHI3", "RTHI4"};
  return t;
}

FusionStudyQuartiles quartiles(const std::vector<double>& v) {
  return {interpolatedQuantile(v, 0.25), interpolatedQuantile(v, 0.5), interpolatedQuantile(v, 0.75)};
}

}  // namespace

FusionStudyTrial fusionStudyTrial(const FusionStudyOptions& o, int k) {
  Rng subject(mixSeed(o.seed, static_cast<std::uint64_t>(k), kSubjectStream));
  VirtualJoint j;
  FusionStudyTrial t = o.joint == JointName::Hip ? hip(o, subject, j) : knee(o, subject, j);
  const int thigh = o.joint == JointName::Hip ? 1 : 0;
  MarkerNoise noise;
  noise.independentSdMm[0] = noise.independentSdMm[1] = kMarkerNoiseMm;
  noise.collectiveSdMm[thigh] = o.artefactMm / std::sqrt(3.0);
  noise.collectivePhi[thigh] = kArtefactPhi;
  std::vector<std::string> labels = std::move(t.trial.labels);
  t.trial = virtualTrial(j, noise, mixSeed(o.seed, static_cast<std::uint64_t>(k), kNoiseStream));
  t.trial.labels = std::move(labels);
  t.trial.rateHz = kRateHz;
  return t;
}

FusionStudyScore scoreFusionStudyTrial(const FusionStudyTrial& t, const FusionStudyOptions& o) {
  FusionStudyScore s;
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  s.functionalMm = s.anatomicalMm = s.fusedMm = s.fusedP95Mm = nan;
  AnalysisRequest q;
  q.reference = t.reference;
  q.moving = t.moving;
  q.methods = {Method::Fused};
  q.estimate.accuracy = o.accuracyTrials;
  q.anatomy.joint = o.joint;
  q.anatomy.side = Side::Right;
  const Analysis a = analyse(t.trial, q);
  if (a.status != Status::Ok || a.outputs.empty()) {
    s.message = a.message.empty() ? "the analysis failed" : a.message;
    return s;
  }
  const Result& r = a.outputs.front().result;
  if (!r.ok() || !r.fusion.applied) {
    s.message = r.message.empty() ? "the fused answer failed" : r.message;
    return s;
  }
  const FusionReport& u = r.fusion;
  s.anatomicalWeight = u.anatomicalWeight;
  s.agree = u.agree;
  if (r.isAxis) {
    // Eq. 3 in the design frame, as the paper's grid scores (simulation/reproduction.h).
    const DesignScore d = scoreInDesign(a.reference.shapeLocal, t.referenceDesign,
                                        {u.functionalAxis, u.anatomicalAxis, r.axisRef}, kPlaneOffsetMm);
    s.functionalMm = d.distancesMm[0];
    s.anatomicalMm = d.distancesMm[1];
    s.fusedMm = d.distancesMm[2];
    s.fusedP95Mm = r.accuracy.eq3Mm.p95;
  } else {
    const DesignScore d = scoreInDesign(a.reference.shapeLocal, t.referenceDesign, {}, kPlaneOffsetMm);
    auto error = [&](const Eigen::Vector3d& local) { return (d.R * local + d.t - t.centre).norm(); };
    s.functionalMm = error(u.functionalCentre);
    s.anatomicalMm = error(u.anatomicalCentre);
    s.fusedMm = error(r.centreRef);
    s.fusedP95Mm = r.accuracy.centreMm.p95;
  }
  return s;
}

FusionStudySummary fusionStudy(const FusionStudyOptions& o, const std::function<void(int, int)>& onTrial) {
  FusionStudySummary out;
  out.romDeg = o.romDeg;
  out.trials = o.trials;
  std::vector<double> e[3], weights;
  int covered = 0;
  for (int k = 0; k < o.trials; ++k) {
    if (onTrial) onTrial(k, o.trials);
    const FusionStudyScore s = scoreFusionStudyTrial(fusionStudyTrial(o, k), o);
    out.scores.push_back(s);
    if (!s.message.empty() || !std::isfinite(s.fusedMm)) {
      ++out.failures;
      continue;
    }
    e[0].push_back(s.functionalMm);
    e[1].push_back(s.anatomicalMm);
    e[2].push_back(s.fusedMm);
    weights.push_back(s.anatomicalWeight);
    if (s.fusedMm <= s.fusedP95Mm) ++covered;
    if (!s.agree) ++out.disagreements;
  }
  out.functionalMm = quartiles(e[0]);
  out.anatomicalMm = quartiles(e[1]);
  out.fusedMm = quartiles(e[2]);
  out.anatomicalWeight = interpolatedQuantile(weights, 0.5);
  const int scored = o.trials - out.failures;
  out.coverage = scored > 0 ? static_cast<double>(covered) / scored : 0.0;
  return out;
}

const std::vector<double>& fusionStudyRoms(JointName joint) {
  static const std::vector<double> knee = {5, 10, 15, 20, 30, 45, 60, 90};
  static const std::vector<double> hipRoms = {5, 10, 15, 20, 30, 40, 60};
  return joint == JointName::Hip ? hipRoms : knee;
}

}  // namespace jointfit
