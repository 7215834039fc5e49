// readers/c3d/append: points appended to a C3D file go through the reader's own account of it
// (its parameter walk, its storage decision, the codec of format.h), so a DEC file and a
// parameter record with a negative next-offset are rewritten the way the reader read them.
// (The round trips through virtual markers are in virtual_markers_test.cpp.)
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "readers/c3d/append.h"
#include "readers/c3d/format.h"
#include "readers/recording.h"
#include "test_data.h"

using namespace jointfit;

namespace {

constexpr double kFloatStorageTolMm = 1e-3;  // float32 of coordinates below ~10 m

/// Points to add: a slow circle, missing in every 9th frame.
AddedPoints circlePoints(int frames) {
  AddedPoints add;
  add.frames = frames;
  add.labels = {"JC_NEW"};
  for (int f = 0; f < frames; ++f) {
    const bool missing = f % 9 == 4;
    add.xyz.push_back(missing ? NAN : 100.0 * std::cos(0.05 * f) + 250.0);
    add.xyz.push_back(missing ? NAN : 100.0 * std::sin(0.05 * f) - 80.0);
    add.xyz.push_back(missing ? NAN : 900.0 + 0.5 * f);
  }
  return add;
}

/// `after` holds `before`'s markers first, bit for bit, and the added point after them.
void expectOriginalsThenAdded(const Trial& before, const Trial& after, const AddedPoints& add, double tolMm) {
  ASSERT_EQ(after.frames, before.frames);
  ASSERT_EQ(after.markers, before.markers + 1);
  EXPECT_EQ(after.labels.back(), add.labels[0]);
  for (int f = 0; f < before.frames; ++f) {
    for (int m = 0; m < before.markers; ++m) {
      ASSERT_EQ(before.visible(f, m), after.visible(f, m)) << "frame " << f << " marker " << m;
      if (before.visible(f, m)) {
        const Eigen::Vector3d a = before.at(f, m), b = after.at(f, m);
        ASSERT_EQ(std::memcmp(a.data(), b.data(), sizeof(double) * 3), 0) << "frame " << f << " marker " << m;
      }
    }
    const double* want = &add.xyz[static_cast<std::size_t>(f) * 3];
    ASSERT_EQ(after.visible(f, before.markers), std::isfinite(want[0])) << "frame " << f;
    if (!std::isfinite(want[0])) continue;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(after.at(f, before.markers)[k], want[k], tolMm) << "frame " << f;
  }
}

std::vector<std::uint8_t> loadC3dBytes(const std::string& name) {
  return jointfit_test::loadBytes(jointfit_test::dataPath("c3d/" + name));
}

/// A small trial as writeC3d writes it (Intel, float storage).
Trial smallTrial() {
  Trial t;
  t.frames = 12;
  t.markers = 3;
  t.rateHz = 100;
  t.firstFrame = 1;
  t.labels = {"A", "B", "C"};
  for (int f = 0; f < t.frames; ++f)
    for (int m = 0; m < t.markers; ++m)
      for (int k = 0; k < 3; ++k) t.xyz.push_back(10.0 * m + k + 0.25 * f);
  return t;
}

/// A record of a well-formed section: where its name length byte and next-offset word are.
struct RecordAt {
  std::size_t pos, offPos;
  std::string name;
};

std::vector<RecordAt> recordsOf(const std::vector<std::uint8_t>& b, std::size_t pstart) {
  std::vector<RecordAt> out;
  for (std::size_t pos = pstart + 4;;) {
    const std::size_t len = static_cast<std::size_t>(std::abs(static_cast<std::int8_t>(b[pos])));
    const std::size_t offPos = pos + 2 + len;
    out.push_back({pos, offPos, std::string(reinterpret_cast<const char*>(&b[pos + 2]), len)});
    const unsigned next = c3d::readU16(&b[offPos], c3d::Processor::Intel);
    if (next == 0) return out;
    pos = offPos + next;
  }
}

}  // namespace

TEST(C3dAppend, DecFloatFileGetsItsPointsAsVaxFloats) {
  const std::vector<std::uint8_t> bytes = loadC3dBytes("dec_real.c3d");
  ASSERT_FALSE(bytes.empty());
  ASSERT_EQ(bytes[512 + 3], 85) << "a DEC file";
  const ReadOutcome before = readC3d(bytes.data(), bytes.size());
  ASSERT_TRUE(before.ok) << before.error.message;
  const AddedPoints add = circlePoints(before.recording.trial.frames);
  const C3dAppendOutcome w = appendC3dPoints(bytes.data(), bytes.size(), add);
  ASSERT_TRUE(w.ok) << w.code << ": " << w.message;
  const ReadOutcome after = readC3d(w.bytes.data(), w.bytes.size());
  ASSERT_TRUE(after.ok) << after.error.message;
  EXPECT_EQ(after.recording.notes, before.recording.notes);
  expectOriginalsThenAdded(before.recording.trial, after.recording.trial, add, kFloatStorageTolMm);
}

