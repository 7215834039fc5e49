// Writers: C3D -> CSV/TRC -> Trial round trips on real files, and the formats' own fields.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "readers/recording.h"
#include "test_data.h"

using namespace jointfit;

namespace {

/// Reads c3d/NAME from the bundled or the extended corpus; fatal when absent or unreadable.
void readC3dTrial(const std::string& name, Trial* out) {
  std::vector<std::uint8_t> b;
  ASSERT_NO_FATAL_FAILURE(jointfit_test::loadBytesOrFail(jointfit_test::dataPath("c3d/" + name), &b));
  ReadOutcome r = readC3d(b.data(), b.size());
  ASSERT_TRUE(r.ok) << name << ": " << r.error.message;
  *out = r.recording.trial;
}

void expectSameTrial(const Trial& a, const Trial& b, double tol) {
  ASSERT_EQ(a.frames, b.frames);
  ASSERT_EQ(a.markers, b.markers);
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_EQ(a.firstFrame, b.firstFrame);
  EXPECT_EQ(a.rateHz, b.rateHz);
  for (int f = 0; f < a.frames; ++f)
    for (int m = 0; m < a.markers; ++m) {
      ASSERT_EQ(a.visible(f, m), b.visible(f, m)) << "frame " << f << " marker " << m;
      if (a.visible(f, m)) {
        ASSERT_LE((a.at(f, m) - b.at(f, m)).cwiseAbs().maxCoeff(), tol) << f << " " << m;
      }
    }
}

// %.4f rounds to 0.5e-4 mm; the brief's 1e-4 mm bound leaves room for the binary representation
const double kPrinted = 1e-4;

// Bundled files (tests/data/c3d), and files of the extended corpus, checked when present.
const char* const kRoundTripFiles[] = {"Eb015pi.c3d", "markers_analogs.c3d", "Dance.c3d", "MACsample.c3d"};
const std::vector<std::string> kExtendedRoundTripFiles = {"c3d/kinematics_basket_sprint.c3d",
                                                          "c3d/pyCGM2 lower limb CGM24 Walking01.c3d",
                                                          "c3d/phasespace_sample.c3d"};

void csvRoundTrip(const std::string& name) {
  Trial t;
  ASSERT_NO_FATAL_FAILURE(readC3dTrial(name, &t));
  std::string csv = writeCsv(t);
  ReadOutcome r = readText(csv.data(), csv.size(), "out.csv");
  ASSERT_TRUE(r.ok) << r.error.message;
  EXPECT_EQ(r.recording.format, "vicon-csv");
  EXPECT_EQ(r.recording.sourceUnits, "mm");
  expectSameTrial(t, r.recording.trial, kPrinted);
  EXPECT_TRUE(r.recording.notes.empty()) << r.recording.notes[0];
}

void trcRoundTrip(const std::string& name) {
  Trial t;
  ASSERT_NO_FATAL_FAILURE(readC3dTrial(name, &t));
  std::string trc = writeTrc(t);
  ReadOutcome r = readText(trc.data(), trc.size(), "out.trc");
  ASSERT_TRUE(r.ok) << r.error.message;
  EXPECT_EQ(r.recording.format, "trc");
  expectSameTrial(t, r.recording.trial, kPrinted);
  EXPECT_TRUE(r.recording.notes.empty()) << r.recording.notes[0];
}

}  // namespace

TEST(Writers, C3dToCsvToTrialRoundTrip) {
  for (const char* name : kRoundTripFiles) {
    SCOPED_TRACE(name);
    csvRoundTrip(name);
  }
}

TEST(Writers, C3dToCsvToTrialRoundTripOnTheExtendedCorpus) {
  const auto files = jointfit_test::findData(kExtendedRoundTripFiles);
  for (const auto& f : files.found) {
    SCOPED_TRACE(f.first);
    csvRoundTrip(f.first.substr(4));
  }
  JOINTFIT_SKIP_IF_MISSING(files.missing);
}

TEST(Writers, C3dToTrcToTrialRoundTrip) {
  for (const char* name : kRoundTripFiles) {
    SCOPED_TRACE(name);
    trcRoundTrip(name);
  }
}

TEST(Writers, C3dToTrcToTrialRoundTripOnTheExtendedCorpus) {
  const auto files = jointfit_test::findData(kExtendedRoundTripFiles);
  for (const auto& f : files.found) {
    SCOPED_TRACE(f.first);
    trcRoundTrip(f.first.substr(4));
  }
  JOINTFIT_SKIP_IF_MISSING(files.missing);
}

