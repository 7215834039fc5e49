// Reading through a ByteSource (the page's path: the file stays outside the wasm heap and the C3D
// data come through a window), ReadOptions, and the gap summary.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "readers/recording.h"
#include "test_data.h"
#include "trial/gaps.h"

using namespace jointfit;

namespace {

/// A source over bytes in memory that records the largest single copy and the bytes copied.
class CountingSource : public ByteSource {
 public:
  explicit CountingSource(const std::vector<std::uint8_t>& b) : b_(b) {}
  std::size_t size() const override { return b_.size(); }
  void copy(std::size_t offset, std::size_t length, std::uint8_t* dst) const override {
    ASSERT_LE(offset + length, b_.size());
    std::memcpy(dst, b_.data() + offset, length);
    largest = std::max(largest, length);
    total += length;
  }
  mutable std::size_t largest = 0, total = 0;

 private:
  const std::vector<std::uint8_t>& b_;
};

bool sameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

void expectSameRecording(const ReadOutcome& a, const ReadOutcome& b, bool extras) {
  ASSERT_EQ(a.ok, b.ok);
  if (!a.ok) {
    EXPECT_EQ(a.error.code, b.error.code);
    EXPECT_EQ(a.error.message, b.error.message);
    return;
  }
  const Recording& x = a.recording;
  const Recording& y = b.recording;
  EXPECT_EQ(x.format, y.format);
  EXPECT_EQ(x.trial.frames, y.trial.frames);
  EXPECT_EQ(x.trial.markers, y.trial.markers);
  EXPECT_EQ(x.trial.labels, y.trial.labels);
  EXPECT_EQ(x.trial.firstFrame, y.trial.firstFrame);
  EXPECT_EQ(x.trial.rateHz, y.trial.rateHz);
  EXPECT_TRUE(sameBits(x.trial.xyz, y.trial.xyz));
  EXPECT_TRUE(sameBits(x.modelOutputs.xyz, y.modelOutputs.xyz));
  EXPECT_EQ(x.modelOutputs.labels, y.modelOutputs.labels);
  EXPECT_EQ(x.notes, y.notes);
  EXPECT_EQ(x.events.size(), y.events.size());
  EXPECT_EQ(x.invalidSamples, y.invalidSamples);
  EXPECT_EQ(x.nonFiniteSamples, y.nonFiniteSamples);
  if (extras) {
    EXPECT_EQ(x.residual, y.residual);
    EXPECT_EQ(x.cameraMask, y.cameraMask);
  }
}

Trial bigTrial(int frames, int markers) {
  Trial t;
  t.frames = frames;
  t.markers = markers;
  t.rateHz = 100;
  for (int m = 0; m < markers; ++m) t.labels.push_back("M" + std::to_string(m));
  t.xyz.resize(static_cast<std::size_t>(frames) * markers * 3);
  for (int f = 0; f < frames; ++f)
    for (int m = 0; m < markers; ++m) {
      double* p = &t.xyz[(static_cast<std::size_t>(f) * markers + m) * 3];
      if ((f * 7 + m) % 31 == 0) {
        p[0] = p[1] = p[2] = NAN;
        continue;
      }
      p[0] = 100.0 * std::sin(0.01 * f + m);
      p[1] = 50.0 * std::cos(0.02 * f) - m;
      p[2] = 900.0 + 0.25 * f;
    }
  return t;
}

}  // namespace

TEST(ReaderSource, EveryC3dFileReadsTheSameThroughASource) {
  int files = 0;
  for (const std::string& name : jointfit_test::listData("c3d")) {
    std::vector<std::uint8_t> bytes;
    ASSERT_NO_FATAL_FAILURE(jointfit_test::loadBytesOrFail(jointfit_test::dataPath("c3d/" + name), &bytes));
    CountingSource source(bytes);
    SCOPED_TRACE(name);
    expectSameRecording(readAny(bytes.data(), bytes.size(), name), readAny(source, name), true);
    ++files;
  }
  EXPECT_GE(files, 20);
}

