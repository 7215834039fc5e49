// analysis/anatomy.h: labels, side and joint, the subject-right sign convention of an axis (a
// mirrored left/right pair gives mirrored axes; real left and right knees both point to the
// subject's right), the landmark centre on the axis (synthetic trial with known epicondyles),
// and the suggestion on a simulated hip with thigh soft-tissue artefact.
#include "analysis/anatomy.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "analysis/analysis.h"
#include "analysis/segments.h"
#include "eigen_near.h"
#include "readers/recording.h"
#include "test_data.h"
#include "util/rng.h"

using namespace jointfit;
using Eigen::Vector3d;

namespace {

constexpr double kPi = 3.14159265358979323846;
double rad(double d) { return d * kPi / 180.0; }


Analysis analyseSara(const Trial& t, const std::vector<int>& ref, const std::vector<int>& mov,
                     const AnatomyRequest& anatomy = {}) {
  AnalysisRequest q;
  q.reference = ref;
  q.moving = mov;
  q.methods = {Method::Sara};
  q.anatomy = anatomy;
  return analyse(t, q);
}

// Mean over frames of (right marker - left marker) in the lab: the subject's right.
Vector3d labRight(const Trial& t, const std::string& right, const std::string& left) {
  const int r = t.find(right), l = t.find(left);
  Vector3d s = Vector3d::Zero();
  for (int f = 0; f < t.frames; ++f)
    if (r >= 0 && l >= 0 && t.visible(f, r) && t.visible(f, l)) s += t.at(f, r) - t.at(f, l);
  return s.normalized();
}

// Mirror through the plane {x : n.(x - o) = 0} and swap the side prefixes of the labels.
Trial mirrored(const Trial& t, const Vector3d& n, const Vector3d& o) {
  Trial m = t;
  for (int f = 0; f < t.frames; ++f)
    for (int k = 0; k < t.markers; ++k) {
      if (!t.visible(f, k)) continue;
      const Vector3d x = t.at(f, k);
      const Vector3d y = x - 2.0 * n.dot(x - o) * n;
      for (int c = 0; c < 3; ++c) m.xyz[(static_cast<std::size_t>(f) * t.markers + k) * 3 + c] = y[c];
    }
  for (std::string& l : m.labels) {
    const LabelReading r = readLabel(l);
    if (r.side == Side::Right && !l.empty() && l[0] == 'R') l[0] = 'L';
    else if (r.side == Side::Left && !l.empty() && l[0] == 'L') l[0] = 'R';
  }
  return m;
}

std::vector<int> indicesOf(const Trial& t, const std::vector<std::string>& labels) {
  std::vector<int> out;
  for (const auto& l : labels) out.push_back(t.find(l));
  return out;
}

}  // namespace

