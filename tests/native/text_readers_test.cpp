// Text readers against the real text files: the 4 of the bundled corpus tests/data/text and
// the 9 more of the extended corpus when present (SOURCES.md: frames, markers, rates, units,
// gaps checked there with a small csv/tab reader; tests/native/test_data.h) and synthetic fixtures for the
// variants no real file covers (OptiTrack Motive CSV, NAME_X columns, quirks).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <dirent.h>
#include <fstream>
#include <iterator>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "readers/recording.h"
#include "test_data.h"

using namespace jointfit;

namespace {

/// The file's path in the bundled or the extended corpus, "" when in neither.
using jointfit_test::dataPath;

std::string loadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

ReadOutcome readString(const std::string& s, const std::string& name = "test.csv") {
  return readText(s.data(), s.size(), name);
}

/// Reads text/NAME. A file in neither corpus (or empty) is a test failure and gives a failed
/// outcome ("empty"), never a crash: callers ASSERT_TRUE(r.ok) before using the recording.
ReadOutcome readTextFile(const std::string& name) {
  const std::string path = dataPath("text/" + name);
  std::string s = path.empty() ? std::string() : loadText(path);
  if (s.empty()) ADD_FAILURE() << "cannot read text/" << name;
  return readText(s.data(), s.size(), name);
}

bool hasNote(const Recording& r, const std::string& needle) {
  for (const auto& n : r.notes)
    if (n.find(needle) != std::string::npos) return true;
  return false;
}

std::size_t countMissing(const Trial& t) {
  std::size_t n = 0;
  for (int f = 0; f < t.frames; ++f)
    for (int m = 0; m < t.markers; ++m) n += !t.visible(f, m);
  return n;
}

struct Expected {
  const char* file;
  const char* format;
  int frames, firstFrame;
  double rate;
  int markers;
  std::size_t missing;
  const char* units;
  const char* firstLabel;
  double firstX;  // frame 0, marker 0, x, in mm
};

const Expected kFiles[] = {
    {"markers.csv", "vicon-csv", 580, 1, 100, 51, 305, "mm", "boite:gauche_ext", 44.1628},
    {"markers.trc", "trc", 93, 1, 100, 51, 0, "mm", "ASISl", 733.7041},
    {"static.trc", "trc", 138, 1, 100, 49, 0, "m", "HV", 627.72},
    {"static.csv", "csv", 28, 1, 0, 21, 0, "", "WRA", 263.645},
    {"RightCross1.csv", "motion-analysis-csv", 3812, 1, 200, 14, 0, "mm", "RAsis", 38.2141},
    {"LeftCross1.csv", "motion-analysis-csv", 3617, 1, 200, 14, 0, "mm", "RAsis", NAN},
    {"RightBigCircle1.csv", "motion-analysis-csv", 3582, 1, 200, 14, 0, "mm", "RAsis", NAN},
    {"LeftBigCircle1.csv", "motion-analysis-csv", 3102, 1, 200, 14, 0, "mm", "RAsis", NAN},
    {"TPosePelvis2.csv", "motion-analysis-csv", 822, 1, 200, 14, 0, "mm", "RAsis", 31.3851},
    {"TPoseCross_New.trc", "trc", 822, 1, 200, 22, 0, "mm", "RAsis", 31.3851},
    {"TPoseBigCircle_New.trc", "trc", 822, 1, 200, 22, 0, "mm", "RAsis", 31.3851},
    {"Measurement1.tsv", "qualisys-tsv", 2000, 1, 100, 15, 0, "", "New 0000", 819.834},
    {"Measurement2.tsv", "qualisys-tsv", 2000, 1, 100, 16, 0, "", "New 0000", 522.431},
};

}  // namespace

