// The C3D number codec (c3d.org "The C3D File Format User Guide", 2008: "Processor types").
// Parameter-header byte 3 names the processor whose layout every number of the file uses:
// 84 Intel (little-endian, IEEE float), 85 DEC (little-endian int16, VAX F-float), 86 MIPS
// (big-endian, IEEE float). The reader, the writer and the append path all read and write
// numbers through these functions, so the three agree on every special case.
#pragma once
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

namespace jointfit {
namespace c3d {

constexpr std::size_t kBlock = 512;  ///< bytes per C3D block; blocks count from 1

enum class Processor { Intel = 84, Dec = 85, Mips = 86 };

inline bool isProcessor(int byte) { return byte >= 84 && byte <= 86; }

inline std::uint16_t readU16(const std::uint8_t* b, Processor proc) {
  return proc == Processor::Mips ? static_cast<std::uint16_t>((b[0] << 8) | b[1])
                                 : static_cast<std::uint16_t>(b[0] | (b[1] << 8));
}
inline std::int16_t readI16(const std::uint8_t* b, Processor proc) {
  return static_cast<std::int16_t>(readU16(b, proc));
}

/// A stored float as a double. VAX F-float: the 16-bit words are swapped relative to IEEE
/// little-endian and the exponent bias is 2 higher (value = IEEE interpretation / 4); exponent 0
/// is zero whatever the fraction, and exponent 255 is finite (1.m x 2^(255-129)).
inline double readFloat(const std::uint8_t* b, Processor proc) {
  std::uint32_t bits;
  if (proc == Processor::Mips) {
    bits = (std::uint32_t(b[0]) << 24) | (std::uint32_t(b[1]) << 16) | (std::uint32_t(b[2]) << 8) | b[3];
  } else if (proc == Processor::Intel) {
    bits = std::uint32_t(b[0]) | (std::uint32_t(b[1]) << 8) | (std::uint32_t(b[2]) << 16) |
           (std::uint32_t(b[3]) << 24);
  } else {
    bits = std::uint32_t(b[2]) | (std::uint32_t(b[3]) << 8) | (std::uint32_t(b[0]) << 16) |
           (std::uint32_t(b[1]) << 24);
    std::uint32_t exponent = (bits >> 23) & 0xff;
    if (exponent == 0) return 0.0;
    if (exponent == 0xff) {
      double m = 1.0 + static_cast<double>(bits & 0x7fffff) / 8388608.0;
      double v = std::ldexp(m, 126);
      return (bits >> 31) ? -v : v;
    }
    float f;
    std::memcpy(&f, &bits, 4);
    return static_cast<double>(f) / 4.0;
  }
  float f;
  std::memcpy(&f, &bits, 4);
  return static_cast<double>(f);
}

/// The low 16 bits of v at dst (int16 values pass as their two's-complement bits).
inline void writeU16(std::uint8_t* dst, unsigned v, Processor proc) {
  if (proc == Processor::Mips) {
    dst[0] = static_cast<std::uint8_t>(v >> 8);
    dst[1] = static_cast<std::uint8_t>(v);
  } else {
    dst[0] = static_cast<std::uint8_t>(v);
    dst[1] = static_cast<std::uint8_t>(v >> 8);
  }
}
inline void appendU16(std::vector<std::uint8_t>& out, unsigned v, Processor proc) {
  std::uint8_t b[2];
  writeU16(b, v, proc);
  out.insert(out.end(), b, b + 2);
}

/// value as a stored float, 4 bytes at dst. VAX F-float: IEEE x 4 with the 16-bit words
/// swapped; zero stays zero.
inline void writeFloat(std::uint8_t* dst, double value, Processor proc) {
  float f = static_cast<float>(proc == Processor::Dec ? value * 4.0 : value);
  std::uint32_t bits;
  std::memcpy(&bits, &f, 4);
  if (proc == Processor::Mips) {
    dst[0] = static_cast<std::uint8_t>(bits >> 24);
    dst[1] = static_cast<std::uint8_t>(bits >> 16);
    dst[2] = static_cast<std::uint8_t>(bits >> 8);
    dst[3] = static_cast<std::uint8_t>(bits);
  } else if (proc == Processor::Intel) {
    dst[0] = static_cast<std::uint8_t>(bits);
    dst[1] = static_cast<std::uint8_t>(bits >> 8);
    dst[2] = static_cast<std::uint8_t>(bits >> 16);
    dst[3] = static_cast<std::uint8_t>(bits >> 24);
  } else {
    if (f == 0.0f) bits = 0;
    dst[0] = static_cast<std::uint8_t>(bits >> 16);
    dst[1] = static_cast<std::uint8_t>(bits >> 24);
    dst[2] = static_cast<std::uint8_t>(bits);
    dst[3] = static_cast<std::uint8_t>(bits >> 8);
  }
}
inline void appendFloat(std::vector<std::uint8_t>& out, double value, Processor proc) {
  std::uint8_t b[4];
  writeFloat(b, value, proc);
  out.insert(out.end(), b, b + 4);
}

/// Numbers of a file in memory, in its processor's layout. Callers check bounds.
struct Decoder {
  const std::uint8_t* p;
  std::size_t n;
  Processor proc;

  std::uint16_t u16(std::size_t off) const { return readU16(p + off, proc); }
  std::int16_t i16(std::size_t off) const { return readI16(p + off, proc); }
  double f32(std::size_t off) const { return readFloat(p + off, proc); }
};

}  // namespace c3d
}  // namespace jointfit
