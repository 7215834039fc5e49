// C3D reader against the real files (the 34 of the bundled corpus tests/data/c3d, see
// tests/data/SOURCES.md, and the 10 more of the extended corpus when present, see
// tests/native/test_data.h) and against hostile inputs. Expected numbers come from SOURCES.md and were cross-checked with an
// independent decoder (a ~100-line Python `struct` script run while writing these tests, not
// committed): it walks the parameter section, decodes Intel/DEC/MIPS int and float frames and
// counts residual-invalid and non-finite samples.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <dirent.h>
#include <fstream>
#include <iterator>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "readers/recording.h"
#include "test_data.h"

using namespace jointfit;

namespace {

/// The file's path in the bundled or the extended corpus, "" when in neither.
std::string c3dPath(const std::string& name) { return jointfit_test::dataPath("c3d/" + name); }

std::vector<std::uint8_t> load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<std::uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// Reads c3d/NAME. A file in neither corpus (or empty) is a test failure and gives a failed
/// outcome ("empty"), never a crash: callers ASSERT_TRUE(r.ok) before using the recording.
ReadOutcome readFile(const std::string& name) {
  const std::string path = c3dPath(name);
  std::vector<std::uint8_t> bytes;
  if (!path.empty()) bytes = load(path);
  if (bytes.empty()) {
    ADD_FAILURE() << "cannot read c3d/" << name;
    return readC3d(nullptr, 0);
  }
  return readC3d(bytes.data(), bytes.size());
}

std::size_t countMissing(const Trial& t) {
  std::size_t n = 0;
  for (int f = 0; f < t.frames; ++f)
    for (int m = 0; m < t.markers; ++m) n += !t.visible(f, m);
  return n;
}

bool hasNote(const Recording& r, const std::string& needle) {
  for (const auto& n : r.notes)
    if (n.find(needle) != std::string::npos) return true;
  return false;
}

/// Max |a - b| over samples visible in both; fails on different shapes or NaN patterns.
double maxDiff(const Trial& a, const Trial& b) {
  EXPECT_EQ(a.frames, b.frames);
  EXPECT_EQ(a.markers, b.markers);
  EXPECT_EQ(a.labels, b.labels);
  if (a.frames != b.frames || a.markers != b.markers) return INFINITY;
  double d = 0;
  std::size_t patternMismatch = 0;
  for (int f = 0; f < a.frames; ++f)
    for (int m = 0; m < a.markers; ++m) {
      if (a.visible(f, m) != b.visible(f, m)) {
        ++patternMismatch;
        continue;
      }
      if (a.visible(f, m)) d = std::max(d, (a.at(f, m) - b.at(f, m)).cwiseAbs().maxCoeff());
    }
  EXPECT_EQ(patternMismatch, 0u);
  return d;
}

std::vector<std::string> listDir(const std::string& dir) {
  std::vector<std::string> out;
  if (DIR* d = opendir(dir.c_str())) {
    while (dirent* e = readdir(d))
      if (e->d_name[0] != '.') out.push_back(e->d_name);
    closedir(d);
  }
  std::sort(out.begin(), out.end());
  return out;
}

struct Expected {
  const char* file;
  int frames, firstFrame;
  double rate;
  int markers, modelOutputs;
  std::size_t invalid;    // residual < 0, markers + model outputs (SOURCES.md "invalid pts")
  std::size_t nonFinite;  // ordinary residual but NaN coordinates (Python probe)
  const char* units;      // sourceUnits
  int events;
};

// frames/first/rate/points/invalid from SOURCES.md; markers vs model outputs and non-finite
// counts from POINT:ANGLES/FORCES/MOMENTS/POWERS and the Python probe.
const Expected kFiles[] = {
    {"BTS.c3d", 675, 1, 100, 22, 0, 7661, 0, "mm", 0},
    {"Dance.c3d", 499, 1, 65.0533447265625, 40, 0, 0, 0, "mm", 0},
    {"Eb015pi.c3d", 450, 1, 50, 26, 0, 226, 0, "mm", 3},
    {"Eb015pr.c3d", 450, 1, 50, 26, 0, 226, 0, "mm", 3},
    {"Eb015si.c3d", 450, 1, 50, 26, 0, 226, 0, "mm", 3},
    {"Eb015sr.c3d", 450, 1, 50, 26, 0, 226, 0, "mm", 3},
    {"Eb015vi.c3d", 450, 1, 50, 26, 0, 226, 0, "mm", 3},
    {"Eb015vr.c3d", 450, 1, 50, 26, 0, 226, 0, "mm", 3},
    {"FP_Type3.c3d", 2, 1166, 250, 34, 0, 0, 0, "mm", 0},
    {"MACsample.c3d", 180, 1, 60, 33, 0, 3565, 0, "mm", 0},
    {"Qualisys.c3d", 340, 705, 200, 55, 0, 0, 0, "mm", 7},
    {"TESTAPI.c3d", 450, 1, 50, 26, 0, 226, 0, "mm", 3},
    {"TESTBPI.c3d", 450, 1, 50, 26, 0, 226, 0, "mm", 3},
    {"TESTCPI.c3d", 450, 1, 50, 26, 0, 226, 0, "mm", 3},
    {"TESTDPI.c3d", 450, 1, 50, 26, 0, 226, 0, "mm", 3},
    {"Test_func_lhip.c3d", 489, 1, 12, 60, 0, 0, 5, "mm", 0},
    {"Test_func_lknee.c3d", 216, 1, 12, 60, 0, 0, 0, "mm", 0},
    {"Test_func_rhip.c3d", 525, 1, 12, 60, 0, 0, 8, "mm", 0},
    {"Test_func_rknee.c3d", 217, 1, 12, 60, 0, 0, 0, "mm", 0},
    {"admarche2.c3d", 159, 65, 50, 17, 0, 54, 0, "mm", 0},
    {"anatomical_posture.c3d", 122, 1, 12, 60, 0, 0, 1, "mm", 0},
    {"bad_parameter_section.c3d", 332, 1, 120, 45, 0, 6044, 0, "mm", 7},
    {"basketball.c3d", 34, 1, 25.000001907348633, 22, 0, 748, 0, "", 0},
    {"bigparlove.c3d", 323, 1, 200, 141, 64, 1152, 0, "mm", 0},
    {"dec_int.c3d", 89, 1, 50, 36, 0, 228, 0, "mm", 8},
    {"dec_real.c3d", 89, 1, 50, 36, 0, 228, 0, "mm", 9},
    {"duplicate_labels.c3d", 1050, 1, 100, 48, 0, 37199, 0, "mm", 0},
    {"dynamic.C3D", 296, 1, 100, 34, 0, 3572, 0, "", 0},
    {"golf.c3d", 137, 1, 200, 21, 0, 2877, 0, "", 0},
    {"kinematics_basket_sprint.c3d", 3678, 0, 120, 26, 0, 37068, 0, "m", 0},
    {"kinematics_racing_static.c3d", 700, 1, 69.9000015258789, 41, 0, 0, 5883, "m", 0},
    {"kyowadengyo.c3d", 152, 33, 60, 11, 0, 26, 0, "mm", 0},
    {"many_analogs.c3d", 710, 1, 100, 32, 0, 0, 0, "mm", 0},
    {"markers_analogs.c3d", 580, 1, 100, 51, 0, 305, 0, "mm", 0},
    {"pc_int.c3d", 89, 1, 50, 36, 0, 228, 0, "mm", 9},
    {"pc_real.c3d", 89, 1, 50, 36, 0, 228, 0, "mm", 9},
    {"phasespace_sample.c3d", 701, 1, 30, 40, 0, 1281, 0, "", 0},
    {"pyCGM2 lower limb CGM24 Walking01.c3d", 493, 63, 100, 108, 63, 7605, 2958, "mm", 18},
    {"right_hip.c3d", 1690, 18, 100, 73, 0, 0, 0, "mm", 0},
    {"right_knee.c3d", 922, 100, 100, 73, 0, 0, 0, "mm", 0},
    {"sgi_int.c3d", 89, 1, 50, 36, 0, 228, 0, "mm", 9},
    {"sgi_real.c3d", 89, 1, 50, 36, 0, 228, 0, "mm", 9},
    {"sub_labels.c3d", 333, 1, 60, 86, 28, 19753, 0, "mm", 8},
};

}  // namespace