namespace {

/// One file against its row of kFiles.
void checkAgainstTable(const Expected& e) {
  ReadOutcome r = readTextFile(e.file);
  ASSERT_TRUE(r.ok) << r.error.code << ": " << r.error.message;
  const Trial& t = r.recording.trial;
  EXPECT_EQ(r.recording.format, e.format);
  EXPECT_EQ(t.frames, e.frames);
  EXPECT_EQ(t.firstFrame, e.firstFrame);
  EXPECT_NEAR(t.rateHz, e.rate, 1e-9);
  EXPECT_EQ(t.markers, e.markers);
  EXPECT_EQ(countMissing(t), e.missing);
  EXPECT_EQ(r.recording.sourceUnits, e.units);
  ASSERT_FALSE(t.labels.empty());
  EXPECT_EQ(t.labels[0], e.firstLabel);
  if (!std::isnan(e.firstX)) {
    EXPECT_NEAR(t.at(0, 0).x(), e.firstX, 1e-9);
  }
  std::set<std::string> unique(t.labels.begin(), t.labels.end());
  EXPECT_EQ(unique.size(), t.labels.size());
  ASSERT_EQ(t.xyz.size(), static_cast<std::size_t>(t.frames) * t.markers * 3);
  if (std::string(e.units).empty()) {
    EXPECT_TRUE(hasNote(r.recording, "no length unit; assumed millimetres"));
  }
  // readAny routes text to the same reader
  std::string s = loadText(dataPath(std::string("text/") + e.file));
  ReadOutcome a = readAny(reinterpret_cast<const std::uint8_t*>(s.data()), s.size(), e.file);
  ASSERT_TRUE(a.ok);
  EXPECT_EQ(a.recording.format, e.format);
}

bool isBundled(const std::string& name) { return jointfit_test::isFile(jointfit_test::bundledDir() + "/text/" + name); }

}  // namespace

TEST(TextReaders, EveryBundledFileMatchesSourcesTable) {
  std::set<std::string> tabled;
  int bundled = 0;
  for (const auto& e : kFiles) {
    tabled.insert(e.file);
    if (!isBundled(e.file)) continue;
    SCOPED_TRACE(e.file);
    ++bundled;
    checkAgainstTable(e);
  }
  EXPECT_EQ(bundled, 4);
  EXPECT_EQ(tabled.size(), 13u);
  // every file in the folders (tests/data/text, and the extended corpus's when present) is tabled
  for (const auto& f : jointfit_test::listData("text")) EXPECT_TRUE(tabled.count(f)) << f << " is not in the table";
}

TEST(TextReaders, EveryExtendedFileMatchesSourcesTable) {
  std::vector<std::string> extended;
  for (const auto& e : kFiles)
    if (!isBundled(e.file)) extended.push_back(std::string("text/") + e.file);
  EXPECT_EQ(extended.size(), 9u);
  const auto files = jointfit_test::findData(extended);
  for (const auto& e : kFiles)
    for (const auto& found : files.found)
      if (found.first == std::string("text/") + e.file) {
        SCOPED_TRACE(e.file);
        checkAgainstTable(e);
      }
  JOINTFIT_SKIP_IF_MISSING(files.missing);
}

TEST(TextReaders, ViconCsvEqualsTheC3dOfTheSameCapture) {
  // SOURCES.md: text/markers.csv is the Nexus export of c3d/markers_analogs.c3d. The CSV has 6
  // significant digits. Nexus rounded its own values, not the C3D's float32 ones: the Python
  // cross-check found 2068 samples off by more than half a unit of the 6th digit, at most 0.58
  // of a unit. So: equal to one unit of the 6th significant digit.
  ReadOutcome csv = readTextFile("markers.csv");
  std::string c3dBytes = loadText(dataPath("c3d/markers_analogs.c3d"));
  ASSERT_FALSE(c3dBytes.empty());
  ReadOutcome c3d = readC3d(reinterpret_cast<const std::uint8_t*>(c3dBytes.data()), c3dBytes.size());
  ASSERT_TRUE(csv.ok);
  ASSERT_TRUE(c3d.ok);
  const Trial &a = csv.recording.trial, &b = c3d.recording.trial;
  EXPECT_EQ(a.labels, b.labels);
  ASSERT_EQ(a.frames, b.frames);
  ASSERT_EQ(a.markers, b.markers);
  EXPECT_EQ(a.firstFrame, b.firstFrame);
  EXPECT_EQ(a.rateHz, b.rateHz);
  std::size_t compared = 0;
  for (int f = 0; f < a.frames; ++f)
    for (int m = 0; m < a.markers; ++m) {
      ASSERT_EQ(a.visible(f, m), b.visible(f, m)) << f << " " << m;
      if (!a.visible(f, m)) continue;
      for (int k = 0; k < 3; ++k) {
        double v = b.at(f, m)[k];
        double tol = v == 0 ? 1e-9 : std::pow(10.0, std::floor(std::log10(std::fabs(v))) - 5) + 1e-9;
        ASSERT_NEAR(a.at(f, m)[k], v, tol) << f << " " << m << " " << k;
        ++compared;
      }
    }
  EXPECT_EQ(compared, (580u * 51u - 305u) * 3u);
  EXPECT_EQ(csv.recording.subjects, (std::vector<std::string>{"boite", "Daphnee"}));
}