TEST(Anatomy, LabelsNameSideAndBodyPart) {
  auto check = [](const std::string& label, Side side, BodyPart part, const std::string& stem) {
    const LabelReading r = readLabel(label);
    EXPECT_EQ(r.side, side) << label;
    EXPECT_EQ(r.part, part) << label;
    EXPECT_EQ(r.stem, stem) << label;
  };
  check("RTHI1", Side::Right, BodyPart::Thigh, "THI1");
  check("LASI", Side::Left, BodyPart::Pelvis, "ASI");
  check("Daphnee:RASIS", Side::Right, BodyPart::Pelvis, "ASIS");
  check("RLEG1", Side::Right, BodyPart::Shank, "LEG1");
  check("LEG1", Side::Unknown, BodyPart::Shank, "LEG1");
  check("RKneeOut", Side::Right, BodyPart::Thigh, "KNEEOUT");
  check("L_TIB", Side::Left, BodyPart::Shank, "TIB");
  check("RightThigh", Side::Right, BodyPart::Thigh, "THIGH");
  check("RSHO", Side::Right, BodyPart::Trunk, "SHO");  // the acromion, tracked with the thorax
  check("C7", Side::Unknown, BodyPart::Trunk, "C7");
  check("S3", Side::Unknown, BodyPart::Pelvis, "S3");
  check("LTH1", Side::Left, BodyPart::Thigh, "TH1");      // two-letter codes with a number
  check("PV1", Side::Unknown, BodyPart::Pelvis, "PV1");
  check("RSK2", Side::Right, BodyPart::Shank, "SK2");
  check("RTA1", Side::Right, BodyPart::Trunk, "TA1");
  check("RAR3", Side::Right, BodyPart::UpperArm, "AR3");
  check("LFA1", Side::Left, BodyPart::Forearm, "FA1");
  check("RSHA_2", Side::Right, BodyPart::Shank, "SHA_2");
  check("RUPA", Side::Right, BodyPart::UpperArm, "UPA");
  check("LWRB", Side::Left, BodyPart::Forearm, "WRB");
  check("RFIN", Side::Right, BodyPart::Hand, "FIN");
  check("TH", Side::Unknown, BodyPart::Other, "TH");      // a code needs its number
  check("RTOE", Side::Right, BodyPart::Foot, "TOE");
  check("LFHD", Side::Left, BodyPart::Head, "FHD");  // front head, not a fibula
  check("Daphnee:EPICm", Side::Unknown, BodyPart::Other, "EPICM");  // the elbow, not the knee

  EXPECT_EQ(sideFromFileName("Test_func_rknee.c3d"), Side::Right);
  EXPECT_EQ(sideFromFileName("/data/Test_func_lhip.c3d"), Side::Left);
  EXPECT_EQ(sideFromFileName("right_knee.c3d"), Side::Right);
  EXPECT_EQ(sideFromFileName("LeftBigCircle1.csv"), Side::Left);
  EXPECT_EQ(sideFromFileName("markers.csv"), Side::Unknown);
  EXPECT_EQ(sideFromFileName("parkhip.c3d"), Side::Unknown);  // "khip": the k is no side
  EXPECT_EQ(jointFromFileName("Test_func_rknee.c3d"), JointName::Knee);
  EXPECT_EQ(jointFromFileName("right_hip.c3d"), JointName::Hip);
  EXPECT_EQ(jointFromFileName("RightBigCircle1.csv"), JointName::Unknown);
  EXPECT_EQ(jointFromFileName("left_elbow_flexion.c3d"), JointName::Elbow);
  EXPECT_EQ(jointFromFileName("knee_and_hip.c3d"), JointName::Unknown);

  // Only adjacent parts form a joint, in either order, with the proximal one named.
  bool proximal = false;
  EXPECT_EQ(adjacentJoint(BodyPart::Pelvis, BodyPart::Thigh, proximal), JointName::Hip);
  EXPECT_TRUE(proximal);
  EXPECT_EQ(adjacentJoint(BodyPart::Shank, BodyPart::Thigh, proximal), JointName::Knee);
  EXPECT_FALSE(proximal);
  EXPECT_EQ(adjacentJoint(BodyPart::Shank, BodyPart::Foot, proximal), JointName::Ankle);
  EXPECT_EQ(adjacentJoint(BodyPart::Forearm, BodyPart::UpperArm, proximal), JointName::Elbow);
  EXPECT_EQ(adjacentJoint(BodyPart::Trunk, BodyPart::UpperArm, proximal), JointName::Shoulder);
  EXPECT_EQ(adjacentJoint(BodyPart::Hand, BodyPart::Forearm, proximal), JointName::Wrist);
  EXPECT_EQ(adjacentJoint(BodyPart::Trunk, BodyPart::Forearm, proximal), JointName::Unknown);
  EXPECT_EQ(adjacentJoint(BodyPart::Pelvis, BodyPart::Shank, proximal), JointName::Unknown);
  EXPECT_EQ(adjacentJoint(BodyPart::Thigh, BodyPart::Thigh, proximal), JointName::Unknown);
  // Bony landmarks are not tracking markers.
  EXPECT_TRUE(isLandmarkStem(readLabel("RKNE").stem));
  EXPECT_TRUE(isLandmarkStem(readLabel("LKNEM").stem));
  EXPECT_TRUE(isLandmarkStem(readLabel("RLFE").stem));
  EXPECT_FALSE(isLandmarkStem(readLabel("RTHI2").stem));
  EXPECT_FALSE(isLandmarkStem(readLabel("RTIB").stem));
  JointName j = JointName::Unknown;
  EXPECT_TRUE(jointFromName("ankle", j));
  EXPECT_EQ(j, JointName::Ankle);
  EXPECT_FALSE(jointFromName("neck", j));

  Trial t;
  t.markers = 6;
  t.labels = {"RKNE", "RKNEM", "LKNE", "LKNEM", "RTHI", "C7"};
  EXPECT_EQ(proposeLandmarks(t, Side::Right), (std::vector<int>{0, 1}));
  EXPECT_EQ(proposeLandmarks(t, Side::Left), (std::vector<int>{2, 3}));
  EXPECT_TRUE(proposeLandmarks(t, Side::Unknown).empty());
  t.labels = {"LFE", "MFE", "X", "Y", "Z", "W"};
  EXPECT_EQ(proposeLandmarks(t, Side::Right), (std::vector<int>{0, 1}));
  t.labels = {"RKneeIn", "RKneeOut", "X", "Y", "Z", "W"};
  EXPECT_EQ(proposeLandmarks(t, Side::Right), (std::vector<int>{1, 0}));
}