namespace {

/// One file against its row of kFiles (SOURCES.md facts and the Python probe's counts).
void checkAgainstTable(const Expected& e) {
ReadOutcome r = readFile(e.file);
  ASSERT_TRUE(r.ok) << r.error.code << ": " << r.error.message;
  const Recording& rec = r.recording;
  const Trial& t = rec.trial;
  EXPECT_EQ(rec.format, "c3d");
  EXPECT_EQ(t.frames, e.frames);
  EXPECT_EQ(t.firstFrame, e.firstFrame);
  EXPECT_NEAR(t.rateHz, e.rate, 1e-9 * e.rate);
  EXPECT_EQ(t.markers, e.markers);
  EXPECT_EQ(rec.modelOutputs.markers, e.modelOutputs);
  EXPECT_EQ(rec.invalidSamples, e.invalid);
  EXPECT_EQ(rec.nonFiniteSamples, e.nonFinite);
  EXPECT_EQ(rec.sourceUnits, e.units);
  EXPECT_EQ(static_cast<int>(rec.events.size()), e.events);
  // shapes and invariants
  ASSERT_EQ(t.xyz.size(), static_cast<std::size_t>(t.frames) * t.markers * 3);
  ASSERT_EQ(t.labels.size(), static_cast<std::size_t>(t.markers));
  ASSERT_EQ(rec.residual.size(), static_cast<std::size_t>(t.frames) * t.markers);
  ASSERT_EQ(rec.modelOutputKinds.size(), static_cast<std::size_t>(rec.modelOutputs.markers));
  std::set<std::string> unique(t.labels.begin(), t.labels.end());
  unique.insert(rec.modelOutputs.labels.begin(), rec.modelOutputs.labels.end());
  EXPECT_EQ(unique.size(), t.labels.size() + rec.modelOutputs.labels.size()) << "labels not unique";
  for (const auto& l : t.labels) EXPECT_FALSE(l.empty());
  // NaN count over markers = residual-invalid + non-finite samples of the marker columns
  std::size_t missing = countMissing(t) + countMissing(rec.modelOutputs);
  EXPECT_EQ(missing, e.invalid + e.nonFinite);
  // missing samples are NaN in all three coordinates, residual -1
  for (std::size_t i = 0; i < rec.residual.size(); ++i) {
    bool nan = std::isnan(t.xyz[3 * i]);
    EXPECT_EQ(nan, std::isnan(t.xyz[3 * i + 1]) && std::isnan(t.xyz[3 * i + 2]));
    EXPECT_EQ(nan, rec.residual[i] < 0);
    if (nan != (rec.residual[i] < 0)) break;
  }
  if (std::string(e.units).empty()) {
    EXPECT_TRUE(hasNote(rec, "no POINT:UNITS; assumed millimetres"));
  }
}

bool isBundled(const std::string& name) { return jointfit_test::isFile(jointfit_test::bundledDir() + "/c3d/" + name); }

}  // namespace

TEST(C3dReader, EveryBundledFileMatchesSourcesTable) {
  std::set<std::string> tabled;
  int bundled = 0;
  for (const auto& e : kFiles) {
    tabled.insert(e.file);
    if (!isBundled(e.file)) continue;
    SCOPED_TRACE(e.file);
    ++bundled;
    checkAgainstTable(e);
  }
  EXPECT_EQ(bundled, 33);  // tests/data/c3d holds 34 files: these and C3DRotationExample
  EXPECT_EQ(tabled.size(), 43u);
  // every file in the folders (tests/data/c3d, and the extended corpus's when present) is in
  // the table (C3DRotationExample is refused, see below)
  for (const auto& f : jointfit_test::listData("c3d"))
    if (f != "C3DRotationExample.c3d") {
      EXPECT_TRUE(tabled.count(f)) << f << " is not in the table";
    }
}

TEST(C3dReader, EveryExtendedFileMatchesSourcesTable) {
  std::vector<std::string> extended;
  for (const auto& e : kFiles)
    if (!isBundled(e.file)) extended.push_back(std::string("c3d/") + e.file);
  EXPECT_EQ(extended.size(), 10u);
  const auto files = jointfit_test::findData(extended);
  for (const auto& e : kFiles)
    for (const auto& [rel, path] : files.found)
      if (rel == std::string("c3d/") + e.file) {
        SCOPED_TRACE(e.file);
        checkAgainstTable(e);
      }
  JOINTFIT_SKIP_IF_MISSING(files.missing);
}

TEST(C3dReader, ZeroPointFileIsRefusedAsNoMarkers) {
  // Theia3D markerless export: 340 frames of 4x4 segment poses in a ROTATION section, 0 points.
  ReadOutcome r = readFile("C3DRotationExample.c3d");
  ASSERT_FALSE(r.ok);
  EXPECT_EQ(r.error.code, "no-markers");
  EXPECT_NE(r.error.message.find("ROTATION"), std::string::npos) << r.error.message;
}