TEST(C3dAppend, DecHeaderScaleWithExponentZeroIsZeroAsTheReaderReadsIt) {
  // A VAX F-float with exponent 0 is zero whatever its fraction. Header word 7 set to such a zero
  // (fraction bits 0x11234): the reader falls back to POINT:SCALE (-0.28, float storage). Read
  // as an IEEE float the same bits are a tiny positive scale, which would mean int16 frames.
  std::vector<std::uint8_t> bytes = loadC3dBytes("dec_real.c3d");
  ASSERT_FALSE(bytes.empty());
  const std::uint8_t vaxZero[4] = {0x01, 0x00, 0x34, 0x12};
  std::memcpy(&bytes[12], vaxZero, 4);
  ASSERT_EQ(c3d::readFloat(&bytes[12], c3d::Processor::Dec), 0.0);
  const ReadOutcome before = readC3d(bytes.data(), bytes.size());
  ASSERT_TRUE(before.ok) << before.error.message;
  const AddedPoints add = circlePoints(before.recording.trial.frames);
  const C3dAppendOutcome w = appendC3dPoints(bytes.data(), bytes.size(), add);
  ASSERT_TRUE(w.ok) << w.code << ": " << w.message;
  const ReadOutcome after = readC3d(w.bytes.data(), w.bytes.size());
  ASSERT_TRUE(after.ok) << after.error.message;
  EXPECT_EQ(after.recording.notes, before.recording.notes);
  expectOriginalsThenAdded(before.recording.trial, after.recording.trial, add, kFloatStorageTolMm);
}

TEST(C3dAppend, NegativeNextOffsetEndsTheRecordsAsInTheReader) {
  // writeC3d's file with its parameter section grown to 130 blocks, the last record's
  // next-offset set to -2, and a decoy POINT:USED = 999 where that offset, read unsigned
  // (65534), would lead. The reader stops at the record with the negative offset; so must the
  // rewrite, which then finds no decoy.
  const Trial t = smallTrial();
  const std::vector<std::uint8_t> w0 = writeC3d(t);
  ASSERT_FALSE(w0.empty());
  const c3d::Processor intel = c3d::Processor::Intel;
  const std::size_t pstart = 512, oldData = (c3d::readU16(&w0[16], intel) - 1u) * 512u;
  const std::vector<RecordAt> recs = recordsOf(w0, pstart);
  const std::size_t blocks = 130, newData = pstart + blocks * 512, newDataBlock = newData / 512 + 1;
  std::vector<std::uint8_t> b(newData + (w0.size() - oldData), 0);
  std::memcpy(b.data(), w0.data(), oldData);
  std::memcpy(b.data() + newData, w0.data() + oldData, w0.size() - oldData);
  b[pstart + 2] = static_cast<std::uint8_t>(blocks);
  c3d::writeU16(&b[16], static_cast<unsigned>(newDataBlock), intel);
  for (const RecordAt& r : recs)  // POINT:DATA_START's value: after next-offset, type and ndims
    if (r.name == "DATA_START") c3d::writeU16(&b[r.offPos + 4], static_cast<unsigned>(newDataBlock), intel);
  const RecordAt& last = recs.back();
  c3d::writeU16(&b[last.offPos], static_cast<unsigned>(-2) & 0xffffu, intel);
  const std::size_t decoy = last.offPos + 65534;
  ASSERT_LT(decoy + 12, newData);
  const std::uint8_t used999[] = {4, 1, 'U', 'S', 'E', 'D', 0, 0, 2, 0, 999 & 0xff, 999 >> 8, 0};
  std::memcpy(&b[decoy], used999, sizeof used999);

  const ReadOutcome before = readC3d(b.data(), b.size());
  ASSERT_TRUE(before.ok) << before.error.message;
  const std::vector<std::string>& notes = before.recording.notes;
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("has next-offset -2"), std::string::npos) << notes[0];
  const AddedPoints add = circlePoints(t.frames);
  const C3dAppendOutcome w = appendC3dPoints(b.data(), b.size(), add);
  ASSERT_TRUE(w.ok) << w.code << ": " << w.message;
  const ReadOutcome after = readC3d(w.bytes.data(), w.bytes.size());
  ASSERT_TRUE(after.ok) << after.error.message;
  EXPECT_TRUE(after.recording.notes.empty()) << after.recording.notes[0];  // re-linked: the last offset is 0
  // header and one parameter block (the padding is not kept), then 12 frames of 4 points
  EXPECT_EQ(w.bytes.size(), 512u * 2 + ((t.frames * 16u * 4 + 511) / 512) * 512);
  expectOriginalsThenAdded(before.recording.trial, after.recording.trial, add, kFloatStorageTolMm);
}
