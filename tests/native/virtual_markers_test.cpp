// Virtual markers (analysis/virtual_markers) and the C3D writer that appends them to the
// original file (readers/c3d/append): the written file reads back in this project's reader with
// the original points bit for bit, analog samples, events and parameters unchanged, and the
// virtual points where the reference pose carries the result.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "analysis/virtual_markers.h"
#include "pose/pose.h"
#include "readers/c3d/append.h"
#include "readers/recording.h"
#include "test_data.h"

using namespace jointfit;

namespace {

// An independent walk of a C3D parameter section: (group name, parameter name) -> body bytes
// (everything after the next-offset word up to the next record).
std::map<std::string, std::vector<std::uint8_t>> parameterBodies(const std::vector<std::uint8_t>& b) {
  std::map<std::string, std::vector<std::uint8_t>> out;
  const std::size_t start = (static_cast<std::size_t>(b[0]) - 1) * 512;
  const int proc = b[start + 3];
  auto u16 = [&](std::size_t o) { return proc == 86 ? (b[o] << 8) | b[o + 1] : b[o] | (b[o + 1] << 8); };
  const std::size_t dataStart = (static_cast<std::size_t>(u16(16)) - 1) * 512;
  std::map<int, std::string> groups;
  std::vector<std::pair<int, std::pair<std::string, std::vector<std::uint8_t>>>> params;
  std::size_t i = start + 4;
  while (i + 4 < dataStart) {
    const int len = std::abs(static_cast<std::int8_t>(b[i]));
    if (len == 0) break;
    const int id = static_cast<std::int8_t>(b[i + 1]);
    std::string name(reinterpret_cast<const char*>(&b[i + 2]), static_cast<std::size_t>(len));
    const std::size_t offPos = i + 2 + static_cast<std::size_t>(len);
    const int next = u16(offPos);
    std::size_t end = next ? offPos + static_cast<std::size_t>(next) : offPos + 2;
    if (!next) {  // last record: its length from its structure
      std::size_t q = offPos + 2;
      if (id > 0) {
        const int nd = b[q + 1];
        std::size_t n = 1;
        for (int d = 0; d < nd; ++d) n *= b[q + 2 + static_cast<std::size_t>(d)];
        q += 2 + static_cast<std::size_t>(nd) + n * static_cast<std::size_t>(std::abs(static_cast<std::int8_t>(b[q])));
      }
      end = q + 1 + b[q];
    }
    std::vector<std::uint8_t> body(b.begin() + static_cast<long>(offPos + 2), b.begin() + static_cast<long>(end));
    if (id < 0) groups[-id] = name;
    else params.push_back({id, {name, body}});
    if (!next) break;
    i = offPos + static_cast<std::size_t>(next);
  }
  for (auto& [id, p] : params) out[groups[id] + ":" + p.first] = p.second;
  return out;
}

bool changedByAppending(const std::string& key) {
  return key == "POINT:USED" || key == "POINT:DATA_START" || key.rfind("POINT:LABELS", 0) == 0 ||
         key.rfind("POINT:DESCRIPTIONS", 0) == 0;
}

struct Loaded {
  std::vector<std::uint8_t> bytes;
  Recording rec;
};

void loadC3d(const std::string& name, Loaded* out) {
  ASSERT_NO_FATAL_FAILURE(jointfit_test::loadBytesOrFail(jointfit_test::dataPath("c3d/" + name), &out->bytes));
  ReadOutcome r = readC3d(out->bytes.data(), out->bytes.size());
  ASSERT_TRUE(r.ok) << name << ": " << r.error.message;
  out->rec = r.recording;
}

/// A reference track: the poses of the first 4 markers with a pose in most frames, with every
/// 7th frame removed to exercise the missing residual.
RigidTrack testTrack(const Trial& t) {
  std::vector<int> cluster;
  for (int m = 0; m < t.markers && cluster.size() < 4; ++m) {
    int seen = 0;
    for (int f = 0; f < t.frames; ++f) seen += t.visible(f, m);
    if (seen > t.frames * 9 / 10) cluster.push_back(m);
  }
  SegmentPoses p = estimatePoses(t, cluster);
  RigidTrack track;
  if (p.status != Status::Ok || static_cast<int>(p.issue.size()) != t.frames) return track;
  track.R.assign(p.R.begin(), p.R.end());
  track.t.assign(p.t.begin(), p.t.end());
  for (int f = 0; f < t.frames; ++f) track.valid.push_back(p.hasPose(f) && f % 7 != 3);
  return track;
}

void expectRoundTrip(const std::string& name) {
  SCOPED_TRACE(name);
  Loaded a;
  ASSERT_NO_FATAL_FAILURE(loadC3d(name, &a));
  const Trial& t = a.rec.trial;
  RigidTrack ref = testTrack(t);
  ASSERT_EQ(ref.frames(), t.frames);
  JointGeometry g;
  g.isAxis = true;
  g.side = "right";
  g.joint = "knee";
  g.pointReference = Eigen::Vector3d(12.5, -40.25, 80.0);
  g.directionReference = Eigen::Vector3d(0.2, 0.9, -0.1).normalized();
  std::string msg;
  const auto markers = virtualMarkers(g, {}, msg);
  ASSERT_TRUE(msg.empty()) << msg;
  const Trial v = carryVirtualMarkers(markers, ref, {}, t.rateHz, t.firstFrame);
  AddedPoints add;
  add.frames = v.frames;
  add.labels = v.labels;
  for (const auto& m : markers) add.descriptions.push_back(m.description);
  add.xyz = v.xyz;
  C3dAppendOutcome w = appendC3dPoints(a.bytes.data(), a.bytes.size(), add);
  ASSERT_TRUE(w.ok) << w.code << ": " << w.message;
  EXPECT_EQ(w.samplesOutOfRange, 0);
  EXPECT_EQ(w.bytes.size() % 512, 0u);

  ReadOutcome r = readC3d(w.bytes.data(), w.bytes.size());
  ASSERT_TRUE(r.ok) << r.error.message;
  const Recording& b = r.recording;
  EXPECT_EQ(b.notes, a.rec.notes);  // no new quirk: the written file follows the rules the reader checks
  ASSERT_EQ(b.trial.frames, t.frames);
  ASSERT_EQ(b.trial.markers, t.markers + 3);
  EXPECT_EQ(b.trial.firstFrame, t.firstFrame);
  EXPECT_EQ(b.trial.rateHz, t.rateHz);
  EXPECT_EQ(b.format, "c3d");
  EXPECT_EQ(b.sourceUnits, a.rec.sourceUnits);
  EXPECT_EQ(b.analogChannels, a.rec.analogChannels);
  EXPECT_EQ(b.analogRateHz, a.rec.analogRateHz);
  // Original points bit for bit (NaN pattern too), residuals and camera masks.
  for (int f = 0; f < t.frames; ++f)
    for (int m = 0; m < t.markers; ++m) {
      ASSERT_EQ(t.visible(f, m), b.trial.visible(f, m)) << f << " " << m;
      if (t.visible(f, m)) {
        const double* p = &t.xyz[(static_cast<std::size_t>(f) * t.markers + m) * 3];
        const double* q = &b.trial.xyz[(static_cast<std::size_t>(f) * b.trial.markers + m) * 3];
        ASSERT_EQ(std::memcmp(p, q, 3 * sizeof(double)), 0) << f << " " << m;
      }
      ASSERT_EQ(a.rec.residual[static_cast<std::size_t>(f) * t.markers + m],
                b.residual[static_cast<std::size_t>(f) * b.trial.markers + m]);
    }
  for (int m = 0; m < t.markers; ++m) EXPECT_EQ(b.trial.labels[m], t.labels[m]);
  EXPECT_EQ(b.trial.labels[t.markers], "RKJC");
  EXPECT_EQ(b.trial.labels[t.markers + 1], "RKAX_LAT");
  EXPECT_EQ(b.trial.labels[t.markers + 2], "RKAX_MED");
  // Model outputs unchanged.
  ASSERT_EQ(b.modelOutputs.markers, a.rec.modelOutputs.markers);
  EXPECT_EQ(b.modelOutputs.labels, a.rec.modelOutputs.labels);
  for (std::size_t k = 0; k < a.rec.modelOutputs.xyz.size(); ++k) {
    const double x = a.rec.modelOutputs.xyz[k], y = b.modelOutputs.xyz[k];
    ASSERT_TRUE((std::isnan(x) && std::isnan(y)) || x == y) << k;
  }
  // Events.
  ASSERT_EQ(b.events.size(), a.rec.events.size());
  for (std::size_t k = 0; k < b.events.size(); ++k) {
    EXPECT_EQ(b.events[k].label, a.rec.events[k].label);
    EXPECT_EQ(b.events[k].context, a.rec.events[k].context);
    EXPECT_EQ(b.events[k].timeS, a.rec.events[k].timeS);
    EXPECT_EQ(b.events[k].frame, a.rec.events[k].frame);
  }
  // Virtual points where the reference pose carries the result; missing where it has no pose.
  int missing = 0;
  for (int f = 0; f < t.frames; ++f)
    for (int k = 0; k < 3; ++k) {
      const int m = t.markers + k;
      if (!ref.valid[static_cast<std::size_t>(f)]) {
        ASSERT_FALSE(b.trial.visible(f, m)) << f;
        ASSERT_EQ(b.residual[static_cast<std::size_t>(f) * b.trial.markers + m], -1.0f);
        ++missing;
        continue;
      }
      ASSERT_TRUE(b.trial.visible(f, m)) << f;
      const Eigen::Vector3d want = ref.R[static_cast<std::size_t>(f)] * markers[static_cast<std::size_t>(k)].local + ref.t[static_cast<std::size_t>(f)];
      ASSERT_LE((b.trial.at(f, m) - want).cwiseAbs().maxCoeff(), 1e-3) << "frame " << f << " " << b.trial.labels[m];
    }
  EXPECT_GT(missing, 0);
  // Header: only words 2 (points) and 9 (data block) differ; the parameter header only in its block count.
  const std::size_t ps = (static_cast<std::size_t>(a.bytes[0]) - 1) * 512;
  for (std::size_t i = 0; i < ps; ++i)
    if (i != 2 && i != 3 && i != 16 && i != 17) ASSERT_EQ(a.bytes[i], w.bytes[i]) << "header byte " << i;
  EXPECT_EQ(a.bytes[ps + 3], w.bytes[ps + 3]);
  // Every parameter except the ones appending must change keeps its bytes; none is lost or added
  // (LABELS2.. may be added when the points pass 255).
  const auto pa = parameterBodies(a.bytes), pb = parameterBodies(w.bytes);
  for (const auto& [key, body] : pa) {
    if (changedByAppending(key)) continue;
    auto it = pb.find(key);
    ASSERT_TRUE(it != pb.end()) << key << " lost";
    EXPECT_EQ(it->second, body) << key << " changed";
  }
  for (const auto& [key, body] : pb) EXPECT_TRUE(pa.count(key) || changedByAppending(key)) << key << " added";
  EXPECT_TRUE(pb.count("POINT:USED"));
  // Analog samples word for word: the tail of every frame.
  const int proc = a.bytes[ps + 3];
  auto u16 = [&](const std::vector<std::uint8_t>& x, std::size_t o) { return proc == 86 ? (x[o] << 8) | x[o + 1] : x[o] | (x[o + 1] << 8); };
  const std::size_t analog = static_cast<std::size_t>(u16(a.bytes, 4));
  const std::size_t P = static_cast<std::size_t>(u16(a.bytes, 2));
  // Float storage when the header scale is negative: the sign bit of the C3D float at byte 12.
  const int signByte = proc == 84 ? 15 : proc == 86 ? 12 : 13;
  const std::size_t ws = (a.bytes[static_cast<std::size_t>(signByte)] & 0x80) ? 4 : 2;
  EXPECT_EQ(static_cast<std::size_t>(u16(w.bytes, 2)), P + 3);
  EXPECT_EQ(u16(w.bytes, 4), u16(a.bytes, 4));
  const std::size_t da = (static_cast<std::size_t>(u16(a.bytes, 16)) - 1) * 512, db = (static_cast<std::size_t>(u16(w.bytes, 16)) - 1) * 512;
  const std::size_t sa = ws * (4 * P + analog), sb = ws * (4 * (P + 3) + analog);
  ASSERT_LE(db + sb * static_cast<std::size_t>(t.frames), w.bytes.size());
  for (int f = 0; f < t.frames; ++f) {
    ASSERT_EQ(std::memcmp(&a.bytes[da + f * sa], &w.bytes[db + f * sb], ws * 4 * P), 0) << "points of frame " << f;
    ASSERT_EQ(std::memcmp(&a.bytes[da + f * sa + ws * 4 * P], &w.bytes[db + f * sb + ws * 4 * (P + 3)], ws * analog), 0)
        << "analog samples of frame " << f;
  }
}

}  // namespace