TEST(C3dReader, Sample01SixEncodingsDecodeToTheSamePoints) {
  ReadOutcome ref = readFile("Eb015pi.c3d");
  ASSERT_TRUE(ref.ok);
  for (const char* name : {"Eb015pr.c3d", "Eb015vi.c3d", "Eb015vr.c3d", "Eb015si.c3d", "Eb015sr.c3d"}) {
    SCOPED_TRACE(name);
    ReadOutcome r = readFile(name);
    ASSERT_TRUE(r.ok);
    EXPECT_LE(maxDiff(ref.recording.trial, r.recording.trial), 1e-3);
  }
  // Sample08: the same file with relocated blocks and zero parameter-header key bytes
  for (const char* name : {"TESTAPI.c3d", "TESTBPI.c3d", "TESTCPI.c3d", "TESTDPI.c3d"}) {
    SCOPED_TRACE(name);
    ReadOutcome r = readFile(name);
    ASSERT_TRUE(r.ok);
    EXPECT_EQ(maxDiff(ref.recording.trial, r.recording.trial), 0.0);
  }
}

TEST(C3dReader, Sample02SixEncodingsAgreeToOneRawCount) {
  ReadOutcome ref = readFile("pc_real.c3d");
  ASSERT_TRUE(ref.ok);
  for (const char* name : {"dec_real.c3d", "sgi_real.c3d"}) {
    SCOPED_TRACE(name);
    ReadOutcome r = readFile(name);
    ASSERT_TRUE(r.ok);
    EXPECT_LE(maxDiff(ref.recording.trial, r.recording.trial), 1e-3);
  }
  const double count = 0.28118187189102173;  // POINT:SCALE: one raw int16 count in mm
  for (const char* name : {"pc_int.c3d", "dec_int.c3d", "sgi_int.c3d"}) {
    SCOPED_TRACE(name);
    ReadOutcome r = readFile(name);
    ASSERT_TRUE(r.ok);
    EXPECT_LE(maxDiff(ref.recording.trial, r.recording.trial), count + 1e-6);
  }
  // SOURCES.md: the int variant differs from the float one by one count in 58 samples
  ReadOutcome pi = readFile("pc_int.c3d");
  ASSERT_TRUE(pi.ok);
  const Trial &a = pi.recording.trial, &b = ref.recording.trial;
  int differing = 0;
  for (int f = 0; f < a.frames; ++f)
    for (int m = 0; m < a.markers; ++m)
      if (a.visible(f, m) && (a.at(f, m) - b.at(f, m)).cwiseAbs().maxCoeff() > 1e-3) ++differing;
  EXPECT_EQ(differing, 58);
}

TEST(C3dReader, ViconFileMatchesEzc3dPublishedValues) {
  // pyomeca/ezc3d test/test_ezc3d.cpp, TEST(c3dFileIO, readViconC3D), on its Vicon.c3d, whose
  // header and parameters match markers_analogs.c3d (SOURCES.md). All three values were
  // reproduced by the independent Python decoding of markers_analogs.c3d.
  ReadOutcome r = readFile("markers_analogs.c3d");
  ASSERT_TRUE(r.ok);
  const Trial& t = r.recording.trial;
  EXPECT_FLOAT_EQ(static_cast<float>(t.at(0, 0).x()), 44.16278839111328f);
  EXPECT_FLOAT_EQ(static_cast<float>(t.at(t.frames - 1, 50).z()), 99.682586669921875f);
  double sum = 0;
  for (int f = 0; f < t.frames; ++f)
    for (int m = 0; m < t.markers; ++m)
      if (t.visible(f, m)) sum += t.at(f, m).sum();
  EXPECT_NEAR(sum, 42506014.918278672, 1e-6);
  EXPECT_EQ(r.recording.analogChannels, 38);
  EXPECT_EQ(r.recording.analogRateHz, 2000);
  EXPECT_EQ(r.recording.subjects, (std::vector<std::string>{"boite", "Daphnee"}));
  EXPECT_EQ(t.labels[0], "boite:gauche_ext");
}

TEST(C3dReader, RacingStaticMatchesKineticsToolkitMean) {
  // kineticstoolkit tests/test_files.py::test_read_c3d asserts
  // markers.data["ForearmL1"].mean() == 0.14476261166589602 over its N x 4 homogeneous array in
  // metres (x, y, z, 1). So the mean of x, y, z is (4 * 0.14476261166589602 - 1) / 3 m, which the
  // Python decoding reproduced (-0.14031651777880533 m); POINT:UNITS "m" => x 1000.
  ReadOutcome r = readFile("kinematics_racing_static.c3d");
  ASSERT_TRUE(r.ok);
  const Trial& t = r.recording.trial;
  int m = t.find("ForearmL1");
  ASSERT_GE(m, 0);
  double sum = 0;
  for (int f = 0; f < t.frames; ++f) {
    ASSERT_TRUE(t.visible(f, m));
    sum += t.at(f, m).sum();
  }
  double meanMm = sum / (3.0 * t.frames);
  EXPECT_NEAR((meanMm / 1000.0 * 3.0 + 1.0) / 4.0, 0.14476261166589602, 1e-12);
  EXPECT_NEAR(t.at(0, m).x(), -790.3810143470764, 1e-9);
  EXPECT_EQ(r.recording.sourceUnits, "m");
}

TEST(C3dReader, ResidualAndCameraMaskComeFromTheFourthWord) {
  // Eb015pi frame 0, point RFT1: raw words (2983, 2722, 449, 15888); 15888 = 0x3E10
  ReadOutcome r = readFile("Eb015pi.c3d");
  ASSERT_TRUE(r.ok);
  const Recording& rec = r.recording;
  const double scale = 0.0833333358168602;
  EXPECT_NEAR(rec.trial.at(0, 0).x(), 2983 * scale, 1e-9);
  EXPECT_NEAR(rec.trial.at(0, 0).z(), 449 * scale, 1e-9);
  EXPECT_NEAR(rec.residual[0], 0x10 * scale, 1e-6);
  EXPECT_EQ(rec.cameraMask[0], 0x3E);
  // point 3 (LFT1) is (0, 0, 0, -1) in frame 0: invalid
  EXPECT_FALSE(rec.trial.visible(0, 3));
  EXPECT_EQ(rec.residual[3], -1.0f);
}

TEST(C3dReader, HeaderEventsGetFileFrameNumbers) {
  // time 0 s is file frame 1: frame = round(t * rate) + 1
  ReadOutcome r = readFile("Eb015pi.c3d");
  ASSERT_TRUE(r.ok);
  const auto& ev = r.recording.events;
  ASSERT_EQ(ev.size(), 3u);
  EXPECT_EQ(ev[0].label, "RIC");
  EXPECT_NEAR(ev[0].timeS, 2.72, 1e-6);
  EXPECT_EQ(ev[0].frame, 137);
  EXPECT_EQ(ev[1].label, "RHS");
  EXPECT_EQ(ev[1].frame, 271);
  EXPECT_EQ(ev[2].label, "RTO");
  EXPECT_EQ(ev[2].frame, 367);
  // the DEC int Sample02 file has 8 header events, the others 9 (SOURCES.md)
  EXPECT_EQ(readFile("dec_int.c3d").recording.events.size(), 8u);
  ReadOutcome pc = readFile("pc_real.c3d");
  ASSERT_TRUE(pc.ok);
  ASSERT_FALSE(pc.recording.events.empty());
  EXPECT_EQ(pc.recording.events.back().label, "EOF");
  EXPECT_EQ(pc.recording.events.back().frame, 89);  // 1.76 s x 50 Hz + 1
}