TEST(ReaderSource, LargeC3dComesThroughAWindowNotAWholeCopy) {
  // 6000 frames x 60 markers: 5.8 MB of float data (more than one 4 MB window), in all three
  // processor encodings and in int16 storage.
  const Trial t = bigTrial(6000, 60);
  for (int proc : {84, 85, 86}) {
    for (bool floats : {true, false}) {
      C3dWriteOptions w;
      w.processor = proc;
      w.floatStorage = floats;
      w.analogChannels = 3;
      const std::vector<std::uint8_t> bytes = writeC3d(t, w);
      SCOPED_TRACE("processor " + std::to_string(proc) + (floats ? " float" : " int16"));
      CountingSource source(bytes);
      const ReadOutcome whole = readC3d(bytes.data(), bytes.size());
      const ReadOutcome windowed = readC3d(source);
      ASSERT_TRUE(whole.ok) << whole.error.message;
      expectSameRecording(whole, windowed, true);
      EXPECT_LE(source.largest, std::size_t(4) << 20) << "one copy of more than the 4 MB window";
      EXPECT_LE(source.total, bytes.size()) << "some bytes were copied twice";
      if (floats) EXPECT_GT(bytes.size(), source.largest + (std::size_t(1) << 20));
    }
  }
}

TEST(ReaderSource, EveryTextFileReadsTheSameThroughWindowsOfAnySize) {
  int files = 0;
  for (const std::string& name : jointfit_test::listData("text")) {
    std::vector<std::uint8_t> bytes;
    ASSERT_NO_FATAL_FAILURE(jointfit_test::loadBytesOrFail(jointfit_test::dataPath("text/" + name), &bytes));
    const ReadOutcome whole = readAny(bytes.data(), bytes.size(), name);
    std::size_t longestLine = 0, run = 0;
    for (std::uint8_t c : bytes) {
      run = (c == '\n' || c == '\r') ? 0 : run + 1;
      longestLine = std::max(longestLine, run);
    }
    for (std::size_t window : {std::size_t(7), std::size_t(1000), std::size_t(4) << 20}) {
      SCOPED_TRACE(name + ", window " + std::to_string(window));
      ReadOptions o;
      o.windowBytes = window;
      CountingSource source(bytes);
      expectSameRecording(whole, readAny(source, name, {}, o), true);
      // a window is what was asked (the first at least 64 KiB), or one line when a line is longer
      EXPECT_LE(source.largest, std::max({window, std::size_t(65536), longestLine + 2})) << "a window larger than asked";
    }
    ++files;
  }
  EXPECT_GE(files, 4);
}

TEST(ReaderSource, LargeCsvDataRowsComeThroughWindows) {
  // 20 000 frames x 40 markers of Vicon CSV (about 20 MB): read through 1 MB windows, the rows
  // never need more than a window (plus the line carried over) in memory at once.
  const std::string csv = writeCsv(bigTrial(20000, 40));
  const std::vector<std::uint8_t> bytes(csv.begin(), csv.end());
  ReadOptions o;
  o.windowBytes = std::size_t(1) << 20;
  CountingSource source(bytes);
  const ReadOutcome whole = readAny(bytes.data(), bytes.size(), "big.csv");
  ASSERT_TRUE(whole.ok) << whole.error.message;
  expectSameRecording(whole, readAny(source, "big.csv", {}, o), true);
  EXPECT_LE(source.largest, (std::size_t(1) << 20) + 4096);
  EXPECT_GT(bytes.size(), 8 * source.largest);
}

TEST(ReaderSource, C3dFilesReadTheSameThroughSmallWindows) {
  for (const char* rel : {"c3d/right_knee.c3d", "c3d/markers_analogs.c3d", "c3d/Eb015vr.c3d", "c3d/sgi_int.c3d"}) {
    std::vector<std::uint8_t> bytes;
    ASSERT_NO_FATAL_FAILURE(jointfit_test::loadBytesOrFail(jointfit_test::dataPath(rel), &bytes));
    for (std::size_t window : {std::size_t(1), std::size_t(5000)}) {
      SCOPED_TRACE(std::string(rel) + ", window " + std::to_string(window));
      ReadOptions o;
      o.windowBytes = window;
      CountingSource source(bytes);
      expectSameRecording(readAny(bytes.data(), bytes.size(), rel), readAny(source, rel, {}, o), true);
    }
  }
}