TEST(VirtualMarkers, RightKneeAxisGetsLabPracticeLabelsAndEnds) {
  JointGeometry g;
  g.side = "right";
  g.joint = "knee";
  g.pointReference = {1, 2, 3};
  g.directionReference = {0, 0, 2};  // not unit: normalised
  std::string msg;
  auto m = virtualMarkers(g, {}, msg);
  ASSERT_EQ(m.size(), 3u) << msg;
  EXPECT_EQ(m[0].label, "RKJC");
  EXPECT_EQ(m[1].label, "RKAX_LAT");
  EXPECT_EQ(m[2].label, "RKAX_MED");
  EXPECT_NEAR((m[1].local - Eigen::Vector3d(1, 2, 53)).norm(), 0, 1e-12);
  EXPECT_NEAR((m[2].local - Eigen::Vector3d(1, 2, -47)).norm(), 0, 1e-12);
  // Left: the axis points to the subject's right, i.e. medially.
  g.side = "left";
  m = virtualMarkers(g, {}, msg);
  ASSERT_EQ(m.size(), 3u);
  EXPECT_EQ(m[1].label, "LKAX_LAT");
  EXPECT_NEAR((m[1].local - Eigen::Vector3d(1, 2, -47)).norm(), 0, 1e-12);
}

TEST(VirtualMarkers, UnknownSideHasNoPrefixAndCentresAreOnePoint) {
  JointGeometry g;
  std::string msg;
  auto m = virtualMarkers(g, {}, msg);
  ASSERT_EQ(m.size(), 3u);
  // A joint of unknown kind: a neutral name, never a knee's (KJC) or a hip's (HJC).
  EXPECT_EQ(m[0].label, "JC1");
  EXPECT_EQ(m[1].label, "JC1_AX_LAT");
  EXPECT_EQ(m[2].label, "JC1_AX_MED");
  EXPECT_NE(m[0].description.find("unnamed joint"), std::string::npos) << m[0].description;
  EXPECT_EQ(defaultVirtualLabels(true, "left", "ankle"), (std::vector<std::string>{"LAJC", "LAAX_LAT", "LAAX_MED"}));
  EXPECT_EQ(defaultVirtualLabels(false, "right", "shoulder"), (std::vector<std::string>{"RSJC"}));
  EXPECT_EQ(defaultVirtualLabels(false, "right", ""), (std::vector<std::string>{"RJC1"}));
  g.isAxis = false;
  g.side = "right";
  g.joint = "hip";
  g.pointReference = {5, 6, 7};
  g.pointMoving = {8, 9, 10};
  VirtualMarkerOptions o;
  o.movingCopy = true;
  m = virtualMarkers(g, o, msg);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].label, "RHJC");
  EXPECT_FALSE(m[0].onMoving);
  EXPECT_EQ(m[1].label, "RHJC_MOV");
  EXPECT_TRUE(m[1].onMoving);
  EXPECT_EQ(m[1].local, Eigen::Vector3d(8, 9, 10));
}