TEST(C3dReader, ParameterEventsUseTimesLabelsAndContexts) {
  JOINTFIT_REQUIRE_DATA(pycgm, "c3d/pyCGM2 lower limb CGM24 Walking01.c3d");
  ReadOutcome r = readFile("pyCGM2 lower limb CGM24 Walking01.c3d");
  ASSERT_TRUE(r.ok);
  const auto& ev = r.recording.events;
  ASSERT_EQ(ev.size(), 18u);
  EXPECT_EQ(ev[0].label, "Foot Strike");
  EXPECT_EQ(ev[0].context, "Left");
  EXPECT_NEAR(ev[0].timeS, 2.732, 1e-6);
  EXPECT_EQ(ev[0].frame, 274);  // inside the trial's 63..555
  EXPECT_EQ(ev[17].label, "Left-FP");
}

TEST(C3dReader, QualisysEventTimesAreMinuteSecondPairs) {
  JOINTFIT_REQUIRE_DATA(qualisys, "c3d/Qualisys.c3d");
  // Qualisys: EVENT:TIMES as (minutes, seconds) pairs, no contexts; first frame 705
  ReadOutcome q = readFile("Qualisys.c3d");
  ASSERT_EQ(q.recording.events.size(), 7u);
  EXPECT_EQ(q.recording.events[0].label, "LHS");
  EXPECT_EQ(q.recording.events[0].context, "");
  EXPECT_EQ(q.recording.events[0].frame, 719);  // 3.59 s x 200 Hz + 1
}

TEST(C3dReader, ModelOutputsAreKeptApartFromMarkers) {
  JOINTFIT_REQUIRE_DATA(pycgm, "c3d/pyCGM2 lower limb CGM24 Walking01.c3d");
  JOINTFIT_REQUIRE_DATA(subLabels, "c3d/sub_labels.c3d");
  ReadOutcome r = readFile("pyCGM2 lower limb CGM24 Walking01.c3d");
  ASSERT_TRUE(r.ok);
  const Recording& rec = r.recording;
  std::map<std::string, int> kinds;
  for (const auto& k : rec.modelOutputKinds) ++kinds[k];
  EXPECT_EQ(kinds["angle"], 24);
  EXPECT_EQ(kinds["force"], 14);
  EXPECT_EQ(kinds["moment"], 13);
  EXPECT_EQ(kinds["power"], 12);
  EXPECT_EQ(rec.trial.find("LHipAngles"), -1);
  int m = rec.modelOutputs.find("LHipAngles");
  ASSERT_GE(m, 0);
  EXPECT_EQ(rec.modelOutputKinds[m], "angle");
  EXPECT_EQ(rec.modelOutputs.frames, rec.trial.frames);
  EXPECT_GE(rec.trial.find("LASI"), 0);
  EXPECT_GE(rec.trial.find("LHJC_CGM_2.4"), 0);  // modelled markers are positions: markers
  // sub_labels: subject-prefixed lists, two subjects but only "Matt:" prefixes
  ReadOutcome s = readFile("sub_labels.c3d");
  ASSERT_TRUE(s.ok);
  EXPECT_EQ(s.recording.subjects, std::vector<std::string>{"Matt"});
  EXPECT_GE(s.recording.modelOutputs.find("Matt:LHipAngles"), 0);
  EXPECT_GE(s.recording.trial.find("Matt:C7"), 0);
}

TEST(C3dReader, DuplicateLabelsGetSuffixesAndANote) {
  ReadOutcome r = readFile("MACsample.c3d");
  ASSERT_TRUE(r.ok);
  const Trial& t = r.recording.trial;
  EXPECT_EQ(t.labels[2], "RTHI");
  EXPECT_EQ(t.labels[3], "RTHI_2");
  EXPECT_EQ(t.labels[4], "RTHI_3");
  EXPECT_TRUE(hasNote(r.recording, "12 duplicate point label(s)"));
  // MACsample's POINT:SCALE (0.0215) disagrees with the header (0.0551); the header gives a
  // 1.5 m shoulder height at frame 50 (raw z 26949), the parameter would give 0.58 m.
  EXPECT_TRUE(hasNote(r.recording, "POINT:SCALE 0.0215412 differs from the header scale 0.0551136"));
  EXPECT_NEAR(t.at(50, 0).z(), 26949 * 0.05511363968253136, 1e-6);
  EXPECT_TRUE(hasNote(readFile("duplicate_labels.c3d").recording, "26 duplicate point label(s)"));
}

TEST(C3dReader, FileQuirksAreReadWithNotes) {
  // Dance (c3d.org Sample13): POINT:FRAMES 500 but 499 frames stored, rate 65.05 Hz
  ReadOutcome dance = readFile("Dance.c3d");
  ASSERT_TRUE(dance.ok);
  EXPECT_TRUE(hasNote(dance.recording, "POINT:FRAMES says 500 but the file holds 499 frames; read 499"));
  // kyowadengyo (Sample27): POINT:USED 12, header 11, data sized for 11
  ReadOutcome kyowa = readFile("kyowadengyo.c3d");
  ASSERT_TRUE(kyowa.ok);
  EXPECT_TRUE(hasNote(kyowa.recording, "POINT:USED says 12 points but the header says 11"));
  // bad_parameter_section (Sample18): a group record with next-offset -1 ends the walk; what was
  // read before it suffices; its corrupt EVENT group has no TIMES, so the header's 7 events
  ReadOutcome bad = readFile("bad_parameter_section.c3d");
  ASSERT_TRUE(bad.ok);
  EXPECT_TRUE(hasNote(bad.recording, "next-offset -1"));
  EXPECT_TRUE(hasNote(bad.recording, "EVENT:USED is 6 but there is no EVENT:TIMES"));
  EXPECT_EQ(bad.recording.events.front().label, "LHS");
  // basketball/golf (Sample16): every residual -1 -> all NaN; no POINT:UNITS -> mm with a note
  // (c3d.org's readme says SIMI wrote metres; with no valid sample the unit changes nothing)
  for (const char* name : {"basketball.c3d", "golf.c3d"}) {
    ReadOutcome r = readFile(name);
    ASSERT_TRUE(r.ok);
    EXPECT_EQ(countMissing(r.recording.trial),
              static_cast<std::size_t>(r.recording.trial.frames) * r.recording.trial.markers);
    EXPECT_TRUE(hasNote(r.recording, "every sample has a negative residual"));
  }
  // Test_func_rhip: RKNEM stored as NaN with an ordinary residual in 8 frames
  ReadOutcome rhip = readFile("Test_func_rhip.c3d");
  ASSERT_TRUE(rhip.ok);
  int m = rhip.recording.trial.find("RKNEM");
  ASSERT_GE(m, 0);
  for (int f : {267, 285, 415, 439, 440, 443, 458, 464}) EXPECT_FALSE(rhip.recording.trial.visible(f, m)) << f;
  EXPECT_TRUE(rhip.recording.trial.visible(266, m));
  EXPECT_TRUE(hasNote(rhip.recording, "TRIAL:ACTUAL_START_FIELD..ACTUAL_END_FIELD (1..5248)"));
}