// Test_func_rknee mirrored through the subject's sagittal plane with L/R swapped is a left knee:
// its axis is the mirror image, signed to the subject's right again (d_left = -M d_right), its
// point the mirror image of the right knee's. Both point to the subject's right (RASI - LASI).
TEST(Anatomy, MirroredLeftRightPairGivesMirroredAxes) {
  const Trial t = jointfit_test::readDataTrial("c3d/Test_func_rknee.c3d");
  ASSERT_EQ(t.markers, 60);
  const std::vector<int> ref = indicesOf(t, {"RTHI", "RTHIB", "RTHID"});
  const std::vector<int> mov = indicesOf(t, {"RTIB", "RTIBF", "RTIBD", "RANK", "RANKM"});
  for (int m : ref) ASSERT_GE(m, 0);
  for (int m : mov) ASSERT_GE(m, 0);
  const Analysis a = analyseSara(t, ref, mov);
  ASSERT_EQ(a.status, Status::Ok) << a.message;
  ASSERT_TRUE(a.outputs[0].result.ok()) << a.outputs[0].result.message;
  EXPECT_EQ(a.anatomy.side, Side::Right);
  EXPECT_EQ(a.anatomy.sideSource, "labels");
  EXPECT_EQ(a.anatomy.joint, JointName::Knee);
  EXPECT_EQ(a.anatomy.directionConvention, "subject-right");
  EXPECT_EQ(a.anatomy.subjectRightFrom, "epicondyles");  // RKNE / RKNEM
  ASSERT_EQ(a.anatomy.centreLandmarks.size(), 2u);
  EXPECT_EQ(t.labels[a.anatomy.centreLandmarks[0]], "RKNE");
  EXPECT_EQ(t.labels[a.anatomy.centreLandmarks[1]], "RKNEM");
  const Vector3d right = labRight(t, "RASI", "LASI");
  const Line dR = a.outputs[0].labAxis;
  EXPECT_GT(dR.direction.dot(right), 0.5);

  const Vector3d n = right;
  const Vector3d o = 0.5 * (t.at(a.atFrame, t.find("RASI")) + t.at(a.atFrame, t.find("LASI")));
  const Trial m = mirrored(t, n, o);
  EXPECT_EQ(m.labels[ref[0]], "LTHI");
  const Analysis b = analyseSara(m, ref, mov);
  ASSERT_EQ(b.status, Status::Ok) << b.message;
  ASSERT_TRUE(b.outputs[0].result.ok()) << b.outputs[0].result.message;
  EXPECT_EQ(b.anatomy.side, Side::Left);
  EXPECT_EQ(b.anatomy.directionConvention, "subject-right");
  EXPECT_EQ(m.labels[b.anatomy.centreLandmarks.at(0)], "LKNE");
  const Eigen::Matrix3d M = Eigen::Matrix3d::Identity() - 2.0 * n * n.transpose();
  const Line dL = b.outputs[0].labAxis;
  EXPECT_EQ(b.atFrame, a.atFrame);
  EXPECT_EIGEN_NEAR(dL.direction, Vector3d(-(M * dR.direction)), 1e-6);
  EXPECT_EIGEN_NEAR(dL.point, Vector3d(M * (dR.point - o) + o), 1e-4);
  EXPECT_GT(dL.direction.dot(labRight(m, "RASI", "LASI")), 0.5);

  // Without the epicondyles (landmarks named explicitly as one marker, no lateral/medial pair),
  // the bilateral markers still give the subject's right: the same sign.
  AnatomyRequest noPair;
  noPair.landmarks = {t.find("RTHI")};
  const Analysis c = analyseSara(t, ref, mov, noPair);
  ASSERT_EQ(c.status, Status::Ok);
  EXPECT_EQ(c.anatomy.subjectRightFrom, "bilateral-markers");
  EXPECT_GT(c.outputs[0].labAxis.direction.dot(right), 0.5);
}