TEST(VirtualMarkers, LabelsCanBeChangedAndAWrongCountIsRefused) {
  JointGeometry g;
  VirtualMarkerOptions o;
  o.labels = {"KNEE_C", "KNEE_L", "KNEE_M"};
  std::string msg;
  auto m = virtualMarkers(g, o, msg);
  ASSERT_EQ(m.size(), 3u);
  EXPECT_EQ(m[2].label, "KNEE_M");
  o.labels = {"ONLY_ONE"};
  m = virtualMarkers(g, o, msg);
  EXPECT_TRUE(m.empty());
  EXPECT_NE(msg.find("3 labels"), std::string::npos) << msg;
}

TEST(VirtualMarkers, ShapeFitRecoversAKnownPoseAndSkipsFramesWithTooFewMarkers) {
  Eigen::Matrix3Xd shape(3, 4);
  shape << 0, 100, 0, 30, 0, 0, 80, 40, 0, 0, 0, 60;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  const Eigen::Vector3d tt(300, -20, 950);
  Trial t;
  t.frames = 2;
  t.markers = 5;  // marker 0 is another one
  t.labels = {"X", "A", "B", "C", "D"};
  t.xyz.assign(2 * 5 * 3, 0.0);
  for (int f = 0; f < 2; ++f)
    for (int k = 0; k < 4; ++k) {
      Eigen::Vector3d x = R * shape.col(k) + tt;
      for (int c = 0; c < 3; ++c) t.xyz[(static_cast<std::size_t>(f) * 5 + 1 + k) * 3 + c] = (f == 1 && k >= 2) ? NAN : x[c];
    }
  RigidTrack track = fitShapeTrack(t, {1, 2, 3, 4}, shape);
  ASSERT_EQ(track.frames(), 2);
  ASSERT_TRUE(track.valid[0]);
  EXPECT_LE((track.R[0] - R).norm(), 1e-9);
  EXPECT_LE((track.t[0] - tt).norm(), 1e-7);
  EXPECT_FALSE(track.valid[1]);  // two markers visible
}