TEST(C3dReader, PhasespaceWithoutPointParametersUsesTheHeader) {
  JOINTFIT_REQUIRE_DATA(path, "c3d/phasespace_sample.c3d");
  // phasespace (Sample20): no POINT:USED/LABELS/RATE/UNITS -> header counts, M001.. labels
  ReadOutcome ps = readFile("phasespace_sample.c3d");
  ASSERT_TRUE(ps.ok);
  ASSERT_EQ(ps.recording.trial.labels.size(), 40u);
  EXPECT_EQ(ps.recording.trial.labels[0], "M001");
  EXPECT_EQ(ps.recording.trial.labels[39], "M040");
  EXPECT_TRUE(hasNote(ps.recording, "no POINT:RATE; used the header rate 30 Hz"));
}

TEST(C3dReader, ManyAnalogsLabelContinuationsSizeTheFrame) {
  JOINTFIT_REQUIRE_DATA(path, "c3d/many_analogs.c3d");
  // many_analogs: 922 channels over ANALOG:LABELS..LABELS4 size the frame stride
  ReadOutcome ma = readFile("many_analogs.c3d");
  ASSERT_TRUE(ma.ok);
  EXPECT_EQ(ma.recording.analogChannels, 922);
}

TEST(C3dReader, BasketSprintFirstFrameZeroAndSixSubjects) {
  JOINTFIT_REQUIRE_DATA(path, "c3d/kinematics_basket_sprint.c3d");
  // kinematics_basket_sprint: header first frame 0, units "m   "
  ReadOutcome bs = readFile("kinematics_basket_sprint.c3d");
  ASSERT_TRUE(bs.ok);
  EXPECT_EQ(bs.recording.subjects.size(), 6u);
}

// ---- synthetic files (writeC3d) ------------------------------------------------------------

namespace {

Trial synthTrial(int frames, int markers, int firstFrame = 1, double rate = 100) {
  Trial t;
  t.frames = frames;
  t.markers = markers;
  t.rateHz = rate;
  t.firstFrame = firstFrame;
  for (int m = 0; m < markers; ++m) t.labels.push_back("P" + std::to_string(m + 1));
  t.xyz.resize(static_cast<std::size_t>(frames) * markers * 3);
  for (int f = 0; f < frames; ++f)
    for (int m = 0; m < markers; ++m)
      for (int k = 0; k < 3; ++k)
        t.xyz[(static_cast<std::size_t>(f) * markers + m) * 3 + k] = 100.0 * m + 10.0 * k + 0.5 * (f % 97) - 20.0;
  if (frames > 3 && markers > 1)
    for (int k = 0; k < 3; ++k) t.xyz[(3 * static_cast<std::size_t>(markers) + 1) * 3 + k] = NAN;
  return t;
}

std::size_t findParam(const std::vector<std::uint8_t>& c3d, const std::string& name, int groupId) {
  for (std::size_t i = 512; i + name.size() + 2 < c3d.size() && i < 4096; ++i)
    if (c3d[i] == name.size() && c3d[i + 1] == groupId && std::memcmp(&c3d[i + 2], name.data(), name.size()) == 0)
      return i;
  return 0;
}

void putFloatLE(std::vector<std::uint8_t>& b, std::size_t off, float v) { std::memcpy(&b[off], &v, 4); }

}  // namespace

TEST(C3dReader, WrittenFilesReadBackInEveryEncoding) {
  Trial t = synthTrial(40, 5, 7, 120);
  for (int proc : {84, 85, 86})
    for (bool isFloat : {true, false}) {
      SCOPED_TRACE(std::to_string(proc) + (isFloat ? " float" : " int"));
      C3dWriteOptions o;
      o.processor = proc;
      o.floatStorage = isFloat;
      o.intScale = 0.05;
      o.analogChannels = 3;
      o.analogSamplesPerFrame = 4;
      auto bytes = writeC3d(t, o);
      ReadOutcome r = readC3d(bytes.data(), bytes.size());
      ASSERT_TRUE(r.ok) << r.error.message;
      EXPECT_EQ(r.recording.trial.firstFrame, 7);
      EXPECT_EQ(r.recording.trial.rateHz, 120);
      EXPECT_EQ(r.recording.analogChannels, 3);
      EXPECT_EQ(r.recording.analogRateHz, 480);
      EXPECT_LE(maxDiff(t, r.recording.trial), isFloat ? 1e-4 : 0.025 + 1e-9);
      EXPECT_TRUE(r.recording.notes.empty()) << r.recording.notes[0];
    }
}

TEST(C3dReader, MoreThan255PointsUseLabels2) {
  Trial t = synthTrial(3, 300);
  auto bytes = writeC3d(t);
  ASSERT_GT(findParam(bytes, "LABELS2", 1), 0u);
  ReadOutcome r = readC3d(bytes.data(), bytes.size());
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.recording.trial.markers, 300);
  EXPECT_EQ(r.recording.trial.labels[255], "P256");
  EXPECT_EQ(r.recording.trial.labels[299], "P300");
}

TEST(C3dReader, MoreThan65535FramesUseLongFramesAndTrialFields) {
  Trial t = synthTrial(70000, 1, 1, 1000);
  auto bytes = writeC3d(t);
  ReadOutcome r = readC3d(bytes.data(), bytes.size());
  ASSERT_TRUE(r.ok) << r.error.message;
  EXPECT_EQ(r.recording.trial.frames, 70000);
  EXPECT_EQ(r.recording.trial.at(69999, 0).x(), t.at(69999, 0).x());
  // the same file cut in the data: read what is present, with a note
  std::vector<std::uint8_t> cut(bytes.begin(), bytes.end() - 16 * 1000 - 5);
  ReadOutcome c = readC3d(cut.data(), cut.size());
  ASSERT_TRUE(c.ok);
  EXPECT_EQ(c.recording.trial.frames, 68999);
  EXPECT_TRUE(hasNote(c.recording, "POINT:FRAMES says 70000 but the file holds 68999 frames; read 68999"));
}

// ---- hostile inputs --------------------------------------------------------------------------

TEST(C3dReader, EmptyAndTinyInputsGiveSpecificErrors) {
  ReadOutcome r0 = readC3d(nullptr, 0);
  EXPECT_FALSE(r0.ok);
  EXPECT_EQ(r0.error.code, "empty");
  std::uint8_t one = 0x02;
  ReadOutcome r1 = readC3d(&one, 1);
  EXPECT_EQ(r1.error.code, "truncated");
  std::uint8_t two[2] = {0x02, 0x51};
  EXPECT_EQ(readC3d(two, 2).error.code, "not-c3d");
  std::uint8_t key[2] = {0x02, 0x50};
  EXPECT_EQ(readC3d(key, 2).error.code, "truncated");
}