TEST(TextReaders, TrcQuirksAreNoted) {
  // markers.trc: comma-delimited, NumFrames 652 but 93 rows (truncated export)
  ReadOutcome m = readTextFile("markers.trc");
  ASSERT_TRUE(m.ok);
  EXPECT_TRUE(hasNote(m.recording, "NumFrames says 652 but the file holds 93 frames; read 93"));
  // static.trc: tab-delimited, metres, no blank line before the data, one name per column
  ReadOutcome s = readTextFile("static.trc");
  ASSERT_TRUE(s.ok);
  EXPECT_NEAR(s.recording.trial.at(0, 0).z(), 1724.25, 1e-9);
  EXPECT_EQ(s.recording.trial.labels[48], "RATT");
  EXPECT_TRUE(hasNote(s.recording, "NumFrames says 1300 but the file holds 138 frames"));
}

TEST(TextReaders, TrcWithInconsistentRatesUsesTheTimeColumn) {
  JOINTFIT_REQUIRE_DATA(path, "text/TPoseCross_New.trc");
  // TPoseCross_New.trc: DataRate 1000 but CameraRate 200 and time step 0.005 s
  ReadOutcome t = readTextFile("TPoseCross_New.trc");
  ASSERT_TRUE(t.ok);
  EXPECT_EQ(t.recording.trial.rateHz, 200);
  EXPECT_TRUE(hasNote(t.recording, "DataRate 1000 Hz disagrees with the Time column"));
  ASSERT_EQ(t.recording.trial.labels.size(), 22u);
  EXPECT_EQ(t.recording.trial.labels[21], "LKJC");
}

TEST(TextReaders, BareCsvTrimsNamesAndNotesMissingRateAndUnits) {
  ReadOutcome r = readTextFile("static.csv");
  ASSERT_TRUE(r.ok);
  const Trial& t = r.recording.trial;
  EXPECT_EQ(t.labels[1], "WRB");   // " WRB" in the file
  EXPECT_EQ(t.labels[6], "ELB_M");  // " ELB_M"
  EXPECT_EQ(t.labels[20], "CS_4");
  EXPECT_TRUE(hasNote(r.recording, "no frame rate"));
  EXPECT_TRUE(hasNote(r.recording, "no length unit"));
}

TEST(TextReaders, MotionAnalysisAndQualisysHeadersAreUsed) {
  JOINTFIT_REQUIRE_DATA(mac3d, "text/RightCross1.csv");
  JOINTFIT_REQUIRE_DATA(qtm, "text/Measurement2.tsv");
  ReadOutcome mac = readTextFile("RightCross1.csv");
  ASSERT_TRUE(mac.ok);
  ASSERT_EQ(mac.recording.trial.labels.size(), 14u);
  EXPECT_EQ(mac.recording.trial.labels[13], "LKneeIn");
  EXPECT_TRUE(mac.recording.notes.empty()) << mac.recording.notes[0];
  ReadOutcome q = readTextFile("Measurement2.tsv");
  ASSERT_TRUE(q.ok);
  ASSERT_EQ(q.recording.trial.labels.size(), 16u);
  ASSERT_EQ(q.recording.trial.frames, 2000);
  EXPECT_EQ(q.recording.trial.labels[15], "New 0015");
  EXPECT_NEAR(q.recording.trial.at(1999, 0).z(), 1081.034, 1e-9);  // last row of the file
}