TEST(VirtualMarkers, TransformsWithNaNAreFramesWithoutPose) {
  std::vector<double> T(24, 0.0);
  T[0] = T[4] = T[8] = 1;
  T[9] = 5;
  T[12] = NAN;
  RigidTrack track = trackFromTransforms(T);
  ASSERT_EQ(track.frames(), 2);
  EXPECT_TRUE(track.valid[0]);
  EXPECT_FALSE(track.valid[1]);
  std::vector<VirtualMarker> m{{"P", "", Eigen::Vector3d(1, 2, 3), false}};
  Trial v = carryVirtualMarkers(m, track, {}, 100, 1);
  EXPECT_EQ(v.at(0, 0), Eigen::Vector3d(6, 2, 3));
  EXPECT_FALSE(v.visible(1, 0));
}

TEST(C3dAppend, RightKneeRoundTripKeepsEverythingAndAddsTheVirtualPoints) { expectRoundTrip("right_knee.c3d"); }
TEST(C3dAppend, TestFuncRkneeRoundTripKeepsEverythingAndAddsTheVirtualPoints) { expectRoundTrip("Test_func_rknee.c3d"); }

TEST(C3dAppend, IntegerFilesInDecAndMipsStoreTheAddedPointsAtTheFilesScale) {
  for (const char* name : {"Eb015vi.c3d", "sgi_int.c3d", "dec_int.c3d"}) {
    SCOPED_TRACE(name);
    Loaded a;
    ASSERT_NO_FATAL_FAILURE(loadC3d(name, &a));
    const Trial& t = a.rec.trial;
    // A synthetic track inside the markers' volume (so within the int16 range): origin at the
    // centroid of the visible markers, turning 0.01 rad per frame; every 7th frame without pose.
    RigidTrack ref;
    for (int f = 0; f < t.frames; ++f) {
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      int n = 0;
      for (int m = 0; m < t.markers; ++m)
        if (t.visible(f, m)) { c += t.at(f, m); ++n; }
      ref.R.push_back(Eigen::AngleAxisd(0.01 * f, Eigen::Vector3d(0.3, -0.4, 0.866).normalized()).toRotationMatrix());
      ref.t.push_back(n ? Eigen::Vector3d(c / n) : Eigen::Vector3d::Zero());
      ref.valid.push_back(n > 0 && f % 7 != 3);
    }
    JointGeometry g;
    g.isAxis = false;
    g.pointReference = {10, 20, 30};
    std::string msg;
    auto markers = virtualMarkers(g, {}, msg);
    Trial v = carryVirtualMarkers(markers, ref, {}, t.rateHz, t.firstFrame);
    AddedPoints add{v.frames, v.labels, {}, v.xyz};
    C3dAppendOutcome w = appendC3dPoints(a.bytes.data(), a.bytes.size(), add);
    ASSERT_TRUE(w.ok) << w.message;
    ReadOutcome r = readC3d(w.bytes.data(), w.bytes.size());
    ASSERT_TRUE(r.ok) << r.error.message;
    EXPECT_EQ(r.recording.notes, a.rec.notes);
    ASSERT_EQ(r.recording.trial.markers, t.markers + 1);
    EXPECT_EQ(r.recording.trial.labels.back(), "JC1");
    // int16 counts of the file's scale: within half a count (scale from the header, mm after units)
    double maxErr = 0;
    for (int f = 0; f < t.frames; ++f) {
      if (!ref.valid[static_cast<std::size_t>(f)]) continue;
      const Eigen::Vector3d want = ref.R[static_cast<std::size_t>(f)] * markers[0].local + ref.t[static_cast<std::size_t>(f)];
      ASSERT_TRUE(r.recording.trial.visible(f, t.markers));
      maxErr = std::max(maxErr, (r.recording.trial.at(f, t.markers) - want).cwiseAbs().maxCoeff());
    }
    for (int f = 0; f < t.frames; ++f)
      for (int m = 0; m < t.markers; ++m)
        ASSERT_EQ(t.visible(f, m), r.recording.trial.visible(f, m));
    EXPECT_GT(maxErr, 0.0);
    EXPECT_LE(maxErr, 1.0) << "more than the coarsest int16 scale of these files";
  }
}