namespace {

/// Cuts an Intel float file at every 97th byte before its data and at every 9701st inside it:
/// before the data every cut is "truncated"; inside it the complete frames present are read,
/// with a note. The data start and the frame stride come from the header (words 1, 2, 9).
/// Returns the number of cuts.
int checkTruncations(const std::vector<std::uint8_t>& bytes) {
  const auto word = [&](int w) { return static_cast<std::size_t>(bytes[2 * w] | (bytes[2 * w + 1] << 8)); };
  const std::size_t dataStart = (word(8) - 1) * 512;                     // header word 9
  const std::size_t stride = 4 * (word(1) * 4 + word(2));                // float: 4 words per point
  int n = 0;
  for (std::size_t len = 0; len < dataStart; len += 97, ++n) {
    std::vector<std::uint8_t> part(bytes.begin(), bytes.begin() + static_cast<long>(len));
    ReadOutcome r = readC3d(part.data(), part.size());
    EXPECT_FALSE(r.ok) << len;
    if (r.ok) return n;
    EXPECT_EQ(r.error.code, len == 0 ? "empty" : "truncated") << len << ": " << r.error.message;
    EXPECT_FALSE(r.error.message.empty());
  }
  for (std::size_t len = dataStart + 1; len < bytes.size(); len += 9701, ++n) {
    std::vector<std::uint8_t> part(bytes.begin(), bytes.begin() + static_cast<long>(len));
    ReadOutcome r = readC3d(part.data(), part.size());
    if (len - dataStart < stride) {
      EXPECT_EQ(r.error.code, "truncated");
      continue;
    }
    EXPECT_TRUE(r.ok) << len << ": " << r.error.message;
    if (!r.ok) return n;
    EXPECT_EQ(static_cast<std::size_t>(r.recording.trial.frames), (len - dataStart) / stride);
    EXPECT_TRUE(hasNote(r.recording, "but the file holds"));
  }
  return n;
}

}  // namespace

TEST(C3dReader, TruncationsAtEvery97thByteFailFastWithTruncated) {
  JOINTFIT_REQUIRE_DATA(path, "c3d/pyCGM2 lower limb CGM24 Walking01.c3d");
  std::vector<std::uint8_t> bytes;
  ASSERT_NO_FATAL_FAILURE(jointfit_test::loadBytesOrFail(path, &bytes));
  // header word 9 = block 65; 171 points and 60 analog values a frame
  ASSERT_EQ(bytes[16], 65);
  ASSERT_EQ(bytes[2], 171);
  ASSERT_EQ(bytes[4], 60);
  auto t0 = std::chrono::steady_clock::now();
  const int n = checkTruncations(bytes);
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GT(n, 300);
  EXPECT_LT(seconds, 30.0);  // a guard against a hang or a scan per cut, not a speed target (benchmarks)
}

TEST(C3dReader, TruncationsOfABundledFloatFileFailFastWithTruncated) {
  // Eb015pr (Intel float): data at block 11, 26 points and 64 analog values a frame
  std::vector<std::uint8_t> bytes;
  ASSERT_NO_FATAL_FAILURE(jointfit_test::loadBytesOrFail(c3dPath("Eb015pr.c3d"), &bytes));
  ASSERT_EQ(bytes[16], 11);
  ASSERT_EQ(bytes[2], 26);
  ASSERT_EQ(bytes[4], 64);
  auto t0 = std::chrono::steady_clock::now();
  const int n = checkTruncations(bytes);
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(n, 53 + 32);  // ceil(5120 / 97) cuts before the data, ceil((307712 - 5121) / 9701) in it
  EXPECT_LT(seconds, 30.0);  // a guard against a hang or a scan per cut, not a speed target (benchmarks)
}

TEST(C3dReader, RandomBytesNeverCrash) {
  std::mt19937 rng(20240607);
  const std::set<std::string> codes = {"empty", "truncated", "not-c3d", "bad-header", "bad-parameter", "too-large", "no-markers"};
  for (int i = 0; i < 300; ++i) {
    std::vector<std::uint8_t> b(rng() % 3000);
    for (auto& x : b) x = static_cast<std::uint8_t>(rng());
    if (i % 2 && b.size() > 600) {  // make it look like a C3D to reach the deeper code
      b[0] = 2;
      b[1] = 0x50;
      b[512 + 3] = static_cast<std::uint8_t>(84 + i % 3);
    }
    ReadOutcome r = readC3d(b.data(), b.size());
    if (!r.ok) {
      EXPECT_TRUE(codes.count(r.error.code)) << r.error.code;
    }
  }
  // mutations of a real file
  std::vector<std::uint8_t> base;
  ASSERT_NO_FATAL_FAILURE(jointfit_test::loadBytesOrFail(c3dPath("Eb015pi.c3d"), &base));
  ASSERT_GT(base.size(), 5120u);
  for (int i = 0; i < 200; ++i) {
    auto b = base;
    for (int k = 0; k < 8; ++k) b[rng() % 5120] = static_cast<std::uint8_t>(rng());
    ReadOutcome r = readC3d(b.data(), b.size());
    if (!r.ok) {
      EXPECT_TRUE(codes.count(r.error.code)) << r.error.code;
    }
  }
}

TEST(C3dReader, HeaderClaimingTwoToThe31FramesReadsTheFramesPresent) {
  Trial t = synthTrial(10, 2);
  auto bytes = writeC3d(t);
  std::size_t p = findParam(bytes, "FRAMES", 1);
  ASSERT_GT(p, 0u);
  // rewrite POINT:FRAMES as a float 2^31 (type 4 at +2+6+2, value at +2+6+4; int16 had 2 bytes,
  // so use LONG_FRAMES semantics via a LONG_FRAMES-sized record is not possible in place): set
  // the header last frame to 65535 and TRIAL:ACTUAL_END_FIELD to 2^31 instead.
  std::size_t e = findParam(bytes, "ACTUAL_END_FIELD", 3);
  ASSERT_GT(e, 0u);
  std::size_t v = e + 2 + 16 + 2 + 1 + 1 + 1;  // name len, id, name, next, type, ndims, dim
  bytes[v] = 0;
  bytes[v + 1] = 0;
  bytes[v + 2] = 0;
  bytes[v + 3] = 0x80;  // high word 0x8000 -> 2^31
  bytes[8] = 0xff;
  bytes[9] = 0xff;  // header last frame 65535
  bytes[p + 2 + 6 + 2 + 2] = 0xff;
  bytes[p + 2 + 6 + 2 + 3] = 0xff;  // POINT:FRAMES 65535 (saturated)
  auto t0 = std::chrono::steady_clock::now();
  ReadOutcome r = readC3d(bytes.data(), bytes.size());
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 0.1);
  ASSERT_TRUE(r.ok) << r.error.message;
  EXPECT_EQ(r.recording.trial.frames, 10);
  EXPECT_TRUE(hasNote(r.recording, "TRIAL:ACTUAL_START/END_FIELD says 2147483648 but the file holds 10 frames"));
}