TEST(TextReaders, OptitrackMotiveCsvUsesOnlyMarkerPositions) {
  // Layout of a Motive 1.2x "Export Tracking Data" CSV (no real file is available here).
  const std::string s =
      "Format Version,1.23,Take Name,Take 2023-03-29,Capture Frame Rate,120.000000,Export Frame Rate,"
      "120.000000,Capture Start Time,2023-03-29 06.23.40.615 PM,Total Frames in Take,3,Total Exported Frames,3,"
      "Rotation Type,Quaternion,Length Units,Meters,Coordinate Space,Global\r\n"
      "\r\n"
      ",Type,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Marker,Marker,"
      "Marker,Marker,Marker,Marker,Marker\r\n"
      ",Name,Hand,Hand,Hand,Hand,Hand,Hand,Hand,Hand,Hand:Marker1,Hand:Marker1,Hand:Marker1,Hand:Marker1,"
      "Unlabeled 1000,Unlabeled 1000,Unlabeled 1000\r\n"
      ",ID,1,1,1,1,1,1,1,1,2,2,2,2,3,3,3\r\n"
      ",,Rotation,Rotation,Rotation,Rotation,Position,Position,Position,Mean Marker Error,Position,Position,"
      "Position,Marker Quality,Position,Position,Position\r\n"
      "Frame,Time (Seconds),X,Y,Z,W,X,Y,Z,,X,Y,Z,,X,Y,Z\r\n"
      "0,0.000000,0.1,0.2,0.3,0.9,1.0,2.0,3.0,0.001,0.100000,0.200000,0.300000,1,0.5,0.6,0.7\r\n"
      "1,0.008333,0.1,0.2,0.3,0.9,1.0,2.0,3.0,0.001,0.101000,0.201000,0.301000,1,,,\r\n"
      "2,0.016667,0.1,0.2,0.3,0.9,1.0,2.0,3.0,0.001,0.102000,0.202000,0.302000,1,0.5,0.6,0.7\r\n";
  ReadOutcome r = readString(s, "take.csv");
  ASSERT_TRUE(r.ok) << r.error.message;
  const Recording& rec = r.recording;
  EXPECT_EQ(rec.format, "optitrack-csv");
  ASSERT_EQ(rec.trial.markers, 2);  // rigid-body pose columns are not markers
  EXPECT_EQ(rec.trial.labels[0], "Hand:Marker1");
  EXPECT_EQ(rec.trial.labels[1], "Unlabeled 1000");
  EXPECT_EQ(rec.trial.frames, 3);
  EXPECT_EQ(rec.trial.firstFrame, 0);
  EXPECT_EQ(rec.trial.rateHz, 120);
  EXPECT_EQ(rec.sourceUnits, "m");
  EXPECT_NEAR(rec.trial.at(1, 0).y(), 201.0, 1e-9);
  EXPECT_FALSE(rec.trial.visible(1, 1));
  EXPECT_NEAR(rec.trial.at(2, 1).z(), 700.0, 1e-9);
  EXPECT_EQ(rec.subjects, std::vector<std::string>{"Hand"});
}

TEST(TextReaders, BareCsvWithNameXColumnsAndFrameTime) {
  const std::string s =
      "Frame,Time,RASI_X,RASI_Y,RASI_Z,LASI_X,LASI_Y,LASI_Z\n"
      "10,0.00,1,2,3,4,5,6\n"
      "11,0.02,1.5,2.5,3.5,,,\n"
      "12,0.04,NaN,2,3,4,5,6\n";
  ReadOutcome r = readString(s);
  ASSERT_TRUE(r.ok) << r.error.message;
  const Trial& t = r.recording.trial;
  EXPECT_EQ(r.recording.format, "csv");
  EXPECT_EQ(t.labels, (std::vector<std::string>{"RASI", "LASI"}));
  EXPECT_EQ(t.firstFrame, 10);
  EXPECT_EQ(t.rateHz, 50);
  EXPECT_EQ(t.at(1, 0).z(), 3.5);
  EXPECT_FALSE(t.visible(1, 1));
  EXPECT_FALSE(t.visible(2, 0));  // "NaN" cell: missing, all three coordinates
  EXPECT_TRUE(std::isnan(t.xyz[(2 * 2 + 0) * 3 + 1]));
  // a units row after the names converts
  ReadOutcome m = readString("A_X,A_Y,A_Z\nm,m,m\n1,2,3\n");
  ASSERT_TRUE(m.ok);
  EXPECT_EQ(m.recording.sourceUnits, "m");
  EXPECT_EQ(m.recording.trial.at(0, 0).z(), 3000);
}

TEST(TextReaders, TrcWithoutBlankLineAndWithMissingCells) {
  const std::string s =
      "PathFileType\t4\t(X/Y/Z)\tx.trc\n"
      "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n"
      "50\t50\t3\t2\tcm\t50\t5\t3\n"
      "Frame#\tTime\tA\t\t\tB\t\t\n"
      "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n"
      "5\t0\t1\t2\t3\t4\t5\t6\n"
      "6\t0.02\t\t\t\t4\t5\t6\n"
      "7\t0.04\t1\t2\t3\n";
  ReadOutcome r = readString(s, "x.trc");
  ASSERT_TRUE(r.ok) << r.error.message;
  const Trial& t = r.recording.trial;
  EXPECT_EQ(t.frames, 3);
  EXPECT_EQ(t.firstFrame, 5);
  EXPECT_EQ(t.rateHz, 50);
  EXPECT_EQ(t.at(0, 1).x(), 40);  // cm -> mm
  EXPECT_FALSE(t.visible(1, 0));
  EXPECT_FALSE(t.visible(2, 1));  // short row
  EXPECT_TRUE(r.recording.notes.empty()) << r.recording.notes[0];
}