TEST(ReaderSource, WithoutSampleExtrasTheTrialIsUnchangedAndResidualsEmpty) {
  std::vector<std::uint8_t> bytes;
  ASSERT_NO_FATAL_FAILURE(jointfit_test::loadBytesOrFail(jointfit_test::dataPath("c3d/markers_analogs.c3d"), &bytes));
  ReadOptions lean;
  lean.sampleExtras = false;
  const ReadOutcome full = readC3d(bytes.data(), bytes.size());
  const ReadOutcome less = readC3d(bytes.data(), bytes.size(), {}, lean);
  ASSERT_TRUE(full.ok);
  ASSERT_TRUE(less.ok);
  expectSameRecording(full, less, false);
  EXPECT_EQ(full.recording.residual.size(), static_cast<std::size_t>(full.recording.trial.frames) * full.recording.trial.markers);
  EXPECT_TRUE(less.recording.residual.empty());
  EXPECT_TRUE(less.recording.cameraMask.empty());
}

TEST(ReaderSource, SourceErrorsMatchTheByteReader) {
  std::vector<std::uint8_t> bytes;
  ASSERT_NO_FATAL_FAILURE(jointfit_test::loadBytesOrFail(jointfit_test::dataPath("c3d/right_knee.c3d"), &bytes));
  for (std::size_t cut : {std::size_t(1), std::size_t(300), std::size_t(600), std::size_t(5000), bytes.size() / 2}) {
    std::vector<std::uint8_t> b(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(cut));
    CountingSource source(b);
    SCOPED_TRACE(cut);
    expectSameRecording(readAny(b.data(), b.size(), "cut.c3d"), readAny(source, "cut.c3d"), true);
  }
  const std::vector<std::uint8_t> empty;
  CountingSource none(empty);
  EXPECT_EQ(readAny(none, "x.c3d").error.code, "empty");
}

TEST(GapSummary, CountsMissingSamplesPerMarker) {
  Trial t;
  t.frames = 4;
  t.markers = 3;
  t.labels = {"A", "B", "C"};
  t.xyz.assign(4 * 3 * 3, 1.0);
  auto set = [&](int f, int m, int k, double v) { t.xyz[(static_cast<std::size_t>(f) * 3 + m) * 3 + k] = v; };
  set(0, 1, 0, NAN);       // B: any non-finite coordinate is a gap
  set(2, 1, 2, INFINITY);  // B again
  for (int f = 0; f < 4; ++f) set(f, 2, 1, NAN);  // C: every frame
  const std::vector<int> gaps = gapSummary(t);
  ASSERT_EQ(gaps.size(), 3u);
  EXPECT_EQ(gaps[0], 0);
  EXPECT_EQ(gaps[1], 2);
  EXPECT_EQ(gaps[2], 4);
  EXPECT_TRUE(gapSummary(Trial{}).empty());
}

TEST(GapSummary, AgreesWithTrialVisibleOnARealFile) {
  std::vector<std::uint8_t> bytes;
  ASSERT_NO_FATAL_FAILURE(jointfit_test::loadBytesOrFail(jointfit_test::dataPath("c3d/markers_analogs.c3d"), &bytes));
  const ReadOutcome r = readAny(bytes.data(), bytes.size(), "markers_analogs.c3d");
  ASSERT_TRUE(r.ok);
  const Trial& t = r.recording.trial;
  const std::vector<int> gaps = gapSummary(t);
  ASSERT_EQ(gaps.size(), static_cast<std::size_t>(t.markers));
  long total = 0;
  for (int m = 0; m < t.markers; ++m) {
    int n = 0;
    for (int f = 0; f < t.frames; ++f) n += !t.visible(f, m);
    EXPECT_EQ(gaps[static_cast<std::size_t>(m)], n) << t.labels[static_cast<std::size_t>(m)];
    total += n;
  }
  EXPECT_GT(total, 0);  // the file has gaps (305 invalid samples, SOURCES.md)
}