TEST(C3dReader, LongFramesFloatBeyondTheFileIsClamped) {
  Trial t = synthTrial(70000, 1);
  auto bytes = writeC3d(t);
  std::size_t p = findParam(bytes, "LONG_FRAMES", 1);
  ASSERT_GT(p, 0u);
  putFloatLE(bytes, p + 2 + 11 + 2 + 2, 2147483648.0f);
  ReadOutcome r = readC3d(bytes.data(), bytes.size());
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.recording.trial.frames, 70000);
  EXPECT_TRUE(hasNote(r.recording, "POINT:LONG_FRAMES says 2147483648 but the file holds 70000 frames"));
}

TEST(C3dReader, ParameterSectionPastTheEndIsTruncated) {
  auto bytes = writeC3d(synthTrial(5, 2));
  bytes[0] = 200;  // parameters at block 200, byte 101888
  ReadOutcome r = readC3d(bytes.data(), bytes.size());
  ASSERT_FALSE(r.ok);
  EXPECT_EQ(r.error.code, "truncated");
  EXPECT_NE(r.error.message.find("block 200 (byte 101888)"), std::string::npos) << r.error.message;
  bytes[0] = 0;
  EXPECT_EQ(readC3d(bytes.data(), bytes.size()).error.code, "bad-header");
  bytes[0] = 2;
  bytes[512 + 3] = 83;
  ReadOutcome p = readC3d(bytes.data(), bytes.size());
  EXPECT_EQ(p.error.code, "bad-header");
  EXPECT_NE(p.error.message.find("processor type byte 83"), std::string::npos);
}

TEST(C3dReader, BackwardOrZeroNextOffsetsEndTheParameterWalk) {
  auto base = writeC3d(synthTrial(5, 2));
  // the first record is the POINT group; point its next-offset back at itself (a loop)
  std::size_t first = 516;
  ASSERT_EQ(base[first + 1], 0xff);  // group id -1
  for (int next : {-5, -1, 0}) {
    auto b = base;
    std::int16_t v = static_cast<std::int16_t>(next);
    std::memcpy(&b[first + 2 + 5], &v, 2);
    auto t0 = std::chrono::steady_clock::now();
    ReadOutcome r = readC3d(b.data(), b.size());
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 0.1);
    // no parameters left: header counts, M### labels, notes; still a valid read
    ASSERT_TRUE(r.ok) << r.error.message;
    EXPECT_EQ(r.recording.trial.labels[0], "M001");
    if (next < 0) {
      EXPECT_TRUE(hasNote(r.recording, "next-offset " + std::to_string(next))) << next;
    }
  }
}

TEST(C3dReader, HugePointUsedIsCheckedAgainstTheBytes) {
  auto bytes = writeC3d(synthTrial(5, 2));
  std::size_t p = findParam(bytes, "USED", 1);
  ASSERT_GT(p, 0u);
  bytes[p + 2 + 4 + 2 + 2] = 0xff;
  bytes[p + 2 + 4 + 2 + 3] = 0xff;  // POINT:USED 65535
  ReadOutcome r = readC3d(bytes.data(), bytes.size());
  ASSERT_TRUE(r.ok);  // the header's 2 points fit, USED does not
  EXPECT_EQ(r.recording.trial.markers, 2);
  EXPECT_TRUE(hasNote(r.recording, "POINT:USED says 65535 points but the header says 2"));
  bytes[2] = 0xff;
  bytes[3] = 0xff;  // header too
  ReadOutcome h = readC3d(bytes.data(), bytes.size());
  ASSERT_FALSE(h.ok);
  EXPECT_EQ(h.error.code, "truncated");
  EXPECT_NE(h.error.message.find("not even one frame"), std::string::npos) << h.error.message;
}

TEST(C3dReader, HugeLabelDimensionsAreBoundedByTheSection) {
  auto bytes = writeC3d(synthTrial(5, 2));
  std::size_t p = findParam(bytes, "LABELS", 1);
  ASSERT_GT(p, 0u);
  bytes[p + 2 + 6 + 2 + 2] = 255;  // width
  bytes[p + 2 + 6 + 2 + 3] = 255;  // count: 65025 bytes, past the section
  ReadOutcome r = readC3d(bytes.data(), bytes.size());
  ASSERT_TRUE(r.ok);
  EXPECT_TRUE(hasNote(r.recording, "parameter LABELS"));
  EXPECT_EQ(r.recording.trial.labels[0], "M001");
}

TEST(C3dReader, NonFiniteFloatsInDataAreMissing) {
  Trial t = synthTrial(6, 3);
  auto bytes = writeC3d(t);
  std::size_t data = (static_cast<std::size_t>(bytes[16] | (bytes[17] << 8)) - 1) * 512;
  putFloatLE(bytes, data + 0, NAN);                  // frame 0, point 0, x
  putFloatLE(bytes, data + 16 + 8, INFINITY);        // frame 0, point 1, z
  putFloatLE(bytes, data + 48 + 32 + 4, -INFINITY);  // frame 1, point 2, y
  putFloatLE(bytes, data + 48 + 12, NAN);            // frame 1, point 0, residual word NaN
  ReadOutcome r = readC3d(bytes.data(), bytes.size());
  ASSERT_TRUE(r.ok);
  const Trial& o = r.recording.trial;
  EXPECT_FALSE(o.visible(0, 0));
  EXPECT_FALSE(o.visible(0, 1));
  EXPECT_FALSE(o.visible(1, 2));
  EXPECT_FALSE(o.visible(1, 0));
  EXPECT_TRUE(o.visible(0, 2));
  EXPECT_EQ(r.recording.nonFiniteSamples, 3u);
  EXPECT_TRUE(hasNote(r.recording, "3 samples have non-finite coordinates"));
}

TEST(C3dReader, ProgressIsReportedAtMostAbout100Times) {
  // duplicate_labels: 1050 frames, enough for every percent to be a distinct frame
  std::vector<std::uint8_t> bytes;
  ASSERT_NO_FATAL_FAILURE(jointfit_test::loadBytesOrFail(c3dPath("duplicate_labels.c3d"), &bytes));
  int calls = 0;
  double last = -1;
  bool monotone = true;
  ReadOutcome r = readC3d(bytes.data(), bytes.size(), [&](double f) {
    ++calls;
    monotone = monotone && f >= last;
    last = f;
  });
  ASSERT_TRUE(r.ok);
  EXPECT_LE(calls, 102);
  EXPECT_GE(calls, 10);
  EXPECT_TRUE(monotone);
  EXPECT_EQ(last, 1.0);
}