TEST(C3dAppend, BadRequestsGetSpecificMessages) {
  Loaded a;
  ASSERT_NO_FATAL_FAILURE(loadC3d("Test_func_rknee.c3d", &a));
  const Trial& t = a.rec.trial;
  AddedPoints add;
  add.frames = t.frames;
  add.labels = {t.labels[0]};
  add.xyz.assign(static_cast<std::size_t>(t.frames) * 3, 0.0);
  C3dAppendOutcome w = appendC3dPoints(a.bytes.data(), a.bytes.size(), add);
  EXPECT_FALSE(w.ok);
  EXPECT_NE(w.message.find("already has a point labelled"), std::string::npos) << w.message;
  add.labels = {"NEW"};
  add.frames = t.frames - 1;
  w = appendC3dPoints(a.bytes.data(), a.bytes.size(), add);
  EXPECT_FALSE(w.ok);
  EXPECT_EQ(w.code, "invalid-input");
  std::vector<std::uint8_t> text = {'a', 'b'};
  w = appendC3dPoints(text.data(), text.size(), add);
  EXPECT_FALSE(w.ok);
  EXPECT_EQ(w.code, "not-c3d");
}

TEST(VirtualExport, OntoAnotherTrialFitsTheShapeThereAndTrcCarriesTheMarkers) {
  // The thigh of Test_func_rknee.c3d (its poses and shape), placed onto anatomical_posture.c3d.
  Loaded fn, st;
  ASSERT_NO_FATAL_FAILURE(loadC3d("Test_func_rknee.c3d", &fn));
  ASSERT_NO_FATAL_FAILURE(loadC3d("anatomical_posture.c3d", &st));
  const std::vector<std::string> thigh = {"RTHI", "RTHIB", "RTHID"};
  std::vector<int> idx;
  for (const auto& l : thigh) idx.push_back(fn.rec.trial.find(l));
  ASSERT_GE(*std::min_element(idx.begin(), idx.end()), 0);
  SegmentPoses p = estimatePoses(fn.rec.trial, idx);
  ASSERT_EQ(p.status, Status::Ok) << p.message;
  VirtualMarkerJoint j;
  j.geometry.isAxis = false;
  j.geometry.side = "right";
  j.geometry.joint = "knee";  // a centre labelled as a knee: RKJC
  j.geometry.pointReference = Eigen::Vector3d(0, 0, -350);
  j.reference.labels = thigh;
  j.reference.shape = p.shapeLocal;
  VirtualExport e = exportVirtualMarkers(st.bytes.data(), st.bytes.size(), "anatomical_posture.c3d", {j}, "c3d");
  ASSERT_TRUE(e.ok) << e.message;
  ASSERT_EQ(e.labels, std::vector<std::string>{"RKJC"});
  ReadOutcome r = readC3d(e.bytes.data(), e.bytes.size());
  ASSERT_TRUE(r.ok) << r.error.message;
  const Trial& t = r.recording.trial;
  ASSERT_EQ(t.markers, st.rec.trial.markers + 1);
  // Where the shape fit in the static trial puts the point (an independent fit: Eigen::umeyama).
  std::vector<int> sidx;
  for (const auto& l : thigh) sidx.push_back(st.rec.trial.find(l));
  int checked = 0;
  for (int f = 0; f < t.frames; f += 10) {
    Eigen::Matrix3Xd lab(3, 3);
    bool all = true;
    for (int k = 0; k < 3; ++k) {
      all = all && st.rec.trial.visible(f, sidx[static_cast<std::size_t>(k)]);
      if (all) lab.col(k) = st.rec.trial.at(f, sidx[static_cast<std::size_t>(k)]);
    }
    if (!all) continue;
    const Eigen::Matrix4d T = Eigen::umeyama(p.shapeLocal, lab, false);
    const Eigen::Vector3d want = T.topLeftCorner<3, 3>() * j.geometry.pointReference + T.topRightCorner<3, 1>();
    ASSERT_TRUE(t.visible(f, t.markers - 1)) << f;
    EXPECT_LE((t.at(f, t.markers - 1) - want).cwiseAbs().maxCoeff(), 1e-3) << f;
    ++checked;
  }
  EXPECT_GT(checked, 5);
  // TRC: the same markers plus RKJC, read back through the text reader.
  VirtualExport trc = exportVirtualMarkers(st.bytes.data(), st.bytes.size(), "anatomical_posture.c3d", {j}, "trc");
  ASSERT_TRUE(trc.ok) << trc.message;
  ReadOutcome rt = readText(reinterpret_cast<const char*>(trc.bytes.data()), trc.bytes.size(), "x.trc");
  ASSERT_TRUE(rt.ok) << rt.error.message;
  EXPECT_EQ(rt.recording.format, "trc");
  ASSERT_EQ(rt.recording.trial.markers, t.markers);
  EXPECT_EQ(rt.recording.trial.labels.back(), "RKJC");
  // A segment marker that is not in the target trial is named.
  j.reference.labels = {"RTHI", "RTHIB", "NOPE"};
  VirtualExport bad = exportVirtualMarkers(st.bytes.data(), st.bytes.size(), "anatomical_posture.c3d", {j}, "c3d");
  EXPECT_FALSE(bad.ok);
  EXPECT_NE(bad.message.find("NOPE is not in anatomical_posture.c3d"), std::string::npos) << bad.message;
}