// The C3D reader counts the missing samples per marker while it decodes (the page's gap list
// without a second pass over the trial): the same numbers as gapSummary, on every C3D file of
// the corpus, read from bytes and through a source, with and without the sample extras, and on
// a file in metres whose largest float coordinate stays finite in mm (the counts need no check
// after the unit factor: doubles hold any float x 1000).
TEST(GapSummary, C3dReaderCountsTheSameWhileDecoding) {
  int files = 0;
  long total = 0;
  for (const std::string& name : jointfit_test::listData("c3d")) {
    std::vector<std::uint8_t> bytes;
    ASSERT_NO_FATAL_FAILURE(jointfit_test::loadBytesOrFail(jointfit_test::dataPath("c3d/" + name), &bytes));
    SCOPED_TRACE(name);
    ReadOptions lean;
    lean.sampleExtras = false;
    CountingSource source(bytes);
    for (const ReadOutcome& r : {readC3d(bytes.data(), bytes.size()), readC3d(source, {}, lean)}) {
      if (!r.ok) continue;  // damaged files of the corpus: their error is tested elsewhere
      const std::vector<int> want = gapSummary(r.recording.trial);
      EXPECT_EQ(r.recording.missingPerMarker, want);
      for (int n : want) total += n;
    }
    ++files;
  }
  EXPECT_GE(files, 20);
  EXPECT_GT(total, 0);
  // A float C3D in metres with one coordinate of 3e38 m (near FLT_MAX): 3e41 mm, a finite double.
  Trial t;
  t.frames = 3;
  t.markers = 2;
  t.rateHz = 100;
  t.labels = {"A", "B"};
  t.xyz.assign(3 * 2 * 3, 0.5);
  t.xyz[(1 * 2 + 1) * 3 + 2] = 3e38;
  t.xyz[(2 * 2 + 0) * 3 + 1] = NAN;  // one gap, in A
  std::vector<std::uint8_t> c3d = writeC3d(t);
  // POINT:UNITS "mm" -> "m " (the writer knows only mm; the reader trims the blank)
  const std::string unitsName = "UNITS";
  auto at = std::search(c3d.begin(), c3d.end(), unitsName.begin(), unitsName.end());
  ASSERT_NE(at, c3d.end());
  auto mm = std::search(at, c3d.end(), std::begin("mm"), std::begin("mm") + 2);
  ASSERT_NE(mm, c3d.end());
  mm[1] = ' ';
  const ReadOutcome r = readC3d(c3d.data(), c3d.size());
  ASSERT_TRUE(r.ok) << r.error.message;
  ASSERT_EQ(r.recording.sourceUnits, "m");
  EXPECT_EQ(r.recording.trial.xyz[(1 * 2 + 1) * 3 + 2], static_cast<double>(3e38f) * 1000.0);
  EXPECT_EQ(r.recording.missingPerMarker, gapSummary(r.recording.trial));
  EXPECT_EQ(r.recording.missingPerMarker, (std::vector<int>{1, 0}));
}

// The text readers give the same per-marker counts (Recording::missingPerMarker), so that every
// reader's recording carries them: each text file of the corpus, from bytes and through a source.
TEST(GapSummary, TextReadersGiveTheCountsToo) {
  int files = 0;
  for (const std::string& name : jointfit_test::listData("text")) {
    std::vector<std::uint8_t> bytes;
    ASSERT_NO_FATAL_FAILURE(jointfit_test::loadBytesOrFail(jointfit_test::dataPath("text/" + name), &bytes));
    SCOPED_TRACE(name);
    CountingSource source(bytes);
    for (const ReadOutcome& r : {readAny(bytes.data(), bytes.size(), name), readAny(source, name)}) {
      ASSERT_TRUE(r.ok) << r.error.message;
      ASSERT_EQ(r.recording.missingPerMarker.size(), static_cast<std::size_t>(r.recording.trial.markers));
      EXPECT_EQ(r.recording.missingPerMarker, gapSummary(r.recording.trial));
    }
    ++files;
  }
  EXPECT_GE(files, 4);
}