TEST(TextReaders, NonUtf8LabelsAreReplacedNotFatal) {
  std::string s = "Trajectories\r\n100\r\n,,Sub:Mk\xff\xfe,,,Sub:Caf\xc3\xa9,,,\x80\r\nFrame,Sub Frame,X,Y,Z,X,Y,Z,X,Y,Z\r\n"
                  ",,mm,mm,mm,mm,mm,mm,mm,mm,mm\r\n1,0,1,2,3,4,5,6,7,8,9\r\n";
  ReadOutcome r = readString(s);
  ASSERT_TRUE(r.ok) << r.error.message;
  EXPECT_EQ(r.recording.trial.labels[0], "Sub:Mk??");
  EXPECT_EQ(r.recording.trial.labels[1], "Sub:Caf\xc3\xa9");  // valid UTF-8 is kept
  EXPECT_EQ(r.recording.trial.labels[2], "?");
}

TEST(TextReaders, HostileTextGivesSpecificErrors) {
  EXPECT_EQ(readString("").error.code, "empty");
  EXPECT_EQ(readString("\n\r\n,,,\n").error.code, "empty");
  EXPECT_EQ(readString("x").error.code, "unknown-format");
  EXPECT_EQ(readString("hello,world\n1,2\n").error.code, "unknown-format");
  std::string bin("\x01\x02\x03\x00\x05", 5);
  EXPECT_EQ(readString(bin).error.code, "unknown-format");
  // a bad number names the line and column
  ReadOutcome bad = readString("A_X,A_Y,A_Z\n1,2,3\n4,oops,6\n");
  ASSERT_FALSE(bad.ok);
  EXPECT_EQ(bad.error.code, "bad-number");
  EXPECT_NE(bad.error.message.find("line 3, column 2: 'oops'"), std::string::npos) << bad.error.message;
  EXPECT_EQ(bad.error.offset, 18u);
  // header only
  EXPECT_EQ(readString("A_X,A_Y,A_Z\n").error.code, "empty");
  // Inf cells are missing
  ReadOutcome inf = readString("A_X,A_Y,A_Z\n1,inf,3\n1e400,2,3\n1,2,3\n");
  ASSERT_TRUE(inf.ok);
  EXPECT_FALSE(inf.recording.trial.visible(0, 0));
  EXPECT_FALSE(inf.recording.trial.visible(1, 0));
  EXPECT_TRUE(inf.recording.trial.visible(2, 0));
  // a header line with too many columns
  std::string wide(700000, ',');
  EXPECT_EQ(readString("A_X" + wide + "\n").error.code, "too-large");
  // a names row over X,Y,Z then short rows cannot make the output outgrow the input
  std::string many = "Frame";
  for (int i = 0; i < 20000; ++i) many += ",M" + std::to_string(i) + "_X,M" + std::to_string(i) + "_Y,M" + std::to_string(i) + "_Z";
  many += "\n";
  for (int i = 0; i < 20000; ++i) many += "1\n";
  auto t0 = std::chrono::steady_clock::now();
  ReadOutcome big = readString(many);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
  ASSERT_FALSE(big.ok);
  EXPECT_EQ(big.error.code, "too-large");
}

namespace {

const std::set<std::string> kTextCodes = {"empty", "truncated", "bad-header", "too-large", "no-markers", "unknown-format", "bad-number"};

void loadTextOrFail(const std::string& name, std::string* out) {
  const std::string path = dataPath("text/" + name);
  ASSERT_FALSE(path.empty()) << "text/" << name << " is in neither corpus";
  *out = loadText(path);
  ASSERT_FALSE(out->empty()) << path;
}

/// Every 97th prefix (up to 20000 bytes) of each file reads or fails with a known code.
void checkPrefixes(const std::vector<std::string>& names) {
  const auto& codes = kTextCodes;
  for (const std::string& name : names) {
    std::string s;
    ASSERT_NO_FATAL_FAILURE(loadTextOrFail(name, &s));
    for (std::size_t len = 0; len < 20000 && len < s.size(); len += 97) {
      ReadOutcome r = readText(s.data(), len, name);
      if (!r.ok) {
        EXPECT_TRUE(codes.count(r.error.code)) << name << " " << len << " " << r.error.code;
      } else {
        EXPECT_EQ(r.recording.trial.xyz.size(), static_cast<std::size_t>(r.recording.trial.frames) * r.recording.trial.markers * 3);
      }
    }
  }
}

}  // namespace

