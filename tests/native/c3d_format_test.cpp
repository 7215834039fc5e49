// readers/c3d/format.h: the C3D number codec, each processor's layout read back as written,
// and the VAX F-float special cases (exponent 0 is zero, exponent 255 is finite).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

#include "readers/c3d/format.h"

using namespace jointfit;
using c3d::Processor;

TEST(C3dFormat, EveryProcessorReadsBackTheNumbersItWrote) {
  for (Processor proc : {Processor::Intel, Processor::Dec, Processor::Mips}) {
    SCOPED_TRACE(static_cast<int>(proc));
    std::uint8_t b[4];
    for (int v : {0, 1, -1, 255, 256, 32767, -32768, 12345}) {
      c3d::writeU16(b, static_cast<unsigned>(v) & 0xffffu, proc);
      EXPECT_EQ(c3d::readI16(b, proc), v);
      EXPECT_EQ(c3d::readU16(b, proc), static_cast<std::uint16_t>(v));
    }
    for (double v : {0.0, 1.0, -1.0, 0.281182, -0.0833333, 1234.5, -98765.25, 1e-30, 3e37}) {
      c3d::writeFloat(b, v, proc);
      EXPECT_EQ(c3d::readFloat(b, proc), static_cast<double>(static_cast<float>(v))) << v;
    }
  }
}

TEST(C3dFormat, ByteOrdersAreLittleEndianButMipsAndVaxSwapsTheFloatsWords) {
  std::uint8_t b[4];
  c3d::writeU16(b, 0x1234, Processor::Intel);
  EXPECT_EQ(b[0], 0x34);
  c3d::writeU16(b, 0x1234, Processor::Dec);
  EXPECT_EQ(b[0], 0x34);
  c3d::writeU16(b, 0x1234, Processor::Mips);
  EXPECT_EQ(b[0], 0x12);
  // 1.0: IEEE 0x3f800000; VAX F-float of 1.0 is IEEE bits of 4.0 (0x40800000), words swapped
  c3d::writeFloat(b, 1.0, Processor::Dec);
  EXPECT_EQ(b[0], 0x80);
  EXPECT_EQ(b[1], 0x40);
  EXPECT_EQ(b[2], 0x00);
  EXPECT_EQ(b[3], 0x00);
}

TEST(C3dFormat, VaxExponentZeroIsZeroWhateverTheFraction) {
  const std::uint8_t zeroWithFraction[4] = {0x01, 0x00, 0x34, 0x12};  // exponent 0, fraction 0x11234
  EXPECT_EQ(c3d::readFloat(zeroWithFraction, Processor::Dec), 0.0);
  // The same bytes as an Intel float are a (denormal) non-zero number.
  EXPECT_NE(c3d::readFloat(zeroWithFraction, Processor::Intel), 0.0);
  std::uint8_t b[4];
  c3d::writeFloat(b, 0.0, Processor::Dec);
  EXPECT_EQ(b[0] | b[1] | b[2] | b[3], 0);
}

TEST(C3dFormat, VaxExponent255IsAFiniteNumber) {
  // sign 0, exponent 255, fraction 0: 1.0 x 2^126 in VAX (IEEE would read infinity)
  const std::uint8_t big[4] = {0x80, 0x7f, 0x00, 0x00};
  const double v = c3d::readFloat(big, Processor::Dec);
  EXPECT_TRUE(std::isfinite(v));
  EXPECT_EQ(v, std::ldexp(1.0, 126));
  const std::uint8_t negBig[4] = {0x80, 0xff, 0x00, 0x00};
  EXPECT_EQ(c3d::readFloat(negBig, Processor::Dec), -std::ldexp(1.0, 126));
}