namespace {

/// `bytes` (a C3D whose parameter-header bytes 0-1 are 0, so only the processor byte and the
/// header key identify it) is found by content under a text name.
void expectDetectedByContent(const std::vector<std::uint8_t>& bytes) {
  ASSERT_GT(bytes.size(), 515u);
  ASSERT_EQ(bytes[512 * (bytes[0] - 1)], 0);
  ASSERT_EQ(bytes[512 * (bytes[0] - 1) + 1], 0);
  EXPECT_TRUE(looksLikeC3d(bytes.data(), bytes.size()));
  ReadOutcome r = readAny(bytes.data(), bytes.size(), "renamed.txt");
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.recording.format, "c3d");
}

}  // namespace

TEST(C3dReader, ReadAnyDetectsC3dByContentNotName) {
  std::vector<std::uint8_t> bytes;
  ASSERT_NO_FATAL_FAILURE(jointfit_test::loadBytesOrFail(c3dPath("TESTAPI.c3d"), &bytes));  // c3d.org Sample08
  expectDetectedByContent(bytes);
  const char text[] = "SPINE_X,SPINE_Y,SPINE_Z\n1,2,3\n";
  EXPECT_FALSE(looksLikeC3d(reinterpret_cast<const std::uint8_t*>(text), sizeof text - 1));
  ReadOutcome t = readAny(reinterpret_cast<const std::uint8_t*>(text), sizeof text - 1, "looks.c3d");
  ASSERT_TRUE(t.ok) << t.error.message;
  EXPECT_EQ(t.recording.format, "csv");
}

TEST(C3dReader, ReadAnyDetectsQualisysC3dByContent) {
  JOINTFIT_REQUIRE_DATA(path, "c3d/Qualisys.c3d");
  std::vector<std::uint8_t> bytes;
  ASSERT_NO_FATAL_FAILURE(jointfit_test::loadBytesOrFail(path, &bytes));
  expectDetectedByContent(bytes);
}

TEST(C3dReader, FloatCountsAreClampedBeforeUse) {
  // Same class as the text readers' fuzz finding (double -> size_t casts of header counts):
  // POINT:USED stored as a float 1e30. Rename POINT:USED away and POINT:RATE (a float) to USED.
  auto bytes = writeC3d(synthTrial(5, 2));
  std::size_t u = findParam(bytes, "USED", 1), r = findParam(bytes, "RATE", 1);
  ASSERT_GT(u, 0u);
  ASSERT_GT(r, 0u);
  bytes[u + 2 + 3] = 'X';
  std::memcpy(&bytes[r + 2], "USED", 4);
  putFloatLE(bytes, r + 2 + 4 + 2 + 2, 1e30f);
  ReadOutcome out = readC3d(bytes.data(), bytes.size());
  ASSERT_TRUE(out.ok) << out.error.message;
  EXPECT_EQ(out.recording.trial.markers, 2);
  EXPECT_TRUE(hasNote(out.recording, "POINT:USED says 2000000000 points but the header says 2"));
}

TEST(C3dReader, CommittedFuzzCorpusKeepsTheFuzzProperties) {
  // the properties tests/fuzz/c3d_fuzz.cpp checks, over the committed seed corpus
  const std::string dir = std::string(JOINTFIT_SOURCE_DIR) + "/tests/fuzz/corpus/c3d";
  int n = 0, ok = 0;
  for (const auto& name : listDir(dir)) {
    SCOPED_TRACE(name);
    auto bytes = load(dir + "/" + name);
    ReadOutcome r = readC3d(bytes.data(), bytes.size());
    ++n;
    if (!r.ok) {
      EXPECT_NE(r.error.code, "internal");
      continue;
    }
    ++ok;
    const Trial& t = r.recording.trial;
    std::set<std::string> unique(t.labels.begin(), t.labels.end());
    EXPECT_EQ(unique.size(), t.labels.size());
    auto written = writeC3d(t);
    ReadOutcome back = readC3d(written.data(), written.size());
    ASSERT_TRUE(back.ok) << back.error.message;
    EXPECT_EQ(back.recording.trial.frames, t.frames);
    EXPECT_EQ(back.recording.trial.markers, t.markers);
  }
  EXPECT_GE(n, 20);
  EXPECT_GE(ok, 20);
}

TEST(C3dReader, SyntheticFuzzSeedsCarryTheQuirksTheyStandFor) {
  // scripts/make-fuzz-seeds.mjs writes these in place of excerpts of GPL files (SOURCES.md)
  const std::string dir = std::string(JOINTFIT_SOURCE_DIR) + "/tests/fuzz/corpus/c3d/";
  std::vector<std::uint8_t> q;
  ASSERT_NO_FATAL_FAILURE(jointfit_test::loadBytesOrFail(dir + "synth_qualisys_params.c3d", &q));
  ASSERT_EQ(q[512], 0);  // Qualisys: parameter-section bytes 0-1 are 0
  ASSERT_EQ(q[513], 0);
  EXPECT_TRUE(looksLikeC3d(q.data(), q.size()));
  ReadOutcome r = readC3d(q.data(), q.size());
  ASSERT_TRUE(r.ok) << r.error.message;
  EXPECT_EQ(r.recording.trial.firstFrame, 705);
  EXPECT_EQ(r.recording.trial.frames, 6);
  EXPECT_EQ(r.recording.trial.labels, (std::vector<std::string>{"LASI", "RASI", "LPSI", "RPSI", "LKNE"}));
  EXPECT_FALSE(r.recording.trial.visible(1, 4));  // residual -1
  EXPECT_TRUE(r.recording.trial.visible(0, 4));
  ASSERT_EQ(r.recording.events.size(), 2u);
  EXPECT_EQ(r.recording.events[0].label, "LHS");
  EXPECT_EQ(r.recording.events[0].context, "");
  EXPECT_EQ(r.recording.events[0].frame, 706);  // (0 min, 3.525 s) x 200 Hz + 1
  EXPECT_EQ(r.recording.events[1].frame, 709);  // 3.54 s
  std::vector<std::uint8_t> fp;
  ASSERT_NO_FATAL_FAILURE(jointfit_test::loadBytesOrFail(dir + "synth_fp_type3.c3d", &fp));
  ReadOutcome f = readC3d(fp.data(), fp.size());
  ASSERT_TRUE(f.ok) << f.error.message;
  EXPECT_EQ(f.recording.trial.firstFrame, 1166);
  EXPECT_EQ(f.recording.trial.frames, 2);
  EXPECT_EQ(f.recording.trial.rateHz, 250);
  EXPECT_EQ(f.recording.analogChannels, 16);
  EXPECT_EQ(f.recording.analogRateHz, 1000);
  EXPECT_NEAR(f.recording.trial.at(0, 0).x(), 100.0, 1e-4);
}