TEST(TextReaders, TruncatedAndRandomTextNeverCrashes) {
  checkPrefixes({"markers.csv", "static.trc"});
  const auto& codes = kTextCodes;
  std::mt19937 rng(7);
  const char alphabet[] = "0123456789.,-eE\t\r\n XYZ_abc\"";
  for (int i = 0; i < 300; ++i) {
    std::string s(rng() % 2000, ' ');
    for (auto& c : s) c = (i % 3 == 0) ? static_cast<char>(rng()) : alphabet[rng() % (sizeof alphabet - 1)];
    if (i % 5 == 1) s = "A_X,A_Y,A_Z\n" + s;
    if (i % 5 == 2) s = "PathFileType\t4\n" + s;
    if (i % 5 == 3) s = "Trajectories\n100\n" + s;
    ReadOutcome r = readString(s);
    if (!r.ok) {
      EXPECT_TRUE(codes.count(r.error.code)) << r.error.code;
    }
  }
}

TEST(TextReaders, TruncatedQualisysAndMotionAnalysisTextNeverCrashes) {
  JOINTFIT_REQUIRE_DATA(qtm, "text/Measurement1.tsv");
  JOINTFIT_REQUIRE_DATA(mac3d, "text/RightCross1.csv");
  checkPrefixes({"Measurement1.tsv", "RightCross1.csv"});
}

TEST(TextReaders, ProgressIsReportedAtMostAbout100Times) {
  std::string s;  // markers.csv: 580 frames, 703 kB
  ASSERT_NO_FATAL_FAILURE(loadTextOrFail("markers.csv", &s));
  int calls = 0;
  double last = -1;
  ReadOutcome r = readText(s.data(), s.size(), "markers.csv", [&](double f) {
    ++calls;
    last = f;
  });
  ASSERT_TRUE(r.ok);
  EXPECT_LE(calls, 102);
  EXPECT_GE(calls, 10);
  EXPECT_EQ(last, 1.0);
}

TEST(TextReaders, EventsFromViconAndQualisysHeaders) {
  // Nexus puts an "Events" block before "Trajectories"; QTM writes EVENT lines in the header.
  const std::string vicon =
      "Events\r\nSubject,Context,Name,Time (s),Description\r\nP1,Left,Foot Strike,1.23,heel\r\n"
      "P1,Right,Foot Off,2.5,toe\r\n\r\nTrajectories\r\n100\r\n,,P1:A,,\r\nFrame,Sub Frame,X,Y,Z\r\n"
      ",,mm,mm,mm\r\n1,0,1,2,3\r\n2,0,1,2,3\r\n";
  ReadOutcome v = readString(vicon);
  ASSERT_TRUE(v.ok) << v.error.message;
  ASSERT_EQ(v.recording.events.size(), 2u);
  EXPECT_EQ(v.recording.events[0].label, "Foot Strike");
  EXPECT_EQ(v.recording.events[0].context, "Left");
  EXPECT_EQ(v.recording.events[0].frame, 124);  // round(1.23 s x 100 Hz) + 1
  EXPECT_EQ(v.recording.events[1].frame, 251);
  const std::string qtm =
      "NO_OF_FRAMES\t2\nFREQUENCY\t200\nEVENT\tLHS\t719\t3.590\nMARKER_NAMES\tA\n"
      "Frame\tTime\tA X\tA Y\tA Z\t\n1\t0\t1\t2\t3\t\n2\t0.005\t1\t2\t3\t\n";
  ReadOutcome q = readString(qtm, "x.tsv");
  ASSERT_TRUE(q.ok) << q.error.message;
  ASSERT_EQ(q.recording.events.size(), 1u);
  EXPECT_EQ(q.recording.events[0].label, "LHS");
  EXPECT_EQ(q.recording.events[0].frame, 719);
}

TEST(TextReaders, ClassicMacLineEndsAreLines) {
  ReadOutcome r = readString("A_X,A_Y,A_Z\r1,2,3\r4,5,6\r");
  ASSERT_TRUE(r.ok) << r.error.message;
  EXPECT_EQ(r.recording.trial.frames, 2);
  EXPECT_EQ(r.recording.trial.at(1, 0).z(), 6);
}