TEST(Writers, TrcHeaderFollowsOpenSim) {
  Trial t;
  t.frames = 2;
  t.markers = 2;
  t.rateHz = 100;
  t.firstFrame = 63;
  t.labels = {"RASI", "LASI"};
  t.xyz = {1, 2, 3, NAN, NAN, NAN, 1.23456, -2.5, 1e3, 7, 8, 9};
  std::string trc = writeTrc(t);
  std::istringstream in(trc);
  std::string l1, l2, l3, l4, l5, l6, l7, l8;
  std::getline(in, l1);
  std::getline(in, l2);
  std::getline(in, l3);
  std::getline(in, l4);
  std::getline(in, l5);
  std::getline(in, l6);
  std::getline(in, l7);
  std::getline(in, l8);
  EXPECT_EQ(l1, "PathFileType\t4\t(X/Y/Z)\tjointfit.trc");
  EXPECT_EQ(l2, "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames");
  EXPECT_EQ(l3, "100\t100\t2\t2\tmm\t100\t63\t2");
  EXPECT_EQ(l4, "Frame#\tTime\tRASI\t\t\tLASI\t\t");
  EXPECT_EQ(l5, "\t\tX1\tY1\tZ1\tX2\tY2\tZ2");
  EXPECT_EQ(l6, "");
  EXPECT_EQ(l7, "63\t0.000000\t1.0000\t2.0000\t3.0000\t\t\t");
  EXPECT_EQ(l8, "64\t0.010000\t1.2346\t-2.5000\t1000.0000\t7.0000\t8.0000\t9.0000");
}

TEST(Writers, CsvQuotesLabelsThatNeedIt) {
  Trial t;
  t.frames = 1;
  t.markers = 2;
  t.rateHz = 50;
  t.labels = {"a,b", "say \"hi\""};
  t.xyz = {-0.00004, 0.00005, 123456.78915, 1, 2, 3};
  std::string csv = writeCsv(t);
  ReadOutcome r = readText(csv.data(), csv.size(), "q.csv");
  ASSERT_TRUE(r.ok) << r.error.message;
  EXPECT_EQ(r.recording.trial.labels[0], "a,b");
  EXPECT_EQ(r.recording.trial.labels[1], "say \"hi\"");
  EXPECT_NEAR(r.recording.trial.at(0, 0).z(), 123456.7892, 1e-9);
  EXPECT_EQ(r.recording.trial.at(0, 0).x(), 0.0);
}

TEST(Writers, C3dWriterRoundTripsThroughTheReader) {
  Trial t;
  ASSERT_NO_FATAL_FAILURE(readC3dTrial("markers_analogs.c3d", &t));
  for (int proc : {84, 85, 86}) {
    SCOPED_TRACE(proc);
    C3dWriteOptions o;
    o.processor = proc;
    auto bytes = writeC3d(t, o);
    ReadOutcome r = readC3d(bytes.data(), bytes.size());
    ASSERT_TRUE(r.ok) << r.error.message;
    expectSameTrial(t, r.recording.trial, 0.0);  // float in, float out: exact
    EXPECT_EQ(r.recording.subjects, (std::vector<std::string>{"boite", "Daphnee"}));
  }
}

TEST(Writers, RegressionCsvWritesValuesPastTheFastPathInFull) {
  // libFuzzer (text_fuzz) found it: a Qualisys TSV row with 1.4e58 made writeCsv's "%.4f"
  // fallback append 73 bytes from a 64-byte buffer. Minimised input, also in the fuzz corpus as
  // tests/fuzz/corpus/text/regress_writecsv_huge_value.tsv.
  const std::string in = "NO_OF_FRAMES\n3\t14000000000000000000000000000000000000000000000000000000673\t1";
  ReadOutcome r = readText(in.data(), in.size(), "regress.tsv");
  ASSERT_TRUE(r.ok) << r.error.message;
  std::string csv = writeCsv(r.recording.trial);
  ReadOutcome back = readText(csv.data(), csv.size(), "back.csv");
  ASSERT_TRUE(back.ok) << back.error.message;
  expectSameTrial(r.recording.trial, back.recording.trial, 0.0);
  Trial t;
  t.frames = 1;
  t.markers = 1;
  t.labels = {"A"};
  t.xyz = {-1.7976931348623157e308, 1e-300, 123456789012.34567};
  std::string big = writeCsv(t);
  EXPECT_NE(big.find(".0000,0.0000,123456789012.3457\n"), std::string::npos) << big;
  EXPECT_NE(big.find("\n1,0,-17976931348623157"), std::string::npos);
  ReadOutcome b2 = readText(big.data(), big.size(), "big.csv");
  ASSERT_TRUE(b2.ok);
  EXPECT_EQ(b2.recording.trial.at(0, 0).x(), -1.7976931348623157e308);
}