// A real right and a real left knee (separate trials): both axes point to the subject's right.
TEST(Anatomy, TestFuncKneesBothPointToTheSubjectsRight) {
  for (const char* file : {"c3d/Test_func_rknee.c3d", "c3d/Test_func_lknee.c3d"}) {
    const Trial t = jointfit_test::readDataTrial(file);
    ASSERT_EQ(t.markers, 60) << file;
    SegmentOptions so;
    so.fileName = file;
    const SegmentSuggestion s = suggestSegments(t, so);
    ASSERT_TRUE(s.ok) << file << ": " << s.message;
    const Analysis a = analyseSara(t, s.clusters[s.reference].markers, s.clusters[s.moving].markers);
    ASSERT_EQ(a.status, Status::Ok) << file << ": " << a.message;
    ASSERT_TRUE(a.outputs[0].result.ok()) << file;
    EXPECT_EQ(a.anatomy.directionConvention, "subject-right") << file;
    const Vector3d right = labRight(t, "RASI", "LASI");
    const double c = a.outputs[0].labAxis.direction.dot(right);
    std::printf("[%s] side %s, axis . subject right %.3f, from %s\n", file, sideName(a.anatomy.side), c,
                a.anatomy.subjectRightFrom.c_str());
    EXPECT_GT(c, 0.5) << file;
  }
}

// No side and no bilateral markers: the old rule (largest component positive), and it is said.
TEST(Anatomy, WithoutASideTheOldRuleAppliesAndIsNamed) {
  const Trial t = jointfit_test::readDataTrial("c3d/Test_func_rknee.c3d");
  ASSERT_EQ(t.markers, 60);
  const std::vector<int> ref = indicesOf(t, {"RTHI", "RTHIB", "RTHID"});
  const std::vector<int> mov = indicesOf(t, {"RTIB", "RTIBF", "RTIBD", "RANK", "RANKM"});
  Trial anon = t;
  for (int k = 0; k < anon.markers; ++k) anon.labels[k] = "M" + std::to_string(k + 1);
  const Analysis a = analyseSara(anon, ref, mov);
  ASSERT_EQ(a.status, Status::Ok) << a.message;
  ASSERT_TRUE(a.outputs[0].result.ok());
  EXPECT_EQ(a.anatomy.side, Side::Unknown);
  EXPECT_EQ(a.anatomy.directionConvention, "largest-component");
  EXPECT_FALSE(a.anatomy.note.empty());
  EXPECT_TRUE(a.anatomy.centreLandmarks.empty());
  const Vector3d d = a.outputs[0].result.axisRef.direction;
  Eigen::Index k;
  d.cwiseAbs().maxCoeff(&k);
  EXPECT_GT(d[k], 0.0);
  // The same file with the side given by the user: subject-right again, from the midline (every
  // other marker is unlabelled, so its centroid is the body's middle; user landmarks of unknown
  // labels do not say which is lateral, so they only place the centre).
  AnatomyRequest user;
  user.side = Side::Right;
  user.landmarks = {t.find("RKNE"), t.find("RKNEM")};
  const Analysis b = analyseSara(anon, ref, mov, user);
  ASSERT_EQ(b.status, Status::Ok);
  EXPECT_EQ(b.anatomy.sideSource, "user");
  EXPECT_EQ(b.anatomy.subjectRightFrom, "midline");
  EXPECT_EQ(b.anatomy.centreLandmarks.size(), 2u);
  EXPECT_GT(b.outputs[0].labAxis.direction.dot(labRight(t, "RASI", "LASI")), 0.5);
}