TEST(TextReaders, RegressionHugeHeaderCountsAreClampedNotCast) {
  // libFuzzer + UBSan (text_fuzz) found "1e+31 is outside the range of representable values of
  // type 'unsigned long'": header counts (TRC NumMarkers/NumFrames, Qualisys NO_OF_FRAMES, ...)
  // were cast from double to size_t unchecked.
  const std::string trc =
      "PathFileType\t4\t(X/Y/Z)\tx.trc\n"
      "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n"
      "50\t50\t2.2e57\t1e31\tmm\n"
      "Frame#\tTime\tA\t\t\n\t\tX1\tY1\tZ1\n1\t0\t1\t2\t3\n";
  ReadOutcome r = readString(trc, "x.trc");
  ASSERT_TRUE(r.ok) << r.error.message;
  EXPECT_EQ(r.recording.trial.frames, 1);
  EXPECT_TRUE(hasNote(r.recording, "NumMarkers says 1e+31 but the columns hold 1 markers"));
  ReadOutcome q = readString("NO_OF_FRAMES\t1.0004e20\nNO_OF_MARKERS\t-1e300\nMARKER_NAMES\tA\n1\t0\t1\t2\t3\n", "q.tsv");
  ASSERT_TRUE(q.ok) << q.error.message;
  EXPECT_EQ(q.recording.trial.frames, 1);
}

TEST(TextReaders, RegressionFirstFrameOutOfRangeIsIgnored) {
  // libFuzzer (text_fuzz, writeCsv round trip) found it: "First frame,21e8" became firstFrame
  // 2100000000, which the CSV written from it could not give back (row frame numbers beyond the
  // accepted range were read as 0). Frame numbers are now limited to |n| <= 1e9 everywhere.
  // Minimised input, also tests/fuzz/corpus/text/regress_first_frame_out_of_range.csv.
  ReadOutcome r = readString("First frame,21e8\n6\n0");
  ASSERT_TRUE(r.ok) << r.error.message;
  EXPECT_EQ(r.recording.format, "motion-analysis-csv");
  EXPECT_EQ(r.recording.trial.firstFrame, 1);
  EXPECT_TRUE(hasNote(r.recording, "\"First frame\" 2.1e+09 is out of range"));
  std::string csv = writeCsv(r.recording.trial);
  ReadOutcome back = readString(csv);
  ASSERT_TRUE(back.ok);
  EXPECT_EQ(back.recording.trial.firstFrame, 1);
  // a data row's frame number out of range is ignored the same way
  ReadOutcome v = readString("Frame,A_X,A_Y,A_Z\n3e9,1,2,3\n");
  ASSERT_TRUE(v.ok);
  EXPECT_EQ(v.recording.trial.firstFrame, 1);
  EXPECT_TRUE(hasNote(v.recording, "frame number 3e+09 at line 2 is out of range"));
}

namespace {
/// The properties tests/fuzz/text_fuzz.cpp checks, as test assertions.
void expectFuzzProperties(const std::string& input, const std::string& name) {
  SCOPED_TRACE(name);
  ReadOutcome r = readString(input, name);
  if (!r.ok) {
    EXPECT_FALSE(r.error.code.empty());
    EXPECT_NE(r.error.code, "internal");
    return;
  }
  const Trial& t = r.recording.trial;
  std::set<std::string> unique(t.labels.begin(), t.labels.end());
  EXPECT_EQ(unique.size(), t.labels.size());
  std::string csv = writeCsv(t);
  ReadOutcome back = readString(csv, "back.csv");
  ASSERT_TRUE(back.ok) << back.error.message;
  const Trial& b = back.recording.trial;
  EXPECT_EQ(b.labels, t.labels);
  EXPECT_EQ(b.frames, t.frames);
  EXPECT_EQ(b.firstFrame, t.firstFrame);
  EXPECT_EQ(b.rateHz, t.rateHz);
  ASSERT_EQ(b.xyz.size(), t.xyz.size());
  for (std::size_t i = 0; i < t.xyz.size(); ++i) {
    ASSERT_EQ(std::isnan(t.xyz[i]), std::isnan(b.xyz[i])) << i;
    if (!std::isnan(t.xyz[i])) {
      ASSERT_LE(std::fabs(t.xyz[i] - b.xyz[i]), 1e-4 + 1e-12 * std::fabs(t.xyz[i])) << i;
    }
  }
  std::string trc = writeTrc(t);
  ReadOutcome tb = readString(trc, "back.trc");
  ASSERT_TRUE(tb.ok) << tb.error.message;
  EXPECT_EQ(tb.recording.trial.frames, t.frames);
  EXPECT_EQ(tb.recording.trial.markers, t.markers);
}
}  // namespace