// ---- landmark centre with a known truth ----------------------------------------------------

namespace {
// Thigh (reference) with 4 markers and two epicondyle markers, shank hinged about the thigh's
// local x axis through (0, 0, -200); the thigh moves in the lab.
struct KneeTruth {
  Trial trial;
  std::vector<int> thigh{0, 1, 2, 3}, shank{4, 5, 6, 7};
  std::vector<Eigen::Isometry3d> T_lab_thigh;
};
KneeTruth makeKneeWithEpicondyles(double noiseMm) {
  Rng rng(17);
  const std::vector<Vector3d> thigh{{40, 30, 0}, {-35, 40, -60}, {30, -40, -120}, {-30, -30, 60}};
  const std::vector<Vector3d> shank{{45, 20, -280}, {-40, 35, -330}, {35, -30, -400}, {-25, -40, -450}};
  const Vector3d lfe(60, 10, -200), mfe(-30, -8, -196);  // lateral is +x: a right knee's lateral side
  KneeTruth k;
  Trial& t = k.trial;
  t.frames = 400;
  t.markers = 10;
  t.rateHz = 100;
  t.labels = {"RTHI1", "RTHI2", "RTHI3", "RTHI4", "RTIB1", "RTIB2", "RTIB3", "RTIB4", "RLFE", "RMFE"};
  t.xyz.assign(static_cast<std::size_t>(t.frames) * t.markers * 3, 0.0);
  const Vector3d knee(0, 0, -200);
  for (int f = 0; f < t.frames; ++f) {
    Eigen::Isometry3d P = Eigen::Isometry3d::Identity();
    P.linear() = Eigen::AngleAxisd(rad(25) * std::sin(0.013 * f), Vector3d(0.2, 1, 0.3).normalized()).toRotationMatrix() *
                 Eigen::AngleAxisd(rad(70), Vector3d::UnitZ()).toRotationMatrix();
    P.translation() = Vector3d(300 + 60 * std::sin(0.02 * f), 200, 900 + 30 * std::cos(0.017 * f));
    Eigen::Isometry3d H = Eigen::Isometry3d::Identity();
    H.linear() = Eigen::AngleAxisd(rad(70) * 0.5 * (1 - std::cos(0.05 * f)), Vector3d::UnitX()).toRotationMatrix();
    H.translation() = knee - H.linear() * knee;
    const Eigen::Isometry3d S = P * H;
    k.T_lab_thigh.push_back(P);
    std::vector<Vector3d> xs;
    for (const auto& x : thigh) xs.push_back(P * x);
    for (const auto& x : shank) xs.push_back(S * x);
    xs.push_back(P * lfe);
    xs.push_back(P * mfe);
    for (int m = 0; m < t.markers; ++m) {
      const Vector3d y = xs[m] + noiseMm * Vector3d(rng.normal(), rng.normal(), rng.normal());
      for (int c = 0; c < 3; ++c) t.xyz[(static_cast<std::size_t>(f) * t.markers + m) * 3 + c] = y[c];
    }
  }
  return k;
}
}  // namespace

// The axis point nearest the epicondyles' midpoint, (15, 1, -198) in the thigh's design frame:
// on the x axis through (0, 0, -200) that is (15, 0, -200). One landmark (RLFE): (60, 0, -200).
// The fallback (nearest the cluster centroids' midpoint) lies elsewhere on the axis.
TEST(Anatomy, LandmarkCentreIsTheAxisPointNearestTheEpicondylesMidpoint) {
  const KneeTruth k = makeKneeWithEpicondyles(0.0);
  auto labPointAt = [&](const Analysis& a, const Vector3d& design) { return Vector3d(k.T_lab_thigh[a.atFrame] * design); };
  // Proposed by the labels (RLFE / RMFE).
  const Analysis a = analyseSara(k.trial, k.thigh, k.shank);
  ASSERT_EQ(a.status, Status::Ok) << a.message;
  ASSERT_TRUE(a.outputs[0].result.ok());
  EXPECT_EQ(a.anatomy.centreLandmarks, (std::vector<int>{8, 9}));
  EXPECT_EQ(a.anatomy.side, Side::Right);
  EXPECT_EQ(a.anatomy.directionConvention, "subject-right");
  EXPECT_EIGEN_NEAR(a.outputs[0].labAxis.point, labPointAt(a, Vector3d(15, 0, -200)), 1e-6);
  // The direction points laterally (+x of the thigh design frame) for this right knee.
  EXPECT_EIGEN_NEAR(a.outputs[0].labAxis.direction, Vector3d(k.T_lab_thigh[a.atFrame].linear() * Vector3d::UnitX()), 1e-6);
  // The local points are the same point: carried by each segment's pose, they meet in the lab.
  const JointData& d = a.data;
  const Result& r = a.outputs[0].result;
  EXPECT_EIGEN_NEAR(Vector3d(d.R[a.atIndex] * r.axisRef.point + d.t[a.atIndex]),
                    Vector3d(d.S[a.atIndex] * r.axisMov.point + d.d[a.atIndex]), 1e-6);

  AnatomyRequest one;
  one.landmarks = {8};
  const Analysis b = analyseSara(k.trial, k.thigh, k.shank, one);
  ASSERT_EQ(b.status, Status::Ok);
  EXPECT_EQ(b.anatomy.centreLandmarks, (std::vector<int>{8}));
  EXPECT_EIGEN_NEAR(b.outputs[0].labAxis.point, labPointAt(b, Vector3d(60, 0, -200)), 1e-6);

  AnatomyRequest none;
  none.proposeLandmarks = false;
  const Analysis c = analyseSara(k.trial, k.thigh, k.shank, none);
  ASSERT_EQ(c.status, Status::Ok);
  EXPECT_TRUE(c.anatomy.centreLandmarks.empty());
  EXPECT_GT((c.outputs[0].labAxis.point - labPointAt(c, Vector3d(15, 0, -200))).norm(), 5.0);

  // With 0.5 mm noise the centre stays within a millimetre.
  const KneeTruth noisy = makeKneeWithEpicondyles(0.5);
  const Analysis e = analyseSara(noisy.trial, noisy.thigh, noisy.shank);
  ASSERT_EQ(e.status, Status::Ok);
  EXPECT_LT((e.outputs[0].labAxis.point - Vector3d(noisy.T_lab_thigh[e.atFrame] * Vector3d(15, 0, -200))).norm(), 1.0);

  AnatomyRequest three;
  three.landmarks = {8, 9, 0};
  EXPECT_EQ(analyseSara(k.trial, k.thigh, k.shank, three).status, Status::InvalidInput);
  AnatomyRequest bad;
  bad.landmarks = {99};
  EXPECT_EQ(analyseSara(k.trial, k.thigh, k.shank, bad).status, Status::InvalidInput);
}

// ---- a simulated hip with thigh soft-tissue artefact gets a suggestion -------------------------