TEST(TextReaders, RegressionLongDuplicateLabelsSurviveCsvRoundTrip) {
  // libFuzzer (text_fuzz, writeCsv round trip) found it: an unterminated quoted names cell made
  // two 256-byte labels; the duplicate became "..._2" (258 bytes), which cleanText cut back to
  // 256 bytes when the CSV was read again, so the labels differed. finalizeLabels now shortens
  // the base to fit the suffix. Minimised input: tests/fuzz/corpus/text/regress_long_duplicate_labels.csv.
  std::string in = loadText(std::string(JOINTFIT_SOURCE_DIR) + "/tests/fuzz/corpus/text/regress_long_duplicate_labels.csv");
  ASSERT_FALSE(in.empty());
  ReadOutcome r = readString(in);
  ASSERT_TRUE(r.ok) << r.error.message;
  ASSERT_EQ(r.recording.trial.markers, 2);
  EXPECT_LE(r.recording.trial.labels[1].size(), 256u);
  EXPECT_EQ(r.recording.trial.labels[1].substr(r.recording.trial.labels[1].size() - 2), "_2");
  expectFuzzProperties(in, "regress_long_duplicate_labels.csv");
}

TEST(TextReaders, CommittedFuzzCorpusKeepsTheFuzzProperties) {
  const std::string dir = std::string(JOINTFIT_SOURCE_DIR) + "/tests/fuzz/corpus/text";
  DIR* d = opendir(dir.c_str());
  ASSERT_NE(d, nullptr);
  int n = 0;
  while (dirent* e = readdir(d)) {
    if (e->d_name[0] == '.') continue;
    expectFuzzProperties(loadText(dir + "/" + e->d_name), e->d_name);
    ++n;
  }
  closedir(d);
  EXPECT_GE(n, 15);
}

TEST(TextReaders, SyntheticFuzzSeedsCarryTheQuirksTheyStandFor) {
  // scripts/make-fuzz-seeds.mjs writes these in place of excerpts of files with no stated licence
  const std::string dir = std::string(JOINTFIT_SOURCE_DIR) + "/tests/fuzz/corpus/text/";
  const auto read = [&](const std::string& name) {
    const std::string s = loadText(dir + name);
    EXPECT_FALSE(s.empty()) << name;
    return readText(s.data(), s.size(), name);
  };
  ReadOutcome trc = read("synth_trc_rates.trc");
  ASSERT_TRUE(trc.ok) << trc.error.message;
  EXPECT_EQ(trc.recording.format, "trc");
  EXPECT_EQ(trc.recording.trial.rateHz, 200);
  EXPECT_TRUE(hasNote(trc.recording, "DataRate 1000 Hz disagrees with the Time column"));
  ASSERT_EQ(trc.recording.trial.labels.size(), 4u);
  EXPECT_EQ(trc.recording.trial.labels[3], "MidHJC");
  ReadOutcome mac = read("synth_mac3d.csv");
  ASSERT_TRUE(mac.ok) << mac.error.message;
  EXPECT_EQ(mac.recording.format, "motion-analysis-csv");
  EXPECT_EQ(mac.recording.trial.frames, 10);
  EXPECT_EQ(mac.recording.trial.rateHz, 200);
  EXPECT_EQ(mac.recording.sourceUnits, "mm");
  EXPECT_TRUE(mac.recording.notes.empty()) << mac.recording.notes[0];
  for (const char* name : {"synth_qtm.tsv", "synth_qtm_unlabeled.tsv"}) {
    SCOPED_TRACE(name);
    ReadOutcome q = read(name);
    ASSERT_TRUE(q.ok) << q.error.message;
    EXPECT_EQ(q.recording.format, "qualisys-tsv");
    EXPECT_EQ(q.recording.trial.frames, 8);
    EXPECT_EQ(q.recording.trial.rateHz, 100);
    ASSERT_GE(q.recording.trial.markers, 3);
    EXPECT_NEAR(q.recording.trial.at(7, 1).y(), -40 + 3 + 0.5 * 7, 1e-9);
  }
}