// Pelvis of 4 markers (small sway), thigh of 5 markers turning about the hip centre (flexion
// +-35 deg, abduction +-20 deg at another frequency: a circumduction). Thigh soft-tissue artefact
// as reported for skin markers on the thigh (Leardini et al. 2005, Gait Posture 21:212): each
// marker moves with the hip angles, up to 8-14 mm, differently from its neighbours, plus 0.5 mm
// noise. The markers are unlabelled: the pair must come from the geometry.
TEST(Anatomy, SimulatedHipWithThighSoftTissueArtefactGetsASuggestion) {
  Rng rng(23);
  const std::vector<Vector3d> pelvis{{120, 60, 80}, {-120, 60, 80}, {60, -110, 90}, {-60, -110, 90}};
  const std::vector<Vector3d> thigh{{40, 50, -120}, {-20, 60, -200}, {50, 30, -280}, {-40, 40, -330}, {30, -45, -250}};
  std::vector<Vector3d> staDir, staDir2;
  for (std::size_t k = 0; k < thigh.size(); ++k) {
    staDir.push_back(rng.uniform(8, 14) * Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized());
    staDir2.push_back(rng.uniform(3, 6) * Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized());
  }
  const Vector3d hip(90, 0, 0);  // the hip centre in the pelvis frame
  Trial t;
  t.frames = 1500;
  t.markers = 9;
  t.rateHz = 100;
  for (int m = 0; m < t.markers; ++m) t.labels.push_back("M" + std::to_string(m + 1));
  t.xyz.assign(static_cast<std::size_t>(t.frames) * t.markers * 3, 0.0);
  for (int f = 0; f < t.frames; ++f) {
    Eigen::Isometry3d P = Eigen::Isometry3d::Identity();
    P.linear() = Eigen::AngleAxisd(rad(4) * std::sin(0.011 * f), Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
    P.translation() = Vector3d(500 + 15 * std::sin(0.007 * f), 300, 950);
    const double flex = rad(35) * std::sin(0.03 * f), abd = rad(20) * std::cos(0.03 * f);
    Eigen::Isometry3d H = Eigen::Isometry3d::Identity();
    H.linear() = (Eigen::AngleAxisd(flex, Vector3d::UnitX()) * Eigen::AngleAxisd(abd, Vector3d::UnitY())).toRotationMatrix();
    H.translation() = hip - H.linear() * hip;
    const Eigen::Isometry3d T = P * H;
    int m = 0;
    for (const auto& x : pelvis) {
      const Vector3d y = P * x + 0.5 * Vector3d(rng.normal(), rng.normal(), rng.normal());
      for (int c = 0; c < 3; ++c) t.xyz[(static_cast<std::size_t>(f) * t.markers + m) * 3 + c] = y[c];
      ++m;
    }
    for (std::size_t k = 0; k < thigh.size(); ++k) {
      const Vector3d sta = staDir[k] * (flex / rad(35)) + staDir2[k] * (abd / rad(20));
      const Vector3d y = T * (thigh[k] + sta) + 0.5 * Vector3d(rng.normal(), rng.normal(), rng.normal());
      for (int c = 0; c < 3; ++c) t.xyz[(static_cast<std::size_t>(f) * t.markers + m) * 3 + c] = y[c];
      ++m;
    }
  }
  // The artefact makes the thigh's distances vary by more than the old fixed 3 mm.
  SegmentOptions fixed;
  const SegmentSuggestion s = suggestSegments(t, fixed);
  std::printf("[simulated hip, thigh artefact] %s; noise %.2f mm, threshold %.2f mm\n", s.message.c_str(), s.noiseMm,
              s.thresholdMm);
  for (const Cluster& c : s.clusters) {
    std::printf("  cluster rigidity %.2f mm:", c.rigidityMm);
    for (int m : c.markers) std::printf(" %s", t.labels[m].c_str());
    std::printf("\n");
  }
  ASSERT_TRUE(s.ok) << s.message;
  const auto& ref = s.clusters[s.reference].markers;
  const auto& mov = s.clusters[s.moving].markers;
  EXPECT_EQ(ref, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_GE(mov.size(), 3u);
  for (int m : mov) EXPECT_GE(m, 4);
  EXPECT_GT(s.clusters[s.moving].rigidityMm, 3.0);  // would not have been a cluster at the old fixed threshold
  EXPECT_GT(s.relativeRomDeg, 50.0);
  EXPECT_EQ(s.defaultMethod, "score");  // a ball-like motion, no joint named
}
